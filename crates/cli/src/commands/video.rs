//! `snn4hrl video RUN`: an MP4 of what a run learned ([`snn4hrl::video`]): an SNN's latents one
//! after the other, a Multi-policy set's members, or one rollout of a hierarchy's manager, each
//! with its caption.

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl::video::{Request, record};

/// Arguments of `snn4hrl video`.
#[derive(clap::Args)]
pub struct Args {
    /// A run directory (`pretrain`, `train` or `hier`) or a Multi-policy skill set.
    pub run_dir: PathBuf,
    /// Film only this latent of an SNN (or member of a skill set).
    #[arg(long, conflicts_with = "all")]
    pub latent: Option<usize>,
    /// Film every latent (the default).
    #[arg(long)]
    pub all: bool,
    /// Robot steps per clip (default: the run's path length).
    #[arg(long)]
    pub steps: Option<usize>,
    /// A frame every N robot steps (default 1; a hierarchy: at most 750 frames).
    #[arg(long, value_name = "N")]
    pub every: Option<usize>,
    /// Frame width (even, at most 640).
    #[arg(long, default_value_t = 480)]
    pub width: usize,
    /// Frame height (even, at most 480).
    #[arg(long, default_value_t = 480)]
    pub height: usize,
    /// Seed of the start states (and of a manager's choices).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output MP4 (default: RUN_DIR/video.mp4).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `snn4hrl video`.
pub fn run(args: Args) -> Result<()> {
    let out = args.out.clone().unwrap_or_else(|| args.run_dir.join("video.mp4"));
    let request = Request {
        latent: args.latent,
        steps: args.steps,
        every: args.every,
        width: args.width,
        height: args.height,
        seed: args.seed,
    };
    println!("{}", record(&args.run_dir, &request, &out)?);
    Ok(())
}
