//! MuJoCo robots and tasks of snn4hrl.
//!
//! * [`Robot`]: the robots of the paper (Swimmer, Snake), their MJCF models (written for this
//!   project from SPEC §2, in `assets/`), observations and heading.
//! * [`Sim`]: one `MjData` over a shared `MjModel`, stepped `frame_skip` times per action, by
//!   MuJoCo or by the [`planar`] solver ([`Physics`]); [`SimLanes`] steps several of them
//!   together, one per lane of a vector register, with the results of stepping each alone.
//! * [`PretrainEnv`]: the skill pre-training task (SPEC §2.5): reward = speed of the centre of
//!   mass minus a control cost, no termination.
//! * [`MazeEnv`]: Mazes 0–3 (SPEC §6.1) with walls that collide with the robot, a sparse goal
//!   reward and LIDAR-like wall/goal [`sensors`].
//! * [`GatherEnv`]: food collection (SPEC §6.2): apples +1, bombs −1, bin sensors.
//!
//! * [`Scene`]: what a frame of a task shows (the camera's [`View`], Gather's objects);
//!   [`Renderer`] (feature `render`) draws it offscreen.
//!
//! Environments never see a policy; hierarchies wrap environments in `snn4hrl-algo`.

mod capsule_poses;
mod error;
mod lanes;
mod physics;
pub mod planar;
#[cfg(feature = "render")]
mod render;
mod robots;
mod scene;
mod sim;
mod task_env;
mod tasks;

pub use error::EnvError;
pub use lanes::{LaneCounts, SimLanes, cpu_lane_width, lane_width, set_lane_width};
pub use physics::{Physics, SubstepCounts};
#[cfg(feature = "render")]
pub use render::Renderer;
pub use robots::{ObservationKind, Robot};
pub use scene::{Marker, MarkerKind, Scene, View};
pub use sim::Sim;
pub use task_env::{TaskConfig, TaskEnv};
pub use tasks::gather::{GatherConfig, GatherEnv};
pub use tasks::maze::{MazeConfig, MazeEnv};
pub use tasks::maze_layout::{Cell, MazeId, MazeLayout, Rect};
pub use tasks::pretrain::{PretrainConfig, PretrainEnv, scale_action, speed_reward};
pub use tasks::sensors;
