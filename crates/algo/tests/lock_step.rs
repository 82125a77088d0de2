//! Workers that run several paths in lock step (the planar simulations in vector lanes) give
//! bitwise the batches of workers that run one path at a time: on the pre-training task with
//! an SNN (one latent a path, or one that switches within it), on Maze 0 and Gather through a hierarchy of skills, and on an environment whose
//! paths end at different times, for any number of lanes and threads.

use std::sync::Arc;

use snn4hrl_algo::hierarchy::{HierarchicalEnv, SkillSet, SwitchTime};
use snn4hrl_algo::sampler::{BatchCount, GaussianActor, LatentChoice, SampleRequest, Sampler};
use snn4hrl_algo::trainable::TrainablePolicy;
use snn4hrl_core::{Env, Rng, Step};
use snn4hrl_envs::{GatherConfig, MazeConfig, MazeId, ObservationKind, PretrainConfig, Robot, TaskConfig, TaskEnv};
use snn4hrl_nn::{CategoricalPolicy, GaussianPolicy, LatentIntegration, PolicySpec};

/// An untrained bilinear SNN of `robot` (2×32, K 6) and its parameters.
fn snn(robot: Robot) -> (GaussianPolicy, Vec<f64>) {
    let policy = GaussianPolicy::new(PolicySpec {
        obs_dim: robot.obs_dim(ObservationKind::Ego),
        action_dim: robot.nu(),
        hidden: vec![32, 32],
        latent_dim: 6,
        integration: LatentIntegration::Bilinear,
    });
    let params = policy.init_params(&mut Rng::new(4));
    (policy, params)
}

fn task_envs(task: TaskConfig, n: usize) -> Vec<TaskEnv> {
    let model = task.model().unwrap();
    (0..n).map(|_| task.make(model.clone()).unwrap()).collect()
}

/// `threads` workers of `lanes` environments each, from `make`.
fn workers<E>(threads: usize, lanes: usize, make: impl Fn(usize) -> Vec<E>) -> Vec<Vec<E>> {
    let mut all = make(threads * lanes).into_iter();
    (0..threads).map(|_| all.by_ref().take(lanes).collect()).collect()
}

/// The batch of every (threads, lanes) layout is the one of one path at a time on one thread.
fn same_batches<E: Env, P: snn4hrl_algo::sampler::PathPolicy>(
    name: &str,
    make: impl Fn(usize) -> Vec<E>,
    policy: &P,
    req: SampleRequest,
) {
    let reference = Sampler::new(make(1)).sample(policy, req);
    assert!(reference.paths.len() > 8, "{name}: {} paths", reference.paths.len());
    for (threads, lanes) in [(1, 3), (1, 8), (2, 1), (2, 4), (2, 8)] {
        let batch = Sampler::with_workers(workers(threads, lanes, &make)).sample(policy, req);
        assert!(batch == reference, "{name}: {threads} thread(s) × {lanes} lanes differ from one path at a time");
    }
}

#[test]
fn pre_training_batches_do_not_depend_on_the_lanes() {
    for robot in [Robot::Swimmer, Robot::Snake] {
        let (policy, params) = snn(robot);
        let actor = GaussianActor { policy: &policy, params: &params, latents: LatentChoice::Uniform };
        let req =
            SampleRequest { seed: 3, iteration: 2, batch_size: 1500, max_path_length: 120, count: BatchCount::Steps };
        let task = TaskConfig::Pretrain(PretrainConfig::new(robot));
        same_batches(robot.name(), |n| task_envs(task, n), &actor, req);
        // A latent drawn afresh every 25 steps, each stretch's CoM in its own frame.
        let switching = GaussianActor { latents: LatentChoice::Switching { every: 25 }, ..actor };
        same_batches(robot.name(), |n| task_envs(task, n), &switching, req);
    }
}

#[test]
fn hierarchy_batches_do_not_depend_on_the_lanes() {
    let robot = Robot::Swimmer;
    let (policy, params) = snn(robot);
    let skills = Arc::new(SkillSet::Snn { policy, params });
    let fixed = |batch_size, max_path_length| SampleRequest {
        seed: 1,
        iteration: 0,
        batch_size,
        max_path_length,
        count: BatchCount::Steps,
    };
    // A random T: lanes finish their decisions, and their paths, at different robot steps.
    let random = SampleRequest {
        batch_size: 2000,
        max_path_length: 40,
        count: BatchCount::RobotSteps { path_length: 200 },
        ..fixed(0, 0)
    };
    for (task, switch_time, req) in [
        (TaskConfig::Maze(MazeConfig::paper(robot, MazeId::Maze0)), SwitchTime::Fixed(50), fixed(120, 12)),
        (TaskConfig::Gather(GatherConfig::paper(robot)), SwitchTime::Fixed(10), fixed(120, 12)),
        (
            TaskConfig::Gather(GatherConfig::paper(robot)),
            SwitchTime::Uniform { min: 5, max: 15, path_length: 200 },
            random,
        ),
    ] {
        let ego = robot.obs_dim(ObservationKind::Ego);
        let make = |n: usize| -> Vec<HierarchicalEnv<TaskEnv>> {
            task_envs(task, n)
                .into_iter()
                .map(|e| HierarchicalEnv::new(e, ego, skills.clone(), switch_time).unwrap())
                .collect()
        };
        let manager = CategoricalPolicy::new(task.obs_dim(), &[8], 6);
        let manager_params = manager.init_params(&mut Rng::new(9));
        let actor = manager.actor(&manager_params, LatentChoice::Uniform);
        same_batches(task.kind(), make, &actor, req);
    }
}

/// A point pushed by its action that ends its episode once it leaves the unit disc: paths of
/// every length, so lanes free up at different times.
struct Escape {
    x: [f64; 2],
}

impl Env for Escape {
    fn obs_dim(&self) -> usize {
        2
    }
    fn action_dim(&self) -> usize {
        2
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        self.x = [0.5 * rng.normal(), 0.5 * rng.normal()];
        obs.copy_from_slice(&self.x);
    }
    fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Step {
        self.x = [self.x[0] + 0.2 * a[0], self.x[1] + 0.2 * a[1]];
        obs.copy_from_slice(&self.x);
        let r2 = self.x[0] * self.x[0] + self.x[1] * self.x[1];
        Step { reward: -r2, done: r2 > 1.0, com: self.x }
    }
    fn com(&self) -> [f64; 2] {
        self.x
    }
}

#[test]
fn paths_of_every_length_hand_their_lanes_on() {
    let policy = GaussianPolicy::new(PolicySpec {
        obs_dim: 2,
        action_dim: 2,
        hidden: vec![4],
        latent_dim: 3,
        integration: LatentIntegration::Concat,
    });
    let params = policy.init_params(&mut Rng::new(2));
    let actor = GaussianActor { policy: &policy, params: &params, latents: LatentChoice::Uniform };
    let req = SampleRequest { seed: 8, iteration: 5, batch_size: 3000, max_path_length: 30, count: BatchCount::Steps };
    let make = |n: usize| (0..n).map(|_| Escape { x: [0.0; 2] }).collect::<Vec<_>>();
    let reference = Sampler::new(make(1)).sample(&actor, req);
    let lengths: Vec<usize> = reference.paths.iter().map(|p| p.end - p.start).collect();
    let (shortest, longest) = (lengths.iter().min().unwrap(), lengths.iter().max().unwrap());
    assert!(*shortest < 10 && *longest == 30, "path lengths {shortest}..{longest}");
    same_batches("escape", make, &actor, req);
}
