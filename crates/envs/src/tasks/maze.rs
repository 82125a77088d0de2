//! The maze tasks (paper §5.2, SPEC §6.1), generic over the robot.
//!
//! | | |
//! |---|---|
//! | observation | `[robot ego obs, wall readings (20), goal readings (20)]` (Swimmer 48) |
//! | action | as the robot's pre-training task |
//! | reward | `goal_reward` (1) on the step the CoM enters the goal cell, which ends the episode; otherwise `coef_inner_rew · (‖v_CoM‖ − 0.005‖a‖²)` (0 for the hierarchy) |
//! | start | the pre-training reset at the start cell (the origin) |
//!
//! Walls are MuJoCo boxes of half-size `(s/2, s/2, h·s/2)`, `h = 0.5`, at height `h·s/2`, with an
//! explicit contact pair for every (wall, robot geom). Sensors: [`crate::tasks::sensors`].

use std::f64::consts::PI;
use std::sync::Arc;

use mujoco_rs::prelude::MjModel;
use snn4hrl_core::{Env, Rng, Step};

use crate::robots::{compile, mjcf_with};
use crate::tasks::maze_layout::{MazeId, MazeLayout};
use crate::tasks::sensors::{RectColumns, maze_readings};
use crate::{EnvError, ObservationKind, Physics, Robot, Sim};

/// Wall height as a fraction of the cell size (SPEC §6.1).
pub const WALL_HEIGHT: f64 = 0.5;

/// Settings of a maze task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MazeConfig {
    /// Which robot.
    pub robot: Robot,
    /// Which engine steps it (default: planar for the Swimmer and Snake, with MuJoCo's
    /// narrowphase for the wall contacts; MuJoCo for the Ant).
    pub physics: Physics,
    /// Which maze.
    pub maze: MazeId,
    /// Cell size `s` (paper: Swimmer 2, Snake 7; code: Swimmer 3).
    pub cell_size: f64,
    /// Reward for reaching the goal (1: the average return is the success rate).
    pub goal_reward: f64,
    /// Weight of the pre-training reward added at every other step (0 for the hierarchy).
    pub coef_inner_rew: f64,
    /// Number of sensor rays (20).
    pub n_rays: usize,
    /// Angular span of the rays (2π).
    pub sensor_span: f64,
    /// Sensor range (10).
    pub sensor_range: f64,
    /// Control cost coefficient of the inner reward (0.005).
    pub ctrl_cost_coef: f64,
}

impl MazeConfig {
    /// The paper's settings for `robot` in `maze`.
    pub fn paper(robot: Robot, maze: MazeId) -> Self {
        MazeConfig {
            robot,
            physics: Physics::default_for(robot),
            maze,
            cell_size: match robot {
                Robot::Swimmer => 2.0,
                Robot::Snake => 7.0,
                Robot::Ant => 8.0,
            },
            goal_reward: 1.0,
            coef_inner_rew: 0.0,
            n_rays: 20,
            sensor_span: 2.0 * PI,
            sensor_range: 10.0,
            ctrl_cost_coef: 0.005,
        }
    }

    /// The robot's MJCF with the walls and their contact pairs.
    pub fn mjcf(&self) -> String {
        let layout = MazeLayout::new(self.maze, self.cell_size);
        let (half, zh) = (self.cell_size / 2.0, WALL_HEIGHT * self.cell_size / 2.0);
        let mut bodies = String::new();
        let mut pairs = String::new();
        for (k, w) in layout.walls().iter().enumerate() {
            let [cx, cy] = w.centre();
            bodies.push_str(&format!(
                "<geom name=\"wall{k}\" type=\"box\" pos=\"{cx} {cy} {zh}\" size=\"{half} {half} {zh}\" contype=\"0\" conaffinity=\"0\" rgba=\"0.45 0.45 0.5 1\"/>\n"
            ));
            for g in self.robot.geom_names() {
                pairs.push_str(&format!("<pair geom1=\"wall{k}\" geom2=\"{g}\"/>\n"));
            }
        }
        let [gx, gy] = layout.goal().centre();
        bodies.push_str(&format!(
            "<site name=\"goal\" type=\"box\" pos=\"{gx} {gy} 0\" size=\"{half} {half} 0.01\" rgba=\"0.2 0.8 0.2 0.4\"/>\n"
        ));
        mjcf_with(self.robot, &bodies, &pairs)
    }

    /// Compiles the maze model.
    pub fn model(&self) -> Result<Arc<MjModel>, EnvError> {
        compile(self.robot, &self.mjcf())
    }
}

/// A maze environment.
pub struct MazeEnv {
    config: MazeConfig,
    layout: MazeLayout,
    walls: RectColumns,
    goal: RectColumns,
    sim: Sim,
}

impl MazeEnv {
    /// A maze environment over a compiled (shared) model from [`MazeConfig::model`].
    pub fn with_model(config: MazeConfig, model: Arc<MjModel>) -> Result<Self, EnvError> {
        let sim = config.robot.sim(model, config.physics)?;
        let layout = MazeLayout::new(config.maze, config.cell_size);
        let (walls, goal) = (RectColumns::new(&layout.walls()), RectColumns::new(&[layout.goal()]));
        Ok(MazeEnv { walls, goal, layout, config, sim })
    }

    /// Compiles the model and builds the environment.
    pub fn new(config: MazeConfig) -> Result<Self, EnvError> {
        Self::with_model(config, config.model()?)
    }

    /// The layout.
    pub fn layout(&self) -> &MazeLayout {
        &self.layout
    }

    /// The simulation.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulation, mutable (benchmarks replay raw controls on it).
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// Length of the robot part of the observation.
    pub fn robot_obs_dim(&self) -> usize {
        self.config.robot.obs_dim(ObservationKind::Ego)
    }

    /// Writes the observation of the current state.
    pub fn observe(&self, obs: &mut [f64]) {
        self.observe_robot(obs);
        self.write_readings(obs);
    }

    /// Writes the robot's part of the observation (its first [`MazeEnv::robot_obs_dim`]).
    fn observe_robot(&self, obs: &mut [f64]) {
        let d = self.robot_obs_dim();
        self.config.robot.observe(&self.sim, ObservationKind::Ego, &mut obs[..d]);
    }

    /// Writes the wall and goal readings (the observation after the robot's part).
    fn write_readings(&self, obs: &mut [f64]) {
        let d = self.robot_obs_dim();
        let n = self.config.n_rays;
        let c = self.sim.com();
        let (walls, goals) = obs[d..d + 2 * n].split_at_mut(n);
        let ori = self.config.robot.heading(&self.sim);
        maze_readings(
            [c[0], c[1]],
            ori,
            &self.walls,
            &self.goal,
            self.config.sensor_span,
            self.config.sensor_range,
            walls,
            goals,
        );
    }
}

impl Env for MazeEnv {
    fn obs_dim(&self) -> usize {
        self.robot_obs_dim() + 2 * self.config.n_rays
    }

    fn action_dim(&self) -> usize {
        self.sim.action_dim()
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        self.sim.reset_with_noise(rng, 0.01, 0.1);
        self.observe(obs);
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        let step = self.step_unsensed(action, obs);
        self.write_readings(obs);
        step
    }

    fn step_unsensed(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        self.sim.act(action);
        self.after_act(action, obs)
    }

    fn sense(&self, obs: &mut [f64]) {
        self.write_readings(obs);
    }

    fn com(&self) -> [f64; 2] {
        let c = self.sim.com();
        [c[0], c[1]]
    }

    fn heading(&self) -> f64 {
        self.config.robot.heading(&self.sim)
    }
}

impl MazeEnv {
    /// The rest of [`Env::step_unsensed`] once the simulation has taken `action`: the robot's
    /// observation, the goal and the inner reward.
    pub(crate) fn after_act(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        self.observe_robot(obs);
        let com = self.com();
        if self.layout.at_goal(com) {
            return Step { reward: self.config.goal_reward, done: true, com };
        }
        let inner = if self.config.coef_inner_rew != 0.0 {
            self.config.coef_inner_rew
                * self.config.robot.pretrain_reward(&self.sim, action, self.config.ctrl_cost_coef)
        } else {
            0.0
        };
        Step { reward: inner, done: self.config.robot.has_fallen(&self.sim), com }
    }
}

#[cfg(test)]
mod tests {
    /// Initial speed of the throw along the swimmer's axis (m/s).
    const THROW: f64 = 10.0;

    use super::*;

    fn swimmer_maze0() -> MazeEnv {
        MazeEnv::new(MazeConfig::paper(Robot::Swimmer, MazeId::Maze0)).expect("maze compiles")
    }

    #[test]
    fn observation_layout_and_sensors_at_the_start() {
        let mut e = swimmer_maze0();
        assert_eq!(e.obs_dim(), 48);
        e.sim_mut().set_state(&[0.0; 5], &[0.0; 5]);
        let mut obs = vec![0.0; 48];
        e.observe(&mut obs);
        // Heading 0: ray 0 at −π points along −x to the wall cell x ∈ [−3, −1]: distance 1 →
        // intensity 0.9; ray 19 (at +π) sees the same. Ray at +π/2 is between rays 14 (π/2 −
        // 0.166) and 15: both hit the wall right above (y = 1) at ≈ 1/cos(0.166) → ≈ 0.899.
        let walls = &obs[8..28];
        assert!((walls[0] - 0.9).abs() < 1e-9 && (walls[19] - 0.9).abs() < 1e-9, "{walls:?}");
        let d14 = 1.0 / (PI / 2.0 - (-PI + 14.0 * 2.0 * PI / 19.0)).cos();
        assert!((walls[14] - (10.0 - d14) / 10.0).abs() < 1e-9);
        // The goal (x ∈ [−1, 1], y ∈ [3, 5]) is hidden behind the wall for every ray.
        assert!(obs[28..48].iter().all(|g| *g == 0.0), "{:?}", &obs[28..48]);
    }

    #[test]
    fn walls_stop_the_robot() {
        // Maze 0, s = 2: the corridor of the start row is free up to the wall cell x ∈ [5, 7].
        // The swimmer lies along +x with its CoM at x = 3 (front tip at 4.5 + radius 0.1) and is
        // thrown along its axis. With the walls its CoM cannot pass 5 − 1.6 = 3.4 (plus a little
        // contact softness); in the wall-less pre-training task the same throw goes farther.
        let start = [3.0, 0.0, 0.0, 0.0, 0.0];
        let throw = [THROW, 0.0, 0.0, 0.0, 0.0];
        let mut e = swimmer_maze0();
        e.sim_mut().set_state(&start, &throw);
        let mut obs = vec![0.0; 48];
        let mut max_x: f64 = 0.0;
        for _ in 0..40 {
            e.step(&[0.0, 0.0], &mut obs);
            max_x = max_x.max(e.com()[0]);
        }
        assert!(max_x < 3.45, "CoM reached x = {max_x}");
        let mut free = crate::PretrainEnv::new(crate::PretrainConfig::new(Robot::Swimmer)).unwrap();
        free.sim_mut().set_state(&start, &throw);
        let mut obs = vec![0.0; 8];
        for _ in 0..40 {
            free.step(&[0.0, 0.0], &mut obs);
        }
        assert!(free.com()[0] > 3.6, "without walls the throw reaches x = {}", free.com()[0]);
    }

    #[test]
    fn reaching_the_goal_pays_once_and_ends_the_episode() {
        // Robot laid along x with its CoM at the goal centre (0, 4).
        let mut e = swimmer_maze0();
        let mut obs = vec![0.0; 48];
        e.sim_mut().set_state(&[0.0, 4.0, 0.0, 0.0, 0.0], &[0.0; 5]);
        let s = e.step(&[0.0, 0.0], &mut obs);
        assert!(s.done && s.reward == 1.0, "{s:?}");
        // At the start: no reward (coef_inner_rew = 0), not done.
        e.sim_mut().set_state(&[0.0; 5], &[0.0; 5]);
        let s = e.step(&[1.0, -1.0], &mut obs);
        assert!(!s.done && s.reward == 0.0);
    }

    #[test]
    fn every_maze_and_robot_compiles_with_its_walls() {
        for robot in [Robot::Swimmer, Robot::Snake, Robot::Ant] {
            for maze in [MazeId::Maze0, MazeId::Maze1, MazeId::Maze2, MazeId::Maze3] {
                let c = MazeConfig::paper(robot, maze);
                let e = MazeEnv::new(c).unwrap_or_else(|err| panic!("{robot:?} {maze:?}: {err}"));
                let walls = e.layout().walls().len();
                // Each wall geom gets one contact pair per robot geom.
                assert_eq!(e.sim().model().ffi().npair as usize, walls * robot.geom_names().len());
            }
        }
    }
}
