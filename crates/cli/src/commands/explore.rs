//! `snn4hrl explore`: the paper's exploration figure (§6, Figure 4): `--steps` robot steps from
//! the origin, in paths of `--path-length` steps that each restart at the origin (default: the
//! robot's maze path length, as a downstream task samples them) or, with `--unbroken`, one long
//! rollout that is never reset, with either
//! * `--gaussian`: actions `a ~ N(0, I)` at every step (the exploration a flat policy starts
//!   with), or
//! * `--skills DIR`: a manager that picks a skill uniformly at random every `--switch-time`
//!   steps and runs it (an SNN run, or a Multi-policy skill set), actions sampled from the skill;
//!
//! drawn with the CoM coloured by the running skill, axes fitted to the data, and the bounding
//! box of the visited CoM printed. The paper's claim that Gaussian actions keep the Swimmer
//! inside [−2, 2]² fails for one unbroken rollout and nearly holds for restarted paths
//! (docs/RESULTS.md), so both are here.

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl_algo::sampler::GaussianScratch;
use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::{PretrainConfig, Robot, TaskConfig};

use snn4hrl::error::InputError;
use snn4hrl::plot::{self, ColouredPath};
use snn4hrl::{presets, setup, skills};

/// Arguments of `snn4hrl explore`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["gaussian", "skills"])))]
pub struct Args {
    /// Gaussian actions with μ = 0, Σ = I.
    #[arg(long)]
    pub gaussian: bool,
    /// Skills a uniformly random manager switches: an SNN run or a Multi-policy skill set.
    #[arg(long, value_name = "DIR")]
    pub skills: Option<PathBuf>,
    /// Robot for `--gaussian` (with `--skills` the run's robot is used).
    #[arg(long, default_value = "swimmer")]
    pub robot: String,
    /// Length of the rollout in environment steps.
    #[arg(long, default_value_t = 1_000_000)]
    pub steps: usize,
    /// Steps between the manager's random skill choices.
    #[arg(long, default_value_t = 500)]
    pub switch_time: usize,
    /// Steps of each path; every path restarts at the origin (default: the maximum path length
    /// of the robot's Maze 0, e.g. 10,000 for the Swimmer; the Ant's Gather).
    #[arg(long, conflicts_with = "unbroken")]
    pub path_length: Option<usize>,
    /// One unbroken rollout of `--steps`, never reset.
    #[arg(long)]
    pub unbroken: bool,
    /// Seed of the rollout.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Physics: `planar` or `mujoco` (default: planar for the Swimmer and Snake, MuJoCo for
    /// the Ant).
    #[arg(long)]
    pub physics: Option<String>,
    /// Output PNG (default: explore-gaussian-ROBOT.png or DIR/explore.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `snn4hrl explore`.
pub fn run(args: Args) -> Result<()> {
    if args.steps == 0 || args.switch_time == 0 || args.path_length == Some(0) {
        return Err(InputError::new("--steps, --switch-time and --path-length must be ≥ 1").into());
    }
    let mut rng = Rng::stream(&[args.seed, 0xE8_F10E]);
    let (robot, skills, out, label) = match &args.skills {
        Some(dir) => {
            let loaded = skills::load(dir)?;
            let robot: Robot =
                loaded.robot.parse().map_err(|e: snn4hrl_envs::EnvError| InputError::new(e.to_string()))?;
            let out = args.out.clone().unwrap_or_else(|| dir.join("explore.png"));
            let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let label = format!("random manager over {} {name} (T = {})", loaded.kind, args.switch_time);
            (robot, Some(loaded.set), out, label)
        }
        None => {
            let robot: Robot =
                args.robot.parse().map_err(|e: snn4hrl_envs::EnvError| InputError::new(e.to_string()))?;
            let out =
                args.out.clone().unwrap_or_else(|| PathBuf::from(format!("explore-gaussian-{}.png", robot.name())));
            (robot, None, out, "Gaussian actions μ = 0, Σ = I".to_string())
        }
    };
    let path_length = match (args.unbroken, args.path_length) {
        (true, _) => args.steps,
        (false, Some(n)) => n,
        (false, None) => downstream_path_length(robot)?,
    };
    let sampling = if args.unbroken {
        format!("one unbroken rollout of {} steps", args.steps)
    } else {
        format!("{} steps in paths of {path_length} from the origin", args.steps)
    };
    // Skills are pre-trained on the ego observation, which is what the pre-training task gives.
    let mut task = PretrainConfig::new(robot);
    if let Some(p) = &args.physics {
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
    let bar = indicatif::ProgressBar::new(args.steps as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} steps | {per_sec} | ETA {eta}")
            .expect("template"),
    );
    for t in 0..args.steps {
        let in_path = t % path_length;
        if in_path == 0 && t > 0 {
            env.reset(&mut rng, &mut obs);
        }
        if in_path % args.switch_time == 0 {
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
            bar.set_position(t as u64 + 1);
        }
    }
    bar.finish_and_clear();
    let k = skills.as_ref().map(|s| s.num_skills()).unwrap_or(1);
    let title = format!("{} — {}, {sampling}", robot.name(), label);
    plot::visitation_png(&out, &title, &segments, k, &plot::Arena::default(), "skill")?;
    println!(
        "visited CoM bounding box: x ∈ [{:.3}, {:.3}], y ∈ [{:.3}, {:.3}] ({sampling}, {label})",
        lo[0], hi[0], lo[1], hi[1]
    );
    println!("physics {}: {}", task.physics.name(), env.sim_mut().substep_counts().summary());
    println!("exploration plot: {}", out.display());
    Ok(())
}

/// The maximum path length of the downstream task the exploration is for: the robot's Maze 0
/// (Swimmer 10,000, Snake 35,000), or its Gather where it has no maze (the Ant).
fn downstream_path_length(robot: Robot) -> Result<usize, InputError> {
    let maze = presets::find(&format!("{}-maze0-hier", robot.name()));
    let preset = maze.or_else(|_| presets::find(&format!("{}-gather-hier", robot.name())))?;
    Ok(preset.config.max_path_length)
}
