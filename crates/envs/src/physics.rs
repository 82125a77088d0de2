//! Which engine steps a simulation: MuJoCo itself, or the planar solver with MuJoCo taking the
//! substeps it cannot reproduce (SPEC §1: a specialised solver may step a model only where it
//! gives MuJoCo's result).

use std::str::FromStr;
use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel};

use crate::EnvError;
use crate::planar::{Handoff, PlanarModel, PlanarSolver, Substep};

/// The engine behind a [`crate::Sim`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Physics {
    /// Every substep is `mj_step`.
    #[default]
    MuJoCo,
    /// The planar solver ([`crate::planar`]) where it reproduces MuJoCo; MuJoCo for substeps
    /// that may touch a wall or leave MuJoCo's range. Swimmer and Snake only.
    Planar,
}

impl Physics {
    /// The default for new runs of `robot`: planar for the Swimmer and the Snake, MuJoCo for
    /// the Ant.
    pub fn default_for(robot: crate::Robot) -> Self {
        match robot {
            crate::Robot::Swimmer | crate::Robot::Snake => Physics::Planar,
            crate::Robot::Ant => Physics::MuJoCo,
        }
    }

    /// `mujoco` or `planar`, as in configs.
    pub fn name(self) -> &'static str {
        match self {
            Physics::MuJoCo => "mujoco",
            Physics::Planar => "planar",
        }
    }
}

impl FromStr for Physics {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "mujoco" => Ok(Physics::MuJoCo),
            "planar" => Ok(Physics::Planar),
            _ => Err(format!("unknown physics `{s}` (known: planar, mujoco)")),
        }
    }
}

/// How many substeps each path took.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SubstepCounts {
    /// Planar, no constraint active.
    pub smooth: u64,
    /// Planar, a joint limit active.
    pub limit: u64,
    /// Planar, a joint limit whose active set changes within the solve (MuJoCo's Newton
    /// iterations replayed).
    pub limit_iterated: u64,
    /// MuJoCo: a wall within reach.
    pub contact: u64,
    /// MuJoCo: a joint limit not solved natively.
    pub limit_handoff: u64,
    /// MuJoCo: a state out of range.
    pub out_of_range: u64,
    /// MuJoCo because the simulation runs on MuJoCo.
    pub mujoco: u64,
}

impl SubstepCounts {
    /// All substeps.
    pub fn total(&self) -> u64 {
        self.smooth
            + self.limit
            + self.limit_iterated
            + self.contact
            + self.limit_handoff
            + self.out_of_range
            + self.mujoco
    }

    /// `self + other`.
    pub fn add(&mut self, other: &SubstepCounts) {
        self.smooth += other.smooth;
        self.limit += other.limit;
        self.limit_iterated += other.limit_iterated;
        self.contact += other.contact;
        self.limit_handoff += other.limit_handoff;
        self.out_of_range += other.out_of_range;
        self.mujoco += other.mujoco;
    }

    /// One line: the share of each kind, e.g. `substeps: 93.1 % smooth, 6.9 % joint limit`.
    pub fn summary(&self) -> String {
        let total = self.total().max(1) as f64;
        let parts = [
            (self.smooth, "smooth"),
            (self.limit, "joint limit (planar)"),
            (self.limit_iterated, "joint limit, Newton iterations (planar)"),
            (self.contact, "wall contact (MuJoCo)"),
            (self.limit_handoff, "joint limit (MuJoCo)"),
            (self.out_of_range, "out of range (MuJoCo)"),
            (self.mujoco, "MuJoCo"),
        ];
        let shares: Vec<String> = parts
            .iter()
            .filter(|(n, _)| *n > 0)
            .map(|(n, what)| format!("{:.2} % {what}", 100.0 * *n as f64 / total))
            .collect();
        format!("{} substeps: {}", self.total(), shares.join(", "))
    }
}

/// The planar solver bridged to an `MjData`: the state is read from it, stepped, and written
/// back, and a substep the solver declines runs as `mj_step` on the same state.
pub(crate) struct PlanarStepper {
    solver: PlanarSolver,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    ctrl: Vec<f64>,
    /// The last substep was planar, so MuJoCo's warm start must come from its `qacc`.
    last_planar: bool,
}

impl PlanarStepper {
    pub(crate) fn new(model: &MjModel) -> Result<Self, EnvError> {
        let planar = PlanarModel::from_mujoco(model).map_err(EnvError::Planar)?;
        let (nq, nv) = (model.ffi().nq as usize, model.ffi().nv as usize);
        Ok(PlanarStepper {
            solver: PlanarSolver::new(Arc::new(planar)),
            qpos: vec![0.0; nq],
            qvel: vec![0.0; nv],
            ctrl: vec![0.0; model.ffi().nu as usize],
            last_planar: false,
        })
    }

    /// Sends joint-limit substeps to MuJoCo (`false`) or solves them (`true`, the default).
    pub(crate) fn set_native_limits(&mut self, native: bool) {
        self.solver.set_native_limits(native);
    }

    /// Forgets the warm start (after a reset).
    pub(crate) fn reset(&mut self) {
        self.last_planar = false;
    }

    /// `substeps` Euler steps of `data` with its current `ctrl`.
    pub(crate) fn step(&mut self, data: &mut MjData<Arc<MjModel>>, substeps: usize, counts: &mut SubstepCounts) {
        self.qpos.copy_from_slice(data.qpos());
        self.qvel.copy_from_slice(data.qvel());
        self.ctrl.copy_from_slice(data.ctrl());
        let warmstart = self.solver.model().warmstart;
        let h = data.model().opt().timestep;
        let mut planar_time = 0.0;
        for _ in 0..substeps {
            match self.solver.substep(&mut self.qpos, &mut self.qvel, &self.ctrl) {
                Substep::Smooth => counts.smooth += 1,
                Substep::Limit => counts.limit += 1,
                Substep::LimitIterated => counts.limit_iterated += 1,
                Substep::Handoff(why) => {
                    match why {
                        Handoff::Contact => counts.contact += 1,
                        Handoff::Limit => counts.limit_handoff += 1,
                        Handoff::OutOfRange => counts.out_of_range += 1,
                    }
                    data.qpos_mut().copy_from_slice(&self.qpos);
                    data.qvel_mut().copy_from_slice(&self.qvel);
                    if warmstart && self.last_planar {
                        data.qacc_warmstart_mut().copy_from_slice(self.solver.data().qacc());
                    }
                    data.set_time(data.time() + planar_time);
                    planar_time = 0.0;
                    data.step();
                    self.qpos.copy_from_slice(data.qpos());
                    self.qvel.copy_from_slice(data.qvel());
                    self.last_planar = false;
                    continue;
                }
            }
            self.last_planar = true;
            planar_time += h;
        }
        data.qpos_mut().copy_from_slice(&self.qpos);
        data.qvel_mut().copy_from_slice(&self.qvel);
        if warmstart && self.last_planar {
            data.qacc_warmstart_mut().copy_from_slice(self.solver.data().qacc());
        }
        data.set_time(data.time() + planar_time);
    }
}
