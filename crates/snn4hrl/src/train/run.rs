//! One training run: its directory and the trainer in it.
//!
//! A run directory holds `params.json` (the configuration, written once), `progress.csv` (one
//! row per iteration), `checkpoint.json` (after every iteration, atomically), `tb/` (TensorBoard's
//! copy of the rows, one event file per session) and, at the end, `visitation.png`.
//! [`Run::create`] makes one; [`Run::resume`] continues one from its checkpoint, cutting
//! `progress.csv` back to it. The random streams derive from (seed, iteration, path), so a
//! resumed run reaches bitwise the policy and the rows of one that never stopped. A run holds
//! its directory's lock while it lives.
//!
//! A front end steps a run with [`Run::iterate`] or runs it to its end with [`Run::run`] and an
//! [`Observer`], which sees every row and may stop the run; [`Run::finish`] draws the final
//! plot. Nothing here prints: what a front end shows comes back as values.

use std::any::Any;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result};
use snn4hrl_algo::fine_tune::FineTuner;
use snn4hrl_algo::trainable::TrainablePolicy;
use snn4hrl_algo::{IterationStats, Trainer};
use snn4hrl_core::Env;
use snn4hrl_envs::TaskEnv;

use crate::checkpoint::{Checkpoint, Shape};
use crate::config::{ExperimentConfig, RunParams};
use crate::error::InputError;
use crate::lock::DirLock;
use crate::progress::Columns;
use crate::run_dir::{self, CsvLog, write_atomic};
use crate::tensorboard::EventWriter;
use crate::train::fine_tuned::{self, FineTuneTrainer};
use crate::train::flat;
use crate::train::manager::{self, HierTrainer, ManagerRollouts};
use crate::train::restore::{Restored, restore};
use crate::train::transition::{self, TransitionTrainer};
use crate::visit::VisitReport;
use crate::{presets, resources, setup, skills, stop, visit};

/// A run stops after this many consecutive iterations rejected for non-finite values.
pub const MAX_CONSECUTIVE_NONFINITE: u32 = 5;

/// What a run trains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The pre-training task with a flat or SNN policy (`snn4hrl pretrain`).
    Pretrain,
    /// A flat Gaussian policy on any task (`snn4hrl train`).
    Train,
    /// A manager over frozen skills on a downstream task (`snn4hrl hier`).
    Hier,
    /// A transition policy between frozen skills (`snn4hrl transition`).
    Transition,
}

impl Kind {
    /// The command that trains it.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Pretrain => "pretrain",
            Kind::Train => "train",
            Kind::Hier => "hier",
            Kind::Transition => "transition",
        }
    }

    /// What the run of `config` trains: a hierarchy when it switches skills, a transition policy
    /// when it has transition steps, pre-training on the pre-training task, else a flat policy
    /// on its task.
    pub fn of(config: &ExperimentConfig) -> Kind {
        match config {
            c if c.switch_time > 0 => Kind::Hier,
            c if c.transition_steps > 0 => Kind::Transition,
            c if c.task == "pretrain" => Kind::Pretrain,
            _ => Kind::Train,
        }
    }

    /// Rollouts of the final visitation plot unless a front end asks for others.
    pub fn default_visit_rollouts(self) -> usize {
        match self {
            Kind::Hier | Kind::Transition => 5,
            _ => 100,
        }
    }

    fn check(self, config: &ExperimentConfig) -> Result<(), InputError> {
        match self {
            Kind::Hier => manager::check(config),
            Kind::Transition => transition::check(config),
            _ if config.transition_steps > 0 => Err(InputError::new(format!(
                "transition_steps = {} makes a transition policy's run; train it with `snn4hrl transition --skills DIR`",
                config.transition_steps
            ))),
            Kind::Pretrain if config.task != "pretrain" => Err(InputError::new(format!(
                "`pretrain` runs the pre-training task; task `{}` is trained with `snn4hrl train`",
                config.task
            ))),
            Kind::Train if config.integration != "none" => Err(InputError::new(
                "`train` trains a flat Gaussian policy (integration none); SNNs are pre-trained with `snn4hrl pretrain`",
            )),
            _ if config.switch_time != 0 => Err(InputError::new(format!(
                "switch_time = {} makes a hierarchy; train it with `snn4hrl hier --skills DIR`",
                config.switch_time
            ))),
            _ => Ok(()),
        }
    }
}

/// What a fresh run trains: a preset's configuration after a seed and overrides, and for a
/// hierarchy the skills.
#[derive(Clone, Debug)]
pub struct Spec {
    /// The preset it started from.
    pub preset: String,
    /// The configuration.
    pub config: ExperimentConfig,
    /// A hierarchy's skills: an SNN run or a Multi-policy skill set.
    pub skills: Option<PathBuf>,
}

impl Spec {
    /// The configuration of `preset` with `seed` (if given) and `overrides` (`key=value`, as
    /// `--set`), checked.
    pub fn new(preset: &str, seed: Option<u64>, overrides: &[String]) -> Result<Spec> {
        let preset = presets::find(preset)?;
        let mut config = preset.config;
        if let Some(seed) = seed {
            config.seed = seed;
        }
        for s in overrides {
            config.set(s)?;
        }
        config.resolve()?;
        Ok(Spec { preset: preset.name, config, skills: None })
    }

    /// The same, over the skills in `dir` (for a hierarchy).
    pub fn with_skills(self, dir: &Path) -> Spec {
        Spec { skills: Some(dir.to_path_buf()), ..self }
    }

    /// The directory a run goes to when none is given: `runs/PRESET-seedSEED`.
    pub fn default_dir(&self) -> PathBuf {
        PathBuf::from(format!("runs/{}-seed{}", self.preset, self.config.seed))
    }
}

/// How a run uses the machine, and what a front end says to continue it.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Worker threads (default: all cores). Results are identical for any value.
    pub threads: Option<usize>,
    /// Rollouts of the final plot (default: [`Kind::default_visit_rollouts`]).
    pub visit_rollouts: Option<usize>,
    /// What continues the run after a stop or a failed save (default: `snn4hrl KIND --resume
    /// DIR`).
    pub resume_hint: Option<String>,
}

/// One row of `progress.csv`: the column names and the values as written.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    header: Arc<[String]>,
    values: Vec<String>,
}

impl Row {
    /// The value of column `name`, if the run logs it and it is a number.
    pub fn get(&self, name: &str) -> Option<f64> {
        let i = self.header.iter().position(|h| h == name)?;
        self.values[i].parse().ok()
    }

    /// (column, value) in the order of the file; a value that is not a number is NaN.
    pub fn iter(&self) -> impl Iterator<Item = (&str, f64)> {
        self.header.iter().zip(&self.values).map(|(h, v)| (h.as_str(), v.parse().unwrap_or(f64::NAN)))
    }

    /// The values as written in the file.
    pub fn values(&self) -> &[String] {
        &self.values
    }
}

/// What one iteration gave.
#[derive(Clone, Debug)]
pub struct Iteration {
    /// Its row of `progress.csv`.
    pub row: Row,
    /// Everything the trainer measured.
    pub stats: IterationStats,
    /// Set when its update was rejected for non-finite values (the parameters are kept).
    pub warning: Option<String>,
}

/// An observer's answer after an iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Go on.
    Continue,
    /// Stop here: the checkpoint of this iteration is on disk, so [`Run::resume`] continues.
    Stop,
}

/// What [`Run::run`] calls after every iteration.
pub trait Observer {
    /// Sees iteration `it` of `run` (its row is on disk) and says whether to go on.
    fn iteration(&mut self, run: &Run, it: &Iteration) -> Control;
}

impl<F: FnMut(&Run, &Iteration) -> Control> Observer for F {
    fn iteration(&mut self, run: &Run, it: &Iteration) -> Control {
        self(run, it)
    }
}

/// How [`Run::run`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// Every iteration is done.
    Finished,
    /// The observer asked to stop.
    Stopped,
    /// A stop was requested ([`stop::request`]) with this signal.
    StopRequested(i32),
}

/// The final plot of a run, and what it showed.
pub enum Finished {
    /// A Gaussian policy's visitation plot and its table per latent.
    Visit(VisitReport, PathBuf),
    /// A manager's rollouts drawn over its task.
    Manager(ManagerRollouts, PathBuf),
}

impl Finished {
    /// The plot.
    pub fn plot(&self) -> &Path {
        match self {
            Finished::Visit(_, p) | Finished::Manager(_, p) => p,
        }
    }
}

/// The summary a front end prints, then where the plot is.
impl fmt::Display for Finished {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Finished::Visit(report, _) => write!(f, "{report}")?,
            Finished::Manager(rollouts, _) => write!(f, "{rollouts}")?,
        }
        write!(f, "visitation plot: {}", self.plot().display())
    }
}

/// A trainer of any environment and policy, as a run steps and saves it. (`Send`, so that a
/// front end may step a run on a thread of its own, as Python does to keep Ctrl-C working.)
trait Stepping: Send {
    fn iterate(&mut self) -> IterationStats;
    /// (iterations done, environment steps, rejected updates).
    fn counters(&self) -> (u64, u64, u64);
    fn checkpoint(&self, robot: &str, shape: &Shape) -> Checkpoint;
    /// Puts the trainer in the state of `dir`'s checkpoint and reopens its log there.
    fn restore(&mut self, shape: &Shape, robot: &str, dir: &Path, header: &[String]) -> Result<Restored>;
    fn as_any(&mut self) -> &mut dyn Any;
}

impl<E: Env + 'static, P: TrainablePolicy + 'static> Stepping for Trainer<E, P>
where
    Trainer<E, P>: Send,
{
    fn iterate(&mut self) -> IterationStats {
        Trainer::iterate(self)
    }

    fn counters(&self) -> (u64, u64, u64) {
        (self.iteration, self.env_steps, self.nonfinite_updates)
    }

    fn checkpoint(&self, robot: &str, shape: &Shape) -> Checkpoint {
        Checkpoint::new(
            robot,
            shape,
            self.iteration,
            self.env_steps,
            self.nonfinite_updates,
            &self.params,
            self.baseline.weights(),
        )
        .with_posterior(&self.posterior_params)
    }

    fn restore(&mut self, shape: &Shape, robot: &str, dir: &Path, header: &[String]) -> Result<Restored> {
        restore(self, shape, robot, dir, header)
    }

    fn as_any(&mut self) -> &mut dyn Any {
        self
    }
}

impl Stepping for FineTuneTrainer {
    fn iterate(&mut self) -> IterationStats {
        FineTuner::iterate(self)
    }

    fn counters(&self) -> (u64, u64, u64) {
        (self.iteration, self.env_steps, self.nonfinite_updates)
    }

    fn checkpoint(&self, robot: &str, shape: &Shape) -> Checkpoint {
        Checkpoint::new(
            robot,
            shape,
            self.iteration,
            self.env_steps,
            self.nonfinite_updates,
            &self.params,
            self.baseline.weights(),
        )
    }

    fn restore(&mut self, shape: &Shape, robot: &str, dir: &Path, header: &[String]) -> Result<Restored> {
        restore(self, shape, robot, dir, header)
    }

    fn as_any(&mut self) -> &mut dyn Any {
        self
    }
}

/// A run's trainer, built from its configuration before its directory is opened.
struct Built {
    trainer: Box<dyn Stepping>,
    shape: Shape,
    columns: Columns,
    header: Arc<[String]>,
    threads: usize,
    visit_rollouts: usize,
    /// For a hierarchy, what it runs over.
    setup: Option<String>,
}

impl Built {
    /// The trainer of a run of `kind` with `params` (over the skills in `skills_dir` for a
    /// hierarchy), checked: the configuration fits the kind, the batch and the final plot fit in
    /// memory.
    fn new(kind: Kind, params: &RunParams, skills_dir: Option<&Path>, options: &Options) -> Result<Built> {
        let config = &params.config;
        kind.check(config)?;
        let threads = resources::threads(options.threads)?;
        let visit_rollouts = options.visit_rollouts.unwrap_or(kind.default_visit_rollouts());
        let resolved = config.resolve()?;
        let (trainer, shape, setup, latents): (Box<dyn Stepping>, _, _, _) = match skills_dir {
            Some(skills_dir) if kind == Kind::Transition => {
                let (trainer, shape, line) = transition::build(&resolved, config, skills_dir, threads)?;
                (Box::new(trainer), shape, Some(line), 0)
            }
            Some(skills_dir) if config.fine_tune == "joint" => {
                let (trainer, shape, line) = fine_tuned::build(&resolved, config, skills_dir, threads)?;
                (Box::new(trainer), shape, Some(line), 0)
            }
            Some(skills_dir) => {
                let (trainer, shape, line) = manager::build(&resolved, config, skills_dir, threads)?;
                (Box::new(trainer), shape, Some(line), 0)
            }
            None => {
                if visit_rollouts == 0 {
                    // A hierarchy draws an empty plot; a flat policy's table needs rollouts.
                    return Err(
                        InputError::new("--visit-rollouts must be ≥ 1 for a flat policy's visitation plot").into()
                    );
                }
                flat::check_memory(&resolved, threads, visit_rollouts)?;
                let trainer = setup::trainer(&resolved, threads)?;
                let shape = Shape::from(trainer.policy.spec());
                (Box::new(trainer), shape, None, config.num_skills)
            }
        };
        // One return per latent for a Gaussian policy's latents.
        let columns = Columns::new(config, latents);
        let header = columns.header().into();
        Ok(Built { trainer, shape, columns, header, threads, visit_rollouts, setup })
    }

    /// The run in `dir`, its log at `state`, holding `lock`.
    fn open(self, kind: Kind, params: RunParams, dir: &Path, state: Restored, options: &Options, lock: DirLock) -> Run {
        let (iteration, env_steps, _) = self.trainer.counters();
        let resume_hint = options
            .resume_hint
            .clone()
            .unwrap_or_else(|| format!("snn4hrl {} --resume {}", kind.name(), dir.display()));
        Run {
            trainer: self.trainer,
            kind,
            params,
            dir: dir.to_path_buf(),
            shape: self.shape,
            columns: self.columns,
            header: self.header,
            log: state.log,
            events: None,
            time_offset: state.time_offset,
            session: Instant::now(),
            session_start: (iteration, env_steps),
            consecutive_nonfinite: 0,
            threads: self.threads,
            visit_rollouts: self.visit_rollouts,
            resume_hint,
            setup: self.setup,
            resumed: state.resumed,
            _lock: lock,
        }
    }
}

/// A training run (see the module's documentation).
pub struct Run {
    trainer: Box<dyn Stepping>,
    kind: Kind,
    params: RunParams,
    dir: PathBuf,
    shape: Shape,
    columns: Columns,
    header: Arc<[String]>,
    log: CsvLog,
    /// TensorBoard's copy of this session's rows, opened at its first row.
    events: Option<EventWriter>,
    /// Wall time of the run's earlier sessions, seconds.
    time_offset: f64,
    session: Instant,
    /// (iteration, environment steps) when this session began.
    session_start: (u64, u64),
    consecutive_nonfinite: u32,
    threads: usize,
    visit_rollouts: usize,
    resume_hint: String,
    setup: Option<String>,
    resumed: bool,
    _lock: DirLock,
}

impl Run {
    /// A fresh run of `spec` in `dir`, which must be empty or missing unless `force`; writes
    /// `params.json` and the header of `progress.csv`.
    pub fn create(kind: Kind, spec: Spec, dir: &Path, force: bool, options: &Options) -> Result<Run> {
        let skills_dir = match kind {
            Kind::Hier | Kind::Transition => Some(skills::absolute(spec.skills.as_deref().ok_or_else(|| {
                InputError::new(format!(
                    "{} needs its skills: an SNN run or a Multi-policy skill set",
                    if kind == Kind::Hier { "a hierarchy" } else { "a transition policy" }
                ))
            })?)),
            Kind::Pretrain | Kind::Train => None,
        };
        let skills = skills_dir.as_deref().map(|s| skills::recorded(dir, s));
        let params = RunParams {
            preset: spec.preset,
            snn4hrl_version: env!("CARGO_PKG_VERSION").into(),
            config: spec.config,
            skills,
        };
        let built = Built::new(kind, &params, skills_dir.as_deref(), options)?;
        let lock = run_dir::create(dir, force)?;
        write_atomic(&dir.join("params.json"), serde_json::to_string_pretty(&params)?.as_bytes())?;
        let log = CsvLog::create(&dir.join("progress.csv"), &built.header)?;
        Ok(built.open(kind, params, dir, Restored { log, time_offset: 0.0, resumed: false }, options, lock))
    }

    /// The run in `dir`, continued from its checkpoint (or started over in the same directory
    /// if it stopped before its first one), with `progress.csv` cut back to it.
    pub fn resume(kind: Kind, dir: &Path, options: &Options) -> Result<Run> {
        let lock = run_dir::lock_existing(dir)?;
        let params = RunParams::load(dir)?;
        let skills_dir = match kind {
            Kind::Hier | Kind::Transition => Some(manager::recorded_skills(dir, &params)?),
            Kind::Pretrain | Kind::Train => None,
        };
        let mut built = Built::new(kind, &params, skills_dir.as_deref(), options)?;
        let state = built.trainer.restore(&built.shape, &params.config.robot, dir, &built.header)?;
        Ok(built.open(kind, params, dir, state, options, lock))
    }

    /// Runs one iteration and saves it: its row in `progress.csv` and `tb/`, then the
    /// checkpoint. An error after the iteration says that it was not saved and how to continue
    /// from the one before; after [`MAX_CONSECUTIVE_NONFINITE`] rejected updates in a row the
    /// run fails as diverged (its last good policy kept).
    pub fn iterate(&mut self) -> Result<Iteration> {
        if self.is_done() {
            return Err(InputError::new(format!(
                "{} is finished: all {} iterations are done",
                self.dir.display(),
                self.n_iterations()
            ))
            .into());
        }
        let stats = self.trainer.iterate();
        let elapsed = self.time_offset + self.session.elapsed().as_secs_f64();
        // Counted as a stop counts them: iterations done (`stats.iteration` is 0-based).
        let unsaved = || {
            format!(
                "iteration {} was not saved (the run is whole after iteration {}; continue with: {})",
                stats.iteration + 1,
                stats.iteration,
                self.resume_hint
            )
        };
        let values = self.columns.row(&stats, elapsed);
        self.log.append(&values).with_context(unsaved)?;
        let events = match &mut self.events {
            Some(events) => events,
            None => self.events.insert(EventWriter::create(&self.dir).with_context(unsaved)?),
        };
        events.row(&self.header, &values).with_context(unsaved)?;
        self.trainer
            .checkpoint(&self.params.config.robot, &self.shape)
            .save(&self.dir.join("checkpoint.json"))
            .with_context(unsaved)?;
        let (_, _, rejected) = self.trainer.counters();
        let warning = if stats.nonfinite {
            self.consecutive_nonfinite += 1;
            if self.consecutive_nonfinite >= MAX_CONSECUTIVE_NONFINITE {
                anyhow::bail!(
                    "training diverged: {} consecutive iterations with non-finite values (last good policy kept in {})",
                    self.consecutive_nonfinite,
                    self.dir.join("checkpoint.json").display()
                );
            }
            Some(format!(
                "warning: iteration {}: non-finite observation, reward, advantage, gradient or step; update rejected, parameters kept ({rejected} so far)",
                stats.iteration
            ))
        } else {
            self.consecutive_nonfinite = 0;
            None
        };
        Ok(Iteration { row: Row { header: self.header.clone(), values }, stats, warning })
    }

    /// Runs the remaining iterations, calling `observer` after each. Stops early, at the safe
    /// point after an iteration, when the observer says so or a stop is requested
    /// ([`stop::request`]).
    pub fn run(&mut self, observer: &mut dyn Observer) -> Result<Ending> {
        while !self.is_done() {
            if let Some(signal) = stop::requested() {
                return Ok(Ending::StopRequested(signal));
            }
            let it = self.iterate()?;
            if observer.iteration(self, &it) == Control::Stop {
                return Ok(Ending::Stopped);
            }
        }
        Ok(Ending::Finished)
    }

    /// Draws the final plot into the run directory (`visitation.png`; for a hierarchy also
    /// `rollouts.csv`) from the policy as it is now, and returns what it showed.
    pub fn finish(&mut self) -> Result<Finished> {
        let png = self.dir.join("visitation.png");
        let trainer = self.trainer.as_any();
        if let Some(manager) = trainer.downcast_mut::<HierTrainer>() {
            let resolved = self.params.config.resolve()?;
            let rollouts = manager::draw(manager, &resolved, &self.params, &png, self.visit_rollouts)?;
            return Ok(Finished::Manager(rollouts, png));
        }
        if let Some(practice) = trainer.downcast_mut::<TransitionTrainer>() {
            let resolved = self.params.config.resolve()?;
            let rollouts = transition::draw(practice, &resolved, &self.params, &png, self.visit_rollouts)?;
            return Ok(Finished::Manager(rollouts, png));
        }
        if let Some(tuner) = trainer.downcast_mut::<FineTuneTrainer>() {
            let resolved = self.params.config.resolve()?;
            let rollouts = fine_tuned::draw(tuner, &resolved, &self.params, &png, self.visit_rollouts)?;
            return Ok(Finished::Manager(rollouts, png));
        }
        debug_assert!(trainer.downcast_mut::<Trainer<TaskEnv>>().is_some());
        let steps = self.params.config.max_path_length;
        let report = visit::analyse(&self.dir, self.visit_rollouts, steps, self.threads, &png)?;
        Ok(Finished::Visit(report, png))
    }

    /// The stop that a front end reports when this run stopped after its last iteration: where
    /// it stopped and what continues it.
    pub fn stopped(&self, signal: i32) -> stop::Stopped {
        stop::Stopped {
            signal,
            after: format!("after iteration {}", self.iteration()),
            resume: self.resume_hint.clone(),
        }
    }

    /// What it trains.
    pub fn kind(&self) -> Kind {
        self.kind
    }

    /// Its directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Its `params.json`: the preset, the configuration, the skills.
    pub fn params(&self) -> &RunParams {
        &self.params
    }

    /// Iterations done.
    pub fn iteration(&self) -> u64 {
        self.trainer.counters().0
    }

    /// Environment steps so far (a hierarchy's count robot steps).
    pub fn env_steps(&self) -> u64 {
        self.trainer.counters().1
    }

    /// Iterations it runs in all.
    pub fn n_iterations(&self) -> u64 {
        self.params.config.n_iterations as u64
    }

    /// Whether every iteration is done.
    pub fn is_done(&self) -> bool {
        self.iteration() >= self.n_iterations()
    }

    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Whether it continues an earlier session from a checkpoint.
    pub fn resumed(&self) -> bool {
        self.resumed
    }

    /// For a hierarchy, what it runs over: the skills, T, the manager's batch and path.
    pub fn setup(&self) -> Option<&str> {
        self.setup.as_deref()
    }

    /// The columns of `progress.csv`.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Seconds of this session, and robot steps per second in it.
    pub fn session_speed(&self) -> (f64, f64) {
        let seconds = self.session.elapsed().as_secs_f64();
        (seconds, (self.env_steps() - self.session_start.1) as f64 / seconds.max(1e-9))
    }

    /// Iterations run in this session.
    pub fn session_iterations(&self) -> u64 {
        self.iteration() - self.session_start.0
    }

    /// The one-line summary of iteration `it` that a front end shows: speed, returns, KL, and the
    /// task's own measure (apples and bombs in Gather, the share of paths the task ended in a
    /// maze or for the Ant, the MI estimate in pre-training).
    pub fn summary_line(&self, it: &Iteration) -> String {
        let s = &it.stats;
        let task = match ended_label(&self.params.config.task, &self.params.config.robot) {
            _ if self.columns.objects => format!("apples {:.2} bombs {:.2}", s.average_caught[0], s.average_caught[1]),
            Some(label) => format!("{label} {:.2}", s.success_rate),
            None => match s.posterior_mutual_information {
                Some(mlp) => format!("I(Z;C) grid {:.3} MLP {mlp:.3}", s.mutual_information),
                None => format!("I(Z;C) {:.3}", s.mutual_information),
            },
        };
        format!(
            "{:.0} steps/s | TrueAvgReturn {:.3} | AvgReturn {:.3} | KL {:.4} | {task}",
            self.session_speed().1,
            s.true_average_return,
            s.average_return,
            s.trpo.mean_kl
        )
    }
}

/// What the summary line calls a path that ended by itself in `task` for `robot`.
fn ended_label(task: &str, robot: &str) -> Option<&'static str> {
    match task {
        t if t.starts_with("maze") => Some("success"),
        "gather" => Some("ended"),
        _ if robot == "ant" => Some("fell"),
        _ => None,
    }
}
