//! Training runs, as every front end starts them: [`Run`] is one run directory and the trainer
//! in it, stepped one TRPO iteration at a time or run to its end under an [`Observer`];
//! [`multipolicy`] trains the Multi-policy baseline's K flat policies as one skill set.
//!
//! * [`run`]: the run — its directory, its loop, its stop requests, its final plot.
//! * [`flat`]: a Gaussian policy's trainer (`pretrain`, `train`).
//! * [`manager`]: a manager over frozen skills (`hier`); [`fine_tuned`]: a manager and its
//!   skills trained together (`hier` with `fine_tune = joint`).
//! * [`transition`]: a policy that carries the robot from one skill to the next (`transition`).
//! * `restore`: a trainer put back in its checkpoint's state.

pub mod fine_tuned;
pub mod flat;
pub mod manager;
pub mod multipolicy;
mod restore;
pub mod run;
pub mod transition;

pub use run::{Control, Ending, Finished, Iteration, Kind, Observer, Options, Row, Run, Spec};
