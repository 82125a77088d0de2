//! Learning algorithms of snn4hrl: everything between the environment and the CLI.
//!
//! * [`sampler`]: parallel whole-path sampling, bitwise independent of the thread count.
//! * [`gae`]: advantages and discounted returns; [`baseline`]: rllab's linear feature baseline.
//! * [`cg`], [`objective`], [`trpo`]: Trust Region Policy Optimization (SPEC §5);
//!   [`joint_objective`]: two policies (a manager and its skills) under one trust region.
//! * [`mi_bonus`]: the mutual-information bonus on a grid over the CoM (paper §4.3);
//!   [`mlp_posterior`]: its posterior from an MLP classifier instead, fitted by [`lbfgs`].
//! * [`hierarchy`]: the manager's view of a task through frozen skills (paper §4.4);
//!   [`fine_tune`]: the manager and its skills trained together, over robot steps, the manager's
//!   gradient by the score function or [`straight_through`] the skills;
//!   [`transition`]: a policy that carries the robot from one skill to the next, trained in
//!   [`switch_practice`].
//! * [`trainer`]: the TRPO loop (paper Algorithm 1), for any [`trainable`] policy;
//!   [`update_split`]: where the seconds of its update go.

pub mod baseline;
pub mod cg;
pub mod fine_tune;
pub mod gae;
pub mod hierarchy;
pub mod joint_objective;
pub mod lbfgs;
pub mod mi_bonus;
pub mod mlp_posterior;
pub mod objective;
pub mod sampler;
pub mod straight_through;
pub mod switch_practice;
pub mod trainable;
pub mod trainer;
pub mod transition;
pub mod trpo;
pub mod update_split;

pub use trainer::{IterationStats, MiPosterior, SwitchCost, Trainer, TrainerConfig};
pub use trpo::{TrpoConfig, TrpoStats};
pub use update_split::UpdateSplit;
