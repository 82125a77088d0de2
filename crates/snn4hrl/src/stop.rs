//! Stopping at a safe point on SIGINT (Ctrl-C) or SIGTERM.
//!
//! A command that writes a run installs [`on_signal`]. The first signal is only recorded (and
//! said on stderr); the command polls [`requested`] at its safe points — a training loop between
//! iterations, after the checkpoint of the last one is on disk — and stops there with
//! [`Stopped`], which `main` turns into the exit status of a process killed by that signal
//! (130 for SIGINT, 143 for SIGTERM) after printing how to continue. A second signal more than
//! three seconds after the first ends the process at once with the same status: every file of a
//! run is written atomically, so that too loses no more than the iteration under way. (One within
//! three seconds is the first one delivered twice, e.g. to a whole process group and again by a
//! parent such as the experiment runner.)
//!
//! [`catch_file_size_signal`] keeps SIGXFSZ (a write past `RLIMIT_FSIZE`) from killing the
//! process without a word: the write fails with `EFBIG` instead and is reported like a full disk.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, Once};
use std::time::{Duration, Instant};

use signal_hook::consts::{SIGINT, SIGTERM, SIGXFSZ};
use signal_hook::iterator::Signals;

/// The signal that asked for a stop (0: none yet).
static REQUESTED: AtomicI32 = AtomicI32::new(0);
/// The commands run inside a host process (the Python package), which owns the signals and asks
/// for stops with [`request`]: no handler is installed.
static HOSTED: AtomicBool = AtomicBool::new(false);
static INSTALL: Once = Once::new();
/// Signals this soon after the first are the same request, delivered twice.
const SAME_REQUEST: Duration = Duration::from_secs(3);

/// A run that stopped at a safe point because of a signal.
#[derive(Debug, thiserror::Error)]
#[error("stopped {after}; continue with: {resume}")]
pub struct Stopped {
    /// The signal (SIGINT or SIGTERM).
    pub signal: i32,
    /// Where it stopped, e.g. "after iteration 12".
    pub after: String,
    /// The command that continues it.
    pub resume: String,
}

impl Stopped {
    /// The exit status of a process ended by the signal.
    pub fn exit_code(&self) -> i32 {
        128 + self.signal
    }
}

/// Starts listening for SIGINT and SIGTERM (once per process); `safe_point` says where the
/// command will stop, e.g. "after the current iteration".
pub fn on_signal(safe_point: &str) {
    if HOSTED.load(Ordering::SeqCst) {
        return;
    }
    let safe_point = safe_point.to_string();
    INSTALL.call_once(move || {
        let mut signals = match Signals::new([SIGINT, SIGTERM]) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("warning: cannot catch SIGINT/SIGTERM ({e}); a signal will end the run without a message");
                return;
            }
        };
        std::thread::spawn(move || {
            let mut first: Option<Instant> = None;
            for signal in signals.forever() {
                match first {
                    None => {
                        first = Some(Instant::now());
                        REQUESTED.store(signal, Ordering::SeqCst);
                        eprintln!(
                            "\n{}: stopping {safe_point} (send it again to stop at once, losing that work)",
                            name(signal)
                        );
                    }
                    // The same request delivered twice (to a process group, and passed on by a
                    // parent such as the experiment runner) is one request.
                    Some(t) if t.elapsed() < SAME_REQUEST => {}
                    Some(_) => {
                        eprintln!("\n{}: stopping now", name(signal));
                        std::process::exit(128 + signal);
                    }
                }
            }
        });
    });
}

/// Marks the process as a host of the commands (see [`HOSTED`]) and forgets any earlier request.
pub fn host() {
    HOSTED.store(true, Ordering::SeqCst);
    REQUESTED.store(0, Ordering::SeqCst);
}

/// A host's request to stop at the next safe point, as if `signal` had arrived.
pub fn request(signal: i32) {
    REQUESTED.store(signal, Ordering::SeqCst);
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

/// Catches SIGXFSZ so that a write past the file-size limit fails with an error.
pub fn catch_file_size_signal() {
    // Registering any handler replaces the default action (terminate); the flag is not read.
    let _ = signal_hook::flag::register(SIGXFSZ, Arc::new(AtomicBool::new(false)));
}

/// The conventional name of `signal`.
pub fn name(signal: i32) -> &'static str {
    match signal {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        _ => "signal",
    }
}
