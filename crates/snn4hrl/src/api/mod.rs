//! What the Python bindings (`crates/py`) call: the tasks exactly as the command line configures
//! them, so `snn4hrl train --preset P --set K=V` and `gymnasium.make(..., K=V)` step the same
//! environment, one at a time ([`Task`]) or many on native threads ([`TaskBatch`]); and the
//! trained policies of run directories ([`Policy`]); and the commands themselves ([`run`]).

mod policy;
mod run;
mod task;
mod task_batch;

pub use policy::Policy;
pub use run::{RunFailure, request_stop, run};
pub use task::{Task, TaskStep};
pub use task_batch::{BatchStep, TaskBatch};
