//! `snn4hrl visit`: the paper's visitation plot (Figures 2–3) of a trained policy and a table
//! per latent ([`snn4hrl::visit`]); for a transition run, its practice both ways
//! ([`snn4hrl::transition_practice`]).

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl::error::InputError;
use snn4hrl::resources;
use snn4hrl::transition_practice::{self, is_transition_run};
use snn4hrl::visit::{analyse, lock_for_output};

/// Arguments of `snn4hrl visit`.
#[derive(clap::Args)]
pub struct Args {
    /// A run directory written by `snn4hrl pretrain`, or a Multi-policy skill set
    /// (`snn4hrl multipolicy`): then every member's rollouts, coloured by member. A transition
    /// run (`snn4hrl transition`): its practice rolled out with the transition and with the next
    /// skill at once, compared (also `STEM-next-skill.png` and `STEM-practice.csv` beside `--out`'s `STEM.png`).
    pub run_dir: PathBuf,
    /// Number of rollouts.
    #[arg(long, default_value_t = 100)]
    pub rollouts: usize,
    /// Steps per rollout (robot steps of a transition run's practice).
    #[arg(long, default_value_t = 500)]
    pub steps: usize,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output PNG (default: RUN_DIR/visitation.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `snn4hrl visit`.
pub fn run(args: Args) -> Result<()> {
    if args.rollouts == 0 || args.steps == 0 {
        return Err(InputError::new("--rollouts and --steps must be ≥ 1").into());
    }
    let out = args.out.clone().unwrap_or_else(|| args.run_dir.join("visitation.png"));
    // A run or a skill set may be writing its directory: like every writer, `visit` holds the
    // directory's lock while its plot goes there (a plot written elsewhere only reads it).
    let _lock = lock_for_output(&args.run_dir, &out)?;
    let threads = resources::threads(args.threads)?;
    if is_transition_run(&args.run_dir)? {
        let comparison = transition_practice::compare(&args.run_dir, args.rollouts, args.steps, threads, &out)?;
        print!("{comparison}");
        return Ok(());
    }
    let report = analyse(&args.run_dir, args.rollouts, args.steps, threads, &out)?;
    print!("{report}");
    println!("visitation plot: {}", out.display());
    Ok(())
}
