//! A trained Gaussian policy — an SNN's skills, a Multi-policy member, a flat policy — loaded
//! from the run directory of a `pretrain` or `train` run, acting as the sampler acts.

use std::path::Path;

use snn4hrl_core::Rng;
use snn4hrl_nn::{GaussianPolicy, MlpScratch};

use crate::skills::load_gaussian;

/// A loaded policy and its parameters (the checkpoint's).
pub struct Policy {
    policy: GaussianPolicy,
    params: Vec<f64>,
    robot: String,
    input: Vec<f64>,
    scratch: MlpScratch,
}

impl Policy {
    /// The policy of the run in `dir`; a manager run (`hier`) is refused, its skills are a
    /// policy of their own.
    pub fn load(dir: &Path) -> Result<Policy, String> {
        let params = crate::config::RunParams::load(dir).map_err(|e| e.to_string())?;
        if params.config.switch_time > 0 {
            return Err(format!("{} is a manager run (hier): load the skills it ran over instead", dir.display()));
        }
        let (params, policy, weights) = load_gaussian(dir).map_err(|e| e.to_string())?;
        let input = vec![0.0; policy.spec().input_dim()];
        Ok(Policy { policy, params: weights, robot: params.config.robot, input, scratch: MlpScratch::default() })
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.policy.spec().obs_dim
    }

    /// Action length.
    pub fn action_dim(&self) -> usize {
        self.policy.spec().action_dim
    }

    /// Number of skills K (the latent's values; 0 for a flat policy).
    pub fn num_skills(&self) -> usize {
        self.policy.spec().latent_dim
    }

    /// The robot it was trained for.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// The standard deviation of each action entry.
    pub fn std(&self) -> Vec<f64> {
        let mut log_std = vec![0.0; self.action_dim()];
        self.policy.log_std(&self.params, &mut log_std);
        log_std.iter().map(|l| l.exp()).collect()
    }

    fn check(&self, obs: &[f64], latent: usize) -> Result<(), String> {
        if obs.len() != self.obs_dim() {
            return Err(format!("observation has {} entries, the policy takes {}", obs.len(), self.obs_dim()));
        }
        if latent >= self.num_skills().max(1) {
            return Err(format!(
                "latent {latent} is out of range: the policy has {} skill(s)",
                self.num_skills().max(1)
            ));
        }
        Ok(())
    }

    /// The mean action at `obs` under skill `latent` (0 for a flat policy), into `out`.
    pub fn mean(&mut self, obs: &[f64], latent: usize, out: &mut [f64]) -> Result<(), String> {
        self.check(obs, latent)?;
        self.policy.build_input(obs, latent, &mut self.input);
        self.policy.mean_one(&self.params, &self.input, &mut self.scratch, out);
        Ok(())
    }

    /// An action `μ + σ ⊙ ε` drawn with `rng` (the sampler's draw), into `out`.
    pub fn sample(&mut self, obs: &[f64], latent: usize, rng: &mut Rng, out: &mut [f64]) -> Result<(), String> {
        self.check(obs, latent)?;
        self.policy.build_input(obs, latent, &mut self.input);
        let mut mean = vec![0.0; self.action_dim()];
        self.policy.sample(&self.params, &self.input, rng, &mut self.scratch, &mut mean, out);
        Ok(())
    }
}
