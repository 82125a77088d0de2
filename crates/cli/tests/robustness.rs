//! Runs that cannot collide, die mid-write or stop without a word: one writer per run directory
//! (a second is refused, a killed one's lock is taken over), a write that fails on the
//! file-size limit, and SIGTERM / SIGINT at a safe point, each followed by a `--resume` that ends
//! bitwise where a lone, uninterrupted run ends.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

const BIN: &str = env!("CARGO_BIN_EXE_snn4hrl");

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("snn4hrl-robust-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    d
}

/// A small flat Swimmer run: `iterations` of 1,000 steps on one thread, a 2-unit network (its
/// checkpoint is about 1 kB).
fn args(out: &Path, iterations: usize) -> Vec<String> {
    let iterations = format!("n_iterations={iterations}");
    [
        "pretrain",
        "--preset",
        "swimmer-trpo",
        "--seed",
        "5",
        "--threads",
        "1",
        "--set",
        "batch_size=1000",
        "--set",
        "max_path_length=100",
        "--set",
        "hidden_sizes=[2]",
        "--set",
        &iterations,
        "--visit-rollouts",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn run(args: &[String]) -> Output {
    Command::new(BIN).args(args).output().expect("the snn4hrl binary runs")
}

fn spawn(args: &[String]) -> Child {
    Command::new(BIN).args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().expect("snn4hrl starts")
}

fn resume(dir: &Path) -> Output {
    run(&["pretrain".into(), "--resume".into(), dir.display().to_string()])
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The outcome of a run: progress.csv without its wall-clock columns, and the checkpoint.
fn outcome(dir: &Path) -> (Vec<String>, String) {
    let text = fs::read_to_string(dir.join("progress.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let timing = |h: &str| ["SampleTime", "UpdateTime", "Time"].contains(&h);
    let rows = lines
        .map(|l| l.split(',').zip(&header).filter(|(_, h)| !timing(h)).map(|(c, _)| c).collect::<Vec<_>>().join(","))
        .collect();
    (rows, fs::read_to_string(dir.join("checkpoint.json")).unwrap())
}

fn iterations_done(dir: &Path) -> Option<u64> {
    let text = fs::read_to_string(dir.join("checkpoint.json")).ok()?;
    serde_json::from_str::<serde_json::Value>(&text).ok()?["iterations_done"].as_u64()
}

/// Waits until the run in `dir` has checkpointed `k` iterations (and holds its lock).
fn wait_for_iterations(child: &mut Child, dir: &Path, k: u64) {
    let start = Instant::now();
    while iterations_done(dir).unwrap_or(0) < k {
        assert!(child.try_wait().unwrap().is_none(), "the run ended before iteration {k}");
        assert!(start.elapsed() < Duration::from_secs(120), "no iteration {k} after 2 minutes");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn lone_run(name: &str, iterations: usize) -> (Vec<String>, String) {
    let dir = scratch(name);
    let o = run(&args(&dir, iterations));
    assert!(o.status.success(), "{}", stderr(&o));
    let out = outcome(&dir);
    fs::remove_dir_all(&dir).unwrap();
    out
}

#[test]
fn a_second_writer_is_refused_and_the_first_ends_as_a_lone_run() {
    let want = lone_run("lone-two-writers", 40);
    let dir = scratch("two-writers");
    let mut first = spawn(&args(&dir, 40));
    wait_for_iterations(&mut first, &dir, 1);
    let pid = first.id();
    let csv_before = fs::read(dir.join("params.json")).unwrap();
    let d = dir.display().to_string();
    let second_writers: Vec<Vec<String>> = vec![
        vec!["pretrain".into(), "--resume".into(), d.clone()],
        vec!["train".into(), "--resume".into(), d.clone()],
        {
            let mut a = args(&dir, 40);
            a.push("--force".into());
            a
        },
        // Its plot would go into the run directory.
        vec!["visit".into(), d.clone(), "--rollouts".into(), "2".into(), "--steps".into(), "10".into()],
    ];
    for a in &second_writers {
        let o = run(a);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.contains(&format!("is in use by another snn4hrl process (pid {pid})")), "{a:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    }
    // A plot written elsewhere only reads the run: it needs no lock.
    let elsewhere = scratch("two-writers-plot").with_extension("png");
    let plot: Vec<String> = ["visit", &d, "--rollouts", "2", "--steps", "10", "--out", elsewhere.to_str().unwrap()]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let o = run(&plot);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(elsewhere.is_file());
    fs::remove_file(&elsewhere).unwrap();
    assert!(first.try_wait().unwrap().is_none(), "the first writer was still running during the refusals");
    assert_eq!(fs::read(dir.join("params.json")).unwrap(), csv_before, "the refused writers changed nothing");
    let o = first.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(outcome(&dir), want, "the first writer's results are a lone run's");
    assert_eq!(fs::read_to_string(dir.join(".lock")).unwrap(), "", "a released lock names no one");
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_lock_of_a_killed_writer_is_taken_over_and_the_run_resumes_bitwise() {
    let want = lone_run("lone-stale", 12);
    let dir = scratch("stale");
    let mut writer = spawn(&args(&dir, 12));
    wait_for_iterations(&mut writer, &dir, 2);
    writer.kill().unwrap(); // SIGKILL: no chance to clean up
    writer.wait().unwrap();
    assert_eq!(fs::read_to_string(dir.join(".lock")).unwrap(), writer.id().to_string(), "the dead writer's pid stays");
    let o = resume(&dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(outcome(&dir), want);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_write_past_the_file_size_limit_keeps_the_last_good_iteration_and_resumes_bitwise() {
    let want = lone_run("lone-fsize", 12);
    let dir = scratch("fsize");
    // 2 kB per file (ulimit -f counts 1 kB blocks): the checkpoint (about 1 kB) fits,
    // TensorBoard's event file and progress.csv outgrow it after a few rows.
    let cmd = format!(
        "ulimit -f 2 && exec {BIN} {}",
        args(&dir, 12).iter().map(|a| format!("'{a}'")).collect::<Vec<_>>().join(" ")
    );
    let o = Command::new("bash").args(["-c", &cmd]).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "a failed write is an error, not a kill by SIGXFSZ: {err}");
    let last = err.trim().lines().last().unwrap_or("");
    assert!(last.starts_with("error: iteration ") && last.contains("was not saved"), "{err}");
    assert!(last.contains("File too large"), "{err}");
    assert!(last.contains(&format!("continue with: snn4hrl pretrain --resume {}", dir.display())), "{err}");
    let k = iterations_done(&dir).expect("the last good checkpoint is whole");
    assert!((1..12).contains(&k), "stopped part-way, at {k}");
    assert!(!dir.join("checkpoint.json.tmp").exists(), "no half-written file left behind");
    let o = resume(&dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(outcome(&dir), want);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sigterm_and_sigint_stop_at_a_safe_point_and_resume_bitwise() {
    let want = lone_run("lone-signal", 30);
    for (signal, code) in [(Signal::SIGTERM, 143), (Signal::SIGINT, 130)] {
        let dir = scratch(&format!("signal-{signal}"));
        let mut child = spawn(&args(&dir, 30));
        wait_for_iterations(&mut child, &dir, 2);
        kill(Pid::from_raw(child.id() as i32), signal).unwrap();
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{signal}: {err}");
        let k = iterations_done(&dir).unwrap();
        assert!(k < 30, "stopped before the end ({k})");
        let expected =
            format!("stopped after iteration {k}; continue with: snn4hrl pretrain --resume {}", dir.display());
        assert_eq!(err.trim().lines().last(), Some(expected.as_str()), "{err}");
        assert_eq!(outcome(&dir).0.len() as u64, k, "progress.csv holds the checkpoint's iterations");
        let o = resume(&dir);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(outcome(&dir), want, "{signal}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
