//! Dataset selection shared by every command that takes `--root` (and `info ROOT`).

use clap::Args;
use std::path::PathBuf;
use stereo_io::Dataset;
use stereo_io::calib::SceneFlowBaseline;
use stereo_io::layout::{self, LayoutKind, LayoutOptions, split};

#[derive(Args, Debug, Clone)]
pub struct DatasetArgs {
    /// Dataset root folder.
    #[arg(long)]
    pub root: PathBuf,
    /// Layout (default: detected): sceneflow, sceneflow-flat, kitti2012, kitti2015,
    /// middlebury2014, middlebury2006, eth3d, pixelaccurate, flyingshapes, drivingstereo,
    /// drivingstereo-weather.
    #[arg(long, value_parser = LayoutKind::parse)]
    pub layout: Option<LayoutKind>,
    /// Restrict to a split: a file of ids or paths (the first author's lists work as they are),
    /// sceneflow-test, sceneflow-train, weather:NAME, first:N.
    #[arg(long)]
    pub split: Option<String>,
    /// SceneFlow pass: clean or final (default: cleanpass, as the first author's lists).
    #[arg(long)]
    pub pass: Option<String>,
    /// SceneFlow baseline: dssmd (0.1, the first author's) or dataset (1.0 Blender unit).
    #[arg(long, value_parser = parse_sf_baseline)]
    pub sceneflow_baseline: Option<SceneFlowBaseline>,
}

fn parse_sf_baseline(s: &str) -> Result<SceneFlowBaseline, String> {
    match s {
        "dssmd" => Ok(SceneFlowBaseline::Dssmd),
        "dataset" => Ok(SceneFlowBaseline::Dataset),
        _ => Err(format!("unknown SceneFlow baseline {s:?} (dssmd, dataset)")),
    }
}

// Not nested (no `#[command(flatten)]` inside): clap gives a struct with a flattened field an
// empty argument group, so an `Option<DatasetArgs>` (predict, eval, dehaze) would never be set.
impl DatasetArgs {
    pub fn open(&self) -> anyhow::Result<Dataset> {
        let opts = LayoutOptions {
            pass: self.pass.clone(),
            sceneflow_baseline: self.sceneflow_baseline,
        };
        let mut ds = layout::discover(&self.root, self.layout, &opts)?;
        if let Some(s) = &self.split {
            split::apply(&mut ds, s)?;
        }
        Ok(ds)
    }
}
