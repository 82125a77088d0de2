//! One simulation instance: an `MjData` over a shared `MjModel`.
//!
//! A step sets the controls, runs `frame_skip` × `mj_step`, then recomputes the stages the
//! tasks read — `mj_kinematics`, `mj_comPos`, `mj_comVel`, `mj_subtreeVel` — so that the centre
//! of mass and its velocity belong to the new state (`mj_step` leaves position-stage quantities
//! one state behind, and fills `subtree_linvel` only when a sensor asks for it; SPEC §1). This is
//! the part of `mj_forward` those quantities depend on, without collision, constraint and
//! acceleration stages that the next `mj_step` recomputes anyway.

use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel};
use snn4hrl_core::Rng;

use crate::SimLanes;
use crate::physics::{PlanarStepper, SubstepCounts};
use crate::planar::PlanarModel;
use crate::tasks::pretrain::scale_action;
use crate::{EnvError, Physics};

/// A MuJoCo state stepped in control intervals of `frame_skip` physics steps.
pub struct Sim {
    data: MjData<Arc<MjModel>>,
    frame_skip: usize,
    root_body: usize,
    start_qpos: Vec<f64>,
    contact_forces: bool,
    ctrl_low: Vec<f64>,
    ctrl_high: Vec<f64>,
    ctrl: Vec<f64>,
    planar: Option<PlanarStepper>,
    counts: SubstepCounts,
    /// The lanes this simulation lends a group it leads in [`Sim::act_all`] (made on first use).
    lanes: Option<Box<SimLanes>>,
}

impl Sim {
    /// A fresh state of `model`; `root_body` is the body whose subtree is the robot. Resets
    /// start from `start_qpos` (default: the model's `qpos0`). With `contact_forces`, every
    /// refresh runs the full `mj_forward` and `mj_rnePostConstraint` so `cfrc_ext` is current
    /// (the Ant's contact cost). With [`Physics::Planar`] the planar solver steps the model
    /// where it can, or the model is refused with what it lacks.
    pub fn new(
        model: Arc<MjModel>,
        frame_skip: usize,
        root_body: usize,
        start_qpos: Option<Vec<f64>>,
        contact_forces: bool,
        physics: Physics,
    ) -> Result<Self, EnvError> {
        let planar = match physics {
            Physics::MuJoCo => None,
            Physics::Planar => Some(PlanarStepper::new(&model)?),
        };
        let start_qpos = start_qpos.unwrap_or_else(|| model.qpos0().to_vec());
        let (ctrl_low, ctrl_high): (Vec<f64>, Vec<f64>) =
            model.actuator_ctrlrange().iter().map(|r| (r[0], r[1])).unzip();
        let ctrl = vec![0.0; ctrl_low.len()];
        let mut data = MjData::new(model);
        data.qpos_mut().copy_from_slice(&start_qpos);
        data.forward();
        let mut sim = Sim {
            data,
            frame_skip,
            root_body,
            start_qpos,
            contact_forces,
            ctrl_low,
            ctrl_high,
            ctrl,
            planar,
            counts: SubstepCounts::default(),
            lanes: None,
        };
        sim.refresh();
        Ok(sim)
    }

    /// Which engine steps this simulation.
    pub fn physics(&self) -> Physics {
        if self.planar.is_some() { Physics::Planar } else { Physics::MuJoCo }
    }

    /// On the planar path, sends every joint-limit substep to MuJoCo (`false`) instead of
    /// solving it natively (`true`, the default); `snn4hrl bench` measures the difference.
    pub fn set_native_limits(&mut self, native: bool) {
        if let Some(p) = &mut self.planar {
            p.set_native_limits(native);
        }
    }

    /// How many substeps each path has taken since the simulation was made (or the counts
    /// were taken).
    pub fn substep_counts(&self) -> SubstepCounts {
        self.counts
    }

    /// The counts so far, and zero.
    pub fn take_substep_counts(&mut self) -> SubstepCounts {
        std::mem::take(&mut self.counts)
    }

    /// The model.
    pub fn model(&self) -> &MjModel {
        self.data.model()
    }

    /// The MuJoCo state, read-only. On the planar path, positions, the centre of mass and its
    /// velocity are current after every step; the acceleration-stage fields (`qacc`, `qfrc_*`,
    /// `actuator_force`, `efc_*`) are those of the last substep MuJoCo took.
    pub fn data(&self) -> &MjData<Arc<MjModel>> {
        &self.data
    }

    /// The MuJoCo state, mutable for the renderer (which updates its visual stages).
    #[cfg(feature = "render")]
    pub(crate) fn data_mut(&mut self) -> &mut MjData<Arc<MjModel>> {
        &mut self.data
    }

    /// The robot's root body (the one cameras follow).
    pub fn root_body(&self) -> usize {
        self.root_body
    }

    /// Physics steps per control step.
    pub fn frame_skip(&self) -> usize {
        self.frame_skip
    }

    /// Seconds of simulated time per control step (timestep × frame skip).
    pub fn step_seconds(&self) -> f64 {
        self.model().opt().timestep * self.frame_skip as f64
    }

    /// Resets to `start_qpos + N(0, pos_noise²)`, `qvel = N(0, vel_noise²)` (rllab
    /// `MujocoEnv`); quaternions of free joints are renormalised (SPEC §2 allows it).
    pub fn reset_with_noise(&mut self, rng: &mut Rng, pos_noise: f64, vel_noise: f64) {
        self.data.reset();
        if let Some(p) = &mut self.planar {
            p.reset();
        }
        let nq = self.data.qpos().len();
        let mut qpos = vec![0.0; nq];
        for i in 0..nq {
            qpos[i] = self.start_qpos[i] + pos_noise * rng.normal();
        }
        self.data.model().normalize_quat(&mut qpos);
        self.data.qpos_mut().copy_from_slice(&qpos);
        for v in self.data.qvel_mut() {
            *v = vel_noise * rng.normal();
        }
        self.refresh();
    }

    /// Sets the state directly (tests, diagnostics) and recomputes derived quantities.
    pub fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) {
        self.data.qpos_mut().copy_from_slice(qpos);
        self.data.qvel_mut().copy_from_slice(qvel);
        self.refresh();
    }

    /// Number of actuators.
    pub fn action_dim(&self) -> usize {
        self.ctrl.len()
    }

    /// Scales a policy action in `[-1, 1]` to the control range, clips it (SPEC §2), and
    /// advances one control step.
    pub fn act(&mut self, action: &[f64]) {
        self.set_action(action);
        self.step_raw_set();
        self.refresh();
    }

    /// [`Sim::act`] of several simulations, `actions[i·A..(i+1)·A]` for `sims[i]`: where they
    /// are planar simulations of one model (one `MjModel`, one frame skip), their substeps run
    /// in the lanes of vector registers ([`SimLanes`], [`crate::lane_width`] wide), which leaves
    /// each one bitwise where [`Sim::act`] would.
    pub fn act_all(sims: &mut [&mut Sim], actions: &[f64]) {
        Sim::step_raw_all(sims, actions);
        for sim in sims.iter_mut() {
            sim.refresh();
        }
    }

    /// [`Sim::act_all`] without the refresh: the raw substeps of every simulation under its
    /// scaled and clipped action (the physics floor `snn4hrl bench` measures).
    pub fn step_raw_all(sims: &mut [&mut Sim], actions: &[f64]) {
        let Some(first) = sims.first() else { return };
        let a = first.action_dim();
        for (i, sim) in sims.iter_mut().enumerate() {
            sim.set_action(&actions[i * a..(i + 1) * a]);
        }
        match Sim::lanes_for(sims) {
            Some(mut lanes) => {
                lanes.step_raw(sims);
                sims[0].lanes = Some(lanes);
            }
            None => sims.iter_mut().for_each(|s| s.step_raw_set()),
        }
    }

    /// Where the substeps of the groups this simulation led went (it leads a group it comes
    /// first in), and zero.
    pub fn take_lane_counts(&mut self) -> crate::LaneCounts {
        self.lanes.as_mut().map(|l| l.take_counts()).unwrap_or_default()
    }

    /// The first simulation's lanes, taken out, if the group can share them.
    fn lanes_for(sims: &mut [&mut Sim]) -> Option<Box<SimLanes>> {
        let (first, rest) = sims.split_first_mut()?;
        let shared = |s: &&mut Sim| {
            std::ptr::eq(s.data.model(), first.data.model()) && s.frame_skip == first.frame_skip && s.planar.is_some()
        };
        if rest.is_empty() || first.planar.is_none() || !rest.iter().all(shared) {
            return None;
        }
        if first.lanes.is_none() {
            first.lanes = SimLanes::new(first).map(Box::new);
        }
        first.lanes.take()
    }

    /// The first part of [`Sim::act`]: scales and clips `action` into the controls, which the
    /// next [`Sim::step_raw_set`] (or [`crate::SimLanes::step_raw`]) applies.
    pub fn set_action(&mut self, action: &[f64]) {
        scale_action(action, &self.ctrl_low, &self.ctrl_high, &mut self.ctrl);
        self.data.ctrl_mut().copy_from_slice(&self.ctrl);
    }

    /// Advances `frame_skip` raw substeps with the controls already set.
    pub fn step_raw_set(&mut self) {
        match &mut self.planar {
            Some(p) => p.step(&mut self.data, self.frame_skip, &mut self.counts),
            None => {
                for _ in 0..self.frame_skip {
                    self.data.step();
                }
                self.counts.mujoco += self.frame_skip as u64;
            }
        }
    }

    /// The planar model, on the planar path.
    pub(crate) fn planar_model(&self) -> Option<&Arc<PlanarModel>> {
        self.planar.as_ref().map(PlanarStepper::planar_model)
    }

    /// The planar stepper, the MuJoCo state and the substep counts, for lanes.
    ///
    /// # Panics
    /// On a simulation stepped by MuJoCo.
    pub(crate) fn planar_parts(&mut self) -> (&mut PlanarStepper, &mut MjData<Arc<MjModel>>, &mut SubstepCounts) {
        let planar = self.planar.as_mut().expect("lanes step planar simulations only");
        (planar, &mut self.data, &mut self.counts)
    }

    /// The controls the last [`Sim::act`] applied (after scaling and clipping).
    pub fn last_ctrl(&self) -> &[f64] {
        &self.ctrl
    }

    /// Applies `ctrl` and advances one control step.
    pub fn step(&mut self, ctrl: &[f64]) {
        self.step_raw(ctrl);
        self.refresh();
    }

    /// Advances `frame_skip` raw substeps with `ctrl` and nothing else (the physics floor
    /// measured by `snn4hrl bench`): `mj_step`, or the planar solver.
    pub fn step_raw(&mut self, ctrl: &[f64]) {
        self.data.ctrl_mut().copy_from_slice(ctrl);
        self.step_raw_set();
    }

    /// Recomputes positions, the CoM and its velocity for the current state (after
    /// [`Sim::step_raw`]).
    pub fn refresh(&mut self) {
        if self.contact_forces {
            self.data.forward();
            self.data.rne_post_constraint();
        } else {
            self.data.kinematics();
            self.data.com_pos();
            self.data.com_vel();
        }
        self.data.subtree_vel();
    }

    /// `Σ clip(cfrc_ext, −1, 1)²` over all bodies (needs `contact_forces`).
    pub fn contact_force_cost(&self) -> f64 {
        self.data.cfrc_ext().iter().flatten().map(|f| f.clamp(-1.0, 1.0).powi(2)).sum()
    }

    /// Root position and orientation quaternion of a free-floating robot (`qpos[0..7]`).
    pub fn root_quat(&self) -> [f64; 4] {
        let q = self.data.qpos();
        [q[3], q[4], q[5], q[6]]
    }

    /// Centre of mass of the robot (subtree of the root body), world frame.
    pub fn com(&self) -> [f64; 3] {
        self.data.subtree_com()[self.root_body]
    }

    /// Linear velocity of the robot's centre of mass, world frame.
    pub fn com_velocity(&self) -> [f64; 3] {
        self.data.subtree_linvel()[self.root_body]
    }

    /// Generalised positions.
    pub fn qpos(&self) -> &[f64] {
        self.data.qpos()
    }

    /// Generalised velocities.
    pub fn qvel(&self) -> &[f64] {
        self.data.qvel()
    }
}
