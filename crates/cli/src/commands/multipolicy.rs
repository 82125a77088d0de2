//! `snn4hrl multipolicy`: the Multi-policy baseline's skills (paper §6.4): K flat policies trained
//! independently on the pre-training task (seeds 10, 20, …, as the released code), recorded as
//! one skill set (`DIR/skillset.json`) that `snn4hrl hier --skills DIR` accepts. Members already
//! finished are kept; an interrupted member is resumed.

use std::path::PathBuf;

use anyhow::Result;

use crate::checkpoint::Counters;
use crate::commands::pretrain::{self, Mode};
use crate::config::RunParams;
use crate::error::InputError;
use crate::lock::DirLock;
use crate::presets;
use crate::resources;
use crate::run_dir::write_atomic;
use crate::skills::{SKILLSET_FORMAT, SkillSetFile};
use crate::stop::Stopped;

/// Arguments of `snn4hrl multipolicy`.
#[derive(clap::Args)]
pub struct Args {
    /// A flat pre-training preset (e.g. swimmer-trpo).
    #[arg(long, default_value = "swimmer-trpo")]
    pub preset: String,
    /// Number of policies K.
    #[arg(long, default_value_t = 6)]
    pub k: usize,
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
    let preset = presets::find(&args.preset)?;
    if preset.config.integration != "none" || preset.config.task != "pretrain" {
        return Err(InputError::new(format!(
            "{} is not a flat pre-training preset (use e.g. swimmer-trpo)",
            preset.name
        ))
        .into());
    }
    let mut probe = preset.config.clone();
    for s in &args.set {
        probe.set(s)?;
    }
    probe.resolve()?;
    resources::threads(args.threads)?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| InputError::new(format!("cannot create {}: {e}", args.out.display())))?;
    let _lock = DirLock::take(&args.out, "skill-set directory")?;
    // A member stopped by a signal is continued by running this same command again.
    let again = || {
        let sets: String = args.set.iter().map(|s| format!(" --set {s}")).collect();
        format!("snn4hrl multipolicy --preset {} --k {}{sets} --out {}", preset.name, args.k, args.out.display())
    };
    let continue_with_this_command = |e: anyhow::Error| match e.downcast::<Stopped>() {
        Ok(stopped) => Stopped { resume: again(), ..stopped }.into(),
        Err(e) => e,
    };
    let mut runs = Vec::new();
    for i in 0..args.k {
        let name = format!("policy{i}");
        let dir = args.out.join(&name);
        let seed = 10 * (i as u64 + 1);
        let finished = RunParams::load(&dir).ok().and_then(|p| {
            let c = Counters::read(&dir.join("checkpoint.json")).ok()??;
            Some(c.iterations_done >= p.config.n_iterations as u64)
        });
        match finished {
            Some(true) => eprintln!("multipolicy: {name} (seed {seed}) already trained"),
            Some(false) | None if dir.join("params.json").exists() => {
                eprintln!("multipolicy: resuming {name} (seed {seed})");
                pretrain::run(pretrain::Args::resume(dir.clone(), args.threads, args.visit_rollouts), Mode::Pretrain)
                    .map_err(continue_with_this_command)?;
            }
            _ => {
                eprintln!("multipolicy: training {name} (seed {seed}), {}/{}", i + 1, args.k);
                pretrain::run(
                    pretrain::Args::fresh(
                        &preset.name,
                        seed,
                        args.set.clone(),
                        dir.clone(),
                        args.threads,
                        args.visit_rollouts,
                    ),
                    Mode::Pretrain,
                )
                .map_err(continue_with_this_command)?;
            }
        }
        runs.push(name);
    }
    let file = SkillSetFile { format: SKILLSET_FORMAT.into(), version: 1, robot: preset.config.robot.clone(), runs };
    write_atomic(&args.out.join("skillset.json"), serde_json::to_string_pretty(&file)?.as_bytes())?;
    println!("Multi-policy skill set of {} policies: {}", args.k, args.out.join("skillset.json").display());
    Ok(())
}
