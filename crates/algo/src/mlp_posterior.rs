//! The posterior `p̂(z | c)` of the MI bonus estimated by an MLP classifier fitted by maximum
//! likelihood, the option paper §4.3 names for a `c` of more dimensions than a grid can cover
//! ("the posterior can also be estimated by fitting a MLP regressor by Maximum Likelihood").
//!
//! `q(z | c) = softmax(MLP(ĉ))_z`, with `ĉ` each feature of `c` standardised by the batch's mean
//! and standard deviation, and the house MLP (tanh hidden layers, 2×32 like every network of the
//! paper). Each iteration fits it to the batch's `(c_t, z_t)` pairs by minimising the mean
//! negative log-likelihood `−(1/n) Σ_t log q(z_t | c_t)` with a fixed number of L-BFGS steps,
//! starting from the last iteration's fit (the released code's regressors also keep their
//! parameters between fits). The bonus is then `α_H · log q(z_n | c_t)`, as the grid's.
//!
//! Its estimate of the mutual information is the variational lower bound
//! `I(Z; C) ≥ H(Z) + E[log q(z | c)]` (Barber and Agakov), with `H(Z)` from the batch's latent
//! frequencies: it equals `I(Z; C)` where `q` is the exact posterior.

use snn4hrl_core::{Batch, Rng};
use snn4hrl_nn::{Input, Mlp, MlpCache, MlpScratch, log_softmax};

use std::borrow::Cow;

use crate::lbfgs::{self, LbfgsOutcome};
use crate::mi_bonus::entropy_of_counts;

/// What the classifier reads of each step: the `c` of `p̂(z | c)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PosteriorInput {
    /// The CoM (x, y), the grid's `c` (default).
    #[default]
    Com,
    /// The CoM and the heading θ, as (x, y, cos θ, sin θ).
    ComHeading,
}

impl PosteriorInput {
    /// Features per step.
    pub fn width(self) -> usize {
        match self {
            PosteriorInput::Com => 2,
            PosteriorInput::ComHeading => 4,
        }
    }

    /// The features of every step of `batch`, row-major.
    pub fn features(self, batch: &Batch) -> Vec<f64> {
        match self {
            PosteriorInput::Com => batch.com.iter().flatten().copied().collect(),
            PosteriorInput::ComHeading => batch
                .com
                .iter()
                .zip(&batch.heading)
                .flat_map(|(&[x, y], h)| {
                    let (sin, cos) = h.sin_cos();
                    [x, y, cos, sin]
                })
                .collect(),
        }
    }
}

/// How the classifier is shaped and fitted.
#[derive(Clone, Debug, PartialEq)]
pub struct MlpPosteriorConfig {
    /// What it reads of each step.
    pub input: PosteriorInput,
    /// Hidden widths (the paper's networks: 2×32).
    pub hidden: Vec<usize>,
    /// L-BFGS steps per iteration.
    pub fit_steps: usize,
    /// Pairs L-BFGS remembers.
    pub memory: usize,
    /// Largest number of pairs a fit uses: a larger batch is fitted on every ⌈n / this⌉-th step
    /// (the bonus is still evaluated at every step).
    pub max_fit_rows: usize,
}

impl Default for MlpPosteriorConfig {
    fn default() -> Self {
        MlpPosteriorConfig {
            input: PosteriorInput::Com,
            hidden: vec![32, 32],
            fit_steps: 20,
            memory: 10,
            max_fit_rows: 10_000,
        }
    }
}

/// A classifier `q(z | c)` over `latent_dim` latents from features of width `input_dim`.
#[derive(Clone, Debug)]
pub struct MlpPosterior {
    mlp: Mlp,
    config: MlpPosteriorConfig,
}

/// One iteration's fit and what it gives.
#[derive(Clone, Debug, PartialEq)]
pub struct PosteriorFit {
    /// `log q(z_t | c_t)` at every step of the batch.
    pub log_posterior: Vec<f64>,
    /// `H(Z) + mean log q(z | c)` over the batch, nats.
    pub mutual_information: f64,
    /// The L-BFGS run.
    pub fit: LbfgsOutcome,
}

impl MlpPosterior {
    /// The classifier for `latent_dim` latents over features of width `input_dim`.
    pub fn new(input_dim: usize, latent_dim: usize, config: MlpPosteriorConfig) -> Self {
        assert!(input_dim > 0 && latent_dim > 0 && config.max_fit_rows > 0);
        MlpPosterior { mlp: Mlp::new(input_dim, &config.hidden, latent_dim), config }
    }

    /// What it reads of each step.
    pub fn input(&self) -> PosteriorInput {
        self.config.input
    }

    /// Number of parameters.
    pub fn param_count(&self) -> usize {
        self.mlp.param_count()
    }

    /// Glorot-initialised parameters.
    pub fn init_params(&self, rng: &mut Rng) -> Vec<f64> {
        let mut p = vec![0.0; self.mlp.param_count()];
        self.mlp.init(rng, &mut p);
        p
    }

    /// Fits `params` to the pairs (`features` row-major `n × input_dim`, `latents` of length n)
    /// and returns `log q(z_t | c_t)` at every row with the bound on `I(Z; C)`.
    pub fn fit(&self, params: &mut [f64], features: &[f64], latents: &[usize]) -> PosteriorFit {
        let d = self.mlp.input_dim();
        let n = latents.len();
        assert_eq!(features.len(), n * d, "posterior features");
        assert!(n > 0, "a posterior needs at least one pair");
        let x = standardised(features, d);
        let stride = n.div_ceil(self.config.max_fit_rows);
        let (fit_x, fit_z): (Cow<[f64]>, Cow<[usize]>) = if stride == 1 {
            (Cow::Borrowed(&x), Cow::Borrowed(latents))
        } else {
            let rows: Vec<usize> = (0..n).step_by(stride).collect();
            (
                rows.iter().flat_map(|&t| x[t * d..(t + 1) * d].iter().copied()).collect(),
                rows.iter().map(|&t| latents[t]).collect(),
            )
        };
        let mut work = Work::default();
        let fit = lbfgs::minimize(
            |p, g| self.negative_log_likelihood(p, &fit_x, &fit_z, g, &mut work),
            params,
            self.config.fit_steps,
            self.config.memory,
        );
        let log_posterior = self.log_posterior(params, &x, latents, &mut work);
        let mutual_information = entropy(latents, self.mlp.output_dim()) + mean(&log_posterior);
        PosteriorFit { log_posterior, mutual_information, fit }
    }

    /// `log q(z_t | x_t)` for standardised rows `x`.
    fn log_posterior(&self, params: &[f64], x: &[f64], z: &[usize], work: &mut Work) -> Vec<f64> {
        let k = self.mlp.output_dim();
        self.mlp.forward(params, Input::Dense(x), z.len(), &mut work.cache);
        let mut lp = vec![0.0; k];
        work.cache
            .output()
            .chunks_exact(k)
            .zip(z)
            .map(|(y, &zt)| {
                log_softmax(y, &mut lp);
                lp[zt]
            })
            .collect()
    }

    /// `−mean log q(z_t | x_t)` and its gradient in `grad`.
    fn negative_log_likelihood(
        &self,
        params: &[f64],
        x: &[f64],
        z: &[usize],
        grad: &mut [f64],
        work: &mut Work,
    ) -> f64 {
        let k = self.mlp.output_dim();
        let n = z.len();
        self.mlp.forward(params, Input::Dense(x), n, &mut work.cache);
        work.d_out.resize(n * k, 0.0);
        let mut lp = vec![0.0; k];
        let mut total = 0.0;
        for ((y, d), &zt) in work.cache.output().chunks_exact(k).zip(work.d_out.chunks_exact_mut(k)).zip(z) {
            log_softmax(y, &mut lp);
            total -= lp[zt];
            // ∂/∂y of −log softmax(y)_z is softmax(y) − onehot(z).
            for j in 0..k {
                d[j] = (lp[j].exp() - if j == zt { 1.0 } else { 0.0 }) / n as f64;
            }
        }
        grad.fill(0.0);
        self.mlp.vjp(params, Input::Dense(x), &work.cache, &work.d_out, grad, &mut work.scratch);
        total / n as f64
    }
}

/// L-BFGS steps of [`fitted_information`]'s fit from scratch.
pub const FRESH_FIT_STEPS: usize = 100;

/// The bound on `I(Z; C)` of a default-shaped classifier fitted afresh to the pairs (`features`
/// row-major with rows of width `input_dim`, `latents` below `latent_dim`) with
/// [`FRESH_FIT_STEPS`] steps, from parameters of a fixed stream: the MLP's estimate that a
/// visitation table reports beside the grid's, the same for every policy.
pub fn fitted_information(input_dim: usize, latent_dim: usize, features: &[f64], latents: &[usize]) -> f64 {
    let config = MlpPosteriorConfig { fit_steps: FRESH_FIT_STEPS, ..MlpPosteriorConfig::default() };
    let posterior = MlpPosterior::new(input_dim, latent_dim, config);
    let mut params = posterior.init_params(&mut Rng::stream(&[u64::MAX - 1]));
    posterior.fit(&mut params, features, latents).mutual_information
}

#[derive(Default)]
struct Work {
    cache: MlpCache,
    scratch: MlpScratch,
    d_out: Vec<f64>,
}

/// Each column of `features` (`n × d`) centred on its mean and divided by its standard deviation
/// (left unscaled where that is 0).
fn standardised(features: &[f64], d: usize) -> Vec<f64> {
    let n = features.len() / d;
    let mut x = features.to_vec();
    for j in 0..d {
        let m = (0..n).map(|t| features[t * d + j]).sum::<f64>() / n as f64;
        let var = (0..n).map(|t| (features[t * d + j] - m).powi(2)).sum::<f64>() / n as f64;
        let s = if var > 0.0 { var.sqrt() } else { 1.0 };
        for t in 0..n {
            x[t * d + j] = (features[t * d + j] - m) / s;
        }
    }
    x
}

/// Entropy of the latents' frequencies, nats.
fn entropy(latents: &[usize], k: usize) -> f64 {
    let mut counts = vec![0.0; k];
    for &z in latents {
        counts[z] += 1.0;
    }
    entropy_of_counts(&counts, latents.len() as f64)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mi_bonus::VisitationGrid;

    /// Four clusters of five points each, one cluster per grid cell of side 1. Every point of a
    /// cluster holds the latents in the counts given for it, so the posterior at each point is
    /// exactly the cell's: there is no noise within a cell for a classifier to fit.
    fn clustered(counts: &[[usize; 3]]) -> (Vec<[f64; 2]>, Vec<usize>) {
        let centres = [[0.5, 0.5], [3.5, 0.5], [0.5, 3.5], [3.5, 3.5]];
        let offsets = [[0.0, 0.0], [0.2, 0.0], [-0.2, 0.0], [0.0, 0.2], [0.0, -0.2]];
        let (mut com, mut z) = (Vec::new(), Vec::new());
        for (centre, per_latent) in centres.iter().zip(counts) {
            for offset in offsets {
                for (latent, &count) in per_latent.iter().enumerate() {
                    for _ in 0..count {
                        com.push([centre[0] + offset[0], centre[1] + offset[1]]);
                        z.push(latent);
                    }
                }
            }
        }
        (com, z)
    }

    fn fitted(com: &[[f64; 2]], z: &[usize], steps: usize) -> (PosteriorFit, Vec<f64>) {
        let config = MlpPosteriorConfig { fit_steps: steps, ..MlpPosteriorConfig::default() };
        let post = MlpPosterior::new(2, 3, config);
        let mut params = post.init_params(&mut Rng::new(3));
        let features: Vec<f64> = com.iter().flatten().copied().collect();
        (post.fit(&mut params, &features, z), params)
    }

    #[test]
    fn where_the_grid_posterior_is_exact_the_fit_agrees_with_it() {
        // Within each cluster the latents are mixed in fixed proportions that do not depend on
        // the point, so the grid's p̂(z | cell) is the exact posterior, and the maximum-likelihood
        // classifier must find it: q(z | c) ≈ m_c(z) / m_c for every point.
        let (com, z) = clustered(&[[6, 3, 1], [1, 8, 1], [0, 0, 10], [5, 0, 5]]);
        let (fit, _) = fitted(&com, &z, 300);
        let grid = VisitationGrid::new(&com, &z, 3, 1.0);
        for (t, (c, &zt)) in com.iter().zip(&z).enumerate() {
            let want = grid.log_posterior(*c, zt).exp();
            let got = fit.log_posterior[t].exp();
            assert!((got - want).abs() < 0.02, "step {t} at {c:?}, latent {zt}: q {got}, grid {want}");
        }
        // And so do their estimates of I(Z; C).
        let (mlp, exact) = (fit.mutual_information, grid.mutual_information());
        assert!((mlp - exact).abs() < 0.01, "MLP bound {mlp}, grid {exact}");
        assert!(fit.fit.value < fit.fit.initial, "{:?}", fit.fit);
    }

    #[test]
    fn the_heading_tells_apart_latents_that_share_their_com() {
        // Three latents at each of the same 100 CoMs, each facing its own way (0, 2π/3, 4π/3,
        // ± 0.1): the CoM alone says nothing of the latent, the CoM and the heading say all of it.
        let mut rng = Rng::new(6);
        let mut batch = Batch::default();
        let mut at = [0.0; 2];
        for t in 0..300 {
            let z = t % 3;
            if z == 0 {
                at = [rng.normal(), rng.normal()];
            }
            batch.com.push(at);
            batch.heading.push(2.0 * std::f64::consts::PI * z as f64 / 3.0 + 0.2 * (rng.uniform() - 0.5));
            batch.latents.push(z);
        }
        let information = |input: PosteriorInput| {
            let config = MlpPosteriorConfig { input, fit_steps: 200, ..MlpPosteriorConfig::default() };
            let post = MlpPosterior::new(input.width(), 3, config);
            let mut params = post.init_params(&mut Rng::new(3));
            post.fit(&mut params, &input.features(&batch), &batch.latents).mutual_information
        };
        let (com, with_heading) = (information(PosteriorInput::Com), information(PosteriorInput::ComHeading));
        assert!(with_heading > 3f64.ln() - 0.02, "{with_heading}");
        assert!((-0.01..=1e-12).contains(&com), "the CoM alone: {com}");
        // The features: (x, y, cos θ, sin θ) per step.
        let f = PosteriorInput::ComHeading.features(&batch);
        assert_eq!(f.len(), 4 * 300);
        assert_eq!((f[0], f[1]), (batch.com[0][0], batch.com[0][1]));
        assert!((f[2] - batch.heading[0].cos()).abs() < 1e-15 && (f[3] - batch.heading[0].sin()).abs() < 1e-15);
    }

    #[test]
    fn separated_latents_give_the_most_information_and_shared_ones_none() {
        let (com, z) = clustered(&[[10, 0, 0], [0, 10, 0], [0, 0, 10], [0, 0, 0]]);
        let (fit, _) = fitted(&com, &z, 200);
        assert!((fit.mutual_information - 3f64.ln()).abs() < 0.01, "{}", fit.mutual_information);
        // Every point holds the three latents equally: the best q is uniform, the bound 0, and
        // no q exceeds it.
        let (com, z) = clustered(&[[4, 4, 4], [2, 2, 2], [0, 0, 0], [0, 0, 0]]);
        let (fit, _) = fitted(&com, &z, 200);
        let mi = fit.mutual_information;
        assert!((-0.01..=1e-12).contains(&mi), "{mi}");
    }

    #[test]
    fn the_gradient_matches_finite_differences() {
        let (com, z) = clustered(&[[5, 3, 2], [1, 8, 1], [0, 2, 7], [4, 0, 4]]);
        let post = MlpPosterior::new(2, 3, MlpPosteriorConfig { hidden: vec![4, 3], ..MlpPosteriorConfig::default() });
        let params = post.init_params(&mut Rng::new(11));
        let x = standardised(&com.iter().flatten().copied().collect::<Vec<_>>(), 2);
        let mut work = Work::default();
        let mut grad = vec![0.0; params.len()];
        post.negative_log_likelihood(&params, &x, &z, &mut grad, &mut work);
        let mut scratch = vec![0.0; params.len()];
        for i in 0..params.len() {
            let h = 1e-6;
            let (mut up, mut down) = (params.clone(), params.clone());
            up[i] += h;
            down[i] -= h;
            let fd = (post.negative_log_likelihood(&up, &x, &z, &mut scratch, &mut work)
                - post.negative_log_likelihood(&down, &x, &z, &mut scratch, &mut work))
                / (2.0 * h);
            assert!((fd - grad[i]).abs() < 1e-8 * (1.0 + fd.abs()), "parameter {i}: {fd} vs {}", grad[i]);
        }
    }

    #[test]
    fn a_fit_is_repeatable_and_a_subsampled_one_evaluates_every_step() {
        let (com, z) = clustered(&[[6, 3, 1], [1, 8, 1], [0, 0, 10], [5, 0, 5]]);
        let (a, pa) = fitted(&com, &z, 15);
        let (b, pb) = fitted(&com, &z, 15);
        assert_eq!(
            pa.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            pb.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(a, b);
        let post = MlpPosterior::new(2, 3, MlpPosteriorConfig { max_fit_rows: 40, ..MlpPosteriorConfig::default() });
        let mut params = post.init_params(&mut Rng::new(3));
        let fit = post.fit(&mut params, &com.iter().flatten().copied().collect::<Vec<_>>(), &z);
        assert_eq!(fit.log_posterior.len(), z.len());
        assert!(fit.log_posterior.iter().all(|l| l.is_finite() && *l <= 0.0));
    }
}
