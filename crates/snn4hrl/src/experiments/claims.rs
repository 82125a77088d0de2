//! The paper's claims about an experiment's learning curves, decided over its runs.
//!
//! Each claim compares two curves of one figure, run by run, on two measures: the final value
//! (the last iteration) and the area under the curve (the run's mean over its iterations, which
//! is its area per robot step, since every iteration has the same batch). For each it gives the
//! difference of the means with a bootstrap 95 % interval and the Mann–Whitney p-value over the
//! runs ([`crate::stats`]); a claim about spread compares the standard deviations instead, its
//! rank test taken on the runs' distances from their curve's median.
//!
//! The verdict on a measure: **reproduced** when the interval lies wholly on the claimed side of
//! zero and p < [`SIGNIFICANCE`]; **contradicted** when it lies wholly on the other side and
//! p < [`SIGNIFICANCE`]; **undecided** otherwise.

use std::fmt::Write as _;
use std::path::Path;

use super::plan::{Plan, Status};
use super::{Claim, Experiment, Figure, Relation};
use crate::progress::Table;
use crate::stats::{self, Interval};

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
    /// The statistic of the first curve's runs (mean, or std for a spread claim).
    pub a: f64,
    /// The same of the second curve's.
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

/// (final value, mean over iterations) of `key` in a run's progress.csv (as far as its
/// checkpoint).
pub fn measures(csv: &Path, key: &str) -> anyhow::Result<(f64, f64)> {
    let v = Table::read(csv)?.column(key, csv)?;
    let last = *v.last().ok_or_else(|| anyhow::anyhow!("{} has no rows", csv.display()))?;
    Ok((last, stats::mean(&v)))
}

/// The finished runs' (final, area) of the curve `label` of the figure `figure`.
fn curve_measures(experiment: &Experiment, plan: &Plan, figure: &str, label: &str) -> anyhow::Result<Vec<(f64, f64)>> {
    let (key, runs) = experiment
        .figures
        .iter()
        .find_map(|f| match f {
            Figure::Curves { name, key, variants } if name == figure => {
                variants.iter().find(|v| v.label == label).map(|v| (key, &v.runs))
            }
            _ => None,
        })
        .ok_or_else(|| anyhow::anyhow!("{}: no curve `{label}` in a figure `{figure}`", experiment.name))?;
    runs.iter()
        .filter_map(|id| plan.get(id).filter(|p| p.status == Status::Finished))
        .map(|p| measures(&p.dir.join("progress.csv"), key))
        .collect()
}

/// The claim `relation` of the runs `a` against the runs `b` on both measures (final, area),
/// each run given by its (final, area) (see [`measures`]); both non-empty.
pub fn decide_both(relation: Relation, a: &[(f64, f64)], b: &[(f64, f64)]) -> [(&'static str, Decision); 2] {
    let finals = |r: &[(f64, f64)]| -> Vec<f64> { r.iter().map(|x| x.0).collect() };
    let areas = |r: &[(f64, f64)]| -> Vec<f64> { r.iter().map(|x| x.1).collect() };
    [("final", decide(relation, &finals(a), &finals(b))), ("area", decide(relation, &areas(a), &areas(b)))]
}

/// A p-value for the tables: four decimals, or two significant digits below 0.001.
pub fn p_text(p: f64) -> String {
    if p < 1e-3 { format!("{p:.1e}") } else { format!("{p:.4}") }
}

fn interval(i: Interval) -> String {
    format!("[{:+.3}, {:+.3}]", i.low, i.high)
}

/// The claim table of `experiment` in markdown (empty when it states none).
pub fn table(experiment: &Experiment, plan: &Plan) -> anyhow::Result<String> {
    if experiment.claims.is_empty() {
        return Ok(String::new());
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## The paper's claims, decided over runs\n\nDifference of the first curve's runs against the second's, a bootstrap 95 % interval of it and a Mann–Whitney p over runs; reproduced when the interval lies on the claimed side of zero and p < {SIGNIFICANCE}, contradicted when on the other side and p < {SIGNIFICANCE}, undecided otherwise. The area is the run's mean over its iterations.\n"
    );
    let _ = writeln!(s, "| claim | measure | first | second | difference [95 % interval] | p | verdict |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for Claim { text, figure, a, b, relation } in &experiment.claims {
        let (ra, rb) = (curve_measures(experiment, plan, figure, a)?, curve_measures(experiment, plan, figure, b)?);
        if ra.is_empty() || rb.is_empty() {
            let _ = writeln!(s, "| {text} | — | {a} | {b} | no finished runs yet | — | — |");
            continue;
        }
        let what = match relation {
            Relation::Higher => "mean",
            Relation::LowerSpread => "std",
        };
        for (measure, d) in decide_both(*relation, &ra, &rb) {
            let _ = writeln!(
                s,
                "| {text} | {measure} ({what}) | {a}: {:.4} ({} runs) | {b}: {:.4} ({} runs) | {:+.4} {} | {} | **{}** |",
                d.a,
                ra.len(),
                d.b,
                rb.len(),
                d.difference,
                interval(d.interval),
                p_text(d.p),
                d.verdict.name()
            );
        }
    }
    Ok(s)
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
