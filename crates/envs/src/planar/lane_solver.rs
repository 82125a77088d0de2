//! `W` states of one model stepped together through the substep, one state per lane of a
//! vector register (`real.rs`).
//!
//! A lane's substep is taken here when its state is in range and no capsule is within reach of
//! a wall. Then the kinematics, the joint forces, the articulated-body algorithm and the Euler
//! step are the scalar path's own code ([`PlanarData::kinematics`], [`joint_forces`],
//! [`PlanarData::aba`]) over [`Lanes`], and give the scalar path's bits. A lane with joints
//! within their limits' margins takes the scalar path's limit solve ([`limits::rows`],
//! [`limits::solve`]) on its own numbers, read out of the lanes, when that solve settles. Any
//! other lane is left as it was, for the caller to hand to the scalar path
//! ([`super::PlanarSolver::substep`]), which solves contacts, MuJoCo's Newton iterations and
//! hand-offs exactly as it does for a state stepped alone. So which lane a state sits in, and
//! which states share a register, change nothing.

use std::sync::Arc;

use super::dynamics::{PlanarData, joint_forces};
use super::limits::{self, LimitRow, LimitScratch};
use super::model::{MAX_DOF, PlanarModel};
use super::real::Real;
use super::simd::Lanes;
use super::solver::{MJ_MAXVAL, MassInverse, Substep};
use super::walls::WallReach;

/// Steps `W` states of one [`PlanarModel`] together; one per worker, as a [`super::PlanarSolver`].
#[derive(Clone, Debug)]
pub(crate) struct LaneSolver<const W: usize> {
    model: Arc<PlanarModel>,
    data: PlanarData<Lanes<W>>,
    /// Each lane's acceleration in the last substep the lanes took for it.
    kept_qacc: LaneVector<W>,
    walls: WallReach,
    /// One lane's factors and limit rows, for its limit solve.
    single: PlanarData,
    rows: Vec<LimitRow>,
    scratch: LimitScratch,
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
        let (data, walls, single) = (PlanarData::zeroed(&model), WallReach::new(&model), PlanarData::new(&model));
        let kept_qacc = [Lanes::default(); MAX_DOF];
        Some(LaneSolver { model, data, kept_qacc, walls, single, rows: Vec::new(), scratch: LimitScratch::default() })
    }

    /// The model.
    pub(crate) fn model(&self) -> &Arc<PlanarModel> {
        &self.model
    }

    /// One Euler substep, under `ctrl`, of every lane in `live` whose substep is smooth or
    /// settles its joint limits (where `native_limits` allows solving them); returns what each
    /// lane's substep was ([`Substep::Smooth`] or [`Substep::Limit`]), or `None` for a lane
    /// left as it was, whose substep is the scalar path's to take.
    #[inline(always)]
    pub(crate) fn substep(
        &mut self,
        qpos: &mut LaneVector<W>,
        qvel: &mut LaneVector<W>,
        ctrl: &LaneVector<W>,
        live: [bool; W],
        native_limits: [bool; W],
    ) -> [Option<Substep>; W] {
        let model = &*self.model;
        let nv = model.nv;
        let mut taken = live;
        in_range(&qpos[..nv], &mut taken);
        in_range(&qvel[..nv], &mut taken);
        let mut limited = [false; W];
        for limit in &model.limits {
            let q = qpos[limit.joint];
            for l in 0..W {
                limited[l] |= limits::within_margin(limit, q.0[l]);
            }
        }
        for l in 0..W {
            taken[l] &= !limited[l] || (native_limits[l] && model.limits_native);
        }
        if !taken.contains(&true) {
            return [None; W];
        }
        self.data.kinematics(model, qpos);
        if !model.capsules.is_empty() {
            let touch = self.walls.touch_in_lanes(model, &self.data);
            for l in 0..W {
                taken[l] &= !touch[l];
            }
            if !taken.contains(&true) {
                return [None; W];
            }
        }
        let mut tau = [Lanes::splat(0.0); MAX_DOF];
        joint_forces(model, qpos, qvel, ctrl, &mut tau);
        self.data.aba(model, qvel, &tau);
        let mut qacc = self.data.qacc_smooth;
        for l in 0..W {
            if taken[l] && limited[l] {
                let limit_solve = (&mut self.single, &mut self.rows, &mut self.scratch);
                match solve_limits(model, &self.data, limit_solve, qpos, qvel, l) {
                    Some(solved) => put(&mut qacc, &solved[..nv], l),
                    None => taken[l] = false,
                }
            }
        }
        in_range(&qacc[..nv], &mut taken);
        let h = model.timestep;
        for i in 0..nv {
            let v = qvel[i] + qacc[i] * h;
            let q = qpos[i] + v * h;
            qvel[i] = Lanes::select(taken, v, qvel[i]);
            qpos[i] = Lanes::select(taken, q, qpos[i]);
            self.kept_qacc[i] = Lanes::select(taken, qacc[i], self.kept_qacc[i]);
        }
        std::array::from_fn(|l| match (taken[l], limited[l]) {
            (false, _) => None,
            (true, false) => Some(Substep::Smooth),
            (true, true) => Some(Substep::Limit),
        })
    }

    /// The acceleration of lane `l` in the last [`Self::substep`] that stepped it (MuJoCo's
    /// next warm start).
    pub(crate) fn qacc(&self, l: usize) -> [f64; MAX_DOF] {
        lane(&self.kept_qacc, MAX_DOF, l)
    }
}

/// The scalar path's limit solve for lane `l` of `data` (after the articulated-body algorithm),
/// on the lane's own numbers read into `single`: its acceleration, or `None` where the solve does
/// not settle (MuJoCo's Newton iterations are the scalar path's).
#[inline(always)]
fn solve_limits<const W: usize>(
    model: &PlanarModel,
    data: &PlanarData<Lanes<W>>,
    (single, rows, scratch): (&mut PlanarData, &mut Vec<LimitRow>, &mut LimitScratch),
    qpos: &LaneVector<W>,
    qvel: &LaneVector<W>,
    l: usize,
) -> Option<[f64; MAX_DOF]> {
    let nv = model.nv;
    for i in 0..nv {
        single.cdof[i] = data.cdof[i].map(|x| x.lane(l));
        single.link_u[i] = data.link_u[i].map(|x| x.lane(l));
        single.link_dinv[i] = data.link_dinv[i].lane(l);
    }
    for (u, lanes) in single.root_u.iter_mut().zip(&data.root_u) {
        *u = lanes.map(|x| x.lane(l));
    }
    single.root_dinv = data.root_dinv.map(|x| x.lane(l));
    let (q, v, smooth) = (lane(qpos, nv, l), lane(qvel, nv, l), lane(&data.qacc_smooth, MAX_DOF, l));
    limits::rows(model, &q, &v, rows);
    let column = MassInverse { model, data: single };
    let (mut qacc, mut qfrc_constraint) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
    let settled = limits::solve(nv, &column, &smooth, rows, scratch, &mut qacc, &mut qfrc_constraint);
    settled.then_some(qacc)
}

/// Writes `x` into lane `l`.
#[inline(always)]
pub(crate) fn put<const W: usize>(lanes: &mut LaneVector<W>, x: &[f64], l: usize) {
    for (i, &v) in x.iter().enumerate() {
        lanes[i].0[l] = v;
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
