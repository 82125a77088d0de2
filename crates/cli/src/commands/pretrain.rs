//! `snn4hrl pretrain` and `snn4hrl train`: TRPO on a task (pretrain: the pre-training task with
//! a flat or SNN policy; train: a flat policy on any task), with outputs in a run directory:
//! `params.json`, `progress.csv`, `checkpoint.json` (after every iteration), `visitation.png`.
//!
//! `--resume DIR` continues an interrupted run: the configuration comes from `DIR/params.json`,
//! the state from `DIR/checkpoint.json` (parameters, baseline, iteration, counters — the random
//! streams are derived from (seed, iteration, path), so nothing else is needed), and
//! `progress.csv` is cut back to the checkpoint's iteration. The continued run reaches bitwise
//! the same policy and rows as an uninterrupted one.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use snn4hrl_algo::Trainer;
use snn4hrl_algo::baseline::LinearFeatureBaseline;
use snn4hrl_envs::TaskEnv;

use crate::checkpoint::Checkpoint;
use crate::config::RunParams;
use crate::error::InputError;
use crate::run_dir::{self, CsvLog, write_atomic};
use crate::{presets, progress, setup};

/// Which subcommand is running: the same loop serves both.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// `snn4hrl pretrain`: the pre-training task, flat or SNN policy.
    Pretrain,
    /// `snn4hrl train`: a flat Gaussian policy on any task.
    Train,
}

impl Mode {
    fn check(self, config: &crate::config::ExperimentConfig) -> Result<(), InputError> {
        match self {
            Mode::Pretrain if config.task != "pretrain" => Err(InputError::new(format!(
                "`pretrain` runs the pre-training task; task `{}` is trained with `snn4hrl train`",
                config.task
            ))),
            Mode::Train if config.integration != "none" => Err(InputError::new(
                "`train` trains a flat Gaussian policy (integration none); SNNs are pre-trained with `snn4hrl pretrain`",
            )),
            _ => Ok(()),
        }
    }
}

/// A run stops after this many consecutive iterations rejected for non-finite values.
pub const MAX_CONSECUTIVE_NONFINITE: u32 = 5;

/// Arguments of `snn4hrl pretrain`.
#[derive(clap::Args)]
pub struct Args {
    /// Preset to start from (`snn4hrl presets` lists them).
    #[arg(long, required_unless_present = "resume")]
    pub preset: Option<String>,
    /// Continue the interrupted run in this directory (takes its configuration from params.json).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["preset", "seed", "set", "out", "force"])]
    pub resume: Option<PathBuf>,
    /// Run seed (overrides the preset's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override a configuration value, e.g. `--set batch_size=10000` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Worker threads (default: all cores). Results are identical for any value.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run directory (default: runs/PRESET-seedSEED).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing non-empty run directory.
    #[arg(long)]
    pub force: bool,
    /// Rollouts of the final visitation plot.
    #[arg(long, default_value_t = 100)]
    pub visit_rollouts: usize,
}

/// Runs `snn4hrl pretrain`.
pub fn run(args: Args, mode: Mode) -> Result<()> {
    let threads = setup::threads(args.threads)?;
    let (params, dir, mut trainer, mut log, time_offset) = match &args.resume {
        Some(dir) => resume(dir, threads, mode)?,
        None => start(&args, threads, mode)?,
    };
    let config = params.config.clone();
    eprintln!(
        "{} {} (seed {}): {} × {} policy, K = {}, α_H = {}, batch {}, {} iterations, {} threads → {}",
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
    let bar = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new(config.n_iterations as u64);
        b.set_style(
            ProgressStyle::with_template("{bar:30} itr {pos}/{len} | {msg} | {elapsed_precise} ETA {eta}")
                .expect("valid template"),
        );
        Some(b)
    } else {
        None
    };
    let start = Instant::now();
    let n_iter = config.n_iterations as u64;
    if let Some(b) = &bar {
        b.set_position(trainer.iteration);
    }
    let mut consecutive_nonfinite = 0;
    let (iteration_at_start, steps_at_start) = (trainer.iteration, trainer.env_steps);
    while trainer.iteration < n_iter {
        let stats = trainer.iterate();
        let elapsed = time_offset + start.elapsed().as_secs_f64();
        log.append(&progress::row(&stats, elapsed))?;
        Checkpoint::new(
            &config.robot,
            trainer.policy.spec(),
            trainer.iteration,
            trainer.env_steps,
            trainer.nonfinite_updates,
            &trainer.params,
            trainer.baseline.weights(),
        )
        .save(&dir.join("checkpoint.json"))?;
        if stats.nonfinite {
            consecutive_nonfinite += 1;
            let warning = format!(
                "warning: iteration {}: non-finite observation, reward, advantage, gradient or step; update rejected, parameters kept ({} so far)",
                stats.iteration, trainer.nonfinite_updates
            );
            match &bar {
                Some(b) => b.println(warning),
                None => eprintln!("{warning}"),
            }
            if consecutive_nonfinite >= MAX_CONSECUTIVE_NONFINITE {
                anyhow::bail!(
                    "training diverged: {consecutive_nonfinite} consecutive iterations with non-finite values (last good policy kept in {})",
                    dir.join("checkpoint.json").display()
                );
            }
        } else {
            consecutive_nonfinite = 0;
        }
        let sps = (stats.env_steps - steps_at_start) as f64 / (elapsed - time_offset);
        let msg = format!(
            "{:.0} steps/s | TrueAvgReturn {:.3} | AvgReturn {:.3} | KL {:.4} | I(Z;C) {:.3}",
            sps, stats.true_average_return, stats.average_return, stats.trpo.mean_kl, stats.mutual_information
        );
        match &bar {
            Some(b) => {
                b.set_position(trainer.iteration);
                b.set_message(msg);
            }
            None => {
                let done = (trainer.iteration - iteration_at_start) as f64;
                let eta = (n_iter - trainer.iteration) as f64 * (elapsed - time_offset) / done;
                eprintln!("itr {:>4}/{} | {msg} | ETA {:.0}s", stats.iteration, n_iter, eta);
            }
        }
    }
    if let Some(b) = bar {
        b.finish();
    }
    eprintln!("training done ({:.1}s this session); drawing the visitation plot", start.elapsed().as_secs_f64());
    let report = crate::commands::visit::analyse(&dir, args.visit_rollouts, config.max_path_length, threads, &dir.join("visitation.png"))?;
    report.print();
    println!("visitation plot: {}", dir.join("visitation.png").display());
    Ok(())
}

type Started = (RunParams, PathBuf, Trainer<TaskEnv>, CsvLog, f64);

/// A fresh run: resolve the configuration, create the directory, write params.json.
fn start(args: &Args, threads: usize, mode: Mode) -> Result<Started> {
    let preset = presets::find(args.preset.as_deref().expect("clap requires --preset without --resume"))?;
    let mut config = preset.config;
    if let Some(seed) = args.seed {
        config.seed = seed;
    }
    for s in &args.set {
        config.set(s)?;
    }
    let resolved = config.resolve()?;
    mode.check(&config)?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("runs/{}-seed{}", preset.name, config.seed)));
    let trainer = setup::trainer(&resolved, threads)?;
    let dir = run_dir::create(&out, args.force)?;
    let params = RunParams { preset: preset.name.clone(), snn4hrl_version: env!("CARGO_PKG_VERSION").into(), config: config.clone() };
    write_atomic(&dir.join("params.json"), serde_json::to_string_pretty(&params)?.as_bytes())?;
    let log = CsvLog::create(&dir.join("progress.csv"), &progress::header(config.num_skills))?;
    Ok((params, dir, trainer, log, 0.0))
}

/// Continue the run in `dir` from its checkpoint (or from scratch if none was written yet).
fn resume(dir: &Path, threads: usize, mode: Mode) -> Result<Started> {
    let params = RunParams::load(dir)?;
    mode.check(&params.config)?;
    let resolved = params.config.resolve()?;
    let mut trainer = setup::trainer(&resolved, threads)?;
    let header = progress::header(params.config.num_skills);
    let ck_path = dir.join("checkpoint.json");
    let csv = dir.join("progress.csv");
    if !ck_path.exists() {
        // Killed before the first checkpoint: start over in the same directory.
        let log = CsvLog::create(&csv, &header)?;
        return Ok((params, dir.to_path_buf(), trainer, log, 0.0));
    }
    let ck = Checkpoint::load(&ck_path, &params.config.robot, trainer.policy.spec(), trainer.policy.param_count())?;
    trainer.params = ck.params;
    trainer.baseline = LinearFeatureBaseline::with_weights(trainer.policy.spec().obs_dim, ck.baseline);
    trainer.iteration = ck.iterations_done;
    trainer.env_steps = ck.env_steps;
    trainer.nonfinite_updates = ck.nonfinite_updates;
    let rows = usize::try_from(ck.iterations_done).map_err(|_| InputError::new("checkpoint iteration out of range"))?;
    let (log, last) = CsvLog::resume(&csv, &header, rows)?;
    let time_col = header.iter().position(|h| h == "Time").expect("Time column");
    let offset = last.and_then(|r| r.get(time_col).and_then(|t| t.parse().ok())).unwrap_or(0.0);
    eprintln!("resuming {} at iteration {} ({} env steps so far)", dir.display(), trainer.iteration, trainer.env_steps);
    Ok((params, dir.to_path_buf(), trainer, log, offset))
}
