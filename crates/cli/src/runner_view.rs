//! What the command line shows while the experiment runner works: its lines on stderr, and on a
//! terminal a progress bar of robot steps with the jobs running.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};
use snn4hrl::experiments::runner::Watcher;

/// The runner's view on stderr.
pub struct RunnerView {
    bar: Option<ProgressBar>,
}

impl RunnerView {
    /// A bar when stderr is a terminal, plain lines otherwise.
    pub fn new() -> Self {
        RunnerView { bar: std::io::stderr().is_terminal().then(|| ProgressBar::new(0)) }
    }

    /// A view of plain lines (one job in the foreground, whose own output is on the terminal).
    pub fn lines() -> Self {
        RunnerView { bar: None }
    }
}

impl Watcher for RunnerView {
    fn say(&mut self, line: String) {
        match &self.bar {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }

    fn shows_progress(&self) -> bool {
        self.bar.is_some()
    }

    fn progress(&mut self, done: u64, total: u64, running: &[&str]) {
        if let Some(b) = &self.bar {
            if b.length() != Some(total) {
                b.set_length(total);
                b.set_style(
                    ProgressStyle::with_template(
                        "{bar:30} {human_pos}/{human_len} robot steps | {msg} | {elapsed_precise} ETA {eta}",
                    )
                    .expect("template"),
                );
            }
            b.set_position(done);
            b.set_message(running.join(", "));
        }
    }
}

impl Drop for RunnerView {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
