//! The paper's claims about an experiment's learning curves, decided over its runs.
//!
//! Each claim compares two curves of one figure, run by run, on two measures: the final value
//! (the last iteration) and the area under the curve (the run's mean over its iterations, which
//! is its area per robot step, since every iteration has the same batch). For each it gives the
//! difference of the means with a bootstrap 95 % interval and the Mann–Whitney p-value over the
//! runs ([`crate::stats`]); a claim about spread compares the standard deviations instead, its
//! rank test taken on the runs' distances from their curve's median.
//!
//! The verdict on a measure is [`crate::decide`]'s.

use std::fmt::Write as _;
use std::path::Path;

use super::plan::{Plan, Status};
use super::{Claim, Experiment, Figure};
use crate::decide::{Decision, Relation, SIGNIFICANCE, decide, p_text};
use crate::progress::Table;
use crate::stats::{self, Interval};

/// (final value, mean over iterations) of `key` in a run's progress.csv (as far as its
/// checkpoint).
pub fn measures(csv: &Path, key: &str) -> anyhow::Result<Measures> {
    let v = Table::read(csv)?.column(key, csv)?;
    let last = *v.last().ok_or_else(|| anyhow::anyhow!("{} has no rows", csv.display()))?;
    Ok((last, stats::mean(&v)))
}

/// The finished runs' (final, area) of the curve `label` of the figure `figure`.
fn curve_measures(experiment: &Experiment, plan: &Plan, figure: &str, label: &str) -> anyhow::Result<Vec<Measures>> {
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
pub fn decide_both(relation: Relation, a: &[Measures], b: &[Measures]) -> [(&'static str, Decision); 2] {
    MEASURES.map(|(name, pick)| (name, decide(relation, &pick(a), &pick(b))))
}

/// A run's (final value, area under the curve).
pub type Measures = (f64, f64);

/// What picks one measure out of every run's [`Measures`].
type Pick = fn(&[Measures]) -> Vec<f64>;

/// The two measures by name.
const MEASURES: [(&str, Pick); 2] =
    [("final", |r| r.iter().map(|x| x.0).collect()), ("area", |r| r.iter().map(|x| x.1).collect())];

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
        "## {}, decided over runs\n\nDifference of the first curve's runs against the second's, a bootstrap 95 % interval of it and a Mann–Whitney p over runs; reproduced when the interval lies on the claimed side of zero and p < {SIGNIFICANCE}, contradicted when on the other side and p < {SIGNIFICANCE}, undecided otherwise. The area is the run's mean over its iterations.\n",
        if experiment.claim.is_some() {
            "The paper's claims"
        } else {
            "This project's questions (the paper makes no claim here)"
        }
    );
    if experiment.claims.iter().any(|c| c.relation.is_none()) {
        let _ = writeln!(
            s,
            "A claim that curves differ gives the Kruskal–Wallis H over their runs and its p from {} random reassignments of the runs to the curves: reproduced when p < {SIGNIFICANCE}, undecided otherwise.\n",
            stats::PERMUTATIONS
        );
    }
    let _ = writeln!(s, "| claim | measure | first | second | difference [95 % interval] | p | verdict |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for Claim { text, figure, curves, relation } in &experiment.claims {
        let Some(relation) = relation else {
            groups_row(&mut s, experiment, plan, text, figure, curves)?;
            continue;
        };
        let (a, b) = (&curves[0], &curves[1]);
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
                "| {text} ({figure}) | {measure} ({what}) | {a}: {:.4} ({} runs) | {b}: {:.4} ({} runs) | {:+.4} {} | {} | **{}** |",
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

/// The rows of a claim that `curves` differ: Kruskal–Wallis over their runs, on each measure;
/// reproduced when p < [`SIGNIFICANCE`], undecided otherwise (runs that look alike do not show
/// that the curves are the same).
fn groups_row(
    s: &mut String,
    experiment: &Experiment,
    plan: &Plan,
    text: &str,
    figure: &str,
    curves: &[String],
) -> anyhow::Result<()> {
    let groups: Vec<Vec<Measures>> =
        curves.iter().map(|c| curve_measures(experiment, plan, figure, c)).collect::<anyhow::Result<_>>()?;
    let full: Vec<&Vec<Measures>> = groups.iter().filter(|g| !g.is_empty()).collect();
    let runs: usize = full.iter().map(|g| g.len()).sum();
    if full.len() < 2 {
        let _ = writeln!(
            s,
            "| {text} | — | {} curves | — | fewer than two curves with finished runs | — | — |",
            curves.len()
        );
        return Ok(());
    }
    for (measure, pick) in MEASURES {
        let values: Vec<Vec<f64>> = full.iter().map(|g| pick(g)).collect();
        let t = stats::kruskal_wallis(&values);
        let means: Vec<String> = values.iter().map(|v| format!("{:.3}", stats::mean(v))).collect();
        let verdict = if t.p < SIGNIFICANCE { "reproduced" } else { "undecided" };
        let _ = writeln!(
            s,
            "| {text} ({figure}) | {measure} (Kruskal–Wallis) | {} curves, means {} | ({runs} runs) | H = {:.3} | {} | **{verdict}** |",
            full.len(),
            means.join(" / "),
            t.h,
            p_text(t.p)
        );
    }
    Ok(())
}
