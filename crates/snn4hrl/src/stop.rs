//! Requests to stop at a safe point, and the stop that follows one.
//!
//! A front end asks for a stop with [`request`]: the command line from its SIGINT and SIGTERM
//! handler, the Python bindings on Ctrl-C. Work that writes a run polls [`requested`] at its safe
//! points (a training run between iterations, after the last one's checkpoint is on disk) and
//! stops there; a front end that reports the stop as an error uses [`Stopped`], which says where
//! the work stopped and how to continue it.

use std::sync::atomic::{AtomicI32, Ordering};

/// SIGINT's number (Ctrl-C): a request made by the user.
pub const SIGINT: i32 = 2;
/// SIGTERM's number: a request made by the system (a scheduler's time limit, a shutdown).
pub const SIGTERM: i32 = 15;

/// The signal that asked for a stop (0: none yet).
static REQUESTED: AtomicI32 = AtomicI32::new(0);

/// Work that stopped at a safe point because a stop was asked for.
#[derive(Debug, thiserror::Error)]
#[error("stopped {after}; continue with: {resume}")]
pub struct Stopped {
    /// The signal the request stands for ([`SIGINT`] or [`SIGTERM`]).
    pub signal: i32,
    /// Where it stopped, e.g. "after iteration 12".
    pub after: String,
    /// What continues it, e.g. `snn4hrl pretrain --resume runs/snn`.
    pub resume: String,
}

impl Stopped {
    /// The exit status of a process ended by the signal.
    pub fn exit_code(&self) -> i32 {
        128 + self.signal
    }
}

/// Asks the work under way to stop at its next safe point, as if `signal` had arrived.
pub fn request(signal: i32) {
    REQUESTED.store(signal, Ordering::SeqCst);
}

/// Forgets the request (a host process that goes on after a stopped run, such as Python).
pub fn clear() {
    REQUESTED.store(0, Ordering::SeqCst);
}

/// The signal that asked for a stop, if one did.
pub fn requested() -> Option<i32> {
    match REQUESTED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// `Err(Stopped)` if a stop was asked for: `after` says where, `resume` how to continue.
pub fn check(after: impl FnOnce() -> String, resume: impl FnOnce() -> String) -> Result<(), Stopped> {
    match requested() {
        Some(signal) => Err(Stopped { signal, after: after(), resume: resume() }),
        None => Ok(()),
    }
}

/// The conventional name of `signal`.
pub fn name(signal: i32) -> &'static str {
    match signal {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        _ => "signal",
    }
}
