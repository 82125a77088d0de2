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

    /// Which engine steps the robot.
    pub fn physics(&self) -> crate::Physics {
        match self {
            TaskConfig::Pretrain(c) => c.physics,
            TaskConfig::Maze(c) => c.physics,
            TaskConfig::Gather(c) => c.physics,
        }
    }

    /// How many paths a sampler's worker should run at once on this task: as many as a vector
    /// register holds simulations ([`crate::lane_width`]) on the planar path, else one.
    pub fn lanes(&self) -> usize {
        match self.physics() {
            crate::Physics::Planar => crate::lane_width(),
            crate::Physics::MuJoCo => 1,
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

    /// What a frame of it shows now: the whole maze from above; Gather's objects around the
    /// robot; the robot alone in pre-training.
    pub fn scene(&self) -> crate::Scene {
        match self {
            TaskEnv::Pretrain(_) => crate::Scene::following(),
            TaskEnv::Maze(e) => crate::Scene::maze(e.layout()),
            TaskEnv::Gather(e) => crate::Scene::gather(e.sensor_range(), e.apples(), e.bombs()),
        }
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
    /// The simulations step together ([`crate::Sim::act_all`]: in vector lanes where they are
    /// planar simulations of one model), then each task takes its step from there.
    fn step_unsensed_all(envs: &mut [&mut Self], actions: &[f64], obs: &mut [f64], steps: &mut [Step]) {
        let Some(first) = envs.first() else { return };
        let (a, o) = (first.action_dim(), first.obs_dim());
        {
            let mut sims: Vec<&mut crate::Sim> = envs.iter_mut().map(|e| e.sim_mut()).collect();
            crate::Sim::act_all(&mut sims, actions);
        }
        for (i, env) in envs.iter_mut().enumerate() {
            let (action, obs) = (&actions[i * a..(i + 1) * a], &mut obs[i * o..(i + 1) * o]);
            steps[i] = dispatch!(env, e => e.after_act(action, obs));
        }
    }
    fn com(&self) -> [f64; 2] {
        dispatch!(self, e => e.com())
    }
    fn last_step_cost(&self) -> usize {
        dispatch!(self, e => e.last_step_cost())
    }
    fn heading(&self) -> f64 {
        dispatch!(self, e => e.heading())
    }
    fn caught(&self) -> [usize; 2] {
        dispatch!(self, e => e.caught())
    }
}
