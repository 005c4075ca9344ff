//! `fogbench dehaze`: dehazing of one image, by the dark-channel prior (the stage of
//! `dcp+MODEL`, the default) or a trained FFA-Net / AOD-Net (`--model ffa:W`, `aod:W`).

use clap::Parser;
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    pub input: PathBuf,
    pub output: PathBuf,
    /// Also write the refined transmission as a grey PNG (dcp only).
    #[arg(long)]
    pub transmission: Option<PathBuf>,
    /// `dcp` (default), `ffa:WEIGHTS` or `aod:WEIGHTS` (`,device=…` allowed).
    #[arg(long, default_value = "dcp")]
    pub model: String,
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
    if a.model != "dcp" {
        let st = matcher::ModelSpec::parse_stage(&a.model)?;
        anyhow::ensure!(
            matcher::LEARNED_STAGES.contains(&st.name.as_str()) && st.arg.is_some(),
            "--model {}: dcp, ffa:WEIGHTS or aod:WEIGHTS",
            a.model
        );
        anyhow::ensure!(
            a.transmission.is_none(),
            "--transmission is the dark-channel prior's; {} estimates none",
            st.name
        );
        st.check_keys(&["device"])?;
        let device: String = st.get("device", "cpu".to_string())?;
        let path = PathBuf::from(st.arg.clone().unwrap_or_default());
        let want = if st.name == "ffa" {
            "ffa-net"
        } else {
            "aod-net"
        };
        let d = dehaze::inference::Dehazer::open_as(&path, &device, want)?;
        let out = d.dehaze(&img)?;
        stereo_io::write_image(&a.output, &out)?;
        println!("{} dehazed -> {}", st.name, a.output.display());
        return Ok(());
    }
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
