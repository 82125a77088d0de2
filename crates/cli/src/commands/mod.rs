//! One module per subcommand.

pub mod bench;
pub mod env_trace;
pub mod experiment;
pub mod explore;
pub mod hier;
pub mod multipolicy;
pub mod plot;
pub mod presets;
pub mod pretrain;
pub mod report;
pub mod run_loop;
pub mod skill_search;
pub mod visit;
