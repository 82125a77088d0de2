//! Errors shared by the library crates.

/// Errors raised by the shared data structures.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CoreError {
    /// A buffer had the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which buffer.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
}
