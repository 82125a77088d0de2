//! `snn4hrl experiment NAME [--scale F] [--jobs N] [--out DIR]` and `snn4hrl experiment --list`:
//! run one of the paper's experiments (SPEC §7) end to end — every training run, skill set and
//! exploration rollout it needs, then its figures, headline numbers and report. Before it starts
//! it prints the plan: the jobs, their robot steps and the time expected from this machine's
//! measured physics speed. Finished jobs are skipped and interrupted ones resumed, so running the
//! same command again continues where it stopped (see `crate::experiments`).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;

use crate::error::InputError;

/// The repository's shipped skill sets, found from where this binary was built.
const SHIPPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../pretrained");
use crate::experiments::plan::{self, Plan, Status, Throughput, human};
use crate::experiments::{JobKind, catalog, figures, runner};
use crate::lock::DirLock;
use crate::resources;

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
    /// Print the plan and stop.
    #[arg(long)]
    pub dry_run: bool,
}

fn list() {
    println!("{:<18} {:>5} {:>12}  reproduces", "experiment", "jobs", "robot steps");
    for e in catalog::all() {
        // A root that does not exist: every job counts as to run, so these are the full budgets.
        let plan = Plan::new(&e, std::path::Path::new("/nonexistent-snn4hrl-root"), &plan::Options::at(1.0));
        let (jobs, steps) = plan.map(|p| (p.jobs.len(), p.jobs.iter().map(|j| j.steps).sum::<u64>())).unwrap_or((0, 0));
        println!("{:<18} {:>5} {:>12.3e}  {}", e.name, jobs, steps as f64, e.paper);
    }
    println!("\nrun one with `snn4hrl experiment NAME [--scale F] [--jobs N] [--out DIR]`; --dry-run prints its plan");
}

/// Runs `snn4hrl experiment`.
pub fn run(args: Args) -> Result<()> {
    if args.list {
        list();
        return Ok(());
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
    // One runner per root (a dry run only reads).
    let _lock = if args.dry_run {
        None
    } else {
        std::fs::create_dir_all(&root)
            .map_err(|e| InputError::new(format!("cannot create the output root {}: {e}", root.display())))?;
        Some(DirLock::take(&root, "experiment root")?)
    };
    let plan = Plan::new(&experiment, &root, &options)?;
    let mut tp = Throughput::new();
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
    println!(
        "(expected times: physics speed measured now on one thread × {:.2} for sampling, plus {:.1} µs of update per policy step, × {:.2} per extra thread)",
        plan::SAMPLING_EFFICIENCY,
        plan::UPDATE_SECONDS_PER_POLICY_STEP * 1e6,
        plan::THREAD_EFFICIENCY
    );
    if args.dry_run {
        return Ok(());
    }
    let start = Instant::now();
    let mut resume = format!(
        "snn4hrl experiment {} --scale {} --jobs {} --threads {threads} --out {}",
        experiment.name,
        args.scale,
        args.jobs,
        root.display()
    );
    if let Some(f) = args.skills_scale {
        resume.push_str(&format!(" --skills-scale {f}"));
    }
    match (&args.pretrained, args.no_pretrained) {
        (Some(dir), _) => resume.push_str(&format!(" --pretrained {}", dir.display())),
        (None, true) => resume.push_str(" --no-pretrained"),
        (None, false) => {}
    }
    let failures = runner::run(&plan, args.jobs, threads, &resume)?;
    let wall = start.elapsed().as_secs_f64();
    let plan = Plan::new(&experiment, &root, &options)?;
    eprintln!("drawing the figures");
    let summary = figures::render(&experiment, &plan, cores, Some(wall))?;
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
