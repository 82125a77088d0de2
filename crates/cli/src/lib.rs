//! The `snn4hrl` command line: clap's arguments, progress bars and printing over the library's
//! typed calls (the `snn4hrl` crate). The binary (`main.rs`) only calls [`main`].
//!
//! Exit codes: 0 success, 1 failure of the program, 2 bad input (unknown preset, malformed
//! config, out-of-range value, unusable run directory or checkpoint, a run directory in use),
//! 130 / 143 a run stopped by SIGINT / SIGTERM at a safe point (it says how to continue).

mod commands;
mod runner_view;
mod signals;

use clap::{Parser, Subcommand};
use snn4hrl::train::Kind;

/// Stochastic Neural Networks for Hierarchical Reinforcement Learning (Florensa, Duan & Abbeel,
/// ICLR 2017) on MuJoCo robots.
#[derive(Parser)]
#[command(name = "snn4hrl", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List every preset with a one-line description and the source of its numbers.
    Presets(commands::presets::Args),
    /// Pre-train skills (or a flat policy) on the CoM-speed proxy reward with TRPO.
    Pretrain(commands::pretrain::Args),
    /// Flat TRPO on any task (mazes, Gather; with `coef_inner_rew` the CoM baseline).
    Train(commands::pretrain::Args),
    /// Train K flat policies independently (seeds S, S + 10, …) as one Multi-policy skill set.
    Multipolicy(commands::multipolicy::Args),
    /// Train a manager over frozen skills (an SNN run or a Multi-policy set) on a downstream task.
    Hier(commands::hier::Args),
    /// Train a transition policy that carries the robot from one frozen skill to the next (beyond the paper).
    Transition(commands::hier::Args),
    /// Visitation plot and per-skill table of a trained policy.
    Visit(commands::visit::Args),
    /// An MP4 of a trained policy: an SNN's skills one after the other, or a manager's rollout.
    Video(commands::video::Args),
    /// One long rollout (Gaussian actions or a random manager over skills) and its CoM plot.
    Explore(commands::explore::Args),
    /// Learning curves (mean ± std over the runs of each variant) from progress.csv files.
    Plot(commands::plot::Args),
    /// Whether some runs do better than others: final value and area, bootstrap interval, rank test.
    Compare(commands::compare::Args),
    /// One self-contained HTML page with every figure, the settings and the final numbers of the runs under DIR.
    Report(commands::report::Args),
    /// Whether any sequence of a skill set's skills reaches a maze's goal (a beam search).
    SkillSearch(commands::skill_search::Args),
    /// Environment steps per second: raw physics, sampling, full TRPO iterations.
    Bench(commands::bench::Args),
    /// Run one of the paper's experiments end to end (runs, figures, report); --list shows them.
    Experiment(commands::experiment::Args),
    /// One path of a task under fixed actions, as JSON lines (the Python tests' reference).
    #[command(hide = true)]
    EnvTrace(commands::env_trace::Args),
}

/// The `snn4hrl` program: parses the command line, runs the command and exits with its code.
pub fn main() {
    quiet_on_a_closed_pipe();
    let cli = Cli::parse();
    signals::catch_file_size_signal();
    if let Err(e) = dispatch(cli.command) {
        if let Some(stopped) = e.downcast_ref::<snn4hrl::stop::Stopped>() {
            eprintln!("{stopped}");
            std::process::exit(stopped.exit_code());
        }
        let input = e.downcast_ref::<snn4hrl::error::InputError>().is_some();
        eprintln!("error: {e:#}");
        std::process::exit(if input { 2 } else { 1 });
    }
}

/// Runs one command.
fn dispatch(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Presets(a) => commands::presets::run(a),
        Command::Pretrain(a) => commands::pretrain::run(a, Kind::Pretrain),
        Command::Train(a) => commands::pretrain::run(a, Kind::Train),
        Command::Hier(a) => commands::hier::run(a),
        Command::Transition(a) => commands::transition::run(a),
        Command::Multipolicy(a) => commands::multipolicy::run(a),
        Command::Visit(a) => commands::visit::run(a),
        Command::Video(a) => commands::video::run(a),
        Command::Explore(a) => commands::explore::run(a),
        Command::Plot(a) => commands::plot::run(a),
        Command::Report(a) => commands::report::run(a),
        Command::Compare(a) => commands::compare::run(a),
        Command::SkillSearch(a) => commands::skill_search::run(a),
        Command::Bench(a) => commands::bench::run(a),
        Command::Experiment(a) => commands::experiment::run(a),
        Command::EnvTrace(a) => commands::env_trace::run(a),
    }
}

/// `snn4hrl … | head` closes stdout early; Rust then panics in `println!`. Such a reader wants
/// no more output, so end as a shell pipeline would (exit 141, as if killed by SIGPIPE), without
/// a panic trace; any other panic is reported as usual.
fn quiet_on_a_closed_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}
