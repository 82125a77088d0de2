//! `snn4hrl pretrain` and `snn4hrl train`: TRPO on a task (pretrain: the pre-training task with
//! a flat or SNN policy; train: a flat policy on any task), with outputs in a run directory:
//! `params.json`, `progress.csv`, `checkpoint.json` (after every iteration), `visitation.png`.
//!
//! `--resume DIR` continues an interrupted run: the configuration comes from `DIR/params.json`,
//! the state from `DIR/checkpoint.json` (parameters, baseline, iteration, counters — the random
//! streams are derived from (seed, iteration, path), so nothing else is needed), and
//! `progress.csv` is cut back to the checkpoint's iteration. The continued run reaches bitwise
//! the same policy and rows as an uninterrupted one.

use std::path::{Path, PathBuf};

use anyhow::Result;
use snn4hrl_algo::Trainer;
use snn4hrl_envs::TaskEnv;
use snn4hrl_nn::GaussianPolicy;

use crate::checkpoint::Shape;
use crate::commands::run_loop::{RunArgs, configure, create_run, drive, ended_label, load_state, restore};
use crate::config::{ExperimentConfig, Resolved, RunParams};
use crate::error::InputError;
use crate::lock::DirLock;
use crate::resources;
use crate::resources::BatchShape;
use crate::run_dir::{self, CsvLog};
use crate::{progress, setup};

/// Which subcommand is running: the same loop serves both.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// `snn4hrl pretrain`: the pre-training task, flat or SNN policy.
    Pretrain,
    /// `snn4hrl train`: a flat Gaussian policy on any task.
    Train,
}

impl Mode {
    /// The subcommand's name.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Pretrain => "pretrain",
            Mode::Train => "train",
        }
    }

    fn check(self, config: &crate::config::ExperimentConfig) -> Result<(), InputError> {
        match self {
            Mode::Pretrain if config.task != "pretrain" => Err(InputError::new(format!(
                "`pretrain` runs the pre-training task; task `{}` is trained with `snn4hrl train`",
                config.task
            ))),
            Mode::Train if config.integration != "none" => Err(InputError::new(
                "`train` trains a flat Gaussian policy (integration none); SNNs are pre-trained with `snn4hrl pretrain`",
            )),
            _ if config.switch_time != 0 => Err(InputError::new(format!(
                "switch_time = {} makes a hierarchy; train it with `snn4hrl hier --skills DIR`",
                config.switch_time
            ))),
            _ => Ok(()),
        }
    }
}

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

impl Args {
    /// A fresh run of `preset` with `seed` into `out` (for `multipolicy`).
    pub fn fresh(
        preset: &str,
        seed: u64,
        set: Vec<String>,
        out: PathBuf,
        threads: Option<usize>,
        visit_rollouts: usize,
    ) -> Self {
        Args {
            preset: Some(preset.into()),
            resume: None,
            run: RunArgs { seed: Some(seed), set, threads, out: Some(out), force: false },
            visit_rollouts,
        }
    }

    /// Resuming the run in `dir` (for `multipolicy`).
    pub fn resume(dir: PathBuf, threads: Option<usize>, visit_rollouts: usize) -> Self {
        Args {
            preset: None,
            resume: Some(dir),
            run: RunArgs { seed: None, set: Vec::new(), threads, out: None, force: false },
            visit_rollouts,
        }
    }
}

/// Runs `snn4hrl pretrain`.
pub fn run(args: Args, mode: Mode) -> Result<()> {
    let threads = resources::threads(args.run.threads)?;
    let (params, dir, mut trainer, mut log, time_offset, _lock) = match &args.resume {
        Some(dir) => resume(dir, threads, mode, args.visit_rollouts)?,
        None => start(&args, threads, mode)?,
    };
    let config = params.config.clone();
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
        threads,
        dir.display()
    );
    let shape = Shape::from(trainer.policy.spec());
    let label = ended_label(&config.task, &config.robot);
    let columns = progress::Columns::new(&config, config.num_skills);
    drive(
        &mut trainer,
        &shape,
        &config.robot,
        &dir,
        &mut log,
        &columns,
        time_offset,
        config.n_iterations as u64,
        label,
        &format!("snn4hrl {} --resume {}", mode.name(), dir.display()),
    )?;
    eprintln!("drawing the visitation plot");
    let report = crate::commands::visit::analyse(
        &dir,
        args.visit_rollouts,
        config.max_path_length,
        threads,
        &dir.join("visitation.png"),
    )?;
    report.print();
    println!("visitation plot: {}", dir.join("visitation.png").display());
    Ok(())
}

type Started = (RunParams, PathBuf, Trainer<TaskEnv>, CsvLog, f64, DirLock);

/// A fresh run: resolve the configuration, create the directory, write params.json.
fn start(args: &Args, threads: usize, mode: Mode) -> Result<Started> {
    let (preset, config, resolved) =
        configure(args.preset.as_deref().expect("clap requires --preset without --resume"), &args.run)?;
    mode.check(&config)?;
    check_memory(&resolved, threads, args.visit_rollouts)?;
    let trainer = setup::trainer(&resolved, threads)?;
    let params = RunParams { preset, snn4hrl_version: env!("CARGO_PKG_VERSION").into(), config, skills: None };
    let (dir, log, lock) =
        create_run(&args.run, &params, &progress::Columns::new(&params.config, params.config.num_skills).header())?;
    Ok((params, dir, trainer, log, 0.0, lock))
}

/// Continue the run in `dir` from its checkpoint (or from scratch if none was written yet).
fn resume(dir: &Path, threads: usize, mode: Mode, visit_rollouts: usize) -> Result<Started> {
    let lock = run_dir::lock_existing(dir)?;
    let params = RunParams::load(dir)?;
    mode.check(&params.config)?;
    let resolved = params.config.resolve()?;
    check_memory(&resolved, threads, visit_rollouts)?;
    let mut trainer = setup::trainer(&resolved, threads)?;
    let header = progress::Columns::new(&params.config, params.config.num_skills).header();
    let ck_path = dir.join("checkpoint.json");
    let csv = dir.join("progress.csv");
    if !ck_path.exists() {
        // Killed before the first checkpoint: start over in the same directory.
        let log = CsvLog::create(&csv, &header)?;
        return Ok((params, dir.to_path_buf(), trainer, log, 0.0, lock));
    }
    let shape = Shape::from(trainer.policy.spec());
    let (log, offset) = restore(&mut trainer, &shape, &params.config.robot, dir, &header)?;
    Ok((params, dir.to_path_buf(), trainer, log, offset, lock))
}

/// The trainer of the finished (or interrupted) run in `dir`, in its checkpoint's state, with
/// its configuration changed by `adjust` (the physics, the batch) and `threads` workers; reads
/// `dir` and writes nothing (what `snn4hrl bench` continues to time the real workload).
pub(crate) fn trained(
    dir: &Path,
    threads: usize,
    adjust: impl FnOnce(&mut ExperimentConfig),
) -> Result<(RunParams, Trainer<TaskEnv>)> {
    let mut params = RunParams::load(dir)?;
    adjust(&mut params.config);
    let resolved = params.config.resolve()?;
    let mut trainer = setup::trainer(&resolved, threads)?;
    let shape = Shape::from(trainer.policy.spec());
    load_state(&mut trainer, &shape, &params.config.robot, dir)?;
    Ok((params, trainer))
}

/// Refuses a run whose batch, or whose final visitation plot, would not fit in memory.
fn check_memory(resolved: &Resolved, threads: usize, visit_rollouts: usize) -> Result<(), InputError> {
    BatchShape {
        batch_steps: resolved.trainer.batch_size,
        max_path: resolved.trainer.max_path_length,
        threads,
        lanes: resolved.task.lanes(),
        obs_dim: resolved.policy.obs_dim,
        hidden: &resolved.policy.hidden,
        latents: resolved.policy.latent_dim,
        params: GaussianPolicy::new(resolved.policy.clone()).param_count(),
        visit_steps: visit_rollouts.saturating_mul(resolved.trainer.max_path_length),
    }
    .check()
}
