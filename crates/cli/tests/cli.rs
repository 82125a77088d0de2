//! End-to-end checks of the `snn4hrl` binary on tiny budgets: every output file of `pretrain`,
//! `visit` on the result, determinism (same seed twice, 1 vs 2 threads), and clear errors with
//! exit code 2 that leave existing files alone.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_snn4hrl");
/// Wall-clock columns of progress.csv, excluded when comparing runs.
const TIMING_COLUMNS: [&str; 3] = ["SampleTime", "UpdateTime", "Time"];

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("snn4hrl-test-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    d
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("the snn4hrl binary runs")
}

fn tiny_pretrain(out: &Path, preset: &str, threads: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "pretrain",
        "--preset",
        preset,
        "--seed",
        "3",
        "--threads",
        threads,
        "--set",
        "batch_size=600",
        "--set",
        "max_path_length=100",
        "--set",
        "n_iterations=3",
        "--visit-rollouts",
        "6",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

/// progress.csv rows without the timing columns.
fn csv_without_timing(path: &Path) -> Vec<Vec<String>> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len()).filter(|&i| !TIMING_COLUMNS.contains(&header[i])).collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| cells[i].to_string()).collect()
        })
        .collect()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn pretrain_writes_every_output_and_visit_reads_it() {
    let dir = scratch("smoke");
    let o = tiny_pretrain(&dir, "swimmer-snn-bilinear-mi", "2", &[]);
    assert!(o.status.success(), "pretrain failed: {}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("visitation plot:"), "{stdout}");
    assert!(stdout.contains("I(Z; C) grid estimate"), "{stdout}");
    // Beside the grid's estimate, the bound of an MLP posterior fitted to the same rollouts: a
    // lower bound on I(Z; C), so at most ln 6, and at least about 0 (the uniform posterior's).
    let bound: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("I(Z; C) bound of an MLP posterior fitted to these rollouts"))
        .and_then(|rest| rest.rsplit(": ").next()?.strip_suffix(" nats")?.parse().ok())
        .unwrap_or_else(|| panic!("no MLP bound: {stdout}"));
    assert!((-0.01..=6f64.ln()).contains(&bound), "{bound}");

    let params: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("params.json")).unwrap()).unwrap();
    assert_eq!(params["preset"], "swimmer-snn-bilinear-mi");
    assert_eq!(params["config"]["batch_size"], 600);
    assert_eq!(params["config"]["mi_bonus_coef"], 0.01);
    assert_eq!(params["config"]["seed"], 3);

    let csv = fs::read_to_string(dir.join("progress.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "Iteration",
        "AverageReturn",
        "TrueAverageReturn",
        "StdReturn",
        "MaxReturn",
        "MinReturn",
        "AverageDiscountedReturn",
        "NumTrajs",
        "Entropy",
        "Perplexity",
        "ExplainedVariance",
        "LossBefore",
        "LossAfter",
        "MeanKL",
        "dLoss",
        "VisitedCells",
        "EnvSteps",
        "Time",
        "TrueAverageReturn_latent5",
    ] {
        assert!(header.contains(&col), "missing column {col}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len());
        assert_eq!(r[col("Iteration")], i.to_string());
        // 600 steps of paths of 100 → 6 paths, 600 steps per iteration.
        assert_eq!(r[col("NumTrajs")], "6");
        assert_eq!(r[col("EnvSteps")], ((i + 1) * 600).to_string());
        let true_ret: f64 = r[col("TrueAverageReturn")].parse().unwrap();
        let ret: f64 = r[col("AverageReturn")].parse().unwrap();
        assert!(true_ret.is_finite() && ret < true_ret, "the MI bonus is ≤ 0 and lowers the return");
        let kl: f64 = r[col("MeanKL")].parse().unwrap();
        assert!((0.0..=0.01).contains(&kl), "KL {kl} within δ");
    }

    let ck: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("checkpoint.json")).unwrap()).unwrap();
    assert_eq!(ck["format"], "snn4hrl-checkpoint");
    assert_eq!(ck["iterations_done"], 3);
    assert_eq!(ck["obs_dim"], 8);
    // (62·32+32) + (32·32+32) + (32·2+2) + 2 (log_std) = 2016 + 1056 + 66 + 2 = 3140 parameters.
    assert_eq!(ck["params"].as_array().unwrap().len(), 3140);

    let png = fs::read(dir.join("visitation.png")).unwrap();
    assert!(png.len() > 10_000 && png.starts_with(b"\x89PNG\r\n\x1a\n"), "visitation.png is a real PNG");
    assert!(!dir.join("visitation.tmp.png").exists() && !dir.join("checkpoint.json.tmp").exists());

    let out_png = dir.join("again.png");
    let o =
        run(&["visit", dir.to_str().unwrap(), "--rollouts", "12", "--steps", "50", "--out", out_png.to_str().unwrap()]);
    assert!(o.status.success(), "visit failed: {}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        table.lines().filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit())).count(),
        6,
        "{table}"
    );
    assert!(fs::read(&out_png).unwrap().starts_with(b"\x89PNG"));

    // A random manager over these skills, and Gaussian exploration, on tiny budgets.
    let o = run(&["explore", "--skills", dir.to_str().unwrap(), "--steps", "600", "--switch-time", "100"]);
    assert!(o.status.success(), "explore --skills failed: {}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("visited CoM bounding box"));
    assert!(fs::read(dir.join("explore.png")).unwrap().starts_with(b"\x89PNG"));
    let gauss_png = dir.join("gauss.png");
    let o = run(&["explore", "--gaussian", "--robot", "snake", "--steps", "300", "--out", gauss_png.to_str().unwrap()]);
    assert!(o.status.success(), "explore --gaussian failed: {}", stderr(&o));
    assert!(fs::read(&gauss_png).unwrap().starts_with(b"\x89PNG"));
    fs::remove_dir_all(&dir).unwrap();
}

/// The bounding box `[x_lo, x_hi, y_lo, y_hi]` that `explore` prints.
fn explore_box(args: &[&str]) -> [f64; 4] {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let line = out.lines().find(|l| l.starts_with("visited CoM bounding box")).expect("a box");
    let nums: Vec<f64> =
        line.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-')).filter_map(|t| t.parse().ok()).collect();
    [nums[0], nums[1], nums[2], nums[3]]
}

#[test]
fn explore_restarts_each_path_at_the_origin_unless_unbroken() {
    let png = scratch("explore-paths").with_extension("png");
    let p = png.to_str().unwrap();
    let gauss = ["explore", "--gaussian", "--steps", "2000", "--out", p];
    // Paths of one step: every CoM is one control step (0.05 s) from a reset near the origin.
    let one = explore_box(&[&gauss[..], &["--path-length", "1"]].concat());
    assert!(one.iter().all(|v| v.abs() < 0.1), "{one:?}");
    // One unbroken rollout drifts much further in the same number of steps.
    let unbroken = explore_box(&[&gauss[..], &["--unbroken"]].concat());
    let span = |b: [f64; 4]| (b[1] - b[0]).max(b[3] - b[2]);
    assert!(span(unbroken) > 3.0 * span(one), "{unbroken:?} against {one:?}");
    // A single path as long as the rollout is the unbroken rollout.
    assert_eq!(explore_box(&[&gauss[..], &["--path-length", "2000"]].concat()), unbroken);
    let o = run(&[&gauss[..], &["--path-length", "10", "--unbroken"]].concat());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let _ = fs::remove_file(&png);
}

#[test]
fn same_seed_same_rows_for_any_thread_count() {
    // On both physics: the planar solver (the default) and MuJoCo.
    for physics in ["mujoco", "planar"] {
        let set = format!("physics={physics}");
        let (a, b, c) = (
            scratch(&format!("det-a-{physics}")),
            scratch(&format!("det-b-{physics}")),
            scratch(&format!("det-c-{physics}")),
        );
        for (dir, threads) in [(&a, "1"), (&b, "1"), (&c, "2")] {
            let o = tiny_pretrain(dir, "snake-snn-bilinear-mi", threads, &["--set", &set]);
            assert!(o.status.success(), "{}", stderr(&o));
        }
        assert!(fs::read_to_string(a.join("params.json")).unwrap().contains(&format!("\"physics\": \"{physics}\"")));
        let rows = csv_without_timing(&a.join("progress.csv"));
        assert_eq!(rows.len(), 3);
        assert_eq!(rows, csv_without_timing(&b.join("progress.csv")), "{physics}: same seed twice");
        assert_eq!(rows, csv_without_timing(&c.join("progress.csv")), "{physics}: 1 thread vs 2 threads");
        let ck = |d: &Path| fs::read_to_string(d.join("checkpoint.json")).unwrap();
        assert_eq!(ck(&a), ck(&c), "{physics}: identical final policies");
        for dir in [a, b, c] {
            fs::remove_dir_all(dir).unwrap();
        }
    }
    let a = scratch("det-a");
    let o = tiny_pretrain(&a, "snake-snn-bilinear-mi", "1", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = csv_without_timing(&a.join("progress.csv"));
    // A different seed gives different rows (the comparison above can fail).
    let d = scratch("det-d");
    let o = run(&[
        "pretrain",
        "--preset",
        "snake-snn-bilinear-mi",
        "--seed",
        "4",
        "--set",
        "batch_size=600",
        "--set",
        "max_path_length=100",
        "--set",
        "n_iterations=3",
        "--visit-rollouts",
        "6",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_ne!(rows, csv_without_timing(&d.join("progress.csv")));
    for dir in [a, d] {
        fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn bad_input_is_a_clear_error_with_exit_code_2_and_changes_nothing() {
    let dir = scratch("bad");
    fs::create_dir_all(&dir).unwrap();
    fs::write(dir.join("keep.txt"), "precious").unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["pretrain", "--preset", "swimmer-nope"], "unknown preset `swimmer-nope`"),
        (vec!["pretrain", "--preset", "swimmer-trpo", "--set", "batch=3"], "unknown key `batch`"),
        (vec!["pretrain", "--preset", "swimmer-trpo", "--set", "batch_size=lots"], "batch_size"),
        (vec!["pretrain", "--preset", "swimmer-trpo", "--set", "batch_size=0"], "batch_size must be in 1..="),
        (vec!["pretrain", "--preset", "swimmer-snn-bilinear", "--set", "num_skills=0"], "needs num_skills ≥ 1"),
        (vec!["pretrain", "--preset", "swimmer-trpo", "--set", "max_kl=-1"], "max_kl must be in (0, 1], got -1"),
        (
            vec!["pretrain", "--preset", "swimmer-snn-bilinear", "--set", "mesh_density=0"],
            "mesh_density must be in (0, 1000], got 0",
        ),
        (vec!["pretrain", "--preset", "swimmer-trpo", "--set", "robot=octopus"], "unknown robot `octopus`"),
        (vec!["pretrain", "--preset", "swimmer-trpo", "--set", "max_kl=5"], "max_kl must be in (0, 1], got 5"),
        (
            vec!["pretrain", "--preset", "swimmer-trpo", "--set", "goal_reward=1e300"],
            "goal_reward must be in [-1e9, 1e9], got 1e300",
        ),
        (vec!["pretrain", "--preset", "swimmer-trpo", "--set", "cg_iters=100000"], "must be in 1..=1000"),
        (vec!["pretrain", "--preset", "swimmer-trpo", "--set", "n_iterations=0"], "n_iterations must be in 1..="),
        (vec!["pretrain", "--preset", "swimmer-trpo", "--threads", "100000"], "--threads 100000 is more than"),
        (vec!["visit", dir.to_str().unwrap(), "--threads", "100000"], "--threads 100000 is more than"),
        (vec!["train", "--preset", "swimmer-maze0-com", "--visit-rollouts", "0"], "--visit-rollouts must be ≥ 1"),
        // Refused before any work: 10⁸ steps of batch would need hundreds of GiB.
        (vec!["pretrain", "--preset", "swimmer-trpo", "--set", "batch_size=100000000"], "this run needs about"),
        (
            vec!["pretrain", "--preset", "swimmer-trpo", "--set", "max_path_length=100000000"],
            "lower batch_size, max_path_length",
        ),
        (
            vec!["pretrain", "--preset", "swimmer-trpo", "--out", dir.to_str().unwrap()],
            "already exists and is not empty",
        ),
        (vec!["visit", dir.to_str().unwrap()], "not a run directory"),
    ];
    for (args, want) in cases {
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: expected `{want}` in: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    }
    let names: Vec<_> = fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("keep.txt")], "nothing written into the directory");
    assert_eq!(fs::read_to_string(dir.join("keep.txt")).unwrap(), "precious");

    // A corrupt checkpoint in an otherwise valid run directory.
    let run_dir = scratch("corrupt");
    let o = tiny_pretrain(&run_dir, "swimmer-trpo", "1", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let full = fs::read_to_string(run_dir.join("checkpoint.json")).unwrap();
    // explore --skills refuses a flat policy.
    let o = run(&["explore", "--skills", run_dir.to_str().unwrap(), "--steps", "10"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("holds a flat policy"), "{}", stderr(&o));
    fs::write(run_dir.join("checkpoint.json"), &full[..full.len() / 2]).unwrap();
    let o = run(&["visit", run_dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("corrupt"), "{}", stderr(&o));
    fs::remove_dir_all(&dir).unwrap();
    fs::remove_dir_all(&run_dir).unwrap();
}

#[test]
fn the_ant_pretrains_and_falls_out_of_episodes() {
    let dir = scratch("ant");
    let o = run(&[
        "pretrain",
        "--preset",
        "ant-snn-bilinear-mi",
        "--set",
        "batch_size=600",
        "--set",
        "max_path_length=200",
        "--set",
        "n_iterations=2",
        "--visit-rollouts",
        "6",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let ck: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("checkpoint.json")).unwrap()).unwrap();
    assert_eq!(
        (ck["obs_dim"].as_u64(), ck["action_dim"].as_u64()),
        (Some(27), Some(8)),
        "the paper's 27-dimensional Ant"
    );
    let rows = csv_without_timing(&dir.join("progress.csv"));
    assert_eq!(rows.len(), 2);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn presets_lists_paper_and_code_variants() {
    let o = run(&["presets"]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    for name in [
        "swimmer-trpo ",
        "swimmer-snn-concat ",
        "swimmer-snn-bilinear ",
        "swimmer-snn-bilinear-mi ",
        "swimmer-snn-bilinear-mi-code ",
        "snake-trpo ",
        "snake-snn-bilinear-mi ",
        "snake-snn-bilinear-mi-code ",
    ] {
        assert!(s.lines().any(|l| l.starts_with(name)), "missing {name}");
    }
    assert!(s.lines().all(|l| l.contains('[')), "every preset names its source");
}

#[test]
fn presets_of_a_run_prints_the_arguments_that_configure_it_again() {
    let dir = scratch("presets-of");
    let first = dir.join("first");
    assert!(tiny_pretrain(&first, "swimmer-snn-bilinear-mi", "1", &["--set", "mi_bonus_coef=0.1"]).status.success());
    let o = run(&["presets", "--of", first.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = String::from_utf8(o.stdout).unwrap();
    assert_eq!(
        line.trim(),
        "--preset swimmer-snn-bilinear-mi --seed 3 --set batch_size=600 --set max_path_length=100 \
         --set mi_bonus_coef=0.1 --set n_iterations=3"
    );
    // Those arguments make the same configuration.
    let again = dir.join("again");
    let mut args = vec!["pretrain", "--threads", "1", "--visit-rollouts", "6", "--out", again.to_str().unwrap()];
    args.extend(line.split_whitespace());
    assert!(run(&args).status.success());
    let config = |d: &Path| {
        let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.join("params.json")).unwrap()).unwrap();
        v["config"].clone()
    };
    assert_eq!(config(&again), config(&first));
    // A hierarchy's arguments name its skills too.
    let manager = dir.join("manager");
    assert!(tiny_hier(&manager, "swimmer-gather-hier", &first, 1).status.success());
    let o = run(&["presets", "--of", manager.to_str().unwrap()]);
    let line = String::from_utf8(o.stdout).unwrap();
    let skills = line.split_whitespace().skip_while(|a| *a != "--skills").nth(1).unwrap_or_else(|| panic!("{line}"));
    assert_eq!(Path::new(skills), fs::canonicalize(&first).unwrap(), "{line}");
    assert!(line.starts_with("--preset swimmer-gather-hier --seed "), "{line}");
    let o = run(&["presets", "--of", dir.join("none").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_decides_whether_some_runs_beat_others() {
    let dir = scratch("compare");
    // Four runs that reach the goal more and more, four that never do: each a progress.csv.
    let curve = |name: &str, rates: [f64; 3]| {
        let d = dir.join(name);
        fs::create_dir_all(&d).unwrap();
        let rows: String = rates.iter().enumerate().map(|(i, r)| format!("{i},{},{r}\n", 1000 * (i + 1))).collect();
        fs::write(d.join("progress.csv"), format!("Iteration,EnvSteps,SuccessRate\n{rows}")).unwrap();
        d
    };
    let good: Vec<PathBuf> = (0..4).map(|i| curve(&format!("good/{i}"), [0.0, 0.2 + 0.1 * i as f64, 0.5])).collect();
    let bad: Vec<PathBuf> = (0..4).map(|i| curve(&format!("bad/{i}"), [0.0, 0.0, 0.01 * i as f64])).collect();
    let args = |first: &[PathBuf], second: &[PathBuf]| {
        let mut a: Vec<String> = vec!["compare".into()];
        a.extend(first.iter().map(|p| p.display().to_string()));
        a.push("--against".into());
        a.extend(second.iter().map(|p| p.display().to_string()));
        a.extend(["--key".into(), "SuccessRate".into()]);
        a
    };
    let text = |a: Vec<String>| {
        let o = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let s = text(args(&good, &bad));
    assert!(s.starts_with("SuccessRate: 4 runs against 4 runs; claim: the first is higher"), "{s}");
    // Separated four against four: p = 2 / C(8, 4) = 0.0286 on both measures.
    let line = |s: &str, m: &str| s.lines().find(|l| l.starts_with(m)).unwrap().to_string();
    let fin = line(&s, "final (mean)");
    assert!(fin.contains("0.0286") && fin.ends_with("reproduced"), "{s}");
    assert!(line(&s, "area (mean)").ends_with("reproduced"), "{s}");
    // The other way round it is contradicted.
    assert!(line(&text(args(&bad, &good)), "final (mean)").ends_with("contradicted"));
    // A directory of runs stands for its runs.
    let s = text(args(&[dir.join("good")], &[dir.join("bad")]));
    assert!(s.starts_with("SuccessRate: 4 runs against 4 runs") && line(&s, "final (mean)").contains("0.0286"), "{s}");
    // Two runs a side cannot reach p < 0.05.
    assert!(line(&text(args(&good[..2], &bad[..2])), "final (mean)").ends_with("undecided"));
    let o = run(&["compare", good[0].to_str().unwrap(), "--against", bad[0].to_str().unwrap(), "--key", "SuccessRate"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o).trim(), "error: compare needs at least two runs on each side (got 1 and 1)");
    let o = run(&[
        "compare",
        good[0].to_str().unwrap(),
        good[1].to_str().unwrap(),
        "--against",
        bad[0].to_str().unwrap(),
        bad[1].to_str().unwrap(),
        "--key",
        "Nope",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).lines().count() == 1 && stderr(&o).contains("no column `Nope`"), "{}", stderr(&o));
    fs::remove_dir_all(&dir).unwrap();
}

/// Runs `args(out)` to completion once, then five times killed with SIGKILL at pseudo-random
/// moments spread over the run and resumed with `resume_cmd`; every resumed run must reach the
/// same rows and checkpoint. Returns the reference rows and checkpoint.
fn kill_and_resume(name: &str, args: &dyn Fn(&Path) -> Vec<String>, resume_cmd: &str) -> (Vec<Vec<String>>, String) {
    let reference = scratch(&format!("{name}-ref"));
    let started = std::time::Instant::now();
    let o = Command::new(BIN).args(args(&reference)).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let full_secs = started.elapsed().as_secs_f64();
    let want_rows = csv_without_timing(&reference.join("progress.csv"));
    let want_ck = fs::read_to_string(reference.join("checkpoint.json")).unwrap();
    let seed = std::process::id() as u64;
    let mut x = seed;
    let fractions: Vec<f64> = (0..5)
        .map(|i| {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (i as f64 + (x >> 11) as f64 / (1u64 << 53) as f64) / 5.0
        })
        .collect();
    eprintln!("{name}: kill fractions (seed {seed}): {fractions:?}");
    for (k, f) in fractions.iter().enumerate() {
        let dir = scratch(&format!("{name}-{k}"));
        let mut child = Command::new(BIN)
            .args(args(&dir))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_secs_f64(f * full_secs));
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        if !dir.join("params.json").exists() {
            eprintln!("{name}: kill at {f:.2}: before params.json, nothing to resume");
            continue;
        }
        let at = fs::read_to_string(dir.join("checkpoint.json"))
            .ok()
            .and_then(|c| serde_json::from_str::<serde_json::Value>(&c).ok())
            .map(|c| c["iterations_done"].to_string())
            .unwrap_or_else(|| "none".into());
        eprintln!("{name}: kill at {f:.2}: checkpoint at iteration {at}");
        let o = run(&[resume_cmd, "--resume", dir.to_str().unwrap(), "--threads", "1"]);
        assert!(o.status.success(), "resume after {f:.2} of the run: {}", stderr(&o));
        assert_eq!(csv_without_timing(&dir.join("progress.csv")), want_rows, "rows after a kill at {f:.2}");
        assert_eq!(fs::read_to_string(dir.join("checkpoint.json")).unwrap(), want_ck, "policy after a kill at {f:.2}");
        assert!(dir.join("visitation.png").exists());
        fs::remove_dir_all(&dir).unwrap();
    }
    fs::remove_dir_all(&reference).unwrap();
    (want_rows, want_ck)
}

#[test]
fn killed_at_random_moments_then_resumed_matches_an_uninterrupted_run() {
    let args = |out: &Path| -> Vec<String> {
        [
            "pretrain",
            "--preset",
            "swimmer-snn-bilinear-mi",
            "--seed",
            "8",
            "--threads",
            "2",
            "--set",
            "batch_size=400",
            "--set",
            "max_path_length=100",
            "--set",
            "n_iterations=8",
            "--visit-rollouts",
            "6",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let (want_rows, want_ck) = kill_and_resume("resume", &args, "pretrain");
    assert_eq!(want_rows.len(), 8);
    // A crash state built by hand, independent of timing: checkpoint after iteration 3, the row
    // of iteration 3 written (its checkpoint "never happened"), and a torn fifth row.
    let crashed = scratch("resume-crafted");
    let mut a = args(&crashed);
    let n = a.iter().position(|s| s == "n_iterations=8").unwrap();
    a[n] = "n_iterations=3".into();
    let o = Command::new(BIN).args(&a).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let params = fs::read_to_string(crashed.join("params.json")).unwrap();
    fs::write(crashed.join("params.json"), params.replace("\"n_iterations\": 3", "\"n_iterations\": 8")).unwrap();
    let mut csv = fs::read_to_string(crashed.join("progress.csv")).unwrap();
    let row2 = csv.lines().last().unwrap().to_string();
    csv.push_str(&format!("{}\n", row2.replacen("2,", "3,", 1)));
    csv.push_str("4,0.123");
    fs::write(crashed.join("progress.csv"), csv).unwrap();
    let o = run(&["pretrain", "--resume", crashed.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(csv_without_timing(&crashed.join("progress.csv")), want_rows);
    assert_eq!(fs::read_to_string(crashed.join("checkpoint.json")).unwrap(), want_ck);
    fs::remove_dir_all(&crashed).unwrap();
}

#[test]
fn hier_killed_at_random_moments_then_resumed_matches_an_uninterrupted_run() {
    let snn = tiny_skills("hier-kill-snn", "swimmer-snn-bilinear-mi");
    let skills = snn.to_str().unwrap().to_string();
    let args = move |out: &Path| -> Vec<String> {
        [
            "hier",
            "--preset",
            "swimmer-gather-hier",
            "--skills",
            &skills,
            "--seed",
            "4",
            "--threads",
            "2",
            "--set",
            "batch_size=600",
            "--set",
            "max_path_length=200",
            "--set",
            "switch_time=10",
            "--set",
            "n_iterations=8",
            "--visit-rollouts",
            "2",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    assert_eq!(kill_and_resume("hier-kill", &args, "hier").0.len(), 8);
    fs::remove_dir_all(&snn).unwrap();
}

#[test]
fn a_run_from_before_the_physics_key_resumes_on_mujoco_bitwise() {
    // Reference: three iterations on MuJoCo. The old run: two iterations whose params.json lacks
    // the key (as every run made before it did), told to go on to three.
    let (reference, old) = (scratch("pre-key-reference"), scratch("pre-key-old"));
    let o = tiny_pretrain(&reference, "swimmer-snn-bilinear-mi", "2", &["--set", "physics=mujoco"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o =
        tiny_pretrain(&old, "swimmer-snn-bilinear-mi", "2", &["--set", "physics=mujoco", "--set", "n_iterations=2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let params = fs::read_to_string(old.join("params.json")).unwrap();
    let stripped: String = params
        .lines()
        .filter(|l| !l.contains("\"physics\""))
        .map(|l| if l.contains("\"n_iterations\"") { l.replace('2', "3") } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(!stripped.contains("physics") && stripped.contains("\"n_iterations\": 3"), "{stripped}");
    fs::write(old.join("params.json"), stripped).unwrap();
    let o = run(&["pretrain", "--resume", old.to_str().unwrap(), "--threads", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(csv_without_timing(&old.join("progress.csv")), csv_without_timing(&reference.join("progress.csv")));
    let ck = |d: &Path| fs::read_to_string(d.join("checkpoint.json")).unwrap();
    assert_eq!(ck(&old), ck(&reference), "the resumed iteration ran on MuJoCo");
    for d in [reference, old] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn a_run_whose_latent_switches_within_a_rollout_resumes_bitwise_and_differs_from_one_latent_a_rollout() {
    let (reference, part, once) =
        (scratch("switching-reference"), scratch("switching-part"), scratch("switching-once"));
    // The released code's name for the key works too.
    let every = ["--set", "switch_lat_every=25"];
    let o = tiny_pretrain(&reference, "swimmer-snn-bilinear-mi-switching", "2", &every);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = tiny_pretrain(
        &part,
        "swimmer-snn-bilinear-mi-switching",
        "1",
        &[&every[..], &["--set", "n_iterations=2"]].concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let params = fs::read_to_string(part.join("params.json")).unwrap();
    assert!(params.contains("\"switch_latent_every\": 25"), "{params}");
    fs::write(part.join("params.json"), params.replace("\"n_iterations\": 2", "\"n_iterations\": 3")).unwrap();
    let o = run(&["pretrain", "--resume", part.to_str().unwrap(), "--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = csv_without_timing(&reference.join("progress.csv"));
    assert_eq!(csv_without_timing(&part.join("progress.csv")), rows);
    let ck = |d: &Path| fs::read_to_string(d.join("checkpoint.json")).unwrap();
    assert_eq!(ck(&part), ck(&reference));
    // The same seed with one latent a rollout learns from other batches.
    let o = tiny_pretrain(&once, "swimmer-snn-bilinear-mi", "2", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(csv_without_timing(&once.join("progress.csv")), rows);
    // A flat policy has no latent to switch: one line, exit 2, no directory.
    let bad = scratch("switching-bad");
    let o = tiny_pretrain(&bad, "swimmer-trpo", "1", &every);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("switch_latent_every > 0 needs a latent"), "{}", stderr(&o));
    assert!(!bad.exists());
    for d in [reference, part, once] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn an_mlp_posterior_run_logs_both_estimates_and_resumes_bitwise() {
    let (reference, part) = (scratch("mlp-posterior-reference"), scratch("mlp-posterior-part"));
    let o = tiny_pretrain(&reference, "swimmer-snn-bilinear-mi-mlp", "2", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = tiny_pretrain(&part, "swimmer-snn-bilinear-mi-mlp", "2", &["--set", "n_iterations=2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let params = fs::read_to_string(part.join("params.json")).unwrap();
    fs::write(part.join("params.json"), params.replace("\"n_iterations\": 2", "\"n_iterations\": 3")).unwrap();
    let o = run(&["pretrain", "--resume", part.to_str().unwrap(), "--threads", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = csv_without_timing(&reference.join("progress.csv"));
    assert_eq!(csv_without_timing(&part.join("progress.csv")), rows, "the classifier's fit resumed where it was");
    let ck = |d: &Path| fs::read_to_string(d.join("checkpoint.json")).unwrap();
    assert_eq!(ck(&part), ck(&reference));
    let ck: serde_json::Value = serde_json::from_str(&ck(&reference)).unwrap();
    assert_eq!(ck["posterior"].as_array().map(|p| p.len()), Some(2 * 32 + 32 + 32 * 32 + 32 + 32 * 6 + 6));
    // With the heading too, the classifier reads (x, y, cos θ, sin θ).
    let heading = scratch("mlp-posterior-heading");
    let o = tiny_pretrain(&heading, "swimmer-snn-bilinear-mi-mlp-heading", "2", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let held: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(heading.join("checkpoint.json")).unwrap()).unwrap();
    assert_eq!(held["posterior"].as_array().map(|p| p.len()), Some(4 * 32 + 32 + 32 * 32 + 32 + 32 * 6 + 6));
    // Both estimates of I(Z; C) are logged, each in [0, ln 6].
    let text = fs::read_to_string(reference.join("progress.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for column in ["MutualInformation", "PosteriorMutualInformation"] {
        let i = header.iter().position(|h| *h == column).unwrap_or_else(|| panic!("no {column} in {header:?}"));
        for line in text.lines().skip(1) {
            let v: f64 = line.split(',').nth(i).unwrap().parse().unwrap();
            assert!((-1e-9..=6f64.ln() + 1e-9).contains(&v), "{column} {v}");
        }
    }
    // A posterior it does not know: one line, exit 2, no directory.
    let bad = scratch("mlp-posterior-bad");
    let o = run(&[
        "pretrain",
        "--preset",
        "swimmer-snn-bilinear-mi",
        "--set",
        "mi_posterior=knn",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!bad.exists());
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("mi_posterior must be `grid` or `mlp`, got `knn`"), "{}", stderr(&o));
    for d in [reference, part, heading] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn resume_refuses_a_foreign_or_broken_directory() {
    let dir = scratch("resume-bad");
    fs::create_dir_all(&dir).unwrap();
    let o = run(&["pretrain", "--resume", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a run directory"), "{}", stderr(&o));
    // --resume with settings that would change the run is refused by the argument parser.
    let o = run(&["pretrain", "--resume", dir.to_str().unwrap(), "--set", "batch_size=3"]);
    assert_eq!(o.status.code(), Some(2));
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn train_runs_flat_trpo_on_the_downstream_tasks() {
    for (preset, obs_dim) in [
        ("swimmer-maze0-com", 48),
        ("snake-maze2-trpo", 52),
        ("swimmer-gather-com", 28),
        ("snake-gather-benchmark-trpo", 32),
    ] {
        // (obs = robot ego obs + 2 × sensor bins.)
        let dir = scratch(preset);
        let o = run(&[
            "train",
            "--preset",
            preset,
            "--set",
            "batch_size=300",
            "--set",
            "max_path_length=100",
            "--set",
            "n_iterations=2",
            "--visit-rollouts",
            "2",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{preset}: {}", stderr(&o));
        let csv = fs::read_to_string(dir.join("progress.csv")).unwrap();
        assert!(csv.lines().next().unwrap().contains("SuccessRate"));
        assert_eq!(csv.lines().count(), 3, "{preset}: header + 2 rows");
        let ck: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(dir.join("checkpoint.json")).unwrap()).unwrap();
        assert_eq!(ck["obs_dim"], obs_dim, "{preset}");
        assert!(fs::read(dir.join("visitation.png")).unwrap().starts_with(b"\x89PNG"));
        fs::remove_dir_all(&dir).unwrap();
    }
    // Each subcommand keeps to its own kind of run.
    let o = run(&["pretrain", "--preset", "swimmer-maze0-com"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("snn4hrl train"), "{}", stderr(&o));
    let o = run(&["train", "--preset", "swimmer-snn-bilinear-mi"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("flat Gaussian policy"), "{}", stderr(&o));
    let o = run(&["train", "--preset", "swimmer-maze0-com", "--set", "task=maze9"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unknown task `maze9`"), "{}", stderr(&o));
}

/// A tiny pre-trained SNN (or flat policy) to use as skills.
fn tiny_skills(name: &str, preset: &str) -> PathBuf {
    let dir = scratch(name);
    let o = run(&[
        "pretrain",
        "--preset",
        preset,
        "--set",
        "batch_size=400",
        "--set",
        "max_path_length=100",
        "--set",
        "n_iterations=1",
        "--visit-rollouts",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    dir
}

fn tiny_hier(out: &Path, preset: &str, skills: &Path, iterations: usize) -> Output {
    tiny_hier_with(out, preset, skills, iterations, &[])
}

/// [`tiny_hier`] with `extra` arguments after its own.
fn tiny_hier_with(out: &Path, preset: &str, skills: &Path, iterations: usize, extra: &[&str]) -> Output {
    let iterations = format!("n_iterations={iterations}");
    let mut args = vec![
        "hier",
        "--preset",
        preset,
        "--skills",
        skills.to_str().unwrap(),
        "--seed",
        "2",
        "--set",
        "batch_size=400",
        "--set",
        "max_path_length=200",
        "--set",
        "switch_time=20",
        "--set",
        &iterations,
        "--visit-rollouts",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn hier_trains_a_manager_over_snn_and_multi_policy_skills() {
    let snn = tiny_skills("hier-snn", "swimmer-snn-bilinear-mi");
    for preset in ["swimmer-maze0-hier", "swimmer-gather-hier"] {
        let dir = scratch(&format!("hier-{preset}"));
        let o = tiny_hier(&dir, preset, &snn, 2);
        assert!(o.status.success(), "{preset}: {}", stderr(&o));
        let rows = csv_without_timing(&dir.join("progress.csv"));
        assert_eq!(rows.len(), 2);
        let ck: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(dir.join("checkpoint.json")).unwrap()).unwrap();
        assert_eq!(ck["policy"]["kind"], "categorical");
        assert_eq!(ck["action_dim"], 6, "one choice per SNN latent");
        let params: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(dir.join("params.json")).unwrap()).unwrap();
        assert!(params["skills"].as_str().unwrap().ends_with("hier-snn"));
        assert!(fs::read(dir.join("visitation.png")).unwrap().starts_with(b"\x89PNG"));
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(stdout.contains("skill choices:"));
        // Where the final rollouts' substeps ran: the Swimmer's 50 substeps per robot step.
        let substeps: u64 = stdout
            .lines()
            .find_map(|l| l.strip_prefix("physics planar: ")?.split(' ').next()?.parse().ok())
            .unwrap_or_else(|| panic!("{preset}: no physics line in {stdout}"));
        assert!(substeps > 0 && substeps.is_multiple_of(50), "{preset}: {substeps} substeps");
        // Gather logs the objects caught; the final rollouts' table adds up (no CoM reward in
        // the hierarchy's task: return = apples − bombs).
        let header = fs::read_to_string(dir.join("progress.csv")).unwrap().lines().next().unwrap().to_string();
        assert_eq!(header.contains("AverageApples,AverageBombs"), preset.contains("gather"), "{header}");
        let table = fs::read_to_string(dir.join("rollouts.csv")).unwrap();
        let mut lines = table.lines();
        assert_eq!(lines.next(), Some("Rollout,Decisions,SkillChanges,EndedByTask,Return,Apples,Bombs"));
        let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
        assert_eq!(rows.len(), 2, "one row per --visit-rollouts");
        for r in &rows {
            assert!(r[1] >= 1.0 && r[1] <= 10.0, "decisions ≤ max path 200 / T 20: {r:?}");
            assert!(r[2] < r[1], "skill changes < decisions: {r:?}");
            assert_eq!(r[4], r[5] - r[6], "return = apples − bombs: {r:?}");
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    // Multi-policy: two flat members trained by `multipolicy`, then a manager over them.
    let set = scratch("hier-multi");
    let o = run(&[
        "multipolicy",
        "--preset",
        "swimmer-trpo",
        "--k",
        "2",
        "--set",
        "batch_size=400",
        "--set",
        "max_path_length=100",
        "--set",
        "n_iterations=1",
        "--out",
        set.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let list: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(set.join("skillset.json")).unwrap()).unwrap();
    assert_eq!(list["runs"], serde_json::json!(["policy0", "policy1"]));
    let seed: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(set.join("policy1/params.json")).unwrap()).unwrap();
    assert_eq!(seed["config"]["seed"], 20, "seeds 10, 20, … as the released code");
    // Running it again trains nothing.
    let o = run(&[
        "multipolicy",
        "--preset",
        "swimmer-trpo",
        "--k",
        "2",
        "--set",
        "batch_size=400",
        "--set",
        "max_path_length=100",
        "--set",
        "n_iterations=1",
        "--out",
        set.to_str().unwrap(),
    ]);
    assert!(o.status.success() && stderr(&o).contains("already trained"), "{}", stderr(&o));
    // The set keeps its first seed: another is refused in one line, the set untouched.
    let before = fs::read(set.join("policy0/checkpoint.json")).unwrap();
    let o =
        run(&["multipolicy", "--preset", "swimmer-trpo", "--k", "2", "--seed", "70", "--out", set.to_str().unwrap()]);
    let e = stderr(&o);
    assert!(!o.status.success() && e.lines().count() == 1, "{e}");
    assert!(e.contains("policy0 was trained with seed 10, not 70"), "{e}");
    assert_eq!(fs::read(set.join("policy0/checkpoint.json")).unwrap(), before);
    // The visitation plot of a skill set: every member's rollouts, a row per member.
    let png = set.join("members.png");
    let o = run(&["visit", set.to_str().unwrap(), "--rollouts", "4", "--steps", "50", "--out", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        table.lines().filter(|l| l.trim_start().starts_with(['0', '1']) && l.contains('°')).count(),
        2,
        "{table}"
    );
    assert!(table.contains("I(Z; C) grid estimate"), "{table}");
    assert!(fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    // The exploration figure over a Multi-policy set.
    let o = run(&["explore", "--skills", set.to_str().unwrap(), "--steps", "300", "--switch-time", "100"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("multi-policy"));
    let dir = scratch("hier-multi-run");
    let o = tiny_hier(&dir, "swimmer-maze1-hier", &set, 1);
    assert!(o.status.success(), "{}", stderr(&o));
    let ck: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("checkpoint.json")).unwrap()).unwrap();
    assert_eq!(ck["action_dim"], 2);
    for d in [snn, set, dir] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn hier_refuses_skills_that_do_not_fit() {
    let snake = tiny_skills("hier-snake", "snake-snn-bilinear-mi");
    let flat = tiny_skills("hier-flat", "swimmer-trpo");
    let empty = scratch("hier-empty");
    fs::create_dir_all(&empty).unwrap();
    for (skills, want) in
        [(&snake, "trained for robot `snake`"), (&flat, "holds a flat policy"), (&empty, "holds no skills")]
    {
        let out = scratch("hier-refused");
        let o = tiny_hier(&out, "swimmer-maze0-hier", skills, 1);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(want), "expected `{want}`: {}", stderr(&o));
        assert!(!out.exists(), "no run directory is created for refused skills");
    }
    let o = run(&["hier", "--preset", "swimmer-maze0-com", "--skills", snake.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("switch_time"), "{}", stderr(&o));
    for d in [snake, flat, empty] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn hier_resumes_bitwise() {
    let snn = tiny_skills("hier-resume-snn", "swimmer-snn-bilinear");
    let (full, cut) = (scratch("hier-resume-full"), scratch("hier-resume-cut"));
    assert!(tiny_hier(&full, "swimmer-gather-hier", &snn, 4).status.success());
    // The crash state: the run stopped after 2 iterations, then is resumed to 4.
    assert!(tiny_hier(&cut, "swimmer-gather-hier", &snn, 2).status.success());
    let p = fs::read_to_string(cut.join("params.json")).unwrap();
    fs::write(cut.join("params.json"), p.replace("\"n_iterations\": 2", "\"n_iterations\": 4")).unwrap();
    let o = run(&["hier", "--resume", cut.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(csv_without_timing(&cut.join("progress.csv")), csv_without_timing(&full.join("progress.csv")));
    assert_eq!(
        fs::read_to_string(cut.join("checkpoint.json")).unwrap(),
        fs::read_to_string(full.join("checkpoint.json")).unwrap()
    );
    for d in [snn, full, cut] {
        fs::remove_dir_all(d).unwrap();
    }
}

/// Raises the hier run in `cut`, stopped after 2 iterations, to 3 by `--resume` on one thread,
/// and checks that it is then bitwise the run in `full`, which went to 3 straight (timing
/// columns aside). Returns `cut`'s params.json as it was stopped.
fn assert_resumed_hier_is_the_straight_one(cut: &Path, full: &Path) -> String {
    let p = fs::read_to_string(cut.join("params.json")).unwrap();
    fs::write(cut.join("params.json"), p.replace("\"n_iterations\": 2", "\"n_iterations\": 3")).unwrap();
    let o = run(&["hier", "--resume", cut.to_str().unwrap(), "--threads", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(csv_without_timing(&cut.join("progress.csv")), csv_without_timing(&full.join("progress.csv")));
    assert_eq!(
        fs::read_to_string(cut.join("checkpoint.json")).unwrap(),
        fs::read_to_string(full.join("checkpoint.json")).unwrap()
    );
    p
}

#[test]
fn hier_with_a_random_switch_time_counts_robot_steps_and_resumes_bitwise() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained/swimmer-snn-bilinear-a0.01-s10");
    let hier = |out: &Path, iterations: usize, switch_time_max: &str| {
        let extra = ["--set", switch_time_max, "--threads", "2"];
        tiny_hier_with(out, "swimmer-gather-hier-random-switch", &shipped, iterations, &extra)
    };
    let (full, cut) = (scratch("hier-random-full"), scratch("hier-random-cut"));
    let o = hier(&full, 3, "switch_time_max=40");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("T uniform in 20..=40, manager batch 400 robot steps"), "{}", stderr(&o));
    // Every batch holds whole paths of 200 robot steps until 400: two paths, 400 robot steps.
    let text = fs::read_to_string(full.join("progress.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let steps: Vec<&str> = rows.iter().map(|r| r[column("EnvSteps")]).collect();
    assert_eq!(steps, ["400", "800", "1200"]);
    assert!(rows.iter().all(|r| r[column("NumTrajs")] == "2"), "{text}");
    // Stopped after 2 iterations, then resumed to 3: the same run.
    assert!(hier(&cut, 2, "switch_time_max=40").status.success());
    let p = assert_resumed_hier_is_the_straight_one(&cut, &full);
    assert!(p.contains("\"switch_time_max\": 40"), "{p}");
    // A range that ends below its start: one line, exit 2, no directory.
    let bad = scratch("hier-random-bad");
    let o = hier(&bad, 1, "switch_time_max=10");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("switch_time_max must be 0 or in switch_time..=max_path_length"), "{}", stderr(&o));
    assert!(!bad.exists());
    for d in [full, cut] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn hier_with_a_learned_termination_decides_every_robot_step_logs_its_switches_and_resumes_bitwise() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained/swimmer-snn-bilinear-a0.01-s10");
    let hier = |out: &Path, iterations: usize, extra: &[&str]| {
        let mut all = vec!["--threads", "2"];
        all.extend_from_slice(extra);
        tiny_hier_with(out, "swimmer-gather-hier-learned-switch", &shipped, iterations, &all)
    };
    let (full, cut) = (scratch("hier-learned-full"), scratch("hier-learned-cut"));
    let o = hier(&full, 3, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("learned termination (mean T = 20 at the start, 0.0002 per switch"), "{}", stderr(&o));
    // 400 manager steps a batch, each one robot step; the switches are logged, and they cost.
    let text = fs::read_to_string(full.join("progress.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let steps: Vec<&str> = rows.iter().map(|r| r[column("EnvSteps")]).collect();
    assert_eq!(steps, ["400", "800", "1200"]);
    for r in &rows {
        let number = |name: &str| r[column(name)].parse::<f64>().unwrap();
        let rate = number("SwitchRate");
        assert!(rate > 0.0 && rate < 0.5, "a fresh manager switches about every 20 steps: {rate}");
        let taken = (number("TrueAverageReturn") - number("AverageReturn")) * number("NumTrajs");
        assert!((taken - 0.0002 * rate * 400.0).abs() < 1e-9, "{taken}");
    }
    // Stopped after 2 iterations, then resumed to 3: the same run.
    assert!(hier(&cut, 2, &[]).status.success());
    let p = assert_resumed_hier_is_the_straight_one(&cut, &full);
    assert!(p.contains("\"termination\": \"learned\""), "{p}");
    // With a random T as well: one line, exit 2, no directory.
    let bad = scratch("hier-learned-bad");
    let o = hier(&bad, 1, &["--set", "switch_time_max=40"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("termination = learned needs switch_time ≥ 2"), "{}", stderr(&o));
    assert!(!bad.exists());
    for d in [full, cut] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn hier_with_a_gru_manager_reads_the_last_skills_steps_resumes_bitwise_and_refuses_an_mlp_resume() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained/swimmer-snn-bilinear-a0.01-s10");
    let hier = |out: &Path, iterations: usize| {
        tiny_hier_with(out, "swimmer-gather-hier-gru", &shipped, iterations, &["--threads", "2"])
    };
    let (full, cut) = (scratch("hier-gru-full"), scratch("hier-gru-cut"));
    let o = hier(&full, 3);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("a GRU manager over the last 20 robot steps"), "{}", stderr(&o));
    let checkpoint = fs::read_to_string(full.join("checkpoint.json")).unwrap();
    assert!(checkpoint.contains("\"kind\":\"categorical-gru\""), "{}", &checkpoint[..400.min(checkpoint.len())]);
    // Stopped after 2 iterations, then resumed to 3: the same run.
    assert!(hier(&cut, 2).status.success());
    let p = assert_resumed_hier_is_the_straight_one(&cut, &full);
    assert!(p.contains("\"manager_network\": \"gru\""), "{p}");
    // The GRU's checkpoint under an MLP manager: one line, a failure, the run left as it was.
    let params = fs::read_to_string(cut.join("params.json")).unwrap();
    fs::write(cut.join("params.json"), params.replace("\"manager_network\": \"gru\"", "\"manager_network\": \"mlp\""))
        .unwrap();
    let before = fs::read_to_string(cut.join("checkpoint.json")).unwrap();
    let o = run(&["hier", "--resume", cut.to_str().unwrap(), "--threads", "1"]);
    assert!(!o.status.success());
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("obs 560 / action 6 do not match the run's obs 28"), "{}", stderr(&o));
    assert_eq!(fs::read_to_string(cut.join("checkpoint.json")).unwrap(), before);
    for d in [full, cut] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn hier_with_fine_tuned_skills_trains_both_resumes_bitwise_and_refuses_a_multi_policy_set() {
    let pretrained = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained");
    let shipped = pretrained.join("swimmer-snn-bilinear-a0.01-s10");
    let hier = |out: &Path, skills: &Path, iterations: usize| {
        // With the CoM speed as a dense reward, so that a tiny batch has advantages to follow.
        let extra = ["--threads", "2", "--set", "coef_inner_rew=1"];
        tiny_hier_with(out, "swimmer-gather-hier-fine-tune", skills, iterations, &extra)
    };
    let (full, cut) = (scratch("hier-tuned-full"), scratch("hier-tuned-cut"));
    let o = hier(&full, &shipped, 3);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("fine-tuned with the manager, T = 20, batch 400 robot steps"), "{}", stderr(&o));
    // 400 robot steps a batch: two paths of 200.
    let text = fs::read_to_string(full.join("progress.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let steps: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(header.iter().position(|h| *h == "EnvSteps").unwrap()).unwrap())
        .collect();
    assert_eq!(steps, ["400", "800", "1200"]);
    // The checkpoint holds the manager and the skills, and the skills moved from the SNN's.
    let params = |file: &Path| -> Vec<f64> {
        let ck: serde_json::Value = serde_json::from_str(&fs::read_to_string(file).unwrap()).unwrap();
        ck["params"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
    };
    let ck = fs::read_to_string(full.join("checkpoint.json")).unwrap();
    assert!(ck.contains("\"kind\":\"fine-tuned\""), "{}", &ck[..300.min(ck.len())]);
    let (tuned, snn) = (params(&full.join("checkpoint.json")), params(&shipped.join("checkpoint.json")));
    assert!(tuned.len() > snn.len());
    let skills = &tuned[tuned.len() - snn.len()..];
    let moved = skills.iter().zip(&snn).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(moved > 0.0 && moved < 1.0, "the skills trained, inside the trust region: {moved}");
    assert!(full.join("visitation.png").exists() && full.join("rollouts.csv").exists());
    // Stopped after 2 iterations, then resumed to 3: the same run.
    assert!(hier(&cut, &shipped, 2).status.success());
    let p = assert_resumed_hier_is_the_straight_one(&cut, &full);
    assert!(p.contains("\"fine_tune\": \"joint\""), "{p}");
    // A Multi-policy set has no SNN to fine-tune: one line, exit 2, no directory.
    let bad = scratch("hier-tuned-bad");
    let o = hier(&bad, &pretrained.join("swimmer-multipolicy"), 1);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("fine_tune = joint trains an SNN's skills"), "{}", stderr(&o));
    assert!(!bad.exists());
    for d in [full, cut] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn hier_with_a_straight_through_manager_resumes_bitwise_and_updates_otherwise_than_the_score_one() {
    let pretrained = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained");
    let shipped = pretrained.join("swimmer-snn-bilinear-a0.01-s10");
    let hier = |out: &Path, preset: &str, iterations: usize| {
        let extra = ["--threads", "2", "--set", "coef_inner_rew=1"];
        tiny_hier_with(out, preset, &shipped, iterations, &extra)
    };
    let (full, cut, score) =
        (scratch("hier-straight-full"), scratch("hier-straight-cut"), scratch("hier-straight-score"));
    let o = hier(&full, "swimmer-gather-hier-straight-through", 3);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "fine-tuned with the manager (its gradient straight through the skills, Gumbel-softmax τ = 1), T = 20"
        ),
        "{}",
        stderr(&o)
    );
    // The first batch is sampled as the score-function manager's, the update is another.
    assert!(hier(&score, "swimmer-gather-hier-fine-tune", 3).status.success());
    let column = |dir: &Path, name: &str| -> Vec<String> {
        let text = fs::read_to_string(dir.join("progress.csv")).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let c = header.iter().position(|h| *h == name).unwrap();
        text.lines().skip(1).map(|l| l.split(',').nth(c).unwrap().to_string()).collect()
    };
    assert_eq!(column(&full, "AverageReturn")[0], column(&score, "AverageReturn")[0]);
    assert_ne!(column(&full, "LossAfter")[0], column(&score, "LossAfter")[0]);
    assert_ne!(
        fs::read_to_string(full.join("checkpoint.json")).unwrap(),
        fs::read_to_string(score.join("checkpoint.json")).unwrap()
    );
    // Stopped after 2 iterations on 2 threads, then resumed to 3 on 1: the same run.
    assert!(hier(&cut, "swimmer-gather-hier-straight-through", 2).status.success());
    let p = assert_resumed_hier_is_the_straight_one(&cut, &full);
    assert!(p.contains("\"manager_gradient\": \"straight_through\""), "{p}");
    // Frozen skills have no actions to take the gradient through: one line, exit 2, no directory.
    let bad = scratch("hier-straight-bad");
    let o = tiny_hier_with(&bad, "swimmer-gather-hier", &shipped, 1, &["--set", "manager_gradient=straight_through"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("it needs fine_tune = joint"), "{}", stderr(&o));
    assert!(!bad.exists());
    for d in [full, cut, score] {
        fs::remove_dir_all(d).unwrap();
    }
}

/// A tiny transition run over `skills` into `out`, `iterations` long, with `extra` arguments.
fn tiny_transition(out: &Path, skills: &Path, iterations: usize, extra: &[&str]) -> Output {
    let iterations = format!("n_iterations={iterations}");
    let mut args = vec![
        "transition",
        "--preset",
        "swimmer-transition",
        "--skills",
        skills.to_str().unwrap(),
        "--set",
        "batch_size=600",
        "--set",
        "max_path_length=200",
        "--set",
        &iterations,
        "--visit-rollouts",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn a_transition_trains_between_skills_resumes_bitwise_and_a_hierarchy_runs_over_it() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained/swimmer-snn-bilinear-a0.01-s10");
    let (full, cut) = (scratch("transition-full"), scratch("transition-cut"));
    let o = tiny_transition(&full, &shipped, 3, &["--threads", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("the first 5 robot steps after each switch between 6 skills (snn)"), "{}", stderr(&o));
    // The batch counts robot steps: at least 600 an iteration, whole paths of ≤ 200.
    let text = fs::read_to_string(full.join("progress.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let at = header.iter().position(|h| *h == "EnvSteps").unwrap();
    let steps: Vec<u64> = text.lines().skip(1).map(|l| l.split(',').nth(at).unwrap().parse().unwrap()).collect();
    assert!(steps.len() == 3 && steps[0] >= 600 && steps[0] < 800, "{steps:?}");
    let rows = csv_without_timing(&full.join("progress.csv"));
    // The final rollouts: a switch every 10 robot steps, 19 in a path of 200 after the first
    // stretch, each 5 steps of the transition (the rest the skills' own).
    let table = fs::read_to_string(full.join("rollouts.csv")).unwrap();
    let first: Vec<&str> = table.lines().nth(1).unwrap().split(',').collect();
    assert_eq!((first[1], first[2], first[3]), ("95", "19", "0"), "{table}");
    // Stopped after 2 iterations on 1 thread, resumed to 3: the same run as 3 straight on 2.
    assert!(tiny_transition(&cut, &shipped, 2, &["--threads", "1"]).status.success());
    let p = fs::read_to_string(cut.join("params.json")).unwrap();
    fs::write(cut.join("params.json"), p.replace("\"n_iterations\": 2", "\"n_iterations\": 3")).unwrap();
    let o = run(&["transition", "--resume", cut.to_str().unwrap(), "--threads", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(csv_without_timing(&cut.join("progress.csv")), rows);
    assert_eq!(
        fs::read_to_string(cut.join("checkpoint.json")).unwrap(),
        fs::read_to_string(full.join("checkpoint.json")).unwrap()
    );
    // A hierarchy over the run: its skills, with the transition after each switch.
    let hier = scratch("transition-hier");
    let o = tiny_hier(&hier, "swimmer-gather-hier", &full, 2);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("with its transition policy for the first 5 robot steps after a switch"),
        "{}",
        stderr(&o)
    );
    // It runs at a T of its own (20), and says the transition practised its switches at 10.
    assert!(
        stderr(&o).contains("(practised with a switch every 10 robot steps, not this hierarchy's 20)"),
        "{}",
        stderr(&o)
    );
    assert!(hier.join("rollouts.csv").exists());
    let same_t = scratch("transition-same-t");
    let o = tiny_hier_with(&same_t, "swimmer-gather-hier", &full, 1, &["--set", "switch_time=10"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("after a switch, T = 10,"), "{}", stderr(&o));
    // A decision no longer than the transition's 5 robot steps would leave the chosen skill none.
    let short = scratch("transition-short");
    let o = tiny_hier_with(&short, "swimmer-gather-hier", &full, 1, &["--set", "switch_time=5"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("T = 5 is not above it"), "{}", stderr(&o));
    assert!(!short.exists());
    // It differs from the hierarchy over the bare SNN only after switches: the same first row
    // would be a coincidence, the same checkpoint a defect.
    let bare = scratch("transition-bare");
    assert!(tiny_hier(&bare, "swimmer-gather-hier", &shipped, 2).status.success());
    assert_ne!(csv_without_timing(&hier.join("progress.csv")), csv_without_timing(&bare.join("progress.csv")));
    // Bad input: one line, exit 2, nothing written.
    let bad = scratch("transition-bad");
    for (skills, extra, message) in [
        (&full, vec![], "is a transition run: give the skills it was trained over"),
        (&shipped, vec!["--set", "transition_every=5"], "transition_every must be in"),
        (&shipped, vec!["--set", "transition_steps=0"], "set transition_steps ≥ 1 too"),
    ] {
        let o = tiny_transition(&bad, skills, 1, &extra);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
        assert!(stderr(&o).contains(message), "{}", stderr(&o));
        assert!(!bad.exists());
    }
    // `visit` rolls out its practice both ways, from the same resets: with the transition it
    // gives the run's own final rollouts, whatever the thread count; the next skill at once
    // gives other paths.
    let tr = full.to_str().unwrap();
    let practice = |dir: &Path, threads: &str| {
        let png = dir.join(format!("practice-{threads}.png"));
        let args = ["visit", dir.to_str().unwrap(), "--rollouts", "2", "--steps", "200", "--threads", threads, "--out"];
        let o = run(&[&args[..], &[png.to_str().unwrap()]].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("the next skill at once"), "{text}");
        assert!(dir.join(format!("practice-{threads}-next-skill.png")).exists());
        fs::read_to_string(dir.join(format!("practice-{threads}-practice.csv"))).unwrap()
    };
    // The practice's transition rows are the run's own final rollouts.
    let ways_of = |table: &str, practice: &str| -> Vec<Vec<String>> {
        let ways: Vec<Vec<String>> =
            practice.lines().skip(1).map(|l| l.split(',').map(str::to_string).collect()).collect();
        assert_eq!(ways.len(), 4, "{practice}");
        for (r, line) in table.lines().skip(1).enumerate() {
            let run_row: Vec<&str> = line.split(',').collect();
            let practice_row = &ways[r];
            assert_eq!(practice_row[0], "transition");
            // Decisions, SkillChanges, EndedByTask and Return against EnvSteps, SkillChanges, Fell, Return.
            let same = [(1, 2), (2, 4), (3, 5), (4, 6)].iter().all(|&(a, b)| run_row[a] == practice_row[b]);
            assert!(same, "{line} against {practice_row:?}");
        }
        assert_eq!((ways[2][0].as_str(), ways[2][1].as_str()), ("next-skill", "0"));
        ways
    };
    let (one, two) = (practice(&full, "1"), practice(&full, "2"));
    assert_eq!(one, two);
    let ways = ways_of(&table, &one);
    assert_ne!(ways[0][6], ways[2][6], "the two ways give the same return: {one}");
    // A path too short for the practice's switch time names the flag that set it.
    let o = run(&["visit", tr, "--rollouts", "2", "--steps", "5", "--out", full.join("short.png").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("visit --steps 5 over"), "{}", stderr(&o));
    assert!(!full.join("short.png").exists());
    // A transition that corrects the next skill trains, its practice is its run's rollouts too,
    // and a hierarchy over it adds the next skill's mean action (read from its params.json).
    let corrected = scratch("transition-corrected");
    let o = tiny_transition(&corrected, &shipped, 1, &["--set", "transition_start=next-skill"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("transition (a correction to the next skill's actions)"), "{}", stderr(&o));
    let corrected_table = fs::read_to_string(corrected.join("rollouts.csv")).unwrap();
    let corrected_ways = ways_of(&corrected_table, &practice(&corrected, "1"));
    assert_eq!(corrected_ways[2..], ways[2..], "the skills alone from the same resets");
    let over = scratch("transition-corrected-hier");
    let o = tiny_hier(&over, "swimmer-gather-hier", &corrected, 1);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("transition policy (a correction to the next skill's mean action)"), "{}", stderr(&o));
    // Commands that run a policy of its own, or skills alone, refuse a transition run.
    for args in [
        vec!["explore", "--skills", tr, "--steps", "100"],
        vec!["skill-search", "--skills", tr],
        vec!["bench", "--run", tr, "--parts", "3", "--steps", "100"],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("is a transition run"), "{args:?}: {}", stderr(&o));
    }
    let o = run(&[
        "transition",
        "--preset",
        "swimmer-snn-bilinear",
        "--skills",
        shipped.to_str().unwrap(),
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("`transition` trains a transition policy"), "{}", stderr(&o));
    let o = tiny_hier_with(&bad, "swimmer-gather-hier-fine-tune", &full, 1, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is a transition run"), "{}", stderr(&o));
    for d in [full, cut, hier, same_t, bare, corrected, over] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn bench_runs_every_case_on_a_tiny_budget() {
    // Only that it runs and reports every case (its replays must reproduce the sampled
    // trajectories or it fails); the numbers are measured in benchmarks, not tests.
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let (shipped, results) = (repo.join("pretrained/swimmer-snn-bilinear-a0.01-s10"), repo.join("results"));
    let tiny = ["bench", "--steps", "1000", "--repeats", "1", "--threads", "2"];
    // The real workload: the shipped SNN continued, its skills downstream, and every part-4 job.
    let mut args = tiny.to_vec();
    args.extend(["--run", shipped.to_str().unwrap(), "--results", results.to_str().unwrap()]);
    args.extend(["--job-steps", "1000"]);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for want in [
        "(b)/(a)",
        "continued from its checkpoint at iteration 500",
        "swimmer-maze0-hier",
        "swimmer-gather-hier",
        "scaling 2 threads / 1 thread",
        "Fisher-vector products",
        "(e) the update alone",
        "Maze 0, SNN hierarchy",
        "Maze 1, SNN hierarchy",
        "Maze 2, SNN hierarchy",
        "Gather, SNN hierarchy",
        "Maze 0, CoM baseline",
    ] {
        assert!(out.contains(want), "missing `{want}` in:\n{out}");
    }
    // The untrained case is still there.
    let mut args = tiny.to_vec();
    args.extend(["--untrained", "--parts", "2,3"]);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("a fresh run (untrained policy)") && out.contains("an untrained SNN"), "{out}");
    assert!(!out.contains("1. raw physics") && !out.contains("4. real jobs"), "{out}");
    // A directory that is not a run fails at once, with one line naming the option.
    let o = run(&["bench", "--parts", "2", "--run", "/nonexistent"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("/nonexistent is not a run directory") && stderr(&o).contains("--run DIR"));
    assert!(o.stdout.is_empty());
    // So does a manager run, whose checkpoint is not a Gaussian policy.
    let hier = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results/snake/runs/snake-maze0-s7-T500/snn10-seed1");
    let o = run(&["bench", "--parts", "2", "--run", hier.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("is a manager run (hier); --run takes a pre-training run"), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
}

#[test]
fn plot_draws_mean_and_std_over_the_runs_of_each_variant() {
    let variant = scratch("plot-variant");
    for seed in ["1", "2"] {
        let o = run(&[
            "pretrain",
            "--preset",
            "swimmer-trpo",
            "--seed",
            seed,
            "--set",
            "batch_size=300",
            "--set",
            "max_path_length=100",
            "--set",
            "n_iterations=3",
            "--visit-rollouts",
            "2",
            "--out",
            variant.join(format!("seed{seed}")).to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let single = variant.join("seed1");
    let out = variant.join("curves");
    let o = run(&[
        "plot",
        variant.to_str().unwrap(),
        single.to_str().unwrap(),
        "--key",
        "TrueAverageReturn",
        "--x",
        "iterations",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("plot-variant: 2 run(s), 3 points"), "{text}");
    assert!(text.contains("seed1: 1 run(s), 3 points"), "{text}");
    assert!(fs::read(out.with_extension("png")).unwrap().starts_with(b"\x89PNG"));
    let svg = fs::read_to_string(out.with_extension("svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("TrueAverageReturn"));
    let o = run(&["plot", single.to_str().unwrap(), "--key", "Nope"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no column `Nope`"), "{}", stderr(&o));
    fs::remove_dir_all(&variant).unwrap();
}

/// Decodes standard base64 (test helper for the report's data URIs).
fn unbase64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let bytes: Vec<u8> = s.bytes().filter(|c| *c != b'=').collect();
    let mut out = Vec::new();
    for chunk in bytes.chunks(4) {
        let n = chunk.iter().enumerate().fold(0u32, |acc, (i, c)| acc | (val(*c) as u32) << (18 - 6 * i));
        for i in 0..chunk.len().saturating_sub(1) {
            out.push((n >> (16 - 8 * i)) as u8);
        }
    }
    out
}

#[test]
fn report_embeds_every_figure_and_the_final_numbers() {
    let dir = scratch("report");
    for seed in ["1", "2"] {
        let o = run(&[
            "pretrain",
            "--preset",
            "swimmer-snn-bilinear-mi",
            "--seed",
            seed,
            "--set",
            "batch_size=300",
            "--set",
            "max_path_length=100",
            "--set",
            "n_iterations=2",
            "--visit-rollouts",
            "6",
            "--out",
            dir.join(format!("snn/seed{seed}")).to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = run(&["report", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("1 variants, 2 figures"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let html = fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    assert!(
        html.contains("<td style=\"text-align:left\">swimmer-snn-bilinear-mi (batch_size=300, max_path_length=100, n_iterations=2)</td><td>2</td>"),
        "two seeds, one variant, named by its preset and overrides"
    );
    let images: Vec<&str> =
        html.split("src=\"data:image/png;base64,").skip(1).map(|s| s.split('"').next().unwrap()).collect();
    assert_eq!(images.len(), 2);
    for (img, run_dir) in images.iter().zip(["snn/seed1", "snn/seed2"]) {
        assert_eq!(unbase64(img), fs::read(dir.join(run_dir).join("visitation.png")).unwrap(), "image embedded intact");
    }
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn output_into_a_closed_pipe_ends_quietly_like_a_shell_pipeline() {
    // `snn4hrl presets | head -0`: the reader is gone before the first line is written.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = Command::new(BIN).arg("presets").stdout(writer).stderr(std::process::Stdio::piped()).output().unwrap();
    assert_eq!(o.status.code(), Some(141), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

#[test]
fn skill_search_runs_on_the_real_maze_and_says_when_no_sequence_gets_there() {
    let skills = tiny_skills("search-skills", "swimmer-snn-bilinear-mi");
    let dir = skills.to_str().unwrap();
    // Two decisions of 100 steps (10 s of swimming) cannot cover the 7.9 m of the U around the
    // wall; 6 expansions at the first decision, 3 kept × 6 at the second.
    let args = ["skill-search", "--skills", dir, "--switch-time", "100", "--path-length", "200", "--beam", "3"];
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("on maze0 (s = 2), 2 decisions of T = 100"), "{out}");
    assert!(out.contains("(the start is 7.91)"), "{out}");
    assert!(out.contains("no sequence reached the goal within the search (24 decisions expanded)"), "{out}");
    assert!(out.contains("CoM inside a wall square at 0 of the replay's steps"), "{out}");
    // The same search on one thread prints the same verdict, and draws the path.
    let png = skills.join("search.png");
    let one = run(&[&args[..], &["--threads", "1", "--plot", png.to_str().unwrap()]].concat());
    let one_out = String::from_utf8_lossy(&one.stdout).into_owned();
    assert_eq!(one_out.replace(&format!("path plot: {}\n", png.display()), ""), out);
    assert!(fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    for (bad, message) in [
        (vec!["--maze", "maze9"], "unknown maze `maze9`"),
        (vec!["--beam", "0"], "--beam, --switch-time and --path-length must be ≥ 1"),
        (vec!["--cell-size", "1000"], "--cell-size must be in (0, 100]"),
    ] {
        let o = run(&[&["skill-search", "--skills", dir][..], &bad[..]].concat());
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(message), "{bad:?}: {}", stderr(&o));
    }
    fs::remove_dir_all(&skills).unwrap();
}

#[test]
fn every_shipped_skill_set_is_at_the_full_budget_and_drives_a_hierarchy() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained");
    let entries = fs::read_dir(&shipped).expect("the repository ships pretrained/");
    let mut sets: Vec<PathBuf> = entries.flatten().map(|e| e.path()).filter(|p| p.is_dir()).collect();
    sets.sort();
    assert!(!sets.is_empty(), "pretrained/ holds skill sets");
    for set in &sets {
        let runs: Vec<PathBuf> = if set.join("skillset.json").exists() {
            (0..6).map(|i| set.join(format!("policy{i}"))).collect()
        } else {
            vec![set.clone()]
        };
        for run in &runs {
            let params: serde_json::Value =
                serde_json::from_str(&fs::read_to_string(run.join("params.json")).unwrap()).unwrap();
            let ck: serde_json::Value =
                serde_json::from_str(&fs::read_to_string(run.join("checkpoint.json")).unwrap()).unwrap();
            assert_eq!(params["config"]["batch_size"], 50_000, "{}", run.display());
            assert_eq!(params["config"]["n_iterations"], 500, "{}", run.display());
            assert_eq!(ck["iterations_done"], 500, "{}", run.display());
            assert!(run.join("visitation.png").exists() && !run.join("logs").exists(), "{}", run.display());
        }
        // As a user would: a manager over them, on a tiny budget.
        let robot = fs::read_to_string(runs[0].join("params.json")).unwrap();
        let robot = if robot.contains("\"snake\"") { "snake" } else { "swimmer" };
        let out = scratch(&format!("shipped-{}", set.file_name().unwrap().to_string_lossy()));
        let o = tiny_hier(&out, &format!("{robot}-maze0-hier"), set, 1);
        assert!(o.status.success(), "{}: {}", set.display(), stderr(&o));
        fs::remove_dir_all(&out).unwrap();
    }
}

/// ffprobe's count of the video frames it decoded in `mp4`, and their size.
fn probed(mp4: &Path) -> (usize, usize, usize) {
    let o = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries"])
        .args(["stream=nb_read_frames,width,height", "-of", "csv=p=0"])
        .arg(mp4)
        .output()
        .expect("ffprobe (scripts/setup.sh installs ffmpeg)");
    let text = String::from_utf8_lossy(&o.stdout);
    let v: Vec<usize> = text.trim().split(',').map(|x| x.parse().unwrap()).collect();
    (v[2], v[0], v[1])
}

#[test]
fn video_films_each_latent_of_a_shipped_snn_and_refuses_bad_input() {
    let dir = scratch("video");
    let snn = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained/swimmer-snn-bilinear-a0-s10");
    let all = dir.join("all.mp4");
    let o = run(&["video", snn.to_str().unwrap(), "--steps", "8", "--every", "4", "--width", "64", "--height", "48"]
        .into_iter()
        .chain(["--out", all.to_str().unwrap()])
        .collect::<Vec<_>>());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("12 frames"), "{}", String::from_utf8_lossy(&o.stdout));
    assert_eq!(probed(&all), (12, 64, 48), "two frames of each of the six latents");
    let one = dir.join("one.mp4");
    let o = run(&[
        "video",
        snn.to_str().unwrap(),
        "--latent",
        "2",
        "--steps",
        "3",
        "--width",
        "64",
        "--height",
        "48",
        "--out",
        one.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(probed(&one).0, 3);
    for (args, says) in [
        (vec!["--width", "63"], "even width and height"),
        (vec!["--latent", "6"], "latent 6 does not exist"),
        (vec!["--steps", "0"], "must be ≥ 1"),
    ] {
        let bad = dir.join("bad.mp4");
        let mut all_args = vec!["video", snn.to_str().unwrap(), "--out", bad.to_str().unwrap()];
        all_args.extend(args);
        let o = run(&all_args);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let err = stderr(&o);
        assert!(err.lines().count() == 1 && err.contains(says), "{err}");
        assert!(!bad.exists() && !dir.join("bad.mp4.part").exists(), "nothing written");
    }
    // No EGL driver to be found (libglvnd looks for none): a clear line, exit 1, no file.
    let o = Command::new(BIN)
        .args(["video", snn.to_str().unwrap(), "--steps", "2", "--out", dir.join("none.mp4").to_str().unwrap()])
        .env("__EGL_VENDOR_LIBRARY_DIRS", dir.join("no-vendors"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("no offscreen renderer could start"), "{}", stderr(&o));
    assert!(!dir.join("none.mp4").exists());
    fs::remove_dir_all(&dir).unwrap();
}
