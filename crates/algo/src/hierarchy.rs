//! The hierarchy of paper §4.4 (SPEC §6.3): a manager picks one of K frozen skills, which then
//! runs for T robot steps ([`SwitchTime`]: the paper's fixed T, or one drawn per decision), or
//! until the manager, deciding at every robot step, ends it ([`SwitchTime::Learned`]).
//!
//! [`HierarchicalEnv`] wraps any task environment and is itself an [`Env`] whose action is a
//! one-hot choice of skill (the categorical manager's sample) and whose step is a whole chunk:
//! * the skill sees only the robot's ego observation, the first `skill.obs_dim()` entries of the
//!   task observation `[ego obs, sensors]`; the manager sees all of it, or with a window
//!   ([`HierarchicalEnv::with_window`], a recurrent manager's input) the task observations after
//!   each of the last W robot steps, oldest first;
//! * the skill's actions are sampled (the skills are frozen, not deterministic), from a random
//!   stream the path's stream seeds at reset;
//! * the manager's reward is the sum of the T task rewards; an episode that ends inside a chunk
//!   ends the manager's episode there ([`Env::last_step_cost`] reports the robot steps taken).
//!
//! Skills come from one SNN (the manager's choice replaces the latent) or from K independently
//! trained flat policies ("Multi-policy"): [`SkillSet`]. Envs never see policies; this wrapper
//! lives here in `algo`, which removes the original's env↔policy cycle.

use std::sync::Arc;

use snn4hrl_core::{Env, Rng, Step};
use snn4hrl_nn::GaussianPolicy;

use crate::sampler::{GaussianActor, LatentChoice};
use crate::sampler::{GaussianScratch, PathPolicy};
use crate::transition::Transition;

/// Errors building a hierarchy.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum HierarchyError {
    /// No skill at all.
    #[error("the skill set is empty")]
    Empty,
    /// An SNN skill set whose policy has no latent.
    #[error("an SNN skill set needs a policy with a latent (num_skills ≥ 1); this one is flat")]
    FlatSnn,
    /// A Multi-policy member that is an SNN, or members of different shapes.
    #[error("Multi-policy skill {index}: {why}")]
    Member {
        /// Which member.
        index: usize,
        /// What is wrong.
        why: String,
    },
    /// The skills' observation does not fit the task's.
    #[error("the skills observe {skill} numbers but the task's robot observation has {task}")]
    ObsDim {
        /// Skill observation length.
        skill: usize,
        /// The task's robot (ego) observation length.
        task: usize,
    },
    /// The skills' action does not fit the task's.
    #[error("the skills act with {skill} numbers but the task's robot takes {task}")]
    ActionDim {
        /// Skill action length.
        skill: usize,
        /// Task action length.
        task: usize,
    },
    /// T = 0, a random T's range empty, or its path shorter than one robot step.
    #[error("the switch time must be ≥ 1, and a random one's range T_min ≤ T_max with a path of ≥ 1 robot step")]
    SwitchTime,
    /// An observation window of 0, or one with a learned termination.
    #[error("an observation window must be ≥ 1 robot step, with a fixed or random switch time (not a learned one)")]
    Window,
    /// A transition policy that does not fit the skills, or a hierarchy it cannot run in.
    #[error("transition policy: {0}")]
    Transition(String),
}

/// How long a chosen skill runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchTime {
    /// Exactly T robot steps every decision (the paper's). The path's length is the sampler's
    /// cap on decisions.
    Fixed(usize),
    /// T drawn per decision uniformly from `min..=max` (HiPPO's random time commitment), from the
    /// path's stream. The path is cut after `path_length` robot steps, however many decisions
    /// that takes: the decision that reaches it is shortened to fit, and then
    /// [`Env::path_spent`] reports it.
    Uniform {
        /// T_min ≥ 1.
        min: usize,
        /// T_max ≥ T_min.
        max: usize,
        /// Robot steps per path.
        path_length: usize,
    },
    /// A learned termination (the option-critic formulation, beyond the paper): the manager
    /// decides at every robot step. Its action has K + 1 choices: `k < K` (re)starts skill `k`
    /// (a switch, which the trainer may charge for), `K` lets the running skill go on; its
    /// observation ends with a one-hot of the running skill. A path's first skill is drawn
    /// uniformly at reset (from a stream of the path's own), so that "go on" means something
    /// from the first step. Every step is one robot step.
    Learned,
}

impl SwitchTime {
    fn validate(self) -> Result<(), HierarchyError> {
        match self {
            SwitchTime::Fixed(t) if t >= 1 => Ok(()),
            SwitchTime::Uniform { min, max, path_length } if min >= 1 && min <= max && path_length >= 1 => Ok(()),
            SwitchTime::Learned => Ok(()),
            _ => Err(HierarchyError::SwitchTime),
        }
    }
}

/// Frozen low-level skills.
#[derive(Clone, Debug)]
pub enum SkillSet {
    /// One SNN; skill `k` is the policy with latent `k`.
    Snn {
        /// The SNN.
        policy: GaussianPolicy,
        /// Its parameters.
        params: Vec<f64>,
    },
    /// K independent flat policies; skill `k` is policy `k`.
    Multi(Vec<(GaussianPolicy, Vec<f64>)>),
}

impl SkillSet {
    /// Checks the set is usable.
    pub fn validate(&self) -> Result<(), HierarchyError> {
        match self {
            SkillSet::Snn { policy, .. } if policy.spec().latent_dim == 0 => Err(HierarchyError::FlatSnn),
            SkillSet::Snn { .. } => Ok(()),
            SkillSet::Multi(ps) if ps.is_empty() => Err(HierarchyError::Empty),
            SkillSet::Multi(ps) => {
                let first = ps[0].0.spec();
                for (index, (p, _)) in ps.iter().enumerate() {
                    let s = p.spec();
                    if s.latent_dim != 0 {
                        return Err(HierarchyError::Member { index, why: "is an SNN, not a flat policy".into() });
                    }
                    if (s.obs_dim, s.action_dim) != (first.obs_dim, first.action_dim) {
                        return Err(HierarchyError::Member {
                            index,
                            why: format!(
                                "obs/action {}/{} differ from skill 0's {}/{}",
                                s.obs_dim, s.action_dim, first.obs_dim, first.action_dim
                            ),
                        });
                    }
                }
                Ok(())
            }
        }
    }

    /// Number of skills K.
    pub fn num_skills(&self) -> usize {
        match self {
            SkillSet::Snn { policy, .. } => policy.spec().latent_dim,
            SkillSet::Multi(ps) => ps.len(),
        }
    }

    fn first(&self) -> &GaussianPolicy {
        match self {
            SkillSet::Snn { policy, .. } => policy,
            SkillSet::Multi(ps) => &ps[0].0,
        }
    }

    /// Length of the skills' observation.
    pub fn obs_dim(&self) -> usize {
        self.first().spec().obs_dim
    }

    /// Length of the skills' action.
    pub fn action_dim(&self) -> usize {
        self.first().spec().action_dim
    }

    /// Skill `k` as a policy and the latent it runs under.
    fn skill(&self, k: usize) -> (GaussianActor<'_>, usize) {
        let (policy, params, latent) = match self {
            SkillSet::Snn { policy, params } => (policy, params, k),
            SkillSet::Multi(ps) => (&ps[k].0, &ps[k].1, 0),
        };
        (GaussianActor { policy, params, latents: LatentChoice::Uniform }, latent)
    }

    /// Samples skill `k`'s action for skill observation `obs`.
    pub fn act(&self, k: usize, obs: &[f64], rng: &mut Rng, scratch: &mut GaussianScratch, action: &mut [f64]) {
        let (actor, latent) = self.skill(k);
        actor.act(obs, latent, rng, scratch, action);
    }

    /// Adds skill `k`'s mean action for skill observation `obs` to `action` (what a transition
    /// that corrects the next skill's actions starts from).
    pub fn add_mean(&self, k: usize, obs: &[f64], scratch: &mut GaussianScratch, action: &mut [f64]) {
        let (actor, latent) = self.skill(k);
        actor.add_mean(obs, latent, scratch, action);
    }

    /// The skills' raw log-std parameters (state-independent), averaged over the members of a
    /// Multi-policy set.
    pub fn log_std_params(&self) -> Vec<f64> {
        let of = |policy: &GaussianPolicy, params: &[f64]| policy.split(params).1.to_vec();
        match self {
            SkillSet::Snn { policy, params } => of(policy, params),
            SkillSet::Multi(ps) => {
                let n = ps.len() as f64;
                let mut sum = vec![0.0; self.action_dim()];
                for (policy, params) in ps {
                    for (s, v) in sum.iter_mut().zip(of(policy, params)) {
                        *s += v;
                    }
                }
                sum.iter().map(|s| s / n).collect()
            }
        }
    }
}

/// A task seen through frozen skills switched every T steps (see the module docs).
pub struct HierarchicalEnv<E: Env> {
    inner: E,
    skills: Arc<SkillSet>,
    switch_time: SwitchTime,
    /// Robot steps since the last reset (what a [`SwitchTime::Uniform`] path counts).
    path_steps: usize,
    rng: Rng,
    obs: Vec<f64>,
    next: Vec<f64>,
    action: Vec<f64>,
    scratch: GaussianScratch,
    last_cost: usize,
    /// The skill under way ([`SwitchTime::Learned`]: what "go on" continues).
    running: usize,
    /// Task observations the manager sees: the last `window` (1: the current one).
    window: usize,
    /// With a window of W > 1: the task observations after the last W robot steps, oldest first
    /// (at reset, the first one W times).
    history: Vec<f64>,
    /// A transition policy for the first robot steps after a switch, and its input buffer.
    transition: Option<Arc<Transition>>,
    transition_input: Vec<f64>,
    /// No skill has run yet in this path (its first decision is no switch).
    fresh: bool,
    trace: Option<Vec<([f64; 2], usize)>>,
    action_trace: Option<Vec<f64>>,
}

impl<E: Env> HierarchicalEnv<E> {
    /// Wraps `inner`. `robot_obs_dim` is the length of the robot (ego) part of its observation.
    pub fn new(
        inner: E,
        robot_obs_dim: usize,
        skills: Arc<SkillSet>,
        switch_time: SwitchTime,
    ) -> Result<Self, HierarchyError> {
        skills.validate()?;
        switch_time.validate()?;
        if skills.obs_dim() != robot_obs_dim {
            return Err(HierarchyError::ObsDim { skill: skills.obs_dim(), task: robot_obs_dim });
        }
        if skills.action_dim() != inner.action_dim() {
            return Err(HierarchyError::ActionDim { skill: skills.action_dim(), task: inner.action_dim() });
        }
        let (od, ad) = (inner.obs_dim(), inner.action_dim());
        Ok(HierarchicalEnv {
            inner,
            skills,
            switch_time,
            path_steps: 0,
            rng: Rng::new(0),
            obs: vec![0.0; od],
            next: vec![0.0; od],
            action: vec![0.0; ad],
            scratch: GaussianScratch::default(),
            last_cost: 0,
            running: 0,
            window: 1,
            history: Vec::new(),
            transition: None,
            transition_input: Vec::new(),
            fresh: true,
            trace: None,
            action_trace: None,
        })
    }

    /// The manager sees the task observations after each of the last `window` robot steps,
    /// oldest first (`window × task obs` wide; a recurrent manager's input): at a decision, those
    /// of the skill that just ran for a window of T. A path's first decision sees its first
    /// observation `window` times. Each robot step is then sensed (Gather's sensors), not only
    /// the last of a chunk. A window of 1 is the plain observation.
    pub fn with_window(mut self, window: usize) -> Result<Self, HierarchyError> {
        if window == 0 || (window > 1 && self.learned()) {
            return Err(HierarchyError::Window);
        }
        self.window = window;
        self.history = vec![0.0; if window > 1 { window * self.inner.obs_dim() } else { 0 }];
        Ok(self)
    }

    /// After every decision that switches to another skill (not a path's first, nor one that
    /// keeps the running skill), `transition` drives the first [`Transition::steps`] robot steps
    /// on the way to the chosen skill, which runs the rest of the decision's (beyond the paper;
    /// see [`crate::transition`]). Not with a learned termination, nor with a decision (T, or
    /// T_min) no longer than those steps.
    pub fn with_transition(mut self, transition: Arc<Transition>) -> Result<Self, HierarchyError> {
        if self.learned() {
            return Err(HierarchyError::Transition(
                "a learned termination switches at any robot step; use a fixed or random T".into(),
            ));
        }
        if transition.num_skills() != self.skills.num_skills() {
            return Err(HierarchyError::Transition(format!(
                "it leads to {} skills, the set has {}",
                transition.num_skills(),
                self.skills.num_skills()
            )));
        }
        let shortest = match self.switch_time {
            SwitchTime::Fixed(t) => ("T", t),
            SwitchTime::Uniform { min, .. } => ("T_min", min),
            SwitchTime::Learned => unreachable!("refused above"),
        };
        if shortest.1 <= transition.steps() {
            return Err(HierarchyError::Transition(format!(
                "it drives the first {} robot steps after a switch, so the chosen skill needs a longer decision: {} = {} is not above it",
                transition.steps(),
                shortest.0,
                shortest.1
            )));
        }
        self.transition = Some(transition);
        Ok(self)
    }

    /// The transition policy after a switch, if any.
    pub fn transition(&self) -> Option<&Transition> {
        self.transition.as_deref()
    }

    /// Task observations the manager sees at a decision (1: the current one).
    pub fn window(&self) -> usize {
        self.window
    }

    /// The wrapped task.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// Starts recording the robot's CoM and the running skill at every robot step (plots).
    pub fn record_trace(&mut self) {
        self.trace = Some(Vec::new());
    }

    /// Starts recording every robot action (benchmarks replay them on the bare physics).
    pub fn record_actions(&mut self) {
        self.action_trace = Some(Vec::new());
    }

    /// The recorded robot actions since the last call, row-major.
    pub fn take_actions(&mut self) -> Vec<f64> {
        self.action_trace.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// The wrapped task, mutable.
    pub fn inner_mut(&mut self) -> &mut E {
        &mut self.inner
    }

    /// The recorded (CoM, skill) pairs since the last call.
    pub fn take_trace(&mut self) -> Vec<([f64; 2], usize)> {
        self.trace.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// Number of skills K (the manager's choices, less "go on" with a learned termination).
    pub fn num_skills(&self) -> usize {
        self.skills.num_skills()
    }

    /// The skill under way: the last one chosen, or with a learned termination the one drawn at
    /// reset until the manager picks one.
    pub fn running_skill(&self) -> usize {
        self.running
    }

    /// Whether the manager decides at every robot step ([`SwitchTime::Learned`]).
    fn learned(&self) -> bool {
        self.switch_time == SwitchTime::Learned
    }

    /// The skill that a manager's one-hot `action` runs: the chosen one, or with a learned
    /// termination the running one when the choice is "go on" (the last).
    fn skill_for(&self, action: &[f64]) -> usize {
        match chosen_skill(action) {
            c if self.learned() && c == self.skills.num_skills() => self.running,
            c => c,
        }
    }

    /// The manager's observation: the task's (with a window, its last ones), then with a
    /// learned termination a one-hot of the running skill.
    fn write_obs(&self, out: &mut [f64]) {
        if self.window > 1 {
            out.copy_from_slice(&self.history);
            return;
        }
        let od = self.inner.obs_dim();
        out[..od].copy_from_slice(&self.obs);
        if self.learned() {
            let one_hot = &mut out[od..];
            one_hot.fill(0.0);
            one_hot[self.running] = 1.0;
        }
    }

    /// With a window: the current task observation, sensed, becomes the newest of the window.
    fn remember_obs(&mut self) {
        if self.window > 1 {
            self.inner.sense(&mut self.obs);
            let od = self.obs.len();
            self.history.copy_within(od.., 0);
            let newest = self.history.len() - od;
            self.history[newest..].copy_from_slice(&self.obs);
        }
    }

    /// The robot steps the next decision's skill runs for (unless the episode ends first): T, or
    /// a fresh draw cut to what is left of the path (one with a learned termination).
    fn next_chunk_length(&mut self) -> usize {
        match self.switch_time {
            SwitchTime::Learned => 1,
            SwitchTime::Fixed(t) => t,
            SwitchTime::Uniform { min, max, path_length } => {
                let t = min + self.rng.below(max - min + 1);
                t.min(path_length.saturating_sub(self.path_steps))
            }
        }
    }
}

/// The skill a manager's one-hot action picks (the first of equal largest entries).
fn chosen_skill(action: &[f64]) -> usize {
    action.iter().enumerate().fold(0, |best, (i, a)| if *a > action[best] { i } else { best })
}

/// One hierarchy's chunk so far, in [`Env::step_all`].
#[derive(Clone, Copy, Default)]
struct Chunk {
    reward: f64,
    done: bool,
    com: [f64; 2],
    cost: usize,
}

impl<E: Env> Env for HierarchicalEnv<E> {
    fn obs_dim(&self) -> usize {
        self.window * self.inner.obs_dim() + if self.learned() { self.skills.num_skills() } else { 0 }
    }

    fn action_dim(&self) -> usize {
        self.skills.num_skills() + usize::from(self.learned())
    }

    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        let seed = rng.next_u64();
        self.rng = Rng::new(seed);
        self.inner.reset(rng, &mut self.obs);
        for past in self.history.chunks_exact_mut(self.obs.len()) {
            past.copy_from_slice(&self.obs);
        }
        // From a stream of its own, so that the skills' actions draw what a fixed T's would.
        self.running = if self.learned() { Rng::stream(&[seed, 1]).below(self.skills.num_skills()) } else { 0 };
        self.write_obs(obs);
        self.last_cost = 0;
        self.path_steps = 0;
        self.fresh = true;
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        let mut step = [Step { reward: 0.0, done: false, com: [0.0; 2] }];
        Self::step_all(&mut [self], action, obs, &mut step);
        step[0]
    }

    /// Each hierarchy's chunk, with the robot steps of all of them taken together
    /// ([`Env::step_unsensed_all`] of the task: the simulations in vector lanes) while their
    /// skills run; a hierarchy whose chunk ends drops out. Bitwise [`Env::step`] of each.
    fn step_all(envs: &mut [&mut Self], actions: &[f64], obs: &mut [f64], steps: &mut [Step]) {
        let Some(first) = envs.first() else { return };
        let (k_dim, out_od) = (first.action_dim(), first.obs_dim());
        let (od, ad) = (first.inner.obs_dim(), first.inner.action_dim());
        let d = first.skills.obs_dim();
        let n = envs.len();
        let skill: Vec<usize> = (0..n).map(|i| envs[i].skill_for(&actions[i * k_dim..(i + 1) * k_dim])).collect();
        let length: Vec<usize> = envs.iter_mut().map(|e| e.next_chunk_length()).collect();
        // Robot steps the transition policy drives at the start of each chunk: after a switch
        // (none at all without a transition policy).
        let transition: Vec<usize> = if envs.iter().any(|e| e.transition.is_some()) {
            (0..n)
                .map(|i| match &envs[i].transition {
                    Some(t) if !envs[i].fresh && skill[i] != envs[i].running => t.steps(),
                    _ => 0,
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut chunk: Vec<Chunk> = envs.iter().map(|e| Chunk { com: e.inner.com(), ..Chunk::default() }).collect();
        let (mut robot_actions, mut next) = (vec![0.0; n * ad], vec![0.0; n * od]);
        let mut robot_steps = vec![Step { reward: 0.0, done: false, com: [0.0; 2] }; n];
        let mut running: Vec<usize> = Vec::with_capacity(n);
        loop {
            running.clear();
            running.extend((0..n).filter(|&i| chunk[i].cost < length[i] && !chunk[i].done));
            if running.is_empty() {
                break;
            }
            let m = running.len();
            for (j, &i) in running.iter().enumerate() {
                let e = &mut *envs[i];
                match &e.transition {
                    Some(t) if chunk[i].cost < transition[i] => {
                        t.act(
                            skill[i],
                            &e.obs[..d],
                            &mut e.transition_input,
                            &mut e.rng,
                            &mut e.scratch,
                            &mut e.action,
                        );
                        if t.corrects_the_next_skill() {
                            e.skills.add_mean(skill[i], &e.obs[..d], &mut e.scratch, &mut e.action);
                        }
                    }
                    _ => e.skills.act(skill[i], &e.obs[..d], &mut e.rng, &mut e.scratch, &mut e.action),
                }
                robot_actions[j * ad..(j + 1) * ad].copy_from_slice(&e.action);
            }
            {
                let mut inners: Vec<&mut E> = envs
                    .iter_mut()
                    .zip(chunk.iter().zip(&length))
                    .filter(|(_, (c, l))| c.cost < **l && !c.done)
                    .map(|(e, _)| &mut e.inner)
                    .collect();
                E::step_unsensed_all(&mut inners, &robot_actions[..m * ad], &mut next[..m * od], &mut robot_steps[..m]);
            }
            for (j, &i) in running.iter().enumerate() {
                let (e, s, c) = (&mut *envs[i], robot_steps[j], &mut chunk[i]);
                e.next.copy_from_slice(&next[j * od..(j + 1) * od]);
                std::mem::swap(&mut e.obs, &mut e.next);
                c.reward += s.reward;
                c.done = s.done;
                c.com = s.com;
                c.cost += 1;
                e.remember_obs();
                if let Some(t) = &mut e.trace {
                    t.push((c.com, skill[i]));
                }
                if let Some(a) = &mut e.action_trace {
                    a.extend_from_slice(&e.action);
                }
            }
        }
        for (i, e) in envs.iter_mut().enumerate() {
            e.inner.sense(&mut e.obs);
            e.running = skill[i];
            e.fresh = false;
            e.write_obs(&mut obs[i * out_od..(i + 1) * out_od]);
            e.last_cost = chunk[i].cost;
            e.path_steps += chunk[i].cost;
            steps[i] = Step { reward: chunk[i].reward, done: chunk[i].done, com: chunk[i].com };
        }
    }

    fn com(&self) -> [f64; 2] {
        self.inner.com()
    }

    fn last_step_cost(&self) -> usize {
        self.last_cost
    }

    fn path_spent(&self) -> bool {
        matches!(self.switch_time, SwitchTime::Uniform { path_length, .. } if self.path_steps >= path_length)
    }

    fn caught(&self) -> [usize; 2] {
        self.inner.caught()
    }
}
