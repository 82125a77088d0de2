//! `snn4hrl env-trace` (hidden): one path of a task under a fixed sequence of actions, as JSON
//! lines, built the way a training run builds its environments. The Python package's tests hold
//! its Gymnasium environments to it (`python/tests/test_envs.py`).
//!
//! Action `t` has entries `a_i = sin(0.37 t + 1.3 i)`. The first line is the reset's
//! observation; each further line is one step's observation, reward, end flag and CoM.

use anyhow::Result;
use snn4hrl_core::{Env, Rng};

use crate::{presets, setup};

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
}

/// The action of step `t` for `n` actuators.
fn action(t: usize, n: usize) -> Vec<f64> {
    (0..n).map(|i| (0.37 * t as f64 + 1.3 * i as f64).sin()).collect()
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let resolved = presets::configured(&args.preset, &args.set)?.resolve()?;
    let mut env = setup::envs(resolved.task, 1)?.pop().expect("one environment");
    let mut rng = Rng::new(args.seed);
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(&mut rng, &mut obs);
    println!("{}", serde_json::json!({ "obs": obs }));
    for t in 0..args.steps {
        let s = env.step(&action(t, env.action_dim()), &mut obs);
        println!("{}", serde_json::json!({ "obs": obs, "reward": s.reward, "done": s.done, "com": s.com }));
        if s.done {
            break;
        }
    }
    Ok(())
}
