//! A manager's network, chosen per run: the paper's MLP over the observation at the decision,
//! or a [`Gru`] over the window of observations before it (`manager_network = gru`).

use snn4hrl_core::Rng;

use crate::gru::{Gru, GruCache, GruScratch};
use crate::input::Input;
use crate::mlp::{Mlp, MlpCache, MlpScratch};
use crate::network::Network;

/// A manager's network: the paper's MLP over the observation at the decision, or a GRU over the
/// window of observations before it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ManagerNetwork {
    /// Tanh MLP.
    Mlp(Mlp),
    /// Windowed GRU with a linear output.
    Gru(Gru),
}

/// [`ManagerNetwork`]'s activations.
#[derive(Clone, Debug)]
pub enum ManagerCache {
    /// The MLP's.
    Mlp(MlpCache),
    /// The GRU's.
    Gru(GruCache),
}

impl Default for ManagerCache {
    fn default() -> Self {
        ManagerCache::Mlp(MlpCache::default())
    }
}

/// [`ManagerNetwork`]'s work buffers.
#[derive(Clone, Debug, Default)]
pub struct ManagerScratch {
    mlp: MlpScratch,
    gru: GruScratch,
}

impl ManagerCache {
    fn mlp(&mut self) -> &mut MlpCache {
        if !matches!(self, ManagerCache::Mlp(_)) {
            *self = ManagerCache::Mlp(MlpCache::default());
        }
        match self {
            ManagerCache::Mlp(c) => c,
            ManagerCache::Gru(_) => unreachable!("set just above"),
        }
    }
    fn gru(&mut self) -> &mut GruCache {
        if !matches!(self, ManagerCache::Gru(_)) {
            *self = ManagerCache::Gru(GruCache::default());
        }
        match self {
            ManagerCache::Gru(c) => c,
            ManagerCache::Mlp(_) => unreachable!("set just above"),
        }
    }
}

fn mlp_cache(cache: &ManagerCache) -> &MlpCache {
    match cache {
        ManagerCache::Mlp(c) => c,
        ManagerCache::Gru(_) => panic!("an MLP's product over a GRU's forward pass"),
    }
}

fn gru_cache(cache: &ManagerCache) -> &GruCache {
    match cache {
        ManagerCache::Gru(c) => c,
        ManagerCache::Mlp(_) => panic!("a GRU's product over an MLP's forward pass"),
    }
}

impl Network for ManagerNetwork {
    type Cache = ManagerCache;
    type Scratch = ManagerScratch;
    fn input_dim(&self) -> usize {
        match self {
            ManagerNetwork::Mlp(m) => m.input_dim(),
            ManagerNetwork::Gru(g) => g.input_dim(),
        }
    }
    fn output_dim(&self) -> usize {
        match self {
            ManagerNetwork::Mlp(m) => m.output_dim(),
            ManagerNetwork::Gru(g) => g.output_dim(),
        }
    }
    fn param_count(&self) -> usize {
        match self {
            ManagerNetwork::Mlp(m) => m.param_count(),
            ManagerNetwork::Gru(g) => g.param_count(),
        }
    }
    fn init(&self, rng: &mut Rng, params: &mut [f64]) {
        match self {
            ManagerNetwork::Mlp(m) => m.init(rng, params),
            ManagerNetwork::Gru(g) => g.init(rng, params),
        }
    }
    fn output_bias_mut<'p>(&self, params: &'p mut [f64]) -> &'p mut [f64] {
        match self {
            ManagerNetwork::Mlp(m) => m.output_bias_mut(params),
            ManagerNetwork::Gru(g) => g.output_bias_mut(params),
        }
    }
    fn forward(&self, params: &[f64], input: Input<'_>, n: usize, cache: &mut ManagerCache) {
        match self {
            ManagerNetwork::Mlp(m) => m.forward(params, input, n, cache.mlp()),
            ManagerNetwork::Gru(g) => g.forward(params, input, n, cache.gru()),
        }
    }
    fn output(cache: &ManagerCache) -> &[f64] {
        match cache {
            ManagerCache::Mlp(c) => c.output(),
            ManagerCache::Gru(c) => c.output(),
        }
    }
    fn rows(cache: &ManagerCache) -> usize {
        match cache {
            ManagerCache::Mlp(c) => c.rows(),
            ManagerCache::Gru(c) => c.rows(),
        }
    }
    fn vjp_rows(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &ManagerCache,
        rows: std::ops::Range<usize>,
        d_out: &[f64],
        grad: &mut [f64],
        scratch: &mut ManagerScratch,
    ) {
        match self {
            ManagerNetwork::Mlp(m) => m.vjp_rows(params, input, mlp_cache(cache), rows, d_out, grad, &mut scratch.mlp),
            ManagerNetwork::Gru(g) => g.vjp_rows(params, input, gru_cache(cache), rows, d_out, grad, &mut scratch.gru),
        }
    }
    fn jvp_rows(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &ManagerCache,
        rows: std::ops::Range<usize>,
        v: &[f64],
        d_out: &mut [f64],
        scratch: &mut ManagerScratch,
    ) {
        match self {
            ManagerNetwork::Mlp(m) => m.jvp_rows(params, input, mlp_cache(cache), rows, v, d_out, &mut scratch.mlp),
            ManagerNetwork::Gru(g) => g.jvp_rows(params, input, gru_cache(cache), rows, v, d_out, &mut scratch.gru),
        }
    }
    fn forward_one(&self, params: &[f64], x: &[f64], scratch: &mut ManagerScratch, out: &mut [f64]) {
        match self {
            ManagerNetwork::Mlp(m) => m.forward_one(params, x, &mut scratch.mlp, out),
            ManagerNetwork::Gru(g) => g.forward_one(params, x, &mut scratch.gru, out),
        }
    }
}
