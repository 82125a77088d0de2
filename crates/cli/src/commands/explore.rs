//! `snn4hrl explore`: the paper's exploration figure (§6, Figure 4): one long rollout from the
//! origin, never reset, with either
//! * `--gaussian`: actions `a ~ N(0, I)` at every step (the exploration a flat policy starts
//!   with), or
//! * `--skills DIR`: a manager that picks a skill uniformly at random every `--switch-time`
//!   steps and runs it (an SNN's latent), actions sampled from the skill;
//!
//! drawn with the CoM coloured by the running skill, axes fitted to the data, and the bounding
//! box of the visited CoM printed.

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::{PretrainConfig, Robot, TaskConfig};
use snn4hrl_nn::{GaussianPolicy, MlpScratch};

use crate::checkpoint::{Checkpoint, Shape};
use crate::config::RunParams;
use crate::error::InputError;
use crate::plot::{self, ColouredPath};
use crate::setup;

/// Arguments of `snn4hrl explore`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["gaussian", "skills"])))]
pub struct Args {
    /// Gaussian actions with μ = 0, Σ = I.
    #[arg(long)]
    pub gaussian: bool,
    /// A pre-training run directory of an SNN whose skills a uniformly random manager switches.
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
    /// Seed of the rollout.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output PNG (default: explore-gaussian-ROBOT.png or DIR/explore.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `snn4hrl explore`.
pub fn run(args: Args) -> Result<()> {
    if args.steps == 0 || args.switch_time == 0 {
        return Err(InputError::new("--steps and --switch-time must be ≥ 1").into());
    }
    let mut rng = Rng::stream(&[args.seed, 0xE8_F10E]);
    let (robot, skills, out, label) = match &args.skills {
        Some(dir) => {
            let params = RunParams::load(dir)?;
            let resolved = params.config.resolve()?;
            if resolved.policy.latent_dim == 0 {
                return Err(InputError::new(format!("{} holds a flat policy, not skills (an SNN with num_skills ≥ 1)", dir.display())).into());
            }
            let policy = GaussianPolicy::new(resolved.policy.clone());
            let ck = Checkpoint::load(&dir.join("checkpoint.json"), &params.config.robot, &Shape::from(policy.spec()), policy.param_count())?;
            let out = args.out.clone().unwrap_or_else(|| dir.join("explore.png"));
            (resolved.robot, Some((policy, ck.params, resolved.task)), out, format!("random manager over {} (T = {})", params.preset, args.switch_time))
        }
        None => {
            let robot: Robot = args.robot.parse().map_err(|e: snn4hrl_envs::EnvError| InputError::new(e.to_string()))?;
            let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("explore-gaussian-{}.png", robot.name())));
            (robot, None, out, "Gaussian actions μ = 0, Σ = I".to_string())
        }
    };
    let task = skills.as_ref().map(|s| s.2).unwrap_or_else(|| TaskConfig::Pretrain(PretrainConfig::new(robot)));
    let mut env = setup::envs(task, 1)?.pop().expect("one env");
    let (obs_dim, action_dim) = (env.obs_dim(), env.action_dim());
    let mut obs = vec![0.0; obs_dim];
    let mut next = vec![0.0; obs_dim];
    let mut action = vec![0.0; action_dim];
    env.reset(&mut rng, &mut obs);
    let mut input = vec![0.0; skills.as_ref().map(|s| s.0.spec().input_dim()).unwrap_or(0)];
    let (mut mean, mut scratch) = (vec![0.0; action_dim], MlpScratch::default());
    let mut segments: Vec<ColouredPath> = Vec::new();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut latent = 0;
    let bar = indicatif::ProgressBar::new(args.steps as u64);
    bar.set_style(indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} steps | {per_sec} | ETA {eta}").expect("template"));
    for t in 0..args.steps {
        if t % args.switch_time == 0 {
            if let Some((policy, _, _)) = &skills {
                latent = rng.below(policy.spec().latent_dim);
            }
            let start = segments.last().and_then(|s| s.points.last().copied()).unwrap_or(env.com());
            segments.push(ColouredPath { latent, points: vec![start] });
        }
        match &skills {
            Some((policy, params, _)) => {
                policy.build_input(&obs, latent, &mut input);
                policy.sample(params, &input, &mut rng, &mut scratch, &mut mean, &mut action);
            }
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
    let k = skills.as_ref().map(|s| s.0.spec().latent_dim).unwrap_or(1);
    let title = format!("{} — {}, {} steps", robot.name(), label, args.steps);
    plot::visitation_png(&out, &title, &segments, k, &[])?;
    println!(
        "visited CoM bounding box: x ∈ [{:.3}, {:.3}], y ∈ [{:.3}, {:.3}] ({} steps, {})",
        lo[0], hi[0], lo[1], hi[1], args.steps, label
    );
    println!("exploration plot: {}", out.display());
    Ok(())
}
