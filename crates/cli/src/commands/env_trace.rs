//! `snn4hrl env-trace` (hidden): one path of a task under a fixed sequence of actions, as JSON
//! lines, built the way a training run builds its environments. The Python package's tests hold
//! its Gymnasium environments to it (`python/tests/test_envs.py`).
//!
//! Action `t` has entries `a_i = sin(0.37 t + 1.3 i)`; over skills (`--skills`, as `hier`
//! builds its environments) it chooses skill `t mod K`; with `--policy DIR` it is that run's
//! policy's mean action under `--latent` (or, with `--sample-seed S`, its sample from the stream
//! `Rng::new(S)`). The first line is the reset's observation; each further line is one step's
//! action, observation, reward, end flag, CoM and robot steps (over skills with a random switch
//! time the trace stops where the path's robot steps are spent).

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl_core::{Env, Rng};

use snn4hrl::api::Policy;
use snn4hrl::error::InputError;
use snn4hrl::train::manager::hier_envs;
use snn4hrl::{presets, setup};

/// Arguments of `snn4hrl env-trace`.
#[derive(clap::Args)]
pub struct Args {
    /// Preset whose task is traced.
    #[arg(long)]
    preset: String,
    /// `key=value` overrides, as for training.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Seed of the start state's stream.
    #[arg(long)]
    seed: u64,
    /// Steps after the reset (fewer if the task ends).
    #[arg(long, default_value_t = 100)]
    steps: usize,
    /// Trace the manager's view over these frozen skills.
    #[arg(long)]
    skills: Option<PathBuf>,
    /// Act with this run's policy instead.
    #[arg(long, conflicts_with = "skills")]
    policy: Option<PathBuf>,
    /// The policy's skill (its latent).
    #[arg(long, default_value_t = 0)]
    latent: usize,
    /// Sample the policy's actions from this stream instead of taking its mean.
    #[arg(long)]
    sample_seed: Option<u64>,
}

/// The action of step `t` for `n` actuators.
fn action(t: usize, n: usize) -> Vec<f64> {
    (0..n).map(|i| (0.37 * t as f64 + 1.3 * i as f64).sin()).collect()
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let config = presets::configured(&args.preset, &args.set)?;
    let resolved = config.resolve()?;
    let mut env: Box<dyn Env> = match &args.skills {
        None => Box::new(setup::envs(resolved.task, 1)?.pop().expect("one environment")),
        Some(dir) => Box::new(hier_envs(&resolved, &config, dir, 1)?.0.pop().expect("one environment")),
    };
    let over_skills = args.skills.is_some();
    let mut policy = args.policy.as_deref().map(Policy::load).transpose().map_err(InputError::new)?;
    let mut draws = args.sample_seed.map(Rng::new);
    let mut rng = Rng::new(args.seed);
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(&mut rng, &mut obs);
    println!("{}", serde_json::json!({ "obs": obs }));
    for t in 0..args.steps {
        let n = env.action_dim();
        let a = match (&mut policy, &mut draws) {
            (Some(p), None) => {
                let mut a = vec![0.0; n];
                p.mean(&obs, args.latent, &mut a).map_err(InputError::new)?;
                a
            }
            (Some(p), Some(r)) => {
                let mut a = vec![0.0; n];
                p.sample(&obs, args.latent, r, &mut a).map_err(InputError::new)?;
                a
            }
            _ if over_skills => (0..n).map(|k| f64::from(u8::from(k == t % n))).collect(),
            _ => action(t, n),
        };
        let s = env.step(&a, &mut obs);
        let line = serde_json::json!({
            "action": a,
            "obs": obs,
            "reward": s.reward,
            "done": s.done,
            "com": s.com,
            "robot_steps": env.last_step_cost(),
        });
        println!("{line}");
        if s.done || env.path_spent() {
            break;
        }
    }
    Ok(())
}
