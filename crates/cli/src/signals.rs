//! The command line's signals: SIGINT (Ctrl-C) and SIGTERM become stop requests
//! ([`snn4hrl::stop`]), and SIGXFSZ a failed write.
//!
//! A command that writes a run installs [`on_signal`]. The first signal is only recorded (and
//! said on stderr); the work stops at its next safe point — a training loop between iterations,
//! after the checkpoint of the last one is on disk — with [`Stopped`](snn4hrl::stop::Stopped),
//! which `main` turns into the exit status of a process killed by that signal (130 for SIGINT,
//! 143 for SIGTERM) after printing how to continue. A second signal more than three seconds after
//! the first ends the process at once with the same status: every file of a run is written
//! atomically, so that too loses no more than the iteration under way. (One within three seconds
//! is the first one delivered twice, e.g. to a whole process group and again by a parent such as
//! the experiment runner.)
//!
//! [`catch_file_size_signal`] keeps SIGXFSZ (a write past `RLIMIT_FSIZE`) from killing the
//! process without a word: the write fails with `EFBIG` instead and is reported like a full disk.

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Once};
use std::time::{Duration, Instant};

use signal_hook::consts::{SIGINT, SIGTERM, SIGXFSZ};
use signal_hook::iterator::Signals;
use snn4hrl::stop;

static INSTALL: Once = Once::new();
/// Signals this soon after the first are the same request, delivered twice.
const SAME_REQUEST: Duration = Duration::from_secs(3);

/// Starts listening for SIGINT and SIGTERM (once per process); `safe_point` says where the
/// command will stop, e.g. "after the current iteration".
pub fn on_signal(safe_point: &str) {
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
                        stop::request(signal);
                        eprintln!(
                            "\n{}: stopping {safe_point} (send it again to stop at once, losing that work)",
                            stop::name(signal)
                        );
                    }
                    // The same request delivered twice (to a process group, and passed on by a
                    // parent such as the experiment runner) is one request.
                    Some(t) if t.elapsed() < SAME_REQUEST => {}
                    Some(_) => {
                        eprintln!("\n{}: stopping now", stop::name(signal));
                        std::process::exit(128 + signal);
                    }
                }
            }
        });
    });
}

/// Catches SIGXFSZ so that a write past the file-size limit fails with an error.
pub fn catch_file_size_signal() {
    // Registering any handler replaces the default action (terminate); the flag is not read.
    let _ = signal_hook::flag::register(SIGXFSZ, Arc::new(AtomicBool::new(false)));
}
