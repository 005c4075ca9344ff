//! Command-line interface: one module per sub-command, each only argument parsing and wiring.

mod adapt;
mod bench;
mod bench_cfdnet;
mod bench_dehaze;
mod bench_eval;
mod bench_joint;
mod bench_net;
mod bench_sgm;
mod bench_synth;
mod convert;
mod convert_weights;
mod dataset;
mod dehaze;
mod densify;
mod eval;
mod eval_fog;
mod eval_quality;
mod export;
mod fit_fog;
mod fog;
mod fogargs;
mod generate;
mod info;
mod models;
mod predict;
mod progress;
mod speed;
mod synth;
mod train;
mod viz;

use clap::{Parser, Subcommand};

/// What `fogbench --help` opens with: its example commands each on a line of their own.
const LONG_ABOUT: &str = "fogbench — physically based fog for stereo datasets, exact devkit \
metrics, and foggy-stereo networks (CFDNet) with reproducible benchmark tables.

Start with `fogbench demo`, or generate a dataset with nothing downloaded:
  fogbench generate flyingshapes --out fs --count 8 --size 320x192 --seed 1
  fogbench info fs";

#[derive(Parser, Debug)]
#[command(
    name = "fogbench",
    version,
    about,
    long_about = LONG_ABOUT,
    propagate_version = true
)]
pub struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true, value_name = "N")]
    pub threads: Option<usize>,
    /// The networks' 3×3 convolutions on the CPU, in inference and training (both
    /// gradients): Winograd F(2×2,3×3) (the default; a direct convolution's rounding),
    /// F(4×4,3×3) (fewer products, ~25× the rounding) or burn's own conv2d. For benchmarks
    /// that compare them.
    #[arg(long, global = true, value_enum, default_value_t = CpuConvArg::WinogradF2)]
    pub cpu_conv: CpuConvArg,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Generate a dataset (FlyingShapes: procedural stereo scenes with exact disparity).
    Generate(generate::Args),
    /// Describe a dataset folder: layout, sample count, ground truth, sizes, disparity range.
    Info(info::Args),
    /// Convert a disparity map between PFM, KITTI/Middlebury PNG, NumPy and OpenEXR.
    Convert(convert::Args),
    /// Fog one stereo pair (each view with its own depth).
    Fog(Box<fog::Args>),
    /// Fog a whole dataset: same layout under OUT, fog_manifest.csv, resumable, shardable.
    Synth(Box<synth::Args>),
    /// Pseudo-dense disparity for sparse-GT datasets (KITTI), for `synth --disparity dense:DIR`.
    Densify(densify::Args),
    /// Fit β and airlight of real foggy images from their depth (and clean images), for
    /// `--preset fitted:FILE`.
    FitFog(fit_fog::Args),
    /// Run a stereo model on one pair or a whole dataset (resumable).
    Predict(Box<predict::Args>),
    /// List the models `--model` accepts, with their parameters.
    Models,
    /// Train CFDNet (teacher or a student variant), RAFT-Stereo, AOD-Net, FFA-Net, SDNet, SSMDNet or FoggyStereo from a TOML config.
    Train(train::Args),
    /// Adapt a network to your own stereo pairs without ground truth (self-supervised).
    Adapt(Box<adapt::Args>),
    /// Write a network (RAFT-Stereo, a CFDNet student, SDNet/SSMDNet/FoggyStereo, FFA-Net/AOD-Net) as ONNX, for onnx: or any ONNX runtime.
    Export(export::Args),
    /// Convert an official RAFT-Stereo .pth to fogbench's .cfd weight format.
    ConvertWeights(convert_weights::Args),
    /// Dehaze one image: dark-channel prior, or a trained FFA-Net / AOD-Net (--model ffa:W).
    Dehaze(dehaze::Args),
    /// Score predictions under a devkit's protocol (KITTI, Middlebury, ETH3D, SceneFlow, …).
    Eval(Box<eval::Args>),
    /// Disparity and error pictures with the KITTI devkit's colour maps.
    Viz(viz::Args),
    /// Run a benchmark config: fog, predict (cached), evaluate; tables, figures and report.md.
    Bench(bench::Args),
    /// Everything at once on the embedded data (FlyingShapes + datasets/samples): fog, SGM,
    /// DCP+SGM, the shipped CFDNet; writes a report (the README's first command).
    Demo(bench::DemoArgs),
    /// Speed experiments: fog synthesis, scoring, SGM, the networks, against numpy / OpenCV /
    /// PyTorch (sizes WxH).
    Speed(speed::Args),
    // The speed experiments' old names, hidden, for one release (sizes HxW, as they were).
    #[command(hide = true)]
    BenchSynth(bench_synth::Args),
    #[command(hide = true)]
    BenchEval(bench_eval::Args),
    #[command(hide = true)]
    BenchNet(bench_net::Args),
    #[command(hide = true)]
    BenchDehaze(bench_dehaze::Args),
    #[command(hide = true)]
    BenchCfdnet(bench_cfdnet::Args),
    #[command(hide = true)]
    BenchJoint(bench_joint::Args),
    #[command(hide = true)]
    BenchSgm(bench_sgm::Args),
}

/// A summary table's format (`--format`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableFormat {
    /// Markdown.
    Md,
    Csv,
    Latex,
}

impl TableFormat {
    /// The name the metrics crate's tables take.
    pub fn name(self) -> &'static str {
        match self {
            TableFormat::Md => "md",
            TableFormat::Csv => "csv",
            TableFormat::Latex => "latex",
        }
    }
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CpuConvArg {
    Burn,
    WinogradF2,
    WinogradF4,
}

impl From<CpuConvArg> for netcore::conv::CpuConv {
    fn from(a: CpuConvArg) -> Self {
        match a {
            CpuConvArg::Burn => Self::Burn,
            CpuConvArg::WinogradF2 => Self::WinogradF2,
            CpuConvArg::WinogradF4 => Self::WinogradF4,
        }
    }
}

/// Prints a speed experiment's report: its warnings on standard error, then each table under
/// its caption.
pub fn print_report(report: &::speed::report::Report) {
    for w in &report.warnings {
        eprintln!("{w}");
    }
    for t in &report.tables {
        println!("{}\n", t.caption);
        println!("{}", t.markdown());
    }
}

/// Prints a speed experiment's table under its caption, each row as soon as it is measured.
pub fn print_streamed(t: ::speed::report::Streamed) -> anyhow::Result<()> {
    println!("{}\n", t.caption);
    println!("{}", t.markdown_header());
    for row in t.rows {
        println!("{}", ::speed::report::Streamed::markdown_row(&row?));
    }
    Ok(())
}

/// The most worker threads a command starts: past this, start-up alone takes seconds to
/// minutes (it grows faster than linearly) and nothing runs faster.
pub const MAX_THREADS: usize = 1024;

/// A thread count from the command line: 1 ..= [`MAX_THREADS`].
pub fn check_threads(flag: &str, n: usize) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=MAX_THREADS).contains(&n),
        "{flag} {n}: give 1 to {MAX_THREADS} threads (this machine has {})",
        std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
    );
    Ok(())
}

pub fn run(cli: Cli) -> anyhow::Result<()> {
    netcore::conv::set_cpu_conv(cli.cpu_conv.into());
    if let Some(n) = cli.threads {
        check_threads("--threads", n)?;
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| anyhow::anyhow!("cannot start {n} threads: {e}"))?;
    }
    match cli.command {
        Command::Generate(a) => generate::run(a),
        Command::Info(a) => info::run(a),
        Command::Convert(a) => convert::run(a),
        Command::Fog(a) => fog::run(*a),
        Command::Synth(a) => synth::run(*a),
        Command::Densify(a) => densify::run(a),
        Command::FitFog(a) => fit_fog::run(a),
        Command::Eval(a) => eval::run(*a),
        Command::Predict(a) => predict::run(*a),
        Command::Dehaze(a) => dehaze::run(a),
        Command::Train(a) => train::run(a),
        Command::Adapt(a) => adapt::run(*a),
        Command::Export(a) => export::run(a),
        Command::ConvertWeights(a) => convert_weights::run(a),
        Command::Models => {
            for (name, what) in ::models::describe() {
                println!("{name}\n    {what}");
            }
            println!("\nShipped weights (the name alone selects them):");
            for s in assets::SHIPPED {
                println!("{}\n    {} ({})", s.spec, s.what, s.file);
            }
            Ok(())
        }
        Command::Viz(a) => viz::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Demo(a) => bench::demo(a),
        Command::Speed(a) => speed::run(a.experiment, speed::SizeOrder::WidthHeight),
        Command::BenchSynth(a) => speed::run_deprecated(speed::Experiment::Synth(a)),
        Command::BenchEval(a) => speed::run_deprecated(speed::Experiment::Eval(a)),
        Command::BenchSgm(a) => speed::run_deprecated(speed::Experiment::Sgm(a)),
        Command::BenchNet(a) => speed::run_deprecated(speed::Experiment::Net(a)),
        Command::BenchDehaze(a) => speed::run_deprecated(speed::Experiment::Dehaze(a)),
        Command::BenchCfdnet(a) => speed::run_deprecated(speed::Experiment::Cfdnet(a)),
        Command::BenchJoint(a) => speed::run_deprecated(speed::Experiment::Joint(a)),
    }
}

/// Parses `WxH` (e.g. `320x192`).
pub fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size {s:?} must be WIDTHxHEIGHT, e.g. 320x192"))?;
    let w: usize = w
        .trim()
        .parse()
        .map_err(|_| format!("bad width in {s:?}"))?;
    let h: usize = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height in {s:?}"))?;
    if w == 0 || h == 0 {
        return Err(format!("size {s:?} must be positive"));
    }
    Ok((w, h))
}
