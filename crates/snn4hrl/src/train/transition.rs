//! A transition policy's trainer (`snn4hrl transition --skills DIR`, beyond the paper; its
//! Appendix D's "learning a transition policy"), and the rollouts of a trained one drawn.
//!
//! The policy is flat, over the robot's observation and a one-hot of the next skill. It trains
//! with TRPO on the pre-training task seen through the frozen skills, which switch every
//! `transition_every` robot steps to another one ([`SwitchPractice`]); it drives the first
//! `transition_steps` of each. Its batch and paths count robot steps (`batch_size`,
//! `max_path_length`). A hierarchy over the run's directory uses the policy after every switch.

use std::path::Path;
use std::sync::Arc;

use anyhow::Result;
use snn4hrl_algo::sampler::{BatchCount, LatentChoice, PathPolicy, path_rng};
use snn4hrl_algo::switch_practice::SwitchPractice;
use snn4hrl_algo::{Trainer, TrainerConfig};
use snn4hrl_core::Env;
use snn4hrl_envs::TaskEnv;
use snn4hrl_nn::GaussianPolicy;

use crate::checkpoint::Shape;
use crate::config::{ExperimentConfig, Resolved, RunParams};
use crate::error::InputError;
use crate::plot::ColouredPath;
use crate::resources::BatchShape;
use crate::train::manager::{ManagerRollouts, RolloutLog, RolloutRow, recorded_skills, skills_for};
use crate::{setup, skills};

/// A transition policy's trainer.
pub type TransitionTrainer = Trainer<SwitchPractice<TaskEnv>>;

pub(crate) fn check(config: &ExperimentConfig) -> Result<(), InputError> {
    if config.transition_steps == 0 {
        return Err(InputError::new(
            "`transition` trains a transition policy: use a `*-transition` preset or --set transition_steps=N transition_every=T",
        ));
    }
    Ok(())
}

/// `n` practice environments over the skills in `skills_dir`; also the skills' kind and number.
fn practice_envs(
    resolved: &Resolved,
    config: &ExperimentConfig,
    skills_dir: &Path,
    n: usize,
) -> Result<(Vec<SwitchPractice<TaskEnv>>, &'static str, usize)> {
    let loaded = skills_for(config, skills_dir)?;
    if loaded.transition.is_some() {
        return Err(InputError::new(format!(
            "{} is a transition run: give the skills it was trained over",
            skills_dir.display()
        ))
        .into());
    }
    let set = Arc::new(loaded.set);
    let k = set.num_skills();
    let envs = setup::envs(resolved.task, n)?
        .into_iter()
        .map(|e| {
            SwitchPractice::new(
                e,
                set.clone(),
                config.transition_every,
                config.transition_steps,
                config.max_path_length,
            )
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| InputError::new(format!("skills in {}: {e}", skills_dir.display())))?;
    Ok((envs, loaded.kind, k))
}

/// The transition policy's trainer over `threads` workers, with a line that says what it runs
/// over (for the run's output).
pub(crate) fn build(
    resolved: &Resolved,
    config: &ExperimentConfig,
    skills_dir: &Path,
    threads: usize,
) -> Result<(TransitionTrainer, Shape, String)> {
    let lanes = resolved.task.lanes();
    let (envs, kind, k) = practice_envs(resolved, config, skills_dir, threads * lanes)?;
    let workers = setup::into_workers(envs, threads, lanes);
    let policy = GaussianPolicy::new(skills::transition_spec(resolved, k));
    let trainer_config = TrainerConfig {
        batch_count: BatchCount::RobotSteps { path_length: config.max_path_length },
        ..resolved.trainer.clone()
    };
    BatchShape {
        batch_steps: config.batch_size,
        max_path: config.max_path_length,
        threads,
        lanes,
        obs_dim: policy.spec().obs_dim,
        hidden: &config.hidden_sizes,
        latents: 0,
        params: policy.param_count(),
        visit_steps: 0,
    }
    .check()?;
    let summary = format!(
        "transition: the first {} robot steps after each switch between {k} skills ({kind}) from {}, a switch every {} robot steps, batch {} robot steps, path ≤ {}",
        config.transition_steps,
        skills_dir.display(),
        config.transition_every,
        config.batch_size,
        config.max_path_length
    );
    let shape = Shape::from(policy.spec());
    Ok((Trainer::with_workers(policy, trainer_config, workers), shape, summary))
}

/// Rolls out the trained transition policy in the practice `rollouts` times and draws the CoM
/// coloured by the skill it serves (during a transition, the next one); writes `rollouts.csv`
/// beside the plot (per rollout: switches, skill changes, whether the robot fell, return).
pub(crate) fn draw(
    trainer: &mut TransitionTrainer,
    resolved: &Resolved,
    params: &RunParams,
    out: &Path,
    rollouts: usize,
) -> Result<ManagerRollouts> {
    let run_dir = out.parent().unwrap_or(Path::new("."));
    let skills_dir = recorded_skills(run_dir, params)?;
    let (mut envs, _, k) = practice_envs(resolved, &params.config, &skills_dir, 1)?;
    let mut env = envs.pop().expect("one env");
    let actor = snn4hrl_algo::sampler::GaussianActor {
        policy: &trainer.policy,
        params: &trainer.params,
        latents: LatentChoice::Uniform,
    };
    let mut scratch = Default::default();
    let (mut obs, mut next, mut action) =
        (vec![0.0; env.obs_dim()], vec![0.0; env.obs_dim()], vec![0.0; env.action_dim()]);
    let mut log = RolloutLog::new(k);
    env.record_trace();
    for r in 0..rollouts {
        let mut rng = path_rng(params.config.seed, u64::MAX - 2, r as u64);
        env.reset(&mut rng, &mut obs);
        let mut last = env.com();
        let (mut steps, mut changes, mut previous, mut ret, mut fell) = (0, 0, None, 0.0, false);
        for _ in 0..params.config.max_path_length {
            actor.act(&obs, 0, &mut rng, &mut scratch, &mut action);
            let s = env.step(&action, &mut next);
            std::mem::swap(&mut obs, &mut next);
            steps += 1;
            ret += s.reward;
            for (com, skill) in env.take_trace() {
                if previous != Some(skill) {
                    log.uses[skill] += 1;
                    changes += usize::from(previous.is_some());
                    log.segments.push(ColouredPath { latent: skill, points: vec![last] });
                    previous = Some(skill);
                }
                log.segments.last_mut().expect("a segment").points.push(com);
                last = com;
            }
            if s.done {
                fell = true;
                break;
            }
            if env.path_spent() {
                break;
            }
        }
        log.rollout_ended(RolloutRow { decisions: steps, changes, ended: fell, ret, caught: [0, 0] });
    }
    let title = format!("{} — {} practice rollouts, CoM coloured by the skill served", params.preset, rollouts);
    let physics = format!("physics {}", params.config.physics);
    log.finish(&title, out, resolved, &params.config, physics)
}
