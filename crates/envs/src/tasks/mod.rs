//! Tasks: what a robot is asked to do.
pub mod gather;
pub mod maze;
pub mod maze_layout;
pub mod pretrain;
pub mod sensors;
