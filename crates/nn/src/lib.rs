//! Neural networks of snn4hrl, in `f64`, written by hand on `matrixmultiply` (and kernels that
//! give bitwise its numbers on the narrow shapes of these networks).
//!
//! * [`Mlp`]: tanh hidden layers, linear output, Glorot-uniform weights, zero biases
//!   (SPEC §3). Batched [`Mlp::forward`], vector-Jacobian product [`Mlp::vjp`] (backprop into
//!   the parameters) and Jacobian-vector product [`Mlp::jvp`] (forward-mode in a parameter
//!   direction), plus an allocation-free batch-1 [`Mlp::forward_one`] for sampling, and
//!   [`Mlp::forward_rows`], the same for the rows of several environments at once.
//! * [`gaussian`]: diagonal-Gaussian log-likelihood, KL and entropy.
//! * [`gumbel`]: the Gumbel-softmax relaxation of a categorical choice (the straight-through
//!   manager's), with noise drawn given the choice.
//! * [`Gru`]: a gated recurrent unit over a window of observations, then a linear output, with
//!   the same products (back-propagation through the window; forward mode).
//! * [`Network`]: what TRPO needs from either; [`ManagerNetwork`]: a manager's, one or the other.
//! * [`CategoricalPolicy`]: softmax over K choices, the manager of the hierarchy.
//! * [`DiffPolicy`]: what TRPO needs from either (log-likelihood, KL and their derivatives).
//! * [`GaussianPolicy`]: mean from an MLP, a state-independent `log_std`; optionally a
//!   Stochastic Neural Network: a one-hot latent integrated by concatenation `[o, z]` or
//!   bilinearly `[o, z, vec(o ⊗ z)]` (paper §4.1).
//!
//! Parameters live in one flat `Vec<f64>` owned by the caller, so TRPO can treat them as a
//! vector. The shape contract of every batched routine is row-major `n × width`.

mod activation;
mod categorical;
mod diff_policy;
mod fma_gemm;
mod forward_rows;
pub mod gaussian;
mod gru;
pub mod gumbel;
mod input;
mod manager_network;
mod matmul;
mod mlp;
mod network;
mod policy;
mod sparse32;

pub use activation::tanh;
pub use categorical::{CategoricalPolicy, log_softmax};
pub use diff_policy::DiffPolicy;
pub use gru::{Gru, GruCache, GruScratch};
pub use input::{Input, SparseRows};
pub use manager_network::{ManagerCache, ManagerNetwork, ManagerScratch};
pub use mlp::{Mlp, MlpCache, MlpScratch};
pub use network::Network;
pub use policy::{GaussianPolicy, LatentIntegration, MIN_LOG_STD, PolicySpec};
