//! Transitions between skills (beyond the paper; its Appendix D and Discussion suggest "learning
//! a transition policy" for the Ant, which falls when its skills switch).
//!
//! A [`Transition`] is a flat Gaussian policy over `[robot obs, one-hot of the next skill]`. In a
//! hierarchy ([`crate::hierarchy::HierarchicalEnv::with_transition`]) it drives the first
//! [`Transition::steps`] robot steps of every decision that switches to another skill, and the
//! chosen skill runs the rest of the T steps; a decision that keeps the running skill, and a
//! path's first, run the skill alone.
//!
//! It is trained in [`crate::switch_practice::SwitchPractice`].

use snn4hrl_core::Rng;
use snn4hrl_nn::GaussianPolicy;

use crate::sampler::{GaussianActor, GaussianScratch, LatentChoice, PathPolicy};

/// A transition policy that does not fit its skills.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("transition policy: {0}")]
pub struct TransitionError(String);

/// A trained transition policy (see the module docs).
#[derive(Clone, Debug)]
pub struct Transition {
    policy: GaussianPolicy,
    params: Vec<f64>,
    steps: usize,
    num_skills: usize,
    corrects: bool,
}

impl Transition {
    /// The flat `policy` with `params`, driving `steps` ≥ 1 robot steps after a switch between
    /// `num_skills` skills; its observation is the robot's (`robot_obs_dim`) then the one-hot.
    pub fn new(
        policy: GaussianPolicy,
        params: Vec<f64>,
        steps: usize,
        num_skills: usize,
        robot_obs_dim: usize,
    ) -> Result<Self, TransitionError> {
        let spec = policy.spec();
        if steps == 0 || num_skills < 2 {
            return Err(TransitionError(format!(
                "it needs ≥ 1 robot step and ≥ 2 skills, got {steps} and {num_skills}"
            )));
        }
        if spec.latent_dim != 0 || spec.obs_dim != robot_obs_dim + num_skills {
            return Err(TransitionError(format!(
                "it must be a flat policy over the robot's {robot_obs_dim} numbers and a one-hot of {num_skills} skills ({} in all), got a policy over {} with {} latents",
                robot_obs_dim + num_skills,
                spec.obs_dim,
                spec.latent_dim
            )));
        }
        Ok(Transition { policy, params, steps, num_skills, corrects: false })
    }

    /// The same transition as a correction to the next skill's actions: the robot runs the next
    /// skill's mean action plus this policy's sample (`transition_start = next-skill`).
    pub fn correcting_the_next_skill(mut self) -> Self {
        self.corrects = true;
        self
    }

    /// Whether its action is a correction to the next skill's mean action, which whoever runs it
    /// adds ([`crate::hierarchy::SkillSet::add_mean`]).
    pub fn corrects_the_next_skill(&self) -> bool {
        self.corrects
    }

    /// Robot steps it drives after a switch.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Number of skills it carries the robot between.
    pub fn num_skills(&self) -> usize {
        self.num_skills
    }

    /// Samples its action for the robot observation `robot_obs` on the way to skill `next`;
    /// `input` is a buffer it reuses.
    pub fn act(
        &self,
        next: usize,
        robot_obs: &[f64],
        input: &mut Vec<f64>,
        rng: &mut Rng,
        scratch: &mut GaussianScratch,
        action: &mut [f64],
    ) {
        write_input(robot_obs, next, self.num_skills, input);
        GaussianActor { policy: &self.policy, params: &self.params, latents: LatentChoice::Uniform }
            .act(input, 0, rng, scratch, action);
    }
}

/// `[robot_obs, one-hot of next among k]` into `out`.
fn write_input(robot_obs: &[f64], next: usize, k: usize, out: &mut Vec<f64>) {
    out.clear();
    out.extend_from_slice(robot_obs);
    out.extend((0..k).map(|j| if j == next { 1.0 } else { 0.0 }));
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn4hrl_nn::{LatentIntegration, PolicySpec};

    #[test]
    fn a_transition_must_be_flat_over_the_robot_and_a_one_hot_of_at_least_two_skills() {
        let policy = |obs_dim: usize| {
            GaussianPolicy::new(PolicySpec {
                obs_dim,
                action_dim: 1,
                hidden: vec![1],
                latent_dim: 0,
                integration: LatentIntegration::None,
            })
        };
        let params = |p: &GaussianPolicy| vec![0.0; p.param_count()];
        let (four, five) = (policy(4), policy(5));
        assert!(Transition::new(four.clone(), params(&four), 2, 3, 2).is_err(), "obs 4 ≠ 2 + 3");
        assert!(Transition::new(four.clone(), params(&four), 0, 2, 2).is_err(), "no steps");
        assert!(Transition::new(four.clone(), params(&four), 2, 2, 2).is_ok());
        assert!(Transition::new(five.clone(), params(&five), 2, 3, 2).is_ok());
        let mut input = Vec::new();
        write_input(&[7.0, 8.0], 1, 3, &mut input);
        assert_eq!(input, [7.0, 8.0, 0.0, 1.0, 0.0]);
    }
}
