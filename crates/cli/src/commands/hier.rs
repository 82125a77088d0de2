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

/// Arguments of `snn4hrl hier`.
#[derive(clap::Args)]
pub struct Args {
    /// Preset to start from (the `*-hier` presets).
    #[arg(long, required_unless_present = "resume")]
    pub preset: Option<String>,
    /// The skills: an SNN pre-training run, or a Multi-policy skill set directory.
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    pub skills: Option<PathBuf>,
    /// Continue the interrupted run in this directory.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["preset", "skills", "seed", "set", "out", "force"])]
    pub resume: Option<PathBuf>,
    /// Seed, overrides, threads, output directory.
    #[command(flatten)]
    pub run: RunArgs,
    /// Manager rollouts drawn in the final visitation plot.
    #[arg(long, default_value_t = 5)]
    pub visit_rollouts: usize,
}

/// Runs `snn4hrl hier`.
pub fn run(args: Args) -> Result<()> {
    let options = options(args.run.threads, args.visit_rollouts);
    let mut run = match &args.resume {
        Some(dir) => Run::resume(Kind::Hier, dir, &options)?,
        None => {
            let spec = args.run.spec(args.preset.as_deref().expect("clap requires --preset"))?;
            let spec = spec.with_skills(args.skills.as_deref().expect("clap requires --skills"));
            let dir = args.run.dir(&spec);
            Run::create(Kind::Hier, spec, &dir, args.run.force, &options)?
        }
    };
    announce(&run);
    let params = run.params();
    eprintln!(
        "hier {} on {} (seed {}), {} iterations, {} thread(s) → {}",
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
