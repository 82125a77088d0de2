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
use snn4hrl_algo::hierarchy::SkillSet;
use snn4hrl_algo::sampler::{BatchCount, GaussianActor, LatentChoice, PathPolicy, path_rng};
use snn4hrl_algo::switch_practice::{SwitchPractice, TransitionAction};
use snn4hrl_algo::{Trainer, TrainerConfig};
use snn4hrl_core::{Env, Rng};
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

/// Practice environments and the skills they switch between.
struct Practices {
    envs: Vec<SwitchPractice<TaskEnv>>,
    set: Arc<SkillSet>,
    /// `snn` or `multi-policy`.
    kind: &'static str,
}

/// `n` practice environments over the skills in `skills_dir`.
fn practice_envs(resolved: &Resolved, config: &ExperimentConfig, skills_dir: &Path, n: usize) -> Result<Practices> {
    let loaded = skills_for(config, skills_dir)?;
    if loaded.transition.is_some() {
        return Err(InputError::new(format!(
            "{} is a transition run: give the skills it was trained over",
            skills_dir.display()
        ))
        .into());
    }
    let set = Arc::new(loaded.set);
    let envs = practice_over(resolved, config, &set, n)
        .map_err(|e| InputError::new(format!("skills in {}: {e}", skills_dir.display())))?;
    Ok(Practices { envs, set, kind: loaded.kind })
}

/// What the robot runs at the practice's transition steps with the transition of `config`.
pub(crate) fn transition_action(config: &ExperimentConfig) -> TransitionAction {
    if config.transition_corrects_the_next_skill() { TransitionAction::CorrectedSkill } else { TransitionAction::Given }
}

/// `n` practice environments of `config` (its switch time, transition steps and path) over
/// `set`.
pub(crate) fn practice_over(
    resolved: &Resolved,
    config: &ExperimentConfig,
    set: &Arc<SkillSet>,
    n: usize,
) -> Result<Vec<SwitchPractice<TaskEnv>>> {
    setup::envs(resolved.task, n)?
        .into_iter()
        .map(|e| {
            let mut practice = SwitchPractice::new(
                e,
                set.clone(),
                config.transition_every,
                config.transition_steps,
                config.max_path_length,
            )?;
            practice.set_transition_action(transition_action(config));
            Ok(practice)
        })
        .collect()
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
    let Practices { envs, set, kind } = practice_envs(resolved, config, skills_dir, threads * lanes)?;
    let k = set.num_skills();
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
    let corrects = transition_action(config) == TransitionAction::CorrectedSkill;
    let summary = format!(
        "transition{}: the first {} robot steps after each switch between {k} skills ({kind}) from {}, a switch every {} robot steps, batch {} robot steps, path ≤ {}",
        if corrects { " (a correction to the next skill's actions)" } else { "" },
        config.transition_steps,
        skills_dir.display(),
        config.transition_every,
        config.batch_size,
        config.max_path_length
    );
    let shape = Shape::from(policy.spec());
    let mut trainer = Trainer::with_workers(policy, trainer_config, workers);
    if corrects {
        start_as_the_skills(&trainer.policy, &set, &mut trainer.params);
    }
    Ok((trainer, shape, summary))
}

/// A correction's start: a zero output layer (the correction is 0 whatever the input) and the
/// skills' log-std, so that the robot first runs the next skill's actions as the skills alone
/// do. A resumed run's checkpoint replaces them.
pub(crate) fn start_as_the_skills(policy: &GaussianPolicy, skills: &SkillSet, params: &mut [f64]) {
    policy.mlp().output_layer_mut(params).fill(0.0);
    let m = policy.mlp().param_count();
    params[m..].copy_from_slice(&skills.log_std_params());
}

/// One practice rollout: its row of `rollouts.csv`, the robot steps it took, and the CoM's pieces,
/// one per stretch, coloured by the skill each serves (during a transition, the next one).
pub(crate) struct PracticeRollout {
    pub row: RolloutRow,
    pub robot_steps: usize,
    pub segments: Vec<ColouredPath>,
}

/// Rollout `r` of the practice `env` (recording its trace) for a run of `seed`, with paths of
/// `path_length` env steps at most: `drive` writes the action of each env step (the robot steps
/// after a switch) from the practice and its observation, with the rollout's stream. Rollout `r`
/// starts from the same reset whatever drives it.
pub(crate) fn roll_out(
    env: &mut SwitchPractice<TaskEnv>,
    seed: u64,
    r: usize,
    path_length: usize,
    mut drive: impl FnMut(&mut SwitchPractice<TaskEnv>, &[f64], &mut Rng, &mut [f64]),
) -> PracticeRollout {
    let (mut obs, mut next, mut action) =
        (vec![0.0; env.obs_dim()], vec![0.0; env.obs_dim()], vec![0.0; env.action_dim()]);
    let mut rng = path_rng(seed, u64::MAX - 2, r as u64);
    env.take_trace();
    env.reset(&mut rng, &mut obs);
    let mut last = env.com();
    let mut segments: Vec<ColouredPath> = Vec::new();
    let (mut steps, mut robot_steps, mut changes, mut ret, mut fell) = (0, 0, 0, 0.0, false);
    let mut previous = None;
    for _ in 0..path_length {
        drive(env, &obs, &mut rng, &mut action);
        let s = env.step(&action, &mut next);
        std::mem::swap(&mut obs, &mut next);
        steps += 1;
        robot_steps += env.last_step_cost();
        ret += s.reward;
        for (com, skill) in env.take_trace() {
            if previous != Some(skill) {
                changes += usize::from(previous.is_some());
                segments.push(ColouredPath { latent: skill, points: vec![last] });
                previous = Some(skill);
            }
            segments.last_mut().expect("a segment").points.push(com);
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
    let row = RolloutRow { decisions: steps, changes, ended: fell, ret, caught: [0, 0] };
    PracticeRollout { row, robot_steps, segments }
}

/// Adds `rollout` to `log`: its pieces, the skills they serve, its row.
pub(crate) fn log_rollout(log: &mut RolloutLog, rollout: PracticeRollout) {
    for piece in &rollout.segments {
        log.uses[piece.latent] += 1;
    }
    log.segments.extend(rollout.segments);
    log.rollout_ended(rollout.row);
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
    let Practices { mut envs, set, .. } = practice_envs(resolved, &params.config, &skills_dir, 1)?;
    let k = set.num_skills();
    let mut env = envs.pop().expect("one env");
    let actor = GaussianActor { policy: &trainer.policy, params: &trainer.params, latents: LatentChoice::Uniform };
    let mut scratch = Default::default();
    let mut log = RolloutLog::new(k);
    env.record_trace();
    for r in 0..rollouts {
        let rollout =
            roll_out(&mut env, params.config.seed, r, params.config.max_path_length, |_, obs, rng, action| {
                actor.act(obs, 0, rng, &mut scratch, action)
            });
        log_rollout(&mut log, rollout);
    }
    let title = format!("{} — {} practice rollouts, CoM coloured by the skill served", params.preset, rollouts);
    let physics = format!("physics {}", params.config.physics);
    log.finish(&title, out, resolved, &params.config, physics)
}
