//! What the Python bindings (`crates/py`) call besides the runs ([`crate::train`]): the tasks
//! exactly as a run configures them, so `snn4hrl train --preset P --set K=V` and
//! `gymnasium.make(..., K=V)` step the same environment, one at a time ([`Task`]) or many on
//! native threads ([`TaskBatch`]); and the trained policies of run directories ([`Policy`]).

mod policy;
mod task;
mod task_batch;

pub use policy::Policy;
pub use task::{Task, TaskStep};
pub use task_batch::{BatchStep, TaskBatch};
