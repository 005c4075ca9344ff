//! `fogbench fog`: one stereo pair.

use super::fogargs::{FogOptArgs, airlight};
use anyhow::Context;
use clap::Parser;
use fogsynth::params::FogParams;
use fogsynth::plan::{AirlightSource, BetaSource};
use fogsynth::spec::{Airlight, Amount, FogSpec};
use std::path::PathBuf;
use stereo_io::{Calibration, DispFormat, read_disparity, read_image, write_image};

#[derive(Parser, Debug)]
pub struct Args {
    #[arg(long)]
    pub left: PathBuf,
    #[arg(long, required_unless_present = "imagenet_c")]
    pub right: Option<PathBuf>,
    /// Left-view disparity (PFM, KITTI PNG, .npy, .exr).
    #[arg(long, required_unless_present = "imagenet_c")]
    pub disp_left: Option<PathBuf>,
    /// Right-view disparity; without it the left one is forward-warped to the right view.
    #[arg(long)]
    pub disp_right: Option<PathBuf>,
    /// Disparity file format if the extension is not enough (pfm, kitti, mb2006:S, npy, exr).
    #[arg(long, value_parser = DispFormat::parse)]
    pub disp_format: Option<DispFormat>,
    /// Focal length in pixels.
    #[arg(long, required_unless_present = "imagenet_c")]
    pub focal: Option<f64>,
    /// Baseline (metres, or the dataset's scene unit).
    #[arg(long, required_unless_present = "imagenet_c")]
    pub baseline: Option<f64>,
    /// Disparity offset (Middlebury doffs).
    #[arg(long, default_value_t = 0.0)]
    pub doffs: f64,
    /// Principal point (default: the image centre); used by --distance ray and height fog.
    #[arg(long, value_name = "CX,CY")]
    pub principal: Option<String>,
    /// Attenuation coefficient β (1/m).
    #[arg(
        long,
        conflicts_with = "visibility",
        required_unless_present_any = ["visibility", "imagenet_c"]
    )]
    pub beta: Option<f64>,
    /// Meteorological visibility in metres (β = ln 20 / V).
    #[arg(long)]
    pub visibility: Option<f64>,
    /// Airlight: A (grey) or R,G,B, in [0, 1].
    #[arg(long, default_value = "1.0", value_parser = airlight)]
    pub airlight: [f32; 3],
    /// Seed of the noise fog field; with --imagenet-c, numpy's seed (`np.random.seed`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// ImageNet-C's depth-agnostic fog at this severity (1–5) instead of physical fog: no
    /// depth or calibration needed, --right optional (the same fractal on both views), byte
    /// for byte `imagecorruptions` 1.1.2's `corrupt(..., 'fog', severity)` after
    /// `np.random.seed(SEED)`.
    #[arg(long, value_name = "SEVERITY", conflicts_with_all = ["beta", "visibility", "disp_left"])]
    pub imagenet_c: Option<u32>,
    #[command(flatten)]
    pub opts: FogOptArgs,
    #[arg(long)]
    pub out_left: PathBuf,
    #[arg(long, required_unless_present = "imagenet_c")]
    pub out_right: Option<PathBuf>,
}

/// `--imagenet-c S`: the left view (and the right one, if given) fogged ImageNet-C's way.
fn imagenet_c(a: &Args, severity: u32) -> anyhow::Result<()> {
    let views: Vec<(&PathBuf, &PathBuf)> = match (&a.right, &a.out_right) {
        (Some(r), Some(o)) => vec![(&a.left, &a.out_left), (r, o)],
        (None, None) => vec![(&a.left, &a.out_left)],
        _ => anyhow::bail!("--right and --out-right go together"),
    };
    let inputs: Vec<&std::path::Path> = views.iter().map(|(i, _)| i.as_path()).collect();
    for (_, out) in &views {
        stereo_io::ensure_not_input(out, &inputs)?;
    }
    anyhow::ensure!(
        views.len() == 1 || a.out_left != views[1].1.as_path(),
        "--out-left and --out-right name the same file"
    );
    // Everything is computed before anything is written, so a failure leaves no output.
    let mut done = Vec::new();
    for (input, out) in &views {
        let img = read_image(input)?;
        let fogged = fogsynth::imagenet_c::fog_image(&img, severity, a.seed)
            .with_context(|| format!("fogging {}", input.display()))?;
        done.push((out, fogged));
    }
    for (out, img) in &done {
        write_image(out, img)?;
    }
    let names: Vec<String> = done.iter().map(|(o, _)| o.display().to_string()).collect();
    println!(
        "ImageNet-C fog, severity {severity}, numpy seed {} -> {}",
        a.seed,
        names.join(", ")
    );
    Ok(())
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(severity) = a.imagenet_c {
        return imagenet_c(&a, severity);
    }
    // clap requires these without --imagenet-c.
    let need =
        |v: Option<&PathBuf>, flag: &str| v.cloned().with_context(|| format!("{flag} is required"));
    let right_path = need(a.right.as_ref(), "--right")?;
    let disp_left = need(a.disp_left.as_ref(), "--disp-left")?;
    let out_right = need(a.out_right.as_ref(), "--out-right")?;
    let focal = a.focal.context("--focal is required")?;
    let baseline = a.baseline.context("--baseline is required")?;
    let inputs = [a.left.as_path(), right_path.as_path(), disp_left.as_path()];
    for out in [&a.out_left, &out_right] {
        stereo_io::ensure_not_input(out, &inputs)?;
    }
    anyhow::ensure!(
        a.out_left != out_right,
        "--out-left and --out-right name the same file"
    );
    let spec = a.opts.apply(FogSpec {
        beta: a.beta.map(Amount::Value),
        visibility: a.visibility.map(Amount::Value),
        airlight: Some(Airlight::Colour(a.airlight.map(f64::from))),
        ..Default::default()
    });
    let plan = spec.plan(a.seed)?;
    let (BetaSource::Fixed(beta), AirlightSource::Fixed(airlight)) = (&plan.beta, &plan.airlight)
    else {
        anyhow::bail!("one pair's fog is fixed: give --beta or --visibility as one number");
    };
    let (beta, airlight) = (*beta, *airlight);
    let mut calib = Calibration::new(focal, baseline, a.doffs, "command line");
    if let Some(p) = &a.principal {
        let (cx, cy) = p.split_once(',').context("--principal takes CX,CY")?;
        calib.cx = cx.trim().parse().context("bad CX")?;
        calib.cy = cy.trim().parse().context("bad CY")?;
        // NaN is how a calibration says "image centre"; given explicitly it is a typo.
        anyhow::ensure!(
            calib.cx.is_finite() && calib.cy.is_finite(),
            "--principal {p}: CX and CY must be finite pixel coordinates"
        );
    }
    calib.validate()?;
    // One pair is decode- and encode-bound: the four files are read, and the two written, in
    // parallel (each PNG codec is single-threaded).
    let ((left, right), (dl, dr)) = rayon::join(
        || rayon::join(|| read_image(&a.left), || read_image(&right_path)),
        || {
            rayon::join(
                || read_disparity(&disp_left, a.disp_format),
                || {
                    a.disp_right
                        .as_ref()
                        .map(|p| read_disparity(p, a.disp_format))
                        .transpose()
                },
            )
        },
    );
    let (left, right, dl, dr) = (left?, right?, dl?, dr?);
    let params = FogParams { beta, airlight };
    let fogged = fogsynth::fog_pair(
        &fogsynth::PairInput {
            left: &left,
            right: &right,
            disp_left: &dl,
            disp_right: dr.as_ref(),
            calib: &calib,
        },
        &params,
        &plan.opts,
        a.seed,
    )
    .with_context(|| format!("fogging {} / {}", a.left.display(), right_path.display()))?;
    let (wl, wr) = rayon::join(
        || write_image(&a.out_left, &fogged.left),
        || write_image(&out_right, &fogged.right),
    );
    wl?;
    wr?;
    println!(
        "fogged pair: beta {beta} (visibility {:.1} m), right disparity {:?} -> {}, {}",
        fogsynth::params::visibility_from_beta(beta),
        fogged.right_source,
        a.out_left.display(),
        out_right.display()
    );
    Ok(())
}
