//! The Gumbel-softmax relaxation of a categorical choice (Jang et al. 2017; Maddison et al.
//! 2017), for the straight-through manager (the paper's Discussion: "end-to-end training … using
//! the new straight-through gradient estimators").
//!
//! A choice `k ~ softmax(l)` is `argmax(l + g)` with `g` independent standard Gumbel noise
//! (the Gumbel-max trick). Its relaxation is `z = softmax((l + g) / τ)`, a point of the simplex
//! that tends to the one-hot of `k` as the temperature `τ → 0`:
//! * `∂z/∂l = (diag(z) − z zᵀ) / τ`, so a cotangent `ḡ` of `z` gives `z ⊙ (ḡ − ⟨z, ḡ⟩) / τ`
//!   ([`add_relaxed_vjp`]);
//! * the noise of a choice already made is drawn after it ([`perturbed_given_choice`]): the
//!   largest of the perturbed logits `x = l + g` is `logsumexp(l) + G` with `G` standard
//!   Gumbel, and every other `x_i` is Gumbel about `l_i` truncated below that largest one,
//!   `x_i = −log(e^{−x_k} − log(v_i) e^{−l_i})` with `v_i` uniform. Drawing `k` and then `x`
//!   gives `x` the law of `l + g` (Maddison et al.; Tucker et al. 2017, REBAR), so a sampler
//!   need not keep the noise it chose with.

use snn4hrl_core::Rng;

/// A uniform draw in `(0, 1)`.
fn open_uniform(rng: &mut Rng) -> f64 {
    rng.uniform().max(f64::MIN_POSITIVE)
}

/// `log(e^a + e^b)` without overflow.
fn log_add_exp(a: f64, b: f64) -> f64 {
    let m = a.max(b);
    if m == f64::NEG_INFINITY { m } else { m + ((a - m).exp() + (b - m).exp()).ln() }
}

/// Perturbed logits `x = logits + g` drawn given that `argmax x` is `k` (see the module docs),
/// into `out`.
pub fn perturbed_given_choice(logits: &[f64], k: usize, rng: &mut Rng, out: &mut [f64]) {
    let lse = logits.iter().fold(f64::NEG_INFINITY, |acc, &l| log_add_exp(acc, l));
    let top = lse - (-open_uniform(rng).ln()).ln();
    for (i, (o, &l)) in out.iter_mut().zip(logits).enumerate() {
        *o = if i == k { top } else { -log_add_exp(-top, -l + (-open_uniform(rng).ln()).ln()) };
    }
}

/// The relaxed one-hot `softmax(perturbed / τ)` into `out`.
pub fn relaxed(perturbed: &[f64], temperature: f64, out: &mut [f64]) {
    let m = perturbed.iter().fold(f64::NEG_INFINITY, |a, &x| a.max(x));
    for (o, &x) in out.iter_mut().zip(perturbed) {
        *o = ((x - m) / temperature).exp();
    }
    let total: f64 = out.iter().sum();
    for o in out.iter_mut() {
        *o /= total;
    }
}

/// The cotangent of the perturbed logits (that is, of the logits) from `d_z`, that of
/// `z = relaxed(x, τ)`: `z ⊙ (d_z − ⟨z, d_z⟩) / τ`, added into `d_x`.
pub fn add_relaxed_vjp(z: &[f64], temperature: f64, d_z: &[f64], d_x: &mut [f64]) {
    let zd: f64 = z.iter().zip(d_z).map(|(a, b)| a * b).sum();
    for ((g, &zi), &di) in d_x.iter_mut().zip(z).zip(d_z) {
        *g += zi * (di - zd) / temperature;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

    #[test]
    fn noise_drawn_after_the_choice_has_the_law_of_the_gumbel_max_trick() {
        // k ~ softmax(l), then x | k: each x_i must be l_i + Gumbel (mean l_i + γ, variance
        // π²/6) and the largest logsumexp(l) + Gumbel, with argmax x = k every time.
        let logits = [0.5, -1.0, 2.0, 0.0];
        let lse = logits.iter().map(|l: &f64| l.exp()).sum::<f64>().ln();
        let p: Vec<f64> = logits.iter().map(|l| (l - lse).exp()).collect();
        let mut rng = Rng::new(11);
        let n = 200_000;
        let (mut sum, mut sq, mut top) = ([0.0; 4], [0.0; 4], 0.0);
        let mut x = [0.0; 4];
        for _ in 0..n {
            let k = rng.categorical(&p);
            perturbed_given_choice(&logits, k, &mut rng, &mut x);
            let argmax = (0..4).max_by(|&a, &b| x[a].total_cmp(&x[b])).unwrap();
            assert_eq!(argmax, k);
            top += x[k];
            for i in 0..4 {
                sum[i] += x[i];
                sq[i] += x[i] * x[i];
            }
        }
        // Standard errors: 1.28 / √n ≈ 0.003 for a mean, about 0.01 for a variance.
        let nf = n as f64;
        assert!((top / nf - (lse + EULER_GAMMA)).abs() < 0.015, "largest {}", top / nf);
        for i in 0..4 {
            let mean = sum[i] / nf;
            let var = sq[i] / nf - mean * mean;
            assert!((mean - (logits[i] + EULER_GAMMA)).abs() < 0.015, "x_{i} mean {mean}");
            assert!((var - std::f64::consts::PI.powi(2) / 6.0).abs() < 0.05, "x_{i} variance {var}");
        }
    }

    #[test]
    fn the_relaxation_tends_to_the_one_hot_and_its_vjp_matches_finite_differences() {
        let x = [0.3, 1.2, -0.4];
        let mut z = [0.0; 3];
        relaxed(&x, 0.01, &mut z);
        assert!((z[1] - 1.0).abs() < 1e-12 && z[0] < 1e-12 && z[2] < 1e-12, "{z:?}");
        let (tau, d_z) = (0.7, [0.4, -1.1, 2.0]);
        relaxed(&x, tau, &mut z);
        assert!((z.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let mut d_x = [1.0; 3];
        add_relaxed_vjp(&z, tau, &d_z, &mut d_x);
        let eps = 1e-6;
        for i in 0..3 {
            let (mut plus, mut minus) = (x, x);
            plus[i] += eps;
            minus[i] -= eps;
            let (mut zp, mut zm) = ([0.0; 3], [0.0; 3]);
            relaxed(&plus, tau, &mut zp);
            relaxed(&minus, tau, &mut zm);
            let fd: f64 = (0..3).map(|j| d_z[j] * (zp[j] - zm[j]) / (2.0 * eps)).sum();
            assert!((fd - (d_x[i] - 1.0)).abs() < 1e-9, "d_x[{i}] {} vs fd {fd}", d_x[i] - 1.0);
        }
    }
}
