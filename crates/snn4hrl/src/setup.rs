//! Building the pieces of a run from a resolved configuration.

use anyhow::{Context, Result};
use snn4hrl_algo::Trainer;
use snn4hrl_envs::{TaskConfig, TaskEnv};
use snn4hrl_nn::GaussianPolicy;

use crate::config::Resolved;

/// `n` environments of `task` sharing one compiled model.
pub fn envs(task: TaskConfig, n: usize) -> Result<Vec<TaskEnv>> {
    let model = task.model().context("building the MuJoCo model")?;
    (0..n).map(|_| task.make(model.clone()).context("building an environment")).collect()
}

/// `threads` workers' environments of `task`, [`TaskConfig::lanes`] each (the paths a worker
/// runs at once), sharing one compiled model.
pub fn workers(task: TaskConfig, threads: usize) -> Result<Vec<Vec<TaskEnv>>> {
    let lanes = task.lanes();
    let mut all = envs(task, threads * lanes)?.into_iter();
    Ok((0..threads).map(|_| all.by_ref().take(lanes).collect()).collect())
}

/// A fresh trainer for `resolved` on `threads` workers.
pub fn trainer(resolved: &Resolved, threads: usize) -> Result<Trainer<TaskEnv>> {
    let policy = GaussianPolicy::new(resolved.policy.clone());
    Ok(Trainer::with_workers(policy, resolved.trainer.clone(), workers(resolved.task, threads)?))
}
