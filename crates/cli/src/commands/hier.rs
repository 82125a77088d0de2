//! `snn4hrl hier`: train a manager over frozen skills on a downstream task (paper §4.4,
//! [`snn4hrl::train::manager`]).
//!
//! Outputs as `pretrain`: params.json (with the skill directory), progress.csv (EnvSteps = robot
//! steps, SuccessRate for mazes, AverageApples/AverageBombs for Gather), checkpoint.json, tb/,
//! and visitation.png: the robot's CoM during a few manager rollouts, coloured by the chosen
//! skill, over the maze walls, with rollouts.csv (per rollout: decisions, skill changes, whether
//! the task ended it — for the Ant usually a fall — return, objects caught).

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl::train::{Kind, Run};

use crate::commands::training::{RunArgs, announce, drive, options};

/// Arguments of `snn4hrl hier`, and of `snn4hrl transition`.
#[derive(clap::Args)]
pub struct Args {
    /// Preset to start from (`hier`: the `*-hier` presets; `transition`: the `*-transition` ones).
    #[arg(long, required_unless_present = "resume")]
    pub preset: Option<String>,
    /// The skills: an SNN pre-training run, or a Multi-policy skill set directory (`hier` also
    /// takes a transition run: its skills, with its transition after each switch).
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    pub skills: Option<PathBuf>,
    /// Continue the interrupted run in this directory.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["preset", "skills", "seed", "set", "out", "force"])]
    pub resume: Option<PathBuf>,
    /// Seed, overrides, threads, output directory.
    #[command(flatten)]
    pub run: RunArgs,
    /// Rollouts drawn in the final plot (the manager's; for `transition`, the practice's).
    #[arg(long, default_value_t = 5)]
    pub visit_rollouts: usize,
}

/// Runs `snn4hrl hier`.
pub fn run(args: Args) -> Result<()> {
    over_skills(Kind::Hier, args.preset, args.skills, args.resume, &args.run, args.visit_rollouts)
}

/// Creates (from `preset` over `skills`) or resumes a run of `kind` that trains over frozen
/// skills (`hier`, `transition`), drives it to its end and draws its rollouts.
pub fn over_skills(
    kind: Kind,
    preset: Option<String>,
    skills: Option<PathBuf>,
    resume: Option<PathBuf>,
    run_args: &RunArgs,
    visit_rollouts: usize,
) -> Result<()> {
    let options = options(run_args.threads, visit_rollouts);
    let mut run = match &resume {
        Some(dir) => Run::resume(kind, dir, &options)?,
        None => {
            let spec = run_args.spec(preset.as_deref().expect("clap requires --preset"))?;
            let spec = spec.with_skills(skills.as_deref().expect("clap requires --skills"));
            let dir = run_args.dir(&spec);
            Run::create(kind, spec, &dir, run_args.force, &options)?
        }
    };
    announce(&run);
    let params = run.params();
    eprintln!(
        "{} {} on {} (seed {}), {} iterations, {} thread(s) → {}",
        kind.name(),
        params.preset,
        params.config.task,
        params.config.seed,
        params.config.n_iterations,
        run.threads(),
        run.dir().display()
    );
    drive(&mut run)?;
    println!("{}", run.finish()?);
    Ok(())
}
