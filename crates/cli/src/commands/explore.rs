//! `snn4hrl explore`: the paper's exploration figure (§6, Figure 4; [`snn4hrl::explore`]):
//! `--steps` robot steps from the origin, in paths of `--path-length` steps that each restart at
//! the origin (default: the robot's maze path length) or, with `--unbroken`, one long rollout,
//! with `--gaussian` actions or a uniformly random manager over `--skills DIR`; drawn with the
//! CoM coloured by the running skill, and the bounding box of the visited CoM printed.

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl::explore::{Request, explore};

/// Arguments of `snn4hrl explore`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["gaussian", "skills"])))]
pub struct Args {
    /// Gaussian actions with μ = 0, Σ = I.
    #[arg(long)]
    pub gaussian: bool,
    /// Skills a uniformly random manager switches: an SNN run or a Multi-policy skill set.
    #[arg(long, value_name = "DIR")]
    pub skills: Option<PathBuf>,
    /// Robot for `--gaussian` (with `--skills` the run's robot is used).
    #[arg(long, default_value = "swimmer")]
    pub robot: String,
    /// Length of the rollout in environment steps.
    #[arg(long, default_value_t = 1_000_000)]
    pub steps: usize,
    /// Steps between the manager's random skill choices.
    #[arg(long, default_value_t = 500)]
    pub switch_time: usize,
    /// Steps of each path; every path restarts at the origin (default: the maximum path length
    /// of the robot's Maze 0, e.g. 10,000 for the Swimmer; the Ant's Gather).
    #[arg(long, conflicts_with = "unbroken")]
    pub path_length: Option<usize>,
    /// One unbroken rollout of `--steps`, never reset.
    #[arg(long)]
    pub unbroken: bool,
    /// Seed of the rollout.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Physics: `planar` or `mujoco` (default: planar for the Swimmer and Snake, MuJoCo for
    /// the Ant).
    #[arg(long)]
    pub physics: Option<String>,
    /// Output PNG (default: explore-gaussian-ROBOT.png or DIR/explore.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `snn4hrl explore`.
pub fn run(args: Args) -> Result<()> {
    let request = Request {
        skills: args.skills.clone(),
        robot: args.robot.clone(),
        steps: args.steps,
        switch_time: args.switch_time,
        path_length: args.path_length,
        unbroken: args.unbroken,
        seed: args.seed,
        physics: args.physics.clone(),
    };
    let out = args.out.clone().unwrap_or_else(|| request.default_plot());
    let bar = indicatif::ProgressBar::new(args.steps as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} steps | {per_sec} | ETA {eta}")
            .expect("template"),
    );
    let explored = explore(&request, |done| bar.set_position(done));
    bar.finish_and_clear();
    let explored = explored?;
    explored.draw(&out)?;
    println!("{explored}");
    println!("exploration plot: {}", out.display());
    Ok(())
}
