//! The straight-through manager: skills fine-tuned end to end with the manager's gradient taken
//! through the skills (issue 26, item 2; the paper's Discussion: "end-to-end training … using
//! the new straight-through gradient estimators", Jang et al. 2017).
//!
//! The hierarchy samples as [`crate::fine_tune`]'s: at each decision `d` the manager's choice
//! `k_d ~ softmax(l_d)` is a one-hot latent of the skills. What changes is the manager's
//! gradient. The score-function manager moves `l_d` by the advantage of its choice; the
//! straight-through one moves it by how the skills' log-likelihood of the actions taken
//! would change with the latent, through the Gumbel-softmax relaxation of the choice:
//! * the choice's Gumbel noise `g_d` is drawn given `k_d` ([`snn4hrl_nn::gumbel`]);
//! * the latent is `z_d(θ) = e_{k_d} + s_d(θ) − s_d(θ₀)`, with `s_d(θ) = softmax((l_d(θ) +
//!   g_d)/τ)`: the one-hot of the choice at `θ₀`, moving as its relaxation moves (the
//!   straight-through estimator: forward the hard choice, backward the soft one);
//! * the surrogate is the skills', over every robot step `s` of decision `d(s)`:
//!   `L(θ) = −(1/N) Σ_s exp(log π(a_s | o_s, z_{d(s)}(θ); θ_skills) − log π₀(a_s)) Â_s`.
//!
//! Its gradient at `θ₀` is the skills' own in `θ_skills`, and in `θ_manager` the straight-through
//! estimate `Σ_s ∂L/∂z_{d(s)} · ∂s_d/∂l_d · ∂l_d/∂θ_manager`. The trust region is the policy's
//! that samples, as for the score-function fine-tuner: by the chain rule of the KL, the
//! manager's categorical KL per decision plus the skills' Gaussian KL per robot step at the
//! one-hot latents ([`JointObjective`]).

use std::ops::Range;

use snn4hrl_core::Rng;
use snn4hrl_nn::gumbel::{add_relaxed_vjp, perturbed_given_choice, relaxed};
use snn4hrl_nn::{CategoricalPolicy, DiffPolicy, GaussianPolicy, Input, MlpCache, MlpScratch, Network};

use crate::joint_objective::{JointObjective, JointWeights};
use crate::objective::{CHUNK_ROWS, Objective};
use crate::trpo::TrustRegionObjective;

/// The decisions of a batch and the robot steps each one ran.
pub struct Decisions<'a> {
    /// The manager's input at each decision (`D × task obs`).
    pub obs: &'a [f64],
    /// The choice of each decision.
    pub choices: &'a [usize],
    /// The decision of each robot step (`N`, non-decreasing).
    pub of_step: &'a [usize],
}

/// The robot steps of a batch, as the skills saw them.
pub struct SkillSteps<'a> {
    /// The skills' observation at each step (`N × skill obs`).
    pub ego: &'a [f64],
    /// The actions taken (`N × action`).
    pub actions: &'a [f64],
    /// Their advantages (`N`).
    pub advantages: &'a [f64],
}

/// The straight-through surrogate under the sampling policy's trust region (see the module
/// docs).
pub struct StraightThroughObjective<'a> {
    manager: &'a CategoricalPolicy,
    skills: &'a GaussianPolicy,
    decisions: Decisions<'a>,
    steps: SkillSteps<'a>,
    temperature: f64,
    /// Threads of the skills' passes.
    threads: usize,
    /// `g_d = x_d − l_d(θ₀)`, the noise of each choice (`D × K`).
    noise: Vec<f64>,
    /// `s_d(θ₀)` (`D × K`).
    relaxed_old: Vec<f64>,
    old_log_lik: Vec<f64>,
    /// The straight-through block of `∇L(θ₀)`: its `θ_manager` part.
    manager_gradient: Vec<f64>,
    trust_region: JointObjective<'a, CategoricalPolicy, GaussianPolicy>,
}

impl<'a> StraightThroughObjective<'a> {
    /// The objective at `old_params` (`θ₀ = [θ_manager | θ_skills]`), the choices' noise drawn
    /// from `rng`, the skills' passes on up to `threads` threads (every number is the same whatever
    /// the count). `manager_objective` (over the decisions and their choices) and
    /// `skills_objective` (over the robot steps at their one-hot latents) are the same batch's
    /// at `θ₀`: the trust region is theirs, and the skills' gradient.
    ///
    /// One pass of the manager and one of the skills at `θ₀` give the old log-likelihoods and
    /// the straight-through block of the gradient.
    ///
    /// # Panics
    /// If the shapes disagree, or the temperature is not positive and finite.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        manager: &'a CategoricalPolicy,
        skills: &'a GaussianPolicy,
        old_params: &[f64],
        decisions: Decisions<'a>,
        steps: SkillSteps<'a>,
        temperature: f64,
        threads: usize,
        rng: &mut Rng,
        manager_objective: Objective<'a, CategoricalPolicy>,
        skills_objective: Objective<'a, GaussianPolicy>,
    ) -> Self {
        assert!(temperature > 0.0 && temperature.is_finite(), "the Gumbel-softmax temperature must be > 0");
        let (k, n) = (manager.choices(), steps.advantages.len());
        assert_eq!(skills.spec().latent_dim, k, "one skill latent per manager choice");
        assert_eq!(decisions.of_step.len(), n, "a decision for every robot step");
        assert_eq!(decisions.obs.len(), decisions.choices.len() * manager.input_dim(), "decision rows");
        assert!(decisions.of_step.iter().all(|&d| d < decisions.choices.len()), "steps of known decisions");
        assert_eq!(manager_objective.param_count(), manager.param_count(), "θ = [θ_manager | θ_skills]");
        // The loss weighs the manager 0 and the skills 1: its gradient is then the skills'
        // surrogate gradient in θ_skills (this surrogate's, at one-hot latents) and 0 in
        // θ_manager, where the straight-through block goes.
        let weights = JointWeights { loss: [0.0, 1.0], kl: [1.0, 1.0] };
        let trust_region = JointObjective::new(manager_objective, skills_objective, weights);
        let manager_params = &old_params[..manager.param_count()];
        let mut manager_cache = ManagerCache::default();
        let logits = manager_forward(manager, manager_params, decisions.obs, &mut manager_cache);
        let mut noise = vec![0.0; logits.len()];
        for (d, &choice) in decisions.choices.iter().enumerate() {
            let (l, x) = (&logits[d * k..(d + 1) * k], &mut noise[d * k..(d + 1) * k]);
            perturbed_given_choice(l, choice, rng, x);
            for (x, l) in x.iter_mut().zip(l) {
                *x -= l;
            }
        }
        let mut obj = StraightThroughObjective {
            manager,
            skills,
            decisions,
            steps,
            temperature,
            threads: threads.max(1),
            relaxed_old: Vec::new(),
            noise,
            old_log_lik: Vec::with_capacity(n),
            manager_gradient: Vec::new(),
            trust_region,
        };
        // s_d(θ₀) as `relax` computes it at any θ, so that `loss(θ₀)` runs the skills at the
        // latents of the old pass.
        obj.relaxed_old = obj.relax(logits);
        let d_logits = obj.old_pass(old_params);
        let mut grad = vec![0.0; manager.param_count()];
        let net = manager.net();
        net.vjp(
            manager_params,
            Input::Dense(obj.decisions.obs),
            &manager_cache,
            &d_logits,
            &mut grad,
            &mut Default::default(),
        );
        obj.manager_gradient = grad;
        obj
    }

    /// Length of `θ_manager`.
    fn split(&self) -> usize {
        self.manager.param_count()
    }

    /// `s_d` of every decision (`D × K`) from its logits `l_d`.
    fn relax(&self, mut logits: Vec<f64>) -> Vec<f64> {
        let k = self.manager.choices();
        for (x, g) in logits.iter_mut().zip(&self.noise) {
            *x += g;
        }
        let mut soft = vec![0.0; logits.len()];
        for (x, s) in logits.chunks_exact(k).zip(soft.chunks_exact_mut(k)) {
            relaxed(x, self.temperature, s);
        }
        soft
    }

    /// `z_d` of every decision (`D × K`) under the relaxation `soft`.
    fn latents(&self, soft: &[f64]) -> Vec<f64> {
        let k = self.manager.choices();
        let mut z = vec![0.0; soft.len()];
        for (d, &choice) in self.decisions.choices.iter().enumerate() {
            for j in 0..k {
                let one_hot = if j == choice { 1.0 } else { 0.0 };
                z[d * k + j] = one_hot + soft[d * k + j] - self.relaxed_old[d * k + j];
            }
        }
        z
    }

    /// Runs the skills at `params` over the robot steps under the latents `z`, in chunks of
    /// [`CHUNK_ROWS`] rows, up to `threads` chunks at a time: `work` takes each chunk's pass on a
    /// thread of its own, and `visit` its result on this one, in chunk order. So every sum over
    /// rows is taken in row order whatever the thread count, and no dense input of the whole
    /// batch is ever held.
    fn for_each_chunk<R: Send>(
        &self,
        params: &[f64],
        z: &[f64],
        work: impl Fn(Range<usize>, &ChunkPass) -> R + Sync,
        mut visit: impl FnMut(Range<usize>, R),
    ) {
        let n = self.steps.advantages.len();
        let skill_params = &params[self.split()..];
        let extra = self.skills.extra(skill_params);
        let starts: Vec<usize> = (0..n).step_by(CHUNK_ROWS).collect();
        let rows_from = |start: usize| start..(start + CHUNK_ROWS).min(n);
        let mut passes: Vec<ChunkPass> =
            (0..self.threads.min(starts.len()).max(1)).map(|_| ChunkPass::default()).collect();
        let run = |rows: Range<usize>, pass: &mut ChunkPass| {
            self.chunk_pass(skill_params, &extra, z, rows.clone(), pass);
            work(rows, pass)
        };
        for wave in starts.chunks(passes.len()) {
            let results: Vec<R> = if let [start] = wave {
                vec![run(rows_from(*start), &mut passes[0])]
            } else {
                let run = &run;
                std::thread::scope(|scope| {
                    let handles: Vec<_> = wave
                        .iter()
                        .zip(passes.iter_mut())
                        .map(|(&start, pass)| scope.spawn(move || run(rows_from(start), pass)))
                        .collect();
                    handles.into_iter().map(|h| h.join().expect("straight-through worker panicked")).collect()
                })
            };
            for (&start, result) in wave.iter().zip(results) {
                visit(rows_from(start), result);
            }
        }
    }

    /// The skills' pass over `rows` at `skill_params` (with their `extra` parameters) under the
    /// latents `z`, into `pass`.
    fn chunk_pass(&self, skill_params: &[f64], extra: &[f64], z: &[f64], rows: Range<usize>, pass: &mut ChunkPass) {
        let (k, d, w) = (self.manager.choices(), self.skills.spec().obs_dim, self.skills.mlp().input_dim());
        let (net, ad) = (&skill_params[..self.skills.mlp().param_count()], self.skills.spec().action_dim);
        pass.inputs.resize(rows.len() * w, 0.0);
        for (s, row) in rows.clone().zip(pass.inputs.chunks_exact_mut(w)) {
            let dec = self.decisions.of_step[s];
            let ego = &self.steps.ego[s * d..(s + 1) * d];
            self.skills.build_input_with_latent_vector(ego, &z[dec * k..(dec + 1) * k], row);
        }
        self.skills.mlp().forward(net, Input::Dense(&pass.inputs), rows.len(), &mut pass.cache);
        pass.log_lik.clear();
        for (r, s) in rows.enumerate() {
            let mean = &pass.cache.output()[r * ad..(r + 1) * ad];
            let ll = self.skills.log_likelihood(mean, extra, &self.steps.actions[s * ad..(s + 1) * ad]);
            pass.log_lik.push(ll);
        }
    }

    /// `L(θ)`.
    pub fn loss(&self, params: &[f64]) -> f64 {
        let mut cache = ManagerCache::default();
        let logits = manager_forward(self.manager, &params[..self.split()], self.decisions.obs, &mut cache);
        let z = self.latents(&self.relax(logits));
        let (adv, old) = (self.steps.advantages, &self.old_log_lik);
        let mut total = 0.0;
        self.for_each_chunk(
            params,
            &z,
            |rows, pass| rows.zip(&pass.log_lik).map(|(s, l)| (l - old[s]).exp() * adv[s]).collect::<Vec<f64>>(),
            |_, terms| {
                for t in terms {
                    total += t;
                }
            },
        );
        -total / adv.len() as f64
    }

    /// The skills' pass at `θ₀`: keeps the old log-likelihoods and returns `∂L/∂l_d(θ₀)` of
    /// every decision (`D × K`), the straight-through cotangent of the manager's logits.
    fn old_pass(&mut self, old_params: &[f64]) -> Vec<f64> {
        let (k, d) = (self.manager.choices(), self.skills.spec().obs_dim);
        let (mlp, ad, n) = (self.skills.mlp(), self.skills.spec().action_dim, self.steps.advantages.len());
        let skill_params = &old_params[self.split()..];
        let (w, net, extra) = (mlp.input_dim(), &skill_params[..mlp.param_count()], self.skills.extra(skill_params));
        // Per chunk, on its thread: ∂L/∂μ_s, then ∂L/∂x_s through the skills' network. Here, in
        // row order: ∂L/∂z_d summed over the decision's steps.
        let mut d_z = vec![0.0; self.relaxed_old.len()];
        let mut old_log_lik = std::mem::take(&mut self.old_log_lik);
        let z = self.latents(&self.relaxed_old);
        self.for_each_chunk(
            old_params,
            &z,
            |rows, pass| {
                let mut d_mean = vec![0.0; rows.len() * ad];
                let mut unused_extra = vec![0.0; self.skills.extra_count()];
                for (r, s) in rows.clone().enumerate() {
                    self.skills.surrogate_grad(
                        &pass.cache.output()[r * ad..(r + 1) * ad],
                        &extra,
                        &self.steps.actions[s * ad..(s + 1) * ad],
                        self.steps.advantages[s],
                        n as f64,
                        &mut d_mean[r * ad..(r + 1) * ad],
                        &mut unused_extra,
                    );
                }
                let mut d_input = vec![0.0; rows.len() * w];
                mlp.input_vjp(net, &pass.cache, &d_mean, &mut d_input, &mut MlpScratch::default());
                (pass.log_lik.clone(), d_input)
            },
            |rows, (log_lik, d_input)| {
                old_log_lik.extend_from_slice(&log_lik);
                for (r, s) in rows.enumerate() {
                    let (dec, ego) = (self.decisions.of_step[s], &self.steps.ego[s * d..(s + 1) * d]);
                    let d_z = &mut d_z[dec * k..(dec + 1) * k];
                    self.skills.add_latent_cotangent(ego, &d_input[r * w..(r + 1) * w], d_z);
                }
            },
        );
        self.old_log_lik = old_log_lik;
        // ∂L/∂l_d through the relaxation.
        let mut d_logits = vec![0.0; d_z.len()];
        for ((s, g), out) in self.relaxed_old.chunks_exact(k).zip(d_z.chunks_exact(k)).zip(d_logits.chunks_exact_mut(k))
        {
            add_relaxed_vjp(s, self.temperature, g, out);
        }
        d_logits
    }
}

/// One chunk of the skills' pass under the latents at some `θ`: its input rows, the network's
/// pass and each row's log-likelihood.
#[derive(Default)]
struct ChunkPass {
    inputs: Vec<f64>,
    cache: MlpCache,
    log_lik: Vec<f64>,
}

/// The manager network's forward cache.
type ManagerCache = <<CategoricalPolicy as DiffPolicy>::Net as Network>::Cache;

/// The manager's logits at every decision (`D × K`), its pass kept in `cache`.
fn manager_forward(manager: &CategoricalPolicy, params: &[f64], obs: &[f64], cache: &mut ManagerCache) -> Vec<f64> {
    let rows = obs.len() / manager.input_dim();
    manager.net().forward(params, Input::Dense(obs), rows, cache);
    <CategoricalPolicy as DiffPolicy>::Net::output(cache).to_vec()
}

impl TrustRegionObjective for StraightThroughObjective<'_> {
    fn old_loss(&self) -> f64 {
        // z(θ₀) is the one-hot of each choice, so every ratio is exp(0) = 1.
        let adv = self.steps.advantages;
        let ratio = |l: f64| if l.is_finite() { 1.0 } else { f64::NAN };
        -self.old_log_lik.iter().zip(adv).map(|(l, a)| ratio(*l) * a).sum::<f64>() / adv.len() as f64
    }

    fn gradient(&mut self) -> Vec<f64> {
        let mut g = self.trust_region.gradient();
        let split = self.split();
        g[..split].copy_from_slice(&self.manager_gradient);
        g
    }

    fn fisher_vector_product(&mut self, v: &[f64], damping: f64, out: &mut [f64]) {
        self.trust_region.fisher_vector_product(v, damping, out);
    }

    fn loss_and_kl(&mut self, params: &[f64]) -> (f64, f64) {
        (self.loss(params), self.trust_region.loss_and_kl(params).1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trpo::{TrpoConfig, trpo_step};
    use crate::update_split::UpdateSplit;
    use snn4hrl_nn::{LatentIntegration, PolicySpec, SparseRows};

    /// A batch of `decisions` decisions of `t` robot steps each, over a manager of 3 choices and
    /// an SNN of 3 latents.
    struct Batch {
        manager: CategoricalPolicy,
        skills: GaussianPolicy,
        params: Vec<f64>,
        decision_obs: Vec<f64>,
        choices: Vec<usize>,
        one_hot: Vec<f64>,
        decision_adv: Vec<f64>,
        of_step: Vec<usize>,
        ego: Vec<f64>,
        step_inputs: SparseRows,
        actions: Vec<f64>,
        advantages: Vec<f64>,
    }

    fn batch(integration: LatentIntegration, decisions: usize, t: usize) -> Batch {
        let manager = CategoricalPolicy::new(4, &[5], 3);
        let skills = GaussianPolicy::new(PolicySpec {
            obs_dim: 3,
            action_dim: 2,
            hidden: vec![5, 4],
            latent_dim: 3,
            integration,
        });
        let mut rng = Rng::new(21);
        let mut params = manager.init_params(&mut rng);
        params.extend(skills.init_params(&mut rng));
        for p in params.iter_mut() {
            *p += 0.3 * rng.normal();
        }
        let decision_obs: Vec<f64> = (0..decisions * 4).map(|_| rng.normal()).collect();
        let choices: Vec<usize> = (0..decisions).map(|_| rng.below(3)).collect();
        let one_hot = choices.iter().flat_map(|&c| (0..3).map(move |j| if j == c { 1.0 } else { 0.0 })).collect();
        let of_step: Vec<usize> = (0..decisions).flat_map(|d| std::iter::repeat_n(d, t)).collect();
        let latents: Vec<usize> = of_step.iter().map(|&d| choices[d]).collect();
        let n = decisions * t;
        let ego: Vec<f64> = (0..n * 3).map(|_| rng.normal()).collect();
        let mut step_inputs = SparseRows::default();
        skills.build_sparse_inputs(&ego, &latents, &mut step_inputs);
        let actions: Vec<f64> = (0..n * 2).map(|_| rng.normal()).collect();
        let advantages: Vec<f64> = (0..n).map(|s| actions[s * 2] + 0.1 * rng.normal()).collect();
        let decision_adv = (0..decisions).map(|d| advantages[d * t]).collect();
        Batch {
            manager,
            skills,
            params,
            decision_obs,
            choices,
            one_hot,
            decision_adv,
            of_step,
            ego,
            step_inputs,
            actions,
            advantages,
        }
    }

    fn objective(b: &Batch, temperature: f64) -> StraightThroughObjective<'_> {
        objective_on(b, temperature, 1)
    }

    fn objective_on(b: &Batch, temperature: f64, threads: usize) -> StraightThroughObjective<'_> {
        let split = b.manager.param_count();
        let manager_objective = Objective::new(
            &b.manager,
            &b.params[..split],
            Input::Dense(&b.decision_obs),
            &b.one_hot,
            &b.decision_adv,
            1,
        );
        let skills_objective =
            Objective::new(&b.skills, &b.params[split..], b.step_inputs.view(), &b.actions, &b.advantages, threads);
        StraightThroughObjective::new(
            &b.manager,
            &b.skills,
            &b.params,
            Decisions { obs: &b.decision_obs, choices: &b.choices, of_step: &b.of_step },
            SkillSteps { ego: &b.ego, actions: &b.actions, advantages: &b.advantages },
            temperature,
            threads,
            &mut Rng::new(8),
            manager_objective,
            skills_objective,
        )
    }

    fn dot(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    }

    #[test]
    fn the_gradient_is_the_surrogates_by_finite_differences_in_both_blocks() {
        // The last case spans two chunks of rows.
        for (integration, tau, decisions) in [
            (LatentIntegration::Bilinear, 0.5, 12),
            (LatentIntegration::Concat, 1.0, 12),
            (LatentIntegration::Bilinear, 1.0, 450),
        ] {
            let b = batch(integration, decisions, 5);
            assert_eq!(b.advantages.len() > CHUNK_ROWS, decisions == 450);
            let mut obj = objective(&b, tau);
            assert_eq!(obj.old_loss(), obj.loss(&b.params), "{integration}");
            let g = obj.gradient();
            let split = b.manager.param_count();
            assert!(g[..split].iter().any(|x| *x != 0.0), "{integration}: the manager has a gradient");
            let mut rng = Rng::new(3);
            let eps = 1e-5;
            for block in [0..split, split..b.params.len(), 0..b.params.len()] {
                let mut v = vec![0.0; b.params.len()];
                for i in block.clone() {
                    v[i] = rng.normal();
                }
                let at = |sign: f64| -> Vec<f64> { b.params.iter().zip(&v).map(|(p, d)| p + sign * eps * d).collect() };
                let fd = (obj.loss(&at(1.0)) - obj.loss(&at(-1.0))) / (2.0 * eps);
                let want = dot(&g, &v);
                assert!((fd - want).abs() < 1e-8 * want.abs().max(1.0), "{integration} {block:?}: fd {fd} vs {want}");
            }
        }
    }

    #[test]
    fn the_thread_count_changes_no_number() {
        // 1,400 decisions of 5 steps: 7,000 rows, four chunks (a last one of 856 rows).
        let b = batch(LatentIntegration::Bilinear, 1400, 5);
        assert_eq!(b.advantages.len().div_ceil(CHUNK_ROWS), 4);
        let mut one = objective_on(&b, 0.7, 1);
        let (g, old_loss) = (one.gradient(), one.old_loss());
        let mut rng = Rng::new(5);
        let moved: Vec<f64> = b.params.iter().map(|p| p + 0.01 * rng.normal()).collect();
        let (loss, kl) = one.loss_and_kl(&moved);
        for threads in [2, 3, 8] {
            let mut many = objective_on(&b, 0.7, threads);
            assert_eq!(many.gradient(), g, "{threads} threads: gradient");
            assert_eq!(many.old_loss(), old_loss, "{threads} threads: old loss");
            assert_eq!(many.loss_and_kl(&moved), (loss, kl), "{threads} threads: loss and KL");
        }
    }

    #[test]
    fn with_the_manager_held_the_surrogate_and_trust_region_are_the_skills_own() {
        let b = batch(LatentIntegration::Bilinear, 10, 4);
        let split = b.manager.param_count();
        let mut obj = objective(&b, 1.0);
        let mut skills =
            Objective::new(&b.skills, &b.params[split..], b.step_inputs.view(), &b.actions, &b.advantages, 1);
        let mut manager = Objective::new(
            &b.manager,
            &b.params[..split],
            Input::Dense(&b.decision_obs),
            &b.one_hot,
            &b.decision_adv,
            1,
        );
        let g_skills = skills.gradient();
        let mut moved = b.params.clone();
        for (p, g) in moved[split..].iter_mut().zip(&g_skills) {
            *p -= 0.05 * g;
        }
        // The latents stay the choices' one-hots, so the loss is the skills' surrogate.
        let (loss, kl) = obj.loss_and_kl(&moved);
        let (skills_loss, skills_kl) = skills.loss_and_kl(&moved[split..]);
        assert!((loss - skills_loss).abs() < 1e-12, "{loss} vs {skills_loss}");
        assert!((kl - skills_kl).abs() < 1e-15, "{kl} vs {skills_kl}");
        // The KL is the manager's categorical one plus the skills'.
        let mut both = moved.clone();
        for p in both[..split].iter_mut() {
            *p += 0.01;
        }
        let kl = obj.loss_and_kl(&both).1;
        let want = manager.loss_and_kl(&both[..split]).1 + skills_kl;
        assert!((kl - want).abs() < 1e-15, "{kl} vs {want}");
    }

    #[test]
    fn the_manager_learns_which_latent_makes_the_good_actions_likelier() {
        // Skills over [o, z] (concat, one observation): μ = 2 tanh(z₀ − z₁), so latent 0 moves
        // forward and latent 1 backward. Every decision chose latent 1, and an action is better
        // the further forward it is (Â = a − μ). The mean advantage of each choice is 0, so
        // a score-function manager has nothing to learn; the straight-through one learns to
        // prefer latent 0.
        let (decisions, t) = (40, 5);
        let manager = CategoricalPolicy::new(2, &[4], 3);
        let skills = GaussianPolicy::new(PolicySpec {
            obs_dim: 1,
            action_dim: 1,
            hidden: vec![2],
            latent_dim: 3,
            integration: LatentIntegration::Concat,
        });
        let mut rng = Rng::new(4);
        let mut params = manager.init_params(&mut rng);
        let split = params.len();
        // Layer 0: W (4 × 2) rows o, z₀, z₁, z₂; b (2). Layer 1: W (2 × 1), b (1). log σ (1).
        let mut skill_params = vec![0.0; skills.param_count()];
        skill_params[2] = 1.0; // z₀ → unit 0
        skill_params[4] = -1.0; // z₁ → unit 0
        skill_params[10] = 2.0; // unit 0 → μ
        params.extend(&skill_params);
        let decision_obs: Vec<f64> = (0..decisions * 2).map(|_| rng.normal()).collect();
        let choices = vec![1; decisions];
        let one_hot: Vec<f64> = (0..decisions).flat_map(|_| [0.0, 1.0, 0.0]).collect();
        let of_step: Vec<usize> = (0..decisions).flat_map(|d| std::iter::repeat_n(d, t)).collect();
        let n = decisions * t;
        let ego: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mu = 2.0 * (-1.0f64).tanh();
        let actions: Vec<f64> = (0..n).map(|_| mu + rng.normal()).collect();
        let advantages: Vec<f64> = actions.iter().map(|a| a - mu).collect();
        let decision_adv = vec![0.0; decisions];
        let mut step_inputs = SparseRows::default();
        skills.build_sparse_inputs(&ego, &vec![1; n], &mut step_inputs);
        let manager_objective =
            Objective::new(&manager, &params[..split], Input::Dense(&decision_obs), &one_hot, &decision_adv, 1);
        let skills_objective = Objective::new(&skills, &params[split..], step_inputs.view(), &actions, &advantages, 1);
        let mut obj = StraightThroughObjective::new(
            &manager,
            &skills,
            &params,
            Decisions { obs: &decision_obs, choices: &choices, of_step: &of_step },
            SkillSteps { ego: &ego, actions: &actions, advantages: &advantages },
            1.0,
            1,
            &mut Rng::new(9),
            manager_objective,
            skills_objective,
        );
        let old = params.clone();
        let stats = trpo_step(&mut obj, &mut params, &TrpoConfig::default(), &mut UpdateSplit::default());
        assert!(stats.accepted, "{stats:?}");
        let p_forward = |theta: &[f64], choice: usize| {
            let logits = manager_forward(&manager, &theta[..split], &decision_obs, &mut ManagerCache::default());
            let mut total = 0.0;
            for l in logits.chunks_exact(3) {
                let mut lp = [0.0; 3];
                snn4hrl_nn::log_softmax(l, &mut lp);
                total += lp[choice].exp();
            }
            total / decisions as f64
        };
        // The descent direction raises latent 0's logit bias and lowers latent 1's.
        let g = obj.gradient();
        let bias = split - 3;
        assert!(g[bias] < 0.0 && g[bias + 1] > 0.0, "∂L/∂b = {:?}", &g[bias..split]);
        let (before, after) = (p_forward(&old, 0), p_forward(&params, 0));
        let (kept_before, kept_after) = (p_forward(&old, 1), p_forward(&params, 1));
        assert!(after > before + 0.01, "P(latent 0) {before} → {after}");
        assert!(kept_after < kept_before - 0.01, "P(latent 1) {kept_before} → {kept_after}");
    }
}
