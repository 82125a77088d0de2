//! `snn4hrl bench`: environment steps per second on the real workload, MuJoCo against the
//! planar solver on the same controls in the same run, with the time split into its parts.
//!
//! 1. Raw physics of the Swimmer and the Snake pre-training tasks: one batch sampled with the
//!    robot's bilinear SNN (2×32, K 6) at its initial parameters, its controls (scaled and
//!    clipped) replayed from the same start states, `frame_skip` substeps per env step and
//!    nothing else, on MuJoCo, on the planar solver, and on the planar solver with every
//!    joint-limit substep sent to MuJoCo (what solving limits natively is worth). Every replay
//!    must end where the sampled paths ended (bitwise on the physics that sampled them; the
//!    distance on the other is printed).
//! 2. Pre-training on each physics, by default the shipped SNN of `--run` continued from its
//!    checkpoint (a trained policy meets the constraints that real runs meet; `--untrained`: a
//!    fresh run of `--preset`): (a) raw physics, (b) sampling its next batch, (c) full TRPO
//!    iterations (sampling, MI bonus, advantages, baseline, update) whose first batch is (b)'s,
//!    with the time split into sampling (physics = (b)/(a) of it, the policy and the rest) and
//!    the update, stage by stage; (e) the update alone, repeated on one batch from the same
//!    state.
//! 3. Downstream: hierarchical sampling on Maze 0 (T = 500) and Gather (T = 10), an untrained
//!    manager over the skills of `--skills` (default: the SNN of `--run`; `--untrained`: an
//!    untrained bilinear SNN), paths of 2,500 robot steps, on each physics, against (a′) the
//!    same robot controls replayed on the bare physics.
//! 4. Real jobs: one committed run of each Figure 5 panel kind in `--results` (Maze 0, Maze 1,
//!    Mazes 2–3 and Gather hierarchies over the shipped skills, the Maze 0 CoM baseline)
//!    continued from its checkpoint for `--job-iterations` iterations at its own batch: robot
//!    steps/s, seconds per iteration of sampling and update, and the update's stages.
//!
//! Each at 1 thread and at all threads; each line of substeps says how often a joint limit or a
//! wall was met. Every part steps the planar simulations in vector lanes, as runs do
//! (`--lanes 1` measures them stepped one by one). Nothing is written anywhere.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use std::sync::Arc;

use snn4hrl_algo::hierarchy::{HierarchicalEnv, SkillSet, SwitchTime};
use snn4hrl_algo::sampler::{LatentChoice, PathPolicy, path_rng};
use snn4hrl_algo::trainable::TrainablePolicy;
use snn4hrl_algo::{IterationStats, Trainer, UpdateSplit};
use snn4hrl_core::{Batch, Env, Rng};
use snn4hrl_envs::{LaneCounts, Sim, SubstepCounts, TaskConfig, TaskEnv};
use snn4hrl_nn::{CategoricalPolicy, GaussianPolicy, LatentIntegration, PolicySpec};

use snn4hrl::config::{ExperimentConfig, Resolved};
use snn4hrl::error::InputError;
use snn4hrl::resources;
use snn4hrl::train::{flat, manager};
use snn4hrl::{presets, setup, skills};

/// The shipped SNN whose pre-training part 2 continues, and whose skills part 3 runs.
const SHIPPED_SNN: &str = "pretrained/swimmer-snn-bilinear-a0.01-s10";

/// Part 4's jobs: (panel, run directory under `--results`).
const JOBS: [(&str, &str); 5] = [
    ("Maze 0, SNN hierarchy", "maze0/runs/swimmer-maze0/snn10-seed1"),
    ("Maze 1, SNN hierarchy", "maze1/runs/swimmer-maze1/snn10-seed1"),
    ("Maze 2, SNN hierarchy", "maze2-3/runs/swimmer-maze2/snn10-seed1"),
    ("Gather, SNN hierarchy", "gather/runs/swimmer-gather/snn10-seed1"),
    ("Maze 0, CoM baseline", "maze0/runs/swimmer-maze0/com-seed1"),
];

/// Arguments of `snn4hrl bench`.
#[derive(clap::Args)]
pub struct Args {
    /// Preset whose task and policy part 2 measures with `--untrained`.
    #[arg(long, default_value = "swimmer-snn-bilinear-mi")]
    pub preset: String,
    /// The trained pre-training run that part 2 continues (and whose skills part 3 runs).
    #[arg(long, value_name = "DIR", default_value = SHIPPED_SNN)]
    pub run: PathBuf,
    /// Parts 2 and 3 over untrained policies (a fresh run of `--preset`, an untrained SNN's
    /// skills) instead of the trained ones.
    #[arg(long)]
    pub untrained: bool,
    /// Environment steps per measurement of parts 1–3 (the paper's batch by default).
    #[arg(long, default_value_t = 50_000)]
    pub steps: usize,
    /// TRPO iterations measured for (c) (with 1, (c) samples exactly (b)'s batch).
    #[arg(long, default_value_t = 1)]
    pub iterations: usize,
    /// Repeats of each measurement of parts 1–3; the best (fastest) is reported, which filters
    /// out interference from other work on the machine.
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// The "all threads" count (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Skills (an SNN run or a Multi-policy set) for part 3 (default: those of `--run`).
    #[arg(long, value_name = "DIR")]
    pub skills: Option<PathBuf>,
    /// The experiment roots whose committed runs part 4 continues.
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub results: PathBuf,
    /// Iterations of each part-4 job.
    #[arg(long, default_value_t = 1)]
    pub job_iterations: usize,
    /// Robot steps per batch of the part-4 jobs (default: each job's own).
    #[arg(long)]
    pub job_steps: Option<usize>,
    /// Planar simulations stepped together in vector lanes: 1 (each alone), 4 (the default) or
    /// 8 (with AVX-512). The results are the same.
    #[arg(long)]
    pub lanes: Option<usize>,
    /// The parts to run, e.g. `--parts 2,4` (default: all).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4")]
    pub parts: Vec<u8>,
}

/// The fastest of several measurements (rate first).
struct Best<T>(Option<(f64, T)>);

impl<T> Best<T> {
    fn new() -> Self {
        Best(None)
    }

    /// Keeps `m` if it is the fastest so far.
    fn offer(&mut self, m: (f64, T)) {
        if self.0.as_ref().is_none_or(|(rate, _)| m.0 > *rate) {
            self.0 = Some(m);
        }
    }

    fn get(self) -> (f64, T) {
        self.0.expect("at least one measurement")
    }
}

/// `config` on `physics`, resolved.
fn on(config: &ExperimentConfig, physics: &str) -> Result<Resolved> {
    let mut c = config.clone();
    c.physics = physics.into();
    Ok(c.resolve()?)
}

/// A directory the bench reads, or a clear error naming the option that chooses it.
fn existing<'a>(dir: &'a Path, option: &str) -> Result<&'a Path> {
    if dir.join("params.json").is_file() {
        Ok(dir)
    } else {
        Err(InputError::new(format!(
            "bench: {} is not a run directory (no params.json); run from the repository root or pass {option}",
            dir.display()
        ))
        .into())
    }
}

/// Runs `snn4hrl bench`.
pub fn run(args: Args) -> Result<()> {
    if args.steps == 0 || args.iterations == 0 || args.job_iterations == 0 || args.job_steps == Some(0) {
        return Err(InputError::new("--steps, --iterations, --job-iterations and --job-steps must be ≥ 1").into());
    }
    if let Some(p) = args.parts.iter().find(|p| !(1..=4).contains(*p)) {
        return Err(InputError::new(format!("--parts: no part {p} (the parts are 1, 2, 3, 4)")).into());
    }
    // Check every input before the first measurement, so a typo fails at once.
    if !args.untrained && args.parts.iter().any(|p| [2, 3].contains(p)) {
        existing(&args.run, "--run DIR (or --untrained)")?;
        if snn4hrl::config::RunParams::load(&args.run)?.config.switch_time > 0 {
            return Err(InputError::new(format!(
                "bench: --run {} is a manager run (hier); --run takes a pre-training run (part 4 continues the committed hierarchies of --results)",
                args.run.display()
            ))
            .into());
        }
    }
    if args.parts.contains(&4) {
        for (_, job) in JOBS {
            existing(&args.results.join(job), "--results DIR (or --parts 1,2,3)")?;
        }
    }
    let all = resources::threads(args.threads)?;
    let mut counts = vec![1];
    if all > 1 {
        counts.push(all);
    }
    if args.lanes == Some(0) {
        return Err(InputError::new("--lanes must be ≥ 1").into());
    }
    snn4hrl_envs::set_lane_width(args.lanes.unwrap_or(0));
    let repeats = args.repeats.max(1);
    println!(
        "bench: {} env steps per measurement, {} TRPO iteration(s), best of {repeats} (each repeat measures every column of a row back to back); planar simulations in lanes of {} (the CPU's registers hold {})",
        args.steps,
        args.iterations,
        snn4hrl_envs::lane_width(),
        snn4hrl_envs::cpu_lane_width()
    );
    if args.parts.contains(&1) {
        raw_physics(&args, &counts, repeats)?;
    }
    if args.parts.contains(&2) {
        pretraining(&args, &counts, repeats)?;
    }
    if args.parts.contains(&3) {
        hierarchy(&args, &counts, repeats)?;
    }
    if args.parts.contains(&4) {
        jobs(&args, &counts)?;
    }
    Ok(())
}

/// Part 1: raw physics of both robots on the controls of an untrained SNN's batch.
fn raw_physics(args: &Args, counts: &[usize], repeats: usize) -> Result<()> {
    println!("\n1. raw physics, pre-training task, the controls of one SNN batch   [env steps/s]");
    println!("robot     threads     MuJoCo     planar  planar, limits in MuJoCo  planar/MuJoCo  limits native/MuJoCo");
    let mut notes = Vec::new();
    for robot in ["swimmer", "snake"] {
        let mut config = presets::find(&format!("{robot}-snn-bilinear-mi"))?.config;
        config.batch_size = args.steps;
        let (mujoco, planar) = (on(&config, "mujoco")?, on(&config, "planar")?);
        let mut fresh = setup::trainer(&planar, 1)?;
        let (_, batch) = sampling(&mut fresh)?;
        let mut substeps = SubstepCounts::default();
        let mut worst = 0.0f64;
        for &t in counts {
            // Each repeat measures the three back to back, so a change of the machine's speed
            // hits all of them.
            let (mut m, mut p, mut h) = (Best::new(), Best::new(), Best::new());
            for _ in 0..repeats {
                m.offer(replay(&mujoco, 0, t, &batch, true, 0.0)?);
                p.offer(replay(&planar, 0, t, &batch, true, 0.0)?);
                h.offer(replay(&planar, 0, t, &batch, false, 0.0)?);
            }
            let ((m, (mujoco_ends, _)), (p, (planar_ends, c)), (h, _)) = (m.get(), p.get(), h.get());
            let ends = path_ends(&batch);
            let (dev, exact) = (max_gap(&mujoco_ends, &ends), max_gap(&planar_ends, &ends));
            if exact != 0.0 {
                anyhow::bail!("the planar replay did not reproduce the sampled {robot} trajectories");
            }
            worst = worst.max(dev);
            substeps = c;
            println!("{robot:<8} {t:>8} {m:>10.0} {p:>10.0} {h:>25.0} {:>14.2} {:>21.2}", p / m, p / h);
        }
        if worst > 1e-3 {
            anyhow::bail!("the MuJoCo replay of the {robot} batch parted from the planar one by {worst:e}");
        }
        // The yardstick: how far MuJoCo's own replay lands once each start velocity is nudged
        // by 1e-15 (what the dynamics make of a rounding-sized difference over these paths).
        let ((_, (own, _)), (_, (nudged, _))) =
            (replay(&mujoco, 0, 1, &batch, true, 0.0)?, replay(&mujoco, 0, 1, &batch, true, 1e-15)?);
        notes.push(format!(
            "{robot}: {} (untrained SNN); final CoMs of the MuJoCo replay within {worst:.1e} of the planar paths; of MuJoCo with each start velocity nudged by 1e-15, within {:.1e} of MuJoCo",
            substeps.summary(),
            max_gap(&nudged, &own),
        ));
    }
    for n in notes {
        println!("  {n}");
    }
    Ok(())
}

/// Part 2's trainer on `physics` with `threads` workers and its resolved configuration: the
/// trained run of `--run` in its checkpoint's state, or with `--untrained` a fresh run of
/// `--preset`; either with batches of `--steps`.
fn part2_trainer(args: &Args, physics: &str, threads: usize) -> Result<(Resolved, Trainer<TaskEnv>)> {
    let adjust = |c: &mut ExperimentConfig| {
        c.physics = physics.into();
        c.batch_size = args.steps;
    };
    if args.untrained {
        let mut config = presets::find(&args.preset)?.config;
        adjust(&mut config);
        let resolved = config.resolve()?;
        let trainer = setup::trainer(&resolved, threads)?;
        Ok((resolved, trainer))
    } else {
        let (params, trainer) = flat::trained(&args.run, threads, adjust)?;
        Ok((params.config.resolve()?, trainer))
    }
}

/// Part 2: pre-training, raw physics, sampling and TRPO iterations on each physics.
fn pretraining(args: &Args, counts: &[usize], repeats: usize) -> Result<()> {
    let (probed, probe) = part2_trainer(args, "mujoco", 1)?;
    let what = if args.untrained {
        format!("{}, a fresh run (untrained policy)", args.preset)
    } else {
        format!("{}, continued from its checkpoint at iteration {}", args.run.display(), probe.iteration)
    };
    drop(probe);
    println!("\n2. pre-training: {what}, on each physics   [env steps/s; seconds per iteration]");
    println!(
        "physics  threads  (a) raw physics  (b) sampling  (c) TRPO iterations  (b)/(a)  (c)/(a)  sample s  update s"
    );
    let physics: Vec<&str> =
        if probed.robot == snn4hrl_envs::Robot::Ant { vec!["mujoco"] } else { vec!["mujoco", "planar"] };
    // rows[physics][thread count] = (threads, a, b, c)
    let mut rows = vec![Vec::new(); physics.len()];
    let mut splits = Vec::new();
    for &t in counts {
        let mut best: Vec<_> = physics.iter().map(|_| (Best::new(), Best::new(), Best::new())).collect();
        for _ in 0..repeats {
            for (p, (a, b, c)) in physics.iter().zip(&mut best) {
                let (resolved, mut trainer) = part2_trainer(args, p, t)?;
                let iteration = trainer.iteration;
                let sampled = sampling(&mut trainer)?;
                let raw = replay(&resolved, iteration, t, &sampled.1, true, 0.0)?;
                if max_gap(&raw.1.0, &path_ends(&sampled.1)) != 0.0 {
                    anyhow::bail!(
                        "the raw-physics replay did not reproduce the sampled trajectories; (a) would not measure the same work"
                    );
                }
                b.offer((sampled.0, ()));
                a.offer((raw.0, ()));
                let (_, mut trainer) = part2_trainer(args, p, t)?;
                c.offer(trpo_iterations(&mut trainer, args.iterations));
            }
        }
        for (i, (a, b, c)) in best.into_iter().enumerate() {
            let ((a, _), (b, _), (c, (sample, update, split))) = (a.get(), b.get(), c.get());
            println!(
                "{:<8} {t:>7}  {a:>15.0}  {b:>12.0}  {c:>19.0}  {:>7.3}  {:>7.3}  {sample:>8.3}  {update:>8.3}",
                physics[i],
                b / a,
                c / a
            );
            rows[i].push((t, a, b, c));
            splits.push(format!(
                "{} at {t} thread(s): sampling {sample:.3} s = physics {:.3} s + policy and the rest {:.3} s; update {}",
                physics[i],
                sample * b / a,
                sample * (1.0 - b / a),
                split_line(&split)
            ));
        }
    }
    for s in splits {
        println!("  {s}");
    }
    // (e): the update alone, repeated on one batch from the same state, so nothing but the update
    // is timed (the same work whatever the physics: the batch of the last physics).
    let last = physics.last().expect("a physics");
    for &t in counts {
        let (_, mut trainer) = part2_trainer(args, last, t)?;
        let batch = trainer.sample(trainer.iteration);
        let state = (
            trainer.params.clone(),
            trainer.baseline.clone(),
            trainer.posterior_params.clone(),
            trainer.iteration,
            trainer.env_steps,
        );
        let restore = |tr: &mut Trainer<TaskEnv>| {
            (tr.params, tr.baseline, tr.posterior_params, tr.iteration, tr.env_steps) = state.clone();
        };
        let mut best: Option<UpdateSplit> = None;
        for _ in 0..repeats {
            let split = trainer.learn(&batch, 0.0).update_split;
            restore(&mut trainer);
            if best.is_none_or(|b| split.total() < b.total()) {
                best = Some(split);
            }
        }
        let best = best.expect("at least one repeat");
        println!(
            "  (e) the update alone on one {last} batch of {} steps, {t} thread(s), best of {repeats}: {}",
            batch.len(),
            split_line(&best)
        );
    }
    let mut scaling = Vec::new();
    for (name, r) in physics.iter().zip(&rows) {
        if let [one, many] = r.as_slice() {
            scaling.push(format!(
                "{name}: scaling {} threads / 1 thread: (a) {:.2}×  (b) {:.2}×  (c) {:.2}×",
                many.0,
                many.1 / one.1,
                many.2 / one.2,
                many.3 / one.3
            ));
        }
    }
    if let [m, p] = rows.as_slice() {
        for (rm, rp) in m.iter().zip(p) {
            println!(
                "  planar/MuJoCo at {} thread(s): (a) {:.2}×  (b) {:.2}×  (c) {:.2}×",
                rm.0,
                rp.1 / rm.1,
                rp.2 / rm.2,
                rp.3 / rm.3
            );
        }
    }
    for s in scaling {
        println!("  {s}");
    }
    Ok(())
}

/// An update's stages on one line, seconds per iteration.
fn split_line(s: &UpdateSplit) -> String {
    let stages: Vec<String> = s.stages().iter().map(|(name, v)| format!("{name} {v:.3}")).collect();
    format!(
        "{:.3} s = {} ({} Fisher-vector products, {} line-search evaluations)",
        s.total(),
        stages.join(" + "),
        s.fisher_products,
        s.line_search_evaluations
    )
}

/// Part 3: hierarchy sampling over the skills, against the same controls on the bare physics.
fn hierarchy(args: &Args, counts: &[usize], repeats: usize) -> Result<()> {
    let skills_dir = match (&args.skills, args.untrained) {
        (Some(dir), _) => Some(dir.clone()),
        (None, false) => Some(args.run.clone()),
        (None, true) => None,
    };
    let skills = match &skills_dir {
        Some(dir) => skills::load_frozen(dir, "bench")?.set,
        None => {
            // The downstream presets are the Swimmer's.
            let robot = snn4hrl_envs::Robot::Swimmer;
            let obs_dim = robot.obs_dim(snn4hrl_envs::ObservationKind::Ego);
            let spec = PolicySpec {
                obs_dim,
                action_dim: robot.nu(),
                hidden: vec![32, 32],
                latent_dim: 6,
                integration: LatentIntegration::Bilinear,
            };
            let snn = GaussianPolicy::new(spec);
            let params = snn.init_params(&mut Rng::new(1));
            SkillSet::Snn { policy: snn, params }
        }
    };
    let skills = Arc::new(skills);
    let which =
        skills_dir.map(|d| format!("the skills of {}", d.display())).unwrap_or_else(|| "an untrained SNN".into());
    println!("\n3. downstream, hierarchy sampling, an untrained manager over {which}   [robot steps/s]");
    println!("preset                 physics  threads  (a') raw physics  (d) hierarchy sampling  (d)/(a')");
    for preset in ["swimmer-maze0-hier", "swimmer-gather-hier"] {
        let config = presets::find(preset)?.config;
        let resolved = [on(&config, "mujoco")?, on(&config, "planar")?];
        let mut ratios = Vec::new();
        let (mut substeps, mut lane_counts) = (SubstepCounts::default(), LaneCounts::default());
        for &t in counts {
            let mut best = [Best::new(), Best::new()];
            for _ in 0..repeats {
                for (r, b) in resolved.iter().zip(&mut best) {
                    b.offer(downstream(r, &skills, config.switch_time, t, args.steps)?);
                }
            }
            let mut rates = [0.0; 2];
            for (i, b) in best.into_iter().enumerate() {
                let (d, (raw, same, c, lanes)) = b.get();
                if !same {
                    anyhow::bail!("the raw-physics replay of {preset} did not reproduce the sampled trajectories");
                }
                if i == 1 {
                    (substeps, lane_counts) = (c, lanes);
                }
                println!(
                    "{preset:<22} {:<8} {t:>7}  {raw:>16.0}  {d:>22.0}  {:>8.3}",
                    ["mujoco", "planar"][i],
                    d / raw
                );
                rates[i] = d;
            }
            ratios.push(format!("{:.2}× at {t} thread(s)", rates[1] / rates[0]));
        }
        println!(
            "  {preset}: planar/MuJoCo (d) {}; {}; on the planar path {}",
            ratios.join(", "),
            substeps.summary(),
            lane_counts.summary()
        );
    }
    Ok(())
}

/// Part 4: one committed run of each Figure 5 panel kind, continued from its checkpoint.
fn jobs(args: &Args, counts: &[usize]) -> Result<()> {
    println!(
        "\n4. real jobs: committed runs of {} continued from their checkpoints, {} iteration(s) each, their own physics   [robot steps/s; seconds per iteration]",
        args.results.display(),
        args.job_iterations
    );
    println!("job                     threads  batch (robot steps)  robot steps/s  sample s  update s");
    let mut splits = Vec::new();
    for (name, job) in JOBS {
        let dir = args.results.join(job);
        let hierarchical = snn4hrl::config::RunParams::load(&dir)?.skills.is_some();
        for &t in counts {
            let adjust = |c: &mut ExperimentConfig| {
                if let Some(n) = args.job_steps {
                    c.batch_size = n;
                }
            };
            let (batch, (rate, (sample, update, split))) = if hierarchical {
                let (params, mut trainer) = manager::trained(&dir, t, adjust)?;
                (params.config.batch_size, trpo_iterations(&mut trainer, args.job_iterations))
            } else {
                let (params, mut trainer) = flat::trained(&dir, t, adjust)?;
                (params.config.batch_size, trpo_iterations(&mut trainer, args.job_iterations))
            };
            println!("{name:<22} {t:>8}  {batch:>19}  {rate:>13.0}  {sample:>8.3}  {update:>8.3}");
            splits.push(format!("{name} at {t} thread(s): update {}", split_line(&split)));
        }
    }
    for s in splits {
        println!("  {s}");
    }
    Ok(())
}

/// What a replay gives: the final CoM of every path, and the substeps taken.
type Replayed = (Vec<[f64; 2]>, SubstepCounts);
/// One replay worker's share: (path index, final CoM) pairs, and its substeps.
type WorkerEnds = (Vec<(usize, [f64; 2])>, SubstepCounts);

/// Replays `batch`'s actions from the same start states (the path streams of `iteration`), split by path over
/// `threads` workers, on `resolved`'s task and physics; `native_limits = false` sends every
/// joint-limit substep of the planar path to MuJoCo; `nudge` is added to the first velocity of
/// every start state. Returns steps/s, the final CoM of every path (in path order) and the
/// substeps taken.
fn replay(
    resolved: &Resolved,
    iteration: u64,
    threads: usize,
    batch: &Batch,
    native_limits: bool,
    nudge: f64,
) -> Result<(f64, Replayed)> {
    let TaskConfig::Pretrain(task) = resolved.task else {
        return Err(InputError::new("bench measures the pre-training task; choose a pretrain preset").into());
    };
    let model = resolved.task.model()?;
    let robot = resolved.robot;
    let lanes = resolved.task.lanes();
    let mut workers: Vec<Vec<Sim>> = (0..threads)
        .map(|_| (0..lanes).map(|_| robot.sim(model.clone(), task.physics)).collect::<Result<_, _>>())
        .collect::<Result<_, _>>()?;
    for sim in workers.iter_mut().flatten() {
        sim.set_native_limits(native_limits);
    }
    let ad = batch.action_dim;
    let (seed, k) = (resolved.trainer.seed, resolved.policy.latent_dim);
    let (pos_noise, vel_noise) = (task.reset_pos_noise, task.reset_vel_noise);
    let start = Instant::now();
    let results: Vec<WorkerEnds> = std::thread::scope(|s| {
        let handles: Vec<_> = workers
            .iter_mut()
            .enumerate()
            .map(|(w, sims)| {
                s.spawn(move || {
                    let paths = batch.paths.iter().enumerate().skip(w).step_by(threads);
                    let paths = paths.map(|(p, path)| (p, &batch.actions[path.start * ad..path.end * ad]));
                    let reset = |sim: &mut Sim, p: usize| {
                        // The sampler's stream: the latent draw comes first, then the reset noise.
                        let mut rng = path_rng(seed, iteration, p as u64);
                        if k > 0 {
                            rng.below(k);
                        }
                        sim.reset_with_noise(&mut rng, pos_noise, vel_noise);
                        if nudge != 0.0 {
                            let (q, mut v) = (sim.qpos().to_vec(), sim.qvel().to_vec());
                            v[0] += nudge;
                            sim.set_state(&q, &v);
                        }
                    };
                    let finals = replay_in_lanes(sims, |sim| sim, paths, reset);
                    let mut counts = SubstepCounts::default();
                    sims.iter_mut().for_each(|sim| counts.add(&sim.take_substep_counts()));
                    (finals, counts)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("bench worker")).collect()
    });
    let secs = start.elapsed().as_secs_f64();
    let mut counts = SubstepCounts::default();
    let mut finals = vec![[0.0; 2]; batch.paths.len()];
    for (f, c) in &results {
        for &(p, com) in f {
            finals[p] = com;
        }
        counts.add(c);
    }
    Ok((batch.len() as f64 / secs, (finals, counts)))
}

/// Replays `paths` (index, actions row-major) on `sims` in lock step, one path per simulation,
/// the next path going to the first simulation free ([`Sim::step_raw_all`]: in vector lanes on
/// the planar path); `reset` draws a path's start state. Returns each path's final CoM.
fn replay_in_lanes<'a, S>(
    units: &mut [S],
    sim_of: fn(&mut S) -> &mut Sim,
    mut paths: impl Iterator<Item = (usize, &'a [f64])>,
    mut reset: impl FnMut(&mut S, usize),
) -> Vec<(usize, [f64; 2])> {
    let ad = sim_of(&mut units[0]).action_dim();
    let mut running: Vec<Option<(usize, &[f64])>> = vec![None; units.len()];
    let mut finals = Vec::new();
    let mut actions = vec![0.0; units.len() * ad];
    let com = |sim: &Sim| {
        let c = sim.com();
        [c[0], c[1]]
    };
    loop {
        for (unit, lane) in units.iter_mut().zip(&mut running) {
            while lane.is_none() {
                let Some((p, acts)) = paths.next() else { break };
                reset(unit, p);
                if acts.is_empty() {
                    finals.push((p, com(sim_of(unit))));
                } else {
                    *lane = Some((p, acts));
                }
            }
        }
        let mut live: Vec<&mut Sim> = Vec::with_capacity(units.len());
        for (unit, lane) in units.iter_mut().zip(&mut running) {
            if let Some((_, acts)) = lane {
                let n = live.len();
                actions[n * ad..(n + 1) * ad].copy_from_slice(&acts[..ad]);
                *acts = &acts[ad..];
                live.push(sim_of(unit));
            }
        }
        if live.is_empty() {
            return finals;
        }
        let n = live.len();
        Sim::step_raw_all(&mut live, &actions[..n * ad]);
        for (unit, lane) in units.iter_mut().zip(&mut running) {
            if let Some((p, acts)) = *lane
                && acts.is_empty()
            {
                let sim = sim_of(unit);
                sim.refresh();
                finals.push((p, com(sim)));
                *lane = None;
            }
        }
    }
}

/// The final CoM of every sampled path.
fn path_ends(batch: &Batch) -> Vec<[f64; 2]> {
    batch.paths.iter().map(|p| batch.com[p.end - 1]).collect()
}

/// The largest coordinate difference between two lists of points.
fn max_gap(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x[0] - y[0]).abs()).max((x[1] - y[1]).abs()))
}

/// (b): the trainer's next batch, timed.
fn sampling<E: Env, P: TrainablePolicy>(trainer: &mut Trainer<E, P>) -> Result<(f64, Batch)> {
    let start = Instant::now();
    let batch = trainer.sample(trainer.iteration);
    Ok((batch.len() as f64 / start.elapsed().as_secs_f64(), batch))
}

/// (c): `iterations` full TRPO iterations of `trainer`: robot steps/s, and seconds per iteration
/// of sampling, of the rest (MI bonus, advantages, baseline, TRPO step), and the rest's stages.
fn trpo_iterations<E: Env, P: TrainablePolicy>(
    trainer: &mut Trainer<E, P>,
    iterations: usize,
) -> (f64, (f64, f64, UpdateSplit)) {
    let (mut sample, mut update, mut split) = (0.0, 0.0, UpdateSplit::default());
    let steps_before = trainer.env_steps;
    let start = Instant::now();
    for _ in 0..iterations {
        let stats: IterationStats = trainer.iterate();
        sample += stats.sample_seconds;
        update += stats.update_seconds;
        split.add(&stats.update_split);
    }
    let n = iterations as f64;
    let per_iteration = split.per_iteration(iterations);
    ((trainer.env_steps - steps_before) as f64 / start.elapsed().as_secs_f64(), (sample / n, update / n, per_iteration))
}

/// A sampled downstream path: index, robot actions (row-major), final CoM.
type RecordedPath = (usize, Vec<f64>, [f64; 2]);

/// Robot steps per downstream benchmark path.
const DOWNSTREAM_PATH: usize = 2500;

/// (d) and (a′) for a resolved `*-hier` preset with switch time `t`: returns hierarchy steps/s,
/// and raw steps/s, whether the replay matched, and the hierarchy's substeps.
fn downstream(
    resolved: &Resolved,
    skills: &Arc<SkillSet>,
    t: usize,
    threads: usize,
    steps: usize,
) -> Result<(f64, (f64, bool, SubstepCounts, LaneCounts))> {
    let robot = resolved.robot;
    let ego = robot.obs_dim(snn4hrl_envs::ObservationKind::Ego);
    let k = skills.num_skills();
    let manager = CategoricalPolicy::new(resolved.task.obs_dim(), &[32, 32], k);
    let manager_params = manager.init_params(&mut Rng::new(2));
    let n_paths = steps.div_ceil(DOWNSTREAM_PATH).max(threads);
    let lanes = resolved.task.lanes();
    let mut hier: Vec<Vec<HierarchicalEnv<TaskEnv>>> = (0..threads)
        .map(|_| {
            setup::envs(resolved.task, lanes)?
                .into_iter()
                .map(|e| {
                    HierarchicalEnv::new(e, ego, skills.clone(), SwitchTime::Fixed(t))
                        .map_err(|e| anyhow::anyhow!("{e}"))
                })
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<_>>()?;
    // (d): path p runs on worker p mod threads, from stream (1, 0, p), in the worker's first
    // free lane.
    let start = Instant::now();
    let recorded: Vec<Vec<RecordedPath>> = std::thread::scope(|s| {
        let handles: Vec<_> = hier
            .iter_mut()
            .enumerate()
            .map(|(w, envs)| {
                let actor = manager.actor(&manager_params, LatentChoice::Uniform);
                s.spawn(move || {
                    let mut scratch = Default::default();
                    let od = envs[0].obs_dim();
                    let n = envs.len();
                    let (mut obs, mut next, mut choice) = (vec![0.0; n * od], vec![0.0; n * od], vec![0.0; n * k]);
                    let mut steps = vec![snn4hrl_core::Step { reward: 0.0, done: false, com: [0.0; 2] }; n];
                    // Per lane: the path, its stream and its robot steps so far.
                    let mut running: Vec<Option<(usize, Rng, usize)>> = vec![None; n];
                    let mut paths = (w..n_paths).step_by(threads);
                    let mut out = Vec::new();
                    loop {
                        for (l, env) in envs.iter_mut().enumerate() {
                            if running[l].is_none()
                                && let Some(p) = paths.next()
                            {
                                let mut rng = path_rng(1, 0, p as u64);
                                env.record_actions();
                                env.reset(&mut rng, &mut obs[l * od..(l + 1) * od]);
                                running[l] = Some((p, rng, 0));
                            }
                        }
                        let live: Vec<usize> = (0..n).filter(|&l| running[l].is_some()).collect();
                        if live.is_empty() {
                            return out;
                        }
                        for (j, &l) in live.iter().enumerate() {
                            let (_, rng, _) = running[l].as_mut().expect("a live lane");
                            actor.act(
                                &obs[l * od..(l + 1) * od],
                                0,
                                rng,
                                &mut scratch,
                                &mut choice[j * k..(j + 1) * k],
                            );
                        }
                        let m = live.len();
                        {
                            let mut group: Vec<&mut HierarchicalEnv<TaskEnv>> =
                                envs.iter_mut().zip(&running).filter(|(_, r)| r.is_some()).map(|(e, _)| e).collect();
                            HierarchicalEnv::step_all(
                                &mut group,
                                &choice[..m * k],
                                &mut next[..m * od],
                                &mut steps[..m],
                            );
                        }
                        for (j, &l) in live.iter().enumerate() {
                            obs[l * od..(l + 1) * od].copy_from_slice(&next[j * od..(j + 1) * od]);
                            let env = &mut envs[l];
                            let (p, _, robot_steps) = running[l].as_mut().expect("a live lane");
                            *robot_steps += env.last_step_cost();
                            if steps[j].done || *robot_steps >= DOWNSTREAM_PATH {
                                out.push((*p, env.take_actions(), env.com()));
                                running[l] = None;
                            }
                        }
                    }
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("bench worker")).collect()
    });
    let hier_secs = start.elapsed().as_secs_f64();
    let (mut substeps, mut in_lanes) = (SubstepCounts::default(), LaneCounts::default());
    for env in hier.iter_mut().flatten() {
        substeps.add(&env.inner_mut().sim_mut().take_substep_counts());
        in_lanes.add(&env.inner_mut().sim_mut().take_lane_counts());
    }
    let nu = robot.nu();
    let total: usize = recorded.iter().flatten().map(|(_, a, _)| a.len() / nu).sum();
    // (a′): the same controls on the bare physics, same start states (the hierarchy's reset
    // draws one word for its own stream before the task's reset).
    let mut plain: Vec<Vec<TaskEnv>> =
        (0..threads).map(|_| setup::envs(resolved.task, lanes)).collect::<Result<_>>()?;
    let start = Instant::now();
    let matched: Vec<bool> = std::thread::scope(|s| {
        let handles: Vec<_> = plain
            .iter_mut()
            .zip(&recorded)
            .map(|(envs, paths)| {
                s.spawn(move || {
                    let mut obs = vec![0.0; envs[0].obs_dim()];
                    let reset = |env: &mut TaskEnv, p: usize| {
                        let mut rng = path_rng(1, 0, p as u64);
                        rng.next_u64();
                        env.reset(&mut rng, &mut obs);
                    };
                    let replayed = paths.iter().map(|(p, actions, _)| (*p, actions.as_slice()));
                    let finals = replay_in_lanes(envs, TaskEnv::sim_mut, replayed, reset);
                    let want: std::collections::HashMap<usize, [f64; 2]> =
                        paths.iter().map(|(p, _, com)| (*p, *com)).collect();
                    finals.iter().all(|(p, com)| want[p] == *com)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("bench worker")).collect()
    });
    let raw_secs = start.elapsed().as_secs_f64();
    Ok((total as f64 / hier_secs, (total as f64 / raw_secs, matched.iter().all(|m| *m), substeps, in_lanes)))
}
