//! `snn4hrl skill-search --skills DIR [--maze maze0] [--cell-size S]`: could any sequence of these
//! skills, one every T steps within the maze's path length, reach the goal from the start? The
//! beam search of [`snn4hrl::skill_search`] on the real maze (the task's physics and walls, the
//! skills' sampled actions as in `hier`). It prints the first sequence that reaches the goal
//! (replayed from the start to check it), or that none did within the search and the one that
//! ended nearest to the goal along the free space. That tells "these skills cannot" apart from
//! "the manager did not find it".

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Result;
use snn4hrl_algo::hierarchy::SkillSet;
use snn4hrl_algo::sampler::GaussianScratch;
use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::{MazeConfig, MazeId, MazeLayout, ObservationKind, Rect, Robot, TaskConfig, TaskEnv};

use snn4hrl::error::InputError;
use snn4hrl::plot::{self, Arena, ColouredPath};
use snn4hrl::skill_search::{Branching, DistanceField, Outcome, Settings, search, stream_key};
use snn4hrl::{presets, resources, setup, skills};

/// Arguments of `snn4hrl skill-search`.
#[derive(clap::Args)]
pub struct Args {
    /// Skills: an SNN run or a Multi-policy skill set.
    #[arg(long, value_name = "DIR")]
    pub skills: PathBuf,
    /// Maze: maze0, maze1, maze2 or maze3.
    #[arg(long, default_value = "maze0")]
    pub maze: String,
    /// Cell size s (default: the paper's, Swimmer 2, Snake 7; the released code's Swimmer: 3).
    #[arg(long)]
    pub cell_size: Option<f64>,
    /// Robot steps per decision T (default: the hierarchy preset's, 500).
    #[arg(long)]
    pub switch_time: Option<usize>,
    /// Robot steps in all (default: the hierarchy preset's path length scaled with s: 5,000 · s).
    #[arg(long)]
    pub path_length: Option<usize>,
    /// States kept per decision.
    #[arg(long, default_value_t = 64)]
    pub beam: usize,
    /// Seed of the skills' action noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores). The result does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Draw the sequence found (its replay from the start) over the maze into this PNG.
    #[arg(long, value_name = "PNG")]
    pub plot: Option<PathBuf>,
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

/// Runs `snn4hrl skill-search`.
pub fn run(args: Args) -> Result<()> {
    let threads = resources::threads(args.threads)?;
    if args.beam == 0 || args.switch_time == Some(0) || args.path_length == Some(0) {
        return Err(InputError::new("--beam, --switch-time and --path-length must be ≥ 1").into());
    }
    let maze: MazeId = args.maze.parse().map_err(InputError::new)?;
    let loaded = skills::load(&args.skills)?;
    let robot: Robot = loaded.robot.parse().map_err(|e: snn4hrl_envs::EnvError| InputError::new(e.to_string()))?;
    let hier = presets::find(&format!("{}-{}-hier", robot.name(), args.maze))?.config;
    let mut task = MazeConfig::paper(robot, maze);
    let paper_cell = task.cell_size;
    if let Some(s) = args.cell_size {
        if !(s.is_finite() && s > 0.0 && s <= 100.0) {
            return Err(InputError::new(format!("--cell-size must be in (0, 100], got {s}")).into());
        }
        task.cell_size = s;
    }
    let s = task.cell_size;
    let switch_time = args.switch_time.unwrap_or(hier.switch_time);
    let path_length =
        args.path_length.unwrap_or_else(|| (hier.max_path_length as f64 * s / paper_cell).round() as usize);
    let max_decisions = path_length.div_ceil(switch_time);
    let set = Arc::new(loaded.set);
    let robot_obs = robot.obs_dim(ObservationKind::Ego);
    if set.obs_dim() != robot_obs {
        return Err(InputError::new(format!(
            "{}: the skills observe {} values, the {} maze gives the robot {robot_obs}",
            args.skills.display(),
            set.obs_dim(),
            robot.name()
        ))
        .into());
    }
    let mut workers: Vec<MazeBranching> = setup::envs(TaskConfig::Maze(task), threads)?
        .into_iter()
        .map(|env| MazeBranching {
            action: vec![0.0; env.action_dim()],
            next: vec![0.0; env.obs_dim()],
            env,
            skills: set.clone(),
            robot_obs,
            seed: args.seed,
            scratch: GaussianScratch::default(),
        })
        .collect();
    let layout = MazeLayout::new(maze, s);
    let walls = layout.walls();
    let bounds = walls
        .iter()
        .fold(Rect { x0: f64::INFINITY, x1: f64::NEG_INFINITY, y0: f64::INFINITY, y1: f64::NEG_INFINITY }, |b, w| {
            Rect { x0: b.x0.min(w.x0), x1: b.x1.max(w.x1), y0: b.y0.min(w.y0), y1: b.y1.max(w.y1) }
        });
    let field = DistanceField::new(bounds, &walls, layout.goal(), s / 8.0);
    let settings = Settings {
        skills: set.num_skills(),
        switch_time,
        path_length,
        beam: args.beam,
        diversity_cell: s / 4.0,
        seed: args.seed,
    };
    println!(
        "skill search: {} {} skills from {} on {} (s = {s}), {max_decisions} decisions of T = {switch_time} \
         (path ≤ {path_length} steps), beam {}, seed {}",
        set.num_skills(),
        loaded.kind,
        args.skills.display(),
        args.maze,
        args.beam,
        args.seed
    );
    let bar = indicatif::ProgressBar::new(max_decisions as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} decision {pos}/{len} | {msg} | ETA {eta}").expect("template"),
    );
    let found = search(&mut workers, &field, settings, |_, nearest| {
        bar.inc(1);
        bar.set_message(format!("nearest {nearest:.2} from the goal"));
    });
    bar.finish_and_clear();
    let b = &found.best;
    let sequence = b.skills.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(" ");
    // Replay from the start without saved states: what a manager choosing these skills sees.
    let w = &mut workers[0];
    let mut obs = w.restart();
    let mut segments = vec![ColouredPath { latent: 0, points: vec![w.env.com()] }];
    let mut replayed = false;
    for (d, &k) in b.skills.iter().enumerate() {
        let key = stream_key(args.seed, &b.skills[..d], k);
        let mut points = vec![*segments.last().and_then(|s| s.points.last()).expect("a point")];
        let (_, reached) =
            w.decide(&mut obs, &key, k, switch_time.min(path_length - d * switch_time), Some(&mut points));
        segments.push(ColouredPath { latent: k, points });
        replayed = reached;
    }
    // The CoM of a robot that went through a wall would be inside one.
    let in_wall = segments.iter().flat_map(|s| &s.points).filter(|p| walls.iter().any(|w| w.contains(**p))).count();
    if b.reached {
        println!(
            "reached the goal after {} decisions ({} robot steps): skills {sequence}; a replay from the start {}",
            b.skills.len(),
            b.steps,
            if replayed { "reaches it too" } else { "does NOT reach it (saved states differ from a continuous run)" }
        );
    } else {
        println!(
            "no sequence reached the goal within the search ({} decisions expanded); the nearest ended {:.2} from the \
             goal along the free space (the start is {:.2}), at ({:.2}, {:.2}), after skills {sequence}",
            found.expansions, b.distance, found.start_distance, b.com[0], b.com[1]
        );
    }
    println!("CoM inside a wall square at {in_wall} of the replay's steps");
    if let Some(png) = &args.plot {
        let title = format!("{} — {} skills on {} (s = {s}): {sequence}", robot.name(), loaded.kind, args.maze);
        plot::visitation_png(
            png,
            &title,
            &segments[1..],
            set.num_skills(),
            &Arena { walls, goal: Some(layout.goal()) },
            "skill",
        )?;
        println!("path plot: {}", png.display());
    }
    Ok(())
}
