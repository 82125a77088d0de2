//! MuJoCo's primal Newton solver (`mj_solPrimal` with Newton steps, and its line search
//! `PrimalSearch`) replayed step for step, for one-sided rows: joint limits and the edges of
//! pyramidal contact cones.
//!
//! [`super::limits::solve`] gives MuJoCo's answer when the rows active at the unconstrained
//! acceleration are the rows active at the optimum: MuJoCo's first Newton step then lands on
//! the optimum. When the active set changes on the way, MuJoCo's iterations cross kinks of the
//! piecewise-quadratic cost and stop where its tolerances say, which may be short of the
//! optimum (seen on the Snake: one iteration, a `qacc` 1.4e-3 from the optimum). This module
//! takes the same steps from the same start, so it stops where MuJoCo stops:
//!
//! * the start is `q̈₀` (warm start disabled); the cost is `½(Ma − τ)ᵀ(a − q̈₀)` (Gauss) plus
//!   `½ D jar²` for each row with `jar = J a − aref < 0`;
//! * before any step: done if the gap `½ s gradᵀM⁻¹grad` and the scaled gradient `s‖grad‖` are
//!   both below the tolerance, or if the gradient and the Newton decrement `½ s gradᵀH⁻¹grad`
//!   are;
//! * each iteration: the search direction `−H⁻¹ grad` with `H = M + Σ_active D JᵀJ`, MuJoCo's
//!   line search on the exact one-dimensional cost (a Newton step, then a one-sided search,
//!   then a bracketed one, with the gradient tolerance `tolerance · ls_tolerance · ‖v‖ / s`),
//!   and termination on the scaled improvement, gradient or decrement.
//!
//! The scale `s` is `1/Σᵢ Mᵢᵢ` over the constraint island's dofs (all of them: these models are
//! one kinematic tree), or `1/(meaninertia · nv)` with islands disabled. Floating-point sums
//! run in a different order than MuJoCo's, so a decision that sits within rounding of a
//! threshold could go the other way; the tests compare every such substep with MuJoCo.

use super::dynamics::{Matrix, ldl_factor, ldl_solve};
use super::limits::LimitRow;
use super::model::{MAX_DOF, MJ_MINVAL};

/// Most rows a replay takes (limits and contact-cone edges); a substep with more goes to MuJoCo.
pub(crate) const MAX_ROWS: usize = 64;

/// One one-sided row: `J q̈ − aref ≥ 0` is free, below it costs `½ D (J q̈ − aref)²`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Row {
    pub j: [f64; MAX_DOF],
    /// MuJoCo's regulariser `R` (`D = 1/R`).
    pub r: f64,
    pub aref: f64,
}

impl From<&LimitRow> for Row {
    fn from(l: &LimitRow) -> Self {
        let mut j = [0.0; MAX_DOF];
        j[l.dof] = l.jac;
        Row { j, r: l.r, aref: l.aref }
    }
}

impl Row {
    #[inline(always)]
    fn dot(&self, v: &[f64; MAX_DOF], nv: usize) -> f64 {
        dot(&self.j[..nv], &v[..nv])
    }
}

/// The solver options of `mjOption` that the iterations read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct NewtonSettings {
    pub tolerance: f64,
    pub ls_tolerance: f64,
    pub ls_iterations: usize,
    pub iterations: usize,
    /// `stat.meaninertia` when constraint islands are disabled (the scale is then
    /// `1/(meaninertia · max(1, nv))`); `None` with islands (`1/trace(M)`).
    pub mean_inertia: Option<f64>,
    /// Whether the replay applies: islands are disabled or the model is one kinematic tree
    /// (otherwise MuJoCo scales each island apart and the substep goes to MuJoCo).
    pub replayable: bool,
}

/// A point of the line search: step, cost change from the start of the search, and the first
/// two derivatives.
#[derive(Clone, Copy, Debug, Default)]
struct Point {
    alpha: f64,
    cost: f64,
    deriv: [f64; 2],
}

/// The iterate and everything MuJoCo keeps with it, and the factor of the zero-iteration test:
/// kept from solve to solve (a solver's own), so that a solve zeroes nothing. A solve writes
/// every entry before it reads it: the rows' entries from the rows, the vectors' first `nv` from
/// the start (the rest stay as [`Workspace::new`] left them), the lower triangle of `H` and of
/// the factor from the mass matrix.
#[derive(Clone, Debug)]
pub(crate) struct Workspace {
    /// `D = 1/R` per row.
    d: [f64; MAX_ROWS],
    qacc: [f64; MAX_DOF],
    ma: [f64; MAX_DOF],
    jaref: [f64; MAX_ROWS],
    active: [bool; MAX_ROWS],
    qfrc_constraint: [f64; MAX_DOF],
    grad: [f64; MAX_DOF],
    /// `H⁻¹ grad`.
    mgrad: [f64; MAX_DOF],
    /// The factor of `H`, and the active set it was built for (valid while `factored`).
    hessian: Matrix,
    factored_for: [bool; MAX_ROWS],
    factored: bool,
    /// The factor of `M`, for the test before any iteration.
    mass_factor: Matrix,
    search: [f64; MAX_DOF],
    mv: [f64; MAX_DOF],
    jv: [f64; MAX_ROWS],
    /// Per row: `½ D jar²`, `D jar Jv`, `½ D Jv²`.
    quad: [[f64; 3]; MAX_ROWS],
    /// The Gauss term's change along `search`: `[0, vᵀ(Ma − τ), ½ vᵀMv]`.
    quad_gauss: [f64; 3],
}

impl Workspace {
    pub(crate) fn new() -> Self {
        Workspace {
            d: [0.0; MAX_ROWS],
            qacc: [0.0; MAX_DOF],
            ma: [0.0; MAX_DOF],
            jaref: [0.0; MAX_ROWS],
            active: [false; MAX_ROWS],
            qfrc_constraint: [0.0; MAX_DOF],
            grad: [0.0; MAX_DOF],
            mgrad: [0.0; MAX_DOF],
            hessian: [0.0; MAX_DOF * MAX_DOF],
            factored_for: [false; MAX_ROWS],
            factored: false,
            mass_factor: [0.0; MAX_DOF * MAX_DOF],
            search: [0.0; MAX_DOF],
            mv: [0.0; MAX_DOF],
            jv: [0.0; MAX_ROWS],
            quad: [[0.0; 3]; MAX_ROWS],
            quad_gauss: [0.0; 3],
        }
    }
}

/// One solve: its inputs and the workspace it runs in.
struct State<'a> {
    nv: usize,
    mass: &'a Matrix,
    qfrc_smooth: &'a [f64; MAX_DOF],
    rows: &'a [Row],
    w: &'a mut Workspace,
}

#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline(always)]
fn mul_mass(mass: &Matrix, nv: usize, v: &[f64; MAX_DOF], out: &mut [f64; MAX_DOF]) {
    for i in 0..nv {
        out[i] = dot(&mass[i * MAX_DOF..i * MAX_DOF + nv], &v[..nv]);
    }
}

/// Entries of a matrix row taken together in [`State::make_hessian`] (a register's worth).
const CHUNK: usize = 4;

impl State<'_> {
    /// `mj_constraintUpdate` for limit rows and the constraint force in joint space (MuJoCo's
    /// `PrimalUpdateConstraint`; its total cost is not needed: the line search works with cost
    /// changes and the termination with the line search's improvement).
    #[inline(always)]
    fn update_constraint(&mut self) {
        let w = &mut *self.w;
        w.qfrc_constraint = [0.0; MAX_DOF];
        for (i, r) in self.rows.iter().enumerate() {
            w.active[i] = w.jaref[i] < 0.0;
            if w.active[i] {
                let f = -w.d[i] * w.jaref[i];
                for k in 0..self.nv {
                    w.qfrc_constraint[k] += r.j[k] * f;
                }
            }
        }
    }

    #[inline(always)]
    fn update_grad(&mut self) {
        let w = &mut *self.w;
        for i in 0..self.nv {
            w.grad[i] = w.ma[i] - self.qfrc_smooth[i] - w.qfrc_constraint[i];
        }
    }

    /// Factors `H = M + Σ_active D JᵀJ` for the current active set, unless the factor at hand
    /// was built for the same set in this solve (it is then the same, bit for bit: `M`, `D`
    /// and `J` do not change within a solve). [`ldl_factor`] reads the lower triangle and the
    /// diagonal only. Entry `(a, b)` takes `(D Jₐ) J_b` from each active row in order (none
    /// where `D Jₐ` is zero); the entries of a row are updated a few `b` at a time, up to the
    /// diagonal's chunk (those past the diagonal are never read).
    #[inline(always)]
    fn make_hessian(&mut self) {
        let (nv, n, w) = (self.nv, self.rows.len(), &mut *self.w);
        if w.factored && w.factored_for[..n] == w.active[..n] {
            return;
        }
        w.factored_for[..n].copy_from_slice(&w.active[..n]);
        w.factored = true;
        for a in 0..nv {
            let chunks = a * MAX_DOF..a * MAX_DOF + (a / CHUNK + 1) * CHUNK;
            w.hessian[chunks.clone()].copy_from_slice(&self.mass[chunks]);
        }
        for (i, r) in self.rows.iter().enumerate() {
            if !w.active[i] {
                continue;
            }
            for a in 0..nv {
                let dja = w.d[i] * r.j[a];
                if dja == 0.0 {
                    continue;
                }
                for c in 0..a / CHUNK + 1 {
                    let (h, j) = (&mut w.hessian[a * MAX_DOF + c * CHUNK..][..CHUNK], &r.j[c * CHUNK..][..CHUNK]);
                    for k in 0..CHUNK {
                        h[k] += dja * j[k];
                    }
                }
            }
        }
        ldl_factor(&mut w.hessian, nv);
    }

    #[inline(always)]
    fn update_mgrad(&mut self) {
        let w = &mut *self.w;
        w.mgrad = w.grad;
        ldl_solve(&w.hessian, self.nv, &mut w.mgrad);
    }

    /// The quadratics of the line search along `search` (MuJoCo's `PrimalPrepare`).
    #[inline(always)]
    fn prepare(&mut self) {
        let (nv, w) = (self.nv, &mut *self.w);
        w.quad_gauss[1] = dot(&w.search[..nv], &w.ma[..nv]) - dot(&self.qfrc_smooth[..nv], &w.search[..nv]);
        w.quad_gauss[2] = 0.5 * dot(&w.search[..nv], &w.mv[..nv]);
        for i in 0..self.rows.len() {
            let (d, jaref, jv) = (w.d[i], w.jaref[i], w.jv[i]);
            let dj0 = d * jaref;
            w.quad[i] = [0.5 * (jaref * dj0), jv * dj0, 0.5 * (jv * d * jv)];
        }
    }

    /// The cost change and its derivatives at `alpha` along `search` (MuJoCo's `PrimalEval`).
    #[inline(always)]
    fn eval(&self, alpha: f64, count: &mut usize) -> Point {
        let w = &*self.w;
        let mut cost = 0.0;
        let mut total = [0.0, w.quad_gauss[1], w.quad_gauss[2]];
        for i in 0..self.rows.len() {
            let start = w.jaref[i];
            let x = start + alpha * w.jv[i];
            let quad = &w.quad[i];
            let cost0 = if start < 0.0 { quad[0] } else { 0.0 };
            if x < 0.0 {
                total[0] += quad[0] - cost0;
                total[1] += quad[1];
                total[2] += quad[2];
            } else {
                cost -= cost0;
            }
        }
        cost += alpha * alpha * total[2] + alpha * total[1] + total[0];
        let mut deriv = [2.0 * alpha * total[2] + total[1], 2.0 * total[2]];
        if deriv[1] <= 0.0 {
            deriv[1] = MJ_MINVAL;
        }
        *count += 1;
        Point { alpha, cost, deriv }
    }

    /// MuJoCo's `PrimalSearch`: the step along `search` and the cost improvement it brings.
    #[inline(always)]
    fn line_search(&mut self, tolerance: f64, ls_iterations: usize, scale: f64) -> (f64, f64) {
        let nv = self.nv;
        let snorm = dot(&self.w.search[..nv], &self.w.search[..nv]).sqrt();
        if snorm < MJ_MINVAL {
            return (0.0, 0.0);
        }
        let gtol = tolerance * snorm / scale;
        let w = &mut *self.w;
        mul_mass(self.mass, nv, &w.search, &mut w.mv);
        for (i, r) in self.rows.iter().enumerate() {
            w.jv[i] = r.dot(&w.search, nv);
        }
        self.prepare();
        let mut n = 0;
        let p0 = self.eval(0.0, &mut n);
        let mut p1 = self.eval(p0.alpha - p0.deriv[0] / p0.deriv[1], &mut n);
        if p1.deriv[0].abs() < gtol && (p1.alpha == 0.0 || p1.cost < 0.0) {
            return (p1.alpha, -p1.cost);
        }
        let dir = if p1.deriv[0] < 0.0 { 1.0 } else { -1.0 };
        // One-sided search: Newton steps from the last point while its derivative keeps the
        // sign it had; `p2` is the point before the last.
        let mut p2 = p0;
        while p1.deriv[0] * dir <= -gtol && n < ls_iterations {
            p2 = p1;
            p1 = self.eval(p1.alpha - p1.deriv[0] / p1.deriv[1], &mut n);
            if p1.deriv[0].abs() < gtol && p1.cost < 0.0 {
                return (p1.alpha, -p1.cost);
            }
        }
        if n >= ls_iterations {
            return (p1.alpha, -p1.cost);
        }
        let mut p2next = p1;
        let mut p1next = self.eval(p1.alpha - p1.deriv[0] / p1.deriv[1], &mut n);
        while n < ls_iterations {
            let pmid = self.eval(0.5 * (p1.alpha + p2.alpha), &mut n);
            let candidates = [p1next, p2next, pmid];
            let mut best: Option<Point> = None;
            for c in candidates {
                if c.deriv[0].abs() < gtol && best.is_none_or(|b| c.cost < b.cost) {
                    best = Some(c);
                }
            }
            if let Some(b) = best {
                return (b.alpha, -b.cost);
            }
            let b1 = self.update_bracket(&mut p1, &candidates, &mut p1next, &mut n);
            let b2 = self.update_bracket(&mut p2, &candidates, &mut p2next, &mut n);
            if !b1 && !b2 {
                return (pmid.alpha, -pmid.cost);
            }
        }
        if p1.cost <= p2.cost && p1.cost < 0.0 {
            (p1.alpha, -p1.cost)
        } else if p2.cost <= p1.cost && p2.cost < 0.0 {
            (p2.alpha, -p2.cost)
        } else {
            (0.0, 0.0)
        }
    }

    /// MuJoCo's `updateBracket`: moves the bracket end `p` to the candidate with the derivative
    /// of its sign closest to zero, and evaluates the Newton point from there.
    #[inline(always)]
    fn update_bracket(&self, p: &mut Point, candidates: &[Point; 3], next: &mut Point, n: &mut usize) -> bool {
        let mut moved = false;
        for c in candidates {
            if (p.deriv[0] < 0.0 && c.deriv[0] < 0.0 && p.deriv[0] < c.deriv[0])
                || (p.deriv[0] > 0.0 && c.deriv[0] > 0.0 && p.deriv[0] > c.deriv[0])
            {
                *p = *c;
                moved = true;
            }
        }
        if moved {
            *next = self.eval(p.alpha - p.deriv[0] / p.deriv[1], n);
        }
        moved
    }
}

/// MuJoCo's Newton iterations for the one-sided `rows` from `qacc_smooth`, with the dense mass
/// matrix `mass` (both halves) and `qfrc_smooth`, in `workspace`: the acceleration into `qacc`
/// and the constraint force into `qfrc_constraint`. Inlined, so that it is compiled with the
/// substep that calls it (the AVX2 one's three-operand instructions; the same operations).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn solve(
    workspace: &mut Workspace,
    nv: usize,
    mass: &Matrix,
    qfrc_smooth: &[f64; MAX_DOF],
    qacc_smooth: &[f64; MAX_DOF],
    rows: &[Row],
    settings: &NewtonSettings,
    qacc: &mut [f64; MAX_DOF],
    qfrc_constraint: &mut [f64; MAX_DOF],
) {
    let rows = &rows[..rows.len().min(MAX_ROWS)];
    for (i, r) in rows.iter().enumerate() {
        workspace.d[i] = 1.0 / r.r;
    }
    workspace.qacc = *qacc_smooth;
    workspace.factored = false;
    let mut s = State { nv, mass, qfrc_smooth, rows, w: workspace };
    let start = s.w.qacc;
    mul_mass(mass, nv, &start, &mut s.w.ma);
    for (i, r) in rows.iter().enumerate() {
        s.w.jaref[i] = r.dot(&s.w.qacc, nv) - r.aref;
    }
    s.update_constraint();
    s.update_grad();
    let scale = match settings.mean_inertia {
        Some(mean) => 1.0 / (mean * (nv.max(1) as f64)),
        None => 1.0 / (0..nv).map(|i| mass[i * MAX_DOF + i]).sum::<f64>(),
    };
    let tol = settings.tolerance;
    let norm = |v: &[f64; MAX_DOF]| dot(&v[..nv], &v[..nv]).sqrt();
    // The zero-iteration exits: the duality gap (with M) and the gradient, then the Newton
    // decrement (with H) and the gradient.
    let flg_gradient = scale * norm(&s.w.grad) < tol;
    let mut done = false;
    if flg_gradient {
        let mut mgrad = s.w.grad;
        let factor = &mut s.w.mass_factor;
        for a in 0..nv {
            factor[a * MAX_DOF..a * MAX_DOF + a + 1].copy_from_slice(&mass[a * MAX_DOF..a * MAX_DOF + a + 1]);
        }
        ldl_factor(factor, nv);
        ldl_solve(factor, nv, &mut mgrad);
        done = (0.5 * scale * dot(&s.w.grad[..nv], &mgrad[..nv])).max(0.0) < tol;
    }
    if !done {
        s.make_hessian();
        s.update_mgrad();
        done = flg_gradient && (0.5 * scale * dot(&s.w.grad[..nv], &s.w.mgrad[..nv])).max(0.0) < tol;
    }
    if !done {
        for i in 0..nv {
            s.w.search[i] = -s.w.mgrad[i];
        }
    }
    let mut iter = 0;
    while !done && iter < settings.iterations {
        let (alpha, ls_improvement) = s.line_search(tol * settings.ls_tolerance, settings.ls_iterations, scale);
        if alpha == 0.0 {
            break;
        }
        let w = &mut *s.w;
        for i in 0..nv {
            w.qacc[i] += alpha * w.search[i];
            w.ma[i] += alpha * w.mv[i];
        }
        for i in 0..rows.len() {
            w.jaref[i] += alpha * w.jv[i];
        }
        s.update_constraint();
        s.make_hessian();
        s.update_grad();
        s.update_mgrad();
        let improvement = scale * ls_improvement;
        let gradient = scale * norm(&s.w.grad);
        let decrement = (0.5 * scale * dot(&s.w.grad[..nv], &s.w.mgrad[..nv])).max(0.0);
        iter += 1;
        if (improvement > 0.0 && improvement < tol) || gradient < tol || decrement < tol {
            break;
        }
        for i in 0..nv {
            s.w.search[i] = -s.w.mgrad[i];
        }
    }
    *qacc = s.w.qacc;
    *qfrc_constraint = s.w.qfrc_constraint;
}

#[cfg(test)]
mod tests {
    use super::*;

    const SETTINGS: NewtonSettings = NewtonSettings {
        tolerance: 1e-8,
        ls_tolerance: 0.01,
        ls_iterations: 50,
        iterations: 100,
        mean_inertia: None,
        replayable: true,
    };

    #[test]
    fn one_row_lands_on_the_closed_form() {
        // nv = 1, M = 2, τ = −10 (a0 = −5) pushing into a lower limit, D = 4, aref = 1:
        // (2 + 4) a = −10 + 4 → a = −1 in one Newton step; force 8.
        let mut mass = [0.0; MAX_DOF * MAX_DOF];
        mass[0] = 2.0;
        let (mut tau, mut a0) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        (tau[0], a0[0]) = (-10.0, -5.0);
        let rows = [Row::from(&LimitRow { dof: 0, jac: 1.0, r: 0.25, aref: 1.0 })];
        let (mut qacc, mut qfrc) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        solve(&mut Workspace::new(), 1, &mass, &tau, &a0, &rows, &SETTINGS, &mut qacc, &mut qfrc);
        assert!((qacc[0] + 1.0).abs() < 1e-14 && (qfrc[0] - 8.0).abs() < 1e-13, "{} {}", qacc[0], qfrc[0]);
    }

    #[test]
    fn two_rows_active_together_and_one_inactive_from_the_start() {
        // nv = 2, M = I, τ = (−4, −4), so a0 = (−4, −4). Lower limits on both dofs, D = 1:
        // row 0 with aref 0, row 1 with aref −3.5. Both are active at a0 and at the optimum
        // (−2, −3.75), where row 1's jar = −0.25 < 0: one Newton step lands there. With
        // aref −5, row 1 is inactive at a0 (jar = 1) and stays so: the optimum is (−2, −4).
        // (Sets that change on the way are compared with MuJoCo itself in tests/planar.rs.)
        let mut mass = [0.0; MAX_DOF * MAX_DOF];
        (mass[0], mass[MAX_DOF + 1]) = (1.0, 1.0);
        let (mut tau, mut a0) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        (tau[0], tau[1], a0[0], a0[1]) = (-4.0, -4.0, -4.0, -4.0);
        let (mut qacc, mut qfrc) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        let mut workspace = Workspace::new();
        let mut rows =
            [LimitRow { dof: 0, jac: 1.0, r: 1.0, aref: 0.0 }, LimitRow { dof: 1, jac: 1.0, r: 1.0, aref: -3.5 }]
                .map(|l| Row::from(&l));
        solve(&mut workspace, 2, &mass, &tau, &a0, &rows, &SETTINGS, &mut qacc, &mut qfrc);
        assert!((qacc[0] + 2.0).abs() < 1e-14 && (qacc[1] + 3.75).abs() < 1e-14, "{qacc:?}");
        rows[1].aref = -5.0;
        solve(&mut workspace, 2, &mass, &tau, &a0, &rows, &SETTINGS, &mut qacc, &mut qfrc);
        assert!((qacc[0] + 2.0).abs() < 1e-14 && (qacc[1] + 4.0).abs() < 1e-14, "{qacc:?}");
        assert_eq!(qfrc[1], 0.0);
    }

    #[test]
    fn a_workspace_kept_from_other_solves_gives_a_fresh_ones_bits() {
        // Random problems, one after the other in one workspace, each against a fresh
        // workspace: nothing of an earlier solve may leak into a later one (the factor of `H`
        // is reused within a solve only). Every other problem has all its rows pushing from
        // the start, so that problems of the same size meet the same active set.
        let mut rng = snn4hrl_core::Rng::new(3);
        let mut kept = Workspace::new();
        let mut changed = 0;
        for problem in 0..400 {
            let nv = [2, 5, 7][rng.below(3)];
            let mut a = [0.0; MAX_DOF * MAX_DOF];
            for x in a.iter_mut() {
                *x = rng.normal();
            }
            let mut mass = [0.0; MAX_DOF * MAX_DOF];
            for i in 0..nv {
                for j in 0..nv {
                    let aat: f64 = (0..nv).map(|k| a[i * MAX_DOF + k] * a[j * MAX_DOF + k]).sum();
                    mass[i * MAX_DOF + j] = aat + if i == j { nv as f64 } else { 0.0 };
                }
            }
            let (mut tau, mut a0) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
            for i in 0..nv {
                (tau[i], a0[i]) = (5.0 * rng.normal(), 5.0 * rng.normal());
            }
            let pushing = problem % 2 == 0;
            let rows: Vec<Row> = (0..[4, 8, 12][rng.below(3)])
                .map(|_| {
                    let mut j = [0.0; MAX_DOF];
                    for x in &mut j[..nv] {
                        *x = rng.normal();
                    }
                    let aref = if pushing { 100.0 } else { 5.0 * rng.normal() };
                    Row { j, r: rng.uniform_range(0.05, 2.0), aref }
                })
                .collect();
            let solve_in = |workspace: &mut Workspace| {
                let (mut qacc, mut qfrc) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
                solve(workspace, nv, &mass, &tau, &a0, &rows, &SETTINGS, &mut qacc, &mut qfrc);
                (qacc.map(f64::to_bits), qfrc.map(f64::to_bits))
            };
            assert_eq!(solve_in(&mut kept), solve_in(&mut Workspace::new()), "problem {problem}");
            let active_at_start = rows.iter().filter(|r| r.dot(&a0, nv) - r.aref < 0.0).count();
            changed += (kept.active[..rows.len()].iter().filter(|&&x| x).count() != active_at_start) as usize;
        }
        assert!(changed > 50, "{changed} problems whose active set changed within the solve");
    }
}
