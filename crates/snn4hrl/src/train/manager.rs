//! A manager over frozen skills (paper §4.4): its environments, its trainer, and the rollouts of
//! a trained one drawn over the task.
//!
//! The manager (a categorical MLP over the task observation, or with `manager_network = gru` a
//! GRU over the task observations of the last T robot steps) picks a skill every
//! `switch_time` robot steps; `batch_size` and `max_path_length` count robot steps (paper:
//! mazes 1M / 10k, Gather 100k / 5k) and are divided by T for the manager's batch. With
//! `switch_time_max` each decision's T is drawn instead, and the batch and the paths count robot
//! steps themselves ([`BatchCount::RobotSteps`]). With `termination = learned` the manager
//! decides at every robot step ([`SwitchTime::Learned`]): K + 1 choices ("go on" last), the
//! running skill's one-hot in its observation, a cost per switch ([`SwitchCost`]), the discount
//! and GAE λ per decision of T turned into per-step values (with `max_kl_per = decision` the
//! trust region too), and a fresh manager whose "go on" logit starts at `ln(K (T − 1))`, so that
//! with the other logits at 0 a skill runs T steps on average, as the paper's fixed T.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Result;
use snn4hrl_algo::hierarchy::{HierarchicalEnv, SkillSet, SwitchTime};
use snn4hrl_algo::sampler::{BatchCount, LatentChoice, PathPolicy, path_rng};
use snn4hrl_algo::trainable::TrainablePolicy;
use snn4hrl_algo::{SwitchCost, Trainer, TrainerConfig};
use snn4hrl_core::Env;
use snn4hrl_envs::{ObservationKind, TaskEnv};
use snn4hrl_nn::{CategoricalPolicy, DiffPolicy};

use crate::checkpoint::Shape;
use crate::config::{ExperimentConfig, Resolved, RunParams};
use crate::error::InputError;
use crate::plot::{self, ColouredPath};
use crate::resources::BatchShape;
use crate::run_dir::write_atomic;
use crate::train::restore::load_state;
use crate::{setup, skills};

/// A manager's trainer over frozen skills.
pub type HierTrainer = Trainer<HierarchicalEnv<TaskEnv>, CategoricalPolicy>;

pub(crate) fn check(config: &ExperimentConfig) -> Result<(), InputError> {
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
pub fn hier_workers(
    resolved: &Resolved,
    config: &ExperimentConfig,
    skills_dir: &Path,
    threads: usize,
) -> Result<(Vec<Vec<HierarchicalEnv<TaskEnv>>>, &'static str)> {
    let lanes = resolved.task.lanes();
    let (envs, kind) = hier_envs(resolved, config, skills_dir, threads * lanes)?;
    Ok((setup::into_workers(envs, threads, lanes), kind))
}

/// `threads` task environments seen through the skills in `skills_dir`; also the skill kind.
pub fn hier_envs(
    resolved: &Resolved,
    config: &ExperimentConfig,
    skills_dir: &Path,
    threads: usize,
) -> Result<(Vec<HierarchicalEnv<TaskEnv>>, &'static str)> {
    let loaded = skills_for(config, skills_dir)?;
    let set: Arc<SkillSet> = Arc::new(loaded.set);
    let robot_obs = resolved.robot.obs_dim(ObservationKind::Ego);
    let envs = setup::envs(resolved.task, threads)?
        .into_iter()
        .map(|e| {
            let h = HierarchicalEnv::new(e, robot_obs, set.clone(), config.switch())?
                .with_window(config.manager_window())?;
            match &loaded.transition {
                Some(t) => h.with_transition(t.clone()),
                None => Ok(h),
            }
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| InputError::new(format!("skills in {}: {e}", skills_dir.display())))?;
    Ok((envs, loaded.kind))
}

/// The skills in `skills_dir`, checked to be for the robot of `config`.
pub(crate) fn skills_for(config: &ExperimentConfig, skills_dir: &Path) -> Result<skills::LoadedSkills> {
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
    Ok(loaded)
}

/// Where the transition run in `skills_dir` practised its switches at another switch time than
/// `config`'s hierarchy makes them, the clause that says so (else nothing): the transition is
/// used all the same, but the states it meets after a switch are not those it learned from.
fn practised_elsewhere(skills_dir: &Path, config: &ExperimentConfig) -> Result<String> {
    let every = RunParams::load(skills_dir)?.config.transition_every;
    Ok(match config.switch() {
        SwitchTime::Fixed(t) if t == every => String::new(),
        SwitchTime::Fixed(t) => {
            format!(" (practised with a switch every {every} robot steps, not this hierarchy's {t})")
        }
        _ => format!(" (practised with a switch every {every} robot steps, not at this hierarchy's switch times)"),
    })
}

/// The manager's trainer: T-step chunks over `threads` task environments, with a line that says
/// what it runs over (for the run's output).
pub(crate) fn build(
    resolved: &Resolved,
    config: &ExperimentConfig,
    skills_dir: &Path,
    threads: usize,
) -> Result<(HierTrainer, Shape, String)> {
    let (workers, kind) = hier_workers(resolved, config, skills_dir, threads)?;
    let (choices, obs_dim, k) = (workers[0][0].action_dim(), workers[0][0].obs_dim(), workers[0][0].num_skills());
    let manager = match config.manager_network.as_str() {
        "gru" => CategoricalPolicy::recurrent(
            resolved.task.obs_dim(),
            config.manager_window(),
            config.hidden_sizes[0],
            choices,
        ),
        _ => CategoricalPolicy::new(obs_dim, &config.hidden_sizes, choices),
    };
    let t = config.switch_time;
    let path = config.manager_path_length();
    // Also the decisions a batch can hold: a fixed T's batch, or at most a batch of T_min-long
    // ones and the path that overfills it.
    let (trainer_config, switching, decisions) = match config.switch() {
        SwitchTime::Fixed(_) => {
            let batch = config.batch_size.div_ceil(t);
            let c = TrainerConfig { batch_size: batch, max_path_length: path, ..resolved.trainer.clone() };
            (c, format!("T = {t}"), batch)
        }
        // A path is at most ⌈L / T_min⌉ decisions; the env cuts it at L robot steps.
        SwitchTime::Uniform { min, max, path_length } => {
            let c = TrainerConfig {
                batch_size: config.batch_size,
                max_path_length: path,
                batch_count: BatchCount::RobotSteps { path_length },
                ..resolved.trainer.clone()
            };
            let decisions = config.batch_size.div_ceil(min) + c.max_path_length;
            (c, format!("T uniform in {min}..={max}"), decisions)
        }
        SwitchTime::Learned => {
            let per_step = |per_decision: f64| per_decision.powf(1.0 / t as f64);
            let mut trpo = resolved.trainer.trpo;
            if config.max_kl_per == "decision" {
                trpo.max_kl /= t as f64;
            }
            let c = TrainerConfig {
                max_path_length: path,
                discount: per_step(resolved.trainer.discount),
                gae_lambda: per_step(resolved.trainer.gae_lambda),
                switch_cost: Some(SwitchCost { per_switch: config.switch_cost, keep_action: k }),
                trpo,
                ..resolved.trainer.clone()
            };
            let what = format!(
                "learned termination (mean T = {t} at the start, {} per switch, γ = {:.6} and δ = {} per step)",
                config.switch_cost, c.discount, c.trpo.max_kl
            );
            (c, what, config.batch_size)
        }
    };
    let trainer_config = TrainerConfig { mi_bonus_coef: 0.0, ..trainer_config };
    BatchShape {
        batch_steps: decisions,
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
    let transition = match workers[0][0].transition() {
        Some(t) => format!(
            " with its transition policy{} for the first {} robot steps after a switch{}",
            if t.corrects_the_next_skill() { " (a correction to the next skill's mean action)" } else { "" },
            t.steps(),
            practised_elsewhere(skills_dir, config)?
        ),
        None => String::new(),
    };
    let summary = format!(
        "hier: {} skills ({}) from {}{transition}, {switching}{}, manager batch {}, path ≤ {} decisions",
        k,
        kind,
        skills_dir.display(),
        match config.manager_network.as_str() {
            "gru" => format!(", a GRU manager over the last {} robot steps", config.manager_window()),
            _ => String::new(),
        },
        match trainer_config.batch_count {
            BatchCount::Steps => format!("{} decisions", trainer_config.batch_size),
            BatchCount::RobotSteps { .. } => format!("{} robot steps", trainer_config.batch_size),
        },
        trainer_config.max_path_length
    );
    let shape = Shape::manager(obs_dim, choices, &config.hidden_sizes, &config.manager_network);
    let mut trainer = Trainer::with_workers(manager, trainer_config, workers);
    if config.switch() == SwitchTime::Learned {
        let go_on = (k as f64 * (t as f64 - 1.0)).ln();
        trainer.policy.set_output_bias(&mut trainer.params, k, go_on);
    }
    Ok((trainer, shape, summary))
}

/// A fresh trainer for the hier run in `dir` (its params.json, with the configuration changed by
/// `adjust`), over the skills it recorded, on `threads` workers; and [`build`]'s line.
pub(crate) fn recorded_run(
    dir: &Path,
    threads: usize,
    adjust: impl FnOnce(&mut ExperimentConfig),
) -> Result<(RunParams, HierTrainer, Shape, String)> {
    let (params, skills_dir, resolved) = recorded_config(dir, adjust)?;
    let (trainer, shape, summary) = build(&resolved, &params.config, &skills_dir, threads)?;
    Ok((params, trainer, shape, summary))
}

/// The hier run in `dir` as it was configured: its params.json with the configuration changed by
/// `adjust` and checked, the skill directory it recorded, and the configuration resolved (what a
/// frozen or a fine-tuned hierarchy is built again from).
pub(crate) fn recorded_config(
    dir: &Path,
    adjust: impl FnOnce(&mut ExperimentConfig),
) -> Result<(RunParams, PathBuf, Resolved)> {
    let mut params = RunParams::load(dir)?;
    adjust(&mut params.config);
    check(&params.config)?;
    let skills_dir = recorded_skills(dir, &params)?;
    let resolved = params.config.resolve()?;
    Ok((params, skills_dir, resolved))
}

/// The skill directory the hier run in `dir` (with `params`, its params.json) recorded.
pub(crate) fn recorded_skills(dir: &Path, params: &RunParams) -> Result<PathBuf, InputError> {
    let recorded = params
        .skills
        .as_deref()
        .ok_or_else(|| InputError::new(format!("{}: not a hier run (no skills recorded)", dir.display())))?;
    Ok(skills::resolve_recorded(dir, recorded))
}

/// The trainer of the hier run in `dir`, in its checkpoint's state, over the skills it recorded,
/// with its configuration changed by `adjust` (the physics, the batch) and `threads` workers;
/// reads `dir` and writes nothing (what `snn4hrl bench` continues to time the real workload).
pub fn trained(
    dir: &Path,
    threads: usize,
    adjust: impl FnOnce(&mut ExperimentConfig),
) -> Result<(RunParams, HierTrainer)> {
    let (params, mut trainer, shape, _) = recorded_run(dir, threads, adjust)?;
    load_state(&mut trainer, &shape, &params.config.robot, dir)?;
    Ok((params, trainer))
}

/// What the rollouts of a trained manager showed (its `Display` is the summary a front end
/// prints).
pub struct ManagerRollouts {
    /// Rollouts drawn.
    pub rollouts: usize,
    /// Rollouts the task ended (maze goal, Gather cleared, Ant fallen).
    pub ended: usize,
    /// What ending means here, e.g. "goal reached".
    pub ending: &'static str,
    /// Skill changes before the end, in each rollout the task ended.
    pub changes_when_ended: Vec<usize>,
    /// How often each skill was chosen, over all decisions.
    pub choices: Vec<usize>,
    /// Where the rollouts' substeps ran (the physics and its counts).
    pub physics: String,
    /// The table of rollouts (`rollouts.csv`).
    pub table: PathBuf,
}

impl fmt::Display for ManagerRollouts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "episodes ended by the task ({}): {}/{}", self.ending, self.ended, self.rollouts)?;
        if !self.changes_when_ended.is_empty() {
            let c = &self.changes_when_ended;
            let mean = c.iter().sum::<usize>() as f64 / c.len() as f64;
            writeln!(f, "skill changes before the end (those episodes): mean {mean:.2}, each {c:?}")?;
        }
        let total: usize = self.choices.iter().sum::<usize>().max(1);
        let share: Vec<String> = self
            .choices
            .iter()
            .enumerate()
            .map(|(i, u)| format!("{i}: {:.0}%", 100.0 * *u as f64 / total as f64))
            .collect();
        writeln!(f, "skill choices: {}", share.join(", "))?;
        writeln!(f, "{}", self.physics)?;
        writeln!(f, "rollout table: {}", self.table.display())
    }
}

/// Rolls out the trained manager `rollouts` times with the robot's CoM recorded and draws it,
/// coloured by skill; writes `rollouts.csv` next to the plot (per rollout: manager decisions,
/// skill changes, whether the task ended it — maze goal, Gather cleared, Ant fallen — return,
/// objects caught). Returns how often each skill was chosen and where the rollouts' substeps
/// ran (planar or MuJoCo).
pub(crate) fn draw(
    trainer: &mut HierTrainer,
    resolved: &Resolved,
    params: &RunParams,
    out: &Path,
    rollouts: usize,
) -> Result<ManagerRollouts> {
    let run_dir = out.parent().unwrap_or(Path::new("."));
    let skills_dir = recorded_skills(run_dir, params)?;
    let mut env = hier_envs(resolved, &params.config, &skills_dir, 1)?.0.pop().expect("one env");
    let (k, choices) = (env.num_skills(), trainer.policy.choices());
    let actor = trainer.policy.actor(&trainer.params, LatentChoice::Uniform);
    let mut scratch = Default::default();
    let (mut obs, mut next, mut action) = (vec![0.0; env.obs_dim()], vec![0.0; env.obs_dim()], vec![0.0; choices]);
    let mut log = RolloutLog::new(k);
    // (With a random T the env cuts the path at max_path_length robot steps first.)
    let max_decisions = params.config.manager_path_length();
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
                log.uses[*skill] += 1;
                if previous.is_some_and(|p| p != *skill) {
                    changes += 1;
                }
                previous = Some(*skill);
                // A skill that goes on (a learned termination's one-step decisions) extends
                // its segment.
                match log.segments.last_mut() {
                    Some(s) if s.latent == *skill && s.points.last() == Some(&last) => {
                        s.points.extend(trace.iter().map(|(c, _)| *c))
                    }
                    _ => {
                        let mut points = vec![last];
                        points.extend(trace.iter().map(|(c, _)| *c));
                        log.segments.push(ColouredPath { latent: *skill, points });
                    }
                }
                last = trace.last().expect("non-empty").0;
            }
            if s.done {
                ended = true;
                break;
            }
            if env.path_spent() {
                break;
            }
        }
        log.rollout_ended(RolloutRow { decisions, changes, ended, ret, caught: env.caught() });
    }
    let title = format!("{} — {} manager rollouts, CoM coloured by skill", params.preset, rollouts);
    // Where these rollouts' substeps ran: on a maze, wall contacts (MuJoCo) set the pace.
    let sim = env.inner_mut().sim_mut();
    let physics = format!("physics {}: {}", sim.physics().name(), sim.substep_counts().summary());
    log.finish(&title, out, resolved, &params.config, physics)
}

/// One rollout of a trained hierarchy, as `rollouts.csv` has it.
pub(crate) struct RolloutRow {
    /// Manager decisions.
    pub decisions: usize,
    /// Decisions that chose another skill than the one before.
    pub changes: usize,
    /// The task ended it (maze goal, Gather cleared, Ant fallen).
    pub ended: bool,
    /// Its task return.
    pub ret: f64,
    /// Gather's apples and bombs caught.
    pub caught: [usize; 2],
}

/// What the rollouts of a trained hierarchy gather for its plot, its `rollouts.csv` and its
/// summary.
pub(crate) struct RolloutLog {
    /// The CoM's path, one piece per run of a skill.
    pub segments: Vec<ColouredPath>,
    /// How often each skill was chosen.
    pub uses: Vec<usize>,
    table: String,
    rollouts: usize,
    ended: usize,
    changes_when_ended: Vec<usize>,
}

impl RolloutLog {
    /// An empty log over `k` skills.
    pub(crate) fn new(k: usize) -> Self {
        RolloutLog {
            segments: Vec::new(),
            uses: vec![0; k],
            table: String::from("Rollout,Decisions,SkillChanges,EndedByTask,Return,Apples,Bombs\n"),
            rollouts: 0,
            ended: 0,
            changes_when_ended: Vec::new(),
        }
    }

    /// Adds the next rollout's row.
    pub(crate) fn rollout_ended(&mut self, row: RolloutRow) {
        if row.ended {
            self.ended += 1;
            self.changes_when_ended.push(row.changes);
        }
        let RolloutRow { decisions, changes, ended, ret, caught: [apples, bombs] } = row;
        let r = self.rollouts;
        self.table.push_str(&format!("{r},{decisions},{changes},{},{ret},{apples},{bombs}\n", ended as u8));
        self.rollouts += 1;
    }

    /// Draws the plot `out` titled `title` over the task of `resolved`, writes `rollouts.csv`
    /// beside it, and returns the summary, with `physics` saying where the substeps ran.
    pub(crate) fn finish(
        self,
        title: &str,
        out: &Path,
        resolved: &Resolved,
        config: &ExperimentConfig,
        physics: String,
    ) -> Result<ManagerRollouts> {
        let k = self.uses.len();
        plot::visitation_png(out, title, &self.segments, k, &crate::visit::task_arena(&resolved.task), "skill")?;
        let csv = out.with_file_name("rollouts.csv");
        write_atomic(&csv, self.table.as_bytes())?;
        Ok(ManagerRollouts {
            rollouts: self.rollouts,
            ended: self.ended,
            ending: ending(config),
            changes_when_ended: self.changes_when_ended,
            choices: self.uses,
            physics,
            table: csv,
        })
    }
}

/// What it means that the task ended a hierarchy's rollout, for its summary.
pub(crate) fn ending(config: &ExperimentConfig) -> &'static str {
    match (config.task.as_str(), config.robot.as_str()) {
        _ if config.transition_steps > 0 => "fell",
        (t, _) if t.starts_with("maze") => "goal reached",
        (_, "ant") => "fell or cleared",
        _ => "cleared",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;
    use snn4hrl_nn::Network;

    #[test]
    fn a_fresh_learned_termination_runs_a_skill_the_papers_t_on_average_with_per_step_discounting() {
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pretrained/swimmer-snn-bilinear-a0.01-s10");
        let sets = ["batch_size=300", "max_path_length=100", "switch_time=20"].map(String::from);
        let config = presets::configured("swimmer-maze0-hier-learned-switch", &sets).unwrap();
        let resolved = config.resolve().unwrap();
        let (trainer, _, summary) = build(&resolved, &config, &shipped, 1).unwrap();
        let (k, t) = (6, 20.0);
        assert_eq!((trainer.policy.choices(), trainer.policy.input_dim()), (k + 1, resolved.task.obs_dim() + k));
        let c = trainer.config();
        assert_eq!((c.batch_size, c.max_path_length, c.batch_count), (300, 100, BatchCount::Steps));
        assert_eq!(c.switch_cost, Some(SwitchCost { per_switch: config.switch_cost, keep_action: k }));
        // γ and λ per decision of T robot steps, per robot step: γ^T is the paper's 0.99.
        assert!((c.discount.powf(t) - 0.99).abs() < 1e-14 && c.gae_lambda == 1.0, "{}", c.discount);
        // The output biases: 0 but "go on"'s, ln(K (T − 1)); with the logits at their biases,
        // "go on" has probability (T − 1) / T, and a skill runs T robot steps on average.
        let mut params = trainer.params.clone();
        let bias = trainer.policy.net().output_bias_mut(&mut params).to_vec();
        assert!(bias[..k].iter().all(|&b| b == 0.0), "{bias:?}");
        assert_eq!(bias[k], (k as f64 * (t - 1.0)).ln());
        let z: f64 = bias.iter().map(|b| b.exp()).sum();
        assert!((bias[k].exp() / z - (t - 1.0) / t).abs() < 1e-12);
        assert!(summary.contains("learned termination (mean T = 20 at the start"), "{summary}");
        // The presets' trust region: max_kl_per = decision, δ / T per robot step.
        assert_eq!(c.trpo.max_kl, 0.01 / t, "δ / T per robot step");
        assert!(summary.contains("δ = 0.0005 per step"), "{summary}");
        let mut per_step = config.clone();
        per_step.max_kl_per = "step".into();
        let (trainer, _, _) = build(&per_step.resolve().unwrap(), &per_step, &shipped, 1).unwrap();
        assert_eq!(trainer.config().trpo.max_kl, 0.01, "max_kl_per = step: δ per manager step");
        // The paper's fixed T has K choices and no cost.
        let fixed = presets::configured("swimmer-maze0-hier", &sets).unwrap();
        let (trainer, _, _) = build(&fixed.resolve().unwrap(), &fixed, &shipped, 1).unwrap();
        assert_eq!(
            (trainer.policy.choices(), trainer.config().switch_cost, trainer.config().discount),
            (k, None, 0.99)
        );
    }
}
