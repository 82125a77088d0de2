//! Putting a trainer back in the state of its run's checkpoint, and reopening the run's log at
//! the same iteration.

use std::path::Path;

use anyhow::Result;
use snn4hrl_algo::Trainer;
use snn4hrl_algo::baseline::LinearFeatureBaseline;
use snn4hrl_algo::fine_tune::FineTuner;
use snn4hrl_algo::trainable::TrainablePolicy;
use snn4hrl_core::Env;

use crate::checkpoint::{Checkpoint, Shape};
use crate::error::InputError;
use crate::run_dir::CsvLog;

/// Where a resumed run's log stands.
pub(crate) struct Restored {
    /// `progress.csv`, open for the next row.
    pub log: CsvLog,
    /// Wall time of the earlier sessions, seconds.
    pub time_offset: f64,
    /// Whether a checkpoint was restored (else the run starts over).
    pub resumed: bool,
}

/// Puts `trainer` in the state of `dir/checkpoint.json` and reopens `dir/progress.csv` cut back
/// to the checkpoint's iteration, with the wall time already spent; without a checkpoint (the
/// run stopped before its first), starts `progress.csv` over.
pub(crate) fn restore(
    trainer: &mut impl Resumable,
    shape: &Shape,
    robot: &str,
    dir: &Path,
    header: &[String],
) -> Result<Restored> {
    let csv = dir.join("progress.csv");
    if !dir.join("checkpoint.json").exists() {
        return Ok(Restored { log: CsvLog::create(&csv, header)?, time_offset: 0.0, resumed: false });
    }
    load_state(trainer, shape, robot, dir)?;
    let rows =
        usize::try_from(trainer.iteration()).map_err(|_| InputError::new("checkpoint iteration out of range"))?;
    let (log, last) = CsvLog::resume(&csv, header, rows)?;
    let time_col = header.iter().position(|h| h == "Time").expect("Time column");
    let time_offset = last.and_then(|r| r.get(time_col).and_then(|t| t.parse().ok())).unwrap_or(0.0);
    Ok(Restored { log, time_offset, resumed: true })
}

/// A trainer whose state a checkpoint holds: [`Trainer`] (a policy, its baseline and MLP
/// posterior) or [`FineTuner`] (a manager and its skills, their baseline).
pub(crate) trait Resumable {
    /// Length of the parameters the checkpoint holds.
    fn param_count(&self) -> usize;
    /// Length of the MLP posterior's parameters (0 without one).
    fn posterior_count(&self) -> usize;
    /// Iterations done.
    fn iteration(&self) -> u64;
    /// Takes the checkpoint's parameters, baseline, posterior and counters (checked to fit).
    fn take(&mut self, ck: Checkpoint);
}

impl<E: Env, P: TrainablePolicy> Resumable for Trainer<E, P> {
    fn param_count(&self) -> usize {
        self.policy.param_count()
    }
    fn posterior_count(&self) -> usize {
        self.posterior_params.len()
    }
    fn iteration(&self) -> u64 {
        self.iteration
    }
    fn take(&mut self, ck: Checkpoint) {
        if let Some(p) = ck.posterior {
            self.posterior_params = p;
        }
        self.params = ck.params;
        self.baseline = LinearFeatureBaseline::with_weights(self.policy.obs_dim(), ck.baseline);
        (self.iteration, self.env_steps, self.nonfinite_updates) =
            (ck.iterations_done, ck.env_steps, ck.nonfinite_updates);
    }
}

impl<E: Env> Resumable for FineTuner<E> {
    fn param_count(&self) -> usize {
        self.hierarchy.param_count()
    }
    fn posterior_count(&self) -> usize {
        0
    }
    fn iteration(&self) -> u64 {
        self.iteration
    }
    fn take(&mut self, ck: Checkpoint) {
        self.params = ck.params;
        self.baseline = LinearFeatureBaseline::with_weights(self.hierarchy.manager().input_dim(), ck.baseline);
        (self.iteration, self.env_steps, self.nonfinite_updates) =
            (ck.iterations_done, ck.env_steps, ck.nonfinite_updates);
    }
}

/// Puts `trainer` in the state of `dir/checkpoint.json` (parameters, baseline, MLP posterior,
/// iteration, counters), touching nothing in `dir`.
pub(crate) fn load_state(
    trainer: &mut impl Resumable,
    shape: &Shape,
    robot: &str,
    dir: &Path,
) -> Result<(), InputError> {
    let ck = Checkpoint::load(&dir.join("checkpoint.json"), robot, shape, trainer.param_count())?;
    let wanted = trainer.posterior_count();
    match &ck.posterior {
        Some(p) if p.len() == wanted => {}
        None if wanted == 0 => {}
        held => {
            return Err(InputError::new(format!(
                "checkpoint {}: holds {} MLP-posterior parameters, the run's posterior needs {wanted}",
                dir.join("checkpoint.json").display(),
                held.as_ref().map_or(0, |p| p.len())
            )));
        }
    }
    trainer.take(ck);
    Ok(())
}
