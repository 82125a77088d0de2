//! Two policies under one trust region: a hierarchy's manager and its skills updated together
//! (issue 26, item 2, skills fine-tuned end to end; HiPPO's joint update).
//!
//! The parameters are `θ = [θ_a | θ_b]`, the first policy's then the second's. Each policy has
//! its own rows (the manager: its decisions; the skills: every robot step), actions and
//! advantages, hence its own [`Objective`]. With loss weights `w_a`, `w_b` and KL weights
//! `k_a`, `k_b`:
//! * `L(θ) = w_a L_a(θ_a) + w_b L_b(θ_b)` and `KL̄(θ) = k_a KL̄_a(θ_a) + k_b KL̄_b(θ_b)`;
//! * `∇L = [w_a ∇L_a | w_b ∇L_b]`, and `F = k_a F_a ⊕ k_b F_b`, block diagonal because the two
//!   parameter sets are disjoint; damping is added once, to the whole `θ`.
//!
//! With the skills' loss weight 1 and the manager's its decisions over the robot steps (`1 / T`
//! for a fixed T), `∇L` at `θ₀` is the surrogate gradient per robot step of the joint policy
//! `π(z, a | s) = π_m(z | s)^[decision] · π_s(a | s, z)`, whose log-likelihood is the sum of
//! the two. Away from `θ₀`, `L` sums the two policies' ratios (HiPPO's decomposition) instead of
//! taking their product. The KL weights say how the one trust region is shared: with both 1,
//! each policy's mean KL is taken over its own rows, the manager's per decision as the paper's
//! manager has it and the skills' per robot step as in pre-training, and the two share `δ`.

use snn4hrl_nn::DiffPolicy;

use crate::objective::Objective;
use crate::trpo::TrustRegionObjective;

/// Two policies' objectives as one (see the module docs).
pub struct JointObjective<'a, P: DiffPolicy, Q: DiffPolicy> {
    first: Objective<'a, P>,
    second: Objective<'a, Q>,
    weights: JointWeights,
}

/// How the two policies' losses and KLs add up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointWeights {
    /// `[w_a, w_b]` of the loss.
    pub loss: [f64; 2],
    /// `[k_a, k_b]` of the KL.
    pub kl: [f64; 2],
}

impl<'a, P: DiffPolicy, Q: DiffPolicy> JointObjective<'a, P, Q> {
    /// `first` over `θ_a` and `second` over `θ_b`, their losses and KLs weighted by `weights`.
    ///
    /// # Panics
    /// If a weight is negative or not finite.
    pub fn new(first: Objective<'a, P>, second: Objective<'a, Q>, weights: JointWeights) -> Self {
        let all = weights.loss.iter().chain(&weights.kl);
        assert!(all.clone().all(|w| w.is_finite() && *w >= 0.0), "joint weights must be finite and ≥ 0");
        JointObjective { first, second, weights }
    }

    /// The two objectives back (their buffers, for the next update).
    pub fn into_parts(self) -> (Objective<'a, P>, Objective<'a, Q>) {
        (self.first, self.second)
    }

    /// Length of `θ_a`: where `θ_b` starts.
    pub fn split(&self) -> usize {
        self.first.param_count()
    }

    /// `∇_θ KL̄(θ)` at any `θ` (to check the Fisher-vector product by finite differences).
    pub fn kl_gradient(&mut self, params: &[f64]) -> Vec<f64> {
        let (a, b) = params.split_at(self.split());
        let mut g = scaled(self.first.kl_gradient(a), self.weights.kl[0]);
        g.extend(scaled(self.second.kl_gradient(b), self.weights.kl[1]));
        g
    }
}

fn scaled(mut v: Vec<f64>, w: f64) -> Vec<f64> {
    for x in &mut v {
        *x *= w;
    }
    v
}

impl<P: DiffPolicy, Q: DiffPolicy> TrustRegionObjective for JointObjective<'_, P, Q> {
    fn old_loss(&self) -> f64 {
        self.weights.loss[0] * self.first.old_loss() + self.weights.loss[1] * self.second.old_loss()
    }

    fn gradient(&mut self) -> Vec<f64> {
        let mut g = scaled(self.first.gradient(), self.weights.loss[0]);
        g.extend(scaled(self.second.gradient(), self.weights.loss[1]));
        g
    }

    fn fisher_vector_product(&mut self, v: &[f64], damping: f64, out: &mut [f64]) {
        let split = self.split();
        let (va, vb) = v.split_at(split);
        let (oa, ob) = out.split_at_mut(split);
        self.first.fisher_vector_product(va, 0.0, oa);
        self.second.fisher_vector_product(vb, 0.0, ob);
        for (o, x) in oa.iter_mut().zip(va) {
            *o = self.weights.kl[0] * *o + damping * x;
        }
        for (o, x) in ob.iter_mut().zip(vb) {
            *o = self.weights.kl[1] * *o + damping * x;
        }
    }

    fn loss_and_kl(&mut self, params: &[f64]) -> (f64, f64) {
        let (a, b) = params.split_at(self.split());
        let ((la, ka), (lb, kb)) = (self.first.loss_and_kl(a), self.second.loss_and_kl(b));
        let ([wa, wb], [va, vb]) = (self.weights.loss, self.weights.kl);
        (wa * la + wb * lb, va * ka + vb * kb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trpo::{TrpoConfig, trpo_step};
    use crate::update_split::UpdateSplit;
    use snn4hrl_core::Rng;
    use snn4hrl_nn::{CategoricalPolicy, GaussianPolicy, Input, LatentIntegration, PolicySpec, SparseRows};

    /// A manager's batch (its decisions) and an SNN's (every robot step, latent = the decision's
    /// choice), with advantages that favour choice 0 and a positive first action.
    struct Hierarchy {
        manager: CategoricalPolicy,
        skills: GaussianPolicy,
        params: Vec<f64>,
        decision_obs: Vec<f64>,
        choices: Vec<f64>,
        decision_adv: Vec<f64>,
        step_inputs: SparseRows,
        actions: Vec<f64>,
        step_adv: Vec<f64>,
    }

    fn hierarchy(decisions: usize, t: usize) -> Hierarchy {
        let manager = CategoricalPolicy::new(4, &[5], 3);
        let skills = GaussianPolicy::new(PolicySpec {
            obs_dim: 3,
            action_dim: 2,
            hidden: vec![5, 4],
            latent_dim: 3,
            integration: LatentIntegration::Bilinear,
        });
        let mut rng = Rng::new(40);
        let mut params = manager.init_params(&mut rng);
        for p in params.iter_mut() {
            *p += 0.3 * rng.normal();
        }
        params.extend(skills.init_params(&mut rng));
        let decision_obs: Vec<f64> = (0..decisions * 4).map(|_| rng.normal()).collect();
        let mut choices = vec![0.0; decisions * 3];
        let mut latents = Vec::new();
        for d in 0..decisions {
            let z = rng.below(3);
            choices[d * 3 + z] = 1.0;
            latents.extend(std::iter::repeat_n(z, t));
        }
        let n = decisions * t;
        let obs: Vec<f64> = (0..n * 3).map(|_| rng.normal()).collect();
        let mut step_inputs = SparseRows::default();
        skills.build_sparse_inputs(&obs, &latents, &mut step_inputs);
        let actions: Vec<f64> = (0..n * 2).map(|_| rng.normal()).collect();
        let decision_adv = (0..decisions).map(|d| choices[d * 3] - 0.3 + 0.1 * rng.normal()).collect();
        let step_adv = (0..n).map(|s| actions[s * 2] + 0.1 * rng.normal()).collect();
        Hierarchy { manager, skills, params, decision_obs, choices, decision_adv, step_inputs, actions, step_adv }
    }

    fn joint<'a>(h: &'a Hierarchy, weights: JointWeights) -> JointObjective<'a, CategoricalPolicy, GaussianPolicy> {
        let split = h.manager.param_count();
        let first = Objective::new(
            &h.manager,
            &h.params[..split],
            Input::Dense(&h.decision_obs),
            &h.choices,
            &h.decision_adv,
            1,
        );
        let second = Objective::new(&h.skills, &h.params[split..], h.step_inputs.view(), &h.actions, &h.step_adv, 2);
        JointObjective::new(first, second, weights)
    }

    fn dot(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    }

    #[test]
    fn the_joint_gradient_and_fisher_product_match_finite_differences() {
        let h = hierarchy(12, 5);
        let mut obj = joint(&h, JointWeights { loss: [0.2, 1.0], kl: [0.7, 1.3] });
        let mut rng = Rng::new(7);
        let v: Vec<f64> = (0..h.params.len()).map(|_| rng.normal()).collect();
        let eps = 1e-5;
        let plus: Vec<f64> = h.params.iter().zip(&v).map(|(a, b)| a + eps * b).collect();
        let minus: Vec<f64> = h.params.iter().zip(&v).map(|(a, b)| a - eps * b).collect();
        let g = obj.gradient();
        let fd = (obj.loss_and_kl(&plus).0 - obj.loss_and_kl(&minus).0) / (2.0 * eps);
        assert!((fd - dot(&g, &v)).abs() < 1e-8, "fd {fd} vs {}", dot(&g, &v));
        let mut fv = vec![0.0; v.len()];
        obj.fisher_vector_product(&v, 0.0, &mut fv);
        let (gp, gm) = (obj.kl_gradient(&plus), obj.kl_gradient(&minus));
        for i in 0..v.len() {
            let fd = (gp[i] - gm[i]) / (2.0 * eps);
            assert!((fd - fv[i]).abs() < 1e-7, "F v[{i}] = {} vs fd {fd}", fv[i]);
        }
        // Damping adds damping·v once over the whole θ.
        let mut damped = vec![0.0; v.len()];
        obj.fisher_vector_product(&v, 0.5, &mut damped);
        assert!(damped.iter().zip(&fv).zip(&v).all(|((d, f), x)| (d - f - 0.5 * x).abs() < 1e-12));
    }

    #[test]
    fn the_joint_is_the_weighted_sum_of_the_two_and_each_block_is_its_policys() {
        let h = hierarchy(10, 4);
        let split = h.manager.param_count();
        let mut obj = joint(&h, JointWeights { loss: [0.25, 1.0], kl: [1.0, 0.5] });
        let mut manager = Objective::new(
            &h.manager,
            &h.params[..split],
            Input::Dense(&h.decision_obs),
            &h.choices,
            &h.decision_adv,
            1,
        );
        let mut skills =
            Objective::new(&h.skills, &h.params[split..], h.step_inputs.view(), &h.actions, &h.step_adv, 1);
        // At θ₀: L = −(w_a mean Â_a + w_b mean Â_b), KL = 0.
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let want = -(0.25 * mean(&h.decision_adv) + mean(&h.step_adv));
        assert!((obj.old_loss() - want).abs() < 1e-14, "{} vs {want}", obj.old_loss());
        assert_eq!(obj.loss_and_kl(&h.params).1, 0.0);
        // The gradient's blocks are the two policies' own, scaled by their weights.
        let g = obj.gradient();
        let (gm, gs) = (manager.gradient(), skills.gradient());
        assert!(g[..split].iter().zip(&gm).all(|(a, b)| (a - 0.25 * b).abs() < 1e-15));
        assert!(g[split..].iter().zip(&gs).all(|(a, b)| (a - b).abs() < 1e-15));
        // Moving only the skills leaves the manager's part of the loss and KL at θ₀'s.
        let mut moved = h.params.clone();
        for (p, d) in moved[split..].iter_mut().zip(&gs) {
            *p -= 0.05 * d;
        }
        let (l, k) = obj.loss_and_kl(&moved);
        let (ls, ks) = skills.loss_and_kl(&moved[split..]);
        assert!((l - (0.25 * manager.old_loss() + ls)).abs() < 1e-14 && (k - 0.5 * ks).abs() < 1e-15);
    }

    #[test]
    fn a_joint_trpo_step_moves_both_policies_inside_the_one_trust_region() {
        let h = hierarchy(60, 10);
        let split = h.manager.param_count();
        let mut obj = joint(&h, JointWeights { loss: [0.1, 1.0], kl: [1.0, 1.0] });
        let mut params = h.params.clone();
        let cfg = TrpoConfig::default();
        let stats = trpo_step(&mut obj, &mut params, &cfg, &mut UpdateSplit::default());
        assert!(stats.accepted && stats.loss_after < stats.loss_before, "{stats:?}");
        assert!(stats.mean_kl <= cfg.max_kl && stats.mean_kl > 0.1 * cfg.max_kl, "{stats:?}");
        assert_ne!(params[..split], h.params[..split], "the manager moved");
        assert_ne!(params[split..], h.params[split..], "the skills moved");
        // Each policy's own surrogate improved: the manager's choice 0 and the skills' positive
        // first action both became likelier.
        let (first, second) = obj.into_parts();
        let (mut manager, mut skills) = (first, second);
        assert!(manager.loss_and_kl(&params[..split]).0 < manager.old_loss());
        assert!(skills.loss_and_kl(&params[split..]).0 < skills.old_loss());
    }
}
