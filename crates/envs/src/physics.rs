//! Which engine steps a simulation: MuJoCo itself, or the planar solver with MuJoCo taking the
//! substeps it cannot reproduce (SPEC §1: a specialised solver may step a model only where it
//! gives MuJoCo's result).

use std::str::FromStr;
use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel};

use crate::EnvError;
use crate::capsule_poses::CapsulePoses;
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
    /// Planar, with wall contacts (MuJoCo's narrowphase).
    pub contact_planar: u64,
    /// MuJoCo: a wall within reach, its contacts not solved natively (see `Handoff::Contact`).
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
            + self.contact_planar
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
        self.contact_planar += other.contact_planar;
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
            (self.contact_planar, "wall contact (planar)"),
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
    /// The capsules' placement before a wall-contact substep's narrowphase (`None`: by
    /// `mj_kinematics`).
    poses: Option<CapsulePoses>,
}

impl PlanarStepper {
    pub(crate) fn new(model: &MjModel) -> Result<Self, EnvError> {
        let planar = PlanarModel::from_mujoco(model).map_err(EnvError::Planar)?;
        let (nq, nv) = (model.ffi().nq as usize, model.ffi().nv as usize);
        let poses = CapsulePoses::new(model, planar.capsules.iter().map(|c| c.geom));
        Ok(PlanarStepper {
            solver: PlanarSolver::new(Arc::new(planar)),
            qpos: vec![0.0; nq],
            qvel: vec![0.0; nv],
            ctrl: vec![0.0; model.ffi().nu as usize],
            last_planar: false,
            poses,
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
        self.begin(data);
        let mut planar_time = 0.0;
        for _ in 0..substeps {
            self.substep(data, counts, &mut planar_time);
        }
        self.finish(data, planar_time);
    }

    /// Takes the state and the controls of `data` (before a control step's substeps).
    #[inline(always)]
    pub(crate) fn begin(&mut self, data: &MjData<Arc<MjModel>>) {
        self.qpos.copy_from_slice(data.qpos());
        self.qvel.copy_from_slice(data.qvel());
        self.ctrl.copy_from_slice(data.ctrl());
    }

    /// The state and controls between [`Self::begin`] and [`Self::finish`].
    pub(crate) fn state_mut(&mut self) -> (&mut [f64], &mut [f64], &[f64]) {
        (&mut self.qpos, &mut self.qvel, &self.ctrl)
    }

    /// One substep of the state taken by [`Self::begin`]: the planar solver's, or MuJoCo's on
    /// `data` where the solver declines it. `planar_time` counts the planar substeps' time not
    /// yet added to `data`'s clock.
    pub(crate) fn substep(
        &mut self,
        data: &mut MjData<Arc<MjModel>>,
        counts: &mut SubstepCounts,
        planar_time: &mut f64,
    ) {
        let mut narrow = MujocoNarrowphase { data: &mut *data, poses: self.poses.as_mut() };
        match self.solver.substep_with(&mut self.qpos, &mut self.qvel, &self.ctrl, Some(&mut narrow)) {
            Substep::Smooth => counts.smooth += 1,
            Substep::Limit => counts.limit += 1,
            Substep::LimitIterated => counts.limit_iterated += 1,
            Substep::Contact => counts.contact_planar += 1,
            Substep::Handoff(why) => {
                match why {
                    Handoff::Contact => counts.contact += 1,
                    Handoff::Limit => counts.limit_handoff += 1,
                    Handoff::OutOfRange => counts.out_of_range += 1,
                }
                data.qpos_mut().copy_from_slice(&self.qpos);
                data.qvel_mut().copy_from_slice(&self.qvel);
                if self.solver.model().warmstart && self.last_planar {
                    data.qacc_warmstart_mut().copy_from_slice(self.solver.data().qacc());
                }
                data.set_time(data.time() + *planar_time);
                *planar_time = 0.0;
                data.step();
                self.qpos.copy_from_slice(data.qpos());
                self.qvel.copy_from_slice(data.qvel());
                self.last_planar = false;
                return;
            }
        }
        self.last_planar = true;
        *planar_time += data.model().opt().timestep;
    }

    /// What [`Self::substep`] records of substeps taken elsewhere (in lanes) from this state,
    /// `smooth` of them smooth and `limit` with joint limits, the last with acceleration `qacc`
    /// (the clock is the caller's to advance).
    #[inline(always)]
    pub(crate) fn taken_elsewhere(&mut self, qacc: &[f64], smooth: u64, limit: u64, counts: &mut SubstepCounts) {
        counts.smooth += smooth;
        counts.limit += limit;
        self.solver.set_qacc(qacc);
        self.last_planar = true;
    }

    /// Whether joint limits are solved natively (else their substeps go to MuJoCo).
    pub(crate) fn native_limits(&self) -> bool {
        self.solver.native_limits()
    }

    /// Writes the state back to `data`, with MuJoCo's warm start and clock.
    #[inline(always)]
    pub(crate) fn finish(&mut self, data: &mut MjData<Arc<MjModel>>, planar_time: f64) {
        data.qpos_mut().copy_from_slice(&self.qpos);
        data.qvel_mut().copy_from_slice(&self.qvel);
        if self.solver.model().warmstart && self.last_planar {
            data.qacc_warmstart_mut().copy_from_slice(self.solver.data().qacc());
        }
        data.set_time(data.time() + planar_time);
    }

    /// The planar model.
    pub(crate) fn planar_model(&self) -> &Arc<PlanarModel> {
        self.solver.model_arc()
    }
}

/// MuJoCo's capsule–box narrowphase on an `MjData`: the capsule's pose written into its
/// `geom_xpos` and `geom_xmat` (the next MuJoCo stage rewrites them), the box's as MuJoCo placed
/// it (world geoms never move; with `poses`, written back from the copy taken when they were
/// built).
pub(crate) struct MujocoNarrowphase<'a> {
    pub(crate) data: &'a mut MjData<Arc<MjModel>>,
    /// Places the capsules alone; without it, `mj_kinematics` places the whole model.
    pub(crate) poses: Option<&'a mut CapsulePoses>,
}

#[allow(unsafe_code)]
unsafe extern "C" {
    /// `mjc_CapsuleBox` (exported by libmujoco; MuJoCo's `mjfCollision` signature).
    fn mjc_CapsuleBox(
        m: *const mujoco_rs::mujoco_c::mjModel,
        d: *mut mujoco_rs::mujoco_c::mjData,
        con: *mut mujoco_rs::mujoco_c::mjPreContact,
        g1: std::os::raw::c_int,
        g2: std::os::raw::c_int,
        margin: f64,
    ) -> std::os::raw::c_int;
}

impl crate::planar::Narrowphase for MujocoNarrowphase<'_> {
    fn place(&mut self, qpos: &[f64]) {
        if let Some(poses) = self.poses.as_deref_mut() {
            poses.place(self.data, qpos);
            return;
        }
        self.data.qpos_mut().copy_from_slice(qpos);
        let model: *const mujoco_rs::mujoco_c::mjModel = self.data.model().ffi();
        // SAFETY: the model is the data's own, alive as long as the data.
        #[allow(unsafe_code)]
        unsafe {
            mujoco_rs::mujoco_c::mj_kinematics(model, self.data.ffi_mut());
        }
    }

    #[allow(unsafe_code)]
    fn capsule_box(
        &mut self,
        capsule: &crate::planar::WallCapsule,
        pair: &crate::planar::WallPair,
        out: &mut Vec<crate::planar::Contact>,
    ) {
        if let Some(poses) = self.poses.as_deref() {
            poses.place_box(self.data, pair.box_geom);
        }
        let model: *const mujoco_rs::mujoco_c::mjModel = self.data.model().ffi();
        let mut buf: [mujoco_rs::mujoco_c::mjPreContact; 8] = std::array::from_fn(|_| {
            mujoco_rs::mujoco_c::mjPreContact { dist: 0.0, pos: [0.0; 3], normal: [0.0; 3], tangent: [0.0; 3] }
        });
        // SAFETY: the capsule's and the box's geoms are geoms of this model (read from it),
        // placed by `place`, and MuJoCo's capsule–box collision writes at most two contacts
        // (the buffer holds eight).
        let n = unsafe {
            mjc_CapsuleBox(
                model,
                self.data.ffi_mut(),
                buf.as_mut_ptr(),
                capsule.geom as i32,
                pair.box_geom as i32,
                pair.margin,
            )
        };
        for c in &buf[..n.clamp(0, 8) as usize] {
            out.push(crate::planar::Contact { dist: c.dist, pos: c.pos, normal: c.normal, capsule: 0, pair: 0 });
        }
    }
}

#[cfg(test)]
mod contact_tests {
    use super::*;
    use crate::planar::{PlanarModel, PlanarSolver, Substep};
    use crate::{MazeConfig, MazeId, Robot, TaskConfig};
    use snn4hrl_core::Rng;

    #[test]
    fn substeps_with_wall_contacts_match_mujocos_acceleration() {
        // Random poses in and around the start cell of each maze, joints anywhere in their
        // range, velocities up to violent: MuJoCo's contacts (often several per capsule,
        // edges and faces, normals sideways and vertical) and its Newton solve, against the
        // planar path with MuJoCo's narrowphase.
        let (mut compared, mut many, mut iterated) = (0, 0, 0);
        for robot in [Robot::Swimmer, Robot::Snake] {
            for maze in [MazeId::Maze0, MazeId::Maze1, MazeId::Maze2] {
                let model = TaskConfig::Maze(MazeConfig::paper(robot, maze)).model().unwrap();
                let planar = Arc::new(PlanarModel::from_mujoco(&model).unwrap());
                let mut solver = PlanarSolver::new(planar.clone());
                let mut portable = PlanarSolver::new(planar.clone());
                portable.set_avx2(false);
                let (mut data, mut scratch) = (MjData::new(model.clone()), MjData::new(model.clone()));
                // The first solver's narrowphase places the capsules alone, on an `MjData` that
                // no MuJoCo stage ever runs on; the second's runs `mj_kinematics`.
                let mut placed = MjData::new(model.clone());
                let capsule_geoms = planar.capsules.iter().map(|c| c.geom);
                let mut poses = CapsulePoses::new(&model, capsule_geoms).unwrap();
                let (nv, nu) = (model.ffi().nv as usize, model.ffi().nu as usize);
                let reach = if robot == Robot::Swimmer { 1.5 } else { 5.0 };
                let mut rng = Rng::new(5);
                for _ in 0..600 {
                    let mut qpos = vec![0.0; nv];
                    qpos[0] = rng.uniform_range(-reach, reach);
                    qpos[1] = rng.uniform_range(-reach, reach);
                    qpos[2] = rng.uniform_range(-4.0, 4.0);
                    for j in 3..nv {
                        let [lo, hi] = model.jnt_range()[j];
                        qpos[j] = rng.uniform_range(lo, hi);
                    }
                    let scale = [0.1, 1.0, 10.0][rng.below(3)];
                    let qvel: Vec<f64> = (0..nv).map(|_| scale * rng.normal()).collect();
                    let ctrl: Vec<f64> = (0..nu).map(|_| rng.uniform_range(-50.0, 50.0)).collect();
                    data.qpos_mut().copy_from_slice(&qpos);
                    data.qvel_mut().copy_from_slice(&qvel);
                    data.ctrl_mut().copy_from_slice(&ctrl);
                    data.forward();
                    let ncon = data.ffi().ncon;
                    // A whole substep, in the AVX2 build where the CPU has it with the capsules
                    // placed alone, and in the portable one with `mj_kinematics`.
                    let (mut q, mut v) = (qpos.clone(), qvel.clone());
                    let kind = solver.substep_with(
                        &mut q,
                        &mut v,
                        &ctrl,
                        Some(&mut MujocoNarrowphase { data: &mut placed, poses: Some(&mut poses) }),
                    );
                    if ncon == 0 {
                        assert_ne!(kind, Substep::Contact, "{robot:?} {maze:?}: no contact in MuJoCo");
                        continue;
                    }
                    assert_eq!(kind, Substep::Contact, "{robot:?} {maze:?}: {ncon} contacts in MuJoCo");
                    let (mut qp, mut vp) = (qpos.clone(), qvel.clone());
                    portable.substep_with(
                        &mut qp,
                        &mut vp,
                        &ctrl,
                        Some(&mut MujocoNarrowphase { data: &mut scratch, poses: None }),
                    );
                    let bits = |x: &[f64]| x.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
                    assert!(
                        bits(&q) == bits(&qp) && bits(&v) == bits(&vp),
                        "{robot:?} {maze:?}: the compilations (and placements) differ"
                    );
                    let (ours, theirs) = (&solver.data().qacc()[..nv], data.qacc());
                    let size = theirs.iter().fold(1.0f64, |m, x| m.max(x.abs()));
                    let err = ours.iter().zip(theirs).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                    assert!(err <= 1e-10 * size, "{robot:?} {maze:?}, {ncon} contacts: qacc {ours:?} vs {theirs:?}");
                    compared += 1;
                    many += (ncon >= 3) as usize;
                    iterated += (data.ffi().solver_niter[0] >= 3) as usize;
                }
            }
        }
        assert!(
            compared > 500 && many > 100 && iterated > 30,
            "{compared} compared, {many} with 3+ contacts, {iterated} with 3+ iterations"
        );
    }
}
