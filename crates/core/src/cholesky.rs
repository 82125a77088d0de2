//! Dense Cholesky factorisation and solve for small symmetric positive definite systems (the
//! linear baseline's normal equations, the planar solver's joint-limit system).

/// Factors `A = L Lᵀ` in place: `a` is `n × n` row-major and its lower triangle becomes `L`.
/// Returns `false` (leaving `a` partly overwritten) when `A` is not positive definite: a pivot
/// is not finite or not positive.
pub fn cholesky_factor(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place (`x` holds `b` on entry) with the factor of
/// [`cholesky_factor`]: `L y = b`, then `Lᵀ x = y`.
pub fn cholesky_solve(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        for k in 0..i {
            x[i] -= l[i * n + k] * x[k];
        }
        x[i] /= l[i * n + i];
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            x[i] -= l[k * n + i] * x[k];
        }
        x[i] /= l[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_known_system_and_a_matrix_that_is_not_positive_definite() {
        // [[4, 2], [2, 3]] x = [2, 1] → x = [0.5, 0]; L = [[2, 0], [1, √2]].
        let mut a = [4.0, 2.0, 2.0, 3.0];
        assert!(cholesky_factor(&mut a, 2));
        assert_eq!((a[0], a[2]), (2.0, 1.0));
        let mut x = [2.0, 1.0];
        cholesky_solve(&a, 2, &mut x);
        assert!((x[0] - 0.5).abs() < 1e-15 && x[1].abs() < 1e-15, "{x:?}");
        assert!(!cholesky_factor(&mut [1.0, 2.0, 2.0, 1.0], 2));
        assert!(!cholesky_factor(&mut [f64::NAN], 1));
    }
}
