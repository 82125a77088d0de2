//! What TRPO needs from a policy: its network, its distribution and the derivatives of
//! log-likelihood and KL with respect to the network output.
//!
//! A policy is a network (an MLP; a manager's may be a GRU) whose output row `y` (Gaussian: the mean; categorical: the logits)
//! together with state-independent parameters `e` ("extra": the Gaussian `log_std`; nothing for a
//! categorical) gives the distribution `π(· | y, e)`. Flat parameters are `[MLP…, raw extra…]`.
//! The KL Hessian at `θ₀` is block diagonal in `(y, e)` for both families here:
//! `F = (1/N) Σ_n J_nᵀ M(y_n) J_n ⊕ F_e`, which is what [`DiffPolicy::fisher_out`] and
//! [`DiffPolicy::fisher_extra`] provide.

use crate::Network;

/// A differentiable stochastic policy (see the module docs).
pub trait DiffPolicy: Sync {
    /// The kind of network.
    type Net: Network;
    /// The network.
    fn net(&self) -> &Self::Net;
    /// Width of a stored action row (Gaussian: the action; categorical: a one-hot of K).
    fn action_width(&self) -> usize;
    /// Number of extra parameters after the MLP's.
    fn extra_count(&self) -> usize;
    /// Total parameters.
    fn param_count(&self) -> usize {
        self.net().param_count() + self.extra_count()
    }
    /// The extra parameters in use (e.g. floored) for flat `params`.
    fn extra(&self, params: &[f64]) -> Vec<f64>;
    /// Which extra parameters move (false where held at a floor: gradient and curvature 0).
    fn extra_active(&self, params: &[f64]) -> Vec<bool>;
    /// `log π(a | y, e)`.
    fn log_likelihood(&self, y: &[f64], e: &[f64], a: &[f64]) -> f64;
    /// `KL(π(·|y0, e0) ‖ π(·|y1, e1))`.
    fn kl(&self, y0: &[f64], e0: &[f64], y1: &[f64], e1: &[f64]) -> f64;
    /// Mean entropy over `rows` output rows `ys`.
    fn mean_entropy(&self, ys: &[f64], rows: usize, e: &[f64]) -> f64;
    /// Row `n`'s share of `∇L(θ₀)`, `L = −(1/N) Σ ratio·Â` at ratio 1: writes `∂L/∂y` into `d_y`
    /// and adds `∂L/∂e` into `g_e`.
    fn surrogate_grad(&self, y: &[f64], e: &[f64], a: &[f64], adv: f64, n: f64, d_y: &mut [f64], g_e: &mut [f64]);
    /// In place `u ← M(y, e) u / N` for one row (`u = J v`).
    fn fisher_out(&self, y: &[f64], e: &[f64], n: f64, u: &mut [f64]);
    /// [`Self::fisher_out`] for every row of `ys` and `us` (rows of the network's output
    /// width), bitwise the calls row by row; a policy whose `M` does not depend on the row
    /// computes it once.
    fn fisher_out_rows(&self, ys: &[f64], e: &[f64], n: f64, us: &mut [f64]) {
        let width = self.net().output_dim();
        for (y, u) in ys.chunks_exact(width).zip(us.chunks_exact_mut(width)) {
            self.fisher_out(y, e, n, u);
        }
    }
    /// `out = F_e v` for the extra block.
    fn fisher_extra(&self, e: &[f64], v: &[f64], out: &mut [f64]);
    /// Row `n`'s share of `∇ KL̄`: writes `∂/∂y1` into `d_y`, adds `∂/∂e1` into `g_e`.
    fn kl_grad(&self, y0: &[f64], e0: &[f64], y1: &[f64], e1: &[f64], n: f64, d_y: &mut [f64], g_e: &mut [f64]);
}
