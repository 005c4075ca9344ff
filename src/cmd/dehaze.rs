//! `fogbench dehaze`: dark-channel-prior dehazing of one image (the stage of `dcp+MODEL`).

use clap::Parser;
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    pub input: PathBuf,
    pub output: PathBuf,
    /// Also write the refined transmission as a grey PNG.
    #[arg(long)]
    pub transmission: Option<PathBuf>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    stereo_io::ensure_not_input(&a.output, &[&a.input])?;
    if let Some(t) = &a.transmission {
        stereo_io::ensure_not_input(t, &[&a.input])?;
        anyhow::ensure!(
            stereo_io::atomic::canonical_or_self(t)
                != stereo_io::atomic::canonical_or_self(&a.output),
            "--transmission {} is the output image too; one would be lost",
            t.display()
        );
    }
    let img = stereo_io::read_image(&a.input)?;
    let d = baselines::dcp::dehaze(&img, &baselines::DcpParams::default());
    stereo_io::write_image(&a.output, &d.image)?;
    if let Some(t) = &a.transmission {
        let timg = stereo_io::Image::from_vec(img.width, img.height, 1, d.transmission.clone());
        stereo_io::write_image(t, &timg)?;
    }
    println!(
        "airlight {:.3},{:.3},{:.3}; mean transmission {:.3} -> {}",
        d.airlight[0],
        d.airlight[1],
        d.airlight[2],
        d.transmission.iter().sum::<f32>() / d.transmission.len() as f32,
        a.output.display()
    );
    Ok(())
}
