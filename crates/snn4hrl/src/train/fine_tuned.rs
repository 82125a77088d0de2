//! A hierarchy whose SNN skills are fine-tuned with their manager (`hier` with
//! `fine_tune = joint`; issue 26, item 2): its trainer over the plain task, and the rollouts of
//! a trained one drawn over the task. The manager's gradient is the score function's or, with
//! `manager_gradient = straight_through`, taken through the skills.
//!
//! The manager is the paper's (a categorical MLP over the task observation, a decision every
//! `switch_time` robot steps); the skills start as the SNN in `--skills` and train with it
//! ([`snn4hrl_algo::fine_tune`]). `batch_size` and `max_path_length` count robot steps, as in the
//! paper's tables; `discount` and `gae_lambda` are per decision, as for the frozen hierarchy.

use std::path::Path;

use anyhow::Result;
use snn4hrl_algo::TrainerConfig;
use snn4hrl_algo::fine_tune::{FineTunedHierarchy, FineTuner, ManagerGradient};
use snn4hrl_algo::hierarchy::SkillSet;
use snn4hrl_algo::sampler::{PathPolicy, path_rng};
use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::TaskEnv;
use snn4hrl_nn::CategoricalPolicy;

use crate::checkpoint::Shape;
use crate::config::{ExperimentConfig, Resolved, RunParams};
use crate::error::InputError;
use crate::plot::ColouredPath;
use crate::resources::BatchShape;
use crate::setup;
use crate::train::manager::{ManagerRollouts, RolloutLog, RolloutRow, recorded_config, recorded_skills, skills_for};
use crate::train::restore::load_state;

/// The trainer of a hierarchy whose skills are fine-tuned.
pub type FineTuneTrainer = FineTuner<TaskEnv>;

/// The fine-tuner over `threads` workers of the task, its manager fresh and its skills the SNN
/// in `skills_dir`; its checkpoint's shape and a line that says what it runs (for the run's
/// output).
pub(crate) fn build(
    resolved: &Resolved,
    config: &ExperimentConfig,
    skills_dir: &Path,
    threads: usize,
) -> Result<(FineTuneTrainer, Shape, String)> {
    let loaded = skills_for(config, skills_dir)?;
    if loaded.transition.is_some() {
        return Err(InputError::new(format!(
            "fine_tune = joint trains the skills alone, and {} is a transition run: give the skills it was trained over",
            skills_dir.display()
        ))
        .into());
    }
    let SkillSet::Snn { policy: snn, params: skill_params } = loaded.set else {
        return Err(InputError::new(format!(
            "fine_tune = joint trains an SNN's skills, and {} holds a Multi-policy set",
            skills_dir.display()
        ))
        .into());
    };
    let obs_dim = resolved.task.obs_dim();
    let k = snn.spec().latent_dim;
    let manager = CategoricalPolicy::new(obs_dim, &config.hidden_sizes, k);
    // The manager's first parameters from the stream a frozen hierarchy's manager starts from.
    let mut params = manager.init_params(&mut Rng::stream(&[config.seed, u64::MAX]));
    params.extend_from_slice(&skill_params);
    let shape = Shape::fine_tuned(obs_dim, &config.hidden_sizes, snn.spec());
    let t = config.switch_time;
    let hierarchy = FineTunedHierarchy::new(manager, snn, obs_dim, t)
        .map_err(|e| InputError::new(format!("skills in {}: {e}", skills_dir.display())))?;
    let trainer_config = TrainerConfig { mi_bonus_coef: 0.0, ..resolved.trainer.clone() };
    BatchShape {
        batch_steps: trainer_config.batch_size,
        max_path: trainer_config.max_path_length,
        threads,
        lanes: resolved.task.lanes(),
        obs_dim,
        hidden: &hierarchy.skills().spec().hidden,
        latents: k,
        params: hierarchy.param_count(),
        visit_steps: 0,
    }
    .check()?;
    let tuner = FineTuner::with_workers(hierarchy, params, trainer_config, setup::workers(resolved.task, threads)?)
        .with_manager_gradient(config.manager_gradient());
    let (discount, lambda) = tuner.per_step();
    let gradient = match tuner.manager_gradient() {
        ManagerGradient::Score => String::new(),
        ManagerGradient::StraightThrough { temperature } => {
            format!(" (its gradient straight through the skills, Gumbel-softmax τ = {temperature})")
        }
    };
    let summary = format!(
        "hier: {k} skills (snn) from {}, fine-tuned with the manager{gradient}, T = {t}, batch {} robot steps, path ≤ {} robot steps, γ = {discount:.6} and λ = {lambda:.6} per step",
        skills_dir.display(),
        tuner.config().batch_size,
        tuner.config().max_path_length,
    );
    Ok((tuner, shape, summary))
}

/// The fine-tuner of the run in `dir`, in its checkpoint's state, over the skills it recorded,
/// with its configuration changed by `adjust` and `threads` workers; reads `dir` and writes
/// nothing (what the plan times a job of this kind over).
pub fn trained(
    dir: &Path,
    threads: usize,
    adjust: impl FnOnce(&mut ExperimentConfig),
) -> Result<(RunParams, FineTuneTrainer)> {
    let (params, skills_dir, resolved) = recorded_config(dir, adjust)?;
    let (mut tuner, shape, _) = build(&resolved, &params.config, &skills_dir, threads)?;
    load_state(&mut tuner, &shape, &params.config.robot, dir)?;
    Ok((params, tuner))
}

/// Rolls out the fine-tuned hierarchy `rollouts` times with the robot's CoM recorded and draws
/// it, coloured by skill, into `out`; writes `rollouts.csv` next to it (as a frozen
/// hierarchy's: per rollout its decisions, skill changes, whether the task ended it, return and
/// objects caught).
pub(crate) fn draw(
    tuner: &FineTuneTrainer,
    resolved: &Resolved,
    params: &RunParams,
    out: &Path,
    rollouts: usize,
) -> Result<ManagerRollouts> {
    // The run's skills only for the check that it is a hierarchy run.
    recorded_skills(out.parent().unwrap_or(Path::new(".")), params)?;
    let mut env = setup::envs(resolved.task, 1)?.pop().expect("one env");
    let h = &tuner.hierarchy;
    let (k, t) = (h.skills().spec().latent_dim, h.switch_time());
    let actor = h.actor(&tuner.params);
    let mut scratch = Default::default();
    let (mut obs, mut next) = (vec![0.0; env.obs_dim()], vec![0.0; env.obs_dim()]);
    let mut action = vec![0.0; env.action_dim()];
    let mut log = RolloutLog::new(k);
    for r in 0..rollouts {
        let mut rng = path_rng(params.config.seed, u64::MAX - 2, r as u64);
        env.reset(&mut rng, &mut obs);
        let (mut decisions, mut changes, mut latent, mut ret, mut ended) = (0, 0, 0, 0.0, false);
        for step in 0..params.config.max_path_length {
            if step % t == 0 {
                let z = actor.decide(&obs, &mut rng, &mut scratch);
                if step > 0 && z != latent {
                    changes += 1;
                }
                if step == 0 || z != latent {
                    log.segments.push(ColouredPath { latent: z, points: vec![env.com()] });
                }
                (latent, decisions) = (z, decisions + 1);
                log.uses[z] += 1;
            }
            actor.act(&obs, latent, &mut rng, &mut scratch, &mut action);
            let s = env.step(&action, &mut next);
            std::mem::swap(&mut obs, &mut next);
            ret += s.reward;
            log.segments.last_mut().expect("a segment from the first decision").points.push(s.com);
            if s.done {
                ended = true;
                break;
            }
        }
        log.rollout_ended(RolloutRow { decisions, changes, ended, ret, caught: env.caught() });
    }
    let title = format!("{} — {} fine-tuned rollouts, CoM coloured by skill", params.preset, rollouts);
    let sim = env.sim_mut();
    let physics = format!("physics {}: {}", sim.physics().name(), sim.substep_counts().summary());
    log.finish(&title, out, resolved, &params.config, physics)
}
