//! A manager and its SNN skills fine-tuned together over robot steps, on a tiny task: when the
//! manager decides, what the skills see, the checks on the pair, that the skills learn what no
//! frozen skill set could, that a straight-through manager learns its choice through the skills,
//! and that the thread count changes nothing.

use snn4hrl_algo::fine_tune::{FineTuneError, FineTunedHierarchy, FineTuner, ManagerGradient};
use snn4hrl_algo::sampler::{BatchCount, PathPolicy};
use snn4hrl_algo::{MiPosterior, TrainerConfig, TrpoConfig};
use snn4hrl_core::{Env, Rng, Step};
use snn4hrl_nn::{CategoricalPolicy, DiffPolicy, GaussianPolicy, LatentIntegration, PolicySpec};

/// Pays the first action component (clamped to [−1, 1]) at every robot step. Observation:
/// `[x, t / 100, 1]`, the robot's own two numbers and a "sensor".
struct Push {
    t: usize,
    x: f64,
}

impl Env for Push {
    fn obs_dim(&self) -> usize {
        3
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        (self.t, self.x) = (0, 0.1 * rng.normal());
        obs.copy_from_slice(&[self.x, 0.0, 1.0]);
    }
    fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Step {
        self.t += 1;
        let push = a[0].clamp(-1.0, 1.0);
        self.x += push;
        obs.copy_from_slice(&[self.x, self.t as f64 / 100.0, 1.0]);
        Step { reward: push, done: false, com: [self.x, 0.0] }
    }
    fn com(&self) -> [f64; 2] {
        [self.x, 0.0]
    }
}

/// An SNN with two latents over 2 inputs whose every weight is 0: each latent's mean action is
/// `mean`, with σ = e^−1.
fn constant_snn(mean: f64) -> (GaussianPolicy, Vec<f64>) {
    let snn = GaussianPolicy::new(PolicySpec {
        obs_dim: 2,
        action_dim: 1,
        hidden: vec![4],
        latent_dim: 2,
        integration: LatentIntegration::Bilinear,
    });
    let mut params = vec![0.0; snn.param_count()];
    let m = snn.net().param_count();
    params[m - 1] = mean;
    params[m] = -1.0;
    (snn, params)
}

fn config(batch_size: usize, max_path_length: usize) -> TrainerConfig {
    TrainerConfig {
        seed: 5,
        batch_size,
        max_path_length,
        batch_count: BatchCount::Steps,
        discount: 0.99,
        gae_lambda: 1.0,
        trpo: TrpoConfig::default(),
        mi_bonus_coef: 0.0,
        mesh_density: 10.0,
        mi_posterior: MiPosterior::Grid,
        switch_latent_every: 0,
        switch_cost: None,
    }
}

fn fine_tuner(mean: f64, workers: usize, switch_time: usize) -> FineTuner<Push> {
    let manager = CategoricalPolicy::new(3, &[6], 2);
    let (snn, skills) = constant_snn(mean);
    let hierarchy = FineTunedHierarchy::new(manager.clone(), snn, 3, switch_time).unwrap();
    let mut params = manager.init_params(&mut Rng::new(1));
    params.extend(skills);
    let workers = (0..workers).map(|_| vec![Push { t: 0, x: 0.0 }, Push { t: 0, x: 0.0 }]).collect();
    FineTuner::with_workers(hierarchy, params, config(400, 40), workers)
}

#[test]
fn the_manager_decides_every_t_robot_steps_and_the_skills_see_the_robots_own_observation() {
    let mut tuner = fine_tuner(0.0, 1, 4);
    let batch = tuner.sample(0);
    assert_eq!((batch.len(), batch.paths.len()), (400, 10));
    for p in &batch.paths {
        for s in p.start..p.end {
            let chunk_start = p.start + (s - p.start) / 4 * 4;
            assert_eq!(batch.latents[s], batch.latents[chunk_start], "the latent holds for T = 4 robot steps");
        }
    }
    // A fresh manager chooses both skills; one whose bias favours skill 1 by e^20 chooses it only.
    assert!(batch.latents.contains(&0) && batch.latents.contains(&1));
    let split = tuner.hierarchy.split();
    tuner.hierarchy.manager().set_output_bias(&mut tuner.params[..split], 1, 20.0);
    assert!(tuner.sample(0).latents.iter().all(|&z| z == 1));
    // The skills act on the robot's own observation: with random weights, the sensor does not
    // change the action, and the robot's coordinates do.
    let mut rng = Rng::new(3);
    let m = tuner.hierarchy.skills().net().param_count();
    for p in &mut tuner.params[split..split + m] {
        *p = rng.normal();
    }
    let actor = tuner.hierarchy.actor(&tuner.params);
    let mut scratch = Default::default();
    let act = |obs: [f64; 3], scratch: &mut _| {
        let mut a = [0.0];
        actor.act(&obs, 1, &mut Rng::new(9), scratch, &mut a);
        a[0]
    };
    assert_eq!(act([0.3, 0.1, 1.0], &mut scratch), act([0.3, 0.1, -50.0], &mut scratch));
    assert_ne!(act([0.3, 0.1, 1.0], &mut scratch), act([0.3, 0.2, 1.0], &mut scratch));
}

#[test]
fn fine_tuned_skills_earn_what_no_frozen_skill_of_the_set_can() {
    // Both latents push at −0.4 on average: over frozen skills a path of 40 robot steps earns
    // about −16 whatever the manager does. Fine-tuned, the skills learn to push forward.
    let mut tuner = fine_tuner(-0.4, 1, 5);
    let first = tuner.iterate();
    assert!((first.true_average_return + 16.0).abs() < 3.0, "{}", first.true_average_return);
    let before = tuner.params.clone();
    let mut last = first.clone();
    for _ in 0..14 {
        last = tuner.iterate();
        assert!(last.trpo.mean_kl <= 0.01 + 1e-12, "{:?}", last.trpo);
    }
    assert!(last.true_average_return > 0.0, "{} → {}", first.true_average_return, last.true_average_return);
    let split = tuner.hierarchy.split();
    assert_ne!(tuner.params[..split], before[..split], "the manager moved");
    assert_ne!(tuner.params[split..], before[split..], "the skills moved");
    assert_eq!(tuner.env_steps, 15 * 400);
}

#[test]
fn the_thread_count_changes_no_number() {
    let (mut one, mut two) = (fine_tuner(-0.2, 1, 3), fine_tuner(-0.2, 2, 3));
    for _ in 0..2 {
        let (a, b) = (one.iterate(), two.iterate());
        assert_eq!((a.true_average_return, a.trpo), (b.true_average_return, b.trpo));
    }
    assert_eq!(one.params, two.params);
}

#[test]
fn a_manager_and_skills_that_do_not_fit_are_refused_with_a_reason() {
    let manager = CategoricalPolicy::new(3, &[6], 2);
    let (snn, _) = constant_snn(0.0);
    let flat = GaussianPolicy::new(PolicySpec {
        obs_dim: 2,
        action_dim: 1,
        hidden: vec![4],
        latent_dim: 0,
        integration: LatentIntegration::None,
    });
    let refused =
        |m: &CategoricalPolicy, s: &GaussianPolicy, obs, t| FineTunedHierarchy::new(m.clone(), s.clone(), obs, t).err();
    assert_eq!(refused(&manager, &flat, 3, 5), Some(FineTuneError::Latents { skills: 0, choices: 2 }));
    let three = CategoricalPolicy::new(3, &[6], 3);
    let e = refused(&three, &snn, 3, 5).unwrap();
    assert_eq!(e.to_string(), "fine-tuning needs an SNN whose 2 latents are the manager's 3 choices");
    assert_eq!(
        refused(&CategoricalPolicy::new(1, &[6], 2), &snn, 1, 5),
        Some(FineTuneError::ObsDim { skills: 2, task: 1 })
    );
    assert_eq!(refused(&manager, &snn, 3, 0), Some(FineTuneError::SwitchTime));
}

/// Pays the first action component (clamped to [−1, 1]) at every robot step, the robot's own
/// observation always `[0, 0]` (the sensor is 1): only the latent tells the skills apart.
struct Still;

impl Env for Still {
    fn obs_dim(&self) -> usize {
        3
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, _rng: &mut Rng, obs: &mut [f64]) {
        obs.copy_from_slice(&[0.0, 0.0, 1.0]);
    }
    fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Step {
        obs.copy_from_slice(&[0.0, 0.0, 1.0]);
        Step { reward: a[0].clamp(-1.0, 1.0), done: false, com: [0.0, 0.0] }
    }
    fn com(&self) -> [f64; 2] {
        [0.0, 0.0]
    }
}

/// A fine-tuner on [`Still`] over an SNN whose latent 0 pushes at +0.4 and latent 1 at −0.4
/// (σ = e^−1), under a manager whose every weight is 0 (it chooses each with probability ½),
/// its gradient taken by `gradient`.
fn opposed_fine_tuner(gradient: ManagerGradient, workers: usize) -> FineTuner<Still> {
    let manager = CategoricalPolicy::new(3, &[6], 2);
    let (snn, mut skills) = constant_snn(0.0);
    // Bilinear input [o (2), z (2), o ⊗ z (4)] → 4 tanh units → 1: W₀ is 8 × 4 row-major.
    skills[2 * 4] = 1.0; // z₀ → unit 0
    skills[3 * 4] = -1.0; // z₁ → unit 0
    skills[36] = 0.4 / 1f64.tanh(); // unit 0 → the action
    let hierarchy = FineTunedHierarchy::new(manager.clone(), snn, 3, 5).unwrap();
    let mut params = vec![0.0; manager.param_count()];
    params.extend(skills);
    let workers = (0..workers).map(|_| vec![Still, Still]).collect();
    FineTuner::with_workers(hierarchy, params, config(400, 40), workers).with_manager_gradient(gradient)
}

#[test]
fn a_straight_through_manager_learns_to_choose_the_skill_that_pays_through_the_skills() {
    let mut tuner = opposed_fine_tuner(ManagerGradient::StraightThrough { temperature: 1.0 }, 1);
    let mut score = opposed_fine_tuner(ManagerGradient::Score, 1);
    // The manager's weights get no gradient while they are all 0 (its hidden layer is 0 and
    // its output weights 0), so its choice is softmax(output bias).
    let forward = |t: &FineTuner<Still>| {
        let split = t.hierarchy.split();
        let b = &t.params[split - 2..split];
        1.0 / (1.0 + (b[1] - b[0]).exp())
    };
    // The sampler is the score-function manager's: the first batch is the same.
    assert_eq!(tuner.sample(0).actions, score.sample(0).actions);
    let mut p = forward(&tuner);
    assert_eq!(p, 0.5);
    for _ in 0..10 {
        let stats = tuner.iterate();
        assert!(stats.trpo.accepted && stats.trpo.mean_kl <= 0.01 + 1e-12, "{:?}", stats.trpo);
        assert!(forward(&tuner) > p, "P(forward skill) {p} → {}", forward(&tuner));
        p = forward(&tuner);
    }
    score.iterate();
    let split = tuner.hierarchy.split();
    assert_ne!(tuner.params[..split], score.params[..split], "the manager's gradient is another");
    assert!(tuner.params[..split - 2].iter().all(|&w| w == 0.0));
    // 0.66 here after 10 iterations.
    assert!(p > 0.62, "P(forward skill) ½ → {p}");
}

#[test]
fn the_thread_count_changes_no_number_of_a_straight_through_manager() {
    let st = ManagerGradient::StraightThrough { temperature: 0.5 };
    let (mut one, mut two) = (opposed_fine_tuner(st, 1), opposed_fine_tuner(st, 2));
    for _ in 0..2 {
        let (a, b) = (one.iterate(), two.iterate());
        assert_eq!((a.true_average_return, a.trpo), (b.true_average_return, b.trpo));
    }
    assert_eq!(one.params, two.params);
}
