//! Policies the trainer can optimise: a [`DiffPolicy`] that can also act in the sampler and lay
//! a batch out as network inputs.
//!
//! | policy | actor | inputs | latent |
//! |---|---|---|---|
//! | [`GaussianPolicy`] (flat or SNN) | [`GaussianActor`] | sparse `[o, z, o ⊗ z]` rows | K of the SNN (0 flat) |
//! | [`CategoricalPolicy`] (manager) | [`CategoricalActor`] | dense observations (a GRU's: windows) | none |

use snn4hrl_core::{Batch, Rng};
use snn4hrl_nn::{CategoricalPolicy, DiffPolicy, GaussianPolicy, Input, ManagerScratch, SparseRows};

use crate::sampler::{GaussianActor, LatentChoice, PathPolicy};

/// Network inputs of a batch, owned.
pub enum Inputs {
    /// Row-major dense rows.
    Dense(Vec<f64>),
    /// Sparse rows.
    Sparse(SparseRows),
}

impl Inputs {
    /// A borrowed view.
    pub fn view(&self) -> Input<'_> {
        match self {
            Inputs::Dense(x) => Input::Dense(x),
            Inputs::Sparse(s) => s.view(),
        }
    }
}

/// A policy the [`crate::Trainer`] can sample with and optimise.
pub trait TrainablePolicy: DiffPolicy + Send {
    /// What samples actions.
    type Actor<'a>: PathPolicy
    where
        Self: 'a;
    /// Observation length.
    fn obs_dim(&self) -> usize;
    /// Latent categories held per path (the MI bonus and per-latent statistics; 0 for none).
    fn latent_dim(&self) -> usize;
    /// Fresh parameters.
    fn init_params(&self, rng: &mut Rng) -> Vec<f64>;
    /// The actor for `params`.
    fn actor<'a>(&'a self, params: &'a [f64], latents: LatentChoice) -> Self::Actor<'a>;
    /// The batch as network inputs, written into the memory of `reuse` (an earlier batch's)
    /// when given.
    fn batch_inputs(&self, batch: &Batch, reuse: Option<Inputs>) -> Inputs;
}

impl TrainablePolicy for GaussianPolicy {
    type Actor<'a> = GaussianActor<'a>;
    fn obs_dim(&self) -> usize {
        self.spec().obs_dim
    }
    fn latent_dim(&self) -> usize {
        self.spec().latent_dim
    }
    fn init_params(&self, rng: &mut Rng) -> Vec<f64> {
        GaussianPolicy::init_params(self, rng)
    }
    fn actor<'a>(&'a self, params: &'a [f64], latents: LatentChoice) -> GaussianActor<'a> {
        GaussianActor { policy: self, params, latents }
    }
    fn batch_inputs(&self, batch: &Batch, reuse: Option<Inputs>) -> Inputs {
        let mut rows = match reuse {
            Some(Inputs::Sparse(rows)) => rows,
            _ => SparseRows::default(),
        };
        self.build_sparse_inputs(&batch.obs, &batch.latents, &mut rows);
        Inputs::Sparse(rows)
    }
}

/// Samples a one-hot choice from a [`CategoricalPolicy`].
pub struct CategoricalActor<'a> {
    /// The policy.
    pub policy: &'a CategoricalPolicy,
    /// Its parameters.
    pub params: &'a [f64],
}

/// Buffers of [`CategoricalActor`].
#[derive(Default)]
pub struct CategoricalScratch {
    logits: Vec<f64>,
    net: ManagerScratch,
}

impl PathPolicy for CategoricalActor<'_> {
    type Scratch = CategoricalScratch;
    fn begin_path(&self, _path: u64, _rng: &mut Rng) -> usize {
        0
    }
    fn act(&self, obs: &[f64], _latent: usize, rng: &mut Rng, s: &mut CategoricalScratch, action: &mut [f64]) {
        s.logits.resize(self.policy.choices(), 0.0);
        let k = self.policy.sample(self.params, obs, rng, &mut s.net, &mut s.logits);
        action.fill(0.0);
        action[k] = 1.0;
    }
}

impl TrainablePolicy for CategoricalPolicy {
    type Actor<'a> = CategoricalActor<'a>;
    fn obs_dim(&self) -> usize {
        self.input_dim()
    }
    fn latent_dim(&self) -> usize {
        0
    }
    fn init_params(&self, rng: &mut Rng) -> Vec<f64> {
        CategoricalPolicy::init_params(self, rng)
    }
    fn actor<'a>(&'a self, params: &'a [f64], _latents: LatentChoice) -> CategoricalActor<'a> {
        CategoricalActor { policy: self, params }
    }
    fn batch_inputs(&self, batch: &Batch, reuse: Option<Inputs>) -> Inputs {
        let mut rows = match reuse {
            Some(Inputs::Dense(rows)) => rows,
            _ => Vec::new(),
        };
        rows.clear();
        rows.extend_from_slice(&batch.obs);
        Inputs::Dense(rows)
    }
}
