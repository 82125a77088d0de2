//! Generalised advantage estimation and discounted returns (Schulman et al. 2016).
//!
//! For a path with rewards `r_t` and baseline values `V_t`, `t < T`:
//! `δ_t = r_t + γ V_{t+1} − V_t` with `V_T = 0` (paths cut at the maximum length are
//! bootstrapped with 0, as in rllab), `Â_t = Σ_l (γλ)^l δ_{t+l}`, and the discounted return
//! `R_t = Σ_l γ^l r_{t+l}` (the baseline's regression target).

use snn4hrl_core::PathSlice;

/// Writes advantages for every step of every path.
pub fn advantages(
    rewards: &[f64],
    values: &[f64],
    paths: &[PathSlice],
    discount: f64,
    lambda: f64,
    out: &mut Vec<f64>,
) {
    out.resize(rewards.len(), 0.0);
    for p in paths {
        let mut acc = 0.0;
        for t in (p.start..p.end).rev() {
            let next_v = if t + 1 < p.end { values[t + 1] } else { 0.0 };
            let delta = rewards[t] + discount * next_v - values[t];
            acc = delta + discount * lambda * acc;
            out[t] = acc;
        }
    }
}

/// Writes the discounted return-to-go of every step.
pub fn discounted_returns(rewards: &[f64], paths: &[PathSlice], discount: f64, out: &mut Vec<f64>) {
    out.resize(rewards.len(), 0.0);
    for p in paths {
        let mut acc = 0.0;
        for t in (p.start..p.end).rev() {
            acc = rewards[t] + discount * acc;
            out[t] = acc;
        }
    }
}

/// Centres and scales in place: `(A − mean) / (std + 1e-8)` (population std).
pub fn normalize(a: &mut [f64]) {
    let n = a.len() as f64;
    let mean = a.iter().sum::<f64>() / n;
    let var = a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let scale = 1.0 / (var.sqrt() + 1e-8);
    for x in a.iter_mut() {
        *x = (*x - mean) * scale;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paths() -> Vec<PathSlice> {
        vec![
            PathSlice { start: 0, end: 3, terminated: false, caught: [0, 0] },
            PathSlice { start: 3, end: 5, terminated: true, caught: [0, 0] },
        ]
    }

    #[test]
    fn known_advantages() {
        // Path 1: r = [1, 2, 3], V = [0.5, 1, 2], γ = 0.9, λ = 0.5.
        //   δ₂ = 3 − 2 = 1;  δ₁ = 2 + 0.9·2 − 1 = 2.8;  δ₀ = 1 + 0.9·1 − 0.5 = 1.4
        //   A₂ = 1;  A₁ = 2.8 + 0.45·1 = 3.25;  A₀ = 1.4 + 0.45·3.25 = 2.8625
        // Path 2: r = [−1, 4], V = [0, 1]:  δ₁ = 3, δ₀ = −1 + 0.9 = −0.1;  A₁ = 3, A₀ = 1.25.
        let r = [1.0, 2.0, 3.0, -1.0, 4.0];
        let v = [0.5, 1.0, 2.0, 0.0, 1.0];
        let mut a = Vec::new();
        advantages(&r, &v, &paths(), 0.9, 0.5, &mut a);
        let want = [2.8625, 3.25, 1.0, 1.25, 3.0];
        for (x, w) in a.iter().zip(want) {
            assert!((x - w).abs() < 1e-12, "{a:?}");
        }
    }

    #[test]
    fn lambda_one_with_zero_baseline_is_the_return() {
        // With V = 0 and λ = 1, Â_t = R_t: path 1 R = [1 + .9·2 + .81·3, 2 + .9·3, 3] = [5.23, 4.7, 3].
        let r = [1.0, 2.0, 3.0, -1.0, 4.0];
        let (mut a, mut ret) = (Vec::new(), Vec::new());
        advantages(&r, &[0.0; 5], &paths(), 0.9, 1.0, &mut a);
        discounted_returns(&r, &paths(), 0.9, &mut ret);
        let want = [5.23, 4.7, 3.0, 2.6, 4.0];
        for i in 0..5 {
            assert!((a[i] - want[i]).abs() < 1e-12 && (ret[i] - want[i]).abs() < 1e-12, "{a:?} {ret:?}");
        }
    }

    #[test]
    fn normalize_gives_zero_mean_unit_std() {
        let mut a = vec![1.0, 2.0, 3.0, 4.0];
        normalize(&mut a);
        // mean 2.5, population std √1.25.
        let s = 1.25f64.sqrt() + 1e-8;
        assert!((a[0] + 1.5 / s).abs() < 1e-12 && (a[3] - 1.5 / s).abs() < 1e-12);
    }
}
