//! `progress.csv`: one row per iteration, rllab's column names where they exist (SPEC §8).

use snn4hrl_algo::IterationStats;

/// The header for a policy with `num_skills` latents.
pub fn header(num_skills: usize) -> Vec<String> {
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
    h.extend(["EnvSteps", "SampleTime", "UpdateTime", "Time"].iter().map(|s| s.to_string()));
    h
}

/// The row of one iteration; `elapsed` is wall-clock seconds since the run started.
pub fn row(s: &IterationStats, elapsed: f64) -> Vec<String> {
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
    r.extend([s.env_steps.to_string(), format!("{:.3}", s.sample_seconds), format!("{:.3}", s.update_seconds), format!("{elapsed:.3}")]);
    r
}
