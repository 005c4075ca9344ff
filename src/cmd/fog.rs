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
    #[arg(long)]
    pub right: PathBuf,
    /// Left-view disparity (PFM, KITTI PNG, .npy, .exr).
    #[arg(long)]
    pub disp_left: PathBuf,
    /// Right-view disparity; without it the left one is forward-warped to the right view.
    #[arg(long)]
    pub disp_right: Option<PathBuf>,
    /// Disparity file format if the extension is not enough (pfm, kitti, mb2006:S, npy, exr).
    #[arg(long, value_parser = DispFormat::parse)]
    pub disp_format: Option<DispFormat>,
    /// Focal length in pixels.
    #[arg(long)]
    pub focal: f64,
    /// Baseline (metres, or the dataset's scene unit).
    #[arg(long)]
    pub baseline: f64,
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
        required_unless_present = "visibility"
    )]
    pub beta: Option<f64>,
    /// Meteorological visibility in metres (β = ln 20 / V).
    #[arg(long)]
    pub visibility: Option<f64>,
    /// Airlight: A (grey) or R,G,B, in [0, 1].
    #[arg(long, default_value = "1.0", value_parser = airlight)]
    pub airlight: [f32; 3],
    /// Seed of the noise fog field.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub opts: FogOptArgs,
    #[arg(long)]
    pub out_left: PathBuf,
    #[arg(long)]
    pub out_right: PathBuf,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let inputs = [a.left.as_path(), a.right.as_path(), a.disp_left.as_path()];
    for out in [&a.out_left, &a.out_right] {
        stereo_io::ensure_not_input(out, &inputs)?;
    }
    anyhow::ensure!(
        a.out_left != a.out_right,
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
    let mut calib = Calibration::new(a.focal, a.baseline, a.doffs, "command line");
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
        || rayon::join(|| read_image(&a.left), || read_image(&a.right)),
        || {
            rayon::join(
                || read_disparity(&a.disp_left, a.disp_format),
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
    .with_context(|| format!("fogging {} / {}", a.left.display(), a.right.display()))?;
    let (wl, wr) = rayon::join(
        || write_image(&a.out_left, &fogged.left),
        || write_image(&a.out_right, &fogged.right),
    );
    wl?;
    wr?;
    println!(
        "fogged pair: beta {beta} (visibility {:.1} m), right disparity {:?} -> {}, {}",
        fogsynth::params::visibility_from_beta(beta),
        fogged.right_source,
        a.out_left.display(),
        a.out_right.display()
    );
    Ok(())
}
