//! One module per subcommand, and what the training ones share ([`training`]).

pub mod bench;
pub mod compare;
pub mod env_trace;
pub mod experiment;
pub mod explore;
pub mod hier;
pub mod multipolicy;
pub mod plot;
pub mod presets;
pub mod pretrain;
pub mod report;
pub mod skill_search;
pub mod training;
pub mod transition;
pub mod video;
pub mod visit;
