//! Categorical MLP policy: the manager network of the hierarchy (paper §4.4, SPEC §3).
//!
//! `π(k | x) = softmax(y)_k` with logits `y = MLP(x)` (2×32 tanh in the paper), or with the
//! logits of a GRU over a window of observations ([`CategoricalPolicy::recurrent`]). Actions are
//! stored as one-hot rows of width K. With `p = softmax(y)`:
//! * `log π(a) = Σ_k a_k log p_k`; `∂/∂y log π(a) = a − p`
//! * `KL(p0 ‖ p1) = Σ_k p0_k (log p0_k − log p1_k)`; `∂KL/∂y1 = p1 − p0`
//! * KL Hessian in the logits at `p1 = p0`: `M = diag(p) − ppᵀ`

use snn4hrl_core::Rng;

use crate::{DiffPolicy, Gru, ManagerNetwork, ManagerScratch, Mlp, Network};

/// A softmax-over-K policy.
#[derive(Clone, Debug)]
pub struct CategoricalPolicy {
    net: ManagerNetwork,
}

/// `log softmax(y)` into `out`.
pub fn log_softmax(y: &[f64], out: &mut [f64]) {
    let m = y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let lse = m + y.iter().map(|v| (v - m).exp()).sum::<f64>().ln();
    for (o, v) in out.iter_mut().zip(y) {
        *o = v - lse;
    }
}

fn probabilities(y: &[f64]) -> Vec<f64> {
    let mut lp = vec![0.0; y.len()];
    log_softmax(y, &mut lp);
    lp.iter().map(|l| l.exp()).collect()
}

impl CategoricalPolicy {
    /// A policy over `k` choices from inputs of width `input_dim`.
    pub fn new(input_dim: usize, hidden: &[usize], k: usize) -> Self {
        assert!(k > 0, "a categorical policy needs at least one choice");
        CategoricalPolicy { net: ManagerNetwork::Mlp(Mlp::new(input_dim, hidden, k)) }
    }

    /// A policy over `k` choices from a GRU of `hidden` units that reads windows of `steps`
    /// observations of width `obs_dim` (inputs `steps · obs_dim` wide, oldest first).
    pub fn recurrent(obs_dim: usize, steps: usize, hidden: usize, k: usize) -> Self {
        assert!(k > 0, "a categorical policy needs at least one choice");
        CategoricalPolicy { net: ManagerNetwork::Gru(Gru::new(obs_dim, steps, hidden, k)) }
    }

    /// Number of choices K.
    pub fn choices(&self) -> usize {
        self.net.output_dim()
    }

    /// Input width (a GRU's: the whole window).
    pub fn input_dim(&self) -> usize {
        self.net.input_dim()
    }

    /// Fresh parameters (Glorot weights, zero biases).
    pub fn init_params(&self, rng: &mut Rng) -> Vec<f64> {
        let mut p = vec![0.0; self.net.param_count()];
        self.net.init(rng, &mut p);
        p
    }

    /// Sets choice `k`'s logit bias in `params` to `value` (a prior on that choice: e.g. a
    /// learned termination's "go on").
    pub fn set_output_bias(&self, params: &mut [f64], k: usize, value: f64) {
        self.net.output_bias_mut(params)[k] = value;
    }

    /// Samples a choice for one input; `logits` is a work buffer of length K.
    pub fn sample(
        &self,
        params: &[f64],
        input: &[f64],
        rng: &mut Rng,
        scratch: &mut ManagerScratch,
        logits: &mut [f64],
    ) -> usize {
        self.net.forward_one(params, input, scratch, logits);
        rng.categorical(&probabilities(logits))
    }
}

impl DiffPolicy for CategoricalPolicy {
    type Net = ManagerNetwork;
    fn net(&self) -> &ManagerNetwork {
        &self.net
    }
    fn action_width(&self) -> usize {
        self.choices()
    }
    fn extra_count(&self) -> usize {
        0
    }
    fn extra(&self, _params: &[f64]) -> Vec<f64> {
        Vec::new()
    }
    fn extra_active(&self, _params: &[f64]) -> Vec<bool> {
        Vec::new()
    }
    fn log_likelihood(&self, y: &[f64], _e: &[f64], a: &[f64]) -> f64 {
        let mut lp = vec![0.0; y.len()];
        log_softmax(y, &mut lp);
        lp.iter().zip(a).map(|(l, ak)| if *ak != 0.0 { ak * l } else { 0.0 }).sum()
    }
    fn kl(&self, y0: &[f64], _e0: &[f64], y1: &[f64], _e1: &[f64]) -> f64 {
        let (mut l0, mut l1) = (vec![0.0; y0.len()], vec![0.0; y1.len()]);
        log_softmax(y0, &mut l0);
        log_softmax(y1, &mut l1);
        l0.iter().zip(&l1).map(|(a, b)| a.exp() * (a - b)).sum()
    }
    fn mean_entropy(&self, ys: &[f64], rows: usize, _e: &[f64]) -> f64 {
        let k = self.choices();
        let mut lp = vec![0.0; k];
        let mut total = 0.0;
        for r in 0..rows {
            log_softmax(&ys[r * k..(r + 1) * k], &mut lp);
            total -= lp.iter().map(|l| l.exp() * l).sum::<f64>();
        }
        total / rows.max(1) as f64
    }
    fn surrogate_grad(&self, y: &[f64], _e: &[f64], a: &[f64], adv: f64, n: f64, d_y: &mut [f64], _g_e: &mut [f64]) {
        let p = probabilities(y);
        for k in 0..y.len() {
            d_y[k] = -adv * (a[k] - p[k]) / n;
        }
    }
    fn fisher_out(&self, y: &[f64], _e: &[f64], n: f64, u: &mut [f64]) {
        let p = probabilities(y);
        let pu: f64 = p.iter().zip(u.iter()).map(|(a, b)| a * b).sum();
        for k in 0..u.len() {
            u[k] = p[k] * (u[k] - pu) / n;
        }
    }
    fn fisher_extra(&self, _e: &[f64], _v: &[f64], _out: &mut [f64]) {}
    fn kl_grad(&self, y0: &[f64], _e0: &[f64], y1: &[f64], _e1: &[f64], n: f64, d_y: &mut [f64], _g_e: &mut [f64]) {
        let (p0, p1) = (probabilities(y0), probabilities(y1));
        for k in 0..y0.len() {
            d_y[k] = (p1[k] - p0[k]) / n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        // y = [0, ln 3]: p = [1/4, 3/4]; log π(second) = ln(3/4).
        let p = CategoricalPolicy::new(1, &[2], 2);
        let y = [0.0, 3f64.ln()];
        assert!((p.log_likelihood(&y, &[], &[0.0, 1.0]) - 0.75f64.ln()).abs() < 1e-15);
        // KL([1/4, 3/4] ‖ [1/2, 1/2]) = ¼ ln ½ + ¾ ln (3/2).
        let want = 0.25 * 0.5f64.ln() + 0.75 * 1.5f64.ln();
        assert!((p.kl(&y, &[], &[0.0, 0.0], &[]) - want).abs() < 1e-15);
        assert_eq!(p.kl(&y, &[], &y, &[]), 0.0);
        // Entropy of the uniform over 2 is ln 2.
        assert!((p.mean_entropy(&[0.0, 0.0, 5.0, 5.0], 2, &[]) - std::f64::consts::LN_2).abs() < 1e-15);
        // Large logits do not overflow.
        assert!(p.log_likelihood(&[1000.0, 0.0], &[], &[1.0, 0.0]).abs() < 1e-12);
    }

    #[test]
    fn samples_follow_the_softmax() {
        // Zero weights: logits = biases; set them to [0, ln 3] → P(1) = 3/4.
        let p = CategoricalPolicy::new(2, &[3], 2);
        let mut params = vec![0.0; p.net().param_count()];
        let n = params.len();
        params[n - 1] = 3f64.ln();
        let mut rng = Rng::new(2);
        let (mut s, mut logits) = (ManagerScratch::default(), [0.0; 2]);
        let ones = (0..20_000).filter(|_| p.sample(&params, &[0.3, -0.2], &mut rng, &mut s, &mut logits) == 1).count();
        // 15,000 expected, sd ≈ 61.
        assert!((ones as i64 - 15_000).abs() < 300, "{ones}");
    }
}
