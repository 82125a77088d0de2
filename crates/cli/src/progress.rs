//! `progress.csv`: one row per iteration, rllab's column names where they exist (SPEC §8).

use snn4hrl_algo::IterationStats;

use crate::config::ExperimentConfig;

/// Which optional columns a run logs.
#[derive(Clone, Copy, Debug)]
pub struct Columns {
    /// Latents of the trained policy (one `TrueAverageReturn_latentZ` column each).
    pub latents: usize,
    /// `AverageApples` and `AverageBombs` (Gather).
    pub objects: bool,
}

impl Columns {
    /// The columns of a run of `config` training a policy with `latents` latents.
    pub fn new(config: &ExperimentConfig, latents: usize) -> Self {
        Columns { latents, objects: config.task == "gather" }
    }

    /// The header.
    pub fn header(&self) -> Vec<String> {
        header(self.latents, self.objects)
    }

    /// The row of one iteration; `elapsed` is wall-clock seconds since the run started.
    pub fn row(&self, s: &IterationStats, elapsed: f64) -> Vec<String> {
        row(s, elapsed, self.objects)
    }
}

fn header(num_skills: usize, objects: bool) -> Vec<String> {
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
    h.extend((0..num_skills).map(|z| format!("TrueAverageReturn_latent{z}")));
    if objects {
        h.extend(["AverageApples", "AverageBombs"].iter().map(|s| s.to_string()));
    }
    h.extend(["EnvSteps", "SampleTime", "UpdateTime", "Time"].iter().map(|s| s.to_string()));
    h
}

fn row(s: &IterationStats, elapsed: f64, objects: bool) -> Vec<String> {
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
    r.extend(s.latent_true_returns.iter().map(|x| f(*x)));
    if objects {
        r.extend(s.average_caught.iter().map(|x| f(*x)));
    }
    r.extend([
        s.env_steps.to_string(),
        format!("{:.3}", s.sample_seconds),
        format!("{:.3}", s.update_seconds),
        format!("{elapsed:.3}"),
    ]);
    r
}
