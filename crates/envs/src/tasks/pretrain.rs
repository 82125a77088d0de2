//! The skill pre-training task (paper §4.2, SPEC §2.5): a plain environment whose only signal is
//! the speed of the robot's centre of mass.
//!
//! | | |
//! |---|---|
//! | observation | [`ObservationKind::Ego`] `concat(qpos[2:], qvel)` (default) or `Full` |
//! | action | `a ∈ [-1, 1]^nu`, scaled to the control range `±50` and clipped |
//! | reward | `‖v_CoM‖₂ − ctrl_cost_coef · ‖clip(a, −1, 1)‖²` |
//! | start | `qpos0 + N(0, 0.01²)`, `qvel ~ N(0, 0.1²)` |
//! | termination | none for Swimmer/Snake (the sampler cuts paths at the maximum length); the Ant ends when it falls |

use std::sync::Arc;

use mujoco_rs::prelude::MjModel;
use snn4hrl_core::{Env, Rng, Step};

use crate::{EnvError, ObservationKind, Physics, Robot, Sim};

/// Settings of the pre-training task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PretrainConfig {
    /// Which robot.
    pub robot: Robot,
    /// Which engine steps it (default: planar for the Swimmer and Snake, MuJoCo for the Ant).
    pub physics: Physics,
    /// Which observation (default: ego, as for skills that will be hierarchised; SPEC §2.4).
    pub observation: ObservationKind,
    /// Control cost coefficient (default 0.005; SPEC §2.5).
    pub ctrl_cost_coef: f64,
    /// Standard deviation of the qpos reset noise (default 0.01; rllab `MujocoEnv`).
    pub reset_pos_noise: f64,
    /// Standard deviation of the qvel reset noise (default 0.1; rllab `MujocoEnv`).
    pub reset_vel_noise: f64,
}

impl PretrainConfig {
    /// The paper's settings for `robot`.
    pub fn new(robot: Robot) -> Self {
        PretrainConfig {
            robot,
            physics: Physics::default_for(robot),
            observation: ObservationKind::Ego,
            ctrl_cost_coef: 0.005,
            reset_pos_noise: 0.01,
            reset_vel_noise: 0.1,
        }
    }
}

/// The pre-training environment.
pub struct PretrainEnv {
    config: PretrainConfig,
    sim: Sim,
}

impl PretrainEnv {
    /// Compiles the robot's model (use [`PretrainEnv::with_model`] to share one across workers).
    pub fn new(config: PretrainConfig) -> Result<Self, EnvError> {
        Self::with_model(config, config.robot.model()?)
    }

    /// An environment over an already compiled (shared) model of `config.robot`.
    pub fn with_model(config: PretrainConfig, model: Arc<MjModel>) -> Result<Self, EnvError> {
        Ok(PretrainEnv { config, sim: config.robot.sim(model, config.physics)? })
    }

    /// The simulation (read-only), for diagnostics and tests.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulation, mutable (benchmarks replay raw controls on it).
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// The controls the last step applied (after scaling and clipping).
    pub fn last_ctrl(&self) -> &[f64] {
        self.sim.last_ctrl()
    }

    /// The task settings.
    pub fn config(&self) -> &PretrainConfig {
        &self.config
    }
}

/// Maps a policy action in `[-1, 1]` to the control range and clips it (SPEC §2).
pub fn scale_action(action: &[f64], low: &[f64], high: &[f64], ctrl: &mut [f64]) {
    for i in 0..ctrl.len() {
        let c = low[i] + (action[i] + 1.0) * 0.5 * (high[i] - low[i]);
        ctrl[i] = c.clamp(low[i], high[i]);
    }
}

/// `‖v_CoM‖₂ − coef · ‖clip(a, −1, 1)‖²`.
pub fn speed_reward(com_velocity: [f64; 3], action: &[f64], ctrl_cost_coef: f64) -> f64 {
    let speed = com_velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
    let ctrl_cost: f64 = action.iter().map(|a| a.clamp(-1.0, 1.0).powi(2)).sum();
    speed - ctrl_cost_coef * ctrl_cost
}

impl Env for PretrainEnv {
    fn obs_dim(&self) -> usize {
        self.config.robot.obs_dim(self.config.observation)
    }

    fn action_dim(&self) -> usize {
        self.sim.action_dim()
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        self.sim.reset_with_noise(rng, self.config.reset_pos_noise, self.config.reset_vel_noise);
        self.config.robot.observe(&self.sim, self.config.observation, obs);
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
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
}

impl PretrainEnv {
    /// The rest of a step once the simulation has taken `action`: the observation, the reward
    /// and whether the robot fell.
    pub(crate) fn after_act(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        self.config.robot.observe(&self.sim, self.config.observation, obs);
        let reward = self.config.robot.pretrain_reward(&self.sim, action, self.config.ctrl_cost_coef);
        Step { reward, done: self.config.robot.has_fallen(&self.sim), com: self.com() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(robot: Robot) -> PretrainEnv {
        PretrainEnv::new(PretrainConfig::new(robot)).expect("model compiles")
    }

    #[test]
    fn dimensions_match_the_spec() {
        // SPEC §2.1/2.2/2.4: Swimmer ego 8, full 13, nu 2; Snake ego 12, full 17, nu 4.
        for (robot, ego, full, nu) in [(Robot::Swimmer, 8, 13, 2), (Robot::Snake, 12, 17, 4)] {
            let e = env(robot);
            assert_eq!(e.obs_dim(), ego);
            assert_eq!(e.action_dim(), nu);
            assert_eq!(robot.obs_dim(ObservationKind::Full), full);
            assert_eq!(e.sim().qpos().len(), robot.nq());
            assert_eq!(e.sim().qvel().len(), robot.nq());
        }
    }

    #[test]
    fn link_masses_and_start_com() {
        // Capsule r = 0.1, length 1, density 1000: 1000·(π·0.01·1 + 4/3·π·0.001) ≈ 35.6 kg.
        let per_link = 1000.0 * (std::f64::consts::PI * 0.01 + 4.0 / 3.0 * std::f64::consts::PI * 0.001);
        for (robot, links, com_x) in [(Robot::Swimmer, 3.0, 0.0), (Robot::Snake, 5.0, -1.0)] {
            let e = env(robot);
            let mass: f64 = e.sim().model().body_mass().iter().sum();
            assert!((mass - links * per_link).abs() < 1e-6, "{robot:?} mass {mass}");
            let com = e.sim().com();
            assert!((com[0] - com_x).abs() < 1e-9 && com[1].abs() < 1e-9, "{robot:?} com {com:?}");
        }
    }

    #[test]
    fn reward_is_com_speed_minus_control_cost() {
        // Set a pure translation qvel = (0.3, -0.4, 0, 0, 0): every body moves at (0.3, -0.4),
        // so the CoM speed is 0.5 exactly, before the step. After a step the fluid slows it; the
        // reward must equal the speed read from MuJoCo minus 0.005·‖clip(a)‖².
        let mut e = env(Robot::Swimmer);
        let qpos = vec![0.0; 5];
        e.sim_mut().set_state(&qpos, &[0.3, -0.4, 0.0, 0.0, 0.0]);
        let v = e.sim().com_velocity();
        assert!((v[0] - 0.3).abs() < 1e-12 && (v[1] + 0.4).abs() < 1e-12);
        let mut obs = vec![0.0; e.obs_dim()];
        let action = [2.0, -0.5]; // first entry is clipped to 1 in the cost and in the control
        let step = e.step(&action, &mut obs);
        let v = e.sim().com_velocity();
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let expected = speed - 0.005 * (1.0 + 0.25);
        assert!((step.reward - expected).abs() < 1e-12, "{} vs {}", step.reward, expected);
        assert!(speed > 0.0 && speed < 0.5, "fluid drag must slow the swimmer: {speed}");
        assert_eq!(e.last_ctrl(), &[50.0, -25.0]);
        assert!(!step.done);
    }

    #[test]
    fn action_scaling_and_clipping() {
        let (lo, hi) = ([-50.0, -50.0], [50.0, 50.0]);
        let mut c = [0.0; 2];
        scale_action(&[0.5, -3.0], &lo, &hi, &mut c);
        assert_eq!(c, [25.0, -50.0]);
        // Asymmetric range [0, 10]: a = 0 maps to the middle.
        let mut c = [0.0];
        scale_action(&[0.0], &[0.0], &[10.0], &mut c);
        assert_eq!(c, [5.0]);
    }

    #[test]
    fn reset_noise_has_the_right_scale() {
        // 2000 resets: qpos noise sd 0.01, qvel noise sd 0.1 (each within 10%).
        let mut e = env(Robot::Swimmer);
        let mut obs = vec![0.0; e.obs_dim()];
        let mut rng = Rng::new(5);
        let (mut sq_pos, mut sq_vel, mut n) = (0.0, 0.0, 0.0);
        for _ in 0..2000 {
            e.reset(&mut rng, &mut obs);
            sq_pos += e.sim().qpos().iter().map(|q| q * q).sum::<f64>();
            sq_vel += e.sim().qvel().iter().map(|q| q * q).sum::<f64>();
            n += 5.0;
        }
        let (sd_pos, sd_vel) = ((sq_pos / n).sqrt(), (sq_vel / n).sqrt());
        assert!((sd_pos - 0.01).abs() < 0.001, "qpos sd {sd_pos}");
        assert!((sd_vel - 0.1).abs() < 0.01, "qvel sd {sd_vel}");
        // The ego observation is qpos[2:] then qvel.
        assert_eq!(&obs[..3], &e.sim().qpos()[2..]);
        assert_eq!(&obs[3..], e.sim().qvel());
    }

    #[test]
    fn ant_dimensions_start_pose_and_reward_terms() {
        // SPEC §2.3/§2.4: qpos 15, nv 14, nu 8, ego obs 27; starts at torso height 0.55.
        let mut e = env(Robot::Ant);
        assert_eq!((e.obs_dim(), e.action_dim()), (27, 8));
        assert_eq!((e.sim().qpos().len(), e.sim().qvel().len()), (15, 14));
        assert!((e.sim().qpos()[2] - 0.55).abs() < 1e-12);
        let mut obs = vec![0.0; 27];
        e.reset(&mut Rng::new(1), &mut obs);
        let q = &e.sim().qpos()[3..7];
        assert!((q.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-12, "quaternion renormalised");
        // Standing still with zero action: reward = speed − 0 − contact cost + 0.05, the speed and
        // contact cost being what MuJoCo reports.
        let mut s = e.step(&[0.0; 8], &mut obs);
        for _ in 0..20 {
            s = e.step(&[0.0; 8], &mut obs);
        }
        let v = e.sim().com_velocity();
        let want = (v[0] * v[0] + v[1] * v[1]).sqrt() - 5e-4 * e.sim().contact_force_cost() + 0.05;
        assert!((s.reward - want).abs() < 1e-12, "{} vs {want}", s.reward);
        assert!(e.sim().contact_force_cost() > 0.0, "the feet touch the floor");
        assert!(!s.done, "standing is not falling");
    }

    #[test]
    fn ant_falls_outside_the_height_band_and_heading_follows_the_quaternion() {
        let mut e = env(Robot::Ant);
        let mut qpos = e.sim().qpos().to_vec();
        // Yaw θ: quaternion (cos θ/2, 0, 0, sin θ/2) → heading θ.
        let theta: f64 = 0.7;
        qpos[3..7].copy_from_slice(&[(theta / 2.0).cos(), 0.0, 0.0, (theta / 2.0).sin()]);
        e.sim_mut().set_state(&qpos, &[0.0; 14]);
        assert!((Robot::Ant.heading(e.sim()) - theta).abs() < 1e-12);
        assert!(!Robot::Ant.has_fallen(e.sim()));
        qpos[2] = 0.2;
        e.sim_mut().set_state(&qpos, &[0.0; 14]);
        assert!(Robot::Ant.has_fallen(e.sim()), "torso below 0.3");
        qpos[2] = 1.2;
        e.sim_mut().set_state(&qpos, &[0.0; 14]);
        assert!(Robot::Ant.has_fallen(e.sim()), "torso above 1.0");
        qpos[2] = f64::NAN;
        e.sim_mut().set_state(&qpos, &[0.0; 14]);
        assert!(Robot::Ant.has_fallen(e.sim()), "non-finite state");
        // The swimmers never fall.
        assert!(!Robot::Swimmer.has_fallen(env(Robot::Swimmer).sim()));
    }

    #[test]
    fn same_seed_same_trajectory() {
        let run = || {
            let mut e = env(Robot::Snake);
            let mut obs = vec![0.0; e.obs_dim()];
            let mut rng = Rng::new(9);
            e.reset(&mut rng, &mut obs);
            let mut total = 0.0;
            for _ in 0..20 {
                let a: Vec<f64> = (0..4).map(|_| rng.normal()).collect();
                total += e.step(&a, &mut obs).reward;
            }
            (total, obs)
        };
        assert_eq!(run(), run());
    }
}
