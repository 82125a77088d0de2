//! Building the pieces of a run from a resolved configuration.

use anyhow::{Context, Result};
use snn4hrl_algo::Trainer;
use snn4hrl_envs::{PretrainConfig, PretrainEnv};
use snn4hrl_nn::GaussianPolicy;

use crate::config::Resolved;

/// Worker threads: `requested`, or every core.
pub fn threads(requested: Option<usize>) -> usize {
    requested.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)).max(1)
}

/// `n` pre-training environments sharing one compiled model.
pub fn envs(task: PretrainConfig, n: usize) -> Result<Vec<PretrainEnv>> {
    let model = task.robot.model().context("building the MuJoCo model")?;
    (0..n)
        .map(|_| PretrainEnv::with_model(task, model.clone()).context("building an environment"))
        .collect()
}

/// A fresh trainer for `resolved` on `threads` workers.
pub fn trainer(resolved: &Resolved, threads: usize) -> Result<Trainer<PretrainEnv>> {
    let policy = GaussianPolicy::new(resolved.policy.clone());
    Ok(Trainer::new(policy, resolved.trainer.clone(), envs(resolved.task, threads)?))
}
