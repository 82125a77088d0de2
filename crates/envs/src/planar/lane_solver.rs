//! `W` states of one model stepped together through the smooth substep, one state per lane of
//! a vector register (`real.rs`).
//!
//! A lane's substep is smooth when its state is in range, no joint is within its limit's margin
//! and no capsule is within reach of a wall; then the kinematics, the joint forces, the
//! articulated-body algorithm and the Euler step are the scalar path's own code
//! ([`PlanarData::kinematics`], [`joint_forces`], [`PlanarData::aba`]) over [`Lanes`], and give
//! the scalar path's bits. Any other lane is left as it was, for the caller to hand to the
//! scalar path ([`super::PlanarSolver::substep`]), which solves limits, contacts and hand-offs
//! exactly as it does for a state stepped alone. So which lane a state sits in, and which states
//! share a register, change nothing.

use std::sync::Arc;

use super::dynamics::{PlanarData, joint_forces};
use super::limits;
use super::model::{MAX_DOF, PlanarModel};
use super::real::{Lanes, Real};
use super::solver::MJ_MAXVAL;
use super::walls::WallReach;

/// Steps `W` states of one [`PlanarModel`] together; one per worker, as a [`super::PlanarSolver`].
#[derive(Clone, Debug)]
pub(crate) struct LaneSolver<const W: usize> {
    model: Arc<PlanarModel>,
    data: PlanarData<Lanes<W>>,
    /// Each lane's acceleration in the last substep the lanes took for it.
    kept_qacc: LaneVector<W>,
    walls: WallReach,
}

/// `W` states (or controls) by coordinate: `x[i].0[l]` is coordinate `i` of lane `l`.
pub(crate) type LaneVector<const W: usize> = [Lanes<W>; MAX_DOF];

impl<const W: usize> LaneSolver<W> {
    /// A solver for `model`, or `None` when its smooth substep is not the articulated-body
    /// algorithm (a model with joint damping takes the implicit step, which lanes do not run).
    pub(crate) fn new(model: Arc<PlanarModel>) -> Option<Self> {
        if model.any_damping {
            return None;
        }
        let (data, walls) = (PlanarData::zeroed(&model), WallReach::new(&model));
        Some(LaneSolver { model, data, kept_qacc: [Lanes::default(); MAX_DOF], walls })
    }

    /// The model.
    pub(crate) fn model(&self) -> &Arc<PlanarModel> {
        &self.model
    }

    /// One smooth Euler substep of every lane in `live` whose substep is smooth, under `ctrl`;
    /// returns which lanes were stepped. The others keep their state, and their substep is the
    /// scalar path's to take.
    #[inline(always)]
    pub(crate) fn substep(
        &mut self,
        qpos: &mut LaneVector<W>,
        qvel: &mut LaneVector<W>,
        ctrl: &LaneVector<W>,
        live: [bool; W],
    ) -> [bool; W] {
        let model = &*self.model;
        let nv = model.nv;
        let mut smooth = live;
        in_range(&qpos[..nv], &mut smooth);
        in_range(&qvel[..nv], &mut smooth);
        for limit in &model.limits {
            let q = qpos[limit.joint];
            for l in 0..W {
                smooth[l] &= !limits::within_margin(limit, q.0[l]);
            }
        }
        if !smooth.contains(&true) {
            return smooth;
        }
        self.data.kinematics(model, qpos);
        if !model.capsules.is_empty() {
            let near = self.walls.near_in_lanes(model, &self.data);
            for l in 0..W {
                smooth[l] &= !near[l];
            }
            if !smooth.contains(&true) {
                return smooth;
            }
        }
        let mut tau = [Lanes::splat(0.0); MAX_DOF];
        joint_forces(model, qpos, qvel, ctrl, &mut tau);
        self.data.aba(model, qvel, &tau);
        let qacc = &self.data.qacc_smooth;
        in_range(&qacc[..nv], &mut smooth);
        let h = model.timestep;
        for i in 0..nv {
            let v = qvel[i] + qacc[i] * h;
            let q = qpos[i] + v * h;
            qvel[i] = Lanes::select(smooth, v, qvel[i]);
            qpos[i] = Lanes::select(smooth, q, qpos[i]);
            self.kept_qacc[i] = Lanes::select(smooth, qacc[i], self.kept_qacc[i]);
        }
        smooth
    }

    /// The acceleration of lane `l` in the last [`Self::substep`] that stepped it (MuJoCo's
    /// next warm start).
    pub(crate) fn qacc(&self, l: usize) -> [f64; MAX_DOF] {
        lane(&self.kept_qacc, MAX_DOF, l)
    }
}

/// Lane `l` of the first `n` coordinates.
#[inline(always)]
pub(crate) fn lane<const W: usize>(x: &[Lanes<W>; MAX_DOF], n: usize, l: usize) -> [f64; MAX_DOF] {
    let mut out = [0.0; MAX_DOF];
    for i in 0..n.min(MAX_DOF) {
        out[i] = x[i].lane(l);
    }
    out
}

/// Clears the lanes of `ok` where some coordinate is beyond MuJoCo's range (or not a number), as
/// the scalar path's test.
#[inline(always)]
fn in_range<const W: usize>(x: &[Lanes<W>], ok: &mut [bool; W]) {
    for v in x {
        for l in 0..W {
            ok[l] &= v.0[l].abs() <= MJ_MAXVAL;
        }
    }
}
