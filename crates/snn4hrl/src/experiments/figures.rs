//! An experiment's figures, headline numbers (`NAME/summary.md`) and report
//! (`NAME/report.html`), drawn from whichever of its jobs finished.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Result;

use super::plan::{Plan, Status, visit_rollouts};
use super::{Experiment, Figure, JobKind, Variant};
use crate::curves::{curve, x_column};
use crate::plot::learning_curves;
use crate::report;
use crate::run_dir::write_atomic;
use crate::span::{self, directions};
use crate::visit;

/// The part of a figure name that groups runs of one setting: `visit-bilinear-a0.01-s20` →
/// `visit-bilinear-a0.01`.
fn group_of(name: &str) -> &str {
    match name.rsplit_once("-s") {
        Some((head, tail)) if !tail.is_empty() && tail.chars().all(|c| c.is_ascii_digit()) => head,
        _ => name,
    }
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    (crate::stats::mean(v), crate::stats::std(v))
}

/// What the root's own runs cost: `; N jobs of this root trained for T in all, by their own
/// clocks`, the sum of each finished or interrupted job's recorded training time (shipped skill
/// sets, trained elsewhere, and explorations, which record none, apart). The same however many
/// invocations the root took, and when the figures are drawn alone. A run copied in from another
/// root carries the time it trained there: a run directory does not record where it ran, so the
/// line says whose jobs they are, not where they trained.
fn training_time(plan: &Plan) -> String {
    let own = plan.jobs.iter().filter(|p| !p.shipped && p.status != Status::Fresh);
    let seconds: Vec<f64> = own.map(|p| p.recorded("Time")).filter(|&t| t > 0.0).collect();
    if seconds.is_empty() {
        return String::new();
    }
    let runs = if seconds.len() == 1 { "1 job" } else { &format!("{} jobs", seconds.len()) };
    format!(
        "; {runs} of this root trained for {} in all, by their own clocks",
        super::plan::human(seconds.iter().sum())
    )
}

/// Whether the run of `csv` never took a TRPO step: every iteration's line search rejected its
/// step (`StepAccepted` 0 in every row), so its policy is still the one it started from. A
/// hierarchy whose sparse reward was 0 in every path of every batch is one: with every advantage
/// 0, no step improves the surrogate, and its curve says nothing about how it learns.
fn never_stepped(csv: &Path) -> bool {
    crate::progress::Table::read(csv)
        .and_then(|t| t.column("StepAccepted", csv))
        .is_ok_and(|accepted| !accepted.is_empty() && accepted.iter().all(|&a| a == 0.0))
}

/// Rows of the per-rollout table a hierarchy run writes.
fn rollouts_table(csv: &Path) -> Option<Vec<BTreeMap<String, f64>>> {
    let text = std::fs::read_to_string(csv).ok()?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next()?.split(',').collect();
    Some(
        lines
            .filter(|l| !l.is_empty())
            .map(|l| {
                header.iter().zip(l.split(',')).filter_map(|(h, v)| Some((h.to_string(), v.parse().ok()?))).collect()
            })
            .collect(),
    )
}

/// Draws every figure of `experiment` from the finished jobs of `plan` (made after the runs), writes `NAME/summary.md` and
/// `NAME/report.html`, and returns the summary.
pub fn render(experiment: &Experiment, plan: &Plan, threads: usize) -> Result<String> {
    let out = plan.root.join(experiment.name);
    std::fs::create_dir_all(&out)?;
    let finished = |id: &str| plan.get(id).is_some_and(|p| p.status == Status::Finished);
    let mut s = String::new();
    let _ = writeln!(s, "# {} — {}\n", experiment.name, experiment.paper);
    match experiment.claim {
        Some(claim) => writeln!(s, "Paper's claim: {claim}.\n"),
        None => writeln!(
            s,
            "The paper makes no claim here: the question is this project's, stated with its verdict below.\n"
        ),
    }
    .ok();
    let total: u64 = plan.jobs.iter().map(|p| p.steps).sum();
    let _ = writeln!(
        s,
        "Scale {} ({} jobs, {} robot steps in all){}.\n",
        plan.scale,
        plan.jobs.len(),
        total,
        training_time(plan)
    );
    let mut figures: Vec<(String, PathBuf)> = Vec::new();
    let mut both: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    for f in &experiment.figures {
        match f {
            Figure::Visit { name, run } => {
                let Some(p) = plan.get(run).filter(|_| finished(run)) else {
                    let _ = writeln!(s, "- {name}: not trained yet");
                    continue;
                };
                let png = out.join(format!("{name}.png"));
                let steps = p.config.as_ref().map(|c| c.max_path_length).unwrap_or(500);
                // Paper: 100 rollouts of an SNN; 50 per policy of a Multi-policy set.
                let base = match p.job.kind {
                    JobKind::Multipolicy { k } => 50 * k,
                    _ => 100,
                };
                let rollouts = visit_rollouts(p.scale) * base / 100;
                let r = visit::analyse(&p.dir, rollouts, steps, threads, &png)?;
                let (fwd, bwd) = directions(&r);
                let e = both.entry(group_of(name).to_string()).or_default();
                e.0 += (fwd > 0 && bwd > 0) as usize;
                e.1 += 1;
                let _ = writeln!(
                    s,
                    "- {name}: I(Z;C) = {:.3} nats by the grid{} (max ln {} = {:.3}); {fwd} forward and {bwd} backward skill(s) ({rollouts} rollouts × {steps} steps)",
                    r.mutual_information,
                    r.posterior_information.map(|b| format!(", {b:.3} by an MLP posterior")).unwrap_or_default(),
                    r.num_skills,
                    (r.num_skills.max(1) as f64).ln()
                );
                figures.push((name.clone(), png));
            }
            Figure::Curves { name, key, variants } => {
                let mut curves = Vec::new();
                let _ = writeln!(s, "- {name} ({key}, final iteration, mean ± std over runs):");
                for Variant { label, runs } in variants {
                    let csvs: Vec<PathBuf> = runs
                        .iter()
                        .filter(|id| finished(id))
                        .filter_map(|id| plan.get(id))
                        .map(|p| p.dir.join("progress.csv"))
                        .collect();
                    if csvs.is_empty() {
                        let _ = writeln!(s, "  - {label}: no finished runs yet (of {})", runs.len());
                        continue;
                    }
                    let c = curve(label, &csvs, key, x_column("steps")?)?;
                    let last = c.mean.len() - 1;
                    let unmoved = match csvs.iter().filter(|csv| never_stepped(csv)).count() {
                        0 => String::new(),
                        n => format!(
                            "; {n} of them never took a TRPO step, every line search rejected, so their policies are as they started"
                        ),
                    };
                    let _ = writeln!(
                        s,
                        "  - {label}: {:.4} ± {:.4} after {} robot steps per run ({} of {} runs){unmoved}",
                        c.mean[last],
                        c.std[last],
                        c.x[last],
                        csvs.len(),
                        runs.len()
                    );
                    curves.push(c);
                }
                if !curves.is_empty() {
                    let (png, _svg) = learning_curves(&out.join(name), key, "robot steps", &curves)?;
                    figures.push((name.clone(), png));
                }
            }
            Figure::Explore { run } => {
                let Some(p) = plan.get(run).filter(|_| finished(run)) else {
                    let _ = writeln!(s, "- {run}: not run yet");
                    continue;
                };
                let text = std::fs::read_to_string(p.dir.join("explore.txt")).unwrap_or_default();
                let line = text
                    .lines()
                    .find(|l| l.starts_with("visited CoM bounding box"))
                    .unwrap_or("(no bounding box printed)");
                let name = run.replace('/', "-");
                let png = out.join(format!("{name}.png"));
                std::fs::copy(p.dir.join("explore.png"), &png)?;
                let _ = writeln!(s, "- {name}: {line}");
                figures.push((name, png));
            }
            Figure::Span { settings, contrasts, choice } => {
                let _ = writeln!(
                    s,
                    "\n## The span of skills\n\nEach SNN's latents in turn, {} rollouts of a pre-training path each (sampled actions). A latent is forward or backward when its mean final CoM ends within {}° of ±x, at least {} of the farthest latent's distance away; sideways when it ends that far off both axes; turning when it ends nearer but its CoM path is that long; still otherwise.\n",
                    visit_rollouts(plan.scale),
                    span::DIRECTION_TOLERANCE_DEG,
                    span::MIN_RELATIVE_DISTANCE
                );
                let labels: Vec<&str> = settings.iter().map(|x| x.label.as_str()).collect();
                let mut rows = Vec::new();
                for set in settings {
                    let mut snns = Vec::new();
                    for id in set.runs.iter().filter(|id| finished(id)) {
                        let Some(p) = plan.get(id) else { continue };
                        let steps = p.config.as_ref().map(|c| c.max_path_length).unwrap_or(500);
                        let report = visit::table(&p.dir, visit_rollouts(p.scale), steps, threads)?;
                        snns.push(span::Snn::new(p.job.seed, &report));
                    }
                    let reference = set.reference.as_deref().and_then(|r| labels.iter().position(|l| *l == r));
                    rows.push(span::Setting {
                        label: set.label.clone(),
                        snns,
                        planned: set.runs.len(),
                        reference,
                        claim: set.claim,
                    });
                }
                let index = |l: &str| labels.iter().position(|x| *x == l);
                let pairs: Vec<(usize, usize)> =
                    contrasts.iter().filter_map(|(a, b)| Some((index(a)?, index(b)?))).collect();
                let _ = writeln!(s, "{}", span::tables(&rows, &pairs));
                if let Some((candidates, default)) = choice {
                    let candidates: Vec<usize> = candidates.iter().filter_map(|c| index(c)).collect();
                    let why = match index(default).and_then(|d| span::choose(&rows, &candidates, d)) {
                        Some((_, why)) => why,
                        None => "not yet: every candidate needs two finished SNNs".to_string(),
                    };
                    let _ = writeln!(
                        s,
                        "The SNN with the MI bonus for Figure 5 (the most diverse setting with a bonus: highest share with both directions, then I(Z; C); chosen over {default} only when its share beats it as a claim over SNNs is reproduced): {why}.\n"
                    );
                }
                let shares = span::shares(&rows);
                if !shares.is_empty() {
                    let png = out.join("span-forward-and-backward.png");
                    crate::plot::shares_png(
                        &png,
                        "SNNs with both a forward and a backward skill (95 % Wilson interval)",
                        "share of the setting's SNNs",
                        &shares,
                    )?;
                    figures.push(("span-forward-and-backward".into(), png));
                }
            }
            Figure::Rollouts { run } => {
                let Some(p) = plan.get(run).filter(|_| finished(run)) else {
                    let _ = writeln!(s, "- {run}: not trained yet");
                    continue;
                };
                let name = run.replace('/', "-");
                let png = out.join(format!("{name}-rollouts.png"));
                std::fs::copy(p.dir.join("visitation.png"), &png)?;
                let rows = rollouts_table(&p.dir.join("rollouts.csv")).unwrap_or_default();
                let ended: Vec<&BTreeMap<String, f64>> =
                    rows.iter().filter(|r| r.get("EndedByTask") == Some(&1.0)).collect();
                let changes: Vec<f64> = ended.iter().filter_map(|r| r.get("SkillChanges").copied()).collect();
                let decisions: Vec<f64> = ended.iter().filter_map(|r| r.get("Decisions").copied()).collect();
                let summary = if changes.is_empty() {
                    String::from("no rollout ended by the task")
                } else {
                    let (c, d) = (mean_std(&changes), mean_std(&decisions));
                    format!(
                        "skill changes before the end {:.1} ± {:.1} ({:.1} ± {:.1} manager decisions)",
                        c.0, c.1, d.0, d.1
                    )
                };
                let (rollouts, steps) = match p.job.kind {
                    JobKind::Transition { .. } => ("practice rollouts of the transition", "transition steps"),
                    _ => ("manager rollouts", "manager decisions"),
                };
                let summary = summary.replace("manager decisions", steps);
                let _ = writeln!(
                    s,
                    "- {name}: {} of {} final {rollouts} ended by the task (Ant: a fall); {summary}",
                    ended.len(),
                    rows.len()
                );
                figures.push((format!("{name}-rollouts"), png));
            }
        }
    }
    if both.values().any(|(_, n)| *n > 1) {
        let _ = writeln!(s, "\nBoth a forward and a backward skill:");
        for (group, (k, n)) in &both {
            let _ = writeln!(s, "- {group}: {k} of {n} ({:.0} %)", 100.0 * *k as f64 / *n as f64);
        }
    }
    let claims = super::claims::table(experiment, plan)?;
    if !claims.is_empty() {
        let _ = writeln!(s, "\n{claims}");
    }
    let failed: Vec<&str> =
        plan.jobs.iter().filter(|p| p.status != Status::Finished).map(|p| p.job.id.as_str()).collect();
    if !failed.is_empty() {
        let _ = writeln!(s, "\nUnfinished jobs ({}): {}", failed.len(), failed.join(", "));
    }
    write_atomic(&out.join("summary.md"), s.as_bytes())?;
    let dirs: Vec<PathBuf> = plan
        .jobs
        .iter()
        .flat_map(|p| {
            let mut d = vec![p.dir.clone()];
            if let Ok(entries) = std::fs::read_dir(&p.dir) {
                d.extend(entries.flatten().map(|e| e.path()).filter(|m| m.join("params.json").exists()));
            }
            d
        })
        .collect();
    report::render(
        &format!("snn4hrl experiment {} (scale {})", experiment.name, plan.scale),
        &dirs,
        &figures,
        Some(&s),
        &out.join("report.html"),
    )?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::super::catalog;
    use super::super::plan::{Options, Plan, Status};
    use super::{never_stepped, training_time};
    use std::path::Path;

    #[test]
    fn the_training_time_is_what_the_roots_own_runs_recorded() {
        let experiment = catalog::find("maze0").unwrap();
        let root = std::env::temp_dir().join(format!("snn4hrl-training-time-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let mut plan = Plan::new(&experiment, &root, &Options::at(1e-8)).unwrap();
        assert_eq!(training_time(&plan), "", "nothing has run");
        let at = |plan: &Plan, id: &str| plan.jobs.iter().position(|p| p.job.id == id).unwrap();
        let write = |dir: &std::path::Path, csv: &str| {
            std::fs::create_dir_all(dir).unwrap();
            std::fs::write(dir.join("progress.csv"), csv).unwrap();
        };
        // A CoM run resumed once: its clock goes on, so its last row is what it cost.
        let com = at(&plan, "swimmer-maze0/com-seed1");
        write(&plan.jobs[com].dir, "Iteration,EnvSteps,Time\n0,2000,20.0\n1,4000,45.5\n");
        plan.jobs[com].status = Status::Finished;
        // A Multi-policy set, interrupted: its members' clocks add up.
        let set = at(&plan, "pretrain/swimmer-multipolicy");
        for (i, t) in [(0, "30.0"), (1, "4.5")] {
            write(&plan.jobs[set].dir.join(format!("policy{i}")), &format!("Iteration,EnvSteps,Time\n0,100,{t}\n"));
        }
        plan.jobs[set].status = Status::Partial(200);
        // Shipped skills were trained elsewhere, and a fresh job's leftovers are redone: neither counts.
        let shipped = at(&plan, "pretrain/swimmer-snn-bilinear-a0.01-s10");
        write(&plan.jobs[shipped].dir, "Iteration,EnvSteps,Time\n0,100,1000.0\n");
        plan.jobs[shipped].status = Status::Finished;
        plan.jobs[shipped].shipped = true;
        let fresh = at(&plan, "swimmer-maze0/com-seed2");
        write(&plan.jobs[fresh].dir, "Iteration,EnvSteps,Time\n0,100,1000.0\n");
        assert_eq!(training_time(&plan), "; 2 jobs of this root trained for 1m 20s in all, by their own clocks");
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_run_whose_every_step_was_rejected_is_told_apart() {
        let dir = std::env::temp_dir().join(format!("snn4hrl-never-stepped-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = dir.join("progress.csv");
        let cases = [
            ("Iteration,StepAccepted\n0,0\n1,0\n", true),
            ("Iteration,StepAccepted\n0,0\n1,1\n", false),
            ("Iteration,StepAccepted\n", false),
            ("Iteration,Time\n0,1.0\n", false),
        ];
        for (text, expected) in cases {
            std::fs::write(&csv, text).unwrap();
            assert_eq!(never_stepped(&csv), expected, "{text}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
        // The committed roots: every fine-tuned run of the rescue met only zero rewards and never
        // moved; Maze 2's fine-tuned runs stepped.
        let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results");
        let run = |path: &str| never_stepped(&results.join(path).join("progress.csv"));
        assert!(run("fine-tune-rescue/runs/swimmer-maze0-fine-tuned/snn40-seed1"));
        assert!(run("fine-tune-rescue/runs/swimmer-maze1-fine-tuned/snn50-seed2"));
        assert!(!run("fine-tune-maze2-3/runs/swimmer-maze2-fine-tuned/snn10-seed1"));
    }
}
