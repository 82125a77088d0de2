//! `snn4hrl bench`: environment steps per second on the Swimmer pre-training task for
//! (b) sampling one batch with the bilinear SNN policy (2×32, K 6) at its initial parameters;
//! (a) raw physics: the same model stepped with the very controls (b) sampled (scaled and
//!     clipped), `frame_skip` × `mj_step` per env step and nothing else — no policy, no
//!     observation, no forward pass — so (a) meets the same joint-limit constraints as (b);
//! (c) full TRPO iterations (sampling, MI bonus, advantages, baseline, update) of a fresh run
//!     whose first batch is (b)'s batch bit for bit (same seed, same parameters).
//! Each at 1 thread and at all threads, in one run, with (b)/(a), (c)/(a) and the thread scaling.
//!
//! Downstream case (d): hierarchical sampling on Maze 0 (T = 500) and Gather (T = 10) — an
//! untrained manager over an untrained bilinear SNN's 6 skills, paths of 2,500 robot steps —
//! against (a′) the same robot controls replayed on the bare physics from the same start states.

use std::time::Instant;

use anyhow::Result;
use std::sync::Arc;

use snn4hrl_algo::hierarchy::{HierarchicalEnv, SkillSet};
use snn4hrl_algo::sampler::{LatentChoice, PathPolicy, path_rng};
use snn4hrl_algo::trainable::TrainablePolicy;
use snn4hrl_core::{Batch, Env, Rng};
use snn4hrl_nn::{CategoricalPolicy, GaussianPolicy, LatentIntegration, PolicySpec};
use snn4hrl_envs::{TaskConfig, scale_action};

use crate::error::InputError;
use crate::{presets, setup};

/// Arguments of `snn4hrl bench`.
#[derive(clap::Args)]
pub struct Args {
    /// Preset whose task and policy are measured.
    #[arg(long, default_value = "swimmer-snn-bilinear-mi")]
    pub preset: String,
    /// Environment steps per measurement (the paper's batch by default).
    #[arg(long, default_value_t = 50_000)]
    pub steps: usize,
    /// TRPO iterations measured for (c) (with 1, (c) samples exactly (b)'s batch).
    #[arg(long, default_value_t = 1)]
    pub iterations: usize,
    /// Repeats of each measurement; the best (fastest) is reported, which filters out
    /// interference from other work on the machine.
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// The "all threads" count (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
}

struct Row {
    threads: usize,
    raw: f64,
    sampling: f64,
    trpo: f64,
}

/// Runs `snn4hrl bench`.
pub fn run(args: Args) -> Result<()> {
    if args.steps == 0 || args.iterations == 0 {
        return Err(InputError::new("--steps and --iterations must be ≥ 1").into());
    }
    let mut config = presets::find(&args.preset)?.config;
    config.batch_size = args.steps;
    let resolved = config.resolve()?;
    let all = setup::threads(args.threads)?;
    let mut counts = vec![1];
    if all > 1 {
        counts.push(all);
    }
    println!(
        "bench: preset {}, {} env steps per measurement ({} physics steps each), {} TRPO iteration(s), best of {}",
        args.preset,
        args.steps,
        resolved.robot.frame_skip(),
        args.iterations,
        args.repeats.max(1)
    );
    println!("(a) replays (b)'s sampled controls from the same start states: identical trajectories, checked");
    let mut rows = Vec::new();
    for &t in &counts {
        let (mut raw, mut sampled, mut trpo) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..args.repeats.max(1) {
            let (b, batch) = sampling(&resolved, t)?;
            let (a, replay_matches) = raw_physics(&resolved, t, &batch)?;
            if !replay_matches {
                anyhow::bail!("the raw-physics replay did not reproduce the sampled trajectories; (a) would not measure the same work");
            }
            let c = trpo_iterations(&resolved, t, args.iterations)?;
            raw = raw.max(a);
            sampled = sampled.max(b);
            trpo = trpo.max(c);
        }
        rows.push(Row { threads: t, raw, sampling: sampled, trpo });
    }
    println!("threads  (a) raw physics  (b) SNN sampling  (c) TRPO iterations  (b)/(a)  (c)/(a)   [env steps/s]");
    for r in &rows {
        println!(
            "{:>7}  {:>15.0}  {:>16.0}  {:>19.0}  {:>7.3}  {:>7.3}",
            r.threads,
            r.raw,
            r.sampling,
            r.trpo,
            r.sampling / r.raw,
            r.trpo / r.raw
        );
    }
    println!("downstream (robot steps/s)       threads  (a') raw physics  (d) hierarchy sampling  (d)/(a')");
    for preset in ["swimmer-maze0-hier", "swimmer-gather-hier"] {
        for &t in &counts {
            let (mut raw, mut sampled) = (0.0f64, 0.0f64);
            for _ in 0..args.repeats.max(1) {
                let (d, a, same) = downstream(preset, t, args.steps)?;
                if !same {
                    anyhow::bail!("the raw-physics replay of {preset} did not reproduce the sampled trajectories");
                }
                raw = raw.max(a);
                sampled = sampled.max(d);
            }
            println!("{preset:<32} {t:>7}  {raw:>16.0}  {sampled:>22.0}  {:>8.3}", sampled / raw);
        }
    }
    if rows.len() == 2 {
        let (one, many) = (&rows[0], &rows[1]);
        println!(
            "scaling {} threads / 1 thread: (a) {:.2}×  (b) {:.2}×  (c) {:.2}×",
            many.threads,
            many.raw / one.raw,
            many.sampling / one.sampling,
            many.trpo / one.trpo
        );
    }
    Ok(())
}

/// (a): replays `batch`'s actions from the same start states (same path streams), split by
/// path over `threads` workers. Returns steps/s and whether every replayed path ended at the
/// sampled final CoM (it must: same start, same controls, deterministic physics).
fn raw_physics(resolved: &crate::config::Resolved, threads: usize, batch: &Batch) -> Result<(f64, bool)> {
    let model = resolved.robot.model()?;
    let robot = resolved.robot;
    let mut sims: Vec<_> = (0..threads).map(|_| robot.sim(model.clone())).collect::<Result<_, _>>()?;
    let range = model.actuator_ctrlrange().to_vec();
    let (low, high): (Vec<f64>, Vec<f64>) = range.iter().map(|r| (r[0], r[1])).unzip();
    let ad = batch.action_dim;
    let (seed, k) = (resolved.trainer.seed, resolved.policy.latent_dim);
    let TaskConfig::Pretrain(task) = resolved.task else {
        return Err(InputError::new("bench measures the pre-training task; choose a pretrain preset").into());
    };
    let (pos_noise, vel_noise) = (task.reset_pos_noise, task.reset_vel_noise);
    let start = Instant::now();
    let finals: Vec<Vec<bool>> = std::thread::scope(|s| {
        let handles: Vec<_> = sims
            .iter_mut()
            .enumerate()
            .map(|(w, sim)| {
                let (low, high) = (&low, &high);
                s.spawn(move || {
                    let mut ctrl = vec![0.0; ad];
                    let mut finals = Vec::new();
                    for (p, path) in batch.paths.iter().enumerate().skip(w).step_by(threads) {
                        // The sampler's stream: the latent draw comes first, then the reset noise.
                        let mut rng = path_rng(seed, 0, p as u64);
                        if k > 0 {
                            rng.below(k);
                        }
                        sim.reset_with_noise(&mut rng, pos_noise, vel_noise);
                        for t in path.start..path.end {
                            scale_action(&batch.actions[t * ad..(t + 1) * ad], low, high, &mut ctrl);
                            sim.step_raw(&ctrl);
                        }
                        sim.refresh();
                        let c = sim.com();
                        finals.push(batch.com[path.end - 1] == [c[0], c[1]]);
                    }
                    finals
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("bench worker")).collect()
    });
    let secs = start.elapsed().as_secs_f64();
    Ok((batch.len() as f64 / secs, finals.iter().flatten().all(|same| *same)))
}

/// (b): the first batch of a fresh run, timed.
fn sampling(resolved: &crate::config::Resolved, threads: usize) -> Result<(f64, Batch)> {
    let mut trainer = setup::trainer(resolved, threads)?;
    let start = Instant::now();
    let batch = trainer.sample(0);
    Ok((batch.len() as f64 / start.elapsed().as_secs_f64(), batch))
}

/// (c): `iterations` full TRPO iterations.
fn trpo_iterations(resolved: &crate::config::Resolved, threads: usize, iterations: usize) -> Result<f64> {
    let mut trainer = setup::trainer(resolved, threads)?;
    let start = Instant::now();
    for _ in 0..iterations {
        trainer.iterate();
    }
    Ok(trainer.env_steps as f64 / start.elapsed().as_secs_f64())
}

/// A sampled downstream path: index, robot actions (row-major), final CoM.
type RecordedPath = (usize, Vec<f64>, [f64; 2]);

/// Robot steps per downstream benchmark path.
const DOWNSTREAM_PATH: usize = 2500;

/// (d) and (a′) for a `*-hier` preset: returns (hierarchy steps/s, raw steps/s, replay matched).
fn downstream(preset: &str, threads: usize, steps: usize) -> Result<(f64, f64, bool)> {
    let config = presets::find(preset)?.config;
    let resolved = config.resolve()?;
    let robot = resolved.robot;
    let ego = robot.obs_dim(snn4hrl_envs::ObservationKind::Ego);
    let snn = GaussianPolicy::new(PolicySpec {
        obs_dim: ego,
        action_dim: robot.nu(),
        hidden: vec![32, 32],
        latent_dim: 6,
        integration: LatentIntegration::Bilinear,
    });
    let snn_params = snn.init_params(&mut Rng::new(1));
    let skills = Arc::new(SkillSet::Snn { policy: snn, params: snn_params });
    let manager = CategoricalPolicy::new(resolved.task.obs_dim(), &[32, 32], 6);
    let manager_params = manager.init_params(&mut Rng::new(2));
    let t = config.switch_time;
    let n_paths = steps.div_ceil(DOWNSTREAM_PATH).max(threads);
    let mut hier: Vec<_> = setup::envs(resolved.task, threads)?
        .into_iter()
        .map(|e| HierarchicalEnv::new(e, ego, skills.clone(), t))
        .collect::<Result<_, _>>()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    // (d): path p runs on worker p mod threads, from stream (1, 0, p).
    let start = Instant::now();
    let recorded: Vec<Vec<RecordedPath>> = std::thread::scope(|s| {
        let handles: Vec<_> = hier
            .iter_mut()
            .enumerate()
            .map(|(w, env)| {
                let actor = manager.actor(&manager_params, LatentChoice::Uniform);
                s.spawn(move || {
                    env.record_actions();
                    let mut scratch = Default::default();
                    let (mut obs, mut next, mut choice) = (vec![0.0; env.obs_dim()], vec![0.0; env.obs_dim()], vec![0.0; 6]);
                    let mut out = Vec::new();
                    for p in (w..n_paths).step_by(threads) {
                        let mut rng = path_rng(1, 0, p as u64);
                        env.reset(&mut rng, &mut obs);
                        let mut robot_steps = 0;
                        while robot_steps < DOWNSTREAM_PATH {
                            actor.act(&obs, 0, &mut rng, &mut scratch, &mut choice);
                            let step = env.step(&choice, &mut next);
                            std::mem::swap(&mut obs, &mut next);
                            robot_steps += env.last_step_cost();
                            if step.done {
                                break;
                            }
                        }
                        out.push((p, env.take_actions(), env.com()));
                    }
                    out
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("bench worker")).collect()
    });
    let hier_secs = start.elapsed().as_secs_f64();
    let nu = robot.nu();
    let total: usize = recorded.iter().flatten().map(|(_, a, _)| a.len() / nu).sum();
    // (a′): the same controls on the bare physics, same start states (the hierarchy's reset
    // draws one word for its own stream before the task's reset).
    let mut plain = setup::envs(resolved.task, threads)?;
    let start = Instant::now();
    let matched: Vec<bool> = std::thread::scope(|s| {
        let handles: Vec<_> = plain
            .iter_mut()
            .zip(&recorded)
            .map(|(env, paths)| {
                s.spawn(move || {
                    let range = env.sim_mut().model().actuator_ctrlrange().to_vec();
                    let (low, high): (Vec<f64>, Vec<f64>) = range.iter().map(|r| (r[0], r[1])).unzip();
                    let mut ctrl = vec![0.0; nu];
                    let mut obs = vec![0.0; env.obs_dim()];
                    let mut all = true;
                    for (p, actions, com) in paths {
                        let mut rng = path_rng(1, 0, *p as u64);
                        rng.next_u64();
                        env.reset(&mut rng, &mut obs);
                        for a in actions.chunks_exact(nu) {
                            scale_action(a, &low, &high, &mut ctrl);
                            env.sim_mut().step_raw(&ctrl);
                        }
                        env.sim_mut().refresh();
                        let c = env.sim_mut().com();
                        all &= [c[0], c[1]] == *com;
                    }
                    all
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("bench worker")).collect()
    });
    let raw_secs = start.elapsed().as_secs_f64();
    Ok((total as f64 / hier_secs, total as f64 / raw_secs, matched.iter().all(|m| *m)))
}
