//! The robots of the paper and what a task needs to know about them.
//!
//! | robot   | links | qpos | nv | nu | ego obs | full obs | MJCF |
//! |---------|-------|------|----|----|---------|----------|------|
//! | swimmer | 3     | 5    | 5  | 2  | 8       | 13       | `assets/swimmer.xml` |
//! | snake   | 5     | 7    | 7  | 4  | 12      | 17       | `assets/snake.xml` |
//!
//! Ego observation (SPEC §2.4): `concat(qpos[2:], qvel)` — everything but the root x, y.
//! Full observation: `concat(qpos, qvel, com)` with the 3-d centre of mass.

use std::str::FromStr;
use std::sync::Arc;

use mujoco_rs::prelude::{MjModel, MjtObjBase};

use crate::{EnvError, Sim};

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
}

impl FromStr for Robot {
    type Err = EnvError;
    fn from_str(s: &str) -> Result<Self, EnvError> {
        match s {
            "swimmer" => Ok(Robot::Swimmer),
            "snake" => Ok(Robot::Snake),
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
        }
    }

    /// The robot's MJCF text, with `<!--TASK_WORLDBODY-->` and `<!--TASK_CONTACT-->` markers
    /// where tasks insert their bodies and contact pairs.
    pub fn mjcf(self) -> &'static str {
        match self {
            Robot::Swimmer => include_str!("../../assets/swimmer.xml"),
            Robot::Snake => include_str!("../../assets/snake.xml"),
        }
    }

    /// Physics steps per control step (SPEC §2.1: 50 → control dt 0.05 s).
    pub fn frame_skip(self) -> usize {
        50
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
        }
    }

    /// Number of generalised positions.
    pub fn nq(self) -> usize {
        match self {
            Robot::Swimmer => 5,
            Robot::Snake => 7,
        }
    }

    /// Number of actuators.
    pub fn nu(self) -> usize {
        self.nq() - 3
    }

    /// Observation length for `kind`.
    pub fn obs_dim(self, kind: ObservationKind) -> usize {
        let (nq, nv) = (self.nq(), self.nq());
        match kind {
            ObservationKind::Ego => nq - 2 + nv,
            ObservationKind::Full => nq + nv + 3,
        }
    }

    /// Compiles the robot's plain model (markers left empty).
    pub fn model(self) -> Result<Arc<MjModel>, EnvError> {
        compile(self, self.mjcf())
    }

    /// A simulation of `model` (compiled from this robot's MJCF, maybe with task additions).
    pub fn sim(self, model: Arc<MjModel>) -> Result<Sim, EnvError> {
        let root = model.name_to_id(MjtObjBase::mjOBJ_BODY, self.root_body()).ok_or_else(|| {
            EnvError::MissingBody { robot: self.name().into(), body: self.root_body().into() }
        })?;
        Ok(Sim::new(model, self.frame_skip(), root))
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

    /// Heading angle used by the task sensors: the root hinge `qpos[2]`.
    pub fn heading(self, sim: &Sim) -> f64 {
        sim.qpos()[2]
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
