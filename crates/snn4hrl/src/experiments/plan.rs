//! One experiment's jobs made concrete: the settings after `--scale`, the run directories, what
//! is already finished, and how long the rest should take on this machine.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use super::throughput::{
    SAMPLING_EFFICIENCY, SkillsKind, THREAD_EFFICIENCY, Throughput, committed_kind, update_seconds_per_policy_step,
};
use super::{Experiment, Job, JobKind};
use crate::checkpoint::Counters;
use crate::config::{ExperimentConfig, RunParams, default_physics};
use crate::error::InputError;
use crate::presets;
use crate::progress::Table;

/// Where a job stands.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Nothing on disk yet (or a directory without params.json, which is redone).
    Fresh,
    /// Interrupted after this many robot steps; it will be resumed.
    Partial(u64),
    /// Done.
    Finished,
}

/// A job with its concrete settings.
#[derive(Clone, Debug)]
pub struct Planned {
    /// The job.
    pub job: Job,
    /// Its directory (`ROOT/runs/ID`).
    pub dir: PathBuf,
    /// Overrides after scaling (the job's own first).
    pub sets: Vec<String>,
    /// The configuration a training job runs (one member's for a Multi-policy set).
    pub config: Option<ExperimentConfig>,
    /// Robot steps of the whole job at this scale.
    pub steps: u64,
    /// Where it stands.
    pub status: Status,
    /// The budget factor it runs at (`--skills-scale` for skill pre-training, else `--scale`).
    pub scale: f64,
    /// Whether `dir` is a shipped skill set (`pretrained/`), used as it is.
    pub shipped: bool,
}

impl Planned {
    /// Robot steps still to run.
    pub fn remaining(&self) -> u64 {
        match self.status {
            Status::Fresh => self.steps,
            Status::Partial(done) => self.steps.saturating_sub(done),
            Status::Finished => 0,
        }
    }

    /// The sum over the job's runs (its directory's and, for a Multi-policy set, its `policy*`
    /// members') of `column` in the last row of each `progress.csv`: the robot steps
    /// (`EnvSteps`) or the seconds of training (`Time`, which a resumed run carries on) recorded
    /// so far; 0 where nothing is recorded.
    pub fn recorded(&self, column: &str) -> f64 {
        recorded_in(&self.dir, column)
    }
}

/// [`Planned::recorded`] for the job in `dir`.
pub(crate) fn recorded_in(dir: &Path, column: &str) -> f64 {
    let one = |csv: &Path| -> Option<f64> { Table::read(csv).ok()?.last()?.get(column).copied() };
    let mut total = one(&dir.join("progress.csv")).unwrap_or(0.0);
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with("policy") {
                total += one(&e.path().join("progress.csv")).unwrap_or(0.0);
            }
        }
    }
    total
}

/// The jobs of an experiment, deduplicated and in dependency order.
pub struct Plan {
    /// Output root.
    pub root: PathBuf,
    /// Budget factor of the downstream and other jobs.
    pub scale: f64,
    /// Jobs: every job after the jobs it depends on.
    pub jobs: Vec<Planned>,
}

/// How to plan: the budget factors and where shipped skill sets are.
#[derive(Clone, Debug)]
pub struct Options {
    /// Budget factor (`--scale`).
    pub scale: f64,
    /// Budget factor of skill pre-training, Multi-policy sets included (`--skills-scale`;
    /// default `scale`).
    pub skills_scale: f64,
    /// Shipped skill sets (`pretrained/`): a pre-training or Multi-policy job whose directory
    /// `SHIPPED/NAME` (NAME: the job id without `pretrain/`) is finished with the job's exact
    /// settings is used from there instead of being trained.
    pub shipped: Option<PathBuf>,
}

impl Options {
    /// Every job at `scale`, nothing shipped.
    pub fn at(scale: f64) -> Self {
        Options { scale, skills_scale: scale, shipped: None }
    }
}

/// The overrides that shrink a configuration's budget by `scale`: iterations and batch each by
/// √scale (at least one iteration; a hierarchy's batch at least one switch, and a pre-training
/// batch whose latent switches, or a transition's practice, at least one stretch), paths cut only when a batch would be
/// shorter than one path. Nothing at scale 1.
pub fn scale_sets(config: &ExperimentConfig, scale: f64) -> Vec<String> {
    if scale == 1.0 {
        return Vec::new();
    }
    let r = scale.sqrt();
    let t = config.switch_time.max(config.switch_latent_every).max(config.transition_every).max(1);
    let iterations = ((config.n_iterations as f64 * r).round() as usize).max(1);
    let batch = ((config.batch_size as f64 * r).round() as usize).max(t);
    let path = config.max_path_length.min(batch).max(t.min(config.max_path_length));
    vec![format!("n_iterations={iterations}"), format!("batch_size={batch}"), format!("max_path_length={path}")]
}

/// Rollouts of a pre-training run's final visitation plot at `scale` (paper: 100).
pub fn visit_rollouts(scale: f64) -> usize {
    ((100.0 * scale.sqrt()).round() as usize).max(6)
}

/// Manager rollouts `hier` draws at the end of a run.
const HIER_VISIT_ROLLOUTS: usize = 5;
/// Start-up of a job (process, model compilation, first allocation), seconds.
const JOB_STARTUP_SECONDS: f64 = 0.5;

/// Robot steps of a training job's final plot: its visitation rollouts.
fn final_plot_steps(kind: &JobKind, config: &ExperimentConfig, scale: f64) -> u64 {
    let per = config.max_path_length as u64;
    match kind {
        JobKind::Hier { .. } | JobKind::Transition { .. } => HIER_VISIT_ROLLOUTS as u64 * per,
        JobKind::Multipolicy { k } => (*k * visit_rollouts(scale)) as u64 * per,
        _ => visit_rollouts(scale) as u64 * per,
    }
}

/// Steps of an exploration rollout at `scale` (at least one switch).
pub fn explore_steps(steps: usize, switch_time: usize, scale: f64) -> usize {
    ((steps as f64 * scale).round() as usize).max(switch_time)
}

/// The configuration of `preset` with `seed` and `sets` applied, checked.
fn configure(preset: &str, seed: u64, sets: &[String]) -> Result<ExperimentConfig, InputError> {
    let mut config = presets::find(preset)?.config;
    config.seed = seed;
    for s in sets {
        config.set(s)?;
    }
    config.resolve()?;
    Ok(config)
}

/// (iterations done, robot steps done) from a run's checkpoint.
fn checkpoint_progress(dir: &Path) -> Option<(u64, u64)> {
    let c = Counters::read(&dir.join("checkpoint.json")).ok()??;
    Some((c.iterations_done, c.env_steps))
}

/// Fails if the run in `dir` was made with settings other than `want`, naming what differs.
fn check_same(dir: &Path, want: &ExperimentConfig) -> Result<(), InputError> {
    let have = RunParams::load(dir)?.config;
    if &have == want {
        return Ok(());
    }
    let (a, b) = (serde_json::to_value(&have).expect("serialises"), serde_json::to_value(want).expect("serialises"));
    let diff: Vec<String> = b
        .as_object()
        .expect("object")
        .iter()
        .filter(|(k, v)| a.get(k.as_str()) != Some(v))
        .map(|(k, v)| format!("{k}: {} on disk, {v} planned", a.get(k.as_str()).cloned().unwrap_or_default()))
        .collect();
    Err(InputError::new(format!(
        "{} was made with other settings ({}); use another --out (e.g. one per --scale) or remove it",
        dir.display(),
        diff.join("; ")
    )))
}

/// Status of a training run directory whose configuration should be `want`.
fn run_status(dir: &Path, want: &ExperimentConfig) -> Result<Status, InputError> {
    if !dir.join("params.json").exists() {
        return Ok(Status::Fresh);
    }
    check_same(dir, want)?;
    Ok(match checkpoint_progress(dir) {
        Some((done, _)) if done >= want.n_iterations as u64 && dir.join("visitation.png").exists() => Status::Finished,
        Some((_, steps)) => Status::Partial(steps),
        None => Status::Partial(0),
    })
}

impl Plan {
    /// Plans `experiment` under `root`.
    pub fn new(experiment: &Experiment, root: &Path, options: &Options) -> Result<Self, InputError> {
        let mut seen: BTreeMap<String, Job> = BTreeMap::new();
        let mut jobs = Vec::new();
        for job in &experiment.jobs {
            if let Some(prev) = seen.get(&job.id) {
                assert_eq!(prev, job, "two different jobs share the id {}", job.id);
                continue;
            }
            seen.insert(job.id.clone(), job.clone());
            jobs.push(plan_job(job, root, options)?);
        }
        // Dependency order (the catalog lists skills first, but do not rely on it).
        let mut ordered: Vec<Planned> = Vec::new();
        let mut placed: BTreeSet<String> = BTreeSet::new();
        while !jobs.is_empty() {
            let before = jobs.len();
            let mut rest = Vec::new();
            for p in jobs {
                if p.job.deps().iter().all(|d| placed.contains(*d)) {
                    placed.insert(p.job.id.clone());
                    ordered.push(p);
                } else {
                    rest.push(p);
                }
            }
            assert!(rest.len() < before, "a job depends on a job outside its experiment");
            jobs = rest;
        }
        Ok(Plan { root: root.to_path_buf(), scale: options.scale, jobs: ordered })
    }

    /// The planned job with this id.
    pub fn get(&self, id: &str) -> Option<&Planned> {
        self.jobs.iter().find(|p| p.job.id == id)
    }
}

/// Where a Multi-policy set of `k` members like `first` (its first member; member `i` has seed
/// `first.seed + 10 i`) stands in `dir`, and the robot steps its members have done.
fn multipolicy_status(dir: &Path, first: &ExperimentConfig, k: usize) -> Result<Status, InputError> {
    let mut member = first.clone();
    let per = (member.batch_size * member.n_iterations) as u64;
    let mut done = 0;
    let mut all = dir.join("skillset.json").exists();
    for i in 0..k {
        member.seed = first.seed + 10 * i as u64;
        match run_status(&dir.join(format!("policy{i}")), &member)? {
            Status::Finished => done += per,
            Status::Partial(s) => {
                done += s;
                all = false;
            }
            Status::Fresh => all = false,
        }
    }
    Ok(if all {
        Status::Finished
    } else if done > 0 {
        Status::Partial(done)
    } else {
        Status::Fresh
    })
}

/// The shipped directory of a skill job, if one is finished with exactly these settings.
fn shipped_dir(job: &Job, config: &ExperimentConfig, options: &Options) -> Option<PathBuf> {
    let name = job.id.strip_prefix("pretrain/")?;
    let dir = options.shipped.as_ref()?.join(name);
    let status = match &job.kind {
        JobKind::Multipolicy { k } => multipolicy_status(&dir, config, *k),
        _ => run_status(&dir, config),
    };
    matches!(status, Ok(Status::Finished)).then_some(dir)
}

fn plan_job(job: &Job, root: &Path, options: &Options) -> Result<Planned, InputError> {
    let dir = root.join("runs").join(&job.id);
    let mut sets = job.sets.clone();
    let skills = matches!(job.kind, JobKind::Pretrain | JobKind::Multipolicy { .. } | JobKind::Transition { .. });
    let scale = if skills { options.skills_scale } else { options.scale };
    let planned = |dir, sets, config, steps, status, shipped| Planned {
        job: job.clone(),
        dir,
        sets,
        config,
        steps,
        status,
        scale,
        shipped,
    };
    let (config, steps, status) = match &job.kind {
        JobKind::Explore { steps, switch_time, .. } => {
            let n = explore_steps(*steps, *switch_time, scale) as u64;
            let done = dir.join("explore.png").exists() && dir.join("explore.txt").exists();
            (None, n, if done { Status::Finished } else { Status::Fresh })
        }
        JobKind::Multipolicy { k } => {
            let base = configure(&job.preset, job.seed, &sets)?;
            sets.extend(scale_sets(&base, scale));
            let member = configure(&job.preset, job.seed, &sets)?;
            let steps = (member.batch_size * member.n_iterations * *k) as u64;
            if let Some(shipped) = shipped_dir(job, &member, options) {
                return Ok(planned(shipped, sets, Some(member), steps, Status::Finished, true));
            }
            let status = multipolicy_status(&dir, &member, *k)?;
            (Some(member), steps, status)
        }
        JobKind::Pretrain | JobKind::Train | JobKind::Hier { .. } | JobKind::Transition { .. } => {
            let base = configure(&job.preset, job.seed, &sets)?;
            sets.extend(scale_sets(&base, scale));
            let config = configure(&job.preset, job.seed, &sets)?;
            let steps = (config.batch_size * config.n_iterations) as u64;
            if skills && let Some(shipped) = shipped_dir(job, &config, options) {
                return Ok(planned(shipped, sets, Some(config), steps, Status::Finished, true));
            }
            let status = run_status(&dir, &config)?;
            (Some(config), steps, status)
        }
    };
    Ok(planned(dir, sets, config, steps, status, false))
}

/// What a job's speed is taken to be like: its preset and, for a hierarchy, the preset of its
/// skills (a Multi-policy set and an SNN swim differently) and how its skills end (a random T's
/// lanes wait on each other, a learned termination's manager acts every robot step) and its
/// manager network (a GRU's windows are sensed every robot step). `None` for jobs that are not
/// one run.
fn speed_kind(plan: &Plan, p: &Planned) -> Option<String> {
    match &p.job.kind {
        JobKind::Pretrain | JobKind::Train => Some(p.job.preset.clone()),
        JobKind::Transition { skills } => Some(format!("{} over {}", p.job.preset, plan.get(skills)?.job.preset)),
        JobKind::Hier { skills } => {
            let (switching, manager) = p.config.as_ref().map_or(("", ""), |c| (c.switching_label(), c.manager_label()));
            Some(format!("{} over {}{switching}{manager}", p.job.preset, plan.get(skills)?.job.preset))
        }
        JobKind::Multipolicy { .. } | JobKind::Explore { .. } => None,
    }
}

/// Robot steps per second a run measured over its whole life (`EnvSteps / Time` of the last
/// committed row of its `progress.csv`), if it has run an iteration.
fn measured_rate(dir: &Path) -> Option<f64> {
    let csv = dir.join("progress.csv");
    let last = Table::read(&csv).ok()?.last()?;
    let (steps, seconds) = (*last.get("EnvSteps")?, *last.get("Time")?);
    (steps > 0.0 && seconds > 0.0).then_some(steps / seconds)
}

/// Speeds this root's own runs measured, by [`speed_kind`]: the median over its runs (finished
/// or interrupted, not shipped) and how many there were. Trained policies can move a robot into
/// walls far more than anything measured before a run, so where a kind has run here, its
/// runs know best.
pub fn measured_speeds(plan: &Plan) -> BTreeMap<String, (f64, usize)> {
    let mut rates: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for p in plan.jobs.iter().filter(|p| !p.shipped && p.status != Status::Fresh) {
        if let (Some(kind), Some(rate)) = (speed_kind(plan, p), measured_rate(&p.dir)) {
            rates.entry(kind).or_default().push(rate);
        }
    }
    rates
        .into_iter()
        .map(|(kind, mut r)| {
            r.sort_by(f64::total_cmp);
            let n = r.len();
            let median = if n % 2 == 1 { r[n / 2] } else { 0.5 * (r[n / 2 - 1] + r[n / 2]) };
            (kind, (median, n))
        })
        .collect()
}

/// Expected wall seconds of the unfinished jobs with `jobs` running at a time on `threads`
/// threads each, then the schedule the runner follows (dependency order, first free slot).
/// Per-job times come from the speed this root's runs of the same kind measured
/// ([`measured_speeds`], at the threads they ran with), else from speeds measured now (see
/// [`super::throughput`]): over a committed run of the same kind, over the hierarchy's trained
/// (or stand-in) skills, or the task's physics under random actions; plus the update.
pub fn estimate(plan: &Plan, jobs: usize, threads: usize, tp: &mut Throughput) -> anyhow::Result<(f64, Vec<f64>)> {
    let speed = threads as f64 * THREAD_EFFICIENCY.powi(threads as i32 - 1);
    let measured = measured_speeds(plan);
    let mut seconds = Vec::new();
    for p in &plan.jobs {
        let s = match (&p.job.kind, &p.config) {
            (JobKind::Explore { robot, .. }, _) => {
                let config = ExperimentConfig {
                    robot: robot.clone(),
                    physics: default_physics(robot),
                    ..ExperimentConfig::default()
                };
                p.remaining() as f64 / tp.physics(&config)?
            }
            (kind, Some(config)) if let Some((rate, _)) = speed_kind(plan, p).and_then(|k| measured.get(&k)) => {
                let plot = if p.status == Status::Finished { 0 } else { final_plot_steps(kind, config, p.scale) };
                (p.remaining() + plot) as f64 / rate
            }
            (kind, Some(config)) => {
                let sampling = match sampling_speed(plan, p, kind, config, tp)? {
                    Some(rate) => rate,
                    None => tp.physics(config)? * SAMPLING_EFFICIENCY,
                };
                let plot = if p.status == Status::Finished { 0 } else { final_plot_steps(kind, config, p.scale) };
                let policy_steps = p.remaining() as f64 * config.update_rows_per_robot_step();
                (p.remaining() + plot) as f64 / (sampling * speed)
                    + policy_steps * update_seconds_per_policy_step(config)? / speed
            }
            (_, None) => 0.0,
        };
        seconds.push(if p.status == Status::Finished { 0.0 } else { s + JOB_STARTUP_SECONDS });
    }
    // List scheduling: a job starts when a slot is free and its dependencies are done.
    let mut finish: BTreeMap<&str, f64> = BTreeMap::new();
    let mut slots = vec![0.0f64; jobs.max(1)];
    for (p, s) in plan.jobs.iter().zip(&seconds) {
        let ready = p.job.deps().iter().map(|d| finish.get(d).copied().unwrap_or(0.0)).fold(0.0, f64::max);
        let slot = slots.iter_mut().min_by(|a, b| a.total_cmp(b)).expect("a slot");
        let start = slot.max(ready);
        *slot = start + s;
        finish.insert(&p.job.id, *slot);
    }
    Ok((slots.iter().cloned().fold(0.0, f64::max), seconds))
}

/// The sampling speed of training job `p` on one thread, measured over trained policies where
/// there are some: a committed run of its kind, else (a hierarchy) its skills once trained or
/// the shipped skills that stand in for them. `None`: nothing trained to time it over.
fn sampling_speed(
    plan: &Plan,
    p: &Planned,
    kind: &JobKind,
    config: &ExperimentConfig,
    tp: &mut Throughput,
) -> anyhow::Result<Option<f64>> {
    let skills = match kind {
        JobKind::Hier { skills } => plan.get(skills),
        _ => None,
    };
    let skills_kind = skills.map(|s| match s.job.kind {
        JobKind::Multipolicy { .. } => SkillsKind::MultiPolicy,
        _ => SkillsKind::Snn,
    });
    if let Some(rate) = tp.committed(&committed_kind(config, &p.job.preset, skills_kind))? {
        return Ok(Some(rate));
    }
    let Some(skills) = skills else {
        return Ok(None);
    };
    let dir =
        if skills.status == Status::Finished { Some(skills.dir.clone()) } else { tp.shipped_stand_in(&skills.job.id) };
    dir.map(|dir| tp.hierarchy(config, &dir)).transpose()
}

/// `1h 02m`, `3m 05s`, `12s`.
pub fn human(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match s {
        0..60 => format!("{s}s"),
        60..3600 => format!("{}m {:02}s", s / 60, s % 60),
        3600..86400 => format!("{}h {:02}m", s / 3600, s % 3600 / 60),
        _ => format!("{}d {:02}h", s / 86400, s % 86400 / 3600),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_shrinks_the_budget_by_the_factor_and_keeps_paths_whole() {
        let c = presets::find("swimmer-snn-bilinear-mi").unwrap().config;
        assert!(scale_sets(&c, 1.0).is_empty());
        // 500 × 50,000 at 0.01: 50 iterations × 5,000 steps (1 % of the steps), paths of 500 kept.
        assert_eq!(scale_sets(&c, 0.01), ["n_iterations=50", "batch_size=5000", "max_path_length=500"]);
        // At 1e-6 the batch (50) is shorter than a path, so the path is cut to the batch.
        assert_eq!(scale_sets(&c, 1e-6), ["n_iterations=1", "batch_size=50", "max_path_length=50"]);
        // A hierarchy keeps at least one switch per batch and per path.
        let h = presets::find("swimmer-maze0-hier").unwrap().config;
        assert_eq!(scale_sets(&h, 1e-8), ["n_iterations=1", "batch_size=500", "max_path_length=500"]);
        // A latent that switches every 100 steps keeps at least one stretch per batch and path.
        let s = presets::find("ant-snn-bilinear-mi-switching").unwrap().config;
        assert_eq!(scale_sets(&s, 1e-6), ["n_iterations=1", "batch_size=100", "max_path_length=100"]);
        assert_eq!(explore_steps(1_000_000, 500, 1e-6), 500);
        assert_eq!(explore_steps(1_000_000, 500, 0.01), 10_000);
    }

    #[test]
    fn a_hierarchy_over_trained_skills_is_timed_over_them() {
        let experiment = super::super::catalog::find("maze0").unwrap();
        let root = std::env::temp_dir().join(format!("snn4hrl-estimate-{}", std::process::id()));
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained");
        let timed = |options: &Options| {
            let plan = Plan::new(&experiment, &root, options).unwrap();
            let mut tp = Throughput::new();
            let (total, _) = estimate(&plan, 2, 1, &mut tp).unwrap();
            assert!(total.is_finite() && total > 0.0);
            tp.measured().1
        };
        // The shipped skill sets match at skills scale 1: the hierarchies are timed over them.
        assert_eq!(timed(&Options { scale: 1e-8, skills_scale: 1.0, shipped: Some(shipped) }), 1);
        // Without them the skills are still to train: the bare physics stands in.
        assert_eq!(timed(&Options::at(1e-8)), 0);
    }

    #[test]
    fn a_kind_that_has_run_in_the_root_is_timed_by_its_runs() {
        let experiment = super::super::catalog::find("maze0").unwrap();
        let root = std::env::temp_dir().join(format!("snn4hrl-measured-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let options = Options::at(1e-8);
        let plan = Plan::new(&experiment, &root, &options).unwrap();
        // One CoM run interrupted after its first iteration: 2,000 robot steps in 20 s.
        let first = plan.get("swimmer-maze0/com-seed1").unwrap();
        std::fs::create_dir_all(&first.dir).unwrap();
        let params = RunParams {
            preset: first.job.preset.clone(),
            snn4hrl_version: env!("CARGO_PKG_VERSION").into(),
            config: first.config.clone().unwrap(),
            skills: None,
        };
        std::fs::write(first.dir.join("params.json"), serde_json::to_vec(&params).unwrap()).unwrap();
        std::fs::write(first.dir.join("progress.csv"), "Iteration,EnvSteps,Time\n0,2000,20.0\n").unwrap();
        let plan = Plan::new(&experiment, &root, &options).unwrap();
        let speeds = measured_speeds(&plan);
        assert_eq!(speeds.get("swimmer-maze0-com"), Some(&(100.0, 1)), "{speeds:?}");
        assert_eq!(speeds.len(), 1, "no other kind has run: {speeds:?}");
        let (_, seconds) = estimate(&plan, 2, 1, &mut Throughput::new()).unwrap();
        let at = |id: &str| plan.jobs.iter().position(|p| p.job.id == id).unwrap();
        // Its sibling, still to run, at those 100 steps/s: its steps and its final plot's.
        let sibling = &plan.jobs[at("swimmer-maze0/com-seed2")];
        let plot = final_plot_steps(&sibling.job.kind, sibling.config.as_ref().unwrap(), sibling.scale);
        let want = (sibling.steps + plot) as f64 / 100.0 + JOB_STARTUP_SECONDS;
        assert!(
            (seconds[at("swimmer-maze0/com-seed2")] - want).abs() < 1e-9,
            "{} vs {want}",
            seconds[at("swimmer-maze0/com-seed2")]
        );
        // The interrupted run itself: what it has left, at its own speed.
        let left = (first.steps + plot) as f64 / 100.0 + JOB_STARTUP_SECONDS;
        assert!((seconds[at("swimmer-maze0/com-seed1")] - left).abs() < 1e-9);
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn human_durations() {
        assert_eq!(human(12.4), "12s");
        assert_eq!(human(185.0), "3m 05s");
        assert_eq!(human(3720.0), "1h 02m");
        assert_eq!(human(90000.0), "1d 01h");
    }
}
