//! `snn4hrl experiment` end to end at tiny `--scale`: every SPEC §7 row is listed; a subset of
//! experiments (chosen to cover every job and figure kind while the suite stays fast) runs to
//! its figures, summary and report; a second invocation runs nothing; a run killed at a random
//! moment resumes to the same results; bad input is refused with exit code 2. All fourteen
//! experiments at scale 1e-6 are `make experiments-smoke` (about 3 minutes).

use std::fs;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_snn4hrl");
const TINY: &str = "0.000001";

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("snn4hrl-exp-test-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    d
}

fn experiment(name: &str, scale: &str, root: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["experiment", name, "--scale", scale, "--out", root.to_str().unwrap()];
    args.extend_from_slice(extra);
    Command::new(BIN).args(&args).output().expect("the snn4hrl binary runs")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Every file under `dir` with its bytes, sorted by path; `skip` filters out names.
fn tree(dir: &Path, skip: &dyn Fn(&Path) -> bool) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if !skip(&p) {
                out.push((p.strip_prefix(dir).unwrap().to_path_buf(), fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// progress.csv without its wall-clock columns.
fn without_timing(csv: &[u8]) -> String {
    let s = String::from_utf8_lossy(csv);
    let mut lines = s.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let keep: Vec<usize> =
        (0..header.len()).filter(|&i| !["SampleTime", "UpdateTime", "Time"].contains(&header[i])).collect();
    std::iter::once(s.lines().next().unwrap_or("").to_string())
        .chain(lines.map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| c.get(i).copied().unwrap_or("")).collect::<Vec<_>>().join(",")
        }))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn list_names_every_row_of_spec_section_7() {
    // No committed roots to time the jobs over (that takes a while at the tests' opt-level).
    let o =
        Command::new(BIN).args(["experiment", "--list", "--results", "/nonexistent-snn4hrl-results"]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let s = String::from_utf8_lossy(&o.stdout);
    // SPEC §7 / issue 5: pre-training visitation grids (+ the 80 %/100 % claim), six policies,
    // exploration, Maze 0, Maze 1, Mazes 2+3, Gather, Gather benchmark, the cell size of Mazes 0
    // and 1 (issue 24), Snake, switch time, seed impact, Ant.
    for name in [
        "pretrain-grid",
        "skill-claim",
        "six-policies",
        "exploration",
        "maze0",
        "maze1",
        "maze2-3",
        "gather",
        "gather-benchmark",
        "cell-size-maze0",
        "cell-size-maze1",
        "snake",
        "switch-time",
        "seed-impact",
        "ant",
    ] {
        assert!(s.lines().any(|l| l.split_whitespace().next() == Some(name)), "{name} missing from:\n{s}");
    }
    // Every row has an expected time at scale 1 both ways (`…s`, `…m`, `…h` or `…d` last), and
    // the total line adds up the rows' jobs.
    let rows: Vec<Vec<&str>> = s
        .lines()
        .skip(1)
        .take_while(|l| !l.is_empty())
        .map(|l| l.split("  ").map(str::trim).filter(|c| !c.is_empty()).collect())
        .collect();
    let total = rows.last().expect("a total line");
    assert_eq!(total[0], "total", "{s}");
    let jobs: usize = rows[..rows.len() - 1].iter().map(|r| r[1].parse::<usize>().unwrap()).sum();
    assert_eq!(total[1].parse::<usize>().unwrap(), jobs, "{s}");
    for r in &rows {
        for time in &r[3..5] {
            assert!(time.ends_with(['s', 'm', 'h', 'd']) && time.starts_with(|c: char| c.is_ascii_digit()), "{r:?}");
        }
    }
}

/// (scrollWidth, clientWidth) of the page `html` laid out by headless Chromium in a window
/// `width` pixels wide (scripts/setup.sh installs it): a page overflows when the first is the
/// larger.
fn laid_out_width(html: &Path, width: u32) -> (u32, u32) {
    let probe = html.with_extension("probe.html");
    let page = fs::read_to_string(html).unwrap().replace(
        "</body>",
        "<script>addEventListener('load',()=>{const d=document.documentElement;\
         document.body.insertAdjacentHTML('beforeend','<p>laid'+' out '+d.scrollWidth+' '+d.clientWidth+'</p>')})</script></body>",
    );
    fs::write(&probe, page).unwrap();
    let o = Command::new("chromium")
        .args(["--headless", "--no-sandbox", "--disable-gpu", &format!("--window-size={width},900"), "--dump-dom"])
        .arg(format!("file://{}", probe.display()))
        .output()
        .expect("headless Chromium runs (scripts/setup.sh installs it)");
    fs::remove_file(&probe).unwrap();
    let dom = String::from_utf8_lossy(&o.stdout);
    let at = dom.find("laid out ").unwrap_or_else(|| panic!("Chromium laid nothing out: {}", text(&o)));
    let mut n = dom[at + 9..].split(|c: char| !c.is_ascii_digit()).map(|x| x.parse::<u32>().unwrap());
    (n.next().unwrap(), n.next().unwrap())
}

#[test]
fn the_browser_check_sees_a_page_wider_than_its_window() {
    let dir = scratch("overflow");
    fs::create_dir_all(&dir).unwrap();
    let page = dir.join("wide.html");
    fs::write(&page, format!("<!DOCTYPE html><html><body><p>{}</p></body></html>", "x".repeat(400))).unwrap();
    let (scroll, client) = laid_out_width(&page, 800);
    assert!(scroll > client, "{scroll} vs {client}");
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn tiny_experiments_run_end_to_end_and_draw_every_figure() {
    let root = scratch("tiny");
    // (experiment, figures it draws): every job kind (pretrain, multipolicy, explore, hier, train)
    // and every figure kind (visitation, exploration, learning curves, hierarchy rollouts).
    for (name, figures) in [
        ("pretrain-grid", 8),
        ("six-policies", 1),
        ("exploration", 8),
        ("ant", 4),
        ("gather-benchmark", 3),
        ("seed-impact", 2),
    ] {
        let o = experiment(name, TINY, &root, &["--jobs", "2", "--threads", "1"]);
        let out = text(&o);
        assert!(o.status.success(), "{name}: {out}");
        assert!(out.contains("expected") && out.contains("robot steps to run"), "{name} prints its plan: {out}");
        let dir = root.join(name);
        let pngs: Vec<PathBuf> = fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "png"))
            .collect();
        assert_eq!(pngs.len(), figures, "{name}: {pngs:?}");
        for p in &pngs {
            let bytes = fs::read(p).unwrap();
            assert!(bytes.len() > 2000 && bytes.starts_with(b"\x89PNG"), "{} is a real PNG", p.display());
        }
        let summary = fs::read_to_string(dir.join("summary.md")).unwrap();
        assert!(summary.contains("Paper's claim"), "{summary}");
        assert!(
            !summary.contains("not trained yet") && !summary.contains("Unfinished"),
            "{name}: every job finished: {summary}"
        );
        let html = fs::read_to_string(dir.join("report.html")).unwrap();
        assert_eq!(html.matches("<img").count(), figures, "{name}: the report embeds every figure");
        assert!(html.contains("Summary"), "the report carries the summary");
        assert!(!html.contains("<pre># "), "the summary is rendered, not shown as markdown");
        for width in [1280, 800] {
            let (scroll, client) = laid_out_width(&dir.join("report.html"), width);
            assert!(scroll <= client, "{name}: the report is {scroll} px wide in a {client} px window");
        }
    }
    // Headlines from each figure kind.
    let s = fs::read_to_string(root.join("exploration/summary.md")).unwrap();
    assert_eq!(s.matches("visited CoM bounding box").count(), 8, "{s}");
    assert_eq!(s.matches("in paths of 10000 from the origin").count(), 4, "{s}");
    assert_eq!(s.matches("one unbroken rollout of").count(), 4, "{s}");
    let s = fs::read_to_string(root.join("ant/summary.md")).unwrap();
    assert!(s.contains("final manager rollouts ended by the task"), "{s}");
    let s = fs::read_to_string(root.join("gather-benchmark/summary.md")).unwrap();
    for label in ["SNN hierarchy: ", "Multi-policy hierarchy: ", "CoM baseline", "flat TRPO: "] {
        assert!(s.contains(label), "{label} in {s}");
    }
    assert!(s.contains("(10 of 10 runs)") && s.contains("(5 of 5 runs)"), "5 SNNs × 2 seeds, CoM over 5 seeds: {s}");
    // Its claim, decided over the runs on both measures, in the summary and in the report's table.
    assert!(s.contains("## The paper's claims, decided over runs"), "{s}");
    let rows: Vec<&str> = s
        .lines()
        .filter(|l| {
            l.starts_with(
                "| the SNN hierarchy outperforms flat TRPO in the benchmark setting (gather-benchmark-return)",
            )
        })
        .collect();
    assert_eq!(rows.len(), 2, "final and area: {s}");
    assert!(
        rows.iter()
            .all(|r| ["reproduced", "contradicted", "undecided"].iter().any(|v| r.contains(&format!("**{v}**")))),
        "{rows:?}"
    );
    // A claim that five curves differ: a Kruskal–Wallis row on each measure.
    let s = fs::read_to_string(root.join("seed-impact/summary.md")).unwrap();
    assert_eq!(s.matches("(seed-impact-snn) | final (Kruskal–Wallis) | 5 curves").count(), 1, "{s}");
    assert_eq!(s.matches("(seed-impact-snn) | area (Kruskal–Wallis) | 5 curves").count(), 1, "{s}");
    let html = fs::read_to_string(root.join("gather-benchmark/report.html")).unwrap();
    assert!(html.contains("<td>the SNN hierarchy outperforms flat TRPO"), "the claim table is an HTML table");

    // The exploration experiment shares its skills with the others: a second invocation runs
    // nothing and leaves every run untouched.
    let before = tree(&root.join("runs"), &|_| false);
    let o = experiment("exploration", TINY, &root, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("(11 finished); 0 robot steps to run"), "{}", text(&o));
    assert!(!text(&o).contains("starting"), "{}", text(&o));
    assert_eq!(tree(&root.join("runs"), &|_| false), before, "finished runs are not touched");
    // --figures-only draws from what finished and runs nothing, even where jobs are missing.
    fs::remove_dir_all(root.join("runs/explore/swimmer-gaussian")).unwrap();
    let o = experiment("exploration", TINY, &root, &["--figures-only"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).matches("visited CoM bounding box").count(), 7, "{}", text(&o));
    assert!(text(&o).contains("explore/swimmer-gaussian: not run yet"), "{}", text(&o));
    assert!(!root.join("runs/explore/swimmer-gaussian").exists(), "nothing ran");
    fs::remove_dir_all(&root).unwrap();
}

/// What an experiment's runs hold, to compare two roots: every file under `ROOT/runs` but the
/// plots (drawn from the runs), `.tmp` files (a killed write's leftovers) and TensorBoard's
/// `tb/` (its events carry wall times), with progress.csv read without its wall-clock columns.
fn comparable(root: &Path) -> Vec<(PathBuf, String)> {
    tree(&root.join("runs"), &|p| {
        p.extension().is_some_and(|x| x == "png" || x == "tmp") || p.components().any(|c| c.as_os_str() == "tb")
    })
    .into_iter()
    .map(|(p, b)| {
        let t = if p.ends_with("progress.csv") { without_timing(&b) } else { String::from_utf8_lossy(&b).into_owned() };
        (p, t)
    })
    .collect()
}

#[test]
fn sigterm_stops_an_experiment_and_the_command_it_prints_continues_it() {
    let reference = scratch("term-ref");
    let o = experiment("skill-claim", "0.0001", &reference, &["--threads", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let want = comparable(&reference);
    let root = scratch("term");
    let child = Command::new(BIN)
        .args(["experiment", "skill-claim", "--scale", "0.0001", "--out", root.to_str().unwrap(), "--threads", "2"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Once the first job has checkpointed, SIGTERM to the runner alone: it passes it on.
    let first = root.join("runs/pretrain/swimmer-snn-bilinear-a0-s10/checkpoint.json");
    let start = std::time::Instant::now();
    while !first.exists() {
        assert!(start.elapsed().as_secs() < 120, "no checkpoint after 2 minutes");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(143), "{err}");
    let last = err.trim().lines().last().unwrap_or("").to_string();
    let resume = last.split_once("; continue with: snn4hrl ").map(|(_, c)| c.to_string()).unwrap_or_default();
    assert!(last.starts_with("stopped with ") && !resume.is_empty(), "{err}");
    assert!(!err.contains("FAILED"), "a stopped job is not a failure: {err}");
    let o = Command::new(BIN).args(resume.split(' ')).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(comparable(&root), want, "stopped and continued runs equal the uninterrupted ones");
    fs::remove_dir_all(&root).unwrap();
    fs::remove_dir_all(&reference).unwrap();
}

#[test]
fn killed_experiment_resumes_to_the_same_runs() {
    // Reference: uninterrupted, one job at a time.
    let reference = scratch("kill-ref");
    let started = std::time::Instant::now();
    let o = experiment("skill-claim", "0.0001", &reference, &["--threads", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let full = started.elapsed().as_secs_f64();
    let want = comparable(&reference);
    assert!(want.iter().filter(|(p, _)| p.ends_with("checkpoint.json")).count() == 10, "ten SNNs");
    // Killed (the whole process group: the runner and its jobs) at a pseudo-random moment, then
    // resumed with two jobs at a time and one thread each.
    let seed = std::process::id() as u64;
    let fraction = 0.15 + 0.7 * ((seed.wrapping_mul(6364136223846793005) >> 11) as f64 / (1u64 << 53) as f64);
    eprintln!("kill at {fraction:.2} of {full:.1}s (seed {seed})");
    let root = scratch("kill");
    let mut child = Command::new(BIN)
        .args(["experiment", "skill-claim", "--scale", "0.0001", "--out", root.to_str().unwrap(), "--threads", "2"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .process_group(0)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs_f64(fraction * full));
    let _ = Command::new("kill").args(["-KILL", "--", &format!("-{}", child.id())]).status();
    let _ = child.wait();
    let o = experiment("skill-claim", "0.0001", &root, &["--jobs", "2", "--threads", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(comparable(&root), want, "resumed runs equal the uninterrupted ones");
    assert_eq!(
        fs::read_to_string(root.join("skill-claim/summary.md"))
            .unwrap()
            .lines()
            .filter(|l| l.contains("I(Z;C)"))
            .count(),
        10
    );
    fs::remove_dir_all(&root).unwrap();
    fs::remove_dir_all(&reference).unwrap();
}

#[test]
fn bad_experiment_input_is_a_clear_error() {
    let root = scratch("bad");
    for (args, message) in [
        (vec!["experiment", "maze7"], "unknown experiment `maze7` (known: pretrain-grid"),
        (vec!["experiment", "maze0", "--scale", "0"], "--scale must be in (0, 1]"),
        (vec!["experiment", "maze0", "--scale", "2"], "--scale must be in (0, 1]"),
        (vec!["experiment", "maze0", "--jobs", "0"], "--jobs must be ≥ 1"),
        (vec!["experiment", "maze0", "--jobs", "100000"], "--jobs 100000 × 1 thread(s) is more than"),
    ] {
        let o = Command::new(BIN).args(&args).arg("--out").arg(&root).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(message), "{args:?}: {}", text(&o));
        assert!(!root.exists(), "{args:?} created nothing");
    }
    // A root in use by a live runner is refused (this test process plays the runner: it holds
    // the lock and wrote its pid).
    fs::create_dir_all(&root).unwrap();
    let held = fs::File::create(root.join(".lock")).unwrap();
    held.try_lock().unwrap();
    fs::write(root.join(".lock"), std::process::id().to_string()).unwrap();
    let o = experiment("six-policies", TINY, &root, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains(&format!("is in use by another snn4hrl process (pid {})", std::process::id())),
        "{}",
        text(&o)
    );
    assert!(!root.join("runs").exists(), "nothing ran");
    // A lock file left by a killed runner (its pid, no lock held) is taken over.
    drop(held);
    fs::write(root.join(".lock"), "999999999").unwrap();
    // Runs made at one scale are never taken for another's.
    assert!(experiment("six-policies", TINY, &root, &[]).status.success());
    let before = tree(&root, &|_| false);
    let o = experiment("six-policies", "0.000004", &root, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("was made with other settings (n_iterations")
            || text(&o).contains("was made with other settings (batch_size"),
        "{}",
        text(&o)
    );
    assert_eq!(tree(&root, &|_| false), before, "nothing changed");
    fs::remove_dir_all(&root).unwrap();
}

/// Copies the directory tree `from` to `to`.
fn copy_tree(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_tree(&p, &to.join(e.file_name()));
        } else {
            fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn shipped_skill_sets_with_the_same_settings_are_used_instead_of_trained() {
    // Root A trains everything; its skill sets become the "shipped" ones for root B.
    let (a, b, shipped) = (scratch("ship-a"), scratch("ship-b"), scratch("ship-pretrained"));
    let o = experiment("gather-benchmark", TINY, &a, &["--no-pretrained"]);
    assert!(o.status.success(), "{}", text(&o));
    copy_tree(&a.join("runs/pretrain"), &shipped);
    let o = experiment("gather-benchmark", TINY, &b, &["--pretrained", shipped.to_str().unwrap()]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    // 5 SNNs and the 5 Multi-policy sets come from the shipped directory; nothing of them is trained.
    assert!(out.contains(&format!("shipped skill sets: {} (10 used)", shipped.display())), "{out}");
    assert_eq!(out.matches(" shipped ").count(), 10, "{out}");
    assert!(!b.join("runs/pretrain").exists(), "no skill set trained in B");
    // The downstream runs over them are bitwise those over the skills trained in A.
    let runs = |root: &Path| -> Vec<(PathBuf, String)> {
        comparable(root).into_iter().filter(|(p, _)| !p.ends_with("params.json")).collect()
    };
    assert_eq!(runs(&b), runs(&a).into_iter().filter(|(p, _)| !p.starts_with("pretrain")).collect::<Vec<_>>());
    // Other settings (another scale) do not match: the skills are trained.
    let o = Command::new(BIN)
        .args(["experiment", "gather-benchmark", "--scale", "0.000002", "--dry-run", "--out"])
        .arg(scratch("ship-c"))
        .args(["--pretrained", shipped.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(text(&o).contains("(0 used)"), "{}", text(&o));
    for d in [a, b, shipped] {
        fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn a_root_stopped_then_moved_elsewhere_resumes_to_the_same_runs() {
    // What a root committed to a repository goes through: stopped on one machine, continued
    // from another clone at another path.
    let reference = scratch("moved-ref");
    let o = experiment("gather-benchmark", TINY, &reference, &["--no-pretrained"]);
    assert!(o.status.success(), "{}", text(&o));
    let here = scratch("moved-here");
    let root = here.join("results/gather-benchmark");
    let child = Command::new(BIN)
        .args(["experiment", "gather-benchmark", "--scale", TINY, "--no-pretrained", "--out"])
        .arg(&root)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Stop once a hierarchy over the root's own SNNs has checkpointed.
    let hier = root.join("runs/swimmer-gather-benchmark");
    let start = std::time::Instant::now();
    while !fs::read_dir(&hier).map(|d| d.flatten().any(|e| e.path().join("checkpoint.json").exists())).unwrap_or(false)
    {
        assert!(start.elapsed().as_secs() < 120, "no hierarchy checkpoint after 2 minutes");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", String::from_utf8_lossy(&o.stderr));
    let there = scratch("moved-there");
    fs::rename(&here, &there).unwrap();
    let moved = there.join("results/gather-benchmark");
    let o = experiment("gather-benchmark", TINY, &moved, &["--no-pretrained"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("resuming") || text(&o).contains("starting"), "{}", text(&o));
    assert_eq!(comparable(&moved), comparable(&reference), "the moved root ends as the uninterrupted one");
    fs::remove_dir_all(&there).unwrap();
    fs::remove_dir_all(&reference).unwrap();
}
