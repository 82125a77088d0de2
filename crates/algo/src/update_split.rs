//! Where the seconds of one TRPO update go, stage by stage (what `snn4hrl bench` prints).
//!
//! The stages, in the trainer's order: the MI bonus; advantages (baseline prediction, GAE,
//! discounted returns, normalisation); the objective's set-up (the MLP inputs and the forward
//! pass at `θ₀`); the baseline fit; then TRPO's own gradient, search direction (conjugate
//! gradient over Fisher-vector products) and line search. Timing never changes a number.

use std::time::Instant;

/// Seconds per stage of one update (or the sum over several).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateSplit {
    /// `α_H · log p̂(z | c)` added to the rewards.
    pub bonus: f64,
    /// Baseline prediction, GAE, discounted returns, normalisation.
    pub advantages: f64,
    /// MLP inputs and the forward pass at the old parameters.
    pub objective: f64,
    /// The ridge fit of the linear baseline.
    pub baseline_fit: f64,
    /// `∇L(θ₀)`.
    pub gradient: f64,
    /// Conjugate gradient: the Fisher-vector products and the vector updates.
    pub direction: f64,
    /// Backtracking: a loss and a KL per candidate.
    pub line_search: f64,
    /// Fisher-vector products run.
    pub fisher_products: usize,
    /// Candidates evaluated by the line search.
    pub line_search_evaluations: usize,
}

impl UpdateSplit {
    /// The seconds of every stage together.
    pub fn total(&self) -> f64 {
        self.bonus
            + self.advantages
            + self.objective
            + self.baseline_fit
            + self.gradient
            + self.direction
            + self.line_search
    }

    /// Adds `other`'s seconds and counts to these.
    pub fn add(&mut self, other: &UpdateSplit) {
        self.bonus += other.bonus;
        self.advantages += other.advantages;
        self.objective += other.objective;
        self.baseline_fit += other.baseline_fit;
        self.gradient += other.gradient;
        self.direction += other.direction;
        self.line_search += other.line_search;
        self.fisher_products += other.fisher_products;
        self.line_search_evaluations += other.line_search_evaluations;
    }

    /// The mean over `n` iterations of which these are the sums (counts rounded to the nearest).
    pub fn per_iteration(&self, n: usize) -> UpdateSplit {
        let (f, k) = (n.max(1) as f64, n.max(1));
        UpdateSplit {
            bonus: self.bonus / f,
            advantages: self.advantages / f,
            objective: self.objective / f,
            baseline_fit: self.baseline_fit / f,
            gradient: self.gradient / f,
            direction: self.direction / f,
            line_search: self.line_search / f,
            fisher_products: (self.fisher_products + k / 2) / k,
            line_search_evaluations: (self.line_search_evaluations + k / 2) / k,
        }
    }

    /// The stages as (name, seconds), in the trainer's order.
    pub fn stages(&self) -> [(&'static str, f64); 7] {
        [
            ("bonus", self.bonus),
            ("advantages", self.advantages),
            ("objective", self.objective),
            ("baseline fit", self.baseline_fit),
            ("gradient", self.gradient),
            ("direction", self.direction),
            ("line search", self.line_search),
        ]
    }
}

/// Seconds since `start`, and restarts it.
pub(crate) fn lap(start: &mut Instant) -> f64 {
    let now = Instant::now();
    let s = now.duration_since(*start).as_secs_f64();
    *start = now;
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn total_and_add_cover_every_stage() {
        // Stage i holds 2^i seconds, so the total 127 shows each stage counted exactly once.
        let s = UpdateSplit {
            bonus: 1.0,
            advantages: 2.0,
            objective: 4.0,
            baseline_fit: 8.0,
            gradient: 16.0,
            direction: 32.0,
            line_search: 64.0,
            fisher_products: 10,
            line_search_evaluations: 1,
        };
        assert_eq!(s.total(), 127.0);
        assert_eq!(s.stages().iter().map(|(_, v)| v).sum::<f64>(), 127.0);
        let mut sum = UpdateSplit::default();
        sum.add(&s);
        sum.add(&s);
        assert_eq!(sum.total(), 254.0);
        assert_eq!((sum.fisher_products, sum.line_search_evaluations), (20, 2));
        // The mean of two equal iterations is one of them.
        assert_eq!(sum.per_iteration(2), s);
    }
}
