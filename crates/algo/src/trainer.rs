//! The TRPO training loop of pre-training (paper Algorithm 1), one iteration at a time, always in
//! the same order: **sample → bonus → advantages → baseline fit → update → statistics**.
//!
//! 1. sample a batch of whole paths with the current policy (one latent per path for an SNN);
//! 2. if `α_H > 0`, add `α_H · log p̂(z | c)` to every reward (the true return is kept apart),
//!    with `p̂` from the grid's counts or, with [`MiPosterior::Mlp`], from a classifier fitted
//!    to the batch (fitted whatever `α_H`, for its estimate of `I(Z; C)`); with a
//!    [`SwitchCost`], take its cost from the reward of every step that switches skills (kept
//!    apart the same way);
//! 3. advantages by GAE with the baseline fitted on the previous iteration, centred and scaled;
//! 4. fit the linear baseline on this batch's discounted returns (used next iteration);
//! 5. one TRPO update.

use std::time::Instant;

use snn4hrl_core::{Batch, Env};
use snn4hrl_nn::GaussianPolicy;

use crate::baseline::LinearFeatureBaseline;
use crate::gae;
use crate::mi_bonus::add_mi_bonus;
use crate::mlp_posterior::{MlpPosterior, MlpPosteriorConfig};
use crate::objective::{Objective, ObjectiveBuffers};
use crate::sampler::{BatchCount, LatentChoice, SampleRequest, Sampler};
use crate::trainable::{Inputs, TrainablePolicy};
use crate::trpo::{TrpoConfig, TrpoStats, trpo_step};
use crate::update_split::{UpdateSplit, lap};

/// Settings of a training run.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainerConfig {
    /// Run seed: parameters are initialised from it and every path's stream is derived from it.
    pub seed: u64,
    /// Minimum steps per batch (paper: 50,000), counted as `batch_count` says.
    pub batch_size: usize,
    /// Maximum path length (paper: 500).
    pub max_path_length: usize,
    /// What `batch_size` counts: the policy's steps, or the robot steps behind a hierarchy's
    /// decisions when those last a random number of them.
    pub batch_count: BatchCount,
    /// Discount γ (0.99).
    pub discount: f64,
    /// GAE λ (1.0).
    pub gae_lambda: f64,
    /// TRPO settings.
    pub trpo: TrpoConfig,
    /// MI bonus coefficient α_H (0 disables it).
    pub mi_bonus_coef: f64,
    /// Cells per unit length of the bonus grid (also of the grid's `I(Z; C)` logged alongside
    /// an MLP posterior's).
    pub mesh_density: f64,
    /// Where the bonus's posterior `p̂(z | c)` comes from.
    pub mi_posterior: MiPosterior,
    /// 0 (one latent a path, the paper's) or N: a fresh latent every N steps within a path, each
    /// stretch's CoM seen from where it began ([`LatentChoice::Switching`]).
    pub switch_latent_every: usize,
    /// A manager with a learned termination: the cost of each step whose choice is not "go on"
    /// (`None`: no choice is charged; the paper's managers have no such choice).
    pub switch_cost: Option<SwitchCost>,
}

/// What a learned termination pays per switch (the option-critic's deliberation cost): every
/// step of the batch whose one-hot action is not `keep_action` loses `per_switch` from its
/// reward for the advantages. The task's return (`true_average_return`) does not include it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwitchCost {
    /// Cost per switch (≥ 0).
    pub per_switch: f64,
    /// The action index that lets the running skill go on.
    pub keep_action: usize,
}

impl SwitchCost {
    /// Whether step `t` of `batch` switches (its one-hot action is not the keep action).
    fn switches(&self, batch: &Batch, t: usize) -> bool {
        batch.action_row(t)[self.keep_action] != 1.0
    }
}

/// The estimate of `p̂(z | c)` in the MI bonus.
#[derive(Clone, Debug, PartialEq)]
pub enum MiPosterior {
    /// Visitation counts on a grid over the CoM (paper §4.3, Eq. 3).
    Grid,
    /// An MLP classifier over the CoM fitted by maximum likelihood (paper §4.3's alternative).
    Mlp(MlpPosteriorConfig),
}

/// Everything logged about one iteration (rllab names in the CSV; see `snn4hrl-cli`).
#[derive(Clone, Debug, PartialEq)]
pub struct IterationStats {
    /// Iteration index (0-based).
    pub iteration: u64,
    /// Mean undiscounted return including the MI bonus.
    pub average_return: f64,
    /// Mean undiscounted return of the task reward alone.
    pub true_average_return: f64,
    /// Standard deviation of the returns (with bonus).
    pub std_return: f64,
    /// Maximum return (with bonus).
    pub max_return: f64,
    /// Minimum return (with bonus).
    pub min_return: f64,
    /// Mean discounted return from the start state (with bonus).
    pub average_discounted_return: f64,
    /// Paths in the batch.
    pub num_trajs: usize,
    /// Fraction of paths that ended by themselves (maze: goal reached; Gather: all collected).
    pub success_rate: f64,
    /// Mean objects caught per path (Gather: apples, bombs); zeros for tasks without objects.
    pub average_caught: [f64; 2],
    /// Policy entropy before the update.
    pub entropy: f64,
    /// `exp(entropy)`.
    pub perplexity: f64,
    /// `1 − Var(R − V)/Var(R)` of the baseline used for the advantages.
    pub explained_variance: f64,
    /// TRPO update summary.
    pub trpo: TrpoStats,
    /// Mean true return of the paths of each latent (empty for flat policies; NaN if absent).
    pub latent_true_returns: Vec<f64>,
    /// Distinct cells of the bonus grid visited by the batch.
    pub visited_cells: usize,
    /// Grid estimate of I(Z; C) over the batch, nats (0 for flat policies).
    pub mutual_information: f64,
    /// The MLP posterior's lower bound `H(Z) + mean log q(z | c)` on I(Z; C), nats (`None`
    /// unless the posterior is [`MiPosterior::Mlp`] and the policy has latents).
    pub posterior_mutual_information: Option<f64>,
    /// With a [`SwitchCost`], the share of the batch's steps that switch skills (`None`
    /// otherwise).
    pub switch_rate: Option<f64>,
    /// Robot (low-level) steps so far, this batch included.
    pub env_steps: u64,
    /// This iteration's update was rejected because of a non-finite observation, action, reward,
    /// advantage, gradient or step; the parameters and the baseline were kept.
    pub nonfinite: bool,
    /// Iterations rejected that way so far, this one included.
    pub nonfinite_updates: u64,
    /// Seconds spent sampling.
    pub sample_seconds: f64,
    /// Seconds spent in bonus, advantages, baseline and update.
    pub update_seconds: f64,
    /// Those seconds stage by stage.
    pub update_split: UpdateSplit,
}

/// State of a TRPO run of policy `P` (Gaussian skills by default, or the categorical manager)
/// over environments `E`.
pub struct Trainer<E: Env, P: TrainablePolicy = GaussianPolicy> {
    /// The policy shape.
    pub policy: P,
    /// Current parameters.
    pub params: Vec<f64>,
    /// The baseline fitted on the last batch.
    pub baseline: LinearFeatureBaseline,
    /// Next iteration to run.
    pub iteration: u64,
    /// Environment steps so far.
    pub env_steps: u64,
    /// Iterations whose update was rejected for non-finite values, so far.
    pub nonfinite_updates: u64,
    /// The MLP posterior's parameters, fitted on the last batch and the start of the next fit
    /// (empty with the grid posterior or without latents).
    pub posterior_params: Vec<f64>,
    posterior: Option<MlpPosterior>,
    config: TrainerConfig,
    sampler: Sampler<E>,
    /// The last update's working memory and network inputs, for the next one's.
    objective_buffers: ObjectiveBuffers<P::Net>,
    inputs: Option<Inputs>,
}

impl<E: Env, P: TrainablePolicy> Trainer<E, P> {
    /// A fresh run: parameters drawn from `Rng::stream(&[seed, u64::MAX])` (an MLP posterior's
    /// from `Rng::stream(&[seed, u64::MAX - 1])`), one worker thread per environment.
    pub fn new(policy: P, config: TrainerConfig, envs: Vec<E>) -> Self {
        Self::with_workers(policy, config, envs.into_iter().map(|e| vec![e]).collect())
    }

    /// A fresh run with one worker thread per group of environments, each running one path
    /// per environment in lock step ([`Sampler::with_workers`]); the results are those of
    /// [`Self::new`].
    pub fn with_workers(policy: P, config: TrainerConfig, workers: Vec<Vec<E>>) -> Self {
        let mut rng = snn4hrl_core::Rng::stream(&[config.seed, u64::MAX]);
        let params = policy.init_params(&mut rng);
        let baseline = LinearFeatureBaseline::new(policy.obs_dim());
        let posterior = match &config.mi_posterior {
            MiPosterior::Mlp(c) if policy.latent_dim() > 0 => {
                Some(MlpPosterior::new(c.input.width(), policy.latent_dim(), c.clone()))
            }
            _ => None,
        };
        let posterior_params = posterior
            .as_ref()
            .map(|p| p.init_params(&mut snn4hrl_core::Rng::stream(&[config.seed, u64::MAX - 1])))
            .unwrap_or_default();
        Trainer {
            policy,
            params,
            baseline,
            iteration: 0,
            env_steps: 0,
            nonfinite_updates: 0,
            posterior_params,
            posterior,
            config,
            sampler: Sampler::with_workers(workers),
            objective_buffers: ObjectiveBuffers::default(),
            inputs: None,
        }
    }

    /// The settings.
    pub fn config(&self) -> &TrainerConfig {
        &self.config
    }

    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.sampler.threads()
    }

    /// Samples one batch with the current policy (no update).
    pub fn sample(&mut self, iteration: u64) -> Batch {
        let latents = match self.config.switch_latent_every {
            0 => LatentChoice::Uniform,
            every => LatentChoice::Switching { every },
        };
        let actor = self.policy.actor(&self.params, latents);
        let req = SampleRequest {
            seed: self.config.seed,
            iteration,
            batch_size: self.config.batch_size,
            max_path_length: self.config.max_path_length,
            count: self.config.batch_count,
        };
        self.sampler.sample(&actor, req)
    }

    /// Runs one iteration and returns its statistics.
    pub fn iterate(&mut self) -> IterationStats {
        let t0 = Instant::now();
        let batch = self.sample(self.iteration);
        let sample_seconds = t0.elapsed().as_secs_f64();
        self.learn(&batch, sample_seconds)
    }

    /// Steps 2–5 of an iteration on `batch` (sampled for this iteration, in `sample_seconds`):
    /// bonus, advantages, baseline fit, update; returns the iteration's statistics.
    pub fn learn(&mut self, batch: &Batch, sample_seconds: f64) -> IterationStats {
        let t1 = Instant::now();
        let mut clock = t1;
        let mut split = UpdateSplit::default();
        let cfg = &self.config;
        let k = self.policy.latent_dim();
        let n = batch.len();

        // 2. MI bonus on a copy of the rewards; the batch keeps the task rewards.
        let mut rewards = batch.rewards.clone();
        let coef = if k > 0 { cfg.mi_bonus_coef } else { 0.0 };
        let grid_coef = if self.posterior.is_some() { 0.0 } else { coef };
        let grid = add_mi_bonus(&mut rewards, &batch.com, &batch.latents, k.max(1), cfg.mesh_density, grid_coef);
        let posterior_mutual_information = self.posterior.as_ref().map(|posterior| {
            let features = posterior.input().features(batch);
            let fit = posterior.fit(&mut self.posterior_params, &features, &batch.latents);
            if coef != 0.0 {
                for (r, lq) in rewards.iter_mut().zip(&fit.log_posterior) {
                    *r += coef * lq;
                }
            }
            fit.mutual_information
        });
        let switch_rate = cfg.switch_cost.map(|cost| {
            let mut switches = 0;
            for (t, r) in rewards.iter_mut().enumerate() {
                if cost.switches(batch, t) {
                    *r -= cost.per_switch;
                    switches += 1;
                }
            }
            switches as f64 / n.max(1) as f64
        });
        split.bonus = lap(&mut clock);

        // 3. Advantages with last iteration's baseline.
        let mut values = Vec::with_capacity(n);
        self.baseline.predict(&batch.obs, &batch.time, &mut values);
        let mut adv = Vec::with_capacity(n);
        gae::advantages(&rewards, &values, &batch.paths, cfg.discount, cfg.gae_lambda, &mut adv);
        let mut returns = Vec::with_capacity(n);
        gae::discounted_returns(&rewards, &batch.paths, cfg.discount, &mut returns);
        let explained_variance = explained_variance(&values, &returns);
        gae::normalize(&mut adv);
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let data_finite = finite(&batch.obs) && finite(&batch.actions) && finite(&rewards) && finite(&adv);
        split.advantages = lap(&mut clock);

        let inputs = self.policy.batch_inputs(batch, self.inputs.take());
        let old = self.params.clone();
        let buffers = std::mem::take(&mut self.objective_buffers);
        let threads = self.sampler.threads();
        let mut obj = Objective::new_in(buffers, &self.policy, &old, inputs.view(), &batch.actions, &adv, threads);
        let entropy = obj.old_entropy();
        split.objective = lap(&mut clock);
        let trpo = if data_finite {
            // 4. Baseline fit for the next iteration; 5. TRPO.
            self.baseline.fit(&batch.obs, &batch.time, &returns);
            split.baseline_fit = lap(&mut clock);
            trpo_step(&mut obj, &mut self.params, &cfg.trpo, &mut split)
        } else {
            TrpoStats::not_tried()
        };
        self.objective_buffers = obj.into_buffers();
        self.inputs = Some(inputs);
        if !finite(&self.params) {
            // Unreachable by construction (only finite candidates are accepted); kept as a guard.
            self.params = old;
        }
        let nonfinite = trpo.nonfinite;
        if nonfinite {
            self.nonfinite_updates += 1;
        }
        let update_seconds = t1.elapsed().as_secs_f64();

        // Statistics.
        let returns = PathReturns::of(batch, &rewards, &returns);
        let latent_true_returns = returns.per_latent(batch, k);
        self.env_steps += batch.low_level_steps as u64;
        let stats = IterationStats {
            iteration: self.iteration,
            average_return: returns.average,
            true_average_return: returns.true_average,
            std_return: returns.std,
            max_return: returns.max,
            min_return: returns.min,
            average_discounted_return: returns.discounted,
            num_trajs: batch.paths.len(),
            success_rate: returns.success_rate,
            average_caught: returns.caught,
            entropy,
            perplexity: entropy.exp(),
            explained_variance,
            trpo,
            latent_true_returns,
            visited_cells: grid.visited_cells(),
            mutual_information: if k > 0 { grid.mutual_information() } else { 0.0 },
            posterior_mutual_information,
            switch_rate,
            env_steps: self.env_steps,
            nonfinite,
            nonfinite_updates: self.nonfinite_updates,
            sample_seconds,
            update_seconds,
            update_split: split,
        };
        self.iteration += 1;
        stats
    }
}

/// What [`IterationStats`] logs about the returns of a batch's paths.
pub(crate) struct PathReturns {
    /// Mean undiscounted return of the rewards trained on.
    pub average: f64,
    /// Mean undiscounted return of the task rewards.
    pub true_average: f64,
    /// Standard deviation, largest and smallest of the returns trained on.
    pub std: f64,
    pub max: f64,
    pub min: f64,
    /// Mean discounted return from the start state.
    pub discounted: f64,
    /// Share of paths the task ended.
    pub success_rate: f64,
    /// Mean objects caught per path.
    pub caught: [f64; 2],
    /// Each path's task return.
    true_returns: Vec<f64>,
}

impl PathReturns {
    /// Of `batch` with `rewards` (the task's, or with a bonus or cost) and the discounted
    /// `returns` from each step.
    pub(crate) fn of(batch: &Batch, rewards: &[f64], returns: &[f64]) -> Self {
        let path_sum = |r: &[f64], p: &snn4hrl_core::PathSlice| r[p.start..p.end].iter().sum::<f64>();
        let rets: Vec<f64> = batch.paths.iter().map(|p| path_sum(rewards, p)).collect();
        let true_returns: Vec<f64> = batch.paths.iter().map(|p| path_sum(&batch.rewards, p)).collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let average = mean(&rets);
        let std = (rets.iter().map(|r| (r - average).powi(2)).sum::<f64>() / rets.len() as f64).sqrt();
        let disc: Vec<f64> = batch.paths.iter().map(|p| returns[p.start]).collect();
        let paths = batch.paths.len() as f64;
        PathReturns {
            average,
            true_average: mean(&true_returns),
            std,
            max: rets.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            min: rets.iter().cloned().fold(f64::INFINITY, f64::min),
            discounted: mean(&disc),
            success_rate: batch.paths.iter().filter(|p| p.terminated).count() as f64 / paths,
            caught: [0, 1].map(|i| batch.paths.iter().map(|p| p.caught[i] as f64).sum::<f64>() / paths),
            true_returns,
        }
    }

    /// The mean task return of the paths that started with each of `k` latents (NaN for a
    /// latent no path had).
    pub(crate) fn per_latent(&self, batch: &Batch, k: usize) -> Vec<f64> {
        (0..k)
            .map(|z| {
                let v: Vec<f64> = batch
                    .paths
                    .iter()
                    .zip(&self.true_returns)
                    .filter(|(p, _)| batch.latents[p.start] == z)
                    .map(|(_, r)| *r)
                    .collect();
                if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
            })
            .collect()
    }
}

/// `1 − Var(y − ŷ)/Var(y)` (rllab's `explained_variance_1d`; 0 when `Var(y) = 0`... unless ŷ = y).
pub fn explained_variance(pred: &[f64], y: &[f64]) -> f64 {
    let n = y.len() as f64;
    let mean = |v: &mut dyn Iterator<Item = f64>| v.sum::<f64>() / n;
    let my = mean(&mut y.iter().copied());
    let vy = mean(&mut y.iter().map(|v| (v - my).powi(2)));
    let md = mean(&mut y.iter().zip(pred).map(|(a, b)| a - b));
    let vd = mean(&mut y.iter().zip(pred).map(|(a, b)| (a - b - md).powi(2)));
    if vy < 1e-8 { if vd < 1e-8 { 1.0 } else { 0.0 } } else { 1.0 - vd / vy }
}
