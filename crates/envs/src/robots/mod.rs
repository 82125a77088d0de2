//! The robots of the paper and what a task needs to know about them.
//!
//! | robot   | links | qpos | nv | nu | ego obs | full obs | frame skip | MJCF |
//! |---------|-------|------|----|----|---------|----------|------------|------|
//! | swimmer | 3     | 5    | 5  | 2  | 8       | 13       | 50         | `assets/swimmer.xml` |
//! | snake   | 5     | 7    | 7  | 4  | 12      | 17       | 50         | `assets/snake.xml` |
//! | ant     | 1 + 4×3 | 15 | 14 | 8  | 27      | 32       | 1          | `assets/ant.xml` |
//!
//! Ego observation (SPEC §2.4): `concat(qpos[2:], qvel)` — everything but the root x, y.
//! Full observation: `concat(qpos, qvel, com)` with the 3-d centre of mass.
//!
//! Pre-training reward (SPEC §2.5): Swimmer/Snake `‖v_CoM‖ − c‖clip(a)‖²`; Ant
//! `‖v_CoM,xy‖ − c‖clip(a)‖² − 5e-4·Σ clip(cfrc_ext, ±1)² + 0.05`, and the Ant falls (ends the
//! episode) when its state is not finite or the torso height leaves [0.3, 1.0].

use std::str::FromStr;
use std::sync::Arc;

use mujoco_rs::prelude::{MjModel, MjtObjBase};

use crate::tasks::pretrain::speed_reward;
use crate::{EnvError, Physics, Sim};

/// Which observation a robot reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObservationKind {
    /// `concat(qpos[2:], qvel)`: what skills that will be hierarchised see.
    Ego,
    /// `concat(qpos, qvel, com)`: the benchmark setting.
    Full,
}

impl FromStr for ObservationKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ego" => Ok(ObservationKind::Ego),
            "full" => Ok(ObservationKind::Full),
            _ => Err(format!("unknown observation `{s}` (known: ego, full)")),
        }
    }
}

/// A robot of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Robot {
    /// 3-link swimmer in a viscous fluid (SPEC §2.1).
    Swimmer,
    /// 5-link snake, the swimmer's longer sibling (SPEC §2.2).
    Snake,
    /// Four-legged ant walking on a floor (SPEC §2.3).
    Ant,
}

/// Start pose of the Ant (SPEC §2.3): torso at 0.55, ankles at ±1 rad.
const ANT_INIT_QPOS: [f64; 15] = [0.0, 0.0, 0.55, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0];

impl FromStr for Robot {
    type Err = EnvError;
    fn from_str(s: &str) -> Result<Self, EnvError> {
        match s {
            "swimmer" => Ok(Robot::Swimmer),
            "snake" => Ok(Robot::Snake),
            "ant" => Ok(Robot::Ant),
            _ => Err(EnvError::UnknownRobot(s.to_string())),
        }
    }
}

impl Robot {
    /// Lower-case name as used in presets and checkpoints.
    pub fn name(self) -> &'static str {
        match self {
            Robot::Swimmer => "swimmer",
            Robot::Snake => "snake",
            Robot::Ant => "ant",
        }
    }

    /// The robot's MJCF text, with `<!--TASK_WORLDBODY-->` and `<!--TASK_CONTACT-->` markers
    /// where tasks insert their bodies and contact pairs.
    pub fn mjcf(self) -> &'static str {
        match self {
            Robot::Swimmer => include_str!("../../assets/swimmer.xml"),
            Robot::Snake => include_str!("../../assets/snake.xml"),
            Robot::Ant => include_str!("../../assets/ant.xml"),
        }
    }

    /// Physics steps per control step (SPEC §2.1: 50 → control dt 0.05 s; Ant: 1 × 0.02 s).
    pub fn frame_skip(self) -> usize {
        match self {
            Robot::Swimmer | Robot::Snake => 50,
            Robot::Ant => 1,
        }
    }

    /// Name of the root body whose subtree CoM is the robot's CoM.
    pub fn root_body(self) -> &'static str {
        "torso"
    }

    /// Names of the robot's geoms (the ones tasks pair with walls for contacts).
    pub fn geom_names(self) -> &'static [&'static str] {
        match self {
            Robot::Swimmer => &["torso_geom", "mid_geom", "back_geom"],
            Robot::Snake => &["torso_geom", "mid_geom", "back_geom", "back2_geom", "back3_geom"],
            Robot::Ant => &[
                "torso_geom",
                "aux_1_geom",
                "left_leg_geom",
                "left_ankle_geom",
                "aux_2_geom",
                "right_leg_geom",
                "right_ankle_geom",
                "aux_3_geom",
                "back_leg_geom",
                "third_ankle_geom",
                "aux_4_geom",
                "rightback_leg_geom",
                "fourth_ankle_geom",
            ],
        }
    }

    /// Number of generalised positions.
    pub fn nq(self) -> usize {
        match self {
            Robot::Swimmer => 5,
            Robot::Snake => 7,
            Robot::Ant => 15,
        }
    }

    /// Number of generalised velocities.
    pub fn nv(self) -> usize {
        match self {
            Robot::Swimmer | Robot::Snake => self.nq(),
            Robot::Ant => 14,
        }
    }

    /// Number of actuators.
    pub fn nu(self) -> usize {
        match self {
            Robot::Swimmer | Robot::Snake => self.nq() - 3,
            Robot::Ant => 8,
        }
    }

    /// Observation length for `kind`.
    pub fn obs_dim(self, kind: ObservationKind) -> usize {
        let (nq, nv) = (self.nq(), self.nv());
        match kind {
            ObservationKind::Ego => nq - 2 + nv,
            ObservationKind::Full => nq + nv + 3,
        }
    }

    /// Compiles the robot's plain model (markers left empty).
    pub fn model(self) -> Result<Arc<MjModel>, EnvError> {
        compile(self, self.mjcf())
    }

    /// A simulation of `model` (compiled from this robot's MJCF, maybe with task additions),
    /// stepped by `physics` (the Ant has no planar solver).
    pub fn sim(self, model: Arc<MjModel>, physics: Physics) -> Result<Sim, EnvError> {
        if self == Robot::Ant && physics == Physics::Planar {
            return Err(EnvError::PlanarRobot { robot: self.name().into() });
        }
        let root = model
            .name_to_id(MjtObjBase::mjOBJ_BODY, self.root_body())
            .ok_or_else(|| EnvError::MissingBody { robot: self.name().into(), body: self.root_body().into() })?;
        let start = match self {
            Robot::Ant => Some(ANT_INIT_QPOS.to_vec()),
            _ => None,
        };
        Sim::new(model, self.frame_skip(), root, start, self == Robot::Ant, physics)
    }

    /// Writes the observation of `kind` into `out` (length [`Robot::obs_dim`]).
    pub fn observe(self, sim: &Sim, kind: ObservationKind, out: &mut [f64]) {
        let (qpos, qvel) = (sim.qpos(), sim.qvel());
        match kind {
            ObservationKind::Ego => {
                let n = qpos.len() - 2;
                out[..n].copy_from_slice(&qpos[2..]);
                out[n..n + qvel.len()].copy_from_slice(qvel);
            }
            ObservationKind::Full => {
                let (nq, nv) = (qpos.len(), qvel.len());
                out[..nq].copy_from_slice(qpos);
                out[nq..nq + nv].copy_from_slice(qvel);
                out[nq + nv..nq + nv + 3].copy_from_slice(&sim.com());
            }
        }
    }

    /// Heading angle used by the task sensors: Swimmer/Snake the root hinge `qpos[2]`; Ant the
    /// body x-axis rotated by the root quaternion, projected on the plane.
    pub fn heading(self, sim: &Sim) -> f64 {
        match self {
            Robot::Swimmer | Robot::Snake => sim.qpos()[2],
            Robot::Ant => {
                let [w, x, y, z] = sim.root_quat();
                (2.0 * (x * y + w * z)).atan2(1.0 - 2.0 * (y * y + z * z))
            }
        }
    }

    /// True when the robot has fallen over (Ant: non-finite state or torso height outside
    /// [0.3, 1.0]; the swimmers never fall).
    pub fn has_fallen(self, sim: &Sim) -> bool {
        match self {
            Robot::Swimmer | Robot::Snake => false,
            Robot::Ant => {
                let finite = sim.qpos().iter().chain(sim.qvel()).all(|v| v.is_finite());
                !finite || !(0.3..=1.0).contains(&sim.qpos()[2])
            }
        }
    }

    /// The pre-training (proxy) reward of the current state after `action` (SPEC §2.5).
    pub fn pretrain_reward(self, sim: &Sim, action: &[f64], ctrl_cost_coef: f64) -> f64 {
        match self {
            Robot::Swimmer | Robot::Snake => speed_reward(sim.com_velocity(), action, ctrl_cost_coef),
            Robot::Ant => {
                let v = sim.com_velocity();
                speed_reward([v[0], v[1], 0.0], action, ctrl_cost_coef) - 5e-4 * sim.contact_force_cost() + 0.05
            }
        }
    }
}

/// The robot's MJCF with `worldbody` and `contact` text inserted at the task markers.
pub fn mjcf_with(robot: Robot, worldbody: &str, contact: &str) -> String {
    robot
        .mjcf()
        .replace("<!--TASK_WORLDBODY-->", worldbody)
        .replace("<!--TASK_CONTACT-->", &format!("<contact>{contact}</contact>"))
}

/// Compiles MJCF text for `robot`, mapping MuJoCo's message into [`EnvError::Model`].
pub(crate) fn compile(robot: Robot, xml: &str) -> Result<Arc<MjModel>, EnvError> {
    MjModel::from_xml_string(xml)
        .map(Arc::new)
        .map_err(|e| EnvError::Model { robot: robot.name().into(), message: e.to_string() })
}
