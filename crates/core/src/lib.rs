//! Shared vocabulary of snn4hrl: the [`Env`] trait and its typed step result, the
//! struct-of-arrays [`Batch`] of sampled paths, deterministic random streams ([`Rng`]),
//! a small dense Cholesky solver, and the error type shared by the library crates.
//!
//! Nothing here knows about MuJoCo or neural networks: `envs` implements [`Env`], `algo`
//! fills and consumes [`Batch`]es, and both draw their randomness from [`Rng`] streams derived
//! from `(seed, iteration, path index)`, which is what makes results independent of the
//! number of threads.

mod batch;
mod cholesky;
mod env;
mod error;
mod rng;

pub use batch::{Batch, PathSlice};
pub use cholesky::{cholesky_factor, cholesky_solve};
pub use env::{Env, Step};
pub use error::CoreError;
pub use rng::{Rng, stream_seed};
