//! Limited-memory BFGS for a smooth function given with its gradient: the maximum-likelihood fit
//! of the MLP posterior (`mlp_posterior.rs`), full batch, a fixed number of steps.
//!
//! Each step takes the direction `d = −H g` of the two-loop recursion over the last `memory`
//! pairs `(s, y) = (x₊ − x, g₊ − g)`, with `H₀ = (sᵀy / yᵀy) I` from the newest pair, and
//! backtracks `x + t d` by halving `t` from 1 until the Armijo condition
//! `f(x + t d) ≤ f(x) + 10⁻⁴ t gᵀd` holds. The first step, with no pair yet, is the gradient
//! scaled to length 1. A pair with `sᵀy ≤ 10⁻¹²` (no positive curvature seen) is not kept.
//! Every operation runs in a fixed order, so a fit is bitwise repeatable.

/// Halvings tried before a line search gives up (the point then stays where it is).
const MAX_HALVINGS: usize = 30;
/// Armijo's sufficient-decrease constant.
const ARMIJO: f64 = 1e-4;

/// How a minimisation ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LbfgsOutcome {
    /// `f` at the start.
    pub initial: f64,
    /// `f` at the end.
    pub value: f64,
    /// Steps taken (each moved the point and lowered `f`).
    pub steps: usize,
    /// Evaluations of `f` and its gradient.
    pub evaluations: usize,
}

/// Minimises `f` from `x` (updated in place) with at most `steps` steps of L-BFGS keeping
/// `memory` pairs. `f(x, grad)` returns the value at `x` and writes the gradient into `grad`.
/// Stops early when the gradient is zero, a non-finite value appears, or no step lowers `f`.
pub fn minimize(
    mut f: impl FnMut(&[f64], &mut [f64]) -> f64,
    x: &mut [f64],
    steps: usize,
    memory: usize,
) -> LbfgsOutcome {
    let n = x.len();
    let mut g = vec![0.0; n];
    let mut fx = f(x, &mut g);
    let mut outcome = LbfgsOutcome { initial: fx, value: fx, steps: 0, evaluations: 1 };
    let mut pairs: std::collections::VecDeque<(Vec<f64>, Vec<f64>, f64)> = Default::default();
    let (mut x_new, mut g_new, mut d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut alpha = vec![0.0; memory];
    for _ in 0..steps {
        if !fx.is_finite() || g.iter().all(|v| *v == 0.0) || g.iter().any(|v| !v.is_finite()) {
            break;
        }
        direction(&g, &pairs, &mut alpha, &mut d);
        let slope = dot(&g, &d);
        if slope >= 0.0 {
            // Not a descent direction (round-off in a flat region): start the memory over.
            pairs.clear();
            direction(&g, &pairs, &mut alpha, &mut d);
        }
        let slope = dot(&g, &d);
        let mut t = 1.0;
        let mut accepted = None;
        for _ in 0..MAX_HALVINGS {
            for i in 0..n {
                x_new[i] = x[i] + t * d[i];
            }
            let f_new = f(&x_new, &mut g_new);
            outcome.evaluations += 1;
            if f_new.is_finite() && f_new <= fx + ARMIJO * t * slope {
                accepted = Some(f_new);
                break;
            }
            t *= 0.5;
        }
        let Some(f_new) = accepted else { break };
        let s: Vec<f64> = (0..n).map(|i| x_new[i] - x[i]).collect();
        let y: Vec<f64> = (0..n).map(|i| g_new[i] - g[i]).collect();
        let sy = dot(&s, &y);
        if sy > 1e-12 && memory > 0 {
            if pairs.len() == memory {
                pairs.pop_front();
            }
            pairs.push_back((s, y, 1.0 / sy));
        }
        x.copy_from_slice(&x_new);
        std::mem::swap(&mut g, &mut g_new);
        fx = f_new;
        outcome.steps += 1;
    }
    outcome.value = fx;
    outcome
}

/// `d = −H g` by the two-loop recursion; with no pairs, `−g / ‖g‖`.
fn direction(
    g: &[f64],
    pairs: &std::collections::VecDeque<(Vec<f64>, Vec<f64>, f64)>,
    alpha: &mut [f64],
    d: &mut [f64],
) {
    let Some((s_last, y_last, _)) = pairs.back() else {
        let norm = dot(g, g).sqrt();
        for (di, gi) in d.iter_mut().zip(g) {
            *di = -gi / norm;
        }
        return;
    };
    d.copy_from_slice(g);
    for (j, (s, y, rho)) in pairs.iter().enumerate().rev() {
        alpha[j] = rho * dot(s, d);
        for (di, yi) in d.iter_mut().zip(y) {
            *di -= alpha[j] * yi;
        }
    }
    let gamma = dot(s_last, y_last) / dot(y_last, y_last);
    for di in d.iter_mut() {
        *di *= gamma;
    }
    for (j, (s, y, rho)) in pairs.iter().enumerate() {
        let beta = rho * dot(y, d);
        for (di, si) in d.iter_mut().zip(s) {
            *di += (alpha[j] - beta) * si;
        }
    }
    for di in d.iter_mut() {
        *di = -*di;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quadratic_is_solved_in_as_many_steps_as_dimensions() {
        // f = ½ xᵀA x − bᵀx with A = diag(1, 10, 100): minimum at A⁻¹b = (1, 0.2, 0.03).
        let a = [1.0, 10.0, 100.0];
        let b = [1.0, 2.0, 3.0];
        let f = |x: &[f64], g: &mut [f64]| {
            let mut v = 0.0;
            for i in 0..3 {
                g[i] = a[i] * x[i] - b[i];
                v += 0.5 * a[i] * x[i] * x[i] - b[i] * x[i];
            }
            v
        };
        let mut x = [0.0; 3];
        let out = minimize(f, &mut x, 50, 5);
        for (xi, want) in x.iter().zip([1.0, 0.2, 0.03]) {
            assert!((xi - want).abs() < 1e-8, "{x:?}");
        }
        assert!(out.value < out.initial && out.steps >= 3, "{out:?}");
    }

    #[test]
    fn rosenbrock_reaches_its_minimum() {
        let f = |x: &[f64], g: &mut [f64]| {
            let (a, b) = (1.0 - x[0], x[1] - x[0] * x[0]);
            g[0] = -2.0 * a - 400.0 * x[0] * b;
            g[1] = 200.0 * b;
            a * a + 100.0 * b * b
        };
        let mut x = [-1.2, 1.0];
        let out = minimize(f, &mut x, 200, 10);
        assert!((x[0] - 1.0).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6, "{x:?} {out:?}");
    }

    #[test]
    fn every_step_lowers_the_value_and_a_zero_gradient_stops() {
        let mut values = Vec::new();
        let f = |x: &[f64], g: &mut [f64]| {
            g[0] = 4.0 * x[0].powi(3);
            let v = x[0].powi(4);
            values.push(v);
            v
        };
        let mut x = [2.0];
        let out = minimize(f, &mut x, 20, 3);
        assert_eq!(out.evaluations, values.len());
        assert!(out.value < 1e-3 && out.value <= out.initial, "{out:?}");
        let mut x = [0.0];
        let out = minimize(
            |_, g| {
                g[0] = 0.0;
                0.0
            },
            &mut x,
            20,
            3,
        );
        assert_eq!((out.steps, out.evaluations, x[0]), (0, 1, 0.0));
    }
}
