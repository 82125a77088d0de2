//! `snn4hrl multipolicy`: the Multi-policy baseline's skills (paper §6.4): K flat policies trained
//! independently on the pre-training task (seeds S, S + 10, …; `--seed 10` as the released code), recorded as
//! one skill set (`DIR/skillset.json`) that `snn4hrl hier --skills DIR` accepts
//! ([`snn4hrl::train::multipolicy`]). Members already finished are kept; an interrupted member
//! is resumed.

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl::error::InputError;
use snn4hrl::resources;
use snn4hrl::train::multipolicy::{DEFAULT_FIRST_SEED, SkillSet, State};

use crate::commands::training::{announce, drive, finish, options};

/// Arguments of `snn4hrl multipolicy`.
#[derive(clap::Args)]
pub struct Args {
    /// A flat pre-training preset (e.g. swimmer-trpo).
    #[arg(long, default_value = "swimmer-trpo")]
    pub preset: String,
    /// Number of policies K.
    #[arg(long, default_value_t = 6)]
    pub k: usize,
    /// Seed of the first policy; policy i gets SEED + 10 i (the released code: 10, 20, …).
    /// Sets with first seeds 10, 70, 130, … of six policies have disjoint seeds.
    #[arg(long, default_value_t = DEFAULT_FIRST_SEED)]
    pub seed: u64,
    /// Override a configuration value of every member (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// The skill-set directory (members go to DIR/policy0 … DIR/policy{K-1}).
    #[arg(long)]
    pub out: PathBuf,
    /// Rollouts of each member's final visitation plot.
    #[arg(long, default_value_t = 100)]
    pub visit_rollouts: usize,
}

/// Runs `snn4hrl multipolicy`.
pub fn run(args: Args) -> Result<()> {
    if args.k == 0 {
        return Err(InputError::new("--k must be ≥ 1").into());
    }
    resources::threads(args.threads)?;
    let set = SkillSet::open(&args.preset, args.k, args.seed, &args.set, &args.out)?;
    // A member stopped by a signal is continued by running this same command again.
    let sets: String = args.set.iter().map(|s| format!(" --set {s}")).collect();
    let again = format!(
        "snn4hrl multipolicy --preset {} --k {} --seed {}{sets} --out {}",
        set.preset(),
        args.k,
        args.seed,
        args.out.display()
    );
    let mut options = options(args.threads, args.visit_rollouts);
    options.resume_hint = Some(again);
    for (i, member) in set.members().iter().enumerate() {
        let (name, seed) = (&member.name, member.seed);
        match member.state {
            State::Finished => {
                eprintln!("multipolicy: {name} (seed {seed}) already trained");
                continue;
            }
            State::Partial => eprintln!("multipolicy: resuming {name} (seed {seed})"),
            State::Fresh => eprintln!("multipolicy: training {name} (seed {seed}), {}/{}", i + 1, args.k),
        }
        let mut run = set.run(member, &options)?;
        announce(&run);
        drive(&mut run)?;
        finish(&mut run)?;
    }
    let path = set.finish()?;
    println!("Multi-policy skill set of {} policies: {}", args.k, path.display());
    Ok(())
}
