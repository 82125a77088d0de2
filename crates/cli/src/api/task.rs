//! One environment of a task, configured as a run configures it.

use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::{TaskConfig, TaskEnv};

use crate::presets;

/// One environment of a task, with the settings a run would give it.
pub struct Task {
    env: TaskEnv,
    config: TaskConfig,
    max_path_length: usize,
    rng: Rng,
}

/// What one [`Task::step`] returns besides the observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskStep {
    /// The task reward.
    pub reward: f64,
    /// The task ended the episode (a maze goal reached, the Ant fallen in Gather, no objects
    /// left); the path-length cut is not reported here.
    pub done: bool,
    /// Centre of mass (x, y) of the robot after the step.
    pub com: [f64; 2],
    /// Gather's apples and bombs caught so far in the episode (`[0, 0]` elsewhere).
    pub caught: [usize; 2],
}

impl Task {
    /// The task of `preset` after `overrides` (`key=value`, as `--set`): every key of a run's
    /// configuration is accepted and checked as the command line checks it; a bad one is an
    /// error with the command line's one-line message.
    pub fn new(preset: &str, overrides: &[String]) -> Result<Task, String> {
        Ok(Task::several(preset, overrides, 1)?.pop().expect("one task"))
    }

    /// `n` environments of the task, sharing one compiled model.
    pub(super) fn several(preset: &str, overrides: &[String], n: usize) -> Result<Vec<Task>, String> {
        let config = presets::configured(preset, overrides).map_err(|e| e.to_string())?;
        let resolved = config.resolve().map_err(|e| e.to_string())?;
        let model = resolved.task.model().map_err(|e| format!("building the MuJoCo model: {e}"))?;
        (0..n)
            .map(|_| {
                let env = resolved.task.make(model.clone()).map_err(|e| format!("building the environment: {e}"))?;
                let max_path_length = resolved.trainer.max_path_length;
                Ok(Task { env, config: resolved.task, max_path_length, rng: Rng::new(0) })
            })
            .collect()
    }

    /// Length of the observation.
    pub fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    /// Length of the action (policy space, `[-1, 1]` per entry; scaled to the control range).
    pub fn action_dim(&self) -> usize {
        self.env.action_dim()
    }

    /// The run's maximum path length (robot steps), where a path is cut.
    pub fn max_path_length(&self) -> usize {
        self.max_path_length
    }

    /// `pretrain`, `maze` or `gather`.
    pub fn kind(&self) -> &'static str {
        self.config.kind()
    }

    /// The sensor readings at the end of the observation, each in `[0, 1]` (the maze rays'
    /// walls and goals, Gather's apple and bomb bins; none in pre-training). The robot's own
    /// part before them is unbounded.
    pub fn sensor_dim(&self) -> usize {
        match self.config {
            TaskConfig::Pretrain(_) => 0,
            TaskConfig::Maze(c) => 2 * c.n_rays,
            TaskConfig::Gather(c) => 2 * c.n_bins,
        }
    }

    /// Centre of mass (x, y) of the robot in the current state.
    pub fn com(&self) -> [f64; 2] {
        self.env.com()
    }

    /// Starts an episode into `obs`; with `seed`, the start state and every later reset's are
    /// drawn from a fresh stream `Rng::new(seed)`, otherwise the stream goes on.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) {
        if let Some(s) = seed {
            self.rng = Rng::new(s);
        }
        self.env.reset(&mut self.rng, obs);
    }

    /// Applies `action` and writes the next observation into `obs`.
    pub fn step(&mut self, action: &[f64], obs: &mut [f64]) -> TaskStep {
        let s = self.env.step(action, obs);
        TaskStep { reward: s.reward, done: s.done, com: s.com, caught: self.env.caught() }
    }
}
