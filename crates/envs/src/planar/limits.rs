//! Joint limits as MuJoCo's soft constraints (`mj_instantiateLimit`, `mj_makeImpedance`,
//! `mj_referenceConstraint`), solved exactly.
//!
//! A limited joint at `q` has a row on its lower side when `dist = q − lo < margin` and on its
//! upper side when `dist = hi − q < margin`, with Jacobian `J = ±e_j` (pointing away from the
//! limit). Each row gets MuJoCo's impedance `imp(dist)` from `solimp`, regulariser
//! `R = max(mjMINVAL, (1 − imp)/imp · dof_invweight0)`, `D = 1/R`, stiffness and damping
//! `K = 1/(d_max² τ² ζ²)`, `B = 2/(d_max τ)` from `solref = (τ, ζ)` (or the direct form for
//! negative values) and reference acceleration `aref = −B·J q̇ − K·imp·(dist − margin)`.
//!
//! MuJoCo's Newton solver minimises `½‖q̈ − q̈₀‖²_M + Σ_{jar<0} ½ D jar²` with
//! `jar = J q̈ − aref`. That cost is piecewise quadratic and strictly convex, so its minimiser is
//! the solution of `(M + Σ_A D JᵀJ) q̈ = M q̈₀ + Σ_A D Jᵀ aref` for the set `A` of rows with
//! `jar < 0` at the solution. [`solve`] takes the rows active at `q̈₀`; when they are not the rows
//! active at that optimum, MuJoCo's own iterations decide where it stops (`newton.rs`).

#[cfg(test)]
use super::dynamics::{Matrix, ldl_column};
use super::model::{LimitModel, MAX_DOF, MJ_MINVAL, PlanarModel};

/// One active limit row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LimitRow {
    pub dof: usize,
    /// `+1` for a lower limit, `−1` for an upper one.
    pub jac: f64,
    /// MuJoCo's regulariser `R` (`D = 1/R`).
    pub r: f64,
    pub aref: f64,
}

/// MuJoCo's `getimpedance`: `imp(dist)` between `solimp[0]` and `solimp[1]` over the width
/// `solimp[2]`, with midpoint `solimp[3]` and power `solimp[4]`.
#[inline(always)]
pub(crate) fn impedance(solimp: &[f64; 5], pos: f64, margin: f64) -> f64 {
    if solimp[0] == solimp[1] || solimp[2] <= MJ_MINVAL {
        return 0.5 * (solimp[0] + solimp[1]);
    }
    let x = ((pos - margin) / solimp[2]).abs();
    if x >= 1.0 || x <= 0.0 {
        return if x >= 1.0 { solimp[1] } else { solimp[0] };
    }
    let (mid, p) = (solimp[3], solimp[4]);
    let y = if p == 1.0 {
        x
    } else if x <= mid {
        let a = 1.0 / power(mid, p - 1.0);
        a * power(x, p)
    } else {
        let b = 1.0 / power(1.0 - mid, p - 1.0);
        1.0 - b * power(1.0 - x, p)
    };
    solimp[0] + y * (solimp[1] - solimp[0])
}

/// A constraint's reference stiffness and damping `[K, B]` from `solref = (τ, ζ)`:
/// `K = 1/(d_max² τ² ζ²)`, `B = 2/(d_max τ)`, or the direct form for negative values.
#[inline(always)]
pub(crate) fn stiffness_damping(solref: &[f64; 2], solimp: &[f64; 5]) -> [f64; 2] {
    let dmax = solimp[1];
    let k = if solref[0] > 0.0 {
        1.0 / MJ_MINVAL.max(dmax * dmax * solref[0] * solref[0] * solref[1] * solref[1])
    } else {
        -solref[0] / MJ_MINVAL.max(dmax * dmax)
    };
    let b = if solref[1] > 0.0 { 2.0 / MJ_MINVAL.max(dmax * solref[0]) } else { -solref[1] / MJ_MINVAL.max(dmax) };
    [k, b]
}

/// `aᵇ` as MuJoCo's `power`: exact for `b = 1` and `b = 2` (the default solimp power).
#[inline(always)]
fn power(a: f64, b: f64) -> f64 {
    if b == 1.0 {
        a
    } else if b == 2.0 {
        a * a
    } else {
        a.powf(b)
    }
}

/// The row of `limit` on `side` (−1 lower, +1 upper) if it is active at `qpos`.
#[inline(always)]
fn row(limit: &LimitModel, side: f64, qpos: &[f64], qvel: &[f64]) -> Option<LimitRow> {
    let dist = distance(limit, side, qpos);
    if dist >= limit.margin {
        return None;
    }
    let jac = -side;
    let vel = jac * qvel[limit.joint];
    let imp = impedance(&limit.solimp, dist, limit.margin);
    let r = MJ_MINVAL.max((1.0 - imp) * limit.invweight / imp);
    let [k, b] = stiffness_damping(&limit.solref, &limit.solimp);
    let aref = -b * vel - k * imp * (dist - limit.margin);
    Some(LimitRow { dof: limit.joint, jac, r, aref })
}

/// How far `qpos` is inside `limit`'s bound on `side` (negative beyond it).
#[inline(always)]
fn distance(limit: &LimitModel, side: f64, qpos: &[f64]) -> f64 {
    side_distance(limit, side, qpos[limit.joint])
}

#[inline(always)]
fn side_distance(limit: &LimitModel, side: f64, value: f64) -> f64 {
    let bound = if side < 0.0 { limit.range[0] } else { limit.range[1] };
    side * (bound - value)
}

/// Whether `limit`'s joint at `value` has a row on either side ([`rows`] would give one):
/// within the margin of a bound, or past it.
#[inline(always)]
pub(crate) fn within_margin(limit: &LimitModel, value: f64) -> bool {
    // Not `dist >= margin`: a NaN distance makes a row too.
    let near = |side: f64| {
        let dist = side_distance(limit, side, value);
        dist < limit.margin || dist.is_nan()
    };
    near(-1.0) | near(1.0)
}

/// The active limit rows at `qpos` (MuJoCo's order: joints in order, lower side first).
#[inline(always)]
pub(crate) fn rows(model: &PlanarModel, qpos: &[f64], qvel: &[f64], out: &mut Vec<LimitRow>) {
    out.clear();
    for limit in &model.limits {
        for side in [-1.0, 1.0] {
            if let Some(r) = row(limit, side, qpos, qvel) {
                out.push(r);
            }
        }
    }
}

/// Columns of the inverse mass matrix: `column(k, x)` sets `x = M⁻¹ e_k`.
pub(crate) trait InverseMass {
    fn column(&self, k: usize, x: &mut [f64; MAX_DOF]);
}

/// Most limit rows a substep can have (both sides of every dof).
pub(crate) const MAX_ROWS: usize = 2 * MAX_DOF;

/// Scratch of [`solve`], sized once.
#[derive(Clone, Debug)]
pub(crate) struct LimitScratch {
    /// `M⁻¹ e_dof` for each row.
    columns: [[f64; MAX_DOF]; MAX_ROWS],
    active: [bool; MAX_ROWS],
    index: [usize; MAX_ROWS],
    gram: [f64; MAX_ROWS * MAX_ROWS],
    force: [f64; MAX_ROWS],
}

impl Default for LimitScratch {
    fn default() -> Self {
        LimitScratch {
            columns: [[0.0; MAX_DOF]; MAX_ROWS],
            active: [false; MAX_ROWS],
            index: [0; MAX_ROWS],
            gram: [0.0; MAX_ROWS * MAX_ROWS],
            force: [0.0; MAX_ROWS],
        }
    }
}

/// The constrained acceleration into `qacc`, and the constraint force into `qfrc_constraint`;
/// `false` when the rows active at `q̈₀` are not the rows active at the optimum.
///
/// In that case MuJoCo's Newton solver crosses a kink of its cost on the way and may stop
/// short of the optimum (seen on the Snake: one iteration, a cost 6e-6 above the optimum and a
/// `qacc` 1.4e-3 away from it), so the caller replays its iterations instead. Otherwise MuJoCo's first Newton
/// step, from `q̈₀` with that set's Hessian, lands on the optimum of this piece, which is the
/// optimum — along the segment every row keeps its sign — and so does this solve.
///
/// With the set `A` fixed, the optimum is `q̈ = q̈₀ + M⁻¹ Jᵀ f` where the row forces `f` solve
/// the small system `(J_A M⁻¹ J_Aᵀ + R_A) f = aref_A − J_A q̈₀` (from `J q̈ − aref = −R f`): the
/// same minimiser as `(M + J_AᵀD_A J_A) q̈ = M q̈₀ + J_AᵀD_A aref_A`, found with one column of
/// `M⁻¹` per row (`inverse`) instead of a new factor per round.
#[inline(always)]
pub(crate) fn solve(
    nv: usize,
    inverse: &impl InverseMass,
    qacc_smooth: &[f64; MAX_DOF],
    rows: &[LimitRow],
    scratch: &mut LimitScratch,
    qacc: &mut [f64; MAX_DOF],
    qfrc_constraint: &mut [f64; MAX_DOF],
) -> bool {
    let (nv, nrows) = (nv.min(MAX_DOF), rows.len().min(MAX_ROWS));
    let rows = &rows[..nrows];
    let jar = |r: &LimitRow, a: &[f64; MAX_DOF]| r.jac * a[r.dof] - r.aref;
    for (i, r) in rows.iter().enumerate() {
        inverse.column(r.dof, &mut scratch.columns[i]);
        scratch.active[i] = jar(r, qacc_smooth) < 0.0;
    }
    let mut n = 0;
    for i in 0..nrows {
        if scratch.active[i] {
            scratch.index[n] = i;
            n += 1;
        }
    }
    let index = &scratch.index[..n];
    for (x, &a) in index.iter().enumerate() {
        let ra = &rows[a];
        for (y, &b) in index.iter().enumerate() {
            let g = ra.jac * rows[b].jac * scratch.columns[b][ra.dof];
            scratch.gram[x * n + y] = if a == b { g + ra.r } else { g };
        }
        scratch.force[x] = ra.aref - ra.jac * qacc_smooth[ra.dof];
    }
    small_spd_solve(&mut scratch.gram[..n * n], n, &mut scratch.force[..n]);
    *qacc = *qacc_smooth;
    *qfrc_constraint = [0.0; MAX_DOF];
    for (&b, &f) in index.iter().zip(&scratch.force[..n]) {
        let (rb, col) = (&rows[b], &scratch.columns[b]);
        let k = f * rb.jac;
        for i in 0..nv {
            qacc[i] += k * col[i];
        }
        qfrc_constraint[rb.dof] += rb.jac * f;
    }
    rows.iter().enumerate().all(|(i, r)| (jar(r, qacc) < 0.0) == scratch.active[i])
}

/// Solves `G x = b` in place for a small symmetric positive definite `n × n` `G` (row-major).
/// A `G` that is not positive definite leaves non-finite numbers, which send the substep to
/// MuJoCo.
fn small_spd_solve(g: &mut [f64], n: usize, b: &mut [f64]) {
    if n == 1 {
        b[0] /= g[0];
    } else if snn4hrl_core::cholesky_factor(g, n) {
        snn4hrl_core::cholesky_solve(g, n, b);
    } else {
        b.iter_mut().for_each(|x| *x = f64::NAN);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn impedance_follows_the_solimp_curve() {
        // MuJoCo's default solimp (0.9, 0.95, 0.001, 0.5, 2): at x = |pos − margin|/width,
        // y = x²/0.5 below the midpoint, 1 − (1 − x)²/0.5 above; imp = 0.9 + 0.05 y.
        let s = [0.9, 0.95, 0.001, 0.5, 2.0];
        assert_eq!(impedance(&s, 0.0, 0.0), 0.9);
        assert_eq!(impedance(&s, -0.002, 0.0), 0.95);
        assert!((impedance(&s, -0.00025, 0.0) - (0.9 + 0.05 * 0.125)).abs() < 1e-15);
        assert!((impedance(&s, -0.00075, 0.0) - (0.9 + 0.05 * 0.875)).abs() < 1e-15);
    }

    #[test]
    fn one_row_is_the_closed_form() {
        // nv = 1, M = 2, a0 = −5 (a force of −10) pushing into a lower limit, D = 4, aref = 1:
        // (2 + 4) a = −10 + 4 → a = −1; jar = −2 < 0 stays active; force = 8.
        let rows = [LimitRow { dof: 0, jac: 1.0, r: 0.25, aref: 1.0 }];
        let (mut qacc, mut qfrc) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        let (mut factor, mut a0): (Matrix, _) = ([0.0; MAX_DOF * MAX_DOF], [0.0; MAX_DOF]);
        // The L D Lᵀ factor of M = 2 keeps 1/D = 0.5 on its diagonal.
        (factor[0], a0[0]) = (0.5, -5.0);
        struct Factor(Matrix);
        impl InverseMass for Factor {
            fn column(&self, k: usize, x: &mut [f64; MAX_DOF]) {
                ldl_column(&self.0, 1, k, x);
            }
        }
        assert!(solve(1, &Factor(factor), &a0, &rows, &mut LimitScratch::default(), &mut qacc, &mut qfrc));
        assert!((qacc[0] + 1.0).abs() < 1e-15 && (qfrc[0] - 8.0).abs() < 1e-14, "{} {}", qacc[0], qfrc[0]);
    }
}
