//! One type for every task, so the sampler and trainer (generic over `Env`) need no trait
//! objects: [`TaskConfig`] says which task, [`TaskEnv`] is an instance.

use std::sync::Arc;

use mujoco_rs::prelude::MjModel;
use snn4hrl_core::{Env, Rng, Step};

use crate::{
    EnvError, GatherConfig, GatherEnv, MazeConfig, MazeEnv, ObservationKind, PretrainConfig, PretrainEnv, Robot,
};

/// Which task, with its settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TaskConfig {
    /// Skill pre-training (CoM speed reward).
    Pretrain(PretrainConfig),
    /// One of Mazes 0–3.
    Maze(MazeConfig),
    /// Food collection.
    Gather(GatherConfig),
}

impl TaskConfig {
    /// The robot.
    pub fn robot(&self) -> Robot {
        match self {
            TaskConfig::Pretrain(c) => c.robot,
            TaskConfig::Maze(c) => c.robot,
            TaskConfig::Gather(c) => c.robot,
        }
    }

    /// Length of the task's observation.
    pub fn obs_dim(&self) -> usize {
        match self {
            TaskConfig::Pretrain(c) => c.robot.obs_dim(c.observation),
            TaskConfig::Maze(c) => c.robot.obs_dim(ObservationKind::Ego) + 2 * c.n_rays,
            TaskConfig::Gather(c) => c.robot.obs_dim(ObservationKind::Ego) + 2 * c.n_bins,
        }
    }

    /// Short name (`pretrain`, `maze`, `gather`).
    pub fn kind(&self) -> &'static str {
        match self {
            TaskConfig::Pretrain(_) => "pretrain",
            TaskConfig::Maze(_) => "maze",
            TaskConfig::Gather(_) => "gather",
        }
    }

    /// Compiles the task's model (shared by all workers).
    pub fn model(&self) -> Result<Arc<MjModel>, EnvError> {
        match self {
            TaskConfig::Pretrain(c) => c.robot.model(),
            TaskConfig::Maze(c) => c.model(),
            TaskConfig::Gather(c) => c.model(),
        }
    }

    /// An environment over `model` (from [`TaskConfig::model`]).
    pub fn make(&self, model: Arc<MjModel>) -> Result<TaskEnv, EnvError> {
        Ok(match *self {
            TaskConfig::Pretrain(c) => TaskEnv::Pretrain(PretrainEnv::with_model(c, model)?),
            TaskConfig::Maze(c) => TaskEnv::Maze(MazeEnv::with_model(c, model)?),
            TaskConfig::Gather(c) => TaskEnv::Gather(GatherEnv::with_model(c, model)?),
        })
    }
}

/// An instance of any task.
pub enum TaskEnv {
    /// Pre-training.
    Pretrain(PretrainEnv),
    /// A maze.
    Maze(MazeEnv),
    /// Gather.
    Gather(GatherEnv),
}

macro_rules! dispatch {
    ($self:ident, $e:ident => $body:expr) => {
        match $self {
            TaskEnv::Pretrain($e) => $body,
            TaskEnv::Maze($e) => $body,
            TaskEnv::Gather($e) => $body,
        }
    };
}

impl TaskEnv {
    /// The simulation of whichever task this is.
    pub fn sim_mut(&mut self) -> &mut crate::Sim {
        dispatch!(self, e => e.sim_mut())
    }
}

impl Env for TaskEnv {
    fn obs_dim(&self) -> usize {
        dispatch!(self, e => e.obs_dim())
    }
    fn action_dim(&self) -> usize {
        dispatch!(self, e => e.action_dim())
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        dispatch!(self, e => e.reset(rng, obs))
    }
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        dispatch!(self, e => e.step(action, obs))
    }
    fn step_unsensed(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        dispatch!(self, e => e.step_unsensed(action, obs))
    }
    fn sense(&self, obs: &mut [f64]) {
        dispatch!(self, e => e.sense(obs))
    }
    fn com(&self) -> [f64; 2] {
        dispatch!(self, e => e.com())
    }
    fn last_step_cost(&self) -> usize {
        dispatch!(self, e => e.last_step_cost())
    }
    fn caught(&self) -> [usize; 2] {
        dispatch!(self, e => e.caught())
    }
}
