//! The planar solver: MuJoCo's dynamics for planar chains of bodies in the inertia-model fluid
//! (the Swimmer and the Snake), computed directly.
//!
//! MuJoCo spends most of a Swimmer substep on the fixed cost of a general engine. For a model
//! whose bodies all turn about the world z axis, the same equations fit in a few hundred
//! floating-point operations: [`PlanarModel`] reads every parameter from the compiled
//! `MjModel` (and refuses, with [`Unsupported`], what it cannot represent), and
//! [`PlanarSolver::substep`] computes MuJoCo's Euler step for it — kinematics, bias and fluid
//! forces, springs, dampers and motors (`dynamics.rs`), the accelerations by the articulated-body
//! algorithm (`aba.rs`), joint limits as MuJoCo's soft constraints (`limits.rs`, and MuJoCo's
//! Newton iterations replayed in `newton.rs` when the active set changes within its solve), and
//! wall contacts as MuJoCo's pyramidal cones (`contacts.rs`: MuJoCo's own narrowphase on the
//! pairs that may touch, `walls.rs`, then the cone rows and the Newton replay) — or hands the
//! substep to MuJoCo when the state is out of range. The stage names mirror
//! MuJoCo's, so the two can be read side by side; the tests in `tests/planar.rs` compare every
//! stage with MuJoCo.

mod aba;
mod contacts;
mod dynamics;
mod lane_solver;
mod limits;
mod model;
mod newton;
mod real;
mod simd;
mod solver;
pub(crate) mod spatial;
mod trig;
mod walls;

pub(crate) use contacts::{Contact, Narrowphase};
pub use dynamics::PlanarData;
pub(crate) use lane_solver::{LaneSolver, LaneVector, lane, put};
pub(crate) use model::{MAX_DOF, quat_to_mat};
pub use model::{PlanarModel, Unsupported};
pub(crate) use model::{WallCapsule, WallPair};
pub(crate) use simd::Lanes;
pub use solver::{Handoff, PlanarSolver, Substep};
