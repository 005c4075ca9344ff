//! `fogbench speed synth`: fog synthesis speed per stage and per folder, next to the
//! numpy + OpenCV script (`benches/synth_numpy.py`) run in the same invocation. The cases and
//! measurements are `speed::bench_synth`.

use clap::Parser;

#[derive(Parser, Debug)]
pub struct Args {
    /// Repetitions per measurement (medians are reported).
    #[arg(long, default_value_t = 15)]
    pub reps: usize,
    /// Copies of each sample in the throughput folders.
    #[arg(long, default_value_t = 16)]
    pub folder_size: usize,
    /// Skip the numpy + OpenCV comparison.
    #[arg(long)]
    pub no_python: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let o = speed::bench_synth::Options {
        reps: a.reps,
        folder_size: a.folder_size,
        python: !a.no_python,
        // This binary, timed as a user runs it: `fogbench fog` on one pair, start to exit.
        exe: std::env::current_exe().ok(),
    };
    let report = speed::bench_synth::run(&assets::base()?, &o)?;
    super::print_report(&report);
    Ok(())
}
