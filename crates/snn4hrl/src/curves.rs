//! Learning curves from `progress.csv` files: mean ± one standard deviation over the runs of
//! each variant (`snn4hrl plot`, the experiments' figures).
//!
//! A variant is either one run directory (it holds `progress.csv`) or a directory whose
//! subdirectories are runs of the same variant (seeds). Runs of a variant are aligned by
//! iteration and cut to the shortest.

use std::path::{Path, PathBuf};

use crate::error::InputError;
use crate::plot::Curve;
use crate::progress::Table;

/// One column of a progress.csv, cut to its run's checkpoint.
fn column(csv: &Path, key: &str) -> Result<Vec<f64>, InputError> {
    Table::read(csv)?.column(key, csv)
}

/// The progress.csv files of the runs of a variant directory.
pub fn runs(dir: &Path) -> Result<Vec<PathBuf>, InputError> {
    if dir.join("progress.csv").exists() {
        return Ok(vec![dir.join("progress.csv")]);
    }
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| InputError::new(format!("cannot read {}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path().join("progress.csv")))
        .filter(|p| p.exists())
        .collect();
    found.sort();
    if found.is_empty() {
        return Err(InputError::new(format!(
            "{} holds no progress.csv (neither itself nor its subdirectories)",
            dir.display()
        )));
    }
    Ok(found)
}

/// The mean ± std curve of `key` over the runs whose progress.csv files are `csvs` against
/// `x_key`, aligned by iteration and cut to the shortest run.
pub fn curve(label: &str, csvs: &[PathBuf], key: &str, x_key: &str) -> Result<Curve, InputError> {
    let ys: Vec<Vec<f64>> = csvs.iter().map(|c| column(c, key)).collect::<Result<_, _>>()?;
    let xs = match csvs.first() {
        Some(c) => column(c, x_key)?,
        None => return Err(InputError::new(format!("{label}: no runs"))),
    };
    let len = ys.iter().map(|y| y.len()).min().unwrap_or(0).min(xs.len());
    if len == 0 {
        return Err(InputError::new(format!("{label}: no rows to plot")));
    }
    let (mut mean, mut std) = (vec![0.0; len], vec![0.0; len]);
    for i in 0..len {
        let v: Vec<f64> = ys.iter().map(|y| y[i]).collect();
        (mean[i], std[i]) = (crate::stats::mean(&v), crate::stats::std(&v));
    }
    let runs = if ys.len() == 1 { "1 run".to_string() } else { format!("{} runs", ys.len()) };
    Ok(Curve { label: format!("{label} ({runs})"), x: xs[..len].to_vec(), mean, std })
}

/// The progress.csv column behind `--x steps|iterations`.
pub fn x_column(x: &str) -> Result<&'static str, InputError> {
    match x {
        "steps" => Ok("EnvSteps"),
        "iterations" => Ok("Iteration"),
        other => Err(InputError::new(format!("--x must be `steps` or `iterations`, not `{other}`"))),
    }
}
