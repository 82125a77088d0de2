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

/// The iterate and everything MuJoCo keeps with it.
struct State<'a> {
    nv: usize,
    mass: &'a Matrix,
    qfrc_smooth: &'a [f64; MAX_DOF],
    rows: &'a [Row],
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
    /// The factor of `H`.
    hessian: Matrix,
    search: [f64; MAX_DOF],
    mv: [f64; MAX_DOF],
    jv: [f64; MAX_ROWS],
    /// Per row: `½ D jar²`, `D jar Jv`, `½ D Jv²`.
    quad: [[f64; 3]; MAX_ROWS],
    /// The Gauss term's change along `search`: `[0, vᵀ(Ma − τ), ½ vᵀMv]`.
    quad_gauss: [f64; 3],
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn mul_mass(mass: &Matrix, nv: usize, v: &[f64; MAX_DOF], out: &mut [f64; MAX_DOF]) {
    for i in 0..nv {
        out[i] = dot(&mass[i * MAX_DOF..i * MAX_DOF + nv], &v[..nv]);
    }
}

impl State<'_> {
    /// `mj_constraintUpdate` for limit rows and the constraint force in joint space (MuJoCo's
    /// `PrimalUpdateConstraint`; its total cost is not needed: the line search works with cost
    /// changes and the termination with the line search's improvement).
    fn update_constraint(&mut self) {
        self.qfrc_constraint = [0.0; MAX_DOF];
        for (i, r) in self.rows.iter().enumerate() {
            self.active[i] = self.jaref[i] < 0.0;
            if self.active[i] {
                let f = -self.d[i] * self.jaref[i];
                for k in 0..self.nv {
                    self.qfrc_constraint[k] += r.j[k] * f;
                }
            }
        }
    }

    fn update_grad(&mut self) {
        for i in 0..self.nv {
            self.grad[i] = self.ma[i] - self.qfrc_smooth[i] - self.qfrc_constraint[i];
        }
    }

    /// Factors `H = M + Σ_active D JᵀJ` for the current active set. Only the lower triangle
    /// and the diagonal are built: they are all that [`ldl_factor`] reads (row `a` of the sum
    /// takes `D Jₐ J_b` for `b ≤ a`, rows in order, as the full square would).
    fn make_hessian(&mut self) {
        let nv = self.nv;
        for a in 0..nv {
            let row = a * MAX_DOF..a * MAX_DOF + a + 1;
            self.hessian[row.clone()].copy_from_slice(&self.mass[row]);
        }
        for (i, r) in self.rows.iter().enumerate() {
            if self.active[i] {
                for a in 0..nv {
                    let dja = self.d[i] * r.j[a];
                    if dja != 0.0 {
                        for b in 0..=a {
                            self.hessian[a * MAX_DOF + b] += dja * r.j[b];
                        }
                    }
                }
            }
        }
        ldl_factor(&mut self.hessian, nv);
    }

    fn update_mgrad(&mut self) {
        self.mgrad = self.grad;
        ldl_solve(&self.hessian, self.nv, &mut self.mgrad);
    }

    /// The quadratics of the line search along `search` (MuJoCo's `PrimalPrepare`).
    fn prepare(&mut self) {
        let nv = self.nv;
        self.quad_gauss[1] = dot(&self.search[..nv], &self.ma[..nv]) - dot(&self.qfrc_smooth[..nv], &self.search[..nv]);
        self.quad_gauss[2] = 0.5 * dot(&self.search[..nv], &self.mv[..nv]);
        for i in 0..self.rows.len() {
            let (d, jaref, jv) = (self.d[i], self.jaref[i], self.jv[i]);
            let dj0 = d * jaref;
            self.quad[i] = [0.5 * (jaref * dj0), jv * dj0, 0.5 * (jv * d * jv)];
        }
    }

    /// The cost change and its derivatives at `alpha` along `search` (MuJoCo's `PrimalEval`).
    fn eval(&self, alpha: f64, count: &mut usize) -> Point {
        let mut cost = 0.0;
        let mut total = [0.0, self.quad_gauss[1], self.quad_gauss[2]];
        for i in 0..self.rows.len() {
            let start = self.jaref[i];
            let x = start + alpha * self.jv[i];
            let quad = &self.quad[i];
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
    fn line_search(&mut self, tolerance: f64, ls_iterations: usize, scale: f64) -> (f64, f64) {
        let nv = self.nv;
        let snorm = dot(&self.search[..nv], &self.search[..nv]).sqrt();
        if snorm < MJ_MINVAL {
            return (0.0, 0.0);
        }
        let gtol = tolerance * snorm / scale;
        let search = self.search;
        mul_mass(self.mass, nv, &search, &mut self.mv);
        for (i, r) in self.rows.iter().enumerate() {
            self.jv[i] = r.dot(&search, nv);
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
/// matrix `mass` (both halves) and `qfrc_smooth`: the acceleration into `qacc` and the
/// constraint force into `qfrc_constraint`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve(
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
    let mut d = [0.0; MAX_ROWS];
    for (i, r) in rows.iter().enumerate() {
        d[i] = 1.0 / r.r;
    }
    let mut s = State {
        nv,
        mass,
        qfrc_smooth,
        rows,
        d,
        qacc: *qacc_smooth,
        ma: [0.0; MAX_DOF],
        jaref: [0.0; MAX_ROWS],
        active: [false; MAX_ROWS],
        qfrc_constraint: [0.0; MAX_DOF],
        grad: [0.0; MAX_DOF],
        mgrad: [0.0; MAX_DOF],
        hessian: [0.0; MAX_DOF * MAX_DOF],
        search: [0.0; MAX_DOF],
        mv: [0.0; MAX_DOF],
        jv: [0.0; MAX_ROWS],
        quad: [[0.0; 3]; MAX_ROWS],
        quad_gauss: [0.0; 3],
    };
    let start = s.qacc;
    mul_mass(mass, nv, &start, &mut s.ma);
    for (i, r) in rows.iter().enumerate() {
        s.jaref[i] = r.dot(&s.qacc, nv) - r.aref;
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
    let flg_gradient = scale * norm(&s.grad) < tol;
    let mut done = false;
    if flg_gradient {
        let mut mgrad = s.grad;
        let mut factor = *mass;
        ldl_factor(&mut factor, nv);
        ldl_solve(&factor, nv, &mut mgrad);
        done = (0.5 * scale * dot(&s.grad[..nv], &mgrad[..nv])).max(0.0) < tol;
    }
    if !done {
        s.make_hessian();
        s.update_mgrad();
        done = flg_gradient && (0.5 * scale * dot(&s.grad[..nv], &s.mgrad[..nv])).max(0.0) < tol;
    }
    if !done {
        for i in 0..nv {
            s.search[i] = -s.mgrad[i];
        }
    }
    let mut iter = 0;
    while !done && iter < settings.iterations {
        let (alpha, ls_improvement) = s.line_search(tol * settings.ls_tolerance, settings.ls_iterations, scale);
        if alpha == 0.0 {
            break;
        }
        for i in 0..nv {
            s.qacc[i] += alpha * s.search[i];
            s.ma[i] += alpha * s.mv[i];
        }
        for i in 0..rows.len() {
            s.jaref[i] += alpha * s.jv[i];
        }
        s.update_constraint();
        s.make_hessian();
        s.update_grad();
        s.update_mgrad();
        let improvement = scale * ls_improvement;
        let gradient = scale * norm(&s.grad);
        let decrement = (0.5 * scale * dot(&s.grad[..nv], &s.mgrad[..nv])).max(0.0);
        iter += 1;
        if (improvement > 0.0 && improvement < tol) || gradient < tol || decrement < tol {
            break;
        }
        for i in 0..nv {
            s.search[i] = -s.mgrad[i];
        }
    }
    *qacc = s.qacc;
    *qfrc_constraint = s.qfrc_constraint;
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
        solve(1, &mass, &tau, &a0, &rows, &SETTINGS, &mut qacc, &mut qfrc);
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
        let mut rows =
            [LimitRow { dof: 0, jac: 1.0, r: 1.0, aref: 0.0 }, LimitRow { dof: 1, jac: 1.0, r: 1.0, aref: -3.5 }]
                .map(|l| Row::from(&l));
        solve(2, &mass, &tau, &a0, &rows, &SETTINGS, &mut qacc, &mut qfrc);
        assert!((qacc[0] + 2.0).abs() < 1e-14 && (qacc[1] + 3.75).abs() < 1e-14, "{qacc:?}");
        rows[1].aref = -5.0;
        solve(2, &mass, &tau, &a0, &rows, &SETTINGS, &mut qacc, &mut qfrc);
        assert!((qacc[0] + 2.0).abs() < 1e-14 && (qacc[1] + 4.0).abs() < 1e-14, "{qacc:?}");
        assert_eq!(qfrc[1], 0.0);
    }
}
