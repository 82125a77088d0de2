//! Errors the user caused (exit code 2) as opposed to failures of the program (exit code 1).

/// A bad input: unknown preset, malformed config, out-of-range value, unusable run directory.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

impl InputError {
    /// An input error with `message`.
    pub fn new(message: impl Into<String>) -> Self {
        InputError(message.into())
    }
}
