//! The Slurm backend of `snn4hrl experiment`: every unfinished job of a plan becomes one batch
//! job, submitted with `sbatch` after the jobs it needs, plus a last job that draws the figures.
//!
//! Each job runs `snn4hrl experiment NAME … --run-job ID`, which plans again on the node and runs
//! that one job, started or resumed from its checkpoint, so a job that Slurm requeues
//! (`--requeue`: preemption, a node failure, `scontrol requeue`) continues bitwise where it
//! stopped. Jobs ask for `--cpus-per-task` = `--threads`, append to `ROOT/logs/ID.log`, and wait
//! with `--dependency=afterok:…` for the jobs they need, so a job that fails keeps its dependents
//! from starting. The script and the Slurm job id of every submitted job are kept in
//! `ROOT/slurm/`: submitting again skips what is finished and what is still queued or running.

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result};

use super::plan::{Plan, Planned, Status};
use super::runner::log_path;
use crate::error::InputError;

/// The job id of the figures job.
pub const FIGURES_JOB: &str = "figures";

/// What Slurm says of a job.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmState {
    /// `PENDING`, `RUNNING`, `COMPLETED`, `FAILED`, `CANCELLED`, …
    pub state: String,
    /// Why it is pending (`Dependency`, `DependencyNeverSatisfied`, …).
    pub reason: String,
}

impl SlurmState {
    /// Queued or running, and able to run (not held by a dependency that failed).
    pub fn alive(&self) -> bool {
        matches!(
            self.state.as_str(),
            "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING" | "REQUEUED" | "RESIZING" | "SUSPENDED"
        ) && self.reason != "DependencyNeverSatisfied"
    }
}

/// Where the script and the Slurm job id of job `id` are kept.
fn files(root: &Path, id: &str) -> (PathBuf, PathBuf) {
    // Appended, not `with_extension`: ids hold dots (`…-a0.01-s10`).
    let base = root.join("slurm").join(id).into_os_string();
    let with = |ext: &str| {
        let mut p = base.clone();
        p.push(ext);
        PathBuf::from(p)
    };
    (with(".sh"), with(".jobid"))
}

/// The Slurm job id recorded for job `id`, if it was submitted.
pub fn recorded_id(root: &Path, id: &str) -> Option<String> {
    let (_, jobid) = files(root, id);
    std::fs::read_to_string(jobid).ok().map(|s| s.trim().to_string()).filter(|s| !s.is_empty())
}

/// Every job Slurm still knows of (queued, running, or recently ended), by job id; empty when
/// `squeue` is not there or fails.
pub fn queue() -> BTreeMap<String, SlurmState> {
    let Ok(out) = Command::new("squeue").args(["-h", "-t", "all", "-o", "%i|%T|%r"]).output() else {
        return BTreeMap::new();
    };
    if !out.status.success() {
        return BTreeMap::new();
    }
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| {
            let mut f = l.split('|');
            let (id, state, reason) = (f.next()?, f.next()?, f.next().unwrap_or(""));
            Some((id.trim().to_string(), SlurmState { state: state.trim().into(), reason: reason.trim().into() }))
        })
        .collect()
}

/// The final state of an ended job from `sacct`, where accounting is on.
pub fn accounted(jobid: &str) -> Option<String> {
    let out = Command::new("sacct").args(["-n", "-X", "-P", "-o", "State", "-j", jobid]).output().ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    out.status.success().then(|| text.lines().next().map(|l| l.trim().to_string())).flatten().filter(|s| !s.is_empty())
}

/// How to submit: the command every job runs (without `--run-job`), the threads per job and
/// the extra `sbatch` options.
pub struct Submission<'a> {
    /// The program (this binary).
    pub exe: PathBuf,
    /// `experiment NAME --scale … --out ROOT …`.
    pub experiment_args: Vec<OsString>,
    /// Threads per job (`--cpus-per-task`).
    pub threads: usize,
    /// Extra `sbatch` options (`--partition=…`, `--time=…`, …).
    pub sbatch_args: &'a [String],
    /// Experiment name, for job names.
    pub name: &'a str,
}

fn quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

impl Submission<'_> {
    /// The batch script of job `id`.
    fn script(&self, root: &Path, id: &str) -> String {
        let mut s = String::from("#!/bin/bash\n");
        let _ = writeln!(s, "#SBATCH --job-name={}", quote(&format!("snn4hrl:{}:{id}", self.name)));
        let _ = writeln!(s, "#SBATCH --cpus-per-task={}", self.threads);
        let _ = writeln!(s, "#SBATCH --requeue");
        let _ = writeln!(s, "#SBATCH --open-mode=append");
        let _ = writeln!(s, "#SBATCH --output={}", quote(&log_path(root, id).display().to_string()));
        for a in self.sbatch_args {
            let _ = writeln!(s, "#SBATCH {a}");
        }
        let mut cmd = vec![quote(&self.exe.display().to_string())];
        cmd.extend(self.experiment_args.iter().map(|a| quote(&a.to_string_lossy())));
        cmd.extend(["--run-job".to_string(), quote(id), "--threads".to_string(), self.threads.to_string()]);
        let _ = writeln!(s, "exec {}", cmd.join(" "));
        s
    }

    /// Writes the script of `id`, submits it after `after` (Slurm job ids) and records its id;
    /// with `dry_run` only tells `say` what it would submit.
    fn submit(
        &self,
        root: &Path,
        id: &str,
        after: &[String],
        dry_run: bool,
        say: &mut dyn FnMut(String),
    ) -> Result<String> {
        let (script_path, jobid_path) = files(root, id);
        let script = self.script(root, id);
        let mut sbatch: Vec<String> = vec!["--parsable".into()];
        if !after.is_empty() {
            sbatch.push(format!("--dependency=afterok:{}", after.join(":")));
        }
        if dry_run {
            say(format!("# {id}: sbatch {} {}\n{script}", sbatch.join(" "), script_path.display()));
            return Ok(format!("<{id}>"));
        }
        std::fs::create_dir_all(script_path.parent().expect("slurm dir"))
            .with_context(|| format!("cannot create {}", script_path.display()))?;
        std::fs::create_dir_all(log_path(root, id).parent().expect("log dir"))?;
        crate::run_dir::write_atomic(&script_path, script.as_bytes())?;
        let out =
            Command::new("sbatch").args(&sbatch).arg(&script_path).output().map_err(|e| {
                InputError::new(format!("cannot run sbatch ({e}); is Slurm installed and SLURM_CONF set?"))
            })?;
        if !out.status.success() {
            anyhow::bail!("sbatch refused {id}: {}", String::from_utf8_lossy(&out.stderr).trim());
        }
        let jobid = String::from_utf8_lossy(&out.stdout).trim().split(';').next().unwrap_or("").to_string();
        crate::run_dir::write_atomic(&jobid_path, jobid.as_bytes())?;
        Ok(jobid)
    }
}

/// Submits every unfinished job of `plan` that is not already queued or running, then the
/// figures job; tells `say` one line per job. Returns how many jobs were submitted.
pub fn submit(plan: &Plan, how: &Submission, dry_run: bool, say: &mut dyn FnMut(String)) -> Result<usize> {
    let queue = if dry_run { BTreeMap::new() } else { queue() };
    let mut live: BTreeMap<String, String> = BTreeMap::new(); // job id → Slurm job id
    let mut submitted = 0;
    for p in &plan.jobs {
        if p.status == Status::Finished {
            continue;
        }
        if let Some(jobid) = recorded_id(&plan.root, &p.job.id) {
            match queue.get(&jobid) {
                Some(s) if s.alive() => {
                    say(format!("{:<44} already queued or running as Slurm job {jobid}", p.job.id));
                    live.insert(p.job.id.clone(), jobid);
                    continue;
                }
                // Waiting for a job that failed or was cancelled: it would wait forever.
                Some(s) if s.reason == "DependencyNeverSatisfied" => cancel(&jobid),
                _ => {}
            }
        }
        let after: Vec<String> = p.job.deps().iter().filter_map(|d| live.get(*d).cloned()).collect();
        let jobid = how.submit(&plan.root, &p.job.id, &after, dry_run, say)?;
        if !dry_run {
            say(format!("{:<44} submitted as Slurm job {jobid}{}", p.job.id, waits(&after)));
        }
        live.insert(p.job.id.clone(), jobid);
        submitted += 1;
    }
    let figures = recorded_id(&plan.root, FIGURES_JOB);
    let figures_alive = figures.as_ref().is_some_and(|j| queue.get(j).is_some_and(SlurmState::alive));
    if let Some(j) = &figures
        && (!figures_alive || submitted > 0)
        && queue.get(j).is_some_and(|s| s.state == "PENDING")
    {
        cancel(j); // it waits for jobs that are being replaced
    }
    if !figures_alive || submitted > 0 {
        let after: Vec<String> = live.values().cloned().collect();
        let jobid = how.submit(&plan.root, FIGURES_JOB, &after, dry_run, say)?;
        if !dry_run {
            say(format!("{:<44} submitted as Slurm job {jobid}{}", "figures, summary.md, report.html", waits(&after)));
        }
        submitted += 1;
    }
    Ok(submitted)
}

/// Cancels Slurm job `jobid` (a job left waiting for a dependency that can no longer succeed).
fn cancel(jobid: &str) {
    let _ = Command::new("scancel").arg(jobid).status();
}

fn waits(after: &[String]) -> String {
    if after.is_empty() { String::new() } else { format!(" (after {})", after.join(", ")) }
}

/// Where a planned job stands, for `--status`: finished, running, queued, failed, blocked or to
/// run, from its run directory, its lock and what Slurm says of its job.
pub fn job_state(p: &Planned, root: &Path, queue: &BTreeMap<String, SlurmState>) -> (String, Option<String>) {
    let jobid = recorded_id(root, &p.job.id);
    if p.status == Status::Finished {
        return ("finished".into(), jobid);
    }
    let slurm = jobid.as_ref().and_then(|j| queue.get(j));
    let state = match slurm {
        Some(s) if s.state == "RUNNING" || s.state == "COMPLETING" => "running".to_string(),
        Some(s) if s.reason == "DependencyNeverSatisfied" => "blocked (a job it needs failed)".to_string(),
        Some(s) if s.alive() => "queued".to_string(),
        Some(s) => format!("failed ({})", s.state.to_lowercase()),
        None if jobid.is_some() => match accounted(jobid.as_deref().unwrap_or_default()) {
            Some(state) => format!("failed ({})", state.to_lowercase()),
            None => "failed or cancelled".to_string(),
        },
        None if crate::lock::held(&p.dir) => "running".to_string(),
        None if matches!(p.status, Status::Partial(_)) => "interrupted (to resume)".to_string(),
        None => "to run".to_string(),
    };
    (state, jobid)
}

/// Where the figures job stands.
pub fn figures_state(root: &Path, queue: &BTreeMap<String, SlurmState>) -> Option<(String, String)> {
    let jobid = recorded_id(root, FIGURES_JOB)?;
    let state = match queue.get(&jobid) {
        Some(s) if s.reason == "DependencyNeverSatisfied" => "blocked (a job it needs failed)".to_string(),
        Some(s) => s.state.to_lowercase(),
        None => accounted(&jobid).map(|s| s.to_lowercase()).unwrap_or_else(|| "ended".into()),
    };
    Some((state, jobid))
}
