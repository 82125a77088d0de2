//! Errors of the environment crate.

/// Errors raised while building models and environments.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// An unknown robot name.
    #[error("unknown robot `{0}` (known: swimmer, snake, ant)")]
    UnknownRobot(String),
    /// MuJoCo rejected a model.
    #[error("MuJoCo could not compile the {robot} model: {message}")]
    Model {
        /// Robot name.
        robot: String,
        /// MuJoCo's message.
        message: String,
    },
    /// The planar solver cannot reproduce MuJoCo on this model.
    #[error(transparent)]
    Planar(#[from] crate::planar::Unsupported),
    /// The robot has no planar solver (the Ant walks in 3-d).
    #[error("physics = planar covers the Swimmer and the Snake, not the {robot} (use physics = mujoco)")]
    PlanarRobot {
        /// Robot name.
        robot: String,
    },
    /// A body the code relies on is missing from the model.
    #[error("the {robot} model has no body named `{body}`")]
    MissingBody {
        /// Robot name.
        robot: String,
        /// Body name.
        body: String,
    },
    /// The offscreen renderer failed (no EGL display, a frame larger than the model's buffer).
    #[error("rendering: {0}")]
    Render(String),
}
