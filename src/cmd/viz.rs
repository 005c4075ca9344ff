//! `fogbench viz`: disparity and error pictures with the KITTI devkit's colour maps.

use clap::{Parser, Subcommand};
use metrics::viz::{Colormap, disparity_rgb, error_rgb};
use std::path::PathBuf;
use stereo_io::{DispFormat, read_disparity};

#[derive(Parser, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(Subcommand, Debug)]
pub enum What {
    /// A disparity map in false colour (invalid pixels black).
    Disparity {
        input: PathBuf,
        output: PathBuf,
        /// Disparity shown as the last colour (default: the map's maximum, as the devkit).
        #[arg(long)]
        max_disp: Option<f32>,
        #[arg(long, default_value = "kitti")]
        colormap: Colormap,
        #[arg(long, value_parser = DispFormat::parse)]
        format: Option<DispFormat>,
    },
    /// The KITTI devkit's log-scale error map of PRED against GT (n ≥ 1 is a D1 outlier).
    Error {
        pred: PathBuf,
        gt: PathBuf,
        output: PathBuf,
        /// Non-occluded GT: pixels missing from it are drawn at half brightness.
        #[arg(long)]
        noc: Option<PathBuf>,
    },
}

pub fn run(a: Args) -> anyhow::Result<()> {
    match a.what {
        What::Disparity {
            input,
            output,
            max_disp,
            colormap,
            format,
        } => {
            stereo_io::ensure_not_input(&output, &[&input])?;
            let d = read_disparity(&input, format)?;
            let max = max_disp.unwrap_or_else(|| d.range().map_or(1.0, |r| r.1).max(1.0));
            let rgb = disparity_rgb(&d.data, max, colormap);
            stereo_io::image::write_rgb8_png(&output, d.width, d.height, &rgb)?;
            println!(
                "{} ({}x{}, max {max:.2} px)",
                output.display(),
                d.width,
                d.height
            );
        }
        What::Error {
            pred,
            gt,
            output,
            noc,
        } => {
            stereo_io::ensure_not_input(&output, &[&pred, &gt])?;
            let p = read_disparity(&pred, None)?;
            let g = read_disparity(&gt, None)?;
            stereo_io::layout::check_same_size(
                "viz error",
                "prediction",
                (p.width, p.height),
                "ground truth",
                (g.width, g.height),
            )?;
            let noc = noc.map(|n| read_disparity(&n, None)).transpose()?;
            let mask: Option<Vec<bool>> =
                noc.map(|n| n.data.iter().map(|v| v.is_finite()).collect());
            let rgb = error_rgb(&p.data, &g.data, mask.as_deref(), g.width, g.height);
            stereo_io::image::write_rgb8_png(&output, g.width, g.height, &rgb)?;
            println!("{}", output.display());
        }
    }
    Ok(())
}
