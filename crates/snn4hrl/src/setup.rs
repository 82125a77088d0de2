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
    Ok(into_workers(envs(task, threads * lanes)?, threads, lanes))
}

/// `envs` (`threads × lanes` of them) dealt out to `threads` workers, `lanes` each, in order.
pub fn into_workers<E>(envs: Vec<E>, threads: usize, lanes: usize) -> Vec<Vec<E>> {
    let mut all = envs.into_iter();
    (0..threads).map(|_| all.by_ref().take(lanes).collect()).collect()
}

/// A fresh trainer for `resolved` on `threads` workers.
pub fn trainer(resolved: &Resolved, threads: usize) -> Result<Trainer<TaskEnv>> {
    let policy = GaussianPolicy::new(resolved.policy.clone());
    Ok(Trainer::with_workers(policy, resolved.trainer.clone(), workers(resolved.task, threads)?))
}
