//! One module per subcommand.

pub mod bench;
pub mod presets;
pub mod pretrain;
pub mod visit;
