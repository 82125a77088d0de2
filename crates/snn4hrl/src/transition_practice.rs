//! A transition run's practice rolled out both ways (`snn4hrl visit TRANSITION_RUN`, beyond the
//! paper): after each switch, the trained transition policy drives the first N robot steps, or
//! the next skill takes over at once, as the paper's hierarchy switches. The second is the
//! baseline the transition is for: does it keep the robot up longer and moving more?
//!
//! Rollout `r` starts from the same reset both ways (the same robot state and first skill),
//! from the stream of the run's own final rollouts: with the run's path, its first rollouts with
//! the transition are the run's `rollouts.csv`. The rollouts are shared out over threads and
//! gathered in order, so every number is the same whatever their count.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Result;
use snn4hrl_algo::sampler::GaussianScratch;
use snn4hrl_algo::switch_practice::{SwitchPractice, TransitionAction};
use snn4hrl_algo::transition::Transition;
use snn4hrl_core::Env;
use snn4hrl_envs::TaskEnv;

use crate::config::{ExperimentConfig, RunParams};
use crate::decide::{Decision, Relation, decide, p_text};
use crate::error::InputError;
use crate::run_dir::write_atomic;
use crate::skills;
use crate::stats::{self, wilson};
use crate::train::manager::RolloutLog;
use crate::train::transition::{PracticeRollout, log_rollout, practice_over, roll_out, transition_action};

/// Rollouts drawn in each plot (the first ones): more would hide one another.
pub const PLOTTED: usize = 20;

/// What drives the robot steps after each switch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Driver {
    /// The run's trained transition policy.
    Transition,
    /// The next skill at once (the paper's hierarchy, without a transition).
    NextSkill,
}

impl Driver {
    /// Its name in the practice's table (`STEM-practice.csv`).
    pub fn name(self) -> &'static str {
        match self {
            Driver::Transition => "transition",
            Driver::NextSkill => "next-skill",
        }
    }

    /// Its row label in the summary.
    fn label(self) -> &'static str {
        match self {
            Driver::Transition => "with its transition",
            Driver::NextSkill => "the next skill at once",
        }
    }
}

/// One practice rollout's measures.
#[derive(Clone, Debug, PartialEq)]
pub struct PracticeRow {
    /// The practice's steps (the first stretch and each transition step; the last of a switch
    /// also runs the next skill's other robot steps).
    pub env_steps: usize,
    /// Robot steps before the path ended.
    pub robot_steps: usize,
    /// Times the skill served changed.
    pub skill_changes: usize,
    /// Whether the robot fell (the episode ended before the path did).
    pub fell: bool,
    /// The pre-training task's return.
    pub ret: f64,
}

impl From<&PracticeRollout> for PracticeRow {
    fn from(r: &PracticeRollout) -> Self {
        PracticeRow {
            env_steps: r.row.decisions,
            robot_steps: r.robot_steps,
            skill_changes: r.row.changes,
            fell: r.row.ended,
            ret: r.row.ret,
        }
    }
}

/// The practice rolled out both ways.
pub struct PracticeComparison {
    /// The transition run.
    pub run: PathBuf,
    /// Robot steps per path.
    pub path_length: usize,
    /// The switch time T, in robot steps.
    pub every: usize,
    /// The transition's robot steps N after a switch.
    pub steps: usize,
    /// Rollout `r` with the transition, in order.
    pub transition: Vec<PracticeRow>,
    /// Rollout `r` with the next skill at once, in order.
    pub next_skill: Vec<PracticeRow>,
    /// `STEM-practice.csv`: both ways, one row per rollout.
    pub table: PathBuf,
    /// The plots with the transition and with the next skill at once.
    pub plots: [PathBuf; 2],
}

impl PracticeComparison {
    /// The rows of `driver`.
    pub fn rows(&self, driver: Driver) -> &[PracticeRow] {
        match driver {
            Driver::Transition => &self.transition,
            Driver::NextSkill => &self.next_skill,
        }
    }

    /// The transition against the next skill at once on the robot steps before the end (the
    /// claim: it keeps the robot up longer).
    pub fn robot_steps(&self) -> Decision {
        let of = |d| self.rows(d).iter().map(|r| r.robot_steps as f64).collect::<Vec<_>>();
        decide(Relation::Higher, &of(Driver::Transition), &of(Driver::NextSkill))
    }

    /// The same on the return (the claim: it earns more).
    pub fn returns(&self) -> Decision {
        let of = |d| self.rows(d).iter().map(|r| r.ret).collect::<Vec<_>>();
        decide(Relation::Higher, &of(Driver::Transition), &of(Driver::NextSkill))
    }

    /// The same on falling, as minus whether each rollout fell (the claim: it falls in fewer):
    /// the difference is the next skill's share of falls minus the transition's.
    pub fn falls(&self) -> Decision {
        let of = |d| self.rows(d).iter().map(|r| -f64::from(u8::from(r.fell))).collect::<Vec<_>>();
        decide(Relation::Higher, &of(Driver::Transition), &of(Driver::NextSkill))
    }
}

impl fmt::Display for PracticeComparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.transition.len();
        writeln!(
            f,
            "practice of {}: {n} rollouts each way, paths of {} robot steps, a switch every {}, its first {} driven",
            self.run.display(),
            self.path_length,
            self.every,
            self.steps
        )?;
        writeln!(
            f,
            "{:<24} {:>26} {:>12} {:>14} {:>10}",
            "", "fell (share, 95 % Wilson)", "robot steps", "skill changes", "return"
        )?;
        for driver in [Driver::Transition, Driver::NextSkill] {
            let rows = self.rows(driver);
            let fell = rows.iter().filter(|r| r.fell).count();
            let w = wilson(fell, rows.len());
            let mean_of = |g: fn(&PracticeRow) -> f64| stats::mean(&rows.iter().map(g).collect::<Vec<_>>());
            let share =
                format!("{fell}/{} {:.2} [{:.2}, {:.2}]", rows.len(), fell as f64 / rows.len() as f64, w.low, w.high);
            writeln!(
                f,
                "{:<24} {share:>26} {:>12.1} {:>14.2} {:>10.2}",
                driver.label(),
                mean_of(|r| r.robot_steps as f64),
                mean_of(|r| r.skill_changes as f64),
                mean_of(|r| r.ret)
            )?;
        }
        for (claim, d) in [
            ("keeps the robot up longer (robot steps)", self.robot_steps()),
            ("earns more (return)", self.returns()),
            ("falls in fewer rollouts (share, next skill − transition)", self.falls()),
        ] {
            writeln!(
                f,
                "the transition {claim}: {:+.3} [{:+.3}, {:+.3}], p {}, {}",
                d.difference,
                d.interval.low,
                d.interval.high,
                p_text(d.p),
                d.verdict.name()
            )?;
        }
        writeln!(f, "table: {}", self.table.display())?;
        writeln!(f, "plots: {}, {}", self.plots[0].display(), self.plots[1].display())
    }
}

/// Whether `dir` holds a transition run (`snn4hrl transition`).
pub fn is_transition_run(dir: &Path) -> Result<bool, InputError> {
    if !dir.join("params.json").exists() {
        return Ok(false);
    }
    Ok(RunParams::load(dir)?.config.transition_steps > 0)
}

/// Rolls out the practice of the transition run in `run_dir` `rollouts` times each way, in
/// paths of `path_length` robot steps, over `threads` threads; draws the first [`PLOTTED`] of
/// each way in `out_png` (with its transition) and `STEM-next-skill.png` beside it, and writes
/// every rollout to `STEM-practice.csv` there (`STEM`: the file stem of `out_png`).
pub fn compare(
    run_dir: &Path,
    rollouts: usize,
    path_length: usize,
    threads: usize,
    out_png: &Path,
) -> Result<PracticeComparison> {
    let params = RunParams::load(run_dir)?;
    let loaded = skills::load(run_dir)?;
    let transition = loaded
        .transition
        .clone()
        .ok_or_else(|| InputError::new(format!("{}: not a transition run (snn4hrl transition)", run_dir.display())))?;
    let mut config = params.config.clone();
    config.max_path_length = path_length;
    let resolved = config
        .resolve()
        .map_err(|e| InputError::new(format!("visit --steps {path_length} over {}: {e}", run_dir.display())))?;
    let set = Arc::new(loaded.set);
    let k = set.num_skills();
    let envs = practice_over(&resolved, &config, &set, threads.clamp(1, rollouts.max(1)))
        .map_err(|e| InputError::new(format!("{}: {e}", run_dir.display())))?;
    let (with, without) = both_ways(envs, &transition, &config, rollouts);

    let mut table = String::from("Driver,Rollout,EnvSteps,RobotSteps,SkillChanges,Fell,Return\n");
    let mut rows = [Vec::new(), Vec::new()];
    let stem = out_png.file_stem().and_then(|s| s.to_str()).unwrap_or("visitation");
    let plots = [out_png.to_path_buf(), out_png.with_file_name(format!("{stem}-next-skill.png"))];
    for (i, (driver, list)) in [(Driver::Transition, with), (Driver::NextSkill, without)].into_iter().enumerate() {
        let mut log = RolloutLog::new(k);
        for (r, rollout) in list.into_iter().enumerate() {
            let row = PracticeRow::from(&rollout);
            table.push_str(&format!(
                "{},{r},{},{},{},{},{}\n",
                driver.name(),
                row.env_steps,
                row.robot_steps,
                row.skill_changes,
                u8::from(row.fell),
                row.ret
            ));
            rows[i].push(row);
            if r < PLOTTED {
                log_rollout(&mut log, rollout);
            }
        }
        let drawn = rollouts.min(PLOTTED);
        let title = format!("{} — {drawn} of {rollouts} practice rollouts, {}", params.preset, driver.label());
        crate::plot::visitation_png(
            &plots[i],
            &title,
            &log.segments,
            k,
            &crate::visit::task_arena(&resolved.task),
            "skill",
        )?;
    }
    let csv = out_png.with_file_name(format!("{stem}-practice.csv"));
    write_atomic(&csv, table.as_bytes())?;
    let [transition_rows, next_skill_rows] = rows;
    Ok(PracticeComparison {
        run: run_dir.to_path_buf(),
        path_length,
        every: config.transition_every,
        steps: config.transition_steps,
        transition: transition_rows,
        next_skill: next_skill_rows,
        table: csv,
        plots,
    })
}

/// Rollouts `0..rollouts` with `transition` (its start that of `config`, whose paths they
/// follow), and the same with the next skill at once, over one thread per practice env; gathered
/// in rollout order.
fn both_ways(
    envs: Vec<SwitchPractice<TaskEnv>>,
    transition: &Transition,
    config: &ExperimentConfig,
    rollouts: usize,
) -> (Vec<PracticeRollout>, Vec<PracticeRollout>) {
    let (threads, seed, path_length) = (envs.len(), config.seed, config.max_path_length);
    let mut slots: Vec<Option<(PracticeRollout, PracticeRollout)>> = (0..rollouts).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = envs
            .into_iter()
            .enumerate()
            .map(|(t, mut env)| {
                scope.spawn(move || {
                    let with_action = transition_action(config);
                    env.set_transition_action(with_action);
                    env.record_trace();
                    let robot_obs = env.obs_dim() - transition.num_skills();
                    let (mut input, mut scratch) = (Vec::new(), GaussianScratch::default());
                    (t..rollouts)
                        .step_by(threads)
                        .map(|r| {
                            let with = roll_out(&mut env, seed, r, path_length, |env, obs, rng, action| {
                                let next = env.skills_around().1;
                                transition.act(next, &obs[..robot_obs], &mut input, rng, &mut scratch, action)
                            });
                            env.set_transition_action(TransitionAction::SkillAlone);
                            let alone = roll_out(&mut env, seed, r, path_length, |_, _, _, _| {});
                            env.set_transition_action(with_action);
                            (r, with, alone)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for handle in handles {
            for (r, with, alone) in handle.join().expect("a practice thread panicked") {
                slots[r] = Some((with, alone));
            }
        }
    });
    slots.into_iter().map(|s| s.expect("every rollout ran")).unzip()
}
