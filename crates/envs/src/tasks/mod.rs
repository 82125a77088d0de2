//! Tasks: what a robot is asked to do.
pub mod pretrain;
