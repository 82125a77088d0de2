//! `snn4hrl compare RUN... --against RUN... [--key K] [--spread]`: whether the first runs do
//! better than the second (or, with `--spread`, vary less), decided as the experiments' claims
//! are ([`snn4hrl::experiments::claims`], [`snn4hrl::decide`]): on the final value and on the area under the curve,
//! the difference with a bootstrap 95 % interval, the Mann–Whitney p over runs, and the verdict.
//!
//! Each RUN is a run directory (it holds `progress.csv`) or a directory whose subdirectories are
//! runs; the shell's globs name a curve's runs (`…/snn*-seed*`).

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl::curves::runs;
use snn4hrl::decide::{Relation, p_text};
use snn4hrl::error::InputError;
use snn4hrl::experiments::claims::{decide_both, measures};

/// Arguments of `snn4hrl compare`.
#[derive(clap::Args)]
pub struct Args {
    /// The first curve's runs.
    #[arg(required = true)]
    pub first: Vec<PathBuf>,
    /// The second curve's runs.
    #[arg(long, required = true, num_args = 1..)]
    pub against: Vec<PathBuf>,
    /// The progress.csv column compared.
    #[arg(long, default_value = "AverageReturn")]
    pub key: String,
    /// Claim that the first varies less over its runs (standard deviations) instead of being higher.
    #[arg(long)]
    pub spread: bool,
}

/// Every run's (final, area) of `key` under `dirs`.
fn measured(dirs: &[PathBuf], key: &str) -> Result<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for d in dirs {
        for csv in runs(d)? {
            out.push(measures(&csv, key)?);
        }
    }
    Ok(out)
}

/// Runs `snn4hrl compare`.
pub fn run(args: Args) -> Result<()> {
    let (a, b) = (measured(&args.first, &args.key)?, measured(&args.against, &args.key)?);
    if a.len() < 2 || b.len() < 2 {
        return Err(InputError::new(format!(
            "compare needs at least two runs on each side (got {} and {})",
            a.len(),
            b.len()
        ))
        .into());
    }
    let (relation, statistic, claim) = if args.spread {
        (Relation::LowerSpread, "std", "the first varies less")
    } else {
        (Relation::Higher, "mean", "the first is higher")
    };
    println!("{}: {} runs against {} runs; claim: {claim}", args.key, a.len(), b.len());
    println!(
        "{:<14} {:>10} {:>10} {:>10}  {:<22} {:>7}  verdict",
        "measure", "first", "second", "difference", "95 % interval", "p"
    );
    for (measure, d) in decide_both(relation, &a, &b) {
        let interval = format!("[{:+.4}, {:+.4}]", d.interval.low, d.interval.high);
        println!(
            "{:<14} {:>10.4} {:>10.4} {:>+10.4}  {interval:<22} {:>7}  {}",
            format!("{measure} ({statistic})"),
            d.a,
            d.b,
            d.difference,
            p_text(d.p),
            d.verdict.name()
        );
    }
    Ok(())
}
