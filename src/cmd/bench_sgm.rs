//! `fogbench speed sgm`: SGM and block matching next to OpenCV StereoSGBM on the real samples,
//! clean and fogged: time, cost cells per second, bad-3 (D1 on KITTI), and the memory of one
//! prediction in a fresh process (this command's hidden child mode). The cases, measurements
//! and scoring are `speed::bench_sgm`.

use clap::Parser;

#[derive(Parser, Debug)]
pub struct Args {
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Models to compare (any registered names).
    #[arg(long, default_values_t = speed::bench_sgm::DEFAULT_MODELS.map(String::from))]
    pub model: Vec<String>,
    #[arg(long)]
    pub no_opencv: bool,
    /// Python with opencv-python (cv2) and numpy, for the OpenCV rows.
    #[arg(long, default_value = "python3")]
    pub python: String,
    /// Internal: one prediction of --model[0] on LEFT,RIGHT,MAX_DISP in this process; prints
    /// its memory as JSON.
    #[arg(long, hide = true)]
    pub child: Option<String>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let child = |spec: &str| -> anyhow::Result<String> {
        let model = a.model.first().ok_or_else(|| anyhow::anyhow!("--model"))?;
        Ok(serde_json::to_string(&speed::bench_sgm::child(
            model, spec,
        )?)?)
    };
    if let Some(done) = super::speed::child_mode(a.child.as_deref(), child) {
        return done;
    }
    let o = speed::bench_sgm::Options {
        reps: a.reps,
        models: a.model,
        opencv: (!a.no_opencv).then_some(a.python),
    };
    let child = super::speed::child_command("sgm")?;
    let report = speed::bench_sgm::run(&assets::base()?, &o, &child)?;
    super::print_report(&report);
    Ok(())
}
