//! A latent drawn afresh every N steps within a path (`LatentChoice::Switching`, the released
//! code's `switch_lat_every` with its virtual reset): where the latent changes, what it changes
//! to, and the CoM and heading the batch records, in the frame of the robot where each stretch
//! began.

use snn4hrl_algo::sampler::{BatchCount, GaussianActor, LatentChoice, SampleRequest, Sampler};
use snn4hrl_core::{Env, Rng, Step};
use snn4hrl_nn::{GaussianPolicy, LatentIntegration, PolicySpec};

/// A robot that moves one unit along +x every step while it faces +y (heading π/2), whatever
/// the action: its CoM after step t is (t + 1, 0).
struct Drift {
    t: usize,
}

impl Env for Drift {
    fn obs_dim(&self) -> usize {
        1
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, _rng: &mut Rng, obs: &mut [f64]) {
        self.t = 0;
        obs[0] = 0.0;
    }
    fn step(&mut self, _a: &[f64], obs: &mut [f64]) -> Step {
        self.t += 1;
        obs[0] = self.t as f64;
        Step { reward: 0.0, done: false, com: self.com() }
    }
    fn com(&self) -> [f64; 2] {
        [self.t as f64, 0.0]
    }
    fn heading(&self) -> f64 {
        std::f64::consts::FRAC_PI_2
    }
}

/// A bilinear SNN of `k` latents (a flat policy for 0), all parameters 0.
fn snn(k: usize) -> (GaussianPolicy, Vec<f64>) {
    let integration = if k == 0 { LatentIntegration::None } else { LatentIntegration::Bilinear };
    let policy =
        GaussianPolicy::new(PolicySpec { obs_dim: 1, action_dim: 1, hidden: vec![4], latent_dim: k, integration });
    let params = vec![0.0; policy.param_count()];
    (policy, params)
}

fn request(batch_size: usize, max_path_length: usize) -> SampleRequest {
    SampleRequest { seed: 5, iteration: 1, batch_size, max_path_length, count: BatchCount::Steps }
}

#[test]
fn the_latent_changes_only_every_n_steps_and_the_com_is_seen_from_where_its_stretch_began() {
    let (policy, params) = snn(6);
    let actor = GaussianActor { policy: &policy, params: &params, latents: LatentChoice::Switching { every: 4 } };
    let batch = Sampler::new(vec![Drift { t: 0 }]).sample(&actor, request(12 * 400, 12));
    let (mut changed, mut switches) = (0, 0);
    for p in &batch.paths {
        assert_eq!(p.end - p.start, 12);
        for t in 0..12 {
            let (z, com) = (batch.latents[p.start + t], batch.com[p.start + t]);
            if t % 4 != 0 {
                assert_eq!(z, batch.latents[p.start + t - 1], "the latent holds within a stretch (step {t})");
            } else if t > 0 {
                switches += 1;
                changed += usize::from(z != batch.latents[p.start + t - 1]);
            }
            // World CoM (t + 1, 0), stretch begun at (4⌊t/4⌋, 0) facing +y: in its frame the
            // robot has moved (t + 1 − 4⌊t/4⌋) to its right, (0, −d).
            let d = (t + 1 - 4 * (t / 4)) as f64;
            assert!(com[0].abs() < 1e-12 && (com[1] + d).abs() < 1e-12, "step {t}: {com:?}");
        }
    }
    // A fresh uniform draw of 6: it differs from the last with probability 5/6 (800 switches,
    // σ ≈ 0.013).
    let share = changed as f64 / switches as f64;
    assert!((share - 5.0 / 6.0).abs() < 0.05, "{changed} of {switches}");
}

#[test]
fn without_switching_the_latent_holds_and_the_com_is_the_worlds() {
    let (policy, params) = snn(6);
    for latents in [LatentChoice::Uniform, LatentChoice::Switching { every: 12 }] {
        let actor = GaussianActor { policy: &policy, params: &params, latents };
        let batch = Sampler::new(vec![Drift { t: 0 }]).sample(&actor, request(120, 12));
        let uniform = Sampler::new(vec![Drift { t: 0 }]).sample(
            &GaussianActor { policy: &policy, params: &params, latents: LatentChoice::Uniform },
            request(120, 12),
        );
        // A stretch as long as the path: the same latents and actions as one latent a path.
        assert_eq!((&batch.latents, &batch.actions), (&uniform.latents, &uniform.actions), "{latents:?}");
        for p in &batch.paths {
            for t in 0..12 {
                let com = batch.com[p.start + t];
                let expected = match latents {
                    LatentChoice::Uniform => [(t + 1) as f64, 0.0],
                    _ => [0.0, -((t + 1) as f64)],
                };
                assert!((com[0] - expected[0]).abs() < 1e-12 && (com[1] - expected[1]).abs() < 1e-12, "{com:?}");
                // The heading is the world's (π/2), or 0 from where the stretch began.
                let heading = match latents {
                    LatentChoice::Uniform => std::f64::consts::FRAC_PI_2,
                    _ => 0.0,
                };
                assert_eq!(batch.heading[p.start + t], heading);
            }
        }
    }
    // A flat policy has no latent to switch.
    let (flat, flat_params) = snn(0);
    let actor = GaussianActor { policy: &flat, params: &flat_params, latents: LatentChoice::Switching { every: 3 } };
    let batch = Sampler::new(vec![Drift { t: 0 }]).sample(&actor, request(24, 12));
    assert!(batch.latents.iter().all(|&z| z == 0));
    assert_eq!(batch.com[5], [6.0, 0.0]);
}
