//! The switch practice where a transition policy ([`crate::transition`]) learns (beyond the
//! paper): the pre-training task seen through the frozen skills, switched every T robot steps to
//! another one drawn uniformly. The env's step is one of the transition's robot steps; its last
//! also runs the next skill for the rest of the T steps and reports their rewards and robot steps
//! with it ([`Env::last_step_cost`]). The reward is the pre-training task's, whose episode ends
//! when the robot falls, so a transition that keeps the next skill on its feet and moving earns
//! the most. The observation is the robot's, then a one-hot of the next skill.

use std::sync::Arc;

use snn4hrl_core::{Env, Rng, Step};

use crate::hierarchy::{HierarchyError, SkillSet};
use crate::sampler::GaussianScratch;

/// A skill other than `running` among `k` ≥ 2, uniformly.
fn other_skill(running: usize, k: usize, rng: &mut Rng) -> usize {
    (running + 1 + rng.below(k - 1)) % k
}

/// What the robot runs at the practice's transition steps, given the env's action.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TransitionAction {
    /// The action given: a transition policy's own (the default).
    #[default]
    Given,
    /// The next skill's mean action plus the action given: a transition that learns a
    /// correction to the next skill (`transition_start = next-skill`).
    CorrectedSkill,
    /// The next skill's own action, the one given ignored: the skills alone, switched at once
    /// as the paper's hierarchy switches (the baseline a transition is measured against).
    SkillAlone,
}

/// The pre-training task through frozen skills that switch every T robot steps, where a
/// transition policy learns to drive the first N of each switch (see the module docs).
pub struct SwitchPractice<E: Env> {
    inner: E,
    skills: Arc<SkillSet>,
    /// T: robot steps from one switch to the next.
    every: usize,
    /// N < T: the transition's robot steps after a switch.
    steps: usize,
    /// What the robot runs at those steps.
    transition_action: TransitionAction,
    /// Robot steps per path.
    path_length: usize,
    rng: Rng,
    obs: Vec<f64>,
    /// The next robot observation's buffer.
    spare: Vec<f64>,
    action: Vec<f64>,
    scratch: GaussianScratch,
    /// The skill that ran last, and the one the transition leads to.
    running: usize,
    next: usize,
    /// Transition steps taken since the last switch.
    phase: usize,
    path_steps: usize,
    last_cost: usize,
    /// What the first stretch (the reset's, the first skill alone) earned and cost, and whether
    /// it ended the episode: reported with the first step.
    pending: (f64, usize, bool),
    done: bool,
    trace: Option<Vec<([f64; 2], usize)>>,
}

impl<E: Env> SwitchPractice<E> {
    /// Wraps the pre-training task `inner`, whose observation is the skills' own: a switch every
    /// `every` robot steps, of which the transition drives the first `steps`, in paths of
    /// `path_length` robot steps.
    pub fn new(
        inner: E,
        skills: Arc<SkillSet>,
        every: usize,
        steps: usize,
        path_length: usize,
    ) -> Result<Self, HierarchyError> {
        skills.validate()?;
        if skills.num_skills() < 2 || steps == 0 || steps >= every || every > path_length {
            return Err(HierarchyError::Transition(format!(
                "practice needs ≥ 2 skills and 1 ≤ N < T ≤ the path's robot steps, got {} skills, N = {steps}, T = {every}, path {path_length}",
                skills.num_skills()
            )));
        }
        if skills.obs_dim() != inner.obs_dim() {
            return Err(HierarchyError::ObsDim { skill: skills.obs_dim(), task: inner.obs_dim() });
        }
        if skills.action_dim() != inner.action_dim() {
            return Err(HierarchyError::ActionDim { skill: skills.action_dim(), task: inner.action_dim() });
        }
        let (od, ad) = (inner.obs_dim(), inner.action_dim());
        Ok(SwitchPractice {
            inner,
            skills,
            every,
            steps,
            transition_action: TransitionAction::Given,
            path_length,
            rng: Rng::new(0),
            obs: vec![0.0; od],
            spare: vec![0.0; od],
            action: vec![0.0; ad],
            scratch: GaussianScratch::default(),
            running: 0,
            next: 0,
            phase: 0,
            path_steps: 0,
            last_cost: 0,
            pending: (0.0, 0, false),
            done: false,
            trace: None,
        })
    }

    /// Starts recording the robot's CoM at every robot step with the skill it serves: the one
    /// running, or during a transition the one it leads to (plots).
    pub fn record_trace(&mut self) {
        self.trace = Some(Vec::new());
    }

    /// The recorded (CoM, skill) pairs since the last call.
    pub fn take_trace(&mut self) -> Vec<([f64; 2], usize)> {
        self.trace.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// The skill that ran last and the one the transition now leads to.
    pub fn skills_around(&self) -> (usize, usize) {
        (self.running, self.next)
    }

    /// Sets what the robot runs at the transition steps.
    pub fn set_transition_action(&mut self, what: TransitionAction) {
        self.transition_action = what;
    }

    /// The robot's action at a transition step, from the env's `action`, into `self.action`.
    fn transition_step_action(&mut self, action: &[f64]) {
        match self.transition_action {
            TransitionAction::Given => self.action.copy_from_slice(action),
            TransitionAction::CorrectedSkill => {
                self.action.copy_from_slice(action);
                self.skills.add_mean(self.next, &self.obs, &mut self.scratch, &mut self.action);
            }
            TransitionAction::SkillAlone => {
                self.skills.act(self.next, &self.obs, &mut self.rng, &mut self.scratch, &mut self.action)
            }
        }
    }

    /// Runs skill `k` for up to `n` robot steps (fewer if the path's robot steps run out or the
    /// episode ends): the reward, the robot steps, whether it ended, the last CoM.
    fn run_skill(&mut self, k: usize, n: usize) -> (f64, usize, bool, [f64; 2]) {
        let n = n.min(self.path_length.saturating_sub(self.path_steps));
        let (mut reward, mut com) = (0.0, self.inner.com());
        for taken in 0..n {
            self.skills.act(k, &self.obs, &mut self.rng, &mut self.scratch, &mut self.action);
            let s = self.inner.step(&self.action, &mut self.spare);
            std::mem::swap(&mut self.obs, &mut self.spare);
            self.path_steps += 1;
            reward += s.reward;
            com = s.com;
            if let Some(t) = &mut self.trace {
                t.push((com, k));
            }
            if s.done {
                return (reward, taken + 1, true, com);
            }
        }
        (reward, n, false, com)
    }

    fn write_obs(&self, out: &mut [f64]) {
        let od = self.obs.len();
        out[..od].copy_from_slice(&self.obs);
        for (j, o) in out[od..].iter_mut().enumerate() {
            *o = if j == self.next { 1.0 } else { 0.0 };
        }
    }
}

impl<E: Env> Env for SwitchPractice<E> {
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim() + self.skills.num_skills()
    }

    fn action_dim(&self) -> usize {
        self.inner.action_dim()
    }

    /// A fresh episode: the first skill, drawn uniformly, runs its T robot steps alone (what a
    /// hierarchy's first decision does), then the transition to another one begins.
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f64]) {
        self.rng = Rng::new(rng.next_u64());
        self.inner.reset(rng, &mut self.obs);
        self.path_steps = 0;
        self.phase = 0;
        self.done = false;
        let k = self.skills.num_skills();
        self.running = self.rng.below(k);
        let (reward, cost, done, _) = self.run_skill(self.running, self.every);
        self.pending = (reward, cost, done);
        self.next = other_skill(self.running, k, &mut self.rng);
        self.last_cost = 0;
        self.write_obs(obs);
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        let (mut reward, mut cost, fell) = std::mem::take(&mut self.pending);
        if fell || self.done {
            self.last_cost = cost;
            self.done = true;
            self.write_obs(obs);
            return Step { reward, done: true, com: self.inner.com() };
        }
        if self.path_steps >= self.path_length {
            // The first stretch filled the path (T = its robot steps): this step only reports it.
            self.last_cost = cost;
            self.write_obs(obs);
            return Step { reward, done: false, com: self.inner.com() };
        }
        self.transition_step_action(action);
        let s = self.inner.step(&self.action, &mut self.spare);
        std::mem::swap(&mut self.obs, &mut self.spare);
        self.path_steps += 1;
        self.phase += 1;
        if let Some(t) = &mut self.trace {
            t.push((s.com, self.next));
        }
        reward += s.reward;
        cost += 1;
        let (mut done, mut com) = (s.done, s.com);
        if !done && self.phase == self.steps {
            let (r, c, d, at) = self.run_skill(self.next, self.every - self.steps);
            reward += r;
            cost += c;
            done = d;
            if c > 0 {
                com = at;
            }
            self.running = self.next;
            self.next = other_skill(self.running, self.skills.num_skills(), &mut self.rng);
            self.phase = 0;
        }
        self.done = done;
        self.last_cost = cost;
        self.write_obs(obs);
        Step { reward, done, com }
    }

    fn com(&self) -> [f64; 2] {
        self.inner.com()
    }

    fn heading(&self) -> f64 {
        self.inner.heading()
    }

    fn last_step_cost(&self) -> usize {
        self.last_cost
    }

    fn path_spent(&self) -> bool {
        self.path_steps >= self.path_length
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn4hrl_nn::{GaussianPolicy, LatentIntegration, PolicySpec};

    /// A point that moves by its action's first entry along x; observation (x, step count).
    /// It "falls" (ends) once x < −`floor`.
    struct Line {
        x: f64,
        t: f64,
        floor: f64,
    }

    impl Env for Line {
        fn obs_dim(&self) -> usize {
            2
        }
        fn action_dim(&self) -> usize {
            1
        }
        fn reset(&mut self, _rng: &mut Rng, obs: &mut [f64]) {
            (self.x, self.t) = (0.0, 0.0);
            obs.copy_from_slice(&[self.x, self.t]);
        }
        fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
            self.x += action[0];
            self.t += 1.0;
            obs.copy_from_slice(&[self.x, self.t]);
            Step { reward: action[0], done: self.x < -self.floor, com: [self.x, 0.0] }
        }
        fn com(&self) -> [f64; 2] {
            [self.x, 0.0]
        }
    }

    /// A flat policy over `obs_dim` numbers whose action is `push` (its std is 10⁻⁶).
    fn pushing(obs_dim: usize, push: f64) -> (GaussianPolicy, Vec<f64>) {
        let policy = GaussianPolicy::new(PolicySpec {
            obs_dim,
            action_dim: 1,
            hidden: vec![1],
            latent_dim: 0,
            integration: LatentIntegration::None,
        });
        let mut params = vec![0.0; policy.param_count()];
        policy.mlp().output_bias_mut(&mut params)[0] = push;
        *params.last_mut().unwrap() = -30.0;
        (policy, params)
    }

    /// Multi-policy skills over the line's observation, skill k pushing at `pushes[k]`.
    fn skills(pushes: &[f64]) -> Arc<SkillSet> {
        Arc::new(SkillSet::Multi(pushes.iter().map(|&p| pushing(2, p)).collect()))
    }

    #[test]
    fn practice_switches_every_t_and_the_transition_drives_the_first_n() {
        // Skill k pushes at +1 + k; the transition's action is what the test sends.
        let mut env =
            SwitchPractice::new(Line { x: 0.0, t: 0.0, floor: 1e9 }, skills(&[1.0, 2.0, 3.0]), 5, 2, 23).unwrap();
        assert_eq!((env.obs_dim(), env.action_dim()), (5, 1));
        let mut obs = vec![0.0; 5];
        env.reset(&mut Rng::new(7), &mut obs);
        let (first, next) = env.skills_around();
        assert_ne!(first, next);
        // The first skill ran T = 5 steps alone.
        assert!((obs[0] - 5.0 * (1.0 + first as f64)).abs() < 1e-4, "{obs:?}");
        assert_eq!(obs[1], 5.0);
        assert_eq!(&obs[2..], &one_hot(next, 3));
        // Transition step 1: only the robot step of the action; its cost includes the first stretch.
        let s = env.step(&[0.5], &mut obs);
        assert_eq!((env.last_step_cost(), s.done), (6, false));
        assert!((s.reward - (5.0 * (1.0 + first as f64) + 0.5)).abs() < 1e-4);
        assert_eq!(obs[1], 6.0);
        // Step 2 ends the transition: the next skill runs T − N = 3 steps after it.
        let x = obs[0];
        let s = env.step(&[0.25], &mut obs);
        assert_eq!(env.last_step_cost(), 4);
        assert!((obs[0] - (x + 0.25 + 3.0 * (1.0 + next as f64))).abs() < 1e-4);
        assert!((s.reward - (0.25 + 3.0 * (1.0 + next as f64))).abs() < 1e-4);
        let (running, after) = env.skills_around();
        assert_eq!(running, next);
        assert_ne!(after, running);
        assert_eq!(&obs[2..], &one_hot(after, 3));
        // 5 + 5 robot steps so far; two more switches reach 20, then the cut at 23.
        for _ in 0..4 {
            env.step(&[0.0], &mut obs);
        }
        assert_eq!((obs[1], env.path_spent()), (20.0, false));
        env.step(&[0.0], &mut obs);
        env.step(&[0.0], &mut obs);
        assert_eq!(
            (obs[1], env.last_step_cost(), env.path_spent()),
            (23.0, 2, true),
            "the last transition step and the one skill step left"
        );
    }

    #[test]
    fn the_skills_alone_and_a_correction_to_them_run_the_transition_steps() {
        // Skill k pushes at +1 + k. The skills alone: every robot step of a stretch moves by the
        // push of the skill it serves, whatever the action given. A correction: by the push plus
        // the action given.
        for (what, given) in [(TransitionAction::SkillAlone, 7.0), (TransitionAction::CorrectedSkill, 0.5)] {
            let mut env =
                SwitchPractice::new(Line { x: 0.0, t: 0.0, floor: 1e9 }, skills(&[1.0, 2.0, 3.0]), 5, 2, 40).unwrap();
            env.set_transition_action(what);
            let extra = if what == TransitionAction::SkillAlone { 0.0 } else { given };
            let mut obs = vec![0.0; 5];
            env.reset(&mut Rng::new(11), &mut obs);
            let mut expected = 5.0 * (1.0 + env.skills_around().0 as f64);
            for _ in 0..7 {
                let push = 1.0 + env.skills_around().1 as f64;
                env.step(&[given], &mut obs);
                assert!((obs[0] - (expected + push + extra)).abs() < 1e-4, "{what:?}: {obs:?}");
                let s = env.step(&[given], &mut obs);
                expected += 5.0 * push + 2.0 * extra;
                assert!((obs[0] - expected).abs() < 1e-4, "{what:?}: {obs:?} {expected}");
                assert!((s.reward - (4.0 * push + extra)).abs() < 1e-4);
            }
            assert!(env.path_spent());
        }
    }

    #[test]
    fn practice_ends_where_the_robot_falls_and_draws_every_other_skill() {
        // Skills push at −1 and +1; the robot falls below x = −3.5.
        let mut env =
            SwitchPractice::new(Line { x: 0.0, t: 0.0, floor: 3.5 }, skills(&[-1.0, 1.0]), 4, 1, 100).unwrap();
        let mut obs = vec![0.0; 4];
        let mut rng = Rng::new(3);
        let (mut fell_at_reset, mut fell_in_transition) = (0, 0);
        for _ in 0..40 {
            env.reset(&mut rng, &mut obs);
            let (first, next) = env.skills_around();
            assert_eq!(first + next, 1, "with two skills the next is the other one");
            // Skill 0 walks to x = −4 in its first stretch and falls: the first step says so.
            let s = env.step(&[-1.0], &mut obs);
            if first == 0 {
                fell_at_reset += 1;
                assert!(s.done);
                assert_eq!(env.last_step_cost(), 4);
            } else {
                // From x = 4, the transition steps to 3, then skill 0 walks to 0.
                assert!(!s.done && (obs[0] - 0.0).abs() < 1e-4, "{obs:?}");
                // The next transition pushes to −1.5, skill 1 brings it back up: no fall.
                let s = env.step(&[-1.5], &mut obs);
                assert!(!s.done);
                // From 1.5 the transition steps to −1.7, and skill 0 walks it past −3.5 within
                // its stretch: a fall, before the stretch's end.
                let s = env.step(&[-3.2], &mut obs);
                assert!(s.done && env.last_step_cost() < 4);
                fell_in_transition += 1;
            }
        }
        assert!(fell_at_reset > 10 && fell_in_transition > 10, "{fell_at_reset} {fell_in_transition}");
    }

    #[test]
    fn a_first_stretch_that_fills_the_path_takes_no_step_past_it() {
        let mut env =
            SwitchPractice::new(Line { x: 0.0, t: 0.0, floor: 1e9 }, skills(&[1.0, 2.0, 3.0]), 5, 2, 5).unwrap();
        let mut obs = vec![0.0; 5];
        env.reset(&mut Rng::new(7), &mut obs);
        assert!(env.path_spent());
        let s = env.step(&[0.5], &mut obs);
        assert_eq!((obs[1], env.last_step_cost(), s.done), (5.0, 5, false), "the first stretch alone");
        assert!(env.path_spent());
    }

    #[test]
    fn practice_refuses_what_it_cannot_run() {
        assert!(SwitchPractice::new(Line { x: 0.0, t: 0.0, floor: 1.0 }, skills(&[1.0]), 5, 2, 50).is_err());
        let three = skills(&[1.0, 2.0, 3.0]);
        for (every, steps, path) in [(5, 0, 50), (5, 5, 50), (60, 2, 50)] {
            assert!(
                SwitchPractice::new(Line { x: 0.0, t: 0.0, floor: 1.0 }, three.clone(), every, steps, path).is_err()
            );
        }
    }

    fn one_hot(k: usize, n: usize) -> Vec<f64> {
        (0..n).map(|j| if j == k { 1.0 } else { 0.0 }).collect()
    }
}
