//! One environment of a task, configured as a run configures it: the task itself, or the
//! manager's view of it over a frozen skill set (`hier`'s environment).

use std::path::Path;

use snn4hrl_algo::hierarchy::{HierarchicalEnv, SwitchTime};
use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::{TaskConfig, TaskEnv};

use crate::train::manager::hier_envs;
use crate::{presets, setup};

/// The environment: the task itself, or the manager's view of it over skills. (One per task, so
/// the size of the larger variant costs nothing worth a box.)
#[allow(clippy::large_enum_variant)]
enum Inner {
    Plain(TaskEnv),
    Skills(HierarchicalEnv<TaskEnv>),
}

impl Inner {
    fn env(&self) -> &dyn Env {
        match self {
            Inner::Plain(e) => e,
            Inner::Skills(e) => e,
        }
    }

    fn env_mut(&mut self) -> &mut dyn Env {
        match self {
            Inner::Plain(e) => e,
            Inner::Skills(e) => e,
        }
    }

    #[cfg(feature = "render")]
    fn task_mut(&mut self) -> &mut TaskEnv {
        match self {
            Inner::Plain(e) => e,
            Inner::Skills(e) => e.inner_mut(),
        }
    }

    #[cfg(feature = "render")]
    fn sim_mut(&mut self) -> &mut snn4hrl_envs::Sim {
        self.task_mut().sim_mut()
    }
}

/// One environment of a task, with the settings a run would give it.
pub struct Task {
    env: Inner,
    config: TaskConfig,
    max_path_length: usize,
    /// Skills, switch time and `switch_time_max` when the actions choose skills.
    skills: Option<(usize, usize, usize)>,
    /// Task observations in one observation: the last `switch_time` over skills for a GRU
    /// manager (`manager_network = gru`), else 1.
    window: usize,
    rng: Rng,
}

/// What one [`Task::step`] returns besides the observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskStep {
    /// The task reward.
    pub reward: f64,
    /// The task ended the episode (a maze goal reached, the Ant fallen in Gather, no objects
    /// left); the path-length cut is not reported here.
    pub done: bool,
    /// Centre of mass (x, y) of the robot after the step.
    pub com: [f64; 2],
    /// Gather's apples and bombs caught so far in the episode (`[0, 0]` elsewhere).
    pub caught: [usize; 2],
    /// Robot steps the step took: 1, or up to the switch time over skills.
    pub robot_steps: usize,
    /// Over skills with a random switch time, the path's `max_path_length` robot steps are
    /// spent: the path is cut here (a truncation, not the task's end).
    pub path_spent: bool,
}

impl Task {
    /// The task of `preset` after `overrides` (`key=value`, as `--set`): every key of a run's
    /// configuration is accepted and checked as the command line checks it; a bad one is an
    /// error with the command line's one-line message.
    pub fn new(preset: &str, overrides: &[String]) -> Result<Task, String> {
        Ok(Task::several(preset, overrides, None, 1)?.pop().expect("one task"))
    }

    /// The manager's view of the task over the frozen skills in `skills` (an SNN run or a
    /// Multi-policy set, as `--skills`): an action chooses a skill (the largest entry), which runs
    /// for the switch time (`switch_time`; the `*-hier` presets set it), as `snn4hrl hier`
    /// trains on it.
    pub fn with_skills(preset: &str, overrides: &[String], skills: &Path) -> Result<Task, String> {
        Ok(Task::several(preset, overrides, Some(skills), 1)?.pop().expect("one task"))
    }

    /// `n` environments of the task (over `skills` if given), sharing one compiled model.
    pub(super) fn several(
        preset: &str,
        overrides: &[String],
        skills: Option<&Path>,
        n: usize,
    ) -> Result<Vec<Task>, String> {
        let config = presets::configured(preset, overrides).map_err(|e| e.to_string())?;
        let resolved = config.resolve().map_err(|e| e.to_string())?;
        let message = |e: anyhow::Error| format!("{e:#}");
        let envs: Vec<Inner> = match skills {
            None => setup::envs(resolved.task, n).map_err(message)?.into_iter().map(Inner::Plain).collect(),
            Some(dir) => {
                if config.switch_time == 0 || config.task == "pretrain" {
                    return Err("skills need a downstream task (maze0…maze3, gather) and switch_time ≥ 1".into());
                }
                if config.switch() == SwitchTime::Learned {
                    return Err("termination = learned is trained with `snn4hrl hier`; SkillEnv offers a fixed or random switch time only".into());
                }
                if config.fine_tune != "none" {
                    return Err("fine_tune = joint is trained with `snn4hrl hier`; SkillEnv runs frozen skills".into());
                }
                let (envs, _) = hier_envs(&resolved, &config, dir, n).map_err(message)?;
                envs.into_iter().map(Inner::Skills).collect()
            }
        };
        let skills = skills.map(|_| (envs[0].env().action_dim(), config.switch_time, config.switch_time_max));
        // Over skills a path is ⌈L / T⌉ manager decisions, as `hier` samples it (with a random
        // T at most ⌈L / T_min⌉: the path is cut at L robot steps first, `path_spent`).
        let max_path_length = match skills {
            None => resolved.trainer.max_path_length,
            Some(_) => config.manager_path_length(),
        };
        let window = if skills.is_some() { config.manager_window() } else { 1 };
        Ok(envs
            .into_iter()
            .map(|env| Task { env, config: resolved.task, max_path_length, skills, window, rng: Rng::new(0) })
            .collect())
    }

    /// Number of skills, the switch time (T_min with a random T) and `switch_time_max` (0: T is
    /// fixed), when the actions choose skills.
    pub fn skills(&self) -> Option<(usize, usize, usize)> {
        self.skills
    }

    /// Task observations one observation holds, oldest first: over skills with
    /// `manager_network = gru` those after each of the last `switch_time` robot steps (a
    /// recurrent manager's input), else 1.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Length of the observation.
    pub fn obs_dim(&self) -> usize {
        self.env.env().obs_dim()
    }

    /// Length of the action (policy space, `[-1, 1]` per entry; scaled to the control range).
    pub fn action_dim(&self) -> usize {
        self.env.env().action_dim()
    }

    /// The run's maximum path length in this task's steps, where a path is cut: robot steps,
    /// or over skills `⌈max_path_length / switch_time⌉` manager decisions (as `hier`).
    pub fn max_path_length(&self) -> usize {
        self.max_path_length
    }

    /// `pretrain`, `maze` or `gather`.
    pub fn kind(&self) -> &'static str {
        self.config.kind()
    }

    /// The sensor readings at the end of the observation, each in `[0, 1]` (the maze rays'
    /// walls and goals, Gather's apple and bomb bins; none in pre-training). The robot's own
    /// part before them is unbounded.
    pub fn sensor_dim(&self) -> usize {
        match self.config {
            TaskConfig::Pretrain(_) => 0,
            TaskConfig::Maze(c) => 2 * c.n_rays,
            TaskConfig::Gather(c) => 2 * c.n_bins,
        }
    }

    /// Centre of mass (x, y) of the robot in the current state.
    pub fn com(&self) -> [f64; 2] {
        self.env.env().com()
    }

    /// Starts an episode into `obs`; with `seed`, the start state and every later reset's are
    /// drawn from a fresh stream `Rng::new(seed)`, otherwise the stream goes on.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) {
        if let Some(s) = seed {
            self.rng = Rng::new(s);
        }
        self.env.env_mut().reset(&mut self.rng, obs);
    }

    /// Applies `action` and writes the next observation into `obs`.
    pub fn step(&mut self, action: &[f64], obs: &mut [f64]) -> TaskStep {
        let env = self.env.env_mut();
        let s = env.step(action, obs);
        TaskStep {
            reward: s.reward,
            done: s.done,
            com: s.com,
            caught: env.caught(),
            robot_steps: env.last_step_cost(),
            path_spent: env.path_spent(),
        }
    }

    /// Seconds of simulated time per robot step (timestep × frame skip).
    #[cfg(feature = "render")]
    pub fn dt(&mut self) -> f64 {
        self.env.sim_mut().step_seconds()
    }

    /// An offscreen renderer of `width × height` frames for this task (see [`Task::frame`]).
    #[cfg(feature = "render")]
    pub fn renderer(&mut self, width: usize, height: usize) -> Result<snn4hrl_envs::Renderer, String> {
        snn4hrl_envs::Renderer::new(self.env.sim_mut(), width, height).map_err(|e| e.to_string())
    }

    /// The current state as an RGB frame of `renderer`'s size, `height × width × 3` bytes from
    /// the top row, showing the task ([`TaskEnv::scene`]: a maze from above, Gather's apples and
    /// bombs). (The renderer holds a GL context, which stays on its thread; a task does not.)
    #[cfg(feature = "render")]
    pub fn frame(&mut self, renderer: &mut snn4hrl_envs::Renderer) -> Result<Vec<u8>, String> {
        let task = self.env.task_mut();
        let scene = task.scene();
        renderer.frame(task.sim_mut(), &scene).map_err(|e| e.to_string())
    }
}
