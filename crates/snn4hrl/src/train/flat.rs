//! A Gaussian policy's trainer (`pretrain`: flat or SNN on the pre-training task; `train`: flat on
//! any task): its memory check, and the trainer of a finished run.

use std::path::Path;

use anyhow::Result;
use snn4hrl_algo::Trainer;
use snn4hrl_envs::TaskEnv;
use snn4hrl_nn::GaussianPolicy;

use crate::checkpoint::Shape;
use crate::config::{ExperimentConfig, Resolved, RunParams};
use crate::error::InputError;
use crate::resources::BatchShape;
use crate::setup;
use crate::train::restore::load_state;

/// The trainer of the finished (or interrupted) run in `dir`, in its checkpoint's state, with
/// its configuration changed by `adjust` (the physics, the batch) and `threads` workers; reads
/// `dir` and writes nothing (what `snn4hrl bench` continues to time the real workload).
pub fn trained(
    dir: &Path,
    threads: usize,
    adjust: impl FnOnce(&mut ExperimentConfig),
) -> Result<(RunParams, Trainer<TaskEnv>)> {
    let mut params = RunParams::load(dir)?;
    crate::skills::not_a_transition_run(dir, &params)?;
    if params.config.switch_time > 0 {
        return Err(InputError::new(format!(
            "{} is a manager run (hier), not a pre-training or flat run: give the run of its skills",
            dir.display()
        ))
        .into());
    }
    adjust(&mut params.config);
    let resolved = params.config.resolve()?;
    let mut trainer = setup::trainer(&resolved, threads)?;
    let shape = Shape::from(trainer.policy.spec());
    load_state(&mut trainer, &shape, &params.config.robot, dir)?;
    Ok((params, trainer))
}

/// Refuses a run whose batch, or whose final visitation plot, would not fit in memory.
pub(crate) fn check_memory(resolved: &Resolved, threads: usize, visit_rollouts: usize) -> Result<(), InputError> {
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
