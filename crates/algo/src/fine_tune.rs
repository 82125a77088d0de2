//! Skills fine-tuned end to end under their manager (issue 26, item 2; the paper's Discussion:
//! "end-to-end training"; HiPPO's joint update of the manager and the skills).
//!
//! The hierarchy is one policy over robot steps, [`FineTunedHierarchy`]: every `T` robot steps
//! (a fixed switch time) its manager, a categorical network over the task observation, draws a
//! latent `z`; at every robot step its skills, an SNN over the robot's own observation (the
//! first entries of the task's), draw the action under `z`. Both parameter sets train:
//! `θ = [θ_manager | θ_skills]`, the skills starting from a pre-trained SNN and keeping its
//! latent input.
//!
//! One iteration of [`FineTuner`], in order: **sample → advantages → baseline fit → joint TRPO
//! update → statistics**.
//! 1. whole paths of robot steps ([`crate::sampler`]: the manager decides at steps 0, T, 2T, …
//!    of a path, [`crate::sampler::PathPolicy::decide`]);
//! 2. advantages by GAE per robot step, with the discount and λ given per decision of T robot
//!    steps turned into `γ^(1/T)` and `λ^(1/T)` (the paper's horizon), and the linear baseline
//!    over the task observation fitted on the previous iteration; centred and scaled;
//! 3. the baseline fitted on this batch's discounted returns;
//! 4. one TRPO update of `θ` ([`JointObjective`]): the manager's surrogate over its decisions
//!    (their advantages are the robot step's) and the skills' over every robot step, added per
//!    robot step (the manager's weighted by decisions / robot steps), under one trust region
//!    `KL̄_manager + KL̄_skills ≤ δ`, each mean over its own rows. With
//!    [`ManagerGradient::StraightThrough`], the manager's surrogate is replaced by the
//!    straight-through one through the skills ([`crate::straight_through`]), under the same
//!    trust region.
//!
//! Paths are bitwise independent of the thread count, as every sampler's.

use std::time::Instant;

use snn4hrl_core::{Batch, Env, Rng};
use snn4hrl_nn::{CategoricalPolicy, DiffPolicy, GaussianPolicy, Input, SparseRows};

use crate::baseline::LinearFeatureBaseline;
use crate::gae;
use crate::joint_objective::{JointObjective, JointWeights};
use crate::objective::Objective;
use crate::sampler::{GaussianActor, GaussianScratch, LatentChoice, PathPolicy, SampleRequest, Sampler};
use crate::straight_through::{Decisions, SkillSteps, StraightThroughObjective};
use crate::trainable::{CategoricalActor, CategoricalScratch};
use crate::trainer::{IterationStats, PathReturns, TrainerConfig, explained_variance};
use crate::trpo::{TrpoStats, TrustRegionObjective, trpo_step};
use crate::update_split::{UpdateSplit, lap};

/// Why a manager and skills cannot be fine-tuned together.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum FineTuneError {
    /// The skills are not an SNN with one latent per manager choice.
    #[error("fine-tuning needs an SNN whose {skills} latents are the manager's {choices} choices")]
    Latents {
        /// The SNN's latents (0: flat).
        skills: usize,
        /// The manager's choices.
        choices: usize,
    },
    /// The skills observe more than the task gives.
    #[error("the skills observe {skills} numbers, more than the task observation's {task}")]
    ObsDim {
        /// The skills' observation.
        skills: usize,
        /// The manager's (the task's).
        task: usize,
    },
    /// T = 0.
    #[error("the switch time must be ≥ 1")]
    SwitchTime,
}

/// How the manager's parameters get their gradient.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum ManagerGradient {
    /// The likelihood ratio of its choices times their advantages (the paper's manager).
    #[default]
    Score,
    /// Through the skills' log-likelihood of the actions taken, by the straight-through
    /// Gumbel-softmax estimator at this temperature ([`crate::straight_through`]).
    StraightThrough {
        /// τ of the relaxation `softmax((l + g)/τ)`.
        temperature: f64,
    },
}

/// The stream of an iteration's Gumbel noise: `[seed, iteration, u64::MAX, STRAIGHT_THROUGH_NOISE]`.
const STRAIGHT_THROUGH_NOISE: u64 = 0x5354;

/// A manager and its skills as one policy over robot steps (see the module docs).
#[derive(Clone, Debug)]
pub struct FineTunedHierarchy {
    manager: CategoricalPolicy,
    skills: GaussianPolicy,
    switch_time: usize,
}

impl FineTunedHierarchy {
    /// The manager over the task observation (`task_obs_dim` wide) and the SNN skills over its
    /// first `skills.spec().obs_dim` entries, a decision every `switch_time` robot steps.
    pub fn new(
        manager: CategoricalPolicy,
        skills: GaussianPolicy,
        task_obs_dim: usize,
        switch_time: usize,
    ) -> Result<Self, FineTuneError> {
        let (k, choices) = (skills.spec().latent_dim, manager.choices());
        if k == 0 || k != choices {
            return Err(FineTuneError::Latents { skills: k, choices });
        }
        if skills.spec().obs_dim > task_obs_dim || manager.input_dim() != task_obs_dim {
            return Err(FineTuneError::ObsDim { skills: skills.spec().obs_dim, task: task_obs_dim });
        }
        if switch_time == 0 {
            return Err(FineTuneError::SwitchTime);
        }
        Ok(FineTunedHierarchy { manager, skills, switch_time })
    }

    /// The manager.
    pub fn manager(&self) -> &CategoricalPolicy {
        &self.manager
    }

    /// The skills.
    pub fn skills(&self) -> &GaussianPolicy {
        &self.skills
    }

    /// Robot steps per decision.
    pub fn switch_time(&self) -> usize {
        self.switch_time
    }

    /// Where the skills' parameters start in `θ`.
    pub fn split(&self) -> usize {
        self.manager.param_count()
    }

    /// Length of `θ`.
    pub fn param_count(&self) -> usize {
        self.split() + self.skills.param_count()
    }

    /// The sampler's view of the hierarchy at `params` (`θ`).
    pub fn actor<'a>(&'a self, params: &'a [f64]) -> FineTunedActor<'a> {
        let (manager, skills) = params.split_at(self.split());
        FineTunedActor {
            manager: CategoricalActor { policy: &self.manager, params: manager },
            skills: GaussianActor { policy: &self.skills, params: skills, latents: LatentChoice::Uniform },
            switch_time: self.switch_time,
            skill_obs: self.skills.spec().obs_dim,
        }
    }
}

/// Samples a [`FineTunedHierarchy`]: the manager's choice at decisions, the skills' actions.
pub struct FineTunedActor<'a> {
    manager: CategoricalActor<'a>,
    skills: GaussianActor<'a>,
    switch_time: usize,
    skill_obs: usize,
}

/// Buffers of [`FineTunedActor`].
#[derive(Default)]
pub struct FineTunedScratch {
    manager: CategoricalScratch,
    skills: GaussianScratch,
    choice: Vec<f64>,
    ego: Vec<f64>,
}

impl PathPolicy for FineTunedActor<'_> {
    type Scratch = FineTunedScratch;

    fn begin_path(&self, _path: u64, _rng: &mut Rng) -> usize {
        0
    }

    fn decide_every(&self) -> Option<usize> {
        Some(self.switch_time)
    }

    fn decide(&self, obs: &[f64], rng: &mut Rng, s: &mut FineTunedScratch) -> usize {
        s.choice.resize(self.manager.policy.choices(), 0.0);
        self.manager.act(obs, 0, rng, &mut s.manager, &mut s.choice);
        s.choice.iter().position(|&c| c == 1.0).expect("a one-hot choice")
    }

    fn act(&self, obs: &[f64], latent: usize, rng: &mut Rng, s: &mut FineTunedScratch, action: &mut [f64]) {
        self.skills.act(&obs[..self.skill_obs], latent, rng, &mut s.skills, action);
    }

    fn act_all(
        &self,
        obs: &[f64],
        latents: &[usize],
        rngs: &mut [&mut Rng],
        s: &mut FineTunedScratch,
        actions: &mut [f64],
    ) {
        let od = obs.len() / latents.len().max(1);
        s.ego.clear();
        for row in obs.chunks_exact(od) {
            s.ego.extend_from_slice(&row[..self.skill_obs]);
        }
        self.skills.act_all(&s.ego, latents, rngs, &mut s.skills, actions);
    }
}

/// Trains a [`FineTunedHierarchy`] by TRPO (see the module docs). `config`'s `batch_size` and
/// `max_path_length` count robot steps, and its `discount` and `gae_lambda` are per decision.
pub struct FineTuner<E: Env> {
    /// The hierarchy.
    pub hierarchy: FineTunedHierarchy,
    /// `θ = [θ_manager | θ_skills]`.
    pub params: Vec<f64>,
    /// Value baseline over the task observation and the robot step.
    pub baseline: LinearFeatureBaseline,
    /// Iterations done.
    pub iteration: u64,
    /// Robot steps sampled so far.
    pub env_steps: u64,
    /// Updates rejected for non-finite values so far.
    pub nonfinite_updates: u64,
    manager_gradient: ManagerGradient,
    config: TrainerConfig,
    sampler: Sampler<E>,
}

impl<E: Env> FineTuner<E> {
    /// A fine-tuner from `params` (`θ`: e.g. a fresh manager's and the pre-trained SNN's), with
    /// one worker per group of task environments.
    ///
    /// # Panics
    /// If `params` is not `θ`'s length, or the environments' observation is not the manager's.
    pub fn with_workers(
        hierarchy: FineTunedHierarchy,
        params: Vec<f64>,
        config: TrainerConfig,
        workers: Vec<Vec<E>>,
    ) -> Self {
        assert_eq!(params.len(), hierarchy.param_count(), "θ is the manager's and the skills' parameters");
        let sampler = Sampler::with_workers(workers);
        assert_eq!(sampler.env().obs_dim(), hierarchy.manager.input_dim(), "the manager observes the task");
        let baseline = LinearFeatureBaseline::new(sampler.env().obs_dim());
        let manager_gradient = ManagerGradient::Score;
        FineTuner {
            hierarchy,
            params,
            baseline,
            iteration: 0,
            env_steps: 0,
            nonfinite_updates: 0,
            manager_gradient,
            config,
            sampler,
        }
    }

    /// The same fine-tuner with the manager's gradient taken by `gradient`. A straight-through
    /// temperature must be positive and finite ([`StraightThroughObjective::new`] panics at the
    /// first update otherwise; the experiment config refuses it before any sampling).
    pub fn with_manager_gradient(mut self, gradient: ManagerGradient) -> Self {
        self.manager_gradient = gradient;
        self
    }

    /// How the manager's gradient is taken.
    pub fn manager_gradient(&self) -> ManagerGradient {
        self.manager_gradient
    }

    /// The configuration.
    pub fn config(&self) -> &TrainerConfig {
        &self.config
    }

    /// The discount and GAE λ per robot step: the configuration's per decision, to the `1 / T`.
    pub fn per_step(&self) -> (f64, f64) {
        let t = self.hierarchy.switch_time as f64;
        (self.config.discount.powf(1.0 / t), self.config.gae_lambda.powf(1.0 / t))
    }

    /// The batch of iteration `iteration` at the current `θ`.
    pub fn sample(&mut self, iteration: u64) -> Batch {
        let actor = self.hierarchy.actor(&self.params);
        let req = SampleRequest {
            seed: self.config.seed,
            iteration,
            batch_size: self.config.batch_size,
            max_path_length: self.config.max_path_length,
            count: Default::default(),
        };
        self.sampler.sample(&actor, req)
    }

    /// One iteration (see the module docs).
    pub fn iterate(&mut self) -> IterationStats {
        let t0 = Instant::now();
        let batch = self.sample(self.iteration);
        let sample_seconds = t0.elapsed().as_secs_f64();
        self.learn(&batch, sample_seconds)
    }

    /// Steps 2–4 and the statistics on `batch`.
    pub fn learn(&mut self, batch: &Batch, sample_seconds: f64) -> IterationStats {
        let t1 = Instant::now();
        let mut clock = t1;
        let mut split = UpdateSplit::default();
        let n = batch.len();
        let (discount, lambda) = self.per_step();
        let mut values = Vec::with_capacity(n);
        self.baseline.predict(&batch.obs, &batch.time, &mut values);
        let mut adv = Vec::with_capacity(n);
        gae::advantages(&batch.rewards, &values, &batch.paths, discount, lambda, &mut adv);
        let mut returns = Vec::with_capacity(n);
        gae::discounted_returns(&batch.rewards, &batch.paths, discount, &mut returns);
        let explained_variance = explained_variance(&values, &returns);
        gae::normalize(&mut adv);
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let data_finite = finite(&batch.obs) && finite(&batch.actions) && finite(&batch.rewards) && finite(&adv);
        split.advantages = lap(&mut clock);

        let decisions = DecisionRows::of(batch, &adv, &self.hierarchy);
        let (ego, skill_inputs) = skill_rows(batch, &self.hierarchy);
        let threads = self.sampler.threads();
        let old = self.params.clone();
        let (old_manager, old_skills) = old.split_at(self.hierarchy.split());
        let manager = Objective::new(
            &self.hierarchy.manager,
            old_manager,
            Input::Dense(&decisions.obs),
            &decisions.choices,
            &decisions.advantages,
            threads,
        );
        let skills =
            Objective::new(&self.hierarchy.skills, old_skills, skill_inputs.view(), &batch.actions, &adv, threads);
        let entropy = manager.old_entropy();
        let mut objective: Box<dyn TrustRegionObjective + '_> = match self.manager_gradient {
            ManagerGradient::Score => {
                let decision_share = decisions.advantages.len() as f64 / n as f64;
                let weights = JointWeights { loss: [decision_share, 1.0], kl: [1.0, 1.0] };
                Box::new(JointObjective::new(manager, skills, weights))
            }
            ManagerGradient::StraightThrough { temperature } => {
                let mut noise = Rng::stream(&[self.config.seed, self.iteration, u64::MAX, STRAIGHT_THROUGH_NOISE]);
                Box::new(StraightThroughObjective::new(
                    &self.hierarchy.manager,
                    &self.hierarchy.skills,
                    &old,
                    Decisions { obs: &decisions.obs, choices: &decisions.latents, of_step: &decisions.of_step },
                    SkillSteps { ego: &ego, actions: &batch.actions, advantages: &adv },
                    temperature,
                    threads,
                    &mut noise,
                    manager,
                    skills,
                ))
            }
        };
        split.objective = lap(&mut clock);
        let trpo = if data_finite {
            self.baseline.fit(&batch.obs, &batch.time, &returns);
            split.baseline_fit = lap(&mut clock);
            trpo_step(objective.as_mut(), &mut self.params, &self.config.trpo, &mut split)
        } else {
            TrpoStats::not_tried()
        };
        drop(objective);
        if trpo.nonfinite {
            self.nonfinite_updates += 1;
        }
        let update_seconds = t1.elapsed().as_secs_f64();
        let path_returns = PathReturns::of(batch, &batch.rewards, &returns);
        self.env_steps += batch.low_level_steps as u64;
        let stats = IterationStats {
            iteration: self.iteration,
            average_return: path_returns.average,
            true_average_return: path_returns.true_average,
            std_return: path_returns.std,
            max_return: path_returns.max,
            min_return: path_returns.min,
            average_discounted_return: path_returns.discounted,
            num_trajs: batch.paths.len(),
            success_rate: path_returns.success_rate,
            average_caught: path_returns.caught,
            entropy,
            perplexity: entropy.exp(),
            explained_variance,
            trpo,
            latent_true_returns: Vec::new(),
            visited_cells: 0,
            mutual_information: 0.0,
            posterior_mutual_information: None,
            switch_rate: None,
            env_steps: self.env_steps,
            nonfinite: trpo.nonfinite,
            nonfinite_updates: self.nonfinite_updates,
            sample_seconds,
            update_seconds,
            update_split: split,
        };
        self.iteration += 1;
        stats
    }
}

/// The manager's rows of a batch: the steps at which it decided.
struct DecisionRows {
    obs: Vec<f64>,
    /// One-hot rows of the choices.
    choices: Vec<f64>,
    /// The choices.
    latents: Vec<usize>,
    advantages: Vec<f64>,
    /// The decision each robot step ran under.
    of_step: Vec<usize>,
}

impl DecisionRows {
    fn of(batch: &Batch, adv: &[f64], h: &FineTunedHierarchy) -> Self {
        let (k, t) = (h.manager.choices(), h.switch_time);
        let mut rows = DecisionRows {
            obs: Vec::new(),
            choices: Vec::new(),
            latents: Vec::new(),
            advantages: Vec::new(),
            of_step: Vec::with_capacity(batch.len()),
        };
        for s in 0..batch.len() {
            if batch.time[s].is_multiple_of(t) {
                rows.obs.extend_from_slice(batch.obs_row(s));
                let at = rows.choices.len();
                rows.choices.resize(at + k, 0.0);
                rows.choices[at + batch.latents[s]] = 1.0;
                rows.latents.push(batch.latents[s]);
                rows.advantages.push(adv[s]);
            }
            rows.of_step.push(rows.latents.len() - 1);
        }
        rows
    }
}

/// The skills' rows of a batch: the robot's own observation at every step, and as inputs under
/// its latent.
fn skill_rows(batch: &Batch, h: &FineTunedHierarchy) -> (Vec<f64>, SparseRows) {
    let d = h.skills.spec().obs_dim;
    let ego: Vec<f64> = (0..batch.len()).flat_map(|s| batch.obs_row(s)[..d].iter().copied()).collect();
    let mut rows = SparseRows::default();
    h.skills.build_sparse_inputs(&ego, &batch.latents, &mut rows);
    (ego, rows)
}
