//! The part every training command shares: the common arguments, the configuration from a
//! preset, a fresh run directory; run iterations, log a row, checkpoint, guard against
//! non-finite updates, show progress; and put a trainer back in the state of a checkpoint.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use snn4hrl_algo::Trainer;
use snn4hrl_algo::baseline::LinearFeatureBaseline;
use snn4hrl_algo::trainable::TrainablePolicy;
use snn4hrl_core::Env;

use crate::checkpoint::{Checkpoint, Shape};
use crate::config::{ExperimentConfig, Resolved, RunParams};
use crate::error::InputError;
use crate::lock::DirLock;
use crate::run_dir::{self, CsvLog, write_atomic};
use crate::tensorboard::EventWriter;
use crate::{presets, progress, stop};

/// Arguments every training command takes.
#[derive(clap::Args)]
pub struct RunArgs {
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
}

/// The configuration of `preset` after `--seed` and `--set`, checked: (preset name, config,
/// typed pieces).
pub fn configure(preset: &str, run: &RunArgs) -> Result<(String, ExperimentConfig, Resolved)> {
    let preset = presets::find(preset)?;
    let mut config = preset.config;
    if let Some(seed) = run.seed {
        config.seed = seed;
    }
    for s in &run.set {
        config.set(s)?;
    }
    let resolved = config.resolve()?;
    Ok((preset.name, config, resolved))
}

/// The run directory of a fresh run: `--out`, or runs/PRESET-seedSEED.
pub fn run_dir_of(run: &RunArgs, preset: &str, seed: u64) -> PathBuf {
    run.out.clone().unwrap_or_else(|| PathBuf::from(format!("runs/{preset}-seed{seed}")))
}

/// Creates and locks the run directory (`--out`, or runs/PRESET-seedSEED), writes params.json
/// and the header of progress.csv. The directory is this process's while the lock lives.
pub fn create_run(run: &RunArgs, params: &RunParams, header: &[String]) -> Result<(PathBuf, CsvLog, DirLock)> {
    let dir = run_dir_of(run, &params.preset, params.config.seed);
    let lock = run_dir::create(&dir, run.force)?;
    write_atomic(&dir.join("params.json"), serde_json::to_string_pretty(params)?.as_bytes())?;
    let log = CsvLog::create(&dir.join("progress.csv"), header)?;
    Ok((dir, log, lock))
}

/// A run stops after this many consecutive iterations rejected for non-finite values.
pub const MAX_CONSECUTIVE_NONFINITE: u32 = 5;

/// Runs `trainer` up to `n_iter` iterations: after each, one `progress.csv` row and an atomic
/// `checkpoint.json`. On SIGINT or SIGTERM it stops before the next iteration with
/// [`Stopped`](crate::stop::Stopped), which names `resume`, the command that continues the run.
/// `time_offset` is the wall time of the run's earlier sessions; the progress
/// line shows the fraction of paths that ended by themselves under `ended_label` (tasks that can
/// end: "success" in mazes, "fell" for the Ant's pre-training), else the MI estimate.
pub fn drive<E: Env, P: TrainablePolicy>(
    trainer: &mut Trainer<E, P>,
    shape: &Shape,
    robot: &str,
    dir: &Path,
    log: &mut CsvLog,
    columns: &progress::Columns,
    time_offset: f64,
    n_iter: u64,
    ended_label: Option<&str>,
    resume: &str,
) -> Result<()> {
    stop::on_signal("after the current iteration");
    let bar = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new(n_iter);
        b.set_style(
            ProgressStyle::with_template("{bar:30} itr {pos}/{len} | {msg} | {elapsed_precise} ETA {eta}")
                .expect("valid template"),
        );
        b.set_position(trainer.iteration);
        Some(b)
    } else {
        None
    };
    let start = Instant::now();
    let mut consecutive_nonfinite = 0;
    let (iteration_at_start, steps_at_start) = (trainer.iteration, trainer.env_steps);
    // TensorBoard's copy of the rows, in a file of this session's own (opened at its first row).
    let (header, mut events) = (columns.header(), None::<EventWriter>);
    while trainer.iteration < n_iter {
        let stopped = stop::check(|| format!("after iteration {}", trainer.iteration), || resume.to_string());
        if let Err(stopped) = stopped {
            if let Some(b) = &bar {
                b.abandon();
            }
            return Err(stopped.into());
        }
        let stats = trainer.iterate();
        let elapsed = time_offset + start.elapsed().as_secs_f64();
        // Counted as the stop message counts: iterations done (`stats.iteration` is 0-based).
        let unsaved = || {
            format!(
                "iteration {} was not saved (the run is whole after iteration {}; continue with: {resume})",
                stats.iteration + 1,
                stats.iteration
            )
        };
        let row = columns.row(&stats, elapsed);
        log.append(&row).with_context(unsaved)?;
        let events = match &mut events {
            Some(events) => events,
            None => events.insert(EventWriter::create(dir).with_context(unsaved)?),
        };
        events.row(&header, &row).with_context(unsaved)?;
        Checkpoint::new(
            robot,
            shape,
            trainer.iteration,
            trainer.env_steps,
            trainer.nonfinite_updates,
            &trainer.params,
            trainer.baseline.weights(),
        )
        .save(&dir.join("checkpoint.json"))
        .with_context(unsaved)?;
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
        let task = match ended_label {
            _ if columns.objects => {
                format!("apples {:.2} bombs {:.2}", stats.average_caught[0], stats.average_caught[1])
            }
            Some(label) => format!("{label} {:.2}", stats.success_rate),
            None => format!("I(Z;C) {:.3}", stats.mutual_information),
        };
        let msg = format!(
            "{:.0} steps/s | TrueAvgReturn {:.3} | AvgReturn {:.3} | KL {:.4} | {task}",
            sps, stats.true_average_return, stats.average_return, stats.trpo.mean_kl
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
    eprintln!("training done ({:.1}s this session)", start.elapsed().as_secs_f64());
    Ok(())
}

/// Puts `trainer` in the state of `dir/checkpoint.json` and reopens `dir/progress.csv` cut back
/// to the checkpoint's iteration. Returns the log and the wall time already spent.
pub fn restore<E: Env, P: TrainablePolicy>(
    trainer: &mut Trainer<E, P>,
    shape: &Shape,
    robot: &str,
    dir: &Path,
    header: &[String],
) -> Result<(CsvLog, f64)> {
    load_state(trainer, shape, robot, dir)?;
    let rows = usize::try_from(trainer.iteration).map_err(|_| InputError::new("checkpoint iteration out of range"))?;
    let (log, last) = CsvLog::resume(&dir.join("progress.csv"), header, rows)?;
    let time_col = header.iter().position(|h| h == "Time").expect("Time column");
    let offset = last.and_then(|r| r.get(time_col).and_then(|t| t.parse().ok())).unwrap_or(0.0);
    eprintln!("resuming {} at iteration {} ({} env steps so far)", dir.display(), trainer.iteration, trainer.env_steps);
    Ok((log, offset))
}

/// Puts `trainer` in the state of `dir/checkpoint.json` (parameters, baseline, iteration,
/// counters), touching nothing in `dir`.
pub fn load_state<E: Env, P: TrainablePolicy>(
    trainer: &mut Trainer<E, P>,
    shape: &Shape,
    robot: &str,
    dir: &Path,
) -> Result<(), InputError> {
    let ck = Checkpoint::load(&dir.join("checkpoint.json"), robot, shape, trainer.policy.param_count())?;
    trainer.params = ck.params;
    trainer.baseline = LinearFeatureBaseline::with_weights(trainer.policy.obs_dim(), ck.baseline);
    trainer.iteration = ck.iterations_done;
    trainer.env_steps = ck.env_steps;
    trainer.nonfinite_updates = ck.nonfinite_updates;
    Ok(())
}

/// What the progress line calls a path that ended by itself in `task` for `robot`.
pub fn ended_label(task: &str, robot: &str) -> Option<&'static str> {
    match task {
        t if t.starts_with("maze") => Some("success"),
        "gather" => Some("ended"),
        _ if robot == "ant" => Some("fell"),
        _ => None,
    }
}
