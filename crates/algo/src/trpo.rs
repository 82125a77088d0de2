//! Trust Region Policy Optimization, one update (Schulman et al. 2015; rllab's
//! `ConjugateGradientOptimizer`, SPEC §5).
//!
//! 1. `g = ∇L(θ₀)`;
//! 2. `d ≈ F⁻¹ g` by conjugate gradient on `F + damping·I` (which also yields `F d`, so `dᵀFd`
//!    costs no extra product);
//! 3. full step `s = √(2δ / (dᵀFd + 1e-8)) · d`;
//! 4. backtracking over `θ₀ − βᵏ s`, `k = 0 … max_backtracks−1`: accept the first with
//!    `L < L(θ₀)` and `KL̄ ≤ δ` (and both finite); if none passes, keep `θ₀`.
//!
//! A non-finite loss, gradient or direction keeps `θ₀` without trying a step (reported as
//! [`TrpoStats::nonfinite`]).
//!
//! The update needs only [`TrustRegionObjective`]: one policy's [`Objective`], or two policies
//! trained together ([`crate::joint_objective::JointObjective`]).

use std::time::Instant;

use crate::cg::conjugate_gradient;
use crate::objective::Objective;
use crate::update_split::{UpdateSplit, lap};
use snn4hrl_nn::DiffPolicy;

/// What a TRPO update needs of its objective, all at the old parameters `θ₀` it was made at but
/// [`TrustRegionObjective::loss_and_kl`].
pub trait TrustRegionObjective {
    /// `L(θ₀)`.
    fn old_loss(&self) -> f64;
    /// `∇L(θ₀)`.
    fn gradient(&mut self) -> Vec<f64>;
    /// `out = (F + damping·I) v`, `F` the Hessian of `KL̄` at `θ₀`.
    fn fisher_vector_product(&mut self, v: &[f64], damping: f64, out: &mut [f64]);
    /// `(L(θ), KL̄(θ))` at any `θ`.
    fn loss_and_kl(&mut self, params: &[f64]) -> (f64, f64);
}

impl<P: DiffPolicy> TrustRegionObjective for Objective<'_, P> {
    fn old_loss(&self) -> f64 {
        Objective::old_loss(self)
    }
    fn gradient(&mut self) -> Vec<f64> {
        Objective::gradient(self)
    }
    fn fisher_vector_product(&mut self, v: &[f64], damping: f64, out: &mut [f64]) {
        Objective::fisher_vector_product(self, v, damping, out)
    }
    fn loss_and_kl(&mut self, params: &[f64]) -> (f64, f64) {
        Objective::loss_and_kl(self, params)
    }
}

/// TRPO settings (defaults from rllab, SPEC §5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrpoConfig {
    /// KL trust-region size δ (default 0.01).
    pub max_kl: f64,
    /// Conjugate-gradient iterations (default 10).
    pub cg_iters: usize,
    /// Damping added to the Fisher matrix (default 1e-5).
    pub cg_damping: f64,
    /// CG stops when `‖r‖²` falls below this (default 1e-10).
    pub cg_residual_tol: f64,
    /// Backtracking factor β (default 0.8).
    pub backtrack_ratio: f64,
    /// Number of backtracking steps tried (default 15).
    pub max_backtracks: usize,
}

impl Default for TrpoConfig {
    fn default() -> Self {
        TrpoConfig {
            max_kl: 0.01,
            cg_iters: 10,
            cg_damping: 1e-5,
            cg_residual_tol: 1e-10,
            backtrack_ratio: 0.8,
            max_backtracks: 15,
        }
    }
}

/// What one update did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrpoStats {
    /// `L(θ₀)`.
    pub loss_before: f64,
    /// `L` at the parameters kept.
    pub loss_after: f64,
    /// `KL̄` at the parameters kept.
    pub mean_kl: f64,
    /// A step was accepted (false: parameters restored).
    pub accepted: bool,
    /// Backtracking steps taken before acceptance (`max_backtracks` if none accepted).
    pub backtracks: usize,
    /// CG iterations run.
    pub cg_iterations: usize,
    /// The gradient or the search direction was not finite: no step was tried.
    pub nonfinite: bool,
}

impl TrpoStats {
    /// No update tried: the batch held a non-finite value, so the parameters were kept.
    pub fn not_tried() -> Self {
        TrpoStats {
            loss_before: f64::NAN,
            loss_after: f64::NAN,
            mean_kl: 0.0,
            accepted: false,
            backtracks: 0,
            cg_iterations: 0,
            nonfinite: true,
        }
    }
}

/// Performs one TRPO update of `params` (which must be the objective's `θ₀`); the seconds of
/// its gradient, direction and line search go into `split`.
pub fn trpo_step<O: TrustRegionObjective + ?Sized>(
    obj: &mut O,
    params: &mut [f64],
    cfg: &TrpoConfig,
    split: &mut UpdateSplit,
) -> TrpoStats {
    let mut clock = Instant::now();
    let old = params.to_vec();
    let loss_before = obj.old_loss();
    let g = obj.gradient();
    split.gradient += lap(&mut clock);
    let damping = cfg.cg_damping;
    let cg =
        conjugate_gradient(|v, out| obj.fisher_vector_product(v, damping, out), &g, cfg.cg_iters, cfg.cg_residual_tol);
    split.direction += lap(&mut clock);
    split.fisher_products += cg.iterations;
    let d = cg.x;
    let shs: f64 = d.iter().zip(&cg.ax).map(|(a, b)| a * b).sum();
    let step = (2.0 * cfg.max_kl / (shs + 1e-8)).sqrt();
    if !loss_before.is_finite() || !step.is_finite() || g.iter().chain(&d).any(|v| !v.is_finite()) {
        return TrpoStats {
            loss_before,
            loss_after: loss_before,
            mean_kl: 0.0,
            accepted: false,
            backtracks: 0,
            cg_iterations: cg.iterations,
            nonfinite: true,
        };
    }
    let mut candidate = vec![0.0; old.len()];
    let mut ratio = 1.0;
    for k in 0..cfg.max_backtracks {
        for i in 0..old.len() {
            candidate[i] = old[i] - ratio * step * d[i];
        }
        let (loss, kl) = obj.loss_and_kl(&candidate);
        split.line_search_evaluations += 1;
        if loss.is_finite() && kl.is_finite() && loss < loss_before && kl <= cfg.max_kl {
            split.line_search += lap(&mut clock);
            params.copy_from_slice(&candidate);
            return TrpoStats {
                loss_before,
                loss_after: loss,
                mean_kl: kl,
                accepted: true,
                backtracks: k,
                cg_iterations: cg.iterations,
                nonfinite: false,
            };
        }
        ratio *= cfg.backtrack_ratio;
    }
    split.line_search += lap(&mut clock);
    params.copy_from_slice(&old);
    TrpoStats {
        loss_before,
        loss_after: loss_before,
        mean_kl: 0.0,
        accepted: false,
        backtracks: cfg.max_backtracks,
        cg_iterations: cg.iterations,
        nonfinite: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn4hrl_core::Rng;
    use snn4hrl_nn::{GaussianPolicy, LatentIntegration, PolicySpec};

    #[test]
    fn a_step_lowers_the_loss_inside_the_trust_region() {
        let policy = GaussianPolicy::new(PolicySpec {
            obs_dim: 4,
            action_dim: 2,
            hidden: vec![8, 8],
            latent_dim: 0,
            integration: LatentIntegration::None,
        });
        let mut rng = Rng::new(8);
        let mut params = policy.init_params(&mut rng);
        let n = 500;
        let inputs: Vec<f64> = (0..n * 4).map(|_| rng.normal()).collect();
        let actions: Vec<f64> = (0..n * 2).map(|_| rng.normal()).collect();
        // Advantages that reward actions with a positive first coordinate: learnable.
        let mut adv: Vec<f64> = (0..n).map(|t| actions[t * 2]).collect();
        crate::gae::normalize(&mut adv);
        let old = params.clone();
        let cfg = TrpoConfig::default();
        let mut obj = Objective::new(&policy, &old, snn4hrl_nn::Input::Dense(&inputs), &actions, &adv, 2);
        let stats = trpo_step(&mut obj, &mut params, &cfg, &mut UpdateSplit::default());
        assert!(stats.accepted);
        assert!(stats.loss_after < stats.loss_before);
        assert!(stats.mean_kl <= cfg.max_kl && stats.mean_kl > 0.1 * cfg.max_kl, "{stats:?}");
        assert_ne!(params, old);
    }

    #[test]
    fn restores_when_no_step_is_acceptable() {
        // Zero advantages: no step can lower the loss (it stays exactly 0), so θ₀ is restored.
        let policy = GaussianPolicy::new(PolicySpec {
            obs_dim: 2,
            action_dim: 1,
            hidden: vec![4],
            latent_dim: 0,
            integration: LatentIntegration::None,
        });
        let mut rng = Rng::new(9);
        let mut params = policy.init_params(&mut rng);
        let inputs: Vec<f64> = (0..20).map(|_| rng.normal()).collect();
        let actions: Vec<f64> = (0..10).map(|_| rng.normal()).collect();
        let adv = vec![0.0; 10];
        let old = params.clone();
        let mut obj = Objective::new(&policy, &old, snn4hrl_nn::Input::Dense(&inputs), &actions, &adv, 1);
        let stats = trpo_step(&mut obj, &mut params, &TrpoConfig::default(), &mut UpdateSplit::default());
        assert!(!stats.accepted);
        assert_eq!(params, old);
        assert_eq!(stats.backtracks, 15);
    }
}
