//! snn4hrl as a library: Stochastic Neural Networks for Hierarchical Reinforcement Learning
//! (Florensa, Duan & Abbeel, ICLR 2017) on MuJoCo robots, as the command line (`snn4hrl-cli`)
//! and the Python bindings (`snn4hrl-py`) both run it.
//!
//! * Configurations and presets: [`config`], [`presets`].
//! * Run directories: [`run_dir`], [`lock`], [`checkpoint`], [`progress`], [`tensorboard`].
//! * Training: [`train`] — a [`Run`] created or resumed, stepped by iteration or run to its end
//!   under an observer, stopped at a safe point on request ([`stop`]).
//! * The paper's experiments: [`experiments`] — their jobs, the plan under an output root, the
//!   runner (local subprocesses or Slurm), the figures and the report.
//! * Skills and what they do: [`skills`], [`skill_search`] (on a maze: [`maze_search`]),
//!   [`visit`], [`explore`] (the exploration figure), [`plot`], [`curves`],
//!   [`report`], and (feature `render`) `video`: MP4s of skills and of managers.
//! * The span of skills (what each latent does, over the SNNs of a setting): [`span`].
//! * The statistics that decide the paper's claims: [`stats`], and the verdicts: [`decide`].
//! * The tasks and trained policies one at a time, for the bindings: [`api`].
//!
//! Nothing here prints or exits: errors are values ([`error::InputError`] for bad input), and
//! what a front end shows comes back as values with a `Display`.
//!
//! A run created, stepped twice and resumed, as a front end drives one:
//!
//! ```
//! use snn4hrl::train::{Kind, Options, Run, Spec};
//!
//! # fn main() -> anyhow::Result<()> {
//! let dir = std::env::temp_dir().join(format!("snn4hrl-doctest-{}", std::process::id()));
//! let small = ["n_iterations=3", "batch_size=500", "max_path_length=50"].map(String::from);
//! let spec = Spec::new("swimmer-snn-bilinear-mi", Some(1), &small)?;
//! let options = Options { threads: Some(1), ..Options::default() };
//! let mut run = Run::create(Kind::Pretrain, spec, &dir, false, &options)?;
//! for _ in 0..2 {
//!     let it = run.iterate()?; // one TRPO iteration, its row and checkpoint saved
//!     assert!(it.row.get("AverageReturn").is_some_and(f64::is_finite));
//! }
//! drop(run); // releases the directory
//! let mut run = Run::resume(Kind::Pretrain, &dir, &options)?;
//! assert_eq!((run.iteration(), run.n_iterations()), (2, 3));
//! let ending = run.run(&mut |run: &Run, it: &snn4hrl::train::Iteration| {
//!     println!("{}", run.summary_line(it));
//!     snn4hrl::train::Control::Continue
//! })?;
//! assert_eq!(ending, snn4hrl::train::Ending::Finished);
//! # drop(run);
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok(())
//! # }
//! ```

pub mod api;
pub mod checkpoint;
pub mod config;
pub mod curves;
pub mod decide;
pub mod error;
pub mod experiments;
pub mod explore;
pub mod lock;
pub mod maze_search;
pub mod plot;
pub mod presets;
pub mod progress;
pub mod report;
pub mod resources;
pub mod run_dir;
pub mod setup;
pub mod skill_search;
pub mod skills;
pub mod span;
pub mod stats;
pub mod stop;
pub mod tensorboard;
pub mod train;
pub mod transition_practice;
#[cfg(feature = "render")]
pub mod video;
pub mod visit;

pub use train::Run;
