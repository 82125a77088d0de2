//! `snn4hrl pretrain` and `snn4hrl train`: TRPO on a task (pretrain: the pre-training task with
//! a flat or SNN policy; train: a flat policy on any task), with outputs in a run directory:
//! `params.json`, `progress.csv`, `checkpoint.json` (after every iteration), `tb/`,
//! `visitation.png` ([`snn4hrl::train::Run`]).
//!
//! `--resume DIR` continues an interrupted run: the configuration comes from `DIR/params.json`,
//! the state from `DIR/checkpoint.json` (parameters, baseline, iteration, counters — the random
//! streams are derived from (seed, iteration, path), so nothing else is needed), and
//! `progress.csv` is cut back to the checkpoint's iteration. The continued run reaches bitwise
//! the same policy and rows as an uninterrupted one.

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl::train::{Kind, Run};

use crate::commands::training::{RunArgs, announce, drive, finish, options};

/// Arguments of `snn4hrl pretrain`.
#[derive(clap::Args)]
pub struct Args {
    /// Preset to start from (`snn4hrl presets` lists them).
    #[arg(long, required_unless_present = "resume")]
    pub preset: Option<String>,
    /// Continue the interrupted run in this directory (takes its configuration from params.json).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["preset", "seed", "set", "out", "force"])]
    pub resume: Option<PathBuf>,
    /// Seed, overrides, threads, output directory.
    #[command(flatten)]
    pub run: RunArgs,
    /// Rollouts of the final visitation plot.
    #[arg(long, default_value_t = 100)]
    pub visit_rollouts: usize,
}

/// Runs `snn4hrl pretrain` (`kind` Pretrain) or `snn4hrl train` (`kind` Train).
pub fn run(args: Args, kind: Kind) -> Result<()> {
    let options = options(args.run.threads, args.visit_rollouts);
    let mut run = match &args.resume {
        Some(dir) => Run::resume(kind, dir, &options)?,
        None => {
            let spec = args.run.spec(args.preset.as_deref().expect("clap requires --preset without --resume"))?;
            let dir = args.run.dir(&spec);
            Run::create(kind, spec, &dir, args.run.force, &options)?
        }
    };
    announce(&run);
    let (params, config) = (run.params(), &run.params().config);
    eprintln!(
        "{} {} (seed {}): {} × {} policy, K = {}, α_H = {}, batch {}, {} iterations, {} thread(s) → {}",
        config.task,
        params.preset,
        config.seed,
        config.integration,
        config.hidden_sizes.iter().map(|h| h.to_string()).collect::<Vec<_>>().join("×"),
        config.num_skills,
        config.mi_bonus_coef,
        config.batch_size,
        config.n_iterations,
        run.threads(),
        run.dir().display()
    );
    drive(&mut run)?;
    finish(&mut run)
}
