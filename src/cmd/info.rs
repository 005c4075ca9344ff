//! `fogbench info ROOT`.

use anyhow::Context;
use clap::Parser;

// The dataset's root is positional here (`fogbench info ROOT`), the rest as every command that
// takes `--root` has it.
#[derive(Parser, Debug)]
#[command(mut_arg("root", |a| a.long(None)))]
pub struct Args {
    #[command(flatten)]
    pub data: super::dataset::DatasetArgs,
    /// Print JSON (keys: layout, samples, width, height, disp_min, disp_max, valid_fraction, …).
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let ds = a.data.open()?;
    let pb = super::progress::bar(ds.samples.len() as u64, "info");
    let info = stereo_io::info::summarize(&ds, &|| pb.inc(1))
        .with_context(|| format!("reading {}", a.data.root.display()))?;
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
