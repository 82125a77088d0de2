//! What TRPO needs from a network, whatever its architecture: a batched forward pass that keeps
//! its activations, the vector-Jacobian and Jacobian-vector products in the parameters over
//! rows of that pass, and a forward pass of one row for sampling.
//!
//! [`Mlp`] is the network of every policy; [`crate::ManagerNetwork`] is a manager's, an MLP (the
//! paper's) or a windowed [`Gru`].

use snn4hrl_core::Rng;

use crate::gru::{Gru, GruCache, GruScratch};
use crate::input::Input;
use crate::mlp::{Mlp, MlpCache, MlpScratch};

/// A network whose flat parameters the caller owns (see the crate docs).
pub trait Network: Clone + std::fmt::Debug + Send + Sync {
    /// Activations of a forward pass, kept for the products.
    type Cache: Default + Send;
    /// Work buffers of the products.
    type Scratch: Default + Send;
    /// Input width.
    fn input_dim(&self) -> usize;
    /// Output width.
    fn output_dim(&self) -> usize;
    /// Number of parameters.
    fn param_count(&self) -> usize;
    /// Fresh parameters into `params`.
    fn init(&self, rng: &mut Rng, params: &mut [f64]);
    /// The output layer's bias, within flat `params`.
    fn output_bias_mut<'p>(&self, params: &'p mut [f64]) -> &'p mut [f64];
    /// Batched forward pass over `n` rows of `input`.
    fn forward(&self, params: &[f64], input: Input<'_>, n: usize, cache: &mut Self::Cache);
    /// The output of the last forward pass (`n × output`).
    fn output(cache: &Self::Cache) -> &[f64];
    /// Rows of the last forward pass.
    fn rows(cache: &Self::Cache) -> usize;
    /// Accumulates `(∂out/∂θ)ᵀ d_out` over rows `rows` of the pass in `cache` into `grad`;
    /// `input` holds those rows.
    #[allow(clippy::too_many_arguments)]
    fn vjp_rows(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &Self::Cache,
        rows: std::ops::Range<usize>,
        d_out: &[f64],
        grad: &mut [f64],
        scratch: &mut Self::Scratch,
    );
    /// [`Self::vjp_rows`] over every row of the pass.
    fn vjp(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &Self::Cache,
        d_out: &[f64],
        grad: &mut [f64],
        scratch: &mut Self::Scratch,
    ) {
        self.vjp_rows(params, input, cache, 0..Self::rows(cache), d_out, grad, scratch);
    }
    /// Writes `(∂out/∂θ) v` for rows `rows` of the pass in `cache` into `d_out`; `input` holds
    /// those rows.
    #[allow(clippy::too_many_arguments)]
    fn jvp_rows(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &Self::Cache,
        rows: std::ops::Range<usize>,
        v: &[f64],
        d_out: &mut [f64],
        scratch: &mut Self::Scratch,
    );
    /// Forward pass of one row.
    fn forward_one(&self, params: &[f64], x: &[f64], scratch: &mut Self::Scratch, out: &mut [f64]);
}

impl Network for Mlp {
    type Cache = MlpCache;
    type Scratch = MlpScratch;
    fn input_dim(&self) -> usize {
        Mlp::input_dim(self)
    }
    fn output_dim(&self) -> usize {
        Mlp::output_dim(self)
    }
    fn param_count(&self) -> usize {
        Mlp::param_count(self)
    }
    fn init(&self, rng: &mut Rng, params: &mut [f64]) {
        Mlp::init(self, rng, params)
    }
    fn output_bias_mut<'p>(&self, params: &'p mut [f64]) -> &'p mut [f64] {
        Mlp::output_bias_mut(self, params)
    }
    fn forward(&self, params: &[f64], input: Input<'_>, n: usize, cache: &mut MlpCache) {
        Mlp::forward(self, params, input, n, cache)
    }
    fn output(cache: &MlpCache) -> &[f64] {
        cache.output()
    }
    fn rows(cache: &MlpCache) -> usize {
        cache.rows()
    }
    fn vjp_rows(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &MlpCache,
        rows: std::ops::Range<usize>,
        d_out: &[f64],
        grad: &mut [f64],
        scratch: &mut MlpScratch,
    ) {
        Mlp::vjp_rows(self, params, input, cache, rows, d_out, grad, scratch)
    }
    fn jvp_rows(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &MlpCache,
        rows: std::ops::Range<usize>,
        v: &[f64],
        d_out: &mut [f64],
        scratch: &mut MlpScratch,
    ) {
        Mlp::jvp_rows(self, params, input, cache, rows, v, d_out, scratch)
    }
    fn forward_one(&self, params: &[f64], x: &[f64], scratch: &mut MlpScratch, out: &mut [f64]) {
        Mlp::forward_one(self, params, x, scratch, out)
    }
}

impl Network for Gru {
    type Cache = GruCache;
    type Scratch = GruScratch;
    fn input_dim(&self) -> usize {
        Gru::input_dim(self)
    }
    fn output_dim(&self) -> usize {
        Gru::output_dim(self)
    }
    fn param_count(&self) -> usize {
        Gru::param_count(self)
    }
    fn init(&self, rng: &mut Rng, params: &mut [f64]) {
        Gru::init(self, rng, params)
    }
    fn output_bias_mut<'p>(&self, params: &'p mut [f64]) -> &'p mut [f64] {
        Gru::output_bias_mut(self, params)
    }
    fn forward(&self, params: &[f64], input: Input<'_>, n: usize, cache: &mut GruCache) {
        Gru::forward(self, params, input, n, cache)
    }
    fn output(cache: &GruCache) -> &[f64] {
        cache.output()
    }
    fn rows(cache: &GruCache) -> usize {
        cache.rows()
    }
    fn vjp_rows(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &GruCache,
        rows: std::ops::Range<usize>,
        d_out: &[f64],
        grad: &mut [f64],
        scratch: &mut GruScratch,
    ) {
        Gru::vjp_rows(self, params, input, cache, rows, d_out, grad, scratch)
    }
    fn jvp_rows(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &GruCache,
        rows: std::ops::Range<usize>,
        v: &[f64],
        d_out: &mut [f64],
        scratch: &mut GruScratch,
    ) {
        Gru::jvp_rows(self, params, input, cache, rows, v, d_out, scratch)
    }
    fn forward_one(&self, params: &[f64], x: &[f64], scratch: &mut GruScratch, out: &mut [f64]) {
        Gru::forward_one(self, params, x, scratch, out)
    }
}
