//! Parallel path sampler with results independent of the thread count.
//!
//! Path `p` of iteration `i` draws every random number (latent, reset noise, action noise) from
//! its own stream `Rng::stream(&[seed, i, p])`, so its content does not depend on which worker
//! ran it. Workers claim path indices in order; the batch is the shortest prefix of paths
//! `0, 1, …` whose lengths sum to at least `batch_size` (rllab: whole paths until the batch is
//! full). A worker stops claiming once the finished paths plus the paths under way could fill the
//! batch; paths sampled past the prefix are dropped. Hence any number of threads gives the same
//! batch, bit for bit. Lengths are the policy's steps, or the robot steps behind them
//! ([`BatchCount`]) for a hierarchy whose decisions last a random number of robot steps.
//!
//! A worker may hold several environments and run one path on each in lock step, so that an
//! environment can step them together ([`Env::step_all`]: the planar simulations in vector
//! lanes). A lane whose path ends takes the next path index. What a path holds depends only on
//! its index, so neither the lanes nor the threads change the batch.

use std::sync::Mutex;

use snn4hrl_core::{Batch, Env, PathSlice, Rng, Step};
use snn4hrl_nn::{GaussianPolicy, MlpScratch};

/// What the sampler needs from a policy: a per-path latent and an action per step.
pub trait PathPolicy: Sync {
    /// Per-worker buffers.
    type Scratch: Default + Send;
    /// Draws the latent of path number `path` (0 for policies without one).
    fn begin_path(&self, path: u64, rng: &mut Rng) -> usize;
    /// Steps between fresh latents within a path, if the latent switches (the released code's
    /// `switch_lat_every`). Default: one latent a path.
    fn switch_every(&self) -> Option<usize> {
        None
    }
    /// The latent of the next stretch of a path that switches, from the path's stream.
    fn switch_latent(&self, rng: &mut Rng) -> usize {
        let _ = rng;
        0
    }
    /// Steps between the decisions of a policy that chooses its own latent from the
    /// observation (a hierarchy whose manager and skills are one policy, [`Self::decide`]): at
    /// steps 0, N, 2N, … of a path. Default: none.
    fn decide_every(&self) -> Option<usize> {
        None
    }
    /// The latent chosen at a decision from the observation `obs`, drawing from the path's
    /// stream (after the reset's draws, before the step's action).
    fn decide(&self, obs: &[f64], rng: &mut Rng, scratch: &mut Self::Scratch) -> usize {
        let _ = (obs, rng, scratch);
        0
    }
    /// Samples an action for `obs` under `latent`.
    fn act(&self, obs: &[f64], latent: usize, rng: &mut Rng, scratch: &mut Self::Scratch, action: &mut [f64]);
    /// Samples an action for each of several paths at once: row `j` of `obs` under
    /// `latents[j]`, drawing from `rngs[j]`, into row `j` of `actions`. Bitwise [`Self::act`]
    /// on each row in turn, which is what the default does.
    fn act_all(
        &self,
        obs: &[f64],
        latents: &[usize],
        rngs: &mut [&mut Rng],
        scratch: &mut Self::Scratch,
        actions: &mut [f64],
    ) {
        let n = latents.len().max(1);
        let (od, ad) = (obs.len() / n, actions.len() / n);
        for (j, rng) in rngs.iter_mut().enumerate() {
            self.act(&obs[j * od..(j + 1) * od], latents[j], rng, scratch, &mut actions[j * ad..(j + 1) * ad]);
        }
    }
}

/// How an SNN's latent is chosen for each path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LatentChoice {
    /// Uniform over the K categories, from the path's stream (training; paper §4.1).
    Uniform,
    /// Path `p` uses latent `p mod K` (visitation plots: equal rollouts per skill).
    RoundRobin,
    /// Uniform at the start of a path and drawn uniformly afresh every `every` steps within it
    /// (the released code's `switch_lat_every`, with its `virtual_reset`): the sampler records
    /// each step's CoM in the frame of the robot where its stretch began, at the origin and
    /// facing +x, so that the MI bonus sees every stretch as if it started a path.
    Switching {
        /// Steps per latent, ≥ 1.
        every: usize,
    },
}

/// A [`GaussianPolicy`] with its parameters.
pub struct GaussianActor<'a> {
    /// The policy.
    pub policy: &'a GaussianPolicy,
    /// Its flat parameters.
    pub params: &'a [f64],
    /// How latents are chosen (ignored by flat policies).
    pub latents: LatentChoice,
}

/// Buffers of [`GaussianActor`].
#[derive(Default)]
pub struct GaussianScratch {
    input: Vec<f64>,
    mean: Vec<f64>,
    mlp: MlpScratch,
}

impl GaussianActor<'_> {
    /// Adds the policy's mean action for `obs` under `latent` to `action` (no noise drawn).
    pub fn add_mean(&self, obs: &[f64], latent: usize, s: &mut GaussianScratch, action: &mut [f64]) {
        s.input.resize(self.policy.spec().input_dim(), 0.0);
        s.mean.resize(action.len(), 0.0);
        self.policy.build_input(obs, latent, &mut s.input);
        self.policy.mean_one(self.params, &s.input, &mut s.mlp, &mut s.mean);
        for (a, m) in action.iter_mut().zip(&s.mean) {
            *a += m;
        }
    }
}

impl PathPolicy for GaussianActor<'_> {
    type Scratch = GaussianScratch;

    fn begin_path(&self, path: u64, rng: &mut Rng) -> usize {
        let k = self.policy.spec().latent_dim;
        match self.latents {
            _ if k == 0 => 0,
            LatentChoice::Uniform | LatentChoice::Switching { .. } => rng.below(k),
            LatentChoice::RoundRobin => (path % k as u64) as usize,
        }
    }

    fn switch_every(&self) -> Option<usize> {
        match self.latents {
            LatentChoice::Switching { every } if self.policy.spec().latent_dim > 0 => Some(every.max(1)),
            _ => None,
        }
    }

    fn switch_latent(&self, rng: &mut Rng) -> usize {
        rng.below(self.policy.spec().latent_dim.max(1))
    }

    fn act(&self, obs: &[f64], latent: usize, rng: &mut Rng, s: &mut GaussianScratch, action: &mut [f64]) {
        s.input.resize(self.policy.spec().input_dim(), 0.0);
        s.mean.resize(action.len(), 0.0);
        self.policy.build_input(obs, latent, &mut s.input);
        self.policy.sample(self.params, &s.input, rng, &mut s.mlp, &mut s.mean, action);
    }

    /// All rows through the network together ([`GaussianPolicy::sample_rows`]).
    fn act_all(
        &self,
        obs: &[f64],
        latents: &[usize],
        rngs: &mut [&mut Rng],
        s: &mut GaussianScratch,
        actions: &mut [f64],
    ) {
        let (spec, n) = (self.policy.spec(), latents.len());
        let (od, din) = (spec.obs_dim, spec.input_dim());
        assert_eq!(obs.len(), n * od, "one observation of the policy's width per row");
        s.input.resize(n * din, 0.0);
        s.mean.resize(n * spec.action_dim, 0.0);
        for (j, &latent) in latents.iter().enumerate() {
            self.policy.build_input(&obs[j * od..(j + 1) * od], latent, &mut s.input[j * din..(j + 1) * din]);
        }
        self.policy.sample_rows(self.params, &s.input, rngs, &mut s.mlp, &mut s.mean, actions);
    }
}

/// What to sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleRequest {
    /// Run seed.
    pub seed: u64,
    /// Iteration (part of each path's stream name).
    pub iteration: u64,
    /// Minimum number of steps in the batch, counted as `count` says.
    pub batch_size: usize,
    /// Paths are cut after this many steps.
    pub max_path_length: usize,
    /// What `batch_size` counts.
    pub count: BatchCount,
}

/// What a batch's size counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BatchCount {
    /// The policy's steps (for a hierarchy with the paper's fixed T, its decisions).
    #[default]
    Steps,
    /// The robot steps behind them ([`Env::last_step_cost`]): a hierarchy whose decisions last a
    /// random number of robot steps. Its environment cuts each path after `path_length` robot
    /// steps ([`Env::path_spent`]); `max_path_length` then only bounds the decisions.
    RobotSteps {
        /// Robot steps per path, at most.
        path_length: usize,
    },
}

impl BatchCount {
    /// A path's (or batch's) length as counted.
    fn of(self, b: &Batch) -> usize {
        match self {
            BatchCount::Steps => b.len(),
            BatchCount::RobotSteps { .. } => b.low_level_steps,
        }
    }

    /// The most a path under way can add to the count.
    fn path_bound(self, max_path_length: usize) -> usize {
        match self {
            BatchCount::Steps => max_path_length,
            BatchCount::RobotSteps { path_length } => path_length,
        }
    }
}

#[derive(Default)]
struct Claims {
    next: usize,
    finished_steps: usize,
    in_progress: usize,
}

/// Environments per worker thread (each running one path at a time), reused across iterations.
pub struct Sampler<E: Env> {
    workers: Vec<Vec<E>>,
}

impl<E: Env> Sampler<E> {
    /// A sampler with one worker per environment given.
    pub fn new(envs: Vec<E>) -> Self {
        Self::with_workers(envs.into_iter().map(|e| vec![e]).collect())
    }

    /// A sampler with one worker per group of environments, each running one path per
    /// environment in lock step.
    ///
    /// # Panics
    /// If there is no worker, or a worker without an environment.
    pub fn with_workers(workers: Vec<Vec<E>>) -> Self {
        assert!(!workers.is_empty(), "a sampler needs at least one worker");
        assert!(workers.iter().all(|w| !w.is_empty()), "every worker needs an environment");
        Sampler { workers }
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.workers.len()
    }

    /// The first environment (dimensions, diagnostics).
    pub fn env(&self) -> &E {
        &self.workers[0][0]
    }

    /// Samples one batch (see the module docs for the ordering guarantee).
    pub fn sample<P: PathPolicy>(&mut self, policy: &P, req: SampleRequest) -> Batch {
        assert!(req.batch_size > 0 && req.max_path_length > 0);
        let (obs_dim, action_dim) = (self.env().obs_dim(), self.env().action_dim());
        let claims = Mutex::new(Claims::default());
        let results: Mutex<Vec<(usize, Batch)>> = Mutex::new(Vec::new());
        let claim = |finished: Option<usize>| -> Option<usize> {
            let mut c = claims.lock().expect("sampler lock");
            if let Some(len) = finished {
                c.finished_steps += len;
                c.in_progress -= 1;
            }
            if c.finished_steps + c.in_progress * req.count.path_bound(req.max_path_length) >= req.batch_size {
                return None;
            }
            c.in_progress += 1;
            c.next += 1;
            Some(c.next - 1)
        };
        std::thread::scope(|scope| {
            for envs in self.workers.iter_mut() {
                let (claim, results) = (&claim, &results);
                scope.spawn(move || {
                    let mut scratch = P::Scratch::default();
                    sample_in_lock_step(envs, policy, &mut scratch, req, claim, results);
                });
            }
        });
        let mut paths = results.into_inner().expect("sampler lock");
        paths.sort_by_key(|(p, _)| *p);
        let mut batch = Batch::new(obs_dim, action_dim);
        for (_, path) in &paths {
            if req.count.of(&batch) >= req.batch_size {
                break;
            }
            batch.append(path);
        }
        batch
    }
}

/// The random stream of path `p` of iteration `iteration` of run `seed`.
pub fn path_rng(seed: u64, iteration: u64, p: u64) -> Rng {
    Rng::stream(&[seed, iteration, p])
}

/// A path under way on one lane of a worker.
struct Running {
    p: usize,
    rng: Rng,
    latent: usize,
    path: Batch,
    /// With a latent that switches, where its stretch began: CoM and heading.
    origin: Option<([f64; 2], f64)>,
}

/// `com` in the frame of a robot at `origin` (its CoM and heading): that CoM at (0, 0), facing +x.
fn in_frame(origin: ([f64; 2], f64), com: [f64; 2]) -> [f64; 2] {
    let ([x0, y0], theta) = origin;
    let (dx, dy) = (com[0] - x0, com[1] - y0);
    let (sin, cos) = theta.sin_cos();
    [cos * dx + sin * dy, -sin * dx + cos * dy]
}

/// Runs one path on each environment of `envs` in lock step, path `p` from its own stream
/// ([`path_rng`]: its latent, its start state, its actions): `claim(None)` gives each lane its
/// first path; a lane whose path ends hands it to `results` and takes the next one `claim` gives
/// (none: the lane stops).
fn sample_in_lock_step<E: Env, P: PathPolicy>(
    envs: &mut [E],
    policy: &P,
    scratch: &mut P::Scratch,
    req: SampleRequest,
    claim: &(dyn Fn(Option<usize>) -> Option<usize> + Sync),
    results: &Mutex<Vec<(usize, Batch)>>,
) {
    let (od, ad, w) = (envs[0].obs_dim(), envs[0].action_dim(), envs.len());
    let cap = req.max_path_length;
    let start = |env: &mut E, p: usize, obs: &mut [f64]| {
        let mut rng = path_rng(req.seed, req.iteration, p as u64);
        let latent = policy.begin_path(p as u64, &mut rng);
        let mut path = Batch::new(od, ad);
        path.obs.reserve(cap * od);
        path.actions.reserve(cap * ad);
        env.reset(&mut rng, obs);
        Running { p, rng, latent, path, origin: None }
    };
    let (switch_every, decide_every) = (policy.switch_every(), policy.decide_every());
    let (mut obs, mut next, mut actions) = (vec![0.0; w * od], vec![0.0; w * od], vec![0.0; w * ad]);
    let mut steps = vec![Step { reward: 0.0, done: false, com: [0.0; 2] }; w];
    let mut running: Vec<Option<Running>> = Vec::with_capacity(w);
    for (l, env) in envs.iter_mut().enumerate() {
        running.push(claim(None).map(|p| start(env, p, &mut obs[l * od..(l + 1) * od])));
    }
    let mut live = Vec::with_capacity(w);
    let (mut live_obs, mut latents) = (Vec::with_capacity(w * od), Vec::with_capacity(w));
    loop {
        live.clear();
        live.extend((0..w).filter(|&l| running[l].is_some()));
        if live.is_empty() {
            return;
        }
        if let Some(every) = switch_every {
            for &l in &live {
                let r = running[l].as_mut().expect("a live lane");
                let t = r.path.len();
                if t.is_multiple_of(every) {
                    if t > 0 {
                        r.latent = policy.switch_latent(&mut r.rng);
                    }
                    r.origin = Some((envs[l].com(), envs[l].heading()));
                }
            }
        }
        if let Some(every) = decide_every {
            for &l in &live {
                let r = running[l].as_mut().expect("a live lane");
                if r.path.len().is_multiple_of(every) {
                    r.latent = policy.decide(&obs[l * od..(l + 1) * od], &mut r.rng, scratch);
                }
            }
        }
        let n = live.len();
        live_obs.clear();
        latents.clear();
        for &l in &live {
            live_obs.extend_from_slice(&obs[l * od..(l + 1) * od]);
            latents.push(running[l].as_ref().expect("a live lane").latent);
        }
        let mut rngs: Vec<&mut Rng> = running.iter_mut().flatten().map(|r| &mut r.rng).collect();
        policy.act_all(&live_obs, &latents, &mut rngs, scratch, &mut actions[..n * ad]);
        {
            let mut lanes: Vec<&mut E> =
                envs.iter_mut().zip(&running).filter(|(_, r)| r.is_some()).map(|(e, _)| e).collect();
            E::step_all(&mut lanes, &actions[..n * ad], &mut next[..n * od], &mut steps[..n]);
        }
        for (j, &l) in live.iter().enumerate() {
            let (env, step) = (&mut envs[l], steps[j]);
            let r = running[l].as_mut().expect("a live lane");
            let b = &mut r.path;
            let t = b.len();
            b.low_level_steps += env.last_step_cost();
            b.obs.extend_from_slice(&obs[l * od..(l + 1) * od]);
            b.actions.extend_from_slice(&actions[j * ad..(j + 1) * ad]);
            b.rewards.push(step.reward);
            b.com.push(r.origin.map_or(step.com, |o| in_frame(o, step.com)));
            let heading = env.heading();
            b.heading.push(r.origin.map_or(heading, |(_, h0)| heading - h0));
            b.latents.push(r.latent);
            b.time.push(t);
            obs[l * od..(l + 1) * od].copy_from_slice(&next[j * od..(j + 1) * od]);
            if step.done || b.len() == cap || env.path_spent() {
                let end = b.len();
                b.paths.push(PathSlice { start: 0, end, terminated: step.done, caught: env.caught() });
                let done = running[l].take().expect("a live lane");
                let counted = req.count.of(&done.path);
                results.lock().expect("sampler lock").push((done.p, done.path));
                running[l] = claim(Some(counted)).map(|p| start(env, p, &mut obs[l * od..(l + 1) * od]));
            }
        }
    }
}
