//! The environment interface.
//!
//! Environments write observations into caller-owned buffers, so a sampler can reuse one buffer
//! per worker for the whole run.

use crate::Rng;

/// What one environment step returns besides the observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// The task reward of this step.
    pub reward: f64,
    /// The episode ended (task success, robot fell, no objects left). Path-length cut-offs are
    /// the sampler's business and are not reported here.
    pub done: bool,
    /// Centre of mass (x, y) of the robot after the step, the space of the MI bonus and of the
    /// visitation plots.
    pub com: [f64; 2],
}

/// A reinforcement-learning environment with continuous actions in `[-1, 1]^action_dim`.
pub trait Env: Send {
    /// Length of the observation vector.
    fn obs_dim(&self) -> usize;
    /// Length of the action vector.
    fn action_dim(&self) -> usize;
    /// Starts a new episode, drawing the start state from `rng`; writes the first observation.
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]);
    /// Applies `action` (policy space, not yet scaled or clipped) and writes the next observation.
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step;
    /// Like [`Env::step`], but the task's sensor readings (whatever the observation holds after
    /// the robot's own part) may be left as they were; [`Env::sense`] writes them. A hierarchy's
    /// skills read only the robot's part, so it steps this way and senses once per decision.
    /// `step_unsensed` then `sense` writes what `step` writes. Default: `step`.
    fn step_unsensed(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        self.step(action, obs)
    }
    /// Writes the sensor readings of the current state into `obs` (the rest is left alone):
    /// what [`Env::step_unsensed`] left out. Default: nothing, as the default
    /// `step_unsensed` leaves nothing out.
    fn sense(&self, obs: &mut [f64]) {
        let _ = obs;
    }
    /// Centre of mass (x, y) of the robot in the current state.
    fn com(&self) -> [f64; 2];
    /// The robot's heading in the plane (radians, counter-clockwise from +x): where a sampler
    /// that switches latents within a path puts the frame of the next stretch. Default: 0.
    fn heading(&self) -> f64 {
        0.0
    }
    /// Robot (low-level) steps the last [`Env::step`] took: 1 for plain tasks, up to the switch
    /// time for a hierarchy whose one step runs a skill for T robot steps.
    fn last_step_cost(&self) -> usize {
        1
    }
    /// Whether the episode's budget of robot steps is spent, so that the sampler cuts the path
    /// here as at its length cap (not as [`Step::done`]): a hierarchy whose skills run a random
    /// number of robot steps counts its path in robot steps. Default: never (the sampler's cap
    /// on steps is the only cut).
    fn path_spent(&self) -> bool {
        false
    }
    /// Objects caught so far in this episode as (rewarding, penalising): Gather's apples and
    /// bombs; `[0, 0]` for tasks without objects.
    fn caught(&self) -> [usize; 2] {
        [0, 0]
    }
    /// [`Env::step_unsensed`] of several environments at once: `envs[i]` takes the action
    /// `actions[i·A..(i+1)·A]` and writes its observation to `obs[i·O..(i+1)·O]` and its step to
    /// `steps[i]` (A and O the action and observation lengths). The results are bitwise those of
    /// stepping each in turn; an environment may step them together, e.g. in the lanes of vector
    /// registers. Default: each in turn.
    fn step_unsensed_all(envs: &mut [&mut Self], actions: &[f64], obs: &mut [f64], steps: &mut [Step])
    where
        Self: Sized,
    {
        let Some(first) = envs.first() else { return };
        let (a, o) = (first.action_dim(), first.obs_dim());
        for (i, env) in envs.iter_mut().enumerate() {
            steps[i] = env.step_unsensed(&actions[i * a..(i + 1) * a], &mut obs[i * o..(i + 1) * o]);
        }
    }
    /// [`Env::step`] of several environments at once, as [`Env::step_unsensed_all`]: each one's
    /// `step_unsensed`, then its `sense`.
    fn step_all(envs: &mut [&mut Self], actions: &[f64], obs: &mut [f64], steps: &mut [Step])
    where
        Self: Sized,
    {
        Self::step_unsensed_all(envs, actions, obs, steps);
        let Some(first) = envs.first() else { return };
        let o = first.obs_dim();
        for (i, env) in envs.iter().enumerate() {
            env.sense(&mut obs[i * o..(i + 1) * o]);
        }
    }
}
