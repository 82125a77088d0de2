//! The skill search on a real maze (`snn4hrl skill-search`): could any sequence of a skill set's
//! skills, one every T robot steps within the maze's path length, reach the goal from the start?
//! The beam search of [`crate::skill_search`] over the task's physics and walls, with the skills'
//! sampled actions as in a hierarchy. The sequence found is replayed from the start to check it
//! (and to count CoM positions inside walls); if none reaches the goal, the one that ended
//! nearest to it along the free space. That tells "these skills cannot" apart from "the manager
//! did not find it".

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Result;
use snn4hrl_algo::hierarchy::SkillSet;
use snn4hrl_algo::sampler::GaussianScratch;
use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::{MazeConfig, MazeId, MazeLayout, ObservationKind, Rect, Robot, TaskConfig, TaskEnv};

use crate::error::InputError;
use crate::plot::{self, Arena, ColouredPath};
use crate::skill_search::{Branching, DistanceField, Found, Outcome, Settings, search, stream_key};
use crate::{presets, skills};

/// What to search.
#[derive(Clone, Debug)]
pub struct Request {
    /// Skills: an SNN run or a Multi-policy skill set.
    pub skills: PathBuf,
    /// The maze.
    pub maze: MazeId,
    /// Cell size s (default: the paper's, Swimmer 2, Snake 7).
    pub cell_size: Option<f64>,
    /// Robot steps per decision T (default: the hierarchy preset's, 500).
    pub switch_time: Option<usize>,
    /// Robot steps in all (default: the hierarchy preset's path length scaled with s).
    pub path_length: Option<usize>,
    /// States kept per decision.
    pub beam: usize,
    /// Seed of the skills' action noise.
    pub seed: u64,
    /// Worker threads; the result does not depend on them.
    pub threads: usize,
}

/// A search set up on its maze, ready to run.
pub struct MazeSearch {
    workers: Vec<MazeBranching>,
    field: DistanceField,
    settings: Settings,
    layout: MazeLayout,
    robot: Robot,
    kind: &'static str,
    request: Request,
}

/// What a search found, replayed from the start.
pub struct Searched {
    /// The search's best state and its counts.
    pub found: Found,
    /// The replay of its sequence from the start, one path per decision coloured by skill.
    pub segments: Vec<ColouredPath>,
    /// Whether the replay reaches the goal too.
    pub replayed: bool,
    /// Replay steps whose CoM is inside a wall square.
    pub in_wall: usize,
}

/// A maze task seen through frozen skills, branched from saved states (qpos, qvel, observation).
struct MazeBranching {
    env: TaskEnv,
    skills: Arc<SkillSet>,
    robot_obs: usize,
    seed: u64,
    scratch: GaussianScratch,
    action: Vec<f64>,
    next: Vec<f64>,
}

/// A saved maze state.
#[derive(Clone)]
struct Saved {
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    obs: Vec<f64>,
}

impl MazeBranching {
    fn save(&mut self, obs: Vec<f64>) -> Saved {
        let sim = self.env.sim_mut();
        Saved { qpos: sim.qpos().to_vec(), qvel: sim.qvel().to_vec(), obs }
    }

    /// Runs skill `k` for one decision of at most `budget` steps from the current state with
    /// observation `obs`; the CoM after each step goes to `trace` if given.
    fn decide(
        &mut self,
        obs: &mut Vec<f64>,
        key: &[u64],
        k: usize,
        budget: usize,
        mut trace: Option<&mut Vec<[f64; 2]>>,
    ) -> (usize, bool) {
        let mut rng = Rng::stream(key);
        let mut steps = 0;
        while steps < budget {
            self.skills.act(k, &obs[..self.robot_obs], &mut rng, &mut self.scratch, &mut self.action);
            // The skills read only the robot's part of the observation: no sensors needed.
            let s = self.env.step_unsensed(&self.action, &mut self.next);
            std::mem::swap(obs, &mut self.next);
            steps += 1;
            if let Some(t) = trace.as_deref_mut() {
                t.push(s.com);
            }
            if s.done {
                return (steps, s.reward > 0.0);
            }
        }
        (steps, false)
    }

    fn restart(&mut self) -> Vec<f64> {
        let mut obs = vec![0.0; self.env.obs_dim()];
        self.env.reset(&mut Rng::stream(&[self.seed, 0x5747]), &mut obs);
        obs
    }
}

impl Branching for MazeBranching {
    type State = Saved;

    fn start(&mut self) -> (Saved, [f64; 2]) {
        let obs = self.restart();
        let com = self.env.com();
        (self.save(obs), com)
    }

    fn expand(&mut self, from: &Saved, key: &[u64], k: usize, budget: usize) -> Outcome<Saved> {
        self.env.sim_mut().set_state(&from.qpos, &from.qvel);
        let mut obs = from.obs.clone();
        let (steps, reached) = self.decide(&mut obs, key, k, budget, None);
        let com = self.env.com();
        Outcome { state: self.save(obs), com, steps, reached }
    }
}

impl MazeSearch {
    /// The search of `request`, its workers on their maze.
    pub fn new(request: &Request) -> Result<MazeSearch> {
        if request.beam == 0 || request.switch_time == Some(0) || request.path_length == Some(0) {
            return Err(InputError::new("--beam, --switch-time and --path-length must be ≥ 1").into());
        }
        let loaded = skills::load_frozen(&request.skills, "skill-search")?;
        let robot: Robot = loaded.robot.parse().map_err(|e: snn4hrl_envs::EnvError| InputError::new(e.to_string()))?;
        let hier = presets::find(&format!("{}-{}-hier", robot.name(), request.maze.name()))?.config;
        let mut task = MazeConfig::paper(robot, request.maze);
        let paper_cell = task.cell_size;
        if let Some(s) = request.cell_size {
            if !(s.is_finite() && s > 0.0 && s <= 100.0) {
                return Err(InputError::new(format!("--cell-size must be in (0, 100], got {s}")).into());
            }
            task.cell_size = s;
        }
        let s = task.cell_size;
        let switch_time = request.switch_time.unwrap_or(hier.switch_time);
        let path_length =
            request.path_length.unwrap_or_else(|| (hier.max_path_length as f64 * s / paper_cell).round() as usize);
        let set = Arc::new(loaded.set);
        let robot_obs = robot.obs_dim(ObservationKind::Ego);
        if set.obs_dim() != robot_obs {
            return Err(InputError::new(format!(
                "{}: the skills observe {} values, the {} maze gives the robot {robot_obs}",
                request.skills.display(),
                set.obs_dim(),
                robot.name()
            ))
            .into());
        }
        let workers = crate::setup::envs(TaskConfig::Maze(task), request.threads)?
            .into_iter()
            .map(|env| MazeBranching {
                action: vec![0.0; env.action_dim()],
                next: vec![0.0; env.obs_dim()],
                env,
                skills: set.clone(),
                robot_obs,
                seed: request.seed,
                scratch: GaussianScratch::default(),
            })
            .collect();
        let layout = MazeLayout::new(request.maze, s);
        let walls = layout.walls();
        let bounds = walls.iter().fold(
            Rect { x0: f64::INFINITY, x1: f64::NEG_INFINITY, y0: f64::INFINITY, y1: f64::NEG_INFINITY },
            |b, w| Rect { x0: b.x0.min(w.x0), x1: b.x1.max(w.x1), y0: b.y0.min(w.y0), y1: b.y1.max(w.y1) },
        );
        let field = DistanceField::new(bounds, &walls, layout.goal(), s / 8.0);
        let settings = Settings {
            skills: set.num_skills(),
            switch_time,
            path_length,
            beam: request.beam,
            diversity_cell: s / 4.0,
            seed: request.seed,
        };
        Ok(MazeSearch { workers, field, settings, layout, robot, kind: loaded.kind, request: request.clone() })
    }

    /// Decisions the search makes at most.
    pub fn max_decisions(&self) -> usize {
        self.settings.path_length.div_ceil(self.settings.switch_time)
    }

    /// Runs the search, calling `progress` after each decision with the distance of the nearest
    /// state to the goal, then replays the sequence found from the start.
    pub fn run(&mut self, mut progress: impl FnMut(f64)) -> Searched {
        let found = search(&mut self.workers, &self.field, self.settings, |_, nearest| progress(nearest));
        let (seed, switch_time, path_length) =
            (self.request.seed, self.settings.switch_time, self.settings.path_length);
        // Replay from the start without saved states: what a manager choosing these skills sees.
        let w = &mut self.workers[0];
        let mut obs = w.restart();
        let mut segments = vec![ColouredPath { latent: 0, points: vec![w.env.com()] }];
        let mut replayed = false;
        let skills = &found.best.skills;
        for (d, &k) in skills.iter().enumerate() {
            let key = stream_key(seed, &skills[..d], k);
            let mut points = vec![*segments.last().and_then(|s| s.points.last()).expect("a point")];
            let (_, reached) =
                w.decide(&mut obs, &key, k, switch_time.min(path_length - d * switch_time), Some(&mut points));
            segments.push(ColouredPath { latent: k, points });
            replayed = reached;
        }
        segments.remove(0);
        // The CoM of a robot that went through a wall would be inside one.
        let walls = self.layout.walls();
        let in_wall = segments.iter().flat_map(|s| &s.points).filter(|p| walls.iter().any(|w| w.contains(**p))).count();
        Searched { found, segments, replayed, in_wall }
    }

    /// Draws the replay of `searched` over the maze into `png`.
    pub fn draw(&self, searched: &Searched, png: &Path) -> Result<()> {
        let s = self.layout.cell_size();
        let title = format!(
            "{} — {} skills on {} (s = {s}): {}",
            self.robot.name(),
            self.kind,
            self.request.maze.name(),
            sequence(&searched.found)
        );
        let arena = Arena { walls: self.layout.walls(), goal: Some(self.layout.goal()) };
        plot::visitation_png(png, &title, &searched.segments, self.settings.skills, &arena, "skill")
    }
}

/// The line that says what is searched.
impl fmt::Display for MazeSearch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (st, pl) = (self.settings.switch_time, self.settings.path_length);
        write!(
            f,
            "skill search: {} {} skills from {} on {} (s = {}), {} decisions of T = {st} (path ≤ {pl} steps), beam {}, seed {}",
            self.settings.skills,
            self.kind,
            self.request.skills.display(),
            self.request.maze.name(),
            self.layout.cell_size(),
            self.max_decisions(),
            self.settings.beam,
            self.settings.seed
        )
    }
}

/// The skills of the best sequence, space-separated.
fn sequence(found: &Found) -> String {
    found.best.skills.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(" ")
}

/// What was found: the sequence that reached the goal, or the nearest; and the walls check.
impl fmt::Display for Searched {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let b = &self.found.best;
        if b.reached {
            writeln!(
                f,
                "reached the goal after {} decisions ({} robot steps): skills {}; a replay from the start {}",
                b.skills.len(),
                b.steps,
                sequence(&self.found),
                if self.replayed {
                    "reaches it too"
                } else {
                    "does NOT reach it (saved states differ from a continuous run)"
                }
            )?;
        } else {
            writeln!(
                f,
                "no sequence reached the goal within the search ({} decisions expanded); the nearest ended {:.2} from the \
                 goal along the free space (the start is {:.2}), at ({:.2}, {:.2}), after skills {}",
                self.found.expansions,
                b.distance,
                self.found.start_distance,
                b.com[0],
                b.com[1],
                sequence(&self.found)
            )?;
        }
        write!(f, "CoM inside a wall square at {} of the replay's steps", self.in_wall)
    }
}
