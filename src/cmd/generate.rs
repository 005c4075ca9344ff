//! `fogbench generate flyingshapes`.

use anyhow::Context;
use clap::{Parser, Subcommand};
use flyingshapes::photo::PhotoBank;
use flyingshapes::realism::Realism;
use flyingshapes::scene::{SceneConfig, SceneKind};
use std::path::PathBuf;

#[derive(Parser, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(Subcommand, Debug)]
pub enum What {
    /// Rectified stereo scenes with exact left and right disparity, occlusion masks and
    /// calib.txt: floating shapes, streets or rooms, textured procedurally or with crops of
    /// your photos, optionally with camera effects. Same settings give byte-identical files; an
    /// interrupted run resumes.
    Flyingshapes {
        /// Output folder (created; must be empty or an earlier set with the same settings).
        #[arg(long)]
        out: PathBuf,
        /// Number of scenes.
        #[arg(long, default_value_t = 16)]
        count: usize,
        /// Image size WIDTHxHEIGHT.
        #[arg(long, default_value = "320x192", value_parser = super::parse_size)]
        size: (usize, usize),
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Largest object disparity in pixels (default: width / 5).
        #[arg(long)]
        max_disp: Option<f64>,
        /// Sky at infinite depth (disparity 0) instead of a far background plane (shapes).
        #[arg(long)]
        sky: bool,
        /// Scene kinds to mix, comma-separated: shapes (floating planes and discs), street
        /// (road, facades, cars, poles; KITTI's disparities), indoor (floor, walls, boxes;
        /// Middlebury's depth range).
        #[arg(long, value_delimiter = ',', default_value = "shapes")]
        kinds: Vec<String>,
        /// Folder of photographs (PNG/JPEG/WebP, searched recursively) whose crops texture the
        /// surfaces; its files' SHA-256 goes into flyingshapes.json.
        #[arg(long)]
        textures: Option<PathBuf>,
        /// With --textures: the chance a surface takes a photo rather than a pattern.
        #[arg(long, default_value_t = 0.8)]
        photo_share: f64,
        /// Camera baseline in metres (KITTI: 0.54); streets and rooms scale with it.
        #[arg(long, default_value_t = 0.2)]
        baseline: f64,
        /// Camera effects: `camera` (a preset), `off`, or KEY=VALUE,… with keys defocus,
        /// motion, noise, exposure, white_balance, vignette, jpeg, probability.
        #[arg(long, default_value = "off")]
        realism: String,
    },
}

pub fn run(a: Args) -> anyhow::Result<()> {
    match a.what {
        What::Flyingshapes {
            out,
            count,
            size,
            seed,
            max_disp,
            sky,
            kinds,
            textures,
            photo_share,
            baseline,
            realism,
        } => {
            let mut cfg = SceneConfig::for_size(size.0, size.1);
            cfg.kinds = kinds
                .iter()
                .map(|k| {
                    SceneKind::parse(k.trim()).ok_or_else(|| {
                        anyhow::anyhow!(
                            "--kinds: {k:?} is not a scene kind (shapes, street, indoor)"
                        )
                    })
                })
                .collect::<anyhow::Result<_>>()?;
            cfg.baseline = baseline;
            cfg.photo_share = photo_share;
            cfg.realism = Realism::parse(&realism).map_err(|e| anyhow::anyhow!("--{e}"))?;
            if let Some(dir) = &textures {
                let bank = PhotoBank::load(dir)?;
                cfg.textures = Some(bank.source());
            }
            if let Some(d) = max_disp {
                anyhow::ensure!(
                    d > 0.0 && d < size.0 as f64,
                    "--max-disp must be in (0, width)"
                );
                cfg.max_disp = d;
            }
            cfg.sky = sky;
            let pb = super::progress::bar(count as u64, "generate");
            flyingshapes::write_dataset(&out, &cfg, seed, count, &|| pb.inc(1))
                .with_context(|| format!("generating FlyingShapes into {}", out.display()))?;
            pb.finish_and_clear();
            println!(
                "wrote {count} FlyingShapes scenes ({}x{}, seed {seed}) to {}",
                size.0,
                size.1,
                out.display()
            );
            Ok(())
        }
    }
}
