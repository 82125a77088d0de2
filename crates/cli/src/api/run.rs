//! Running a command of the command line inside a host process (the Python package's
//! `snn4hrl.pretrain`, `train`, `hier`, `multipolicy`): the same code and the same run
//! directories as `snn4hrl …`, with the outcome returned instead of the process exiting, and stops
//! asked for by the host ([`request_stop`]) instead of by signals.

use clap::Parser;

use crate::{Cli, Command, dispatch, error, stop};

/// How a hosted command failed.
#[derive(Debug, thiserror::Error)]
pub enum RunFailure {
    /// Bad input (the command line exits with 2): one line.
    #[error("{0}")]
    Input(String),
    /// Stopped at a safe point after [`request_stop`]: where, and how to continue.
    #[error("{0}")]
    Stopped(String),
    /// Anything else (the command line exits with 1).
    #[error("{0}")]
    Failed(String),
}

/// Runs the command line `args` (without the program name, e.g. `["pretrain", "--preset", …]`).
/// `experiment` is refused: its runner starts the `snn4hrl` binary for each job.
pub fn run(args: &[String]) -> Result<(), RunFailure> {
    let cli = Cli::try_parse_from(std::iter::once("snn4hrl".to_string()).chain(args.iter().cloned()))
        .map_err(|e| RunFailure::Input(e.to_string().trim_end().to_string()))?;
    if matches!(cli.command, Command::Experiment(_)) {
        return Err(RunFailure::Input("run experiments with the `snn4hrl experiment` command".into()));
    }
    stop::host();
    dispatch(cli.command).map_err(|e| {
        if let Some(stopped) = e.downcast_ref::<stop::Stopped>() {
            RunFailure::Stopped(stopped.to_string())
        } else if e.downcast_ref::<error::InputError>().is_some() {
            RunFailure::Input(format!("{e:#}"))
        } else {
            RunFailure::Failed(format!("{e:#}"))
        }
    })
}

/// Asks the hosted command under way to stop after its current iteration (as SIGINT would).
pub fn request_stop() {
    stop::request(signal_hook::consts::SIGINT);
}
