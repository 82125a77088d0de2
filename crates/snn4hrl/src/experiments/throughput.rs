//! How fast this machine runs each kind of job, measured now: what [`super::plan::estimate`]
//! turns into expected times.
//!
//! A job's sampling speed comes, in this order of preference, from
//! * a committed run of the same kind in the repository's experiment roots (`results/`),
//!   sampled with its trained policy ([`Throughput::committed`]): trained policies swim into
//!   walls, and a substep in wall contact costs many free ones;
//! * for a hierarchy, its skills, trained (or shipped skills of the same name standing in for
//!   skills still to train), under a random manager ([`Throughput::hierarchy`]);
//! * the task's physics under random actions ([`Throughput::physics`]).
//!
//! The update is modelled from the sizes of the policy network and the baseline
//! ([`update_seconds_per_policy_step`]).
//!
//! Every speed is timed on this process's CPU clock ([`CpuClock`]), not the wall clock: on a
//! machine whose cores are busy with other work (the runs of another root, say) the wall clock
//! also counts the time the measurement waited for a core, and the expected times came out a
//! quarter longer than on the idle machine. So they are the machine's, whatever runs beside.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use snn4hrl_algo::fine_tune::FineTuner;
use snn4hrl_algo::hierarchy::HierarchicalEnv;
use snn4hrl_algo::trainable::TrainablePolicy;
use snn4hrl_algo::{MiPosterior, Trainer};
use snn4hrl_core::{Env, Rng, Step};
use snn4hrl_envs::{ObservationKind, TaskEnv};
use snn4hrl_nn::LatentIntegration;

use crate::config::{ExperimentConfig, Resolved, RunParams};
use crate::setup;
use crate::train::manager::hier_envs;
use crate::train::{fine_tuned, flat, manager};

/// This process's CPU time since [`CpuClock::start`]: the clock every speed here is timed on.
struct CpuClock(f64);

impl CpuClock {
    fn now() -> anyhow::Result<f64> {
        let t = nix::time::clock_gettime(nix::time::ClockId::CLOCK_PROCESS_CPUTIME_ID)
            .map_err(|e| anyhow::anyhow!("cannot read this process's CPU clock: {e}"))?;
        Ok(t.tv_sec() as f64 + t.tv_nsec() as f64 * 1e-9)
    }

    fn start() -> anyhow::Result<Self> {
        Ok(CpuClock(Self::now()?))
    }

    /// CPU seconds since the start (at least a nanosecond, so that a rate stays finite).
    fn seconds(&self) -> anyhow::Result<f64> {
        Ok((Self::now()? - self.0).max(1e-9))
    }
}

/// Robot steps per second of one thread on each kind of job, measured now (cached per kind).
pub struct Throughput {
    cache: BTreeMap<String, f64>,
    /// Committed runs by the kind of job they stand for ([`committed_kind`]).
    committed: BTreeMap<String, PathBuf>,
    /// Shipped skill sets (`pretrained/NAME`) that stand in for skills still to train.
    shipped: Option<PathBuf>,
}

/// Fraction of raw physics speed sampling keeps (`snn4hrl bench`: (b)/(a) ≈ 0.86–0.97 for
/// pre-training, (d)/(a′) ≈ 0.84–1.0 for hierarchical sampling, on either physics).
pub const SAMPLING_EFFICIENCY: f64 = 0.9;
/// Seconds of TRPO update per policy step and per multiply-add of one forward pass of the policy
/// network on one row (the forward pass at θ₀, the gradient, ten Fisher-vector products of four
/// products each and the line search all scale with it), on one thread. Calibrated on the real
/// workload: pre-training iterations continued from the shipped bilinear SNN
/// (`swimmer-snn-bilinear-a0.01-s10`), whose `UpdateTime` had a median of 0.310 s per
/// 50,000-step batch (the mean of six runs' medians over ten iterations each), 0.007 s of it the
/// baseline fit, and 1,632 multiply-adds a row (17 input entries × 32, 32 × 32, 32 × 2):
/// 0.303 s / 50,000 / 1,632. (`snn4hrl bench` (e), the best of three updates of one batch, gave
/// 0.268–0.293 s in the same session.) That CPU had AVX-512. On the AVX2 machines of the
/// twenty-first session, (e) gave 0.338–0.344 s with the AVX2 kernels of `snn4hrl-nn` (1.05–1.10
/// s before them), so there the model promises the update of a kind with no committed runs in
/// about four fifths of its time.
pub const UPDATE_SECONDS_PER_MULTIPLY_ADD: f64 = 3.71e-9;
/// Seconds of the baseline fit per policy step and per entry of its Gram matrix
/// (`m(m + 1)/2` for its `m = 2·obs + 4` features), on one thread: `snn4hrl bench` part 4, the
/// Maze 0 CoM baseline's fit, 0.501 s for 316,228 steps and 5,050 entries. On the AVX2
/// machines of the twenty-second session the same fit took 0.355–0.397 s for 200,000 steps
/// (3.5–3.9e-10 an entry) before the normal equations were taken in blocks, and 0.228 s
/// (2.3e-10) after; not recalibrated, so the plan gives the fit about 40 % too long there.
pub const BASELINE_SECONDS_PER_GRAM_ENTRY: f64 = 3.14e-10;

/// Seconds of the MLP posterior's fit (`mi_posterior = mlp`) per L-BFGS step, per row it fits
/// and per multiply-add of one forward pass of the classifier on one row, on one thread.
/// Calibrated on the real workload: the ten Swimmer SNNs of `mi-posterior` in
/// `results/skill-span` (α_H = 0.01, the CoM, 2×32 over 6 latents: 1,280 multiply-adds a row;
/// 20 steps over 10,000 rows) had a median `UpdateTime` 1.28 s above that of the grid SNNs of
/// the same seeds (median over the ten pairs of each run's median): 1.28 s / (20 · 10,000 ·
/// 1,280). Their whole runs took 2.3 times the grid runs' (median of the pairs).
pub const POSTERIOR_FIT_SECONDS_PER_MULTIPLY_ADD: f64 = 5.0e-9;

/// Seconds per iteration of the MLP posterior's fit in `config`'s update, 0 with the grid
/// ([`POSTERIOR_FIT_SECONDS_PER_MULTIPLY_ADD`]).
fn posterior_fit_seconds(config: &ExperimentConfig, resolved: &Resolved) -> f64 {
    let MiPosterior::Mlp(fit) = &resolved.trainer.mi_posterior else {
        return 0.0;
    };
    let mut widths = vec![fit.input.width()];
    widths.extend(&fit.hidden);
    widths.push(config.num_skills);
    let multiply_adds: usize = widths.windows(2).map(|w| w[0] * w[1]).sum();
    let rows = config.batch_size.min(fit.max_fit_rows);
    (fit.fit_steps * rows * multiply_adds) as f64 * POSTERIOR_FIT_SECONDS_PER_MULTIPLY_ADD
}

/// Seconds of TRPO update (MI bonus, advantages, baseline, CG, line search) per policy step of
/// `config` on one thread, from the size of its policy network and of its baseline's features
/// ([`UPDATE_SECONDS_PER_MULTIPLY_ADD`], [`BASELINE_SECONDS_PER_GRAM_ENTRY`]). A hierarchy's
/// policy steps are its manager's decisions, one per switch; with its skills fine-tuned they
/// are its robot steps, each a row of the skills' network
/// ([`ExperimentConfig::update_rows_per_robot_step`]). With MuJoCo the update was a tenth
/// of an iteration; with the planar solver it is close to half, so it is counted apart. An MLP
/// posterior's fit, a fixed cost per iteration ([`posterior_fit_seconds`]), is spread over the
/// batch's steps.
pub fn update_seconds_per_policy_step(config: &ExperimentConfig) -> anyhow::Result<f64> {
    let resolved = config.resolve()?;
    let (multiply_adds, gram_entries) = update_sizes(config, &resolved);
    let fit = posterior_fit_seconds(config, &resolved) / config.batch_size.max(1) as f64;
    Ok(multiply_adds as f64 * UPDATE_SECONDS_PER_MULTIPLY_ADD
        + gram_entries as f64 * BASELINE_SECONDS_PER_GRAM_ENTRY
        + fit)
}

/// The multiply-adds of one forward pass of `config`'s policy network on one row (the first
/// layer over the entries of its sparse input), and the entries of its baseline's Gram matrix.
fn update_sizes(config: &ExperimentConfig, resolved: &Resolved) -> (usize, usize) {
    // (entries of an input row the first layer multiplies, outputs, observation of the baseline)
    let (entries, outputs, obs) = if config.fine_tune == "joint" {
        // The skills at every robot step: a bilinear SNN over the robot's own observation, as
        // wide as the manager (the shipped SNNs' 32 × 32); the manager's rows, one in T, and its
        // outputs add little beside. The baseline observes the task.
        let d = resolved.robot.obs_dim(ObservationKind::Ego);
        (2 * d + 1, resolved.policy.action_dim, resolved.task.obs_dim())
    } else if config.switch_time > 0 {
        // A manager: one output per skill of its set, which only the set knows; every skill
        // set of the paper has K = 6 (SPEC §3).
        let d = resolved.task.obs_dim();
        (d, if config.num_skills > 0 { config.num_skills } else { 6 }, d)
    } else {
        let spec = &resolved.policy;
        let d = spec.obs_dim;
        let entries = match spec.integration {
            LatentIntegration::None => d,
            LatentIntegration::Concat => d + 1,
            LatentIntegration::Bilinear => 2 * d + 1,
        };
        (entries, spec.action_dim, d)
    };
    let mut widths = vec![entries];
    widths.extend(&config.hidden_sizes);
    widths.push(outputs);
    let multiply_adds: usize = widths.windows(2).map(|w| w[0] * w[1]).sum();
    let features = 2 * obs + 4;
    (multiply_adds, features * (features + 1) / 2)
}

/// Speed-up per extra thread (`snn4hrl bench`: 1.90× on 2 threads).
pub const THREAD_EFFICIENCY: f64 = 0.95;

impl Throughput {
    /// An empty cache with nothing to stand in (the tests' plans, timed cheaply).
    #[cfg(test)]
    pub(crate) fn new() -> Self {
        Throughput { cache: BTreeMap::new(), committed: BTreeMap::new(), shipped: None }
    }

    /// An empty cache that times each kind of job over a committed run of that kind in the
    /// experiment roots under `results` (`results/NAME/runs/…`) where there is one, and a
    /// hierarchy whose skills are still to train over the shipped skills of the same name in
    /// `shipped`.
    pub fn with_stand_ins(results: &Path, shipped: Option<PathBuf>) -> anyhow::Result<Self> {
        Ok(Throughput { cache: BTreeMap::new(), committed: committed_runs(results)?, shipped })
    }

    /// The shipped skills that stand in for the skills of job `id` (`pretrain/NAME`), if any.
    pub fn shipped_stand_in(&self, id: &str) -> Option<PathBuf> {
        let name = id.strip_prefix("pretrain/")?;
        let dir = self.shipped.as_ref()?.join(name);
        (dir.join("checkpoint.json").is_file() || dir.join("skillset.json").is_file()).then_some(dir)
    }

    /// Robot steps per second of one thread sampling with the trained policy of the committed
    /// run of `kind` ([`committed_kind`]), if there is one: one path in each of a sampler
    /// worker's lanes, from the run's checkpoint (nothing is written).
    pub fn committed(&mut self, kind: &str) -> anyhow::Result<Option<f64>> {
        let Some(dir) = self.committed.get(kind).cloned() else {
            return Ok(None);
        };
        let key = format!("committed {kind}");
        if let Some(r) = self.cache.get(&key) {
            return Ok(Some(*r));
        }
        let params = RunParams::load(&dir)?;
        let lanes = params.config.resolve()?.task.lanes();
        let one_path_per_lane = |c: &mut ExperimentConfig| one_path_per_lane(c, lanes);
        let rate = if params.config.fine_tune == "joint" {
            let mut tuner = fine_tuned::trained(&dir, 1, one_path_per_lane)?.1;
            let iteration = tuner.iteration;
            fine_tuned_sampling_rate(&mut tuner, iteration)?
        } else if params.skills.is_some() {
            sampling_rate(&mut manager::trained(&dir, 1, one_path_per_lane)?.1)?
        } else {
            sampling_rate(&mut flat::trained(&dir, 1, one_path_per_lane)?.1)?
        };
        self.cache.insert(key, rate);
        Ok(Some(rate))
    }

    /// How many speeds of each source this cache holds: (committed runs, hierarchies over
    /// skills, bare physics).
    #[cfg(test)]
    pub fn measured(&self) -> (usize, usize, usize) {
        let count = |prefix: &str| self.cache.keys().filter(|k| k.starts_with(prefix)).count();
        let (committed, hierarchy) = (count("committed "), count("hierarchy "));
        (committed, hierarchy, self.cache.len() - committed - hierarchy)
    }

    /// The cache key of `config`'s task setting.
    fn key(config: &ExperimentConfig) -> String {
        format!(
            "{} {} {} {:?} {:?}",
            config.robot, config.physics, config.task, config.cell_size, config.activity_range
        )
    }

    /// Robot steps per second of one thread on `config`'s task.
    pub fn physics(&mut self, config: &ExperimentConfig) -> anyhow::Result<f64> {
        let key = Self::key(config);
        if let Some(r) = self.cache.get(&key) {
            return Ok(*r);
        }
        let task = config.resolve()?.task;
        // As many environments as a sampler's worker runs at once, stepped together.
        let lanes = task.lanes();
        let mut envs = setup::envs(task, lanes)?;
        let mut rng = Rng::new(7);
        let (od, ad) = (envs[0].obs_dim(), envs[0].action_dim());
        let (mut obs, mut actions) = (vec![0.0; lanes * od], vec![0.0; lanes * ad]);
        let mut steps = vec![Step { reward: 0.0, done: false, com: [0.0; 2] }; lanes];
        for (env, obs) in envs.iter_mut().zip(obs.chunks_exact_mut(od)) {
            env.reset(&mut rng, obs);
        }
        let start = CpuClock::start()?;
        let mut n = 0u64;
        while n < 500 || start.seconds()? < 0.15 {
            actions.iter_mut().for_each(|a| *a = rng.normal());
            let mut group: Vec<&mut TaskEnv> = envs.iter_mut().collect();
            TaskEnv::step_all(&mut group, &actions, &mut obs, &mut steps);
            for ((env, obs), step) in envs.iter_mut().zip(obs.chunks_exact_mut(od)).zip(&steps) {
                if step.done {
                    env.reset(&mut rng, obs);
                }
            }
            n += lanes as u64;
        }
        let rate = n as f64 / start.seconds()?;
        self.cache.insert(key, rate);
        Ok(rate)
    }

    /// Robot steps per second of one thread sampling `config`'s hierarchy over the trained
    /// skills in `skills`, skill networks included: one path's worth of robot steps from the
    /// start, a uniformly random skill every switch. Random actions barely move a robot, while
    /// trained skills swim into walls, and a substep with a wall contact costs several free ones
    /// (cached per task setting, whichever skills come first). With its skills fine-tuned, the
    /// sampler's own ([`Self::fine_tuned_hierarchy`]).
    pub fn hierarchy(&mut self, config: &ExperimentConfig, skills: &Path) -> anyhow::Result<f64> {
        if config.fine_tune == "joint" {
            return self.fine_tuned_hierarchy(config, skills);
        }
        let key = format!("hierarchy {}", Self::key(config));
        if let Some(r) = self.cache.get(&key) {
            return Ok(*r);
        }
        let resolved = config.resolve()?;
        // As many hierarchies as a sampler's worker runs at once, stepped together.
        let lanes = resolved.task.lanes();
        let mut envs = hier_envs(&resolved, config, skills, lanes)?.0;
        let mut rng = Rng::new(7);
        let (od, k) = (envs[0].obs_dim(), envs[0].action_dim());
        let (mut obs, mut choices) = (vec![0.0; lanes * od], vec![0.0; lanes * k]);
        let mut chunks = vec![Step { reward: 0.0, done: false, com: [0.0; 2] }; lanes];
        for (env, obs) in envs.iter_mut().zip(obs.chunks_exact_mut(od)) {
            env.reset(&mut rng, obs);
        }
        let start = CpuClock::start()?;
        let mut steps = 0;
        while steps < config.max_path_length.max(1) * lanes {
            choices.fill(0.0);
            for choice in choices.chunks_exact_mut(k) {
                choice[rng.below(k)] = 1.0;
            }
            let mut group: Vec<&mut HierarchicalEnv<TaskEnv>> = envs.iter_mut().collect();
            HierarchicalEnv::step_all(&mut group, &choices, &mut obs, &mut chunks);
            for ((env, obs), chunk) in envs.iter_mut().zip(obs.chunks_exact_mut(od)).zip(&chunks) {
                steps += env.last_step_cost();
                if chunk.done {
                    env.reset(&mut rng, obs);
                }
            }
        }
        let rate = steps as f64 / start.seconds()?;
        self.cache.insert(key, rate);
        Ok(rate)
    }

    /// Robot steps per second of one thread sampling `config`'s hierarchy with its skills
    /// fine-tuned, over the SNN in `skills` as they start: one batch of a fresh fine-tuner (its
    /// manager untrained), one path in each lane. Its sampler also keeps what the skills'
    /// update needs at every robot step: on Maze 2 the fine-tuned run over seed 10 took 17.4 s
    /// to sample an iteration against its frozen twin's 11.4 s (medians over their 100), so the
    /// frozen hierarchy's speed would promise the sampling in two thirds of its time (cached per
    /// task setting apart from the frozen hierarchy's). Its update, over every robot step, is
    /// the update model's ([`update_seconds_per_policy_step`]).
    fn fine_tuned_hierarchy(&mut self, config: &ExperimentConfig, skills: &Path) -> anyhow::Result<f64> {
        let key = format!("hierarchy fine-tuned {}", Self::key(config));
        if let Some(r) = self.cache.get(&key) {
            return Ok(*r);
        }
        let lanes = config.resolve()?.task.lanes();
        let mut config = config.clone();
        one_path_per_lane(&mut config, lanes);
        // Resolved again: the cut batch is part of what it resolves.
        let (mut tuner, _, _) = fine_tuned::build(&config.resolve()?, &config, skills, 1)?;
        let rate = fine_tuned_sampling_rate(&mut tuner, 0)?;
        self.cache.insert(key, rate);
        Ok(rate)
    }
}

/// Cuts `config`'s batch to one path in each of a sampler worker's `lanes`: a plan's measurement
/// of a job's speed samples that much.
fn one_path_per_lane(config: &mut ExperimentConfig, lanes: usize) {
    config.batch_size = config.batch_size.min(config.max_path_length.saturating_mul(lanes));
}

/// Robot steps per second of one batch that a fine-tuner samples at `iteration`.
fn fine_tuned_sampling_rate<E: Env>(tuner: &mut FineTuner<E>, iteration: u64) -> anyhow::Result<f64> {
    let start = CpuClock::start()?;
    let batch = tuner.sample(iteration);
    Ok(batch.low_level_steps as f64 / start.seconds()?)
}

/// Robot steps per second of one batch that `trainer` samples at its iteration.
fn sampling_rate<E: Env, P: TrainablePolicy>(trainer: &mut Trainer<E, P>) -> anyhow::Result<f64> {
    let start = CpuClock::start()?;
    let batch = trainer.sample(trainer.iteration);
    Ok(batch.low_level_steps as f64 / start.seconds()?)
}

/// The kind of job a committed run stands for: its task setting, its preset and, for a
/// hierarchy, how its skills end, its manager network, and whether they are an SNN or a
/// Multi-policy set (they swim differently).
pub fn committed_kind(config: &ExperimentConfig, preset: &str, skills: Option<SkillsKind>) -> String {
    let over = match skills {
        None => String::new(),
        Some(SkillsKind::Snn) => " over an SNN".into(),
        Some(SkillsKind::MultiPolicy) => " over a Multi-policy set".into(),
    };
    format!("{} {preset}{}{}{over}", Throughput::key(config), config.switching_label(), config.manager_label())
}

/// What a hierarchy's skills are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SkillsKind {
    /// A pre-trained SNN.
    Snn,
    /// A Multi-policy set.
    MultiPolicy,
}

/// The committed runs under `results` (`results/NAME/runs/…/ID` with a checkpoint), the first
/// in path order of each kind ([`committed_kind`]).
fn committed_runs(results: &Path) -> anyhow::Result<BTreeMap<String, PathBuf>> {
    let mut runs = BTreeMap::new();
    let Ok(roots) = std::fs::read_dir(results) else {
        return Ok(runs);
    };
    let mut dirs: Vec<PathBuf> =
        roots.filter_map(|e| Some(e.ok()?.path().join("runs"))).filter(|d| d.is_dir()).collect();
    dirs.sort();
    let mut found = Vec::new();
    for runs_dir in dirs {
        collect_runs(&runs_dir, 3, &mut found);
    }
    found.sort();
    for dir in found {
        let params = RunParams::load(&dir)?;
        let skills = match &params.skills {
            None => None,
            Some(s) if dir.join(s).join("skillset.json").is_file() => Some(SkillsKind::MultiPolicy),
            Some(_) => Some(SkillsKind::Snn),
        };
        runs.entry(committed_kind(&params.config, &params.preset, skills)).or_insert(dir);
    }
    Ok(runs)
}

/// Directories under `dir`, `depth` levels deep at most, that hold a run's `params.json` and
/// `checkpoint.json`.
fn collect_runs(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) {
    if dir.join("params.json").is_file() && dir.join("checkpoint.json").is_file() {
        out.push(dir.to_path_buf());
        return;
    }
    if depth == 0 {
        return;
    }
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if entry.path().is_dir() {
            collect_runs(&entry.path(), depth - 1, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;

    #[test]
    fn the_clock_of_the_speeds_does_not_count_waiting() {
        // A measurement that waits for a core (here: sleeps) is not slowed by the wait, as it
        // would be on the wall clock; work is counted.
        let clock = CpuClock::start().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(300));
        let waited = clock.seconds().unwrap();
        assert!(waited < 0.1, "{waited} CPU seconds for a 0.3 s sleep");
        let mut x = 0u64;
        for _ in 0..20_000_000 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(std::hint::black_box(1));
        }
        std::hint::black_box(x);
        assert!(clock.seconds().unwrap() > waited, "20 million multiplications took no CPU time");
    }

    #[test]
    fn each_kind_of_committed_run_stands_in_for_its_jobs() {
        let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results");
        let tp = Throughput::with_stand_ins(&results, None).unwrap();
        let kind = |preset: &str, skills| committed_kind(&presets::find(preset).unwrap().config, preset, skills);
        let run = |kind: &str| {
            let dir =
                tp.committed.get(kind).unwrap_or_else(|| panic!("no committed run of {kind}: {:?}", tp.committed));
            dir.strip_prefix(&results).unwrap().to_string_lossy().into_owned()
        };
        // Maze 0's three kinds: the CoM baseline, and hierarchies over an SNN and over a
        // Multi-policy set, in whichever root comes first; Gather's hierarchy is another task
        // setting; the Swimmer's pre-training runs of skill-span stand in for pre-training jobs;
        // nothing stands in for a kind no root ran.
        assert!(run(&kind("swimmer-maze0-com", None)).contains("/runs/swimmer-maze0/com-seed"));
        assert!(run(&kind("swimmer-maze0-hier", Some(SkillsKind::MultiPolicy))).contains("/runs/swimmer-maze0/multi"));
        assert!(run(&kind("swimmer-maze0-hier", Some(SkillsKind::Snn))).contains("/runs/swimmer-maze0/snn"));
        let gather = run(&kind("swimmer-gather-hier", Some(SkillsKind::Snn)));
        assert!(gather.contains("/runs/swimmer-gather/snn"), "{gather}: a Gather hierarchy over an SNN, in any root");
        assert!(run(&kind("swimmer-snn-bilinear-mi", None)).starts_with("skill-span/runs/pretrain/"));
        assert!(run(&kind("ant-snn-bilinear-mi", None)).starts_with("ant/runs/pretrain/"));
        // A kind no root has run has no stand-in.
        assert!(!tp.committed.contains_key(&kind("ant-trpo", None)));
        // A fine-tuned hierarchy is a kind of its own, timed over its own trained skills.
        let config = presets::configured("snake-gather-hier", &["fine_tune=joint".to_string()]).unwrap();
        let tuned = committed_kind(&config, "snake-gather-hier", Some(SkillsKind::Snn));
        assert!(run(&tuned).contains("/runs/snake-gather-r10-T10-fine-tuned/snn"), "{}", run(&tuned));
        let mut tp = tp;
        assert!(tp.committed(&tuned).unwrap().is_some_and(|rate| rate > 0.0));
        // A directory without roots has none.
        assert!(Throughput::with_stand_ins(Path::new("/nonexistent-results"), None).unwrap().committed.is_empty());
    }

    #[test]
    fn the_first_run_of_a_kind_in_path_order_stands_in_for_it() {
        let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results/maze0/runs/swimmer-maze0");
        let results = std::env::temp_dir().join(format!("snn4hrl-stand-ins-{}", std::process::id()));
        // Two roots holding runs of one kind: the later root's under an earlier name, and the
        // earlier root's under a later one; and a run without a checkpoint, which is none.
        for (root, id, with_checkpoint) in
            [("b-root", "com-seed1", true), ("a-root", "com-seed3", true), ("a-root", "com-seed2", false)]
        {
            let dir = results.join(root).join("runs/swimmer-maze0").join(id);
            std::fs::create_dir_all(&dir).unwrap();
            let files: &[&str] = if with_checkpoint { &["params.json", "checkpoint.json"] } else { &["params.json"] };
            for file in files {
                std::fs::copy(committed.join("com-seed1").join(file), dir.join(file)).unwrap();
            }
        }
        let tp = Throughput::with_stand_ins(&results, None).unwrap();
        let kind = committed_kind(&presets::find("swimmer-maze0-com").unwrap().config, "swimmer-maze0-com", None);
        let first = tp.committed.get(&kind).map(|d| d.strip_prefix(&results).unwrap().to_path_buf());
        std::fs::remove_dir_all(&results).unwrap();
        assert_eq!(first, Some(PathBuf::from("a-root/runs/swimmer-maze0/com-seed3")));
        assert_eq!(tp.committed.len(), 1);
    }

    #[test]
    fn shipped_skills_stand_in_for_skills_still_to_train() {
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained");
        let tp = Throughput::with_stand_ins(Path::new("/nonexistent-results"), Some(shipped.clone())).unwrap();
        let stand_in = |id: &str| tp.shipped_stand_in(id);
        assert_eq!(stand_in("pretrain/swimmer-snn-bilinear-a0-s10"), Some(shipped.join("swimmer-snn-bilinear-a0-s10")));
        assert_eq!(stand_in("pretrain/swimmer-multipolicy"), Some(shipped.join("swimmer-multipolicy")));
        assert_eq!(stand_in("pretrain/swimmer-snn-bilinear-a0.3-s10"), None);
        assert_eq!(stand_in("swimmer-maze0/com-seed1"), None);
        assert_eq!(Throughput::new().shipped_stand_in("pretrain/swimmer-multipolicy"), None);
    }

    #[test]
    fn a_fine_tuned_hierarchy_without_runs_of_its_kind_is_timed_over_its_own_sampler() {
        let skills = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained/swimmer-snn-bilinear-a0.01-s10");
        let short = ["max_path_length=1000".to_string(), "batch_size=1000".to_string()];
        let frozen = presets::configured("swimmer-maze2-hier", &short).unwrap();
        let tuned = presets::configured("swimmer-maze2-hier", &[&short[..], &["fine_tune=joint".to_string()]].concat())
            .unwrap();
        assert_eq!((frozen.fine_tune.as_str(), tuned.fine_tune.as_str()), ("none", "joint"));
        let mut tp = Throughput::new();
        let rates = [tp.hierarchy(&frozen, &skills).unwrap(), tp.hierarchy(&tuned, &skills).unwrap()];
        assert!(rates.iter().all(|r| r.is_finite() && *r > 0.0), "{rates:?}");
        // Two speeds of one task setting: the fine-tuned one is not the frozen one's from the
        // cache, and asking again measures nothing new.
        assert_eq!(tp.measured(), (0, 2, 0));
        assert_eq!(tp.hierarchy(&tuned, &skills).unwrap(), rates[1]);
        assert_eq!(tp.measured(), (0, 2, 0));
    }

    #[test]
    fn the_update_is_sized_by_the_policy_network_and_the_baseline() {
        let sizes = |preset: &str| {
            let config = presets::find(preset).unwrap().config;
            update_sizes(&config, &config.resolve().unwrap())
        };
        // Bilinear Swimmer SNN: 2·8 + 1 = 17 input entries → 32 → 32 → 2 actions; baseline
        // features 2·8 + 4 = 20, Gram 20·21/2 = 210.
        assert_eq!(sizes("swimmer-snn-bilinear-mi"), (17 * 32 + 32 * 32 + 32 * 2, 210));
        // Flat CoM baseline on Maze 0: the observation 8 + 20 + 20 = 48, dense; features 100.
        assert_eq!(sizes("swimmer-maze0-com"), (48 * 32 + 32 * 32 + 32 * 2, 5050));
        // The manager on Gather: the observation 8 + 10 + 10 = 28 → 32 → 32 → 6 skills.
        assert_eq!(sizes("swimmer-gather-hier"), (28 * 32 + 32 * 32 + 32 * 6, 60 * 61 / 2));
        // Fine-tuned, the skills' SNN at every robot step (as in pre-training), the baseline
        // over the task's 28.
        assert_eq!(sizes("swimmer-gather-hier-fine-tune"), (17 * 32 + 32 * 32 + 32 * 2, 60 * 61 / 2));
        let rows = |preset: &str| presets::find(preset).unwrap().config.update_rows_per_robot_step();
        assert_eq!((rows("swimmer-gather-hier"), rows("swimmer-gather-hier-fine-tune")), (0.1, 1.0));
    }

    #[test]
    fn the_mlp_posteriors_fit_is_a_cost_per_iteration_of_its_size() {
        let config = |preset: &str| presets::find(preset).unwrap().config;
        let fit = |c: &ExperimentConfig| posterior_fit_seconds(c, &c.resolve().unwrap());
        assert_eq!(fit(&config("swimmer-snn-bilinear-mi")), 0.0, "the grid fits nothing");
        // 20 L-BFGS steps over 10,000 of the batch's 50,000 rows, (2 → 32 → 32 → 6) and, with
        // the heading, (4 → 32 → 32 → 6).
        let com = config("swimmer-snn-bilinear-mi-mlp");
        let per_step = 20.0 * 10_000.0 * POSTERIOR_FIT_SECONDS_PER_MULTIPLY_ADD;
        assert!((fit(&com) - per_step * (2.0 * 32.0 + 32.0 * 32.0 + 32.0 * 6.0)).abs() < 1e-12);
        let heading = fit(&config("swimmer-snn-bilinear-mi-mlp-heading"));
        assert!((heading - per_step * (4.0 * 32.0 + 32.0 * 32.0 + 32.0 * 6.0)).abs() < 1e-12);
        // Spread over the batch: the update per policy step grows by it, and a smaller batch
        // fits all of its rows.
        let grid = update_seconds_per_policy_step(&config("swimmer-snn-bilinear-mi")).unwrap();
        let mlp = update_seconds_per_policy_step(&com).unwrap();
        assert!((mlp - grid - fit(&com) / 50_000.0).abs() < 1e-15, "{mlp} against {grid}");
        let small = ExperimentConfig { batch_size: 5_000, ..com.clone() };
        assert!((fit(&small) - fit(&com) / 2.0).abs() < 1e-12);
    }
}
