//! `snn4hrl experiment NAME [--scale F] [--jobs N] [--out DIR]` and `snn4hrl experiment --list`:
//! run one of the paper's experiments (SPEC §7) end to end — every training run, skill set and
//! exploration rollout it needs, then its figures, headline numbers and report. Before it starts
//! it prints the plan: the jobs, their robot steps and the time expected from this machine's
//! speed on each kind of job, measured then (`snn4hrl::experiments::throughput`). Finished jobs
//! are skipped and interrupted ones resumed, so running the same command again continues where
//! it stopped (see `snn4hrl::experiments`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};

use snn4hrl::error::InputError;
use snn4hrl::experiments::plan::{self, Plan, Status, human};
use snn4hrl::experiments::throughput::{self, Throughput};
use snn4hrl::experiments::{Experiment, JobKind, catalog, figures, runner, slurm};
use snn4hrl::lock::DirLock;
use snn4hrl::resources;

use crate::runner_view::RunnerView;

/// The repository's shipped skill sets, found from where this binary was built.
const SHIPPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../pretrained");
/// The committed experiment roots, whose trained policies time the real workload.
const RESULTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../results");

/// Arguments of `snn4hrl experiment`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["name", "list"])))]
pub struct Args {
    /// The experiment (see --list).
    pub name: Option<String>,
    /// List every experiment and stop.
    #[arg(long)]
    pub list: bool,
    /// Multiply every budget by F (iterations and batch by √F each; seeds, variants and switch
    /// times kept), for a quick look.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Budget factor of skill pre-training (SNNs, Multi-policy sets) apart from the rest
    /// (default: --scale); with 1, downstream runs at --scale use skills at the full budget, the
    /// shipped ones where they exist.
    #[arg(long)]
    pub skills_scale: Option<f64>,
    /// Shipped skill sets: a skill job finished there with the job's exact settings is used
    /// as it is instead of being trained (default: the repository's `pretrained/`).
    #[arg(long, value_name = "DIR", conflicts_with = "no_pretrained")]
    pub pretrained: Option<PathBuf>,
    /// Train every skill set, even where a shipped one matches.
    #[arg(long)]
    pub no_pretrained: bool,
    /// Committed experiment roots (`DIR/NAME/runs/…`) whose trained policies time each kind of
    /// job for the expected times (default: the repository's `results/`).
    #[arg(long, value_name = "DIR")]
    pub results: Option<PathBuf>,
    /// Jobs run at a time.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Worker threads per job (default: cores / jobs, at least 1). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output root (default: `experiments`, or `experiments-scaleF` at another scale). Runs are
    /// shared between the experiments of one root.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the plan and stop (with `--backend slurm`: also every batch script).
    #[arg(long)]
    pub dry_run: bool,
    /// Where jobs run: `local` (subprocesses here) or `slurm` (one batch job each, with
    /// `sbatch`; this command submits them and returns).
    #[arg(long, default_value = "local")]
    pub backend: String,
    /// An extra `sbatch` option for every job, e.g. `--slurm-arg=--partition=cpu`,
    /// `--slurm-arg=--time=24:00:00` (repeatable).
    #[arg(long = "slurm-arg", value_name = "OPTION", allow_hyphen_values = true)]
    pub slurm_args: Vec<String>,
    /// Print where every job stands (finished, running, queued, failed, to run; with the
    /// robot steps done and the Slurm job) and stop.
    #[arg(long)]
    pub status: bool,
    /// Draw the figures, `summary.md` and `report.html` from the jobs finished so far and run
    /// nothing (it may run beside the runner of the same root, e.g. to look at a long experiment
    /// half way).
    #[arg(long)]
    pub figures_only: bool,
    /// Run the one job ID of the plan (what each Slurm job does; `figures` draws the figures).
    #[arg(long, value_name = "ID", hide = true)]
    pub run_job: Option<String>,
}

/// `--list`: every experiment with its jobs, robot steps and the time it is expected to take at
/// scale 1 on this machine, run as the committed roots were (`--jobs` = cores, one thread each):
/// reusing the shipped skill sets, and from scratch. The speeds come from [`plan::estimate`],
/// measured now on the CPU clock; the experiments are taken to run one after another.
fn list(results: &Path) -> Result<()> {
    let cores = resources::cores();
    let shipped = Some(PathBuf::from(SHIPPED)).filter(|d| d.is_dir());
    eprintln!(
        "measuring this machine's speed on each kind of job for the expected times, over the committed runs in {} (a minute or two)…",
        results.display()
    );
    let mut tp = Throughput::with_stand_ins(results, shipped.clone())?;
    let nowhere = std::path::Path::new("/nonexistent-snn4hrl-root");
    let experiments = catalog::all();
    let width = experiments.iter().map(|e| e.name.len()).chain(["experiment".len()]).max().unwrap_or(0);
    println!(
        "{:<width$} {:>5} {:>12} {:>10} {:>12}  reproduces",
        "experiment", "jobs", "robot steps", "expected", "from scratch"
    );
    let (mut jobs, mut steps, mut expected, mut scratch) = (0, 0u64, 0.0, 0.0);
    for e in experiments {
        // A root that does not exist: every job counts as to run, so these are the full budgets.
        let with = |shipped: Option<PathBuf>| plan::Options { shipped, ..plan::Options::at(1.0) };
        let reusing = Plan::new(&e, nowhere, &with(shipped.clone()))?;
        let fresh = Plan::new(&e, nowhere, &with(None))?;
        let (t_reusing, _) = plan::estimate(&reusing, cores, 1, &mut tp)?;
        let (t_fresh, _) = plan::estimate(&fresh, cores, 1, &mut tp)?;
        let n: u64 = fresh.jobs.iter().map(|j| j.steps).sum();
        println!(
            "{:<width$} {:>5} {:>12.3e} {:>10} {:>12}  {}",
            e.name,
            fresh.jobs.len(),
            n as f64,
            human(t_reusing),
            human(t_fresh),
            e.paper
        );
        jobs += fresh.jobs.len();
        steps += n;
        expected += t_reusing;
        scratch += t_fresh;
    }
    println!(
        "{:<width$} {jobs:>5} {:>12.3e} {:>10} {:>12}  the whole paper, one experiment after another",
        "total",
        steps as f64,
        human(expected),
        human(scratch)
    );
    println!(
        "\nexpected: at scale 1 with --jobs {cores} --threads 1 on this machine, reusing the skill sets shipped in {} ({}); from scratch: pre-training them too",
        SHIPPED,
        if shipped.is_some() { "found" } else { "not found: both columns train them" }
    );
    println!("run one with `snn4hrl experiment NAME [--scale F] [--jobs N] [--out DIR]`; --dry-run prints its plan");
    Ok(())
}

/// Runs `snn4hrl experiment`.
pub fn run(args: Args) -> Result<()> {
    let results = args.results.clone().unwrap_or_else(|| PathBuf::from(RESULTS));
    if args.list {
        return list(&results);
    }
    let name = args.name.as_deref().expect("clap requires a name without --list");
    let Some(experiment) = catalog::find(name) else {
        let names: Vec<&str> = catalog::all().iter().map(|e| e.name).collect();
        return Err(InputError::new(format!("unknown experiment `{name}` (known: {})", names.join(", "))).into());
    };
    if !(args.scale.is_finite() && args.scale > 0.0 && args.scale <= 1.0) {
        return Err(InputError::new(format!("--scale must be in (0, 1], got {}", args.scale)).into());
    }
    let skills_scale = args.skills_scale.unwrap_or(args.scale);
    if !(skills_scale.is_finite() && skills_scale > 0.0 && skills_scale <= 1.0) {
        return Err(InputError::new(format!("--skills-scale must be in (0, 1], got {skills_scale}")).into());
    }
    let shipped = match (&args.pretrained, args.no_pretrained) {
        (_, true) => None,
        (Some(dir), false) => {
            if !dir.is_dir() {
                return Err(InputError::new(format!("--pretrained {}: no such directory", dir.display())).into());
            }
            Some(dir.clone())
        }
        (None, false) => Some(PathBuf::from(SHIPPED)).filter(|d| d.is_dir()),
    };
    let options = plan::Options { scale: args.scale, skills_scale, shipped };
    if args.jobs == 0 {
        return Err(InputError::new("--jobs must be ≥ 1").into());
    }
    let cores = resources::cores();
    let threads = match args.threads {
        Some(t) => resources::threads(Some(t))?,
        None => (cores / args.jobs).max(1),
    };
    let max = resources::THREADS_PER_CORE * cores;
    if args.jobs.saturating_mul(threads) > max {
        return Err(InputError::new(format!(
            "--jobs {} × {threads} thread(s) is more than {} per core ({max} on this machine's {cores} cores); results \
             are the same for any split, so use --jobs {cores} or fewer",
            args.jobs,
            resources::THREADS_PER_CORE
        ))
        .into());
    }
    let root = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(if args.scale == 1.0 { "experiments".into() } else { format!("experiments-scale{}", args.scale) })
    });
    if args.backend != "local" && args.backend != "slurm" {
        return Err(InputError::new(format!("--backend must be `local` or `slurm`, not `{}`", args.backend)).into());
    }
    // A cluster job: one job of the plan (or the figures), on its node; no root lock, since
    // the jobs of a root run side by side (each holds its run directory's lock).
    if let Some(id) = &args.run_job {
        return run_job(&experiment, &root, &options, id, threads, cores);
    }
    if args.figures_only {
        return run_job(&experiment, &root, &options, slurm::FIGURES_JOB, threads, cores);
    }
    if args.status {
        return status(&experiment, &root, &options);
    }
    // One runner per root (a dry run only reads).
    let _lock = if args.dry_run {
        None
    } else {
        std::fs::create_dir_all(&root)
            .map_err(|e| InputError::new(format!("cannot create the output root {}: {e}", root.display())))?;
        Some(DirLock::take(&root, "experiment root")?)
    };
    let plan = Plan::new(&experiment, &root, &options)?;
    eprintln!("measuring this machine's speed on the plan's kinds of job for the expected times…");
    let mut tp = Throughput::with_stand_ins(&results, options.shipped.clone())?;
    let (expected, per_job) = plan::estimate(&plan, args.jobs, threads, &mut tp)?;
    println!("experiment {} — {}", experiment.name, experiment.paper);
    println!("scale {} (skills {skills_scale}) → {}", args.scale, root.display());
    if let Some(dir) = &options.shipped {
        let used = plan.jobs.iter().filter(|p| p.shipped).count();
        println!("shipped skill sets: {} ({used} used)", dir.display());
    }
    println!("{:<44} {:<12} {:>12} {:>10} {:>10}", "job", "runs", "robot steps", "status", "expected");
    for (p, s) in plan.jobs.iter().zip(&per_job) {
        let what = match &p.job.kind {
            JobKind::Pretrain => "pretrain",
            JobKind::Train => "train",
            JobKind::Hier { .. } => "hier",
            JobKind::Transition { .. } => "transition",
            JobKind::Multipolicy { .. } => "multipolicy",
            JobKind::Explore { .. } => "explore",
        };
        let status = match p.status {
            _ if p.shipped => "shipped".to_string(),
            Status::Fresh => "to run".to_string(),
            Status::Partial(done) => format!("{:.0} % done", 100.0 * done as f64 / p.steps.max(1) as f64),
            Status::Finished => "finished".to_string(),
        };
        println!(
            "{:<44} {:<12} {:>12} {:>10} {:>10}",
            p.job.id,
            what,
            p.steps,
            status,
            if p.remaining() > 0 { human(*s) } else { "–".into() }
        );
    }
    let remaining: u64 = plan.jobs.iter().map(|p| p.remaining()).sum();
    let finished = plan.jobs.iter().filter(|p| p.status == Status::Finished).count();
    println!(
        "{} jobs ({finished} finished); {remaining} robot steps to run; expected {} with {} job(s) at a time × {threads} thread(s)",
        plan.jobs.len(),
        human(expected),
        args.jobs
    );
    let measured = plan::measured_speeds(&plan);
    let from_runs: Vec<String> = measured
        .iter()
        .map(|(kind, (rate, n))| format!("{kind}: {rate:.0} robot steps/s, median of {n} run(s)"))
        .collect();
    println!(
        "(expected times: {}speed measured now on one thread, on the CPU clock (so work beside it on the machine does not lengthen it) — the trained policy of a committed run of the same kind in {}, one path in each lane; else a hierarchy's over one path of its trained skills (for skills still to train, those of the same name in the pretrained directory); else the physics under random actions × {:.2} — plus the update, {:.1} ns per policy step and multiply-add of the policy network and {:.2} ns per entry of the baseline's Gram matrix, × {:.2} per extra thread)",
        if from_runs.is_empty() {
            String::new()
        } else {
            format!(
                "where this root has runs of the same kind, the speed they measured ({}); else ",
                from_runs.join("; ")
            )
        },
        results.display(),
        throughput::SAMPLING_EFFICIENCY,
        throughput::UPDATE_SECONDS_PER_MULTIPLY_ADD * 1e9,
        throughput::BASELINE_SECONDS_PER_GRAM_ENTRY * 1e9,
        throughput::THREAD_EFFICIENCY
    );
    if args.backend == "slurm" {
        let root = std::fs::canonicalize(&root).unwrap_or(root.clone());
        let pretrained = args.pretrained.as_ref().map(|d| std::fs::canonicalize(d).unwrap_or(d.clone()));
        let experiment_args = same_experiment(&args, experiment.name, &root, pretrained.as_deref());
        let how = slurm::Submission {
            exe: std::env::current_exe()?,
            experiment_args,
            threads,
            sbatch_args: &args.slurm_args,
            name: experiment.name,
        };
        let plan = Plan { root: root.clone(), ..plan };
        let n = slurm::submit(&plan, &how, args.dry_run, &mut |line| println!("{line}"))?;
        if !args.dry_run {
            let same: Vec<String> = how.experiment_args.iter().map(|a| a.to_string_lossy().into_owned()).collect();
            println!("{n} Slurm job(s) submitted; watch them with: snn4hrl {} --status", same.join(" "));
        }
        return Ok(());
    }
    if args.dry_run {
        return Ok(());
    }
    let start = Instant::now();
    let same = same_experiment(&args, experiment.name, &root, args.pretrained.as_deref());
    let same: Vec<String> = same.iter().map(|a| a.to_string_lossy().into_owned()).collect();
    let resume = format!("snn4hrl {} --jobs {} --threads {threads}", same.join(" "), args.jobs);
    crate::signals::on_signal("once the running jobs have stopped after their current iteration");
    let exe = std::env::current_exe().context("cannot find the snn4hrl binary to run jobs with")?;
    let failures = runner::run(&exe, &plan, args.jobs, threads, &resume, &mut RunnerView::new())?;
    let wall = start.elapsed().as_secs_f64();
    let plan = Plan::new(&experiment, &root, &options)?;
    eprintln!("drawing the figures");
    let summary = figures::render(&experiment, &plan, cores)?;
    println!("\n{summary}");
    println!("figures, summary.md and report.html: {}", root.join(experiment.name).display());
    println!("wall time {} (expected {})", human(wall), human(expected));
    if !failures.is_empty() {
        for f in &failures {
            eprintln!("failed: {} — {} (log: {})", f.id, f.reason, f.log.display());
        }
        anyhow::bail!(
            "{} of {} jobs did not finish; run the same command again to retry them",
            failures.len(),
            plan.jobs.len()
        );
    }
    Ok(())
}

/// `--run-job ID`: runs one job of the plan in the foreground (a Slurm job's work), or with
/// `figures` draws the figures, `summary.md` and `report.html` from what is finished.
fn run_job(
    experiment: &Experiment,
    root: &std::path::Path,
    options: &plan::Options,
    id: &str,
    threads: usize,
    cores: usize,
) -> Result<()> {
    let plan = Plan::new(experiment, root, options)?;
    if id == slurm::FIGURES_JOB {
        let summary = figures::render(experiment, &plan, cores)?;
        println!("{summary}");
        return Ok(());
    }
    let Some(p) = plan.get(id) else {
        return Err(InputError::new(format!("experiment {} has no job `{id}`", experiment.name)).into());
    };
    crate::signals::on_signal("once the job has stopped after its current iteration");
    let exe = std::env::current_exe().context("cannot find the snn4hrl binary to run jobs with")?;
    let code = runner::run_one(&exe, p, &plan, threads, &mut RunnerView::lines())?;
    if code != 0 {
        std::process::exit(code);
    }
    Ok(())
}

/// `--status`: where every job of the plan stands, from the run directories, their locks and
/// (for submitted jobs) `squeue` / `sacct`.
fn status(experiment: &Experiment, root: &std::path::Path, options: &plan::Options) -> Result<()> {
    let plan = Plan::new(experiment, root, options)?;
    let queue = slurm::queue();
    println!("experiment {} at scale {} in {}", experiment.name, options.scale, root.display());
    println!("{:<44} {:<34} {:>25}  slurm job", "job", "state", "robot steps done");
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    let mut failed = Vec::new();
    for p in &plan.jobs {
        let (state, jobid) = slurm::job_state(p, root, &queue);
        if state.starts_with("failed") {
            failed.push(p.job.id.clone());
        }
        let done = match p.status {
            Status::Finished => p.steps,
            Status::Partial(s) => s,
            Status::Fresh => 0,
        };
        let state = if p.shipped { "finished (shipped)".to_string() } else { state };
        // Counted by what the state is, without its details in parentheses.
        *counts.entry(state.split(" (").next().unwrap_or("").to_string()).or_default() += 1;
        println!(
            "{:<44} {:<34} {:>25}  {}",
            p.job.id,
            state,
            format!("{done} / {}", p.steps),
            jobid.unwrap_or_else(|| "–".into())
        );
    }
    if let Some((state, jobid)) = slurm::figures_state(root, &queue) {
        println!("{:<44} {:<34} {:>25}  {jobid}", "figures, summary.md, report.html", state, "");
    }
    let summary: Vec<String> = counts.iter().map(|(k, v)| format!("{v} {k}")).collect();
    println!("{} jobs: {}", plan.jobs.len(), summary.join(", "));
    for id in failed {
        let log = runner::log_path(root, &id);
        println!("failed: {id}: {} (log: {})", runner::last_line(&log), log.display());
    }
    Ok(())
}

/// This experiment's command line without the program: its name, budgets, root and shipped
/// skills (`pretrained` in the form to record). What continues it, and what every cluster job
/// runs.
fn same_experiment(
    args: &Args,
    name: &str,
    root: &std::path::Path,
    pretrained: Option<&std::path::Path>,
) -> Vec<std::ffi::OsString> {
    let mut a: Vec<std::ffi::OsString> =
        vec!["experiment".into(), name.into(), "--scale".into(), args.scale.to_string().into()];
    if let Some(f) = args.skills_scale {
        a.extend(["--skills-scale".into(), f.to_string().into()]);
    }
    a.extend(["--out".into(), root.as_os_str().to_owned()]);
    match (pretrained, args.no_pretrained) {
        (Some(dir), _) => a.extend(["--pretrained".into(), dir.as_os_str().to_owned()]),
        (None, true) => a.push("--no-pretrained".into()),
        (None, false) => {}
    }
    a
}
