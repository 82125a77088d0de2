//! Deciding a claim that one group of runs (or SNNs) beats another: the difference of a
//! statistic with its bootstrap 95 % interval, a Mann–Whitney p-value, and the verdict.
//!
//! The verdict: **reproduced** when the interval lies wholly on the claimed side of zero and
//! p < [`SIGNIFICANCE`]; **contradicted** when it lies wholly on the other side and
//! p < [`SIGNIFICANCE`]; **undecided** otherwise. A claim about spread compares standard
//! deviations, its rank test taken on the values' distances from their group's median.

use crate::stats::{self, Interval};

/// What a claim says of its first group against its second.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relation {
    /// The first is higher (its values' mean).
    Higher,
    /// The first varies less (its values' standard deviation).
    LowerSpread,
}

/// The p-value under which a difference counts.
pub const SIGNIFICANCE: f64 = 0.05;

/// What the runs say of a claim on one measure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The difference is on the claimed side.
    Reproduced,
    /// The difference is on the other side.
    Contradicted,
    /// Neither.
    Undecided,
}

impl Verdict {
    /// Its word in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Contradicted => "contradicted",
            Verdict::Undecided => "undecided",
        }
    }
}

/// A claim measured on one measure.
#[derive(Clone, Debug, PartialEq)]
pub struct Decision {
    /// The statistic of the first group (mean, or std for a spread claim).
    pub a: f64,
    /// The same of the second group.
    pub b: f64,
    /// `a − b`.
    pub difference: f64,
    /// Its bootstrap 95 % interval.
    pub interval: Interval,
    /// The Mann–Whitney p-value.
    pub p: f64,
    /// What it says.
    pub verdict: Verdict,
}

/// Decides `relation` between the runs' values `a` and `b` (both non-empty).
pub fn decide(relation: Relation, a: &[f64], b: &[f64]) -> Decision {
    let higher = relation == Relation::Higher;
    let statistic: fn(&[f64]) -> f64 = if higher { stats::mean } else { stats::std };
    let test = if higher {
        stats::mann_whitney(a, b)
    } else {
        stats::mann_whitney(&stats::deviations_from_median(a), &stats::deviations_from_median(b))
    };
    // A higher curve lies above the other; a lower spread below it.
    let claimed_above = higher;
    let interval = stats::bootstrap_difference(a, b, statistic);
    let verdict = match interval.side_of_zero() {
        Some(above) if test.p < SIGNIFICANCE && above == claimed_above => Verdict::Reproduced,
        Some(_) if test.p < SIGNIFICANCE => Verdict::Contradicted,
        _ => Verdict::Undecided,
    };
    let (sa, sb) = (statistic(a), statistic(b));
    Decision { a: sa, b: sb, difference: sa - sb, interval, p: test.p, verdict }
}

/// A p-value for the tables: four decimals, or two significant digits below 0.001.
pub fn p_text(p: f64) -> String {
    if p < 1e-3 { format!("{p:.1e}") } else { format!("{p:.4}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clear_difference_is_reproduced_or_contradicted_and_a_small_sample_is_undecided() {
        let high = [0.8, 0.9, 1.0, 0.85, 0.95, 0.9, 0.8, 1.0, 0.9, 0.85];
        let low = [0.1, 0.0, 0.2, 0.05, 0.15, 0.1, 0.0, 0.1, 0.2, 0.05];
        assert_eq!(decide(Relation::Higher, &high, &low).verdict, Verdict::Reproduced);
        assert_eq!(decide(Relation::Higher, &low, &high).verdict, Verdict::Contradicted);
        // Two runs against two cannot reach p < 0.05 (the smallest two-sided p is 1/3).
        let d = decide(Relation::Higher, &high[..2], &low[..2]);
        assert_eq!(d.verdict, Verdict::Undecided);
        assert!((d.p - 1.0 / 3.0).abs() < 1e-12, "{d:?}");
        // Equal curves.
        assert_eq!(decide(Relation::Higher, &high, &high).verdict, Verdict::Undecided);
        // Spread: the tight curve is the lower.
        let wide = [0.0, 1.0, 0.1, 0.9, 0.2, 0.8, 0.0, 1.0, 0.1, 0.9];
        let tight = [0.5, 0.52, 0.48, 0.5, 0.51, 0.49, 0.5, 0.5, 0.52, 0.48];
        let d = decide(Relation::LowerSpread, &tight, &wide);
        assert_eq!(d.verdict, Verdict::Reproduced, "{d:?}");
        assert!(d.difference < 0.0 && d.a < d.b);
    }
}
