//! `snn4hrl hier`: train a manager over frozen skills on a downstream task (paper §4.4).
//!
//! The manager (a categorical MLP over the task observation) picks a skill every
//! `switch_time` robot steps; `batch_size` and `max_path_length` count robot steps (paper:
//! mazes 1M / 10k, Gather 100k / 5k) and are divided by T for the manager's batch. Outputs as
//! `pretrain`: params.json (with the skill directory), progress.csv (EnvSteps = robot steps,
//! SuccessRate for mazes, AverageApples/AverageBombs for Gather), checkpoint.json, and
//! visitation.png: the robot's CoM during a few manager rollouts, coloured by the chosen skill,
//! over the maze walls, with rollouts.csv (per rollout: decisions, skill changes, whether the
//! task ended it — for the Ant usually a fall — return, objects caught).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Result;
use snn4hrl_algo::hierarchy::{HierarchicalEnv, SkillSet};
use snn4hrl_algo::sampler::{LatentChoice, PathPolicy, path_rng};
use snn4hrl_algo::trainable::TrainablePolicy;
use snn4hrl_algo::{Trainer, TrainerConfig};
use snn4hrl_core::Env;
use snn4hrl_envs::{ObservationKind, TaskEnv};
use snn4hrl_nn::{CategoricalPolicy, DiffPolicy};

use crate::checkpoint::Shape;
use crate::commands::run_loop::{RunArgs, configure, create_run, drive, ended_label, load_state, restore, run_dir_of};
use crate::config::{ExperimentConfig, Resolved, RunParams};
use crate::error::InputError;
use crate::plot::{self, ColouredPath};
use crate::resources;
use crate::resources::BatchShape;
use crate::run_dir::{self, CsvLog, write_atomic};
use crate::{progress, setup, skills};

/// Arguments of `snn4hrl hier`.
#[derive(clap::Args)]
pub struct Args {
    /// Preset to start from (the `*-hier` presets).
    #[arg(long, required_unless_present = "resume")]
    pub preset: Option<String>,
    /// The skills: an SNN pre-training run, or a Multi-policy skill set directory.
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    pub skills: Option<PathBuf>,
    /// Continue the interrupted run in this directory.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["preset", "skills", "seed", "set", "out", "force"])]
    pub resume: Option<PathBuf>,
    /// Seed, overrides, threads, output directory.
    #[command(flatten)]
    pub run: RunArgs,
    /// Manager rollouts drawn in the final visitation plot.
    #[arg(long, default_value_t = 5)]
    pub visit_rollouts: usize,
}

/// A manager's trainer over frozen skills.
pub(crate) type HierTrainer = Trainer<HierarchicalEnv<TaskEnv>, CategoricalPolicy>;

fn check(config: &ExperimentConfig) -> Result<(), InputError> {
    if config.switch_time == 0 {
        return Err(InputError::new("hier needs switch_time ≥ 1 (use a `*-hier` preset or --set switch_time=T)"));
    }
    if config.task == "pretrain" {
        return Err(InputError::new("hier trains on a downstream task (maze0…maze3, gather), not `pretrain`"));
    }
    Ok(())
}

/// `threads` workers' task environments seen through the skills in `skills_dir`, as many per
/// worker as it runs paths at once ([`snn4hrl_envs::TaskConfig::lanes`]); also the skill kind.
pub(crate) fn hier_workers(
    resolved: &Resolved,
    config: &ExperimentConfig,
    skills_dir: &Path,
    threads: usize,
) -> Result<(Vec<Vec<HierarchicalEnv<TaskEnv>>>, &'static str)> {
    let lanes = resolved.task.lanes();
    let (envs, kind) = hier_envs(resolved, config, skills_dir, threads * lanes)?;
    let mut all = envs.into_iter();
    Ok(((0..threads).map(|_| all.by_ref().take(lanes).collect()).collect(), kind))
}

/// `threads` task environments seen through the skills in `skills_dir`; also the skill kind.
pub(crate) fn hier_envs(
    resolved: &Resolved,
    config: &ExperimentConfig,
    skills_dir: &Path,
    threads: usize,
) -> Result<(Vec<HierarchicalEnv<TaskEnv>>, &'static str)> {
    let loaded = skills::load(skills_dir)?;
    if loaded.robot != config.robot {
        return Err(InputError::new(format!(
            "the skills in {} were trained for robot `{}` but the task is for `{}`",
            skills_dir.display(),
            loaded.robot,
            config.robot
        ))
        .into());
    }
    let set: Arc<SkillSet> = Arc::new(loaded.set);
    let robot_obs = resolved.robot.obs_dim(ObservationKind::Ego);
    let envs = setup::envs(resolved.task, threads)?
        .into_iter()
        .map(|e| HierarchicalEnv::new(e, robot_obs, set.clone(), config.switch_time))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| InputError::new(format!("skills in {}: {e}", skills_dir.display())))?;
    Ok((envs, loaded.kind))
}

/// The manager's trainer: T-step chunks over `threads` task environments, with a line that says
/// what it runs over (for the run's output).
fn build(
    resolved: &Resolved,
    config: &ExperimentConfig,
    skills_dir: &Path,
    threads: usize,
) -> Result<(HierTrainer, Shape, String)> {
    let (workers, kind) = hier_workers(resolved, config, skills_dir, threads)?;
    let k = workers[0][0].action_dim();
    let obs_dim = resolved.task.obs_dim();
    let manager = CategoricalPolicy::new(obs_dim, &config.hidden_sizes, k);
    let t = config.switch_time;
    let trainer_config = TrainerConfig {
        batch_size: config.batch_size.div_ceil(t),
        max_path_length: config.max_path_length.div_ceil(t),
        mi_bonus_coef: 0.0,
        ..resolved.trainer.clone()
    };
    BatchShape {
        batch_steps: trainer_config.batch_size,
        max_path: trainer_config.max_path_length,
        threads,
        lanes: resolved.task.lanes(),
        obs_dim,
        hidden: &config.hidden_sizes,
        latents: 0,
        params: manager.param_count(),
        visit_steps: 0,
    }
    .check()?;
    let summary = format!(
        "hier: {} skills ({}) from {}, T = {t}, manager batch {} decisions, path ≤ {} decisions",
        k,
        kind,
        skills_dir.display(),
        trainer_config.batch_size,
        trainer_config.max_path_length
    );
    let shape = Shape::manager(obs_dim, k, &config.hidden_sizes);
    Ok((Trainer::with_workers(manager, trainer_config, workers), shape, summary))
}

/// A fresh trainer for the hier run in `dir` (its params.json, with the configuration changed by
/// `adjust`), over the skills it recorded, on `threads` workers; and [`build`]'s line.
fn recorded_run(
    dir: &Path,
    threads: usize,
    adjust: impl FnOnce(&mut ExperimentConfig),
) -> Result<(RunParams, HierTrainer, Shape, String)> {
    let mut params = RunParams::load(dir)?;
    adjust(&mut params.config);
    check(&params.config)?;
    let recorded = params
        .skills
        .clone()
        .ok_or_else(|| InputError::new(format!("{}: not a hier run (no skills recorded)", dir.display())))?;
    let resolved = params.config.resolve()?;
    let (trainer, shape, summary) =
        build(&resolved, &params.config, &skills::resolve_recorded(dir, &recorded), threads)?;
    Ok((params, trainer, shape, summary))
}

/// The trainer of the hier run in `dir`, in its checkpoint's state, over the skills it recorded,
/// with its configuration changed by `adjust` (the physics, the batch) and `threads` workers;
/// reads `dir` and writes nothing (what `snn4hrl bench` continues to time the real workload).
pub(crate) fn trained(
    dir: &Path,
    threads: usize,
    adjust: impl FnOnce(&mut ExperimentConfig),
) -> Result<(RunParams, HierTrainer)> {
    let (params, mut trainer, shape, _) = recorded_run(dir, threads, adjust)?;
    load_state(&mut trainer, &shape, &params.config.robot, dir)?;
    Ok((params, trainer))
}

/// Runs `snn4hrl hier`.
pub fn run(args: Args) -> Result<()> {
    let threads = resources::threads(args.run.threads)?;
    let (params, dir, mut trainer, shape, mut log, offset, _lock) = match &args.resume {
        Some(dir) => {
            let lock = run_dir::lock_existing(dir)?;
            let (params, mut trainer, shape, summary) = recorded_run(dir, threads, |_| {})?;
            eprintln!("{summary}");
            let header = progress::Columns::new(&params.config, 0).header();
            let (log, offset) = if dir.join("checkpoint.json").exists() {
                restore(&mut trainer, &shape, &params.config.robot, dir, &header)?
            } else {
                (CsvLog::create(&dir.join("progress.csv"), &header)?, 0.0)
            };
            (params, dir.clone(), trainer, shape, log, offset, lock)
        }
        None => {
            let (preset, config, resolved) =
                configure(args.preset.as_deref().expect("clap requires --preset"), &args.run)?;
            check(&config)?;
            let skills_dir = skills::absolute(args.skills.as_deref().expect("clap requires --skills"));
            let (trainer, shape, summary) = build(&resolved, &config, &skills_dir, threads)?;
            eprintln!("{summary}");
            let recorded = skills::recorded(&run_dir_of(&args.run, &preset, config.seed), &skills_dir);
            let params =
                RunParams { preset, snn4hrl_version: env!("CARGO_PKG_VERSION").into(), config, skills: Some(recorded) };
            let (dir, log, lock) = create_run(&args.run, &params, &progress::Columns::new(&params.config, 0).header())?;
            (params, dir, trainer, shape, log, 0.0, lock)
        }
    };
    eprintln!(
        "hier {} on {} (seed {}), {} iterations, {} thread(s) → {}",
        params.preset,
        params.config.task,
        params.config.seed,
        params.config.n_iterations,
        threads,
        dir.display()
    );
    let columns = progress::Columns::new(&params.config, 0);
    let label = ended_label(&params.config.task, &params.config.robot);
    drive(
        &mut trainer,
        &shape,
        &params.config.robot,
        &dir,
        &mut log,
        &columns,
        offset,
        params.config.n_iterations as u64,
        label,
        &format!("snn4hrl hier --resume {}", dir.display()),
    )?;
    let resolved = params.config.resolve()?;
    draw(&mut trainer, &resolved, &params, &dir.join("visitation.png"), args.visit_rollouts)?;
    println!("visitation plot: {}", dir.join("visitation.png").display());
    Ok(())
}

/// Rolls out the trained manager `rollouts` times with the robot's CoM recorded and draws it,
/// coloured by skill; writes `rollouts.csv` next to the plot (per rollout: manager decisions,
/// skill changes, whether the task ended it — maze goal, Gather cleared, Ant fallen — return,
/// objects caught) and prints a summary with how often each skill was chosen and where the
/// rollouts' substeps ran (planar or MuJoCo).
fn draw(trainer: &mut HierTrainer, resolved: &Resolved, params: &RunParams, out: &Path, rollouts: usize) -> Result<()> {
    let run_dir = out.parent().unwrap_or(Path::new("."));
    let skills_dir = skills::resolve_recorded(run_dir, params.skills.as_deref().unwrap_or(""));
    let mut env = hier_envs(resolved, &params.config, &skills_dir, 1)?.0.pop().expect("one env");
    let k = trainer.policy.choices();
    let actor = trainer.policy.actor(&trainer.params, LatentChoice::Uniform);
    let mut scratch = Default::default();
    let (mut obs, mut next, mut action) = (vec![0.0; env.obs_dim()], vec![0.0; env.obs_dim()], vec![0.0; k]);
    let mut segments: Vec<ColouredPath> = Vec::new();
    let mut uses = vec![0usize; k];
    let mut table = String::from("Rollout,Decisions,SkillChanges,EndedByTask,Return,Apples,Bombs\n");
    let (mut ended_total, mut changes_when_ended) = (0, Vec::new());
    let max_decisions = params.config.max_path_length.div_ceil(params.config.switch_time);
    env.record_trace();
    for r in 0..rollouts {
        let mut rng = path_rng(params.config.seed, u64::MAX - 2, r as u64);
        env.reset(&mut rng, &mut obs);
        let mut last = env.com();
        let (mut decisions, mut changes, mut previous, mut ret, mut ended) = (0, 0, None, 0.0, false);
        for _ in 0..max_decisions {
            actor.act(&obs, 0, &mut rng, &mut scratch, &mut action);
            let s = env.step(&action, &mut next);
            std::mem::swap(&mut obs, &mut next);
            decisions += 1;
            ret += s.reward;
            let trace = env.take_trace();
            if let Some((_, skill)) = trace.first() {
                uses[*skill] += 1;
                if previous.is_some_and(|p| p != *skill) {
                    changes += 1;
                }
                previous = Some(*skill);
                let mut points = vec![last];
                points.extend(trace.iter().map(|(c, _)| *c));
                last = *points.last().expect("non-empty");
                segments.push(ColouredPath { latent: *skill, points });
            }
            if s.done {
                ended = true;
                break;
            }
        }
        if ended {
            ended_total += 1;
            changes_when_ended.push(changes);
        }
        let [apples, bombs] = env.caught();
        table.push_str(&format!("{r},{decisions},{changes},{},{ret},{apples},{bombs}\n", ended as u8));
    }
    let title = format!("{} — {} manager rollouts, CoM coloured by skill", params.preset, rollouts);
    plot::visitation_png(out, &title, &segments, k, &crate::commands::visit::task_arena(&resolved.task), "skill")?;
    let csv = out.with_file_name("rollouts.csv");
    write_atomic(&csv, table.as_bytes())?;
    let what = match (params.config.task.as_str(), params.config.robot.as_str()) {
        (t, _) if t.starts_with("maze") => "goal reached",
        (_, "ant") => "fell or cleared",
        _ => "cleared",
    };
    println!("episodes ended by the task ({what}): {ended_total}/{rollouts}");
    if !changes_when_ended.is_empty() {
        let mean = changes_when_ended.iter().sum::<usize>() as f64 / changes_when_ended.len() as f64;
        println!("skill changes before the end (those episodes): mean {mean:.2}, each {changes_when_ended:?}");
    }
    let total: usize = uses.iter().sum::<usize>().max(1);
    let share: Vec<String> =
        uses.iter().enumerate().map(|(i, u)| format!("{i}: {:.0}%", 100.0 * *u as f64 / total as f64)).collect();
    println!("skill choices: {}", share.join(", "));
    // Where these rollouts' substeps ran: on a maze, wall contacts (MuJoCo) set the pace.
    let sim = env.inner_mut().sim_mut();
    println!("physics {}: {}", sim.physics().name(), sim.substep_counts().summary());
    println!("rollout table: {}", csv.display());
    Ok(())
}
