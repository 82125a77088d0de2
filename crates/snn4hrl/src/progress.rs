//! `progress.csv`: one row per iteration, rllab's column names where they exist (SPEC §8).

use std::collections::BTreeMap;
use std::path::Path;

use snn4hrl_algo::IterationStats;
use snn4hrl_algo::hierarchy::SwitchTime;

use crate::checkpoint::Counters;
use crate::config::ExperimentConfig;
use crate::error::InputError;

/// Which optional columns a run logs.
#[derive(Clone, Copy, Debug)]
pub struct Columns {
    /// Latents of the trained policy (one `TrueAverageReturn_latentZ` column each).
    pub latents: usize,
    /// `AverageApples` and `AverageBombs` (Gather).
    pub objects: bool,
    /// `PosteriorMutualInformation`, the MLP posterior's bound on I(Z; C).
    pub posterior: bool,
    /// `SwitchRate`, the share of a learned termination's manager steps that switch skills.
    pub switches: bool,
}

impl Columns {
    /// The columns of a run of `config` training a policy with `latents` latents.
    pub fn new(config: &ExperimentConfig, latents: usize) -> Self {
        Columns {
            latents,
            objects: config.task == "gather",
            posterior: latents > 0 && config.mi_posterior == "mlp",
            switches: config.switch() == SwitchTime::Learned,
        }
    }

    /// The header.
    pub fn header(&self) -> Vec<String> {
        header(self)
    }

    /// The row of one iteration; `elapsed` is wall-clock seconds since the run started.
    pub fn row(&self, s: &IterationStats, elapsed: f64) -> Vec<String> {
        row(self, s, elapsed)
    }
}

fn header(c: &Columns) -> Vec<String> {
    let mut h: Vec<String> = [
        "Iteration",
        "AverageReturn",
        "TrueAverageReturn",
        "StdReturn",
        "MaxReturn",
        "MinReturn",
        "AverageDiscountedReturn",
        "NumTrajs",
        "SuccessRate",
        "Entropy",
        "Perplexity",
        "ExplainedVariance",
        "LossBefore",
        "LossAfter",
        "MeanKL",
        "dLoss",
        "StepAccepted",
        "Backtracks",
        "VisitedCells",
        "MutualInformation",
        "NonFiniteUpdates",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if c.posterior {
        h.push("PosteriorMutualInformation".into());
    }
    h.extend((0..c.latents).map(|z| format!("TrueAverageReturn_latent{z}")));
    if c.objects {
        h.extend(["AverageApples", "AverageBombs"].iter().map(|s| s.to_string()));
    }
    if c.switches {
        h.push("SwitchRate".into());
    }
    h.extend(["EnvSteps", "SampleTime", "UpdateTime", "Time"].iter().map(|s| s.to_string()));
    h
}

fn row(c: &Columns, s: &IterationStats, elapsed: f64) -> Vec<String> {
    let f = |x: f64| format!("{x}");
    let mut r = vec![
        s.iteration.to_string(),
        f(s.average_return),
        f(s.true_average_return),
        f(s.std_return),
        f(s.max_return),
        f(s.min_return),
        f(s.average_discounted_return),
        s.num_trajs.to_string(),
        f(s.success_rate),
        f(s.entropy),
        f(s.perplexity),
        f(s.explained_variance),
        f(s.trpo.loss_before),
        f(s.trpo.loss_after),
        f(s.trpo.mean_kl),
        f(s.trpo.loss_before - s.trpo.loss_after),
        (s.trpo.accepted as u8).to_string(),
        s.trpo.backtracks.to_string(),
        s.visited_cells.to_string(),
        f(s.mutual_information),
        s.nonfinite_updates.to_string(),
    ];
    if c.posterior {
        r.push(f(s.posterior_mutual_information.unwrap_or(f64::NAN)));
    }
    r.extend(s.latent_true_returns.iter().map(|x| f(*x)));
    if c.objects {
        r.extend(s.average_caught.iter().map(|x| f(*x)));
    }
    if c.switches {
        r.push(f(s.switch_rate.unwrap_or(f64::NAN)));
    }
    r.extend([
        s.env_steps.to_string(),
        format!("{:.3}", s.sample_seconds),
        format!("{:.3}", s.update_seconds),
        format!("{elapsed:.3}"),
    ]);
    r
}

/// The rows of a run's `progress.csv` as a reader should see them.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Reads `csv` (a run directory's `progress.csv`), consistent with the checkpoint beside it:
    /// the checkpoint is read first and the rows are cut to its iteration. A run in progress
    /// appends an iteration's row before it rewrites the checkpoint, and every row after the
    /// checkpoint's is dropped on resume, so a reader sees the checkpoint's iterations and no
    /// row past them, never a torn last line. Without a checkpoint (a run killed before its
    /// first, or a bare CSV) every complete row counts.
    pub fn read(csv: &Path) -> Result<Self, InputError> {
        let committed = Counters::read(&csv.with_file_name("checkpoint.json"))?
            .map(|c| usize::try_from(c.iterations_done).unwrap_or(usize::MAX));
        let text =
            std::fs::read_to_string(csv).map_err(|e| InputError::new(format!("cannot read {}: {e}", csv.display())))?;
        let mut lines = text.split_inclusive('\n').filter(|l| l.ends_with('\n'));
        let header: Vec<String> = match lines.next() {
            Some(h) => h.trim_end().split(',').map(str::to_string).collect(),
            None => return Err(InputError::new(format!("{} has no header", csv.display()))),
        };
        let rows = lines
            .take(committed.unwrap_or(usize::MAX))
            .map(|l| l.trim_end().split(',').map(str::to_string).collect::<Vec<_>>())
            .filter(|r: &Vec<String>| r.len() == header.len())
            .collect();
        Ok(Table { header, rows })
    }

    /// The column `key` as numbers.
    pub fn column(&self, key: &str, csv: &Path) -> Result<Vec<f64>, InputError> {
        let i = self.header.iter().position(|h| h == key).ok_or_else(|| {
            InputError::new(format!("{} has no column `{key}` (it has: {})", csv.display(), self.header.join(", ")))
        })?;
        self.rows
            .iter()
            .map(|r| {
                r[i].parse::<f64>().map_err(|_| InputError::new(format!("{}: bad value in `{key}`", csv.display())))
            })
            .collect()
    }

    /// The last row as (column → value), skipping cells that are not numbers.
    pub fn last(&self) -> Option<BTreeMap<String, f64>> {
        let last = self.rows.last()?;
        Some(self.header.iter().zip(last).filter_map(|(h, v)| Some((h.clone(), v.parse().ok()?))).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reader_sees_the_rows_of_the_checkpoint_and_no_torn_line() {
        let d = std::env::temp_dir().join(format!("snn4hrl-progress-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let csv = d.join("progress.csv");
        // Rows 1–3 complete, a torn fourth; the checkpoint is at iteration 2 (row 3 was appended,
        // its checkpoint not yet written).
        std::fs::write(&csv, "Iteration,EnvSteps\n1,10\n2,20\n3,30\n4,4").unwrap();
        std::fs::write(d.join("checkpoint.json"), r#"{"iterations_done": 2}"#).unwrap();
        let t = Table::read(&csv).unwrap();
        assert_eq!(t.column("EnvSteps", &csv).unwrap(), vec![10.0, 20.0]);
        assert_eq!(t.last().unwrap()["Iteration"], 2.0);
        // Without a checkpoint: every complete row, the torn one left out.
        std::fs::remove_file(d.join("checkpoint.json")).unwrap();
        assert_eq!(Table::read(&csv).unwrap().column("Iteration", &csv).unwrap(), vec![1.0, 2.0, 3.0]);
        assert!(Table::read(&csv).unwrap().column("Nope", &csv).unwrap_err().to_string().contains("no column `Nope`"));
        let _ = std::fs::remove_dir_all(&d);
    }
}
