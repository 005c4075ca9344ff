//! `fogbench speed eval`: scoring speed on one KITTI frame and a 200-frame folder, next to the
//! numpy reference (`benches/eval_numpy.py`) on the same frame in the same invocation. The
//! measurements are `speed::bench_eval`.

use clap::Parser;

#[derive(Parser, Debug)]
pub struct Args {
    #[arg(long, default_value_t = 20)]
    pub reps: usize,
    /// Frames in the folder benchmark.
    #[arg(long, default_value_t = 200)]
    pub frames: usize,
    #[arg(long)]
    pub no_python: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let o = speed::bench_eval::Options {
        reps: a.reps,
        frames: a.frames,
        python: !a.no_python,
    };
    let table = speed::bench_eval::run(&assets::base()?, &o)?;
    super::print_report(&speed::report::Report {
        tables: vec![table],
        warnings: Vec::new(),
    });
    Ok(())
}
