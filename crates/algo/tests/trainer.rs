//! The training loop on a tiny, MuJoCo-free environment: it learns, it is bitwise identical for
//! any thread count, and a non-finite reward rejects the update and keeps the parameters.

use snn4hrl_algo::sampler::BatchCount;
use snn4hrl_algo::{MiPosterior, Trainer, TrainerConfig, TrpoConfig};
use snn4hrl_core::{Env, Rng, Step};
use snn4hrl_nn::{GaussianPolicy, LatentIntegration, PolicySpec};

/// A point in the plane moved by `0.1 · clip(a, −1, 1)`; reward `−‖x − goal‖`. Optionally the
/// `poison_at`-th call to `step` (counted over the env's life) returns a NaN reward.
struct PointEnv {
    x: [f64; 2],
    calls: usize,
    poison_at: Option<usize>,
}

impl Env for PointEnv {
    fn obs_dim(&self) -> usize {
        2
    }
    fn action_dim(&self) -> usize {
        2
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        self.x = [0.1 * rng.normal(), 0.1 * rng.normal()];
        obs.copy_from_slice(&self.x);
    }
    fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Step {
        for i in 0..2 {
            self.x[i] += 0.1 * a[i].clamp(-1.0, 1.0);
        }
        obs.copy_from_slice(&self.x);
        self.calls += 1;
        let d = ((self.x[0] - 1.0).powi(2) + (self.x[1] - 0.5).powi(2)).sqrt();
        let reward = if Some(self.calls) == self.poison_at { f64::NAN } else { -d };
        Step { reward, done: false, com: self.x }
    }
    fn com(&self) -> [f64; 2] {
        self.x
    }
}

fn trainer(threads: usize, poison_at: Option<usize>) -> Trainer<PointEnv> {
    let policy = GaussianPolicy::new(PolicySpec {
        obs_dim: 2,
        action_dim: 2,
        hidden: vec![16, 16],
        latent_dim: 3,
        integration: LatentIntegration::Bilinear,
    });
    let config = TrainerConfig {
        seed: 5,
        batch_size: 2000,
        max_path_length: 40,
        batch_count: BatchCount::Steps,
        discount: 0.99,
        gae_lambda: 1.0,
        trpo: TrpoConfig::default(),
        mi_bonus_coef: 0.01,
        mesh_density: 10.0,
        mi_posterior: MiPosterior::Grid,
        switch_latent_every: 0,
        switch_cost: None,
    };
    let envs = (0..threads).map(|_| PointEnv { x: [0.0; 2], calls: 0, poison_at }).collect();
    Trainer::new(policy, config, envs)
}

#[test]
fn learns_to_approach_the_goal() {
    let mut t = trainer(2, None);
    let first = t.iterate().true_average_return;
    let mut last = first;
    for _ in 0..14 {
        last = t.iterate().true_average_return;
    }
    // Start: ≈ −40·1.1 per path. Moving at 0.1/step straight to the goal is worth ≈ −25.
    assert!(last > first + 5.0, "return {first} → {last}");
}

#[test]
fn bitwise_identical_for_any_thread_count() {
    let (mut a, mut b) = (trainer(1, None), trainer(3, None));
    for _ in 0..3 {
        let (sa, sb) = (a.iterate(), b.iterate());
        assert_eq!(sa.true_average_return.to_bits(), sb.true_average_return.to_bits());
        assert_eq!(sa.trpo, sb.trpo);
        assert_eq!(sa.mutual_information.to_bits(), sb.mutual_information.to_bits());
    }
    assert_eq!(a.params, b.params);
    assert_eq!(a.baseline, b.baseline);
}

#[test]
fn nonfinite_reward_rejects_the_update_and_keeps_parameters() {
    // One thread, 2000 steps per iteration: call 2500 falls in iteration 1.
    let mut t = trainer(1, Some(2500));
    let s0 = t.iterate();
    assert!(s0.trpo.accepted && !s0.nonfinite);
    let (params, baseline) = (t.params.clone(), t.baseline.clone());
    let s1 = t.iterate();
    assert!(s1.nonfinite && !s1.trpo.accepted, "{s1:?}");
    assert_eq!(s1.nonfinite_updates, 1);
    assert_eq!(t.params, params, "parameters kept");
    assert_eq!(t.baseline, baseline, "baseline kept");
    let s2 = t.iterate();
    assert!(!s2.nonfinite && s2.trpo.accepted);
    assert_eq!(s2.nonfinite_updates, 1);
    assert!(t.params.iter().all(|p| p.is_finite()));
}
