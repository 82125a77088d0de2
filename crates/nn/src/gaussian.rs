//! Diagonal Gaussian `N(μ, diag(σ²))` with `σ = exp(log_std)`: the maths TRPO needs.
//!
//! * `log p(a) = −½ Σ_i ((a_i − μ_i)/σ_i)² − Σ_i log σ_i − (d/2) log 2π`
//! * `KL(p₀ ‖ p₁) = Σ_i [log σ₁ᵢ − log σ₀ᵢ + (σ₀ᵢ² + (μ₀ᵢ − μ₁ᵢ)²) / (2σ₁ᵢ²) − ½]`
//! * `H(p) = Σ_i (log σ_i + ½ log 2πe)`

const LN_2PI: f64 = 1.837_877_066_409_345_3;

/// Log-density of `a` under `N(mean, exp(log_std)²)`.
pub fn log_likelihood(a: &[f64], mean: &[f64], log_std: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..a.len() {
        let z = (a[i] - mean[i]) * (-log_std[i]).exp();
        s += -0.5 * z * z - log_std[i];
    }
    s - 0.5 * a.len() as f64 * LN_2PI
}

/// `KL(N(mean0, σ0²) ‖ N(mean1, σ1²))`.
pub fn kl(mean0: &[f64], log_std0: &[f64], mean1: &[f64], log_std1: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..mean0.len() {
        let var0 = (2.0 * log_std0[i]).exp();
        let var1 = (2.0 * log_std1[i]).exp();
        let dm = mean0[i] - mean1[i];
        s += log_std1[i] - log_std0[i] + (var0 + dm * dm) / (2.0 * var1) - 0.5;
    }
    s
}

/// Differential entropy.
pub fn entropy(log_std: &[f64]) -> f64 {
    log_std.iter().map(|l| l + 0.5 * (LN_2PI + 1.0)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        // Standard normal at 0 in 1-d: −½ log 2π ≈ −0.918938533.
        assert!((log_likelihood(&[0.0], &[0.0], &[0.0]) + 0.918_938_533_204_672_7).abs() < 1e-15);
        // σ = e, a − μ = e: −½ − 1 − ½ log 2π.
        let e = std::f64::consts::E;
        let want = -0.5 - 1.0 - 0.5 * LN_2PI;
        assert!((log_likelihood(&[e + 1.0], &[1.0], &[1.0]) - want).abs() < 1e-14);
        // KL(N(0,1) ‖ N(1,1)) = ½; KL(N(0,1) ‖ N(0,4)) = log 2 + 1/8 − ½.
        assert!((kl(&[0.0], &[0.0], &[1.0], &[0.0]) - 0.5).abs() < 1e-15);
        let ln2 = std::f64::consts::LN_2;
        assert!((kl(&[0.0], &[0.0], &[0.0], &[ln2]) - (ln2 + 0.125 - 0.5)).abs() < 1e-15);
        // KL(p, p) = 0.
        assert_eq!(kl(&[0.3, -1.0], &[0.2, -0.7], &[0.3, -1.0], &[0.2, -0.7]), 0.0);
        // H(N(0,1)) = ½ log 2πe ≈ 1.41893853.
        assert!((entropy(&[0.0]) - 1.418_938_533_204_672_7).abs() < 1e-15);
    }
}
