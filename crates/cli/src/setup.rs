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

/// A fresh trainer for `resolved` on `threads` workers.
pub fn trainer(resolved: &Resolved, threads: usize) -> Result<Trainer<TaskEnv>> {
    let policy = GaussianPolicy::new(resolved.policy.clone());
    Ok(Trainer::new(policy, resolved.trainer.clone(), envs(resolved.task, threads)?))
}
