//! `fogbench info ROOT`.

use anyhow::Context;
use clap::Parser;
use std::path::PathBuf;
use stereo_io::layout::{self, LayoutKind, LayoutOptions, split};

#[derive(Parser, Debug)]
pub struct Args {
    /// Dataset root folder.
    pub root: PathBuf,
    /// Layout name (default: detected). One of: sceneflow, sceneflow-flat, kitti2012,
    /// kitti2015, middlebury2014, middlebury2006, eth3d, pixelaccurate, flyingshapes,
    /// drivingstereo, drivingstereo-weather.
    #[arg(long, value_parser = LayoutKind::parse)]
    pub layout: Option<LayoutKind>,
    /// Restrict to a split (a file of ids or paths, or sceneflow-test, weather:fog45 or weather:foggy, first:N).
    #[arg(long)]
    pub split: Option<String>,
    /// SceneFlow pass: clean or final.
    #[arg(long)]
    pub pass: Option<String>,
    /// Print JSON (keys: layout, samples, width, height, disp_min, disp_max, valid_fraction, …).
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let opts = LayoutOptions {
        pass: a.pass.clone(),
        ..Default::default()
    };
    let mut ds = layout::discover(&a.root, a.layout, &opts)?;
    if let Some(s) = &a.split {
        split::apply(&mut ds, s)?;
    }
    let pb = super::progress::bar(ds.samples.len() as u64, "info");
    let info = stereo_io::info::summarize(&ds, &|| pb.inc(1))
        .with_context(|| format!("reading {}", a.root.display()))?;
    pb.finish_and_clear();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    let fmt = |v: Option<f32>| v.map_or_else(|| "-".into(), |v| format!("{v:.3}"));
    println!("root            {}", info.root);
    println!("layout          {}", info.layout);
    println!("samples         {}", info.samples);
    println!(
        "image size      {} ({} distinct)",
        info.sizes.join(", "),
        info.sizes.len()
    );
    println!(
        "ground truth    left {} / right {} / noc {} / masks {} / obj_map {} / depth {}",
        info.with_disp_left,
        info.with_disp_right,
        info.with_disp_noc,
        info.with_masks,
        info.with_obj_map,
        info.with_depth_gt
    );
    println!(
        "calibration     {} of {}{}",
        info.with_calibration,
        info.samples,
        match &info.first_calibration_error {
            Some(e) => format!(" ({} unreadable, e.g. {e})", info.bad_calibration),
            None => String::new(),
        }
    );
    println!(
        "disparity       {} .. {} px",
        fmt(info.disp_min),
        fmt(info.disp_max)
    );
    println!(
        "valid fraction  {}",
        info.valid_fraction
            .map_or_else(|| "-".into(), |v| format!("{v:.4}"))
    );
    Ok(())
}
