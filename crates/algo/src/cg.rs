//! Conjugate gradient for `A x = b` with `A` symmetric positive definite, given only as a
//! matrix-vector product (TRPO's Fisher-vector product; SPEC §5: 10 iterations, residual
//! tolerance 1e-10, starting from `x = 0`).

/// Result of [`conjugate_gradient`].
#[derive(Clone, Debug, PartialEq)]
pub struct CgOutcome {
    /// The approximate solution.
    pub x: Vec<f64>,
    /// `A x`, accumulated from the products CG computed anyway (`A x = Σ αᵢ A pᵢ`), so the
    /// caller needs no extra product for `xᵀAx`.
    pub ax: Vec<f64>,
    /// Iterations run.
    pub iterations: usize,
    /// `‖r‖²` at the end.
    pub residual_sq: f64,
}

/// Runs at most `iterations` CG steps; stops early once `‖r‖² < residual_tol`.
pub fn conjugate_gradient(
    mut apply: impl FnMut(&[f64], &mut [f64]),
    b: &[f64],
    iterations: usize,
    residual_tol: f64,
) -> CgOutcome {
    let n = b.len();
    let mut x = vec![0.0; n];
    let mut ax = vec![0.0; n];
    let mut r = b.to_vec();
    let mut p = b.to_vec();
    let mut ap = vec![0.0; n];
    let mut rr: f64 = r.iter().map(|v| v * v).sum();
    let mut done = 0;
    for _ in 0..iterations {
        if rr < residual_tol {
            break;
        }
        apply(&p, &mut ap);
        let pap: f64 = p.iter().zip(&ap).map(|(a, b)| a * b).sum();
        let alpha = rr / pap;
        for i in 0..n {
            x[i] += alpha * p[i];
            ax[i] += alpha * ap[i];
            r[i] -= alpha * ap[i];
        }
        let rr_new: f64 = r.iter().map(|v| v * v).sum();
        let beta = rr_new / rr;
        for i in 0..n {
            p[i] = r[i] + beta * p[i];
        }
        rr = rr_new;
        done += 1;
    }
    CgOutcome { x, ax, iterations: done, residual_sq: rr }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_known_system() {
        // A = [[4, 1], [1, 3]], b = [1, 2] → x = [1/11, 7/11]; CG is exact in n = 2 steps.
        let a = [[4.0, 1.0], [1.0, 3.0]];
        let out = conjugate_gradient(
            |v, y| {
                y[0] = a[0][0] * v[0] + a[0][1] * v[1];
                y[1] = a[1][0] * v[0] + a[1][1] * v[1];
            },
            &[1.0, 2.0],
            10,
            1e-10,
        );
        assert!((out.x[0] - 1.0 / 11.0).abs() < 1e-12 && (out.x[1] - 7.0 / 11.0).abs() < 1e-12);
        assert!(out.iterations <= 3, "stops on the tolerance: {}", out.iterations);
        // A x = b at the solution, and the accumulated A x agrees.
        assert!((out.ax[0] - 1.0).abs() < 1e-12 && (out.ax[1] - 2.0).abs() < 1e-12, "{:?}", out.ax);
    }

    #[test]
    fn respects_the_iteration_cap() {
        // Diagonal 50×50 with distinct eigenvalues needs 50 steps; capped at 10.
        let out = conjugate_gradient(
            |v, y| {
                for i in 0..v.len() {
                    y[i] = (i + 1) as f64 * v[i];
                }
            },
            &[1.0; 50],
            10,
            1e-10,
        );
        assert_eq!(out.iterations, 10);
        assert!(out.residual_sq > 1e-10);
        // The accumulated A x equals a direct product even when CG stops early.
        for i in 0..50 {
            assert!((out.ax[i] - (i + 1) as f64 * out.x[i]).abs() < 1e-12);
        }
    }
}
