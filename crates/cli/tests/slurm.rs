//! `snn4hrl experiment --backend slurm` on a real single-node Slurm cluster, started and stopped
//! by `scripts/slurm-cluster.sh` (which installs Slurm and munge from Debian's packages when run
//! as root). Three promises: the runs are bitwise those of the local backend; a job killed
//! (`scontrol requeue`, as a preemption does, or `scancel` and a new submission) ends with the
//! same result; a job that fails keeps its dependents from starting.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_snn4hrl");
/// Pre-training jobs of 5 iterations: long enough to be killed between two of them.
const SCALE: &str = "0.0001";

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("snn4hrl-slurm-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    d
}

/// The cluster, stopped when dropped.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

impl Cluster {
    fn script() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/slurm-cluster.sh")
    }

    fn start() -> Option<Cluster> {
        let dir = scratch("cluster");
        let o = Command::new(Self::script()).arg("start").arg(&dir).output().unwrap();
        if !o.status.success() {
            let err = String::from_utf8_lossy(&o.stderr).into_owned();
            // Only a user who cannot install Slurm may go without it; CI runs as root.
            let root = String::from_utf8_lossy(&Command::new("id").arg("-u").output().unwrap().stdout).trim() == "0";
            assert!(!root, "the Slurm cluster did not start: {err}");
            eprintln!("skipped: {err}");
            return None;
        }
        let conf = dir.join("slurm.conf");
        Some(Cluster { dir, conf })
    }

    fn cmd(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn snn4hrl(&self, root: &Path, extra: &[&str]) -> Output {
        self.experiment("gather-benchmark", SCALE, root, extra)
    }

    fn experiment(&self, name: &str, scale: &str, root: &Path, extra: &[&str]) -> Output {
        self.cmd(BIN)
            .args(["experiment", name, "--scale", scale, "--no-pretrained", "--threads", "1", "--out"])
            .arg(root)
            .args(extra)
            .output()
            .unwrap()
    }

    fn status_of(&self, name: &str, scale: &str, root: &Path) -> String {
        let o = self.experiment(name, scale, root, &["--status"]);
        assert!(o.status.success(), "{}", text(&o));
        text(&o)
    }

    /// Slurm's state of job `jobid`.
    fn state(&self, jobid: &str) -> String {
        let o = self.cmd("squeue").args(["-h", "-t", "all", "-o", "%T|%r", "-j", jobid]).output().unwrap();
        String::from_utf8_lossy(&o.stdout).trim().to_string()
    }

    /// Waits until `done(status)` holds, printing the last status on a timeout.
    fn wait(&self, root: &Path, what: &str, done: impl Fn(&str) -> bool) -> String {
        self.wait_for("gather-benchmark", SCALE, root, what, done)
    }

    fn wait_for(&self, name: &str, scale: &str, root: &Path, what: &str, done: impl Fn(&str) -> bool) -> String {
        let start = Instant::now();
        loop {
            let s = self.status_of(name, scale, root);
            if done(&s) {
                return s;
            }
            assert!(start.elapsed() < Duration::from_secs(600), "{what}: still waiting after 10 minutes:\n{s}");
            std::thread::sleep(Duration::from_millis(500));
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = self.cmd("scancel").args(["-u", &whoami()]).status();
        let _ = Command::new(Self::script()).arg("stop").arg(&self.dir).status();
        let _ = fs::remove_dir_all(&self.dir);
    }
}

fn whoami() -> String {
    String::from_utf8_lossy(&Command::new("id").arg("-un").output().unwrap().stdout).trim().to_string()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Every file of `ROOT/runs` but plots, lock files and TensorBoard's `tb/` (wall times),
/// progress.csv without its timing columns.
fn runs(root: &Path) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![root.join("runs")];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_dir() {
                if name != "tb" {
                    stack.push(p);
                }
            } else if !(name.ends_with(".png") || name == ".lock" || name.ends_with(".tmp")) {
                let text = fs::read_to_string(&p).unwrap();
                let text = if name == "progress.csv" { without_timing(&text) } else { text };
                out.push((p.strip_prefix(root).unwrap().to_path_buf(), text));
            }
        }
    }
    out.sort();
    out
}

fn without_timing(csv: &str) -> String {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let keep = |i: usize| !["SampleTime", "UpdateTime", "Time"].contains(&header[i]);
    std::iter::once(header.join(","))
        .chain(
            lines.map(|l| {
                l.split(',').enumerate().filter(|(i, _)| keep(*i)).map(|(_, c)| c).collect::<Vec<_>>().join(",")
            }),
        )
        .collect::<Vec<_>>()
        .join("\n")
}

/// Iterations a run directory's checkpoint holds (0 without one).
fn iterations_done(dir: &Path) -> u64 {
    fs::read_to_string(dir.join("checkpoint.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["iterations_done"].as_u64())
        .unwrap_or(0)
}

/// The Slurm job id recorded for job `id` of the root.
fn jobid(root: &Path, id: &str) -> String {
    fs::read_to_string(root.join(format!("slurm/{id}.jobid"))).unwrap().trim().to_string()
}

#[test]
fn the_slurm_backend_makes_the_local_runs_survives_kills_and_blocks_after_a_failure() {
    let Some(cluster) = Cluster::start() else { return };
    // The reference: the local backend.
    let local = scratch("local");
    let o = Command::new(BIN)
        .args(["experiment", "gather-benchmark", "--scale", SCALE, "--no-pretrained", "--threads", "1", "--out"])
        .arg(&local)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));

    // Submit everything; kill two jobs while they run: one requeued by Slurm (a preemption), one
    // cancelled and submitted again by the same command.
    let root = scratch("root");
    let o = cluster.snn4hrl(&root, &["--backend", "slurm"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("41 Slurm job(s) submitted"), "40 jobs and the figures: {}", text(&o));
    let requeued_id = "pretrain/swimmer-snn-bilinear-a0.01-s30";
    let requeued_dir = root.join("runs").join(requeued_id);
    // Between its first and its last iteration.
    let mid_run = |id: &str| {
        let start = Instant::now();
        loop {
            match iterations_done(&root.join("runs").join(id)) {
                1..5 => return true,
                5.. => return false,
                0 => {}
            }
            assert!(
                start.elapsed() < Duration::from_secs(300),
                "job {id} never ran: {}",
                cluster.state(&jobid(&root, id))
            );
            std::thread::sleep(Duration::from_millis(2));
        }
    };
    assert!(mid_run(requeued_id), "{requeued_id} ran to its end before it could be requeued");
    let requeued = jobid(&root, requeued_id);
    assert!(cluster.cmd("scontrol").args(["requeue", &requeued]).status().unwrap().success());
    // Slurm holds a requeued job for two minutes; let it start again at once.
    let _ = cluster.cmd("scontrol").args(["update", &format!("jobid={requeued}"), "StartTime=now"]).status();
    // Cancelled mid-run: it stops after its iteration and Slurm ends it as cancelled, so its
    // dependents can never start. A job of five short iterations may end before the cancel lands
    // on a busy machine; then the next one is cancelled instead.
    let killed_id = ["pretrain/swimmer-snn-bilinear-a0.01-s40", "pretrain/swimmer-snn-bilinear-a0.01-s50"]
        .into_iter()
        .find(|id| {
            if !mid_run(id) {
                return false;
            }
            let job = jobid(&root, id);
            assert!(cluster.cmd("scancel").args(["--full", "--signal=KILL", &job]).status().unwrap().success());
            let start = Instant::now();
            while cluster.state(&job).starts_with("RUNNING") || cluster.state(&job).starts_with("COMPLETING") {
                assert!(start.elapsed() < Duration::from_secs(60), "{id} outlived its cancel: {}", cluster.state(&job));
                std::thread::sleep(Duration::from_millis(20));
            }
            iterations_done(&root.join("runs").join(id)) < 5
        })
        .expect("a pre-training job cancelled between its first and its last iteration");
    // The killed job's dependents wait forever; everything else finishes.
    let blocked = cluster.wait(&root, "the jobs that can run", |s| {
        !s.contains(" queued ") && !s.contains(" running ") && s.contains("blocked")
    });
    assert!(blocked.contains(&format!("{killed_id:<44} failed")), "killed before its end: {blocked}");
    assert!(iterations_done(&requeued_dir) == 5, "the requeued job ran again to its end");
    eprintln!("--status after the kill:\n{blocked}");
    // Submitting again submits only what is unfinished, and replaces the blocked jobs.
    let o = cluster.snn4hrl(&root, &["--backend", "slurm"]);
    assert!(o.status.success(), "{}", text(&o));
    // What is submitted: the killed SNN, its two hierarchies and the figures, and the two
    // hierarchies of a first candidate whose cancel landed just after its last iteration.
    let out = text(&o);
    let unfinished: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with(['p', 's']) && (l.contains(" to run ") || l.contains(" % done ")))
        .collect();
    assert!(unfinished.iter().any(|l| l.starts_with(killed_id)) && [3, 5].contains(&unfinished.len()), "{out}");
    assert!(out.contains(&format!("{} Slurm job(s) submitted", unfinished.len() + 1)), "and the figures: {out}");
    let done = cluster.wait(&root, "every job", |s| s.contains("40 jobs: 40 finished") && s.contains("completed"));
    eprintln!("--status at the end:\n{done}");
    assert_eq!(runs(&root), runs(&local), "the Slurm runs are bitwise the local ones");
    assert!(root.join("gather-benchmark/summary.md").exists() && root.join("gather-benchmark/report.html").exists());
    let log = fs::read_to_string(root.join("logs/pretrain/swimmer-snn-bilinear-a0.01-s30.log")).unwrap();
    assert!(log.matches("swimmer-snn-bilinear-a0.01-s30").count() >= 2, "ran twice: {log}");

    // A job that fails (a member's directory is in the way) keeps its dependents from starting:
    // the exploration over the Multi-policy set, both ways.
    let failing = scratch("failing");
    fs::create_dir_all(failing.join("runs/pretrain/swimmer-multipolicy/policy0/checkpoint.json")).unwrap();
    let tiny = "0.000001";
    let o = cluster.experiment("exploration", tiny, &failing, &["--backend", "slurm"]);
    assert!(o.status.success(), "{}", text(&o));
    let s = cluster.wait_for("exploration", tiny, &failing, "the failure", |s| {
        !s.contains(" queued ") && !s.contains(" running ")
    });
    eprintln!("--status with a failed job:\n{s}");
    assert!(s.contains(&format!("{:<44} failed", "pretrain/swimmer-multipolicy")), "{s}");
    for dependent in ["explore/swimmer-multi-policy", "explore/swimmer-multi-policy-unbroken"] {
        assert!(s.contains(&format!("{dependent:<44} blocked")), "{s}");
        assert!(!failing.join("runs").join(dependent).exists(), "{dependent} never started");
    }
    assert!(s.contains("11 jobs: 2 blocked, 1 failed, 8 finished"), "the other jobs ran: {s}");
    let log = failing.join("logs/pretrain/swimmer-multipolicy.log");
    assert!(
        s.contains("failed: pretrain/swimmer-multipolicy: error: ") && s.contains(&format!("(log: {})", log.display())),
        "the failure is reported with its log: {s}"
    );
    for d in [local, root, failing] {
        fs::remove_dir_all(d).unwrap();
    }
}
