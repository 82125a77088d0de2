//! Runs a plan's unfinished jobs as subprocesses of the `snn4hrl` command line (the binary a
//! front end names), `jobs` at a time with `threads` worker threads each, every job after the
//! jobs it depends on. A job's
//! output goes to `ROOT/logs/ID.log` (appended, so a resumed job keeps its history); an
//! interrupted training job is continued with `--resume`, which reproduces an uninterrupted run
//! exactly. A failed job is reported with its log and its dependents are skipped; the others go on.
//!
//! On a stop request ([`stop::request`], which the command line makes on SIGINT or SIGTERM) the
//! runner starts nothing new, passes the signal on to the running jobs
//! (each stops after its current iteration, checkpoint written; one that got it from the
//! terminal too counts the two as one), waits for them, and stops with [`Stopped`], naming the
//! command that continues the experiment.

use std::collections::BTreeSet;
use std::ffi::OsString;
use std::fs::{File, OpenOptions};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

use super::JobKind;
use super::plan::{Plan, Planned, Status, human, recorded_in, visit_rollouts};
use crate::stop::{self, Stopped};

/// A job that did not finish.
pub struct Failure {
    /// Job id.
    pub id: String,
    /// Why: the exit status and the last line of the log, or the failed dependency.
    pub reason: String,
    /// Its log.
    pub log: PathBuf,
}

/// The log file of job `id`.
pub fn log_path(root: &Path, id: &str) -> PathBuf {
    root.join("logs").join(format!("{id}.log"))
}

/// The directory of the skills job `id` (in the root, or shipped).
fn skills_dir(plan: &Plan, id: &str) -> PathBuf {
    plan.get(id).map(|s| s.dir.clone()).unwrap_or_else(|| plan.root.join("runs").join(id))
}

/// The command line of `p` (without the program).
fn args(p: &Planned, plan: &Plan, threads: usize) -> Vec<OsString> {
    let scale = p.scale;
    let mut a: Vec<OsString> = Vec::new();
    fn add<I: IntoIterator<Item = S>, S: Into<OsString>>(a: &mut Vec<OsString>, items: I) {
        a.extend(items.into_iter().map(Into::into));
    }
    let sets = |a: &mut Vec<OsString>| {
        for s in &p.sets {
            add(a, ["--set", s]);
        }
    };
    let threads = threads.to_string();
    let seed = p.job.seed.to_string();
    match &p.job.kind {
        JobKind::Pretrain | JobKind::Train | JobKind::Hier { .. } | JobKind::Transition { .. } => {
            add(
                &mut a,
                [match &p.job.kind {
                    JobKind::Pretrain => "pretrain",
                    JobKind::Train => "train",
                    JobKind::Transition { .. } => "transition",
                    _ => "hier",
                }],
            );
            if matches!(p.status, Status::Partial(_)) {
                add(&mut a, [OsString::from("--resume"), p.dir.clone().into()]);
            } else {
                add(&mut a, ["--preset", &p.job.preset]);
                if let JobKind::Hier { skills } | JobKind::Transition { skills } = &p.job.kind {
                    add(&mut a, [OsString::from("--skills"), skills_dir(plan, skills).into()]);
                }
                add(&mut a, ["--seed", &seed]);
                sets(&mut a);
                // --force: a directory without params.json holds nothing of value (Status::Fresh).
                add(&mut a, [OsString::from("--out"), p.dir.clone().into(), "--force".into()]);
            }
            add(&mut a, ["--threads", &threads]);
            if !matches!(p.job.kind, JobKind::Hier { .. } | JobKind::Transition { .. }) {
                add(&mut a, ["--visit-rollouts", &visit_rollouts(scale).to_string()]);
            }
        }
        JobKind::Multipolicy { k } => {
            add(&mut a, ["multipolicy", "--preset", &p.job.preset, "--k", &k.to_string(), "--seed", &seed]);
            add(&mut a, ["--visit-rollouts", &visit_rollouts(scale).to_string()]);
            sets(&mut a);
            add(&mut a, [OsString::from("--out"), p.dir.clone().into(), "--threads".into(), threads.into()]);
        }
        JobKind::Explore { skills, robot, switch_time, path_length, .. } => {
            add(&mut a, ["explore"]);
            match skills {
                Some(s) => add(&mut a, [OsString::from("--skills"), skills_dir(plan, s).into()]),
                None => add(&mut a, ["--gaussian", "--robot", robot]),
            }
            add(&mut a, ["--steps", &p.steps.to_string(), "--switch-time", &switch_time.to_string(), "--seed", &seed]);
            match path_length {
                Some(n) => add(&mut a, ["--path-length".to_string(), n.to_string()]),
                None => add(&mut a, ["--unbroken"]),
            }
            add(&mut a, [OsString::from("--out"), p.dir.join("explore.png").into()]);
        }
    }
    a
}

/// Opens (appends to) the log file `log`, creating its directory.
fn open_log(log: &Path) -> Result<File> {
    std::fs::create_dir_all(log.parent().expect("log dir"))
        .with_context(|| format!("cannot create {}", log.display()))?;
    OpenOptions::new().create(true).append(true).open(log).with_context(|| format!("cannot open {}", log.display()))
}

/// Starts job `p` as a subprocess of `exe` with `threads` workers, its stderr (and stdout, but
/// for an exploration, whose stdout is its `explore.txt.tmp`) to the given streams.
fn spawn_job(exe: &Path, p: &Planned, plan: &Plan, threads: usize, stdout: Stdio, stderr: Stdio) -> Result<Child> {
    let stdout: Stdio = if matches!(p.job.kind, JobKind::Explore { .. }) {
        std::fs::create_dir_all(&p.dir).with_context(|| format!("cannot create {}", p.dir.display()))?;
        File::create(p.dir.join("explore.txt.tmp")).context("cannot create explore.txt.tmp")?.into()
    } else {
        stdout
    };
    Command::new(exe)
        .args(args(p, plan, threads))
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr)
        .spawn()
        .with_context(|| format!("cannot start {}", exe.display()))
}

/// What a job that exited successfully still needs: an exploration's `explore.txt` in place.
fn finish_job(p: &Planned) -> Result<()> {
    if matches!(p.job.kind, JobKind::Explore { .. }) {
        std::fs::rename(p.dir.join("explore.txt.tmp"), p.dir.join("explore.txt"))
            .context("cannot finish explore.txt")?;
    }
    Ok(())
}

/// What a front end shows of the runner's work.
pub trait Watcher {
    /// A line: a job started, finished, stopped or failed.
    fn say(&mut self, line: String);
    /// Whether it shows [`progress`](Watcher::progress) (which reads the running jobs' logs).
    fn shows_progress(&self) -> bool {
        false
    }
    /// Robot steps done of `total` so far, and the jobs running.
    fn progress(&mut self, _done: u64, _total: u64, _running: &[&str]) {}
}

/// Runs the one job `p` with the command line `exe` in the foreground, its output to this
/// process's stdout and stderr (a cluster job's log): started, or resumed if it was cut. A stop
/// request is passed on to it; the job's exit status is returned.
pub fn run_one(exe: &Path, p: &Planned, plan: &Plan, threads: usize, watcher: &mut dyn Watcher) -> Result<i32> {
    if p.status == Status::Finished {
        watcher.say(format!("{} is finished", p.job.id));
        return Ok(0);
    }
    let what = if matches!(p.status, Status::Partial(_)) { "resuming" } else { "starting" };
    watcher.say(format!("{what} {}", p.job.id));
    let mut child = spawn_job(exe, p, plan, threads, Stdio::inherit(), Stdio::inherit())?;
    let mut forwarded = false;
    loop {
        if let Some(status) = child.try_wait()? {
            if status.success() {
                finish_job(p)?;
            }
            return Ok(status.code().or(status.signal().map(|s| 128 + s)).unwrap_or(1));
        }
        if !forwarded && let Some(signal) = stop::requested() {
            let _ = kill(Pid::from_raw(child.id() as i32), Signal::try_from(signal).unwrap_or(Signal::SIGTERM));
            forwarded = true;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Whether a job ended because of `signal`: stopped at a safe point (exit 128 + signal) or
/// killed by it.
fn stopped_by(status: ExitStatus, signal: i32) -> bool {
    status.code() == Some(128 + signal) || status.signal() == Some(signal)
}

struct Running {
    index: usize,
    child: Child,
    started: Instant,
    steps_at_start: u64,
}

/// The last non-empty line of a log (what a failed job said last).
pub fn last_line(log: &Path) -> String {
    std::fs::read_to_string(log)
        .ok()
        .and_then(|t| t.lines().rfind(|l| !l.trim().is_empty()).map(str::to_string))
        .unwrap_or_default()
}

/// Runs every unfinished job of `plan` with the command line `exe`; returns the jobs that failed
/// or were skipped. `resume` is the command that continues the experiment, for the message of a
/// stop.
pub fn run(
    exe: &Path,
    plan: &Plan,
    jobs: usize,
    threads: usize,
    resume: &str,
    watcher: &mut dyn Watcher,
) -> Result<Vec<Failure>> {
    let mut stopping: Option<i32> = None;
    let mut done: BTreeSet<String> =
        plan.jobs.iter().filter(|p| p.status == Status::Finished).map(|p| p.job.id.clone()).collect();
    let mut pending: Vec<usize> = (0..plan.jobs.len()).filter(|&i| plan.jobs[i].status != Status::Finished).collect();
    let total_steps: u64 = plan.jobs.iter().map(|p| p.remaining()).sum();
    let mut failures: Vec<Failure> = Vec::new();
    let mut failed: BTreeSet<String> = BTreeSet::new();
    let mut running: Vec<Running> = Vec::new();
    let mut finished_steps = 0u64;
    let n_todo = pending.len();
    let mut n_started = 0;
    while !running.is_empty() || (!pending.is_empty() && stopping.is_none()) {
        if stopping.is_none()
            && let Some(signal) = stop::requested()
        {
            stopping = Some(signal);
            let forwarded = Signal::try_from(signal).unwrap_or(Signal::SIGTERM);
            for r in &running {
                let _ = kill(Pid::from_raw(r.child.id() as i32), forwarded);
            }
        }
        // Skip jobs whose dependency failed; start ready ones while slots are free.
        let mut i = 0;
        while i < pending.len() {
            let p = &plan.jobs[pending[i]];
            let deps = p.job.deps();
            if let Some(bad) = deps.iter().find(|d| failed.contains(**d)) {
                let log = log_path(&plan.root, bad);
                failures.push(Failure {
                    id: p.job.id.clone(),
                    reason: format!("skipped: it needs {bad}, which failed"),
                    log,
                });
                failed.insert(p.job.id.clone());
                pending.remove(i);
                continue;
            }
            if stopping.is_none() && running.len() < jobs && deps.iter().all(|d| done.contains(*d)) {
                let index = pending.remove(i);
                let p = &plan.jobs[index];
                let log = log_path(&plan.root, &p.job.id);
                let log_file = open_log(&log)?;
                let child = spawn_job(exe, p, plan, threads, log_file.try_clone()?.into(), log_file.into())?;
                n_started += 1;
                let what = if matches!(p.status, Status::Partial(_)) { "resuming" } else { "starting" };
                watcher.say(format!("[{n_started}/{n_todo}] {what} {} (log: {})", p.job.id, log.display()));
                running.push(Running {
                    index,
                    child,
                    started: Instant::now(),
                    steps_at_start: recorded_in(&p.dir, "EnvSteps") as u64,
                });
                continue;
            }
            i += 1;
        }
        // Collect the jobs that ended.
        let mut k = 0;
        while k < running.len() {
            let Some(status) = running[k].child.try_wait()? else {
                k += 1;
                continue;
            };
            let r = running.remove(k);
            let p = &plan.jobs[r.index];
            let log = log_path(&plan.root, &p.job.id);
            if status.success() {
                finish_job(p)?;
                finished_steps += p.remaining();
                done.insert(p.job.id.clone());
                watcher.say(format!("finished {} in {}", p.job.id, human(r.started.elapsed().as_secs_f64())));
            } else if stopping.or(stop::requested()).is_some_and(|signal| stopped_by(status, signal)) {
                watcher.say(format!("stopped {} ({})", p.job.id, last_line(&log)));
            } else {
                let reason = format!("{status}: {}", last_line(&log));
                watcher.say(format!("FAILED {} ({reason}); log: {}", p.job.id, log.display()));
                failures.push(Failure { id: p.job.id.clone(), reason, log });
                failed.insert(p.job.id.clone());
            }
        }
        if watcher.shows_progress() {
            let live: u64 = running
                .iter()
                .map(|r| (recorded_in(&plan.jobs[r.index].dir, "EnvSteps") as u64).saturating_sub(r.steps_at_start))
                .sum();
            let names: Vec<&str> = running.iter().map(|r| plan.jobs[r.index].job.id.as_str()).collect();
            watcher.progress((finished_steps + live).min(total_steps), total_steps, &names);
        }
        if !running.is_empty() {
            std::thread::sleep(Duration::from_millis(300));
        }
    }
    if let Some(signal) = stopping
        && done.len() < plan.jobs.len()
    {
        return Err(Stopped {
            signal,
            after: format!("with {} of {} jobs finished", done.len(), plan.jobs.len()),
            resume: resume.to_string(),
        }
        .into());
    }
    Ok(failures)
}
