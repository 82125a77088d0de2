//! What the training commands share: their common arguments, and running a [`Run`] to its end
//! with a progress bar (or a line per iteration when stderr is not a terminal), a stop at the
//! safe point after an iteration on SIGINT or SIGTERM, and the final plot's summary.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use snn4hrl::train::{Control, Ending, Iteration, Options, Run, Spec};

use crate::signals;

/// Arguments every training command takes.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Run seed (overrides the preset's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override a configuration value, e.g. `--set batch_size=10000` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Worker threads (default: all cores). Results are identical for any value.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run directory (default: runs/PRESET-seedSEED).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing non-empty run directory.
    #[arg(long)]
    pub force: bool,
}

impl RunArgs {
    /// The configuration of `preset` after `--seed` and `--set`, checked.
    pub fn spec(&self, preset: &str) -> Result<Spec> {
        Spec::new(preset, self.seed, &self.set)
    }

    /// The run directory of a fresh run of `spec`: `--out`, or runs/PRESET-seedSEED.
    pub fn dir(&self, spec: &Spec) -> PathBuf {
        self.out.clone().unwrap_or_else(|| spec.default_dir())
    }
}

/// Options of a run with `threads` workers and `visit_rollouts` rollouts in its final plot.
pub fn options(threads: Option<usize>, visit_rollouts: usize) -> Options {
    Options { threads, visit_rollouts: Some(visit_rollouts), resume_hint: None }
}

/// Says how the run was opened (resumed, over which skills).
pub fn announce(run: &Run) {
    if let Some(setup) = run.setup() {
        eprintln!("{setup}");
    }
    if run.resumed() {
        eprintln!(
            "resuming {} at iteration {} ({} env steps so far)",
            run.dir().display(),
            run.iteration(),
            run.env_steps()
        );
    }
}

/// Runs `run`'s remaining iterations with a progress bar; on SIGINT or SIGTERM it stops after
/// the current iteration with [`Stopped`](snn4hrl::stop::Stopped), naming the command that
/// continues the run.
pub fn drive(run: &mut Run) -> Result<()> {
    signals::on_signal("after the current iteration");
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new(run.n_iterations());
        b.set_style(
            ProgressStyle::with_template("{bar:30} itr {pos}/{len} | {msg} | {elapsed_precise} ETA {eta}")
                .expect("valid template"),
        );
        b.set_position(run.iteration());
        b
    });
    let mut show = |run: &Run, it: &Iteration| {
        let line = run.summary_line(it);
        match &bar {
            Some(b) => {
                if let Some(w) = &it.warning {
                    b.println(w);
                }
                b.set_position(run.iteration());
                b.set_message(line);
            }
            None => {
                if let Some(w) = &it.warning {
                    eprintln!("{w}");
                }
                let (seconds, _) = run.session_speed();
                let eta = (run.n_iterations() - run.iteration()) as f64 * seconds / run.session_iterations() as f64;
                eprintln!("itr {:>4}/{} | {line} | ETA {eta:.0}s", it.stats.iteration, run.n_iterations());
            }
        }
        Control::Continue
    };
    let ending = run.run(&mut show);
    let ending = match ending {
        Ok(e) => e,
        Err(e) => {
            if let Some(b) = &bar {
                b.abandon();
            }
            return Err(e);
        }
    };
    match ending {
        Ending::Finished => {
            if let Some(b) = bar {
                b.finish();
            }
            eprintln!("training done ({:.1}s this session)", run.session_speed().0);
            Ok(())
        }
        // (The observer above never stops a run; a stop it asked for would be the user's.)
        Ending::StopRequested(_) | Ending::Stopped => {
            if let Some(b) = &bar {
                b.abandon();
            }
            let signal = match ending {
                Ending::StopRequested(signal) => signal,
                _ => snn4hrl::stop::SIGINT,
            };
            Err(run.stopped(signal).into())
        }
    }
}

/// Draws the run's final plot and prints what it showed.
pub fn finish(run: &mut Run) -> Result<()> {
    eprintln!("drawing the visitation plot");
    println!("{}", run.finish()?);
    Ok(())
}
