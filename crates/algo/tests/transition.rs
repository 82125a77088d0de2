//! Transition policies between skills: in a hierarchy they drive the first robot steps after a
//! switch (and nothing else), and in the switch practice TRPO teaches one to keep the robot up.

use std::sync::Arc;

use snn4hrl_algo::hierarchy::{HierarchicalEnv, SkillSet, SwitchTime};
use snn4hrl_algo::sampler::BatchCount;
use snn4hrl_algo::switch_practice::SwitchPractice;
use snn4hrl_algo::transition::Transition;
use snn4hrl_algo::{MiPosterior, Trainer, TrainerConfig, TrpoConfig};
use snn4hrl_core::{Env, Rng, Step};
use snn4hrl_nn::{GaussianPolicy, LatentIntegration, PolicySpec};

/// A point on a line that moves by its action; observation `[x, 0]` and, as a task's sensor, a
/// third number 7. It falls (the episode ends) once |x| > `edge`. Reward 1 per step it stands.
struct Line {
    x: f64,
    edge: f64,
    last_action: f64,
}

impl Env for Line {
    fn obs_dim(&self) -> usize {
        3
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, _rng: &mut Rng, obs: &mut [f64]) {
        (self.x, self.last_action) = (0.0, 0.0);
        obs.copy_from_slice(&[0.0, 0.0, 7.0]);
    }
    fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Step {
        self.x += a[0];
        self.last_action = a[0];
        obs.copy_from_slice(&[self.x, 0.0, 7.0]);
        Step { reward: 1.0, done: self.x.abs() > self.edge, com: [self.x, 0.0] }
    }
    fn com(&self) -> [f64; 2] {
        [self.x, 0.0]
    }
}

/// The line without the sensor: the robot's own observation, as the pre-training task's.
struct BareLine(Line);

impl Env for BareLine {
    fn obs_dim(&self) -> usize {
        2
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        let mut full = [0.0; 3];
        self.0.reset(rng, &mut full);
        obs.copy_from_slice(&full[..2]);
    }
    fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Step {
        let mut full = [0.0; 3];
        let s = self.0.step(a, &mut full);
        obs.copy_from_slice(&full[..2]);
        s
    }
    fn com(&self) -> [f64; 2] {
        self.0.com()
    }
}

fn flat(obs_dim: usize, hidden: usize) -> GaussianPolicy {
    GaussianPolicy::new(PolicySpec {
        obs_dim,
        action_dim: 1,
        hidden: vec![hidden],
        latent_dim: 0,
        integration: LatentIntegration::None,
    })
}

/// A flat policy over `obs_dim` numbers whose action is `push` (σ = 10⁻⁶).
fn pushing(obs_dim: usize, push: f64) -> (GaussianPolicy, Vec<f64>) {
    let policy = flat(obs_dim, 3);
    let mut params = vec![0.0; policy.param_count()];
    policy.mlp().output_bias_mut(&mut params)[0] = push;
    *params.last_mut().unwrap() = -20.0;
    (policy, params)
}

fn skills(pushes: &[f64]) -> Arc<SkillSet> {
    Arc::new(SkillSet::Multi(pushes.iter().map(|&p| pushing(2, p)).collect()))
}

/// A transition of `steps` robot steps between 2 skills that pushes at `push`.
fn transition(push: f64, steps: usize) -> Arc<Transition> {
    let (policy, params) = pushing(4, push);
    Arc::new(Transition::new(policy, params, steps, 2, 2).unwrap())
}

fn hierarchy(with: Option<Arc<Transition>>) -> HierarchicalEnv<Line> {
    let h = HierarchicalEnv::new(
        Line { x: 0.0, edge: 1e9, last_action: 0.0 },
        2,
        skills(&[-1.0, 1.0]),
        SwitchTime::Fixed(5),
    )
    .unwrap();
    match with {
        Some(t) => h.with_transition(t).unwrap(),
        None => h,
    }
}

#[test]
fn a_transition_drives_the_first_steps_after_a_switch_and_only_then() {
    let mut h = hierarchy(Some(transition(10.0, 2)));
    let mut obs = [0.0; 3];
    h.reset(&mut Rng::new(1), &mut obs);
    let x = |obs: &[f64]| obs[0];
    // The path's first decision is no switch: skill 1 alone, 5 × +1.
    h.step(&[0.0, 1.0], &mut obs);
    assert!((x(&obs) - 5.0).abs() < 1e-3, "{obs:?}");
    // Keeping skill 1 is no switch either.
    h.step(&[0.0, 1.0], &mut obs);
    assert!((x(&obs) - 10.0).abs() < 1e-3, "{obs:?}");
    // A switch to skill 0: 2 transition steps of +10, then 3 of −1.
    let s = h.step(&[1.0, 0.0], &mut obs);
    assert_eq!((h.last_step_cost(), s.reward), (5, 5.0));
    assert!((x(&obs) - (10.0 + 20.0 - 3.0)).abs() < 1e-3, "{obs:?}");
    assert!((h.inner().last_action + 1.0).abs() < 1e-4, "the chosen skill ends the chunk");
    // A fresh path starts without a transition, whatever ran before the reset.
    h.reset(&mut Rng::new(2), &mut obs);
    h.step(&[1.0, 0.0], &mut obs);
    assert!((x(&obs) + 5.0).abs() < 1e-3, "{obs:?}");
}

#[test]
fn a_hierarchy_without_a_switch_is_bitwise_the_same_with_a_transition() {
    // The transition never acts when the manager keeps one skill, so the skills draw the same
    // noise from the path's stream.
    let (mut with, mut without) = (hierarchy(Some(transition(10.0, 2))), hierarchy(None));
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    with.reset(&mut Rng::new(9), &mut a);
    without.reset(&mut Rng::new(9), &mut b);
    for _ in 0..4 {
        let (sa, sb) = (with.step(&[0.0, 1.0], &mut a), without.step(&[0.0, 1.0], &mut b));
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        assert_eq!(sa, sb);
    }
}

#[test]
fn a_correction_that_starts_at_zero_switches_bitwise_as_the_skills_alone() {
    // A transition that corrects the next skill, its output layer zero and its log-std the
    // skills': the robot runs the skill's mean plus σ ε, the skill's own action, drawn from the
    // same stream, so every switch is bitwise the hierarchy's without a transition.
    let set = skills(&[-1.0, 1.0]);
    let policy = flat(4, 3);
    let mut params = policy.init_params(&mut Rng::new(5));
    policy.mlp().output_layer_mut(&mut params).fill(0.0);
    let m = policy.mlp().param_count();
    params[m..].copy_from_slice(&set.log_std_params());
    assert_eq!(&params[m..], &[-20.0]);
    let correction = |params: Vec<f64>| {
        Arc::new(Transition::new(policy.clone(), params, 2, 2, 2).unwrap().correcting_the_next_skill())
    };
    let (mut with, mut without) = (hierarchy(Some(correction(params.clone()))), hierarchy(None));
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    with.reset(&mut Rng::new(9), &mut a);
    without.reset(&mut Rng::new(9), &mut b);
    for choice in [[0.0, 1.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0], [1.0, 0.0]] {
        let (sa, sb) = (with.step(&choice, &mut a), without.step(&choice, &mut b));
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        assert_eq!(sa, sb);
    }
    // A correction of +10 moves the 2 transition steps by the next skill's −1 plus 10.
    policy.mlp().output_bias_mut(&mut params)[0] = 10.0;
    let mut h = hierarchy(Some(correction(params)));
    let mut obs = [0.0; 3];
    h.reset(&mut Rng::new(1), &mut obs);
    h.step(&[0.0, 1.0], &mut obs);
    h.step(&[1.0, 0.0], &mut obs);
    assert!((obs[0] - (5.0 + 2.0 * 9.0 - 3.0)).abs() < 1e-3, "{obs:?}");
}

#[test]
fn a_transition_for_another_number_of_skills_or_a_learned_termination_is_refused() {
    let (policy, params) = pushing(5, 0.0);
    let three = Arc::new(Transition::new(policy, params, 2, 3, 2).unwrap());
    assert!(hierarchy(None).with_transition(three).is_err());
    let learned = HierarchicalEnv::new(
        Line { x: 0.0, edge: 1e9, last_action: 0.0 },
        2,
        skills(&[-1.0, 1.0]),
        SwitchTime::Learned,
    )
    .unwrap();
    assert!(learned.with_transition(transition(0.0, 2)).is_err());
}

#[test]
fn a_transition_as_long_as_the_decision_is_refused() {
    // T = 5: a transition of 4 robot steps leaves the chosen skill one; one of 5 leaves it none.
    assert!(hierarchy(None).with_transition(transition(0.0, 4)).is_ok());
    let err = hierarchy(None).with_transition(transition(0.0, 5)).err().expect("refused");
    assert_eq!(
        err.to_string(),
        "transition policy: it drives the first 5 robot steps after a switch, so the chosen skill needs a longer decision: T = 5 is not above it"
    );
    let random = |min| {
        HierarchicalEnv::new(
            Line { x: 0.0, edge: 1e9, last_action: 0.0 },
            2,
            skills(&[-1.0, 1.0]),
            SwitchTime::Uniform { min, max: 9, path_length: 100 },
        )
        .unwrap()
    };
    assert!(random(3).with_transition(transition(0.0, 2)).is_ok());
    let err = random(2).with_transition(transition(0.0, 2)).err().expect("refused");
    assert!(err.to_string().ends_with("T_min = 2 is not above it"), "{err}");
}

#[test]
fn trpo_teaches_a_transition_to_keep_the_robot_up_between_skills() {
    // Skills push at −0.3 and +0.5 for the 3 steps after each transition of 2 (T = 5). With two
    // skills the practice alternates them, so x drifts by +0.6 every 10 robot steps, and the
    // robot falls past |x| = 3. The fresh transition's σ = 1 makes it fall sooner still; one
    // that pushes at about −0.15 with little noise keeps it up for the whole path of 200.
    let envs = (0..2)
        .map(|_| {
            SwitchPractice::new(BareLine(Line { x: 0.0, edge: 3.0, last_action: 0.0 }), skills(&[-0.3, 0.5]), 5, 2, 200)
                .unwrap()
        })
        .collect::<Vec<_>>();
    assert_eq!(envs[0].obs_dim(), 4);
    let config = TrainerConfig {
        seed: 4,
        batch_size: 4000,
        max_path_length: 200,
        batch_count: BatchCount::RobotSteps { path_length: 200 },
        discount: 0.99,
        gae_lambda: 1.0,
        trpo: TrpoConfig { max_kl: 0.05, ..TrpoConfig::default() },
        mi_bonus_coef: 0.0,
        mesh_density: 10.0,
        mi_posterior: MiPosterior::Grid,
        switch_latent_every: 0,
        switch_cost: None,
    };
    let mut t = Trainer::new(flat(4, 16), config, envs);
    let first = t.iterate();
    let mut last = first.clone();
    for _ in 0..25 {
        last = t.iterate();
    }
    // The return is the robot steps stood per path (the first stretch's included).
    assert!(first.true_average_return < 120.0, "an untrained transition lets it fall: {}", first.true_average_return);
    assert!(
        last.true_average_return > first.true_average_return + 40.0,
        "{} → {}",
        first.true_average_return,
        last.true_average_return
    );
}
