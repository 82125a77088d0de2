//! The hierarchy wrapper on a tiny counting environment: chunking, reward sums, early
//! termination inside a chunk, sensing once per chunk, a window of past observations, which skill runs, the checks on skill sets, and a manager
//! trained by TRPO over it; a random switch time; a learned termination and its cost per switch.

use std::sync::Arc;

use snn4hrl_algo::hierarchy::{HierarchicalEnv, HierarchyError, SkillSet, SwitchTime};
use snn4hrl_algo::sampler::BatchCount;
use snn4hrl_algo::{MiPosterior, SwitchCost, Trainer, TrainerConfig, TrpoConfig};
use snn4hrl_core::{Env, Rng, Step};
use snn4hrl_nn::{CategoricalPolicy, GaussianPolicy, LatentIntegration, PolicySpec};

/// Robot step `t` (1-based, counted since reset) pays reward `t`; the episode ends after
/// `done_at` steps. Observation: `[t, last action[0], 7]` — 2 "ego" numbers and 1 "sensor".
/// The CoM moves by the first action component.
struct Counter {
    t: usize,
    done_at: usize,
    x: f64,
    last_action: f64,
}

impl Env for Counter {
    fn obs_dim(&self) -> usize {
        3
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, _rng: &mut Rng, obs: &mut [f64]) {
        (self.t, self.x, self.last_action) = (0, 0.0, 0.0);
        obs.copy_from_slice(&[0.0, 0.0, 7.0]);
    }
    fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Step {
        self.t += 1;
        self.last_action = a[0];
        self.x += a[0].clamp(-1.0, 1.0);
        obs.copy_from_slice(&[self.t as f64, a[0], 7.0]);
        Step { reward: self.t as f64, done: self.t >= self.done_at, com: [self.x, 0.0] }
    }
    fn com(&self) -> [f64; 2] {
        [self.x, 0.0]
    }
}

/// A flat 2-input, 1-action policy whose action is `bias ± 1e-6·noise` (zero weights, tiny σ).
fn constant_policy(bias: f64) -> (GaussianPolicy, Vec<f64>) {
    let p = GaussianPolicy::new(PolicySpec {
        obs_dim: 2,
        action_dim: 1,
        hidden: vec![3],
        latent_dim: 0,
        integration: LatentIntegration::None,
    });
    let mut params = vec![0.0; p.param_count()];
    let m = p.mlp().param_count();
    params[m - 1] = bias; // output bias
    params[m] = -20.0; // log σ below the floor: σ = 1e-6
    (p, params)
}

fn two_skills() -> Arc<SkillSet> {
    Arc::new(SkillSet::Multi(vec![constant_policy(-0.5), constant_policy(0.5)]))
}

#[test]
fn a_manager_step_runs_t_robot_steps_and_sums_their_rewards() {
    let mut h = HierarchicalEnv::new(
        Counter { t: 0, done_at: 100, x: 0.0, last_action: 0.0 },
        2,
        two_skills(),
        SwitchTime::Fixed(5),
    )
    .unwrap();
    assert_eq!((h.obs_dim(), h.action_dim()), (3, 2));
    let mut obs = [0.0; 3];
    h.reset(&mut Rng::new(1), &mut obs);
    h.record_trace();
    // Skill 1 (one-hot [0, 1]): rewards 1 + 2 + 3 + 4 + 5 = 15, 5 robot steps, action +0.5.
    let s = h.step(&[0.0, 1.0], &mut obs);
    assert_eq!((s.reward, s.done, h.last_step_cost()), (15.0, false, 5));
    assert!((h.inner().last_action - 0.5).abs() < 1e-4);
    assert_eq!(obs[0], 5.0, "the manager observes the state after the chunk");
    // Skill 0: rewards 6 + … + 10 = 40; the CoM goes back by 5 × 0.5.
    let s = h.step(&[1.0, 0.0], &mut obs);
    assert_eq!(s.reward, 40.0);
    assert!((h.inner().last_action + 0.5).abs() < 1e-4);
    assert!(s.com[0].abs() < 1e-3, "{:?}", s.com);
    let trace = h.take_trace();
    assert_eq!(trace.len(), 10);
    assert_eq!(trace.iter().map(|(_, k)| *k).collect::<Vec<_>>(), [1, 1, 1, 1, 1, 0, 0, 0, 0, 0]);
}

#[test]
fn an_episode_ending_inside_a_chunk_ends_the_manager_episode() {
    let mut h = HierarchicalEnv::new(
        Counter { t: 0, done_at: 7, x: 0.0, last_action: 0.0 },
        2,
        two_skills(),
        SwitchTime::Fixed(5),
    )
    .unwrap();
    let mut obs = [0.0; 3];
    h.reset(&mut Rng::new(1), &mut obs);
    assert!(!h.step(&[1.0, 0.0], &mut obs).done);
    // Robot steps 6 and 7, then done: reward 13, cost 2.
    let s = h.step(&[1.0, 0.0], &mut obs);
    assert_eq!((s.reward, s.done, h.last_step_cost()), (13.0, true, 2));
}

/// [`Counter`] with a sensor (`obs[2] = 10·t`) that [`Env::step_unsensed`] leaves out (it
/// writes NaN there) and [`Env::sense`] writes.
struct Sensing(Counter);

impl Env for Sensing {
    fn obs_dim(&self) -> usize {
        3
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        self.0.reset(rng, obs);
        self.sense(obs);
    }
    fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Step {
        let s = self.step_unsensed(a, obs);
        self.sense(obs);
        s
    }
    fn step_unsensed(&mut self, a: &[f64], obs: &mut [f64]) -> Step {
        let s = self.0.step(a, obs);
        obs[2] = f64::NAN;
        s
    }
    fn sense(&self, obs: &mut [f64]) {
        obs[2] = 10.0 * self.0.t as f64;
    }
    fn com(&self) -> [f64; 2] {
        self.0.com()
    }
}

#[test]
fn the_manager_observes_the_sensors_after_each_chunk() {
    let mut h = HierarchicalEnv::new(
        Sensing(Counter { t: 0, done_at: 8, x: 0.0, last_action: 0.0 }),
        2,
        two_skills(),
        SwitchTime::Fixed(5),
    )
    .unwrap();
    let mut obs = [0.0; 3];
    h.reset(&mut Rng::new(1), &mut obs);
    assert_eq!(obs[2], 0.0);
    h.step(&[0.0, 1.0], &mut obs);
    assert_eq!((obs[0], obs[2]), (5.0, 50.0), "sensed after a whole chunk: {obs:?}");
    // The episode ends inside the next chunk, after robot step 8: sensed there.
    assert!(h.step(&[1.0, 0.0], &mut obs).done);
    assert_eq!((obs[0], obs[2]), (8.0, 80.0), "sensed after an early end: {obs:?}");
}

#[test]
fn a_window_holds_the_sensed_observations_of_the_last_robot_steps_oldest_first() {
    let sensing = |done_at| Sensing(Counter { t: 0, done_at, x: 0.0, last_action: 0.0 });
    let mut h =
        HierarchicalEnv::new(sensing(5), 2, two_skills(), SwitchTime::Fixed(3)).unwrap().with_window(3).unwrap();
    assert_eq!((h.obs_dim(), h.window()), (9, 3));
    let mut obs = [f64::NAN; 9];
    h.reset(&mut Rng::new(1), &mut obs);
    assert_eq!(obs, [0.0; 9], "a path's first decision sees its first observation three times");
    let close = |got: &[f64], want: &[f64]| got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-4);
    // Skill 1 (action +0.5) runs robot steps 1, 2, 3; each one is sensed (obs[2] = 10·t).
    h.step(&[0.0, 1.0], &mut obs);
    let want = [1.0, 0.5, 10.0, 2.0, 0.5, 20.0, 3.0, 0.5, 30.0];
    assert!(close(&obs, &want), "{obs:?}");
    // Skill 0 (−0.5): the episode ends after robot steps 4 and 5; the window keeps step 3.
    assert!(h.step(&[1.0, 0.0], &mut obs).done);
    let want = [3.0, 0.5, 30.0, 4.0, -0.5, 40.0, 5.0, -0.5, 50.0];
    assert!(close(&obs, &want), "{obs:?}");
    // A window of 1 is the plain observation, bitwise.
    let mut plain = HierarchicalEnv::new(sensing(5), 2, two_skills(), SwitchTime::Fixed(3)).unwrap();
    let mut one =
        HierarchicalEnv::new(sensing(5), 2, two_skills(), SwitchTime::Fixed(3)).unwrap().with_window(1).unwrap();
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    plain.reset(&mut Rng::new(4), &mut a);
    one.reset(&mut Rng::new(4), &mut b);
    for action in [[0.0, 1.0], [1.0, 0.0]] {
        let (sa, sb) = (plain.step(&action, &mut a), one.step(&action, &mut b));
        assert_eq!((a.map(f64::to_bits), sa.reward.to_bits()), (b.map(f64::to_bits), sb.reward.to_bits()));
    }
    // No window of 0, and none beside a learned termination (its manager sees the running skill).
    let refused =
        |window, switch| HierarchicalEnv::new(sensing(5), 2, two_skills(), switch).unwrap().with_window(window).err();
    assert_eq!(refused(0, SwitchTime::Fixed(3)), Some(HierarchyError::Window));
    assert_eq!(refused(3, SwitchTime::Learned), Some(HierarchyError::Window));
}

#[test]
fn mismatched_skill_sets_are_refused_with_a_reason() {
    let counter = || Counter { t: 0, done_at: 9, x: 0.0, last_action: 0.0 };
    // The skills observe 2 numbers; a task whose robot observation has 3 does not fit.
    let e = HierarchicalEnv::new(counter(), 3, two_skills(), SwitchTime::Fixed(5)).err().unwrap();
    assert_eq!(e, HierarchyError::ObsDim { skill: 2, task: 3 });
    assert!(e.to_string().contains("observe 2 numbers"));
    assert_eq!(
        HierarchicalEnv::new(counter(), 2, two_skills(), SwitchTime::Fixed(0)).err().unwrap(),
        HierarchyError::SwitchTime
    );
    // Members of different shapes, an empty set, a flat "SNN".
    let wide = GaussianPolicy::new(PolicySpec {
        obs_dim: 4,
        action_dim: 1,
        hidden: vec![3],
        latent_dim: 0,
        integration: LatentIntegration::None,
    });
    let n = wide.param_count();
    let mixed = SkillSet::Multi(vec![constant_policy(0.0), (wide, vec![0.0; n])]);
    assert!(matches!(mixed.validate(), Err(HierarchyError::Member { index: 1, .. })));
    assert_eq!(SkillSet::Multi(vec![]).validate(), Err(HierarchyError::Empty));
    let (flat, params) = constant_policy(0.0);
    assert_eq!(SkillSet::Snn { policy: flat, params }.validate(), Err(HierarchyError::FlatSnn));
}

#[test]
fn an_snn_skill_set_runs_the_chosen_latent() {
    // Bilinear SNN with K = 2 on 2 inputs; its mean differs by latent, so the two skills act
    // differently from the same state.
    let snn = GaussianPolicy::new(PolicySpec {
        obs_dim: 2,
        action_dim: 1,
        hidden: vec![4],
        latent_dim: 2,
        integration: LatentIntegration::Bilinear,
    });
    let mut params = snn.init_params(&mut Rng::new(3));
    let m = snn.mlp().param_count();
    params[m] = -20.0;
    let skills = Arc::new(SkillSet::Snn { policy: snn, params });
    let mut actions = Vec::new();
    for k in 0..2 {
        let mut h = HierarchicalEnv::new(
            Counter { t: 0, done_at: 99, x: 0.0, last_action: 0.0 },
            2,
            skills.clone(),
            SwitchTime::Fixed(1),
        )
        .unwrap();
        let mut obs = [0.0; 3];
        h.reset(&mut Rng::new(1), &mut obs);
        let mut onehot = [0.0; 2];
        onehot[k] = 1.0;
        h.step(&onehot, &mut obs);
        actions.push(h.inner().last_action);
    }
    assert!((actions[0] - actions[1]).abs() > 1e-3, "{actions:?}");
}

/// A manager's trainer settings: the paper's TRPO, no MI bonus.
fn manager_config(seed: u64, batch_size: usize, max_path_length: usize, batch_count: BatchCount) -> TrainerConfig {
    TrainerConfig {
        seed,
        batch_size,
        max_path_length,
        batch_count,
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

#[test]
fn a_manager_learns_to_pick_the_better_skill() {
    // Task reward: the first action component (skill 1 pays +0.5 per robot step, skill 0 −0.5);
    // a constant observation, so the untrained manager is close to uniform.
    struct Pay(Counter);
    impl Env for Pay {
        fn obs_dim(&self) -> usize {
            3
        }
        fn action_dim(&self) -> usize {
            1
        }
        fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
            self.0.reset(rng, obs);
            obs.copy_from_slice(&[0.0, 0.0, 1.0]);
        }
        fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Step {
            let mut s = self.0.step(a, obs);
            obs.copy_from_slice(&[0.0, 0.0, 1.0]);
            s.reward = a[0];
            s
        }
        fn com(&self) -> [f64; 2] {
            self.0.com()
        }
    }
    let envs = (0..2)
        .map(|_| {
            HierarchicalEnv::new(
                Pay(Counter { t: 0, done_at: 1000, x: 0.0, last_action: 0.0 }),
                2,
                two_skills(),
                SwitchTime::Fixed(10),
            )
            .unwrap()
        })
        .collect();
    let manager = CategoricalPolicy::new(3, &[8, 8], 2);
    let config = manager_config(2, 200, 20, BatchCount::Steps);
    let mut t = Trainer::new(manager, config, envs);
    let first = t.iterate();
    assert_eq!(first.env_steps, 200 * 10, "robot steps are T per manager step");
    let mut last = first.clone();
    for _ in 0..15 {
        last = t.iterate();
    }
    // A uniform manager earns ≈ 0 per path (20 chunks × 10 × ±0.5); always picking skill 1
    // earns 100.
    assert!(first.true_average_return.abs() < 40.0, "untrained manager ≈ uniform: {}", first.true_average_return);
    assert!(
        last.true_average_return > first.true_average_return + 20.0,
        "{} → {}",
        first.true_average_return,
        last.true_average_return
    );
    assert!(last.entropy < first.entropy);
}

/// The robot steps of each decision of one path of `h` under skill 1, until its budget is spent.
fn decision_lengths(h: &mut HierarchicalEnv<Counter>, seed: u64) -> (Vec<usize>, f64) {
    let mut obs = [0.0; 3];
    h.reset(&mut Rng::new(seed), &mut obs);
    let (mut lengths, mut reward) = (Vec::new(), 0.0);
    while !h.path_spent() {
        assert!(lengths.len() < 100_000, "the path never ends");
        reward += h.step(&[0.0, 1.0], &mut obs).reward;
        lengths.push(h.last_step_cost());
    }
    (lengths, reward)
}

#[test]
fn a_random_switch_time_draws_each_decisions_t_and_cuts_the_path_at_its_robot_steps() {
    let uniform = SwitchTime::Uniform { min: 3, max: 7, path_length: 10_000 };
    let mut h =
        HierarchicalEnv::new(Counter { t: 0, done_at: 100_000, x: 0.0, last_action: 0.0 }, 2, two_skills(), uniform)
            .unwrap();
    let (mut seen, mut all) = ([0usize; 8], Vec::new());
    for seed in 0..40 {
        let (lengths, reward) = decision_lengths(&mut h, seed);
        // Exactly 10,000 robot steps, paying 1 + 2 + … + 10,000.
        assert_eq!(lengths.iter().sum::<usize>(), 10_000, "seed {seed}");
        assert_eq!(reward, 50_005_000.0);
        let (last, drawn) = lengths.split_last().unwrap();
        assert!((1..=7).contains(last), "the last decision is cut to what is left: {last}");
        for &t in drawn {
            assert!((3..=7).contains(&t), "seed {seed}: T = {t}");
            seen[t] += 1;
        }
        all.extend_from_slice(drawn);
        if seed < 2 {
            assert_eq!(decision_lengths(&mut h, seed).0, lengths, "a path's T's come from its stream");
        }
    }
    // Uniform on 3…7 over about 80,000 draws: each value a fifth of them (σ ≈ 0.0014), mean 5
    // (σ ≈ 0.005).
    let n = all.len() as f64;
    for (t, &count) in seen.iter().enumerate().skip(3) {
        assert!((count as f64 / n - 0.2).abs() < 0.01, "T = {t}: {count} of {n}");
    }
    let mean = all.iter().sum::<usize>() as f64 / n;
    assert!((mean - 5.0).abs() < 0.03, "mean T {mean}");
    assert_ne!(decision_lengths(&mut h, 0).0, decision_lengths(&mut h, 1).0, "different streams, different T's");
}

#[test]
fn a_random_switch_time_still_ends_at_the_tasks_end_and_its_range_is_checked() {
    let uniform = SwitchTime::Uniform { min: 4, max: 4, path_length: 100 };
    let mut h =
        HierarchicalEnv::new(Counter { t: 0, done_at: 6, x: 0.0, last_action: 0.0 }, 2, two_skills(), uniform).unwrap();
    let mut obs = [0.0; 3];
    h.reset(&mut Rng::new(1), &mut obs);
    assert!(!h.step(&[1.0, 0.0], &mut obs).done);
    let s = h.step(&[1.0, 0.0], &mut obs);
    assert_eq!((s.reward, s.done, h.last_step_cost(), h.path_spent()), (11.0, true, 2, false));
    for bad in [
        SwitchTime::Uniform { min: 0, max: 4, path_length: 100 },
        SwitchTime::Uniform { min: 5, max: 4, path_length: 100 },
        SwitchTime::Uniform { min: 1, max: 4, path_length: 0 },
    ] {
        let e = HierarchicalEnv::new(Counter { t: 0, done_at: 6, x: 0.0, last_action: 0.0 }, 2, two_skills(), bad);
        assert_eq!(e.err().unwrap(), HierarchyError::SwitchTime, "{bad:?}");
    }
    // A fixed T never spends a path: its length is the sampler's cap on decisions.
    let mut f = HierarchicalEnv::new(
        Counter { t: 0, done_at: 99, x: 0.0, last_action: 0.0 },
        2,
        two_skills(),
        SwitchTime::Fixed(50),
    )
    .unwrap();
    f.reset(&mut Rng::new(1), &mut obs);
    f.step(&[1.0, 0.0], &mut obs);
    f.step(&[1.0, 0.0], &mut obs);
    assert!(!f.path_spent());
}

#[test]
fn a_batch_of_random_switch_paths_counts_robot_steps() {
    let uniform = SwitchTime::Uniform { min: 5, max: 15, path_length: 200 };
    let envs: Vec<_> = (0..3)
        .map(|_| {
            HierarchicalEnv::new(Counter { t: 0, done_at: 1000, x: 0.0, last_action: 0.0 }, 2, two_skills(), uniform)
                .unwrap()
        })
        .collect();
    let manager = CategoricalPolicy::new(3, &[4], 2);
    let config = manager_config(4, 1500, 40, BatchCount::RobotSteps { path_length: 200 });
    let mut t = Trainer::new(manager, config, envs);
    let batch = t.sample(0);
    // The shortest prefix of whole 200-step paths that reaches 1500 robot steps: 8 of them.
    assert_eq!((batch.paths.len(), batch.low_level_steps), (8, 1600));
    assert!(batch.paths.iter().all(|p| !p.terminated), "a spent path is cut, not ended by the task");
    let decisions = batch.len() as f64 / 8.0;
    assert!((decisions - 200.0 / 10.0).abs() < 4.0, "about 200 / E[T] = 20 decisions per path: {decisions}");
    let stats = t.iterate();
    assert_eq!((stats.env_steps, stats.success_rate), (1600, 0.0));
}

/// A hierarchy over [`two_skills`] on a counter that ends after `done_at` robot steps.
fn over_counter(done_at: usize, switch: SwitchTime) -> HierarchicalEnv<Counter> {
    HierarchicalEnv::new(Counter { t: 0, done_at, x: 0.0, last_action: 0.0 }, 2, two_skills(), switch).unwrap()
}

/// The learned termination's "go on" over [`two_skills`].
const GO_ON: [f64; 3] = [0.0, 0.0, 1.0];

#[test]
fn a_learned_termination_decides_every_robot_step_and_goes_on_with_the_running_skill() {
    let mut h = over_counter(1000, SwitchTime::Learned);
    assert_eq!((h.obs_dim(), h.action_dim(), h.num_skills()), (3 + 2, 2 + 1, 2));
    let mut obs = [0.0; 5];
    // The first skill is drawn at reset, uniformly: each about half of 400 resets (σ = 0.025).
    let mut first = [0usize; 2];
    for seed in 0..400 {
        h.reset(&mut Rng::new(seed), &mut obs);
        let r = h.running_skill();
        first[r] += 1;
        let mut expected = [0.0, 0.0, 7.0, 0.0, 0.0];
        expected[3 + r] = 1.0;
        assert_eq!(obs, expected, "the task's observation, then the running skill's one-hot");
    }
    assert!(first.iter().all(|&c| (c as f64 / 400.0 - 0.5).abs() < 0.1), "{first:?}");
    h.reset(&mut Rng::new(3), &mut obs);
    let running = h.running_skill();
    let action_of = |k: usize| if k == 0 { -0.5 } else { 0.5 };
    for t in 1..=3 {
        let s = h.step(&GO_ON, &mut obs);
        assert_eq!((s.reward, h.last_step_cost(), h.running_skill()), (t as f64, 1, running));
        assert_eq!((obs[0], obs[3 + running]), (t as f64, 1.0));
        assert!((obs[1] - action_of(running)).abs() < 1e-4, "the running skill acted: {}", obs[1]);
    }
    // Picking the other skill runs it from this robot step on, and it goes on from there.
    let other = 1 - running;
    let mut pick = [0.0; 3];
    pick[other] = 1.0;
    for (t, action) in [(4, pick), (5, GO_ON)] {
        let s = h.step(&action, &mut obs);
        assert_eq!((s.reward, h.last_step_cost(), h.running_skill()), (t as f64, 1, other));
        assert_eq!((obs[3 + other], obs[3 + running]), (1.0, 0.0));
        assert!((obs[1] - action_of(other)).abs() < 1e-4, "{}", obs[1]);
    }
    // Picking the running skill again keeps it; the task still ends the episode.
    let mut short = over_counter(2, SwitchTime::Learned);
    short.reset(&mut Rng::new(3), &mut obs);
    let mut again = [0.0; 3];
    again[short.running_skill()] = 1.0;
    assert!(!short.step(&again, &mut obs).done);
    assert!(short.step(&GO_ON, &mut obs).done);
    assert!(!short.path_spent(), "a learned termination's path is the sampler's cap on its steps");
}

#[test]
fn going_on_for_t_robot_steps_is_a_fixed_chunk_of_t_bitwise() {
    // The skills' actions are sampled (σ = 1e-6 here): the two walk the same stream.
    for seed in 0..6 {
        let mut learned = over_counter(1000, SwitchTime::Learned);
        let mut fixed = over_counter(1000, SwitchTime::Fixed(10));
        learned.record_trace();
        fixed.record_trace();
        let (mut lo, mut fo) = ([0.0; 5], [0.0; 3]);
        learned.reset(&mut Rng::new(seed), &mut lo);
        fixed.reset(&mut Rng::new(seed), &mut fo);
        let k = learned.running_skill();
        let mut reward = 0.0;
        for _ in 0..10 {
            reward += learned.step(&GO_ON, &mut lo).reward;
        }
        let mut choice = [0.0; 2];
        choice[k] = 1.0;
        let chunk = fixed.step(&choice, &mut fo);
        assert_eq!(reward, chunk.reward);
        assert_eq!(learned.take_trace(), fixed.take_trace(), "seed {seed}");
        assert_eq!(lo[..3], fo, "seed {seed}");
    }
}

#[test]
fn a_learned_terminations_switch_cost_comes_off_the_return_and_not_off_the_tasks() {
    let cost = 0.25;
    let trainer = |switch_cost| {
        let envs = (0..2).map(|_| over_counter(1000, SwitchTime::Learned)).collect();
        let config = TrainerConfig { switch_cost, ..manager_config(5, 400, 40, BatchCount::Steps) };
        Trainer::new(CategoricalPolicy::new(5, &[4], 3), config, envs)
    };
    let charged = Some(SwitchCost { per_switch: cost, keep_action: 2 });
    let batch = trainer(charged).sample(0);
    let switches = (0..batch.len()).filter(|&t| batch.action_row(t)[2] != 1.0).count();
    // The untrained manager is near uniform over 3 choices: about 2 in 3 steps switch.
    assert!(switches > batch.len() / 3 && switches < batch.len(), "{switches} of {}", batch.len());
    let s = trainer(charged).iterate();
    assert_eq!(s.env_steps, batch.len() as u64, "one robot step per manager step");
    assert_eq!(s.switch_rate, Some(switches as f64 / batch.len() as f64));
    let paths = batch.paths.len() as f64;
    let taken = s.true_average_return - s.average_return;
    assert!((taken - cost * switches as f64 / paths).abs() < 1e-9, "{taken} per path");
    // Without a cost nothing is taken and no rate is kept; the task's return is the same.
    let free = trainer(None).iterate();
    assert_eq!((free.switch_rate, free.average_return), (None, free.true_average_return));
    assert_eq!(free.true_average_return, s.true_average_return);
}
