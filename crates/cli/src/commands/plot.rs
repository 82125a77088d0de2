//! `snn4hrl plot DIR... [--key AverageReturn] [--x steps|iterations]`: learning curves from
//! `progress.csv` files, mean ± one standard deviation over the runs of each variant, written as
//! PNG and SVG.
//!
//! Each DIR is a variant: either one run directory (it holds `progress.csv`) or a directory whose
//! subdirectories are runs of the same variant (seeds). Runs of a variant are aligned by
//! iteration and cut to the shortest.

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl::curves::{curve, runs, x_column};
use snn4hrl::plot::learning_curves;

/// Arguments of `snn4hrl plot`.
#[derive(clap::Args)]
pub struct Args {
    /// Variant directories (a run, or a directory of runs).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// The progress.csv column to plot.
    #[arg(long, default_value = "AverageReturn")]
    pub key: String,
    /// The x axis: `steps` (EnvSteps, robot steps) or `iterations`.
    #[arg(long, default_value = "steps")]
    pub x: String,
    /// Output path without extension (default: plot-KEY); writes .png and .svg.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `snn4hrl plot`.
pub fn run(args: Args) -> Result<()> {
    let x_key = x_column(&args.x)?;
    let mut curves = Vec::new();
    for dir in &args.dirs {
        let csvs = runs(dir)?;
        let name =
            dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| dir.display().to_string());
        let c = curve(&name, &csvs, &args.key, x_key)?;
        let last = c.mean.len() - 1;
        println!(
            "{name}: {} run(s), {} points, final {} = {:.4} ± {:.4}",
            csvs.len(),
            last + 1,
            args.key,
            c.mean[last],
            c.std[last]
        );
        curves.push(c);
    }
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("plot-{}", args.key)));
    let x_label = if x_key == "EnvSteps" { "robot steps" } else { "iteration" };
    let (png, svg) = learning_curves(&out, &args.key, x_label, &curves)?;
    println!("plots: {} {}", png.display(), svg.display());
    Ok(())
}
