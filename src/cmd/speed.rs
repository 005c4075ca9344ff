//! `fogbench speed <EXPERIMENT>`: the speed experiments (`crates/speed`), one sub-command each,
//! and the hidden child-process protocol they share.
//!
//! Sizes are `WxH` (width × height), as `generate --size` takes them. The old top-level names
//! (`bench-synth`, …, `bench-joint`, sizes `HxW`) are hidden aliases for one release.
//!
//! The child protocol: an experiment that measures in a fresh process starts
//! `fogbench --threads N --cpu-conv C speed EXPERIMENT --child SPEC [its options]`
//! ([`child_command`]); the child measures `SPEC` in that process and prints one JSON line on
//! standard output, which `speed::process::run_child` reads ([`child_mode`]).

use clap::{Args as ClapArgs, Subcommand};

#[derive(ClapArgs, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub experiment: Experiment,
}

#[derive(Subcommand, Debug)]
pub enum Experiment {
    /// Time fog synthesis (decode / fog / encode per pair, folder throughput) against numpy.
    Synth(super::bench_synth::Args),
    /// Time scoring (one frame, a 200-frame folder) against the numpy reference.
    Eval(super::bench_eval::Args),
    /// SGM and block matching against OpenCV StereoSGBM on the samples, clean and fogged.
    Sgm(super::bench_sgm::Args),
    /// A network's inference time and peak memory (KITTI and SceneFlow sizes), next to the
    /// official PyTorch RAFT-Stereo with --pytorch.
    Net(super::bench_net::Args),
    /// CFDNet / RAFT-Stereo presets: inference and a training step with random weights, peak
    /// memory, next to the official PyTorch code with --pytorch.
    Cfdnet(super::bench_cfdnet::Args),
    /// FFA-Net / AOD-Net inference and a training step, next to the official FFA-Net PyTorch
    /// code with --pytorch.
    Dehaze(super::bench_dehaze::Args),
    /// SDNet, SSMDNet and FoggyStereo presets: inference and a training step with random
    /// weights, beside CFDNet's small and tiny presets.
    Joint(super::bench_joint::Args),
}

impl Experiment {
    /// The sub-command's name under `speed`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Synth(_) => "synth",
            Self::Eval(_) => "eval",
            Self::Sgm(_) => "sgm",
            Self::Net(_) => "net",
            Self::Cfdnet(_) => "cfdnet",
            Self::Dehaze(_) => "dehaze",
            Self::Joint(_) => "joint",
        }
    }
}

/// The order of the two numbers of a size flag.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SizeOrder {
    /// `WxH`, as `generate --size` and every `speed` experiment take them.
    WidthHeight,
    /// `HxW`, as the deprecated `bench-*` names took them.
    HeightWidth,
}

/// Runs an experiment; `order` is how its size flags read.
pub fn run(e: Experiment, order: SizeOrder) -> anyhow::Result<()> {
    match e {
        Experiment::Synth(a) => super::bench_synth::run(a),
        Experiment::Eval(a) => super::bench_eval::run(a),
        Experiment::Sgm(a) => super::bench_sgm::run(a),
        Experiment::Net(a) => super::bench_net::run(a),
        Experiment::Cfdnet(a) => super::bench_cfdnet::run(a, order),
        Experiment::Dehaze(a) => super::bench_dehaze::run(a, order),
        Experiment::Joint(a) => super::bench_joint::run(a, order),
    }
}

/// Runs an experiment called by its deprecated top-level name `bench-NAME`, after a one-line
/// note on standard error.
pub fn run_deprecated(e: Experiment) -> anyhow::Result<()> {
    let name = e.name();
    eprintln!(
        "note: `fogbench bench-{name}` is deprecated and goes in the next release; use \
         `fogbench speed {name}` (its sizes are WxH)"
    );
    run(e, SizeOrder::HeightWidth)
}

/// Parses a size flag `AxB` read in `order` into (height, width); each number `min` to 4096.
pub fn parse_size(
    flag: &str,
    s: &str,
    order: SizeOrder,
    min: usize,
) -> anyhow::Result<(usize, usize)> {
    let form = match order {
        SizeOrder::WidthHeight => "WxH",
        SizeOrder::HeightWidth => "HxW",
    };
    let (a, b) = s
        .split_once(['x', 'X'])
        .and_then(|(a, b)| Some((a.parse::<usize>().ok()?, b.parse::<usize>().ok()?)))
        .filter(|&(a, b)| (min..=4096).contains(&a) && (min..=4096).contains(&b))
        .ok_or_else(|| anyhow::anyhow!("{flag} {s}: {form}, each {min} to 4096"))?;
    Ok(match order {
        SizeOrder::WidthHeight => (b, a),
        SizeOrder::HeightWidth => (a, b),
    })
}

/// Makes `fogbench --threads N --cpu-conv C speed EXPERIMENT`: a fresh fogbench process for one
/// measurement of `experiment` (its hidden child mode), with this process's thread count and
/// convolution; the experiment adds `--child SPEC` and its other flags.
pub fn child_command(
    experiment: &'static str,
) -> anyhow::Result<impl Fn() -> std::process::Command> {
    let exe = std::env::current_exe()?;
    let threads = rayon::current_num_threads().to_string();
    let conv = match netcore::conv::cpu_conv() {
        netcore::conv::CpuConv::Burn => "burn",
        netcore::conv::CpuConv::WinogradF2 => "winograd-f2",
        netcore::conv::CpuConv::WinogradF4 => "winograd-f4",
    };
    Ok(move || {
        let mut cmd = std::process::Command::new(&exe);
        cmd.args([
            "--threads",
            &threads,
            "--cpu-conv",
            conv,
            "speed",
            experiment,
        ]);
        cmd
    })
}

/// The child side of the protocol: with `--child SPEC` given, measures it with `measure` (which
/// returns the measurement as JSON) and prints it as one line (`Some`); without, `None` (the
/// parent runs).
pub fn child_mode(
    spec: Option<&str>,
    measure: impl FnOnce(&str) -> anyhow::Result<String>,
) -> Option<anyhow::Result<()>> {
    let spec = spec?;
    Some(measure(spec).map(|json| println!("{json}")))
}
