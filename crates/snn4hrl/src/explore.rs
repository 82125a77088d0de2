//! The paper's exploration figure (§6, Figure 4; `snn4hrl explore`): robot steps from the
//! origin, in paths that each restart at the origin (default: the robot's maze path length, as a
//! downstream task samples them) or one long rollout that is never reset, with either
//! * Gaussian actions `a ~ N(0, I)` at every step (the exploration a flat policy starts with),
//!   or
//! * a manager that picks a skill uniformly at random every T steps and runs it (an SNN run, or
//!   a Multi-policy skill set), actions sampled from the skill;
//!
//! drawn with the CoM coloured by the running skill, axes fitted to the data, and the bounding
//! box of the visited CoM printed. The paper's claim that Gaussian actions keep the Swimmer
//! inside [−2, 2]² fails for one unbroken rollout and nearly holds for restarted paths
//! (docs/RESULTS.md), so both are here.

use std::fmt;
use std::path::{Path, PathBuf};

use anyhow::Result;
use snn4hrl_algo::hierarchy::SkillSet;
use snn4hrl_algo::sampler::GaussianScratch;
use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::{PretrainConfig, Robot, TaskConfig};

use crate::error::InputError;
use crate::plot::{self, ColouredPath};
use crate::{presets, setup, skills};

/// What to explore with.
#[derive(Clone, Debug)]
pub struct Request {
    /// Skills a uniformly random manager switches (an SNN run or a Multi-policy skill set);
    /// `None`: Gaussian actions.
    pub skills: Option<PathBuf>,
    /// Robot of the Gaussian rollout (with skills, the skills' robot).
    pub robot: String,
    /// Robot steps in all.
    pub steps: usize,
    /// Steps between the manager's random skill choices.
    pub switch_time: usize,
    /// Steps of each path, each from the origin (`None`: the robot's downstream path length).
    pub path_length: Option<usize>,
    /// One unbroken rollout, never reset.
    pub unbroken: bool,
    /// Seed of the rollout.
    pub seed: u64,
    /// Physics (`planar` or `mujoco`; default: the robot's).
    pub physics: Option<String>,
}

impl Request {
    /// Where the plot goes unless told: `DIR/explore.png` beside the skills, or
    /// `explore-gaussian-ROBOT.png`.
    pub fn default_plot(&self) -> PathBuf {
        match &self.skills {
            Some(dir) => dir.join("explore.png"),
            None => PathBuf::from(format!("explore-gaussian-{}.png", self.robot)),
        }
    }
}

/// What an exploration visited.
pub struct Exploration {
    /// The CoM's path, one piece per skill choice (or per path), coloured by skill.
    pub segments: Vec<ColouredPath>,
    /// The corners of the box the CoM visited.
    pub bounds: [[f64; 2]; 2],
    /// Skills (1 for Gaussian actions).
    pub skills: usize,
    /// How it was sampled, e.g. "1000000 steps in paths of 10000 from the origin".
    pub sampling: String,
    /// What acted, e.g. "Gaussian actions μ = 0, Σ = I".
    pub label: String,
    /// The robot.
    pub robot: Robot,
    /// Where the substeps ran (the physics and its counts).
    pub physics: String,
}

/// Rolls out `request` (see the module), calling `progress` with the steps done every thousand.
pub fn explore(request: &Request, mut progress: impl FnMut(u64)) -> Result<Exploration> {
    if request.steps == 0 || request.switch_time == 0 || request.path_length == Some(0) {
        return Err(InputError::new("--steps, --switch-time and --path-length must be ≥ 1").into());
    }
    let mut rng = Rng::stream(&[request.seed, 0xE8_F10E]);
    let (robot, skills, label): (Robot, Option<SkillSet>, String) = match &request.skills {
        Some(dir) => {
            let loaded = skills::load_frozen(dir, "explore")?;
            let robot: Robot =
                loaded.robot.parse().map_err(|e: snn4hrl_envs::EnvError| InputError::new(e.to_string()))?;
            let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let label = format!("random manager over {} {name} (T = {})", loaded.kind, request.switch_time);
            (robot, Some(loaded.set), label)
        }
        None => {
            let robot: Robot =
                request.robot.parse().map_err(|e: snn4hrl_envs::EnvError| InputError::new(e.to_string()))?;
            (robot, None, "Gaussian actions μ = 0, Σ = I".to_string())
        }
    };
    let path_length = match (request.unbroken, request.path_length) {
        (true, _) => request.steps,
        (false, Some(n)) => n,
        (false, None) => downstream_path_length(robot)?,
    };
    let sampling = if request.unbroken {
        format!("one unbroken rollout of {} steps", request.steps)
    } else {
        format!("{} steps in paths of {path_length} from the origin", request.steps)
    };
    // Skills are pre-trained on the ego observation, which is what the pre-training task gives.
    let mut task = PretrainConfig::new(robot);
    if let Some(p) = &request.physics {
        task.physics = p.parse().map_err(InputError::new)?;
    }
    let mut env = setup::envs(TaskConfig::Pretrain(task), 1)?.pop().expect("one env");
    let (obs_dim, action_dim) = (env.obs_dim(), env.action_dim());
    let mut obs = vec![0.0; obs_dim];
    let mut next = vec![0.0; obs_dim];
    let mut action = vec![0.0; action_dim];
    env.reset(&mut rng, &mut obs);
    let mut scratch = GaussianScratch::default();
    let mut segments: Vec<ColouredPath> = Vec::new();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut skill = 0;
    for t in 0..request.steps {
        let in_path = t % path_length;
        if in_path == 0 && t > 0 {
            env.reset(&mut rng, &mut obs);
        }
        if in_path % request.switch_time == 0 {
            if let Some(set) = &skills {
                skill = rng.below(set.num_skills());
            }
            let start = match segments.last().and_then(|s| s.points.last().copied()) {
                Some(end) if in_path > 0 => end,
                _ => env.com(),
            };
            segments.push(ColouredPath { latent: skill, points: vec![start] });
        }
        match &skills {
            Some(set) => set.act(skill, &obs, &mut rng, &mut scratch, &mut action),
            None => action.iter_mut().for_each(|a| *a = rng.normal()),
        }
        let step = env.step(&action, &mut next);
        std::mem::swap(&mut obs, &mut next);
        for i in 0..2 {
            lo[i] = lo[i].min(step.com[i]);
            hi[i] = hi[i].max(step.com[i]);
        }
        segments.last_mut().expect("a segment").points.push(step.com);
        if t % 1000 == 999 {
            progress(t as u64 + 1);
        }
    }
    let physics = format!("physics {}: {}", task.physics.name(), env.sim_mut().substep_counts().summary());
    let k = skills.as_ref().map(|s| s.num_skills()).unwrap_or(1);
    Ok(Exploration { segments, bounds: [lo, hi], skills: k, sampling, label, robot, physics })
}

impl Exploration {
    /// Draws the CoM coloured by skill into `png`, axes fitted to the data.
    pub fn draw(&self, png: &Path) -> Result<()> {
        let title = format!("{} — {}, {}", self.robot.name(), self.label, self.sampling);
        plot::visitation_png(png, &title, &self.segments, self.skills, &plot::Arena::default(), "skill")
    }
}

/// The visited box, then where the substeps ran.
impl fmt::Display for Exploration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [lo, hi] = self.bounds;
        writeln!(
            f,
            "visited CoM bounding box: x ∈ [{:.3}, {:.3}], y ∈ [{:.3}, {:.3}] ({}, {})",
            lo[0], hi[0], lo[1], hi[1], self.sampling, self.label
        )?;
        write!(f, "{}", self.physics)
    }
}

/// The maximum path length of the downstream task the exploration is for: the robot's Maze 0
/// (Swimmer 10,000, Snake 35,000), or its Gather where it has no maze (the Ant).
fn downstream_path_length(robot: Robot) -> Result<usize, InputError> {
    let maze = presets::find(&format!("{}-maze0-hier", robot.name()));
    let preset = maze.or_else(|_| presets::find(&format!("{}-gather-hier", robot.name())))?;
    Ok(preset.config.max_path_length)
}
