//! The Gather (food collection) task (paper §5.2, SPEC §6.2), generic over the robot.
//!
//! | | |
//! |---|---|
//! | objects | 8 apples (+1) and 8 bombs (−1) at `2·randint(−R/2, R/2)` per axis (upper bound excluded), not within distance 2 of the origin, no two on the same spot; apples placed first |
//! | catching | CoM within distance 1 of an object: removed, reward ±1 |
//! | end | no object left (or the path-length cut of the sampler) |
//! | observation | `[robot ego obs, apple bins (10), bomb bins (10)]` (Swimmer 28) |
//! | sensors | 10 bins over span 2π (benchmark: π) around the heading, range R (benchmark: 6) |
//!
//! Boundary walls at distance `R + 1` are added to the model; the robot passes through them
//! (as the original's Swimmer/Snake did) since no contact pair is declared.

use std::f64::consts::PI;
use std::sync::Arc;

use mujoco_rs::prelude::MjModel;
use snn4hrl_core::{Env, Rng, Step};

use crate::robots::{compile, mjcf_with};
use crate::tasks::sensors::gather_readings;
use crate::{EnvError, ObservationKind, Physics, Robot, Sim};

/// Settings of a Gather task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GatherConfig {
    /// Which robot.
    pub robot: Robot,
    /// Which engine steps it (default: planar for the Swimmer and Snake, MuJoCo for the Ant).
    pub physics: Physics,
    /// Activity range R: objects within ±R (paper: Swimmer 6, Snake 10 and 15).
    pub activity_range: f64,
    /// Number of apples (8).
    pub n_apples: usize,
    /// Number of bombs (8).
    pub n_bombs: usize,
    /// Sensor bins per object type (10).
    pub n_bins: usize,
    /// Sensor range (default: the activity range).
    pub sensor_range: f64,
    /// Sensor span (2π; benchmark setting π).
    pub sensor_span: f64,
    /// Catch radius (1).
    pub catch_range: f64,
    /// Weight of the pre-training reward added at every step (0 for the hierarchy).
    pub coef_inner_rew: f64,
    /// Control cost coefficient of the inner reward (0.005).
    pub ctrl_cost_coef: f64,
}

impl GatherConfig {
    /// The paper's settings for `robot` (R = 6 Swimmer, 10 Snake).
    pub fn paper(robot: Robot) -> Self {
        let r = match robot {
            Robot::Swimmer => 6.0,
            Robot::Snake => 10.0,
            Robot::Ant => 10.0,
        };
        GatherConfig {
            robot,
            physics: Physics::default_for(robot),
            activity_range: r,
            n_apples: 8,
            n_bombs: 8,
            n_bins: 10,
            sensor_range: r,
            sensor_span: 2.0 * PI,
            catch_range: 1.0,
            coef_inner_rew: 0.0,
            ctrl_cost_coef: 0.005,
        }
    }

    /// The benchmark setting of Duan et al. (2016) for `robot`: span π, range 6.
    pub fn benchmark(robot: Robot) -> Self {
        GatherConfig { sensor_span: PI, sensor_range: 6.0, ..Self::paper(robot) }
    }

    /// The robot's MJCF with the four boundary walls at distance R + 1.
    pub fn mjcf(&self) -> String {
        let d = self.activity_range + 1.0;
        let mut walls = String::new();
        for (k, (x, y, sx, sy)) in
            [(d, 0.0, 0.1, d), (-d, 0.0, 0.1, d), (0.0, d, d, 0.1), (0.0, -d, d, 0.1)].iter().enumerate()
        {
            walls.push_str(&format!(
                "<geom name=\"boundary{k}\" type=\"box\" pos=\"{x} {y} 0.5\" size=\"{sx} {sy} 0.5\" {} rgba=\"0.5 0.5 0.5 1\"/>\n",
                // The Ant collides with them (SPEC §6.2); the swimmers pass through, as in the original.
                if self.robot == Robot::Ant { "contype=\"1\" conaffinity=\"1\"" } else { "contype=\"0\" conaffinity=\"0\"" }
            ));
        }
        mjcf_with(self.robot, &walls, "")
    }

    /// Compiles the model.
    pub fn model(&self) -> Result<Arc<MjModel>, EnvError> {
        compile(self.robot, &self.mjcf())
    }
}

/// Places `n_apples` apples then `n_bombs` bombs (SPEC §6.2).
pub fn place_objects(config: &GatherConfig, rng: &mut Rng) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let half = (config.activity_range / 2.0) as i64;
    let mut taken: Vec<[f64; 2]> = Vec::new();
    let mut draw = |rng: &mut Rng| loop {
        let x = 2.0 * (rng.below((2 * half) as usize) as i64 - half) as f64;
        let y = 2.0 * (rng.below((2 * half) as usize) as i64 - half) as f64;
        let p = [x, y];
        if (x * x + y * y).sqrt() < 2.0 || taken.contains(&p) {
            continue;
        }
        taken.push(p);
        return p;
    };
    let apples = (0..config.n_apples).map(|_| draw(rng)).collect();
    let bombs = (0..config.n_bombs).map(|_| draw(rng)).collect();
    (apples, bombs)
}

/// A Gather environment.
pub struct GatherEnv {
    config: GatherConfig,
    sim: Sim,
    apples: Vec<[f64; 2]>,
    bombs: Vec<[f64; 2]>,
    /// Apples and bombs caught this episode.
    caught: [usize; 2],
}

impl GatherEnv {
    /// A Gather environment over a compiled (shared) model from [`GatherConfig::model`].
    pub fn with_model(config: GatherConfig, model: Arc<MjModel>) -> Result<Self, EnvError> {
        let sim = config.robot.sim(model, config.physics)?;
        Ok(GatherEnv { config, sim, apples: Vec::new(), bombs: Vec::new(), caught: [0, 0] })
    }

    /// Compiles the model and builds the environment.
    pub fn new(config: GatherConfig) -> Result<Self, EnvError> {
        Self::with_model(config, config.model()?)
    }

    /// The simulation.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulation, mutable (benchmarks replay raw controls on it).
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// Apples still in play.
    pub fn apples(&self) -> &[[f64; 2]] {
        &self.apples
    }

    /// Bombs still in play.
    pub fn bombs(&self) -> &[[f64; 2]] {
        &self.bombs
    }

    /// How far its sensors see.
    pub fn sensor_range(&self) -> f64 {
        self.config.sensor_range
    }

    /// Replaces the objects (tests).
    pub fn set_objects(&mut self, apples: Vec<[f64; 2]>, bombs: Vec<[f64; 2]>) {
        self.apples = apples;
        self.bombs = bombs;
    }

    /// Writes the observation of the current state.
    pub fn observe(&self, obs: &mut [f64]) {
        self.observe_robot(obs);
        self.write_readings(obs);
    }

    /// Writes the robot's part of the observation.
    fn observe_robot(&self, obs: &mut [f64]) {
        let d = self.config.robot.obs_dim(ObservationKind::Ego);
        self.config.robot.observe(&self.sim, ObservationKind::Ego, &mut obs[..d]);
    }

    /// Writes the apple and bomb readings (the observation after the robot's part).
    fn write_readings(&self, obs: &mut [f64]) {
        let d = self.config.robot.obs_dim(ObservationKind::Ego);
        let n = self.config.n_bins;
        let c = self.sim.com();
        let ori = self.config.robot.heading(&self.sim);
        let (a, b) = obs[d..d + 2 * n].split_at_mut(n);
        gather_readings([c[0], c[1]], ori, &self.apples, self.config.sensor_span, self.config.sensor_range, a);
        gather_readings([c[0], c[1]], ori, &self.bombs, self.config.sensor_span, self.config.sensor_range, b);
    }
}

impl Env for GatherEnv {
    fn obs_dim(&self) -> usize {
        self.config.robot.obs_dim(ObservationKind::Ego) + 2 * self.config.n_bins
    }

    fn action_dim(&self) -> usize {
        self.sim.action_dim()
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        let (apples, bombs) = place_objects(&self.config, rng);
        self.apples = apples;
        self.bombs = bombs;
        self.caught = [0, 0];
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

    fn com(&self) -> [f64; 2] {
        let c = self.sim.com();
        [c[0], c[1]]
    }

    fn heading(&self) -> f64 {
        self.config.robot.heading(&self.sim)
    }

    fn sense(&self, obs: &mut [f64]) {
        self.write_readings(obs);
    }

    fn caught(&self) -> [usize; 2] {
        self.caught
    }
}

impl GatherEnv {
    /// The rest of [`Env::step_unsensed`] once the simulation has taken `action`: the objects
    /// caught, the reward, the robot's observation and the end of the episode.
    pub(crate) fn after_act(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        let com = self.com();
        let r2 = self.config.catch_range * self.config.catch_range;
        let near = |o: &[f64; 2]| (o[0] - com[0]).powi(2) + (o[1] - com[1]).powi(2) < r2;
        let (apples_before, bombs_before) = (self.apples.len(), self.bombs.len());
        self.apples.retain(|o| !near(o));
        self.bombs.retain(|o| !near(o));
        let (apples, bombs) = (apples_before - self.apples.len(), bombs_before - self.bombs.len());
        self.caught[0] += apples;
        self.caught[1] += bombs;
        let mut reward = apples as f64 - bombs as f64;
        if self.config.coef_inner_rew != 0.0 {
            reward += self.config.coef_inner_rew
                * self.config.robot.pretrain_reward(&self.sim, action, self.config.ctrl_cost_coef);
        }
        self.observe_robot(obs);
        if self.config.robot.has_fallen(&self.sim) {
            // SPEC §6.2: a fall costs 10 and ends the episode.
            return Step { reward: reward - 10.0, done: true, com };
        }
        Step { reward, done: self.apples.is_empty() && self.bombs.is_empty(), com }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objects_follow_the_placement_rules() {
        // R = 6: coordinates 2·randint(−3, 3) ∈ {−6, −4, …, 4}; never within 2 of the origin.
        let c = GatherConfig::paper(Robot::Swimmer);
        let mut rng = Rng::new(3);
        for _ in 0..50 {
            let (a, b) = place_objects(&c, &mut rng);
            assert_eq!((a.len(), b.len()), (8, 8));
            let all: Vec<_> = a.iter().chain(&b).collect();
            for (i, p) in all.iter().enumerate() {
                assert!(
                    [-6.0, -4.0, -2.0, 0.0, 2.0, 4.0].contains(&p[0])
                        && [-6.0, -4.0, -2.0, 0.0, 2.0, 4.0].contains(&p[1])
                );
                assert!((p[0] * p[0] + p[1] * p[1]).sqrt() >= 2.0);
                assert!(all[i + 1..].iter().all(|q| q != p), "no two objects on one spot");
            }
        }
    }

    #[test]
    fn catching_pays_and_the_last_object_ends_the_episode() {
        let mut e = GatherEnv::new(GatherConfig::paper(Robot::Swimmer)).unwrap();
        assert_eq!(e.obs_dim(), 28);
        let mut obs = vec![0.0; 28];
        // CoM at the origin (straight swimmer): an apple at 0.5 and a bomb at 0.8 are caught,
        // a bomb at 3 is not.
        e.sim_mut().set_state(&[0.0; 5], &[0.0; 5]);
        e.set_objects(vec![[0.5, 0.0]], vec![[0.0, 0.8], [3.0, 0.0]]);
        let s = e.step(&[0.0, 0.0], &mut obs);
        assert_eq!(s.reward, 0.0, "+1 apple − 1 bomb");
        assert_eq!((e.apples().len(), e.bombs().len()), (0, 1));
        assert_eq!(e.caught(), [1, 1]);
        assert!(!s.done);
        // The remaining bomb, 3 ahead at heading 0, is in bomb bin 5 with intensity 1 − 3/6.
        e.sim_mut().set_state(&[0.0; 5], &[0.0; 5]);
        e.observe(&mut obs);
        assert!((obs[8 + 10 + 5] - 0.5).abs() < 0.01, "{:?}", &obs[18..28]);
        assert!(obs[8..18].iter().all(|v| *v == 0.0));
        e.set_objects(vec![[0.2, 0.0]], vec![]);
        let s = e.step(&[0.0, 0.0], &mut obs);
        assert!(s.done && s.reward == 1.0);
        assert_eq!(e.caught(), [2, 1], "the episode's tally");
        e.reset(&mut Rng::new(1), &mut obs);
        assert_eq!(e.caught(), [0, 0], "reset clears the tally");
    }

    #[test]
    fn an_ant_that_falls_pays_ten_and_ends_the_episode() {
        let mut e = GatherEnv::new(GatherConfig::paper(Robot::Ant)).unwrap();
        assert_eq!(e.obs_dim(), 47);
        let mut obs = vec![0.0; 47];
        let mut qpos = e.sim().qpos().to_vec();
        qpos[2] = 0.1; // torso on the floor
        e.sim_mut().set_state(&qpos, &[0.0; 14]);
        e.set_objects(vec![[5.0, 5.0]], vec![]);
        let s = e.step(&[0.0; 8], &mut obs);
        assert!(s.done && s.reward == -10.0, "{s:?}");
    }

    #[test]
    fn reset_places_fresh_objects() {
        let mut e = GatherEnv::new(GatherConfig::benchmark(Robot::Snake)).unwrap();
        assert_eq!(e.obs_dim(), 32);
        let mut obs = vec![0.0; 32];
        e.reset(&mut Rng::new(1), &mut obs);
        assert_eq!((e.apples().len(), e.bombs().len()), (8, 8));
    }
}
