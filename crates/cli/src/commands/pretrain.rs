//! `snn4hrl pretrain`: TRPO on the pre-training task, with outputs in a run directory:
//! `params.json`, `progress.csv`, `checkpoint.json` (after every iteration), `visitation.png`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};

use crate::checkpoint::Checkpoint;
use crate::config::RunParams;
use crate::run_dir::{self, CsvLog, write_atomic};
use crate::{presets, progress, setup};

/// Arguments of `snn4hrl pretrain`.
#[derive(clap::Args)]
pub struct Args {
    /// Preset to start from (`snn4hrl presets` lists them).
    #[arg(long)]
    pub preset: String,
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
    /// Rollouts of the final visitation plot.
    #[arg(long, default_value_t = 100)]
    pub visit_rollouts: usize,
}

/// Runs `snn4hrl pretrain`.
pub fn run(args: Args) -> Result<()> {
    let preset = presets::find(&args.preset)?;
    let mut config = preset.config;
    if let Some(seed) = args.seed {
        config.seed = seed;
    }
    for s in &args.set {
        config.set(s)?;
    }
    let resolved = config.resolve()?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("runs/{}-seed{}", preset.name, config.seed)));
    let threads = setup::threads(args.threads)?;
    let mut trainer = setup::trainer(&resolved, threads)?;
    let dir = run_dir::create(&out, args.force)?;
    let params = RunParams { preset: preset.name.clone(), snn4hrl_version: env!("CARGO_PKG_VERSION").into(), config: config.clone() };
    write_atomic(&dir.join("params.json"), serde_json::to_string_pretty(&params)?.as_bytes())?;
    let mut log = CsvLog::create(&dir.join("progress.csv"), &progress::header(config.num_skills))?;

    eprintln!(
        "pretrain {} (seed {}): {} × {} policy, K = {}, α_H = {}, batch {}, {} iterations, {} threads → {}",
        preset.name,
        config.seed,
        config.integration,
        config.hidden_sizes.iter().map(|h| h.to_string()).collect::<Vec<_>>().join("×"),
        config.num_skills,
        config.mi_bonus_coef,
        config.batch_size,
        config.n_iterations,
        threads,
        dir.display()
    );
    let bar = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new(config.n_iterations as u64);
        b.set_style(
            ProgressStyle::with_template("{bar:30} itr {pos}/{len} | {msg} | {elapsed_precise} ETA {eta}")
                .expect("valid template"),
        );
        Some(b)
    } else {
        None
    };
    let start = Instant::now();
    let n_iter = config.n_iterations as u64;
    while trainer.iteration < n_iter {
        let stats = trainer.iterate();
        let elapsed = start.elapsed().as_secs_f64();
        log.append(&progress::row(&stats, elapsed))?;
        Checkpoint::new(
            &config.robot,
            trainer.policy.spec(),
            trainer.iteration,
            trainer.env_steps,
            &trainer.params,
            trainer.baseline.weights(),
        )
        .save(&dir.join("checkpoint.json"))?;
        let sps = trainer.env_steps as f64 / elapsed;
        let msg = format!(
            "{:.0} steps/s | TrueAvgReturn {:.3} | AvgReturn {:.3} | KL {:.4} | I(Z;C) {:.3}",
            sps, stats.true_average_return, stats.average_return, stats.trpo.mean_kl, stats.mutual_information
        );
        match &bar {
            Some(b) => {
                b.set_position(trainer.iteration);
                b.set_message(msg);
            }
            None => {
                let eta = (n_iter - trainer.iteration) as f64 * elapsed / trainer.iteration as f64;
                eprintln!("itr {:>4}/{} | {msg} | ETA {:.0}s", stats.iteration, n_iter, eta);
            }
        }
    }
    if let Some(b) = bar {
        b.finish();
    }
    eprintln!("training done in {:.1}s; drawing the visitation plot", start.elapsed().as_secs_f64());
    let report = crate::commands::visit::analyse(&dir, args.visit_rollouts, config.max_path_length, threads, &dir.join("visitation.png"))?;
    report.print();
    println!("visitation plot: {}", dir.join("visitation.png").display());
    Ok(())
}
