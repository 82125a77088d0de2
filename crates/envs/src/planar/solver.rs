//! One Euler substep of the planar solver, or the word that MuJoCo must take it.

use std::sync::Arc;

use super::contacts::{self, Contact, Narrowphase};
use super::dynamics::{PlanarData, joint_forces, ldl_column, ldl_factor, ldl_solve};
use super::limits::{self, LimitRow, LimitScratch};
use super::model::MAX_DOF;
use super::model::PlanarModel;
use super::newton;
use super::walls::WallReach;

/// MuJoCo's `mjMAXVAL`: a state or acceleration beyond it makes MuJoCo warn and reset, so such
/// substeps are left to MuJoCo.
pub(crate) const MJ_MAXVAL: f64 = 1e10;

/// What happened to a substep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Substep {
    /// Stepped by the planar solver with no active constraint.
    Smooth,
    /// Stepped by the planar solver with at least one joint-limit row (a joint within its
    /// margin of a limit), whether or not the row pushes at the optimum.
    Limit,
    /// Stepped by the planar solver with joint-limit rows whose active set changes within
    /// MuJoCo's solve: MuJoCo's Newton iterations replayed (`newton.rs`).
    LimitIterated,
    /// Stepped by the planar solver with wall contacts (MuJoCo's narrowphase, the cone rows
    /// built in `contacts.rs`, MuJoCo's Newton iterations replayed).
    Contact,
    /// Not stepped: MuJoCo must take it, for the reason given.
    Handoff(Handoff),
}

/// Why a substep goes to MuJoCo.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Handoff {
    /// A robot geom is within reach of a wall and its contacts are not solved here: no
    /// narrowphase was given, the model's cones or solver are ones `contacts.rs` does not
    /// build, native limits are off, or there are more rows than the replay takes.
    Contact,
    /// A joint-limit row exists and is not solved here: the model's solver settings are ones
    /// where MuJoCo may stop short of the optimum (see [`PlanarModel`]'s `limits_native`),
    /// or native limits are switched off.
    Limit,
    /// The state or the acceleration is not finite or beyond `mjMAXVAL` (MuJoCo resets).
    OutOfRange,
}

/// Steps a state of one [`PlanarModel`]; one per thread, as an `MjData`.
#[derive(Clone, Debug)]
pub struct PlanarSolver {
    model: Arc<PlanarModel>,
    data: PlanarData,
    rows: Vec<LimitRow>,
    /// The rows of a Newton replay (limits, then contact-cone edges).
    replay: Vec<newton::Row>,
    /// The Newton replay's arrays, kept from substep to substep.
    newton: newton::Workspace,
    contacts: Vec<Contact>,
    /// Which declared pairs may touch, on a substep near a wall.
    walls: WallReach,
    scratch: LimitScratch,
    qfrc_constraint: [f64; MAX_DOF],
    native_limits: bool,
    /// Substeps run as code compiled for AVX2 (the CPU has it and it was not switched off).
    avx2: bool,
}

impl PlanarSolver {
    /// A solver for `model`; joint limits are solved natively where the model allows it.
    pub fn new(model: Arc<PlanarModel>) -> Self {
        let data = PlanarData::new(&model);
        let native_limits = model.limits_native;
        let walls = WallReach::new(&model);
        PlanarSolver {
            model,
            data,
            rows: Vec::new(),
            replay: Vec::new(),
            newton: newton::Workspace::new(),
            contacts: Vec::new(),
            walls,
            scratch: LimitScratch::default(),
            qfrc_constraint: [0.0; MAX_DOF],
            native_limits,
            avx2: avx2_available(),
        }
    }

    /// Runs substeps as code compiled for AVX2 where the CPU has it (`true`, the default) or
    /// as the portable code (`false`). Both round every operation alike (no fused
    /// multiply-adds), so the two give bitwise the same states; the tests hold them to it.
    pub fn set_avx2(&mut self, enabled: bool) {
        self.avx2 = enabled && avx2_available();
    }

    /// Whether substeps run as the AVX2 compilation.
    pub fn avx2(&self) -> bool {
        self.avx2
    }

    /// Sends every substep with an active joint limit to MuJoCo instead (`false`), to measure
    /// what solving them natively is worth.
    pub fn set_native_limits(&mut self, native: bool) {
        self.native_limits = native && self.model.limits_native;
    }

    /// Whether joint limits are solved here (else their substeps go to MuJoCo).
    pub(crate) fn native_limits(&self) -> bool {
        self.native_limits
    }

    /// The model.
    pub fn model(&self) -> &PlanarModel {
        &self.model
    }

    /// The model, shared.
    pub(crate) fn model_arc(&self) -> &Arc<PlanarModel> {
        &self.model
    }

    /// Records `qacc` as the last substep's acceleration, for a substep taken elsewhere from
    /// this solver's state (in lanes, `lane_solver.rs`).
    pub(crate) fn set_qacc(&mut self, qacc: &[f64]) {
        let nv = self.model.nv;
        self.data.qacc[..nv].copy_from_slice(&qacc[..nv]);
    }

    /// The quantities of the last [`Self::forward`].
    pub fn data(&self) -> &PlanarData {
        &self.data
    }

    /// MuJoCo's `mj_forward` for this model: the acceleration at `(qpos, qvel)` under `ctrl`
    /// (in [`PlanarData::qacc`]), or why MuJoCo must compute it.
    #[inline(always)]
    pub fn forward(&mut self, qpos: &[f64], qvel: &[f64], ctrl: &[f64]) -> Substep {
        self.forward_with(qpos, qvel, ctrl, None)
    }

    /// [`Self::forward`], with wall contacts found by `narrow` and solved here (without it, a
    /// substep that may touch a wall goes to MuJoCo).
    #[inline(always)]
    pub(crate) fn forward_with(
        &mut self,
        qpos: &[f64],
        qvel: &[f64],
        ctrl: &[f64],
        narrow: Option<&mut dyn Narrowphase>,
    ) -> Substep {
        let (model, data) = (&*self.model, &mut self.data);
        if !in_range(qpos) || !in_range(qvel) {
            return Substep::Handoff(Handoff::OutOfRange);
        }
        data.kinematics(model, qpos);
        self.contacts.clear();
        if !model.capsules.is_empty() && self.walls.test(model, data) {
            let Some(narrow) = narrow.filter(|_| model.contacts_native && self.native_limits) else {
                return Substep::Handoff(Handoff::Contact);
            };
            narrow.place(qpos);
            for &(c, p) in &model.pair_order {
                let capsule = &model.capsules[c];
                if self.walls.pair(capsule.pairs[p].pair) {
                    let start = self.contacts.len();
                    narrow.capsule_box(capsule, &capsule.pairs[p], &mut self.contacts);
                    for contact in &mut self.contacts[start..] {
                        (contact.capsule, contact.pair) = (c, p);
                    }
                }
            }
        }
        limits::rows(model, qpos, qvel, &mut self.rows);
        if !self.contacts.is_empty() {
            return self.contact_substep(qpos, qvel, ctrl);
        }
        if !self.rows.is_empty() && !self.native_limits {
            return Substep::Handoff(Handoff::Limit);
        }
        // Without damping, the articulated-body algorithm; with it, the mass matrix that the
        // implicit damping step needs.
        if model.any_damping {
            data.crb(model);
            data.rne(model, qvel);
            data.smooth_force(model, qpos, qvel, ctrl);
            data.smooth_acceleration(model);
        } else {
            let mut tau = [0.0; MAX_DOF];
            joint_forces(model, qpos, qvel, ctrl, &mut tau);
            data.aba(model, qvel, &tau);
        }
        // The acceleration is kept (`data.qacc`, MuJoCo's next warm start) only once it is in
        // range; a substep handed to MuJoCo leaves the previous one in place.
        let (kind, qacc) = if self.rows.is_empty() {
            self.qfrc_constraint = [0.0; MAX_DOF];
            (Substep::Smooth, data.qacc_smooth)
        } else {
            let view: &PlanarData = data;
            let column = MassInverse { model, data: view };
            let mut qacc = [0.0; MAX_DOF];
            let settled = limits::solve(
                model.nv,
                &column,
                &view.qacc_smooth,
                &self.rows,
                &mut self.scratch,
                &mut qacc,
                &mut self.qfrc_constraint,
            );
            if settled {
                (Substep::Limit, qacc)
            } else if model.newton.replayable {
                // The active set changes within MuJoCo's solve: replay its Newton iterations,
                // with the mass matrix and smooth force MuJoCo starts from.
                if !model.any_damping {
                    data.crb(model);
                    data.rne(model, qvel);
                    data.smooth_force(model, qpos, qvel, ctrl);
                    data.smooth_acceleration(model);
                }
                self.replay.clear();
                self.replay.extend(self.rows.iter().map(newton::Row::from));
                replay(model, data, &self.replay, &mut self.newton, &mut qacc, &mut self.qfrc_constraint);
                (Substep::LimitIterated, qacc)
            } else {
                return Substep::Handoff(Handoff::Limit);
            }
        };
        if !in_range(&qacc[..model.nv]) {
            return Substep::Handoff(Handoff::OutOfRange);
        }
        self.data.qacc = qacc;
        kind
    }

    /// The acceleration with wall contacts (and any limits): MuJoCo's Newton iterations on the
    /// limit rows and the contact cones' edges, from the smooth acceleration.
    #[inline(always)]
    fn contact_substep(&mut self, qpos: &[f64], qvel: &[f64], ctrl: &[f64]) -> Substep {
        let (model, data) = (&*self.model, &mut self.data);
        if !model.newton.replayable {
            return Substep::Handoff(Handoff::Contact);
        }
        data.crb(model);
        data.rne(model, qvel);
        data.smooth_force(model, qpos, qvel, ctrl);
        data.smooth_acceleration(model);
        self.replay.clear();
        self.replay.extend(self.rows.iter().map(newton::Row::from));
        contacts::rows(model, data, qvel, &self.contacts, &mut self.replay);
        if self.replay.len() > newton::MAX_ROWS {
            return Substep::Handoff(Handoff::Contact);
        }
        let mut qacc = [0.0; MAX_DOF];
        replay(model, data, &self.replay, &mut self.newton, &mut qacc, &mut self.qfrc_constraint);
        if !in_range(&qacc[..model.nv]) {
            return Substep::Handoff(Handoff::OutOfRange);
        }
        self.data.qacc = qacc;
        Substep::Contact
    }

    /// The position and velocity stages with the bias and the fluid force kept apart
    /// ([`PlanarData::mass_matrix`], [`PlanarData::bias`], [`PlanarData::fluid`]), to hold
    /// them beside MuJoCo's `qM`, `qfrc_bias` and `qfrc_fluid`.
    pub fn forward_parts(&mut self, qpos: &[f64], qvel: &[f64]) {
        let (model, data) = (&*self.model, &mut self.data);
        data.kinematics(model, qpos);
        data.crb(model);
        data.rne_parts(model, qvel);
    }

    /// One substep of MuJoCo's semi-implicit Euler (`mj_Euler`): `q̇ += h q̈`, then `q += h q̇`,
    /// with damping taken implicitly, `(M + h·diag(b)) q̈ = τ`, where the model has it. On a
    /// [`Substep::Handoff`] the state is left as it was.
    pub fn substep(&mut self, qpos: &mut [f64], qvel: &mut [f64], ctrl: &[f64]) -> Substep {
        self.substep_with(qpos, qvel, ctrl, None)
    }

    /// [`Self::substep`], with wall contacts found by `narrow` and solved here.
    #[allow(unsafe_code)]
    pub(crate) fn substep_with(
        &mut self,
        qpos: &mut [f64],
        qvel: &mut [f64],
        ctrl: &[f64],
        narrow: Option<&mut dyn Narrowphase>,
    ) -> Substep {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is only true when the CPU reports AVX2.
            return unsafe { self.substep_avx2(qpos, qvel, ctrl, narrow) };
        }
        self.substep_portable(qpos, qvel, ctrl, narrow)
    }

    /// [`Self::substep`] compiled with AVX2: the same operations in the same order, with
    /// three-operand instructions.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn substep_avx2(
        &mut self,
        qpos: &mut [f64],
        qvel: &mut [f64],
        ctrl: &[f64],
        narrow: Option<&mut dyn Narrowphase>,
    ) -> Substep {
        self.substep_portable(qpos, qvel, ctrl, narrow)
    }

    /// The body of [`Self::substep`], inlined into each of its compilations.
    #[inline(always)]
    fn substep_portable(
        &mut self,
        qpos: &mut [f64],
        qvel: &mut [f64],
        ctrl: &[f64],
        narrow: Option<&mut dyn Narrowphase>,
    ) -> Substep {
        let kind = self.forward_with(qpos, qvel, ctrl, narrow);
        if let Substep::Handoff(_) = kind {
            return kind;
        }
        let (model, data) = (&*self.model, &mut self.data);
        let h = model.timestep;
        let nv = model.nv;
        if model.any_damping {
            let mut damped = data.qfrc_smooth;
            for i in 0..nv {
                damped[i] += self.qfrc_constraint[i];
            }
            let mut hm = data.mass;
            for i in 0..nv {
                hm[i * MAX_DOF + i] += h * model.damping[i];
            }
            ldl_factor(&mut hm, nv);
            ldl_solve(&hm, nv, &mut damped);
            for i in 0..nv {
                qvel[i] += damped[i] * h;
            }
        } else {
            for i in 0..nv {
                qvel[i] += data.qacc[i] * h;
            }
        }
        for i in 0..nv {
            qpos[i] += h * qvel[i];
        }
        kind
    }
}

/// MuJoCo's Newton iterations on `rows` from the smooth acceleration, with the mass matrix and
/// smooth force of `data` (after `crb` and `smooth_acceleration`).
#[inline(always)]
fn replay(
    model: &PlanarModel,
    data: &PlanarData,
    rows: &[newton::Row],
    workspace: &mut newton::Workspace,
    qacc: &mut [f64; MAX_DOF],
    qfrc_constraint: &mut [f64; MAX_DOF],
) {
    newton::solve(
        workspace,
        model.nv,
        &data.mass,
        &data.qfrc_smooth,
        &data.qacc_smooth,
        rows,
        &model.newton,
        qacc,
        qfrc_constraint,
    );
}

/// Columns of `M⁻¹` from the factors the last forward pass left: the articulated-body
/// algorithm's, or with damping the `L D Lᵀ` factor of `M`.
pub(crate) struct MassInverse<'a> {
    pub(crate) model: &'a PlanarModel,
    pub(crate) data: &'a PlanarData,
}

impl limits::InverseMass for MassInverse<'_> {
    #[inline(always)]
    fn column(&self, k: usize, x: &mut [f64; MAX_DOF]) {
        if self.model.any_damping {
            ldl_column(&self.data.factor, self.model.nv, k, x);
        } else {
            self.data.inverse_mass_column(self.model, k, x);
        }
    }
}

#[inline(always)]
fn in_range(v: &[f64]) -> bool {
    v.iter().all(|x| x.abs() <= MJ_MAXVAL)
}

/// Whether this CPU runs AVX2 code.
fn avx2_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
