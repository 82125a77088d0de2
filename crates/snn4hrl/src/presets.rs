//! Named configurations. Each cites where its numbers come from; the paper's values are the
//! defaults and the released code's values are the `*-code` variants (SPEC's rule).

use crate::config::{ExperimentConfig, RunParams, default_physics};
use crate::error::InputError;

/// A named configuration.
pub struct Preset {
    /// Name used with `--preset`.
    pub name: String,
    /// One line on what it trains.
    pub description: String,
    /// Where its numbers come from.
    pub source: &'static str,
    /// The configuration.
    pub config: ExperimentConfig,
}

const PAPER: &str = "paper §5 + appendix A (2×32 tanh, batch 50k, path 500, K 6, δ 0.01, γ 0.99)";
const CODE: &str = "released code florensacc/snn4hrl (64×64, mesh 5, α_H 0.05)";
const MAZE: &str = "paper §5.2/§6.3 (batch 1M, max path 10k for s = 2, scaled with s) + code for the CoM baseline (coef_inner_rew 1, goal 1e6; SPEC §6.4); iterations: not stated, 200";
const MAZE_CODE: &str = "released code (Swimmer s = 3) + SPEC §6.4 CoM baseline; iterations: not stated, 200";
const GATHER: &str = "paper §5.2/§6.3 (batch 100k, max path 5k) + code for the CoM baseline (coef_inner_rew 1e-4 of the code's 1e-4…1e-3); iterations: not stated, 200";
const MLP_POSTERIOR: &str = "paper §4.3's alternative posterior, an MLP fitted by maximum likelihood (not in its experiments), 2×32 tanh like every network of the paper; otherwise as *-snn-bilinear-mi";
const SWITCHING: &str = "released code's switch_lat_every = 100 with virtual_reset (\"extra arguments, not used in the paper\"), Appendix D's suggestion to integrate switching in the pre-training task; otherwise as *-snn-bilinear-mi";
const RANDOM_SWITCH: &str = "HiPPO (Li et al. 2020)'s random time commitment, beyond the paper: T uniform in [T/2, 3T/2] around the paper's T, so the mean is the paper's; otherwise as *-hier";
const LEARNED_SWITCH: &str = "the paper's Discussion (\"a termination policy\") in the option-critic formulation, beyond the paper: the manager decides at every robot step, starts with a mean skill duration of the paper's T, and pays 0.1 T / max path per switch, so that switching at the paper's rate costs a tenth of a unit reward per path; TRPO's δ / T per robot step, the paper's manager's trust region per path; otherwise as *-hier";
const GRU_MANAGER: &str = "the paper's Discussion (\"a recurrent architecture at the Manager level\"), beyond the paper: a GRU of 32 units (the width of the paper's manager layers) reads the task observations after each robot step of the skill that just ran, then a linear layer gives the logits; otherwise as *-hier";
const FINE_TUNE: &str = "the paper's Discussion (\"end-to-end training\"), HiPPO (Li et al. 2020)'s joint update, beyond the paper: the SNN's skills train with the manager, one TRPO update of both under one trust region; otherwise as *-hier";
const STRAIGHT_THROUGH: &str = "the paper's Discussion (\"straight-through gradient estimators\", Jang et al. 2017), beyond the paper: as *-fine-tune, the manager's gradient taken through the skills' log-likelihood of the actions by the straight-through Gumbel-softmax estimator (τ = 1, no source gives one)";
const TRANSITION_NEXT_SKILL: &str = "beyond the paper, after the fresh transition fell more often than the skills alone in its own practice (docs/RESULTS.md): the same transition, its action added to the next skill's mean action, its output layer zero and its log-std the skills' at the start; nothing else changed";
const TRANSITION: &str = "the paper's Appendix D and Discussion (\"learning a transition policy\"), beyond the paper: a flat 2×32 policy over the robot's observation and a one-hot of the next skill drives the first 5 robot steps (half) of each switch of the Gather hierarchies' T = 10, trained on the pre-training task (its speed reward; the Ant's ends with a fall) while the skills switch; batch 50k and path 500 robot steps as pre-training, 100 iterations (a fifth of pre-training's); N = 5 and the 100 iterations chosen before any run";
const GATHER_BENCH: &str = "paper appendix / Duan et al. 2016 benchmark (path 500, batch 50k, sensor span π, range 6)";

/// The MI bonus coefficient of a robot's `*-snn-bilinear-mi` presets. Paper: Swimmer figures use
/// α_H = 0.01; the Snake appendix pre-trains with α_H = 0.05; the Ant appendix tries several,
/// so the code's 0.05 is the default.
pub fn paper_alpha(robot: &str) -> f64 {
    if robot == "swimmer" { 0.01 } else { 0.05 }
}

/// Every preset, in display order.
pub fn all() -> Vec<Preset> {
    let mut out = Vec::new();
    for robot in ["swimmer", "snake", "ant"] {
        let paper_alpha = paper_alpha(robot);
        let variants: [(&str, &str, usize, f64, String); 4] = [
            ("trpo", "none", 0, 0.0, format!("flat Gaussian policy trained with TRPO on the {robot} speed reward")),
            (
                "snn-concat",
                "concat",
                6,
                0.0,
                format!("SNN, latent concatenated to the observation, no MI bonus ({robot})"),
            ),
            ("snn-bilinear", "bilinear", 6, 0.0, format!("SNN with bilinear integration, no MI bonus ({robot})")),
            (
                "snn-bilinear-mi",
                "bilinear",
                6,
                paper_alpha,
                format!("SNN, bilinear integration, MI bonus α_H = {paper_alpha}, mesh 10 ({robot})"),
            ),
        ];
        for (suffix, integration, k, alpha, description) in variants {
            let base = ExperimentConfig {
                robot: robot.into(),
                physics: default_physics(robot),
                integration: integration.into(),
                num_skills: k,
                mi_bonus_coef: alpha,
                ..ExperimentConfig::default()
            };
            let code = ExperimentConfig {
                hidden_sizes: vec![64, 64],
                mesh_density: 5.0,
                mi_bonus_coef: if alpha > 0.0 { 0.05 } else { 0.0 },
                ..base.clone()
            };
            out.push(Preset {
                name: format!("{robot}-{suffix}"),
                description: description.clone(),
                source: PAPER,
                config: base,
            });
            let code_description = description.replace(&format!("α_H = {paper_alpha}, mesh 10"), "α_H = 0.05, mesh 5");
            out.push(Preset {
                name: format!("{robot}-{suffix}-code"),
                description: format!("{code_description}, 64×64"),
                source: CODE,
                config: code,
            });
        }
        out.push(Preset {
            name: format!("{robot}-snn-bilinear-mi-mlp"),
            description: format!(
                "SNN, bilinear integration, MI bonus α_H = {paper_alpha} with an MLP posterior over the CoM ({robot})"
            ),
            source: MLP_POSTERIOR,
            config: ExperimentConfig {
                robot: robot.into(),
                physics: default_physics(robot),
                mi_bonus_coef: paper_alpha,
                mi_posterior: "mlp".into(),
                ..ExperimentConfig::default()
            },
        });
        out.push(Preset {
            name: format!("{robot}-snn-bilinear-mi-mlp-heading"),
            description: format!(
                "SNN, bilinear integration, MI bonus α_H = {paper_alpha} with an MLP posterior over the CoM and the heading ({robot})"
            ),
            source: MLP_POSTERIOR,
            config: ExperimentConfig {
                robot: robot.into(),
                physics: default_physics(robot),
                mi_bonus_coef: paper_alpha,
                mi_posterior: "mlp".into(),
                mi_posterior_input: "com-heading".into(),
                ..ExperimentConfig::default()
            },
        });
        out.push(Preset {
            name: format!("{robot}-snn-bilinear-mi-switching"),
            description: format!(
                "SNN, bilinear integration, MI bonus α_H = {paper_alpha}, a fresh latent every 100 steps of a rollout ({robot})"
            ),
            source: SWITCHING,
            config: ExperimentConfig {
                robot: robot.into(),
                physics: default_physics(robot),
                mi_bonus_coef: paper_alpha,
                switch_latent_every: 100,
                ..ExperimentConfig::default()
            },
        });
    }
    for robot in ["swimmer", "snake", "ant"] {
        out.push(Preset {
            name: format!("{robot}-transition"),
            description: format!(
                "transition policy between frozen skills (--skills), the first 5 robot steps after each switch of T = 10 ({robot}); a hier run takes its directory as --skills"
            ),
            source: TRANSITION,
            config: ExperimentConfig {
                robot: robot.into(),
                physics: default_physics(robot),
                integration: "none".into(),
                num_skills: 0,
                transition_steps: 5,
                transition_every: 10,
                n_iterations: 100,
                ..ExperimentConfig::default()
            },
        });
        let fresh = out.last().expect("the preset above").config.clone();
        out.push(Preset {
            name: format!("{robot}-transition-next-skill"),
            description: format!(
                "transition policy as a correction to the next skill's actions (zero at the start, with the skills' log-std: it starts as an SNN's skills alone), otherwise {robot}-transition"
            ),
            source: TRANSITION_NEXT_SKILL,
            config: ExperimentConfig { transition_start: "next-skill".into(), ..fresh },
        });
    }
    out.extend(downstream());
    out.push(Preset {
        name: "ant-gather-hier".into(),
        description: "manager over frozen Ant skills (--skills) on Gather (R = 10), T = 10: rollouts end when the Ant falls (−10)".into(),
        source: GATHER,
        config: ExperimentConfig {
            robot: "ant".into(),
            physics: default_physics("ant"),
            task: "gather".into(),
            integration: "none".into(),
            num_skills: 0,
            batch_size: 100_000,
            max_path_length: 5000,
            switch_time: 10,
            n_iterations: 200,
            ..ExperimentConfig::default()
        },
    });
    out
}

/// The range a `*-random-switch` preset draws T from around the paper's `t`: `t/2..=3t/2`, whose
/// mean is `t`.
pub fn random_switch_range(t: usize) -> (usize, usize) {
    (t / 2, 3 * t / 2)
}

/// The `NAME-random-switch` preset of the hierarchy preset `name` (paper's T = `t` on `task`):
/// each decision's T drawn uniformly from [`random_switch_range`].
fn random_switch(name: &str, task: &str, t: usize, base: &ExperimentConfig) -> Preset {
    let (min, max) = random_switch_range(t);
    Preset {
        name: format!("{name}-random-switch"),
        description: format!(
            "manager over frozen skills (--skills) on {task}, T drawn per decision uniformly from {min}…{max}"
        ),
        source: RANDOM_SWITCH,
        config: ExperimentConfig { switch_time: min, switch_time_max: max, ..base.clone() },
    }
}

/// The cost per switch of a `*-learned-switch` preset with the paper's `t` over paths of
/// `path_length` robot steps: `0.1 t / path_length`, so that a path that switches every `t`
/// steps (the paper's rate) pays 0.1 in all, a tenth of a maze goal or of one Gather apple.
pub fn learned_switch_cost(t: usize, path_length: usize) -> f64 {
    0.1 * t as f64 / path_length as f64
}

/// The `NAME-learned-switch` preset of the hierarchy preset `name` (paper's T = `t` on `task`):
/// a learned termination whose fresh manager runs a skill `t` steps on average, with
/// [`learned_switch_cost`] and `max_kl / t` per robot step.
fn learned_switch(name: &str, task: &str, t: usize, base: &ExperimentConfig) -> Preset {
    let cost = learned_switch_cost(t, base.max_path_length);
    Preset {
        name: format!("{name}-learned-switch"),
        description: format!(
            "manager over frozen skills (--skills) on {task} deciding every robot step when to switch (mean T = {t} at the start, {cost:.2e} per switch)"
        ),
        source: LEARNED_SWITCH,
        // δ / T per robot step, the trust region of the paper's manager per path: on Snake Maze 0
        // its ten runs ended above the ten with δ per step (docs/RESULTS.md).
        config: ExperimentConfig {
            switch_time: t,
            termination: "learned".into(),
            switch_cost: cost,
            max_kl_per: "decision".into(),
            ..base.clone()
        },
    }
}

/// The `NAME-gru` preset of the hierarchy preset `name` (paper's T = `t` on `task`): a GRU
/// manager of 32 units over the task observations of the last `t` robot steps.
fn gru_manager(name: &str, task: &str, t: usize, base: &ExperimentConfig) -> Preset {
    Preset {
        name: format!("{name}-gru"),
        description: format!(
            "GRU manager over frozen skills (--skills) on {task}, T = {t}, reading the {t} observations of the last skill"
        ),
        source: GRU_MANAGER,
        config: ExperimentConfig {
            switch_time: t,
            manager_network: "gru".into(),
            hidden_sizes: vec![32],
            ..base.clone()
        },
    }
}

/// The `NAME-fine-tune` preset of the hierarchy preset `name` (paper's T = `t` on `task`): its
/// SNN skills fine-tuned with the manager.
fn fine_tune(name: &str, task: &str, t: usize, base: &ExperimentConfig) -> Preset {
    Preset {
        name: format!("{name}-fine-tune"),
        description: format!("manager and its SNN skills (--skills) trained together on {task}, T = {t}"),
        source: FINE_TUNE,
        config: ExperimentConfig { switch_time: t, fine_tune: "joint".into(), ..base.clone() },
    }
}

/// The `NAME-straight-through` preset of the hierarchy preset `name`: [`fine_tune`]'s, the
/// manager's gradient taken straight through the skills.
fn straight_through(name: &str, task: &str, t: usize, base: &ExperimentConfig) -> Preset {
    let tuned = fine_tune(name, task, t, base);
    Preset {
        name: format!("{name}-straight-through"),
        description: format!(
            "manager and its SNN skills (--skills) trained together on {task}, T = {t}, the manager's gradient straight through the skills (Gumbel-softmax)"
        ),
        source: STRAIGHT_THROUGH,
        config: ExperimentConfig { manager_gradient: "straight_through".into(), ..tuned.config },
    }
}

/// Flat-policy presets on the downstream tasks: plain TRPO and the CoM baseline.
fn downstream() -> Vec<Preset> {
    let mut out = Vec::new();
    for robot in ["swimmer", "snake"] {
        let s = if robot == "swimmer" { 2.0 } else { 7.0 };
        let flat = ExperimentConfig {
            robot: robot.into(),
            integration: "none".into(),
            num_skills: 0,
            n_iterations: 200,
            ..ExperimentConfig::default()
        };
        for maze in 0..4 {
            let task = format!("maze{maze}");
            let base = ExperimentConfig {
                task: task.clone(),
                batch_size: 1_000_000,
                max_path_length: (5000.0 * s) as usize,
                ..flat.clone()
            };
            out.push(Preset {
                name: format!("{robot}-{task}-hier"),
                description: format!(
                    "manager over frozen skills (--skills) on Maze {maze} ({robot}, s = {s}), T = 500"
                ),
                source: MAZE,
                config: ExperimentConfig { switch_time: 500, ..base.clone() },
            });
            out.push(random_switch(
                &format!("{robot}-{task}-hier"),
                &format!("Maze {maze} ({robot}, s = {s})"),
                500,
                &base,
            ));
            out.push(learned_switch(
                &format!("{robot}-{task}-hier"),
                &format!("Maze {maze} ({robot}, s = {s})"),
                500,
                &base,
            ));
            out.push(fine_tune(
                &format!("{robot}-{task}-hier"),
                &format!("Maze {maze} ({robot}, s = {s})"),
                500,
                &base,
            ));
            out.push(straight_through(
                &format!("{robot}-{task}-hier"),
                &format!("Maze {maze} ({robot}, s = {s})"),
                500,
                &base,
            ));
            out.push(Preset {
                name: format!("{robot}-{task}-trpo"),
                description: format!("flat TRPO on Maze {maze} ({robot}, s = {s}), sparse goal reward only"),
                source: MAZE,
                config: base.clone(),
            });
            let com = ExperimentConfig { coef_inner_rew: 1.0, goal_reward: 1e6, ..base };
            out.push(Preset {
                name: format!("{robot}-{task}-com"),
                description: format!(
                    "CoM baseline on Maze {maze} ({robot}, s = {s}): flat TRPO, goal reward 1e6 + CoM speed reward"
                ),
                source: MAZE,
                config: com.clone(),
            });
            if robot == "swimmer" {
                out.push(Preset {
                    name: format!("{robot}-{task}-com-code"),
                    description: format!(
                        "CoM baseline on Maze {maze} with the code's cell size s = 3 (swimmer, max path 15k)"
                    ),
                    source: MAZE_CODE,
                    config: ExperimentConfig { cell_size: Some(3.0), max_path_length: 15_000, ..com },
                });
            }
        }
        let gather =
            ExperimentConfig { task: "gather".into(), batch_size: 100_000, max_path_length: 5000, ..flat.clone() };
        out.push(Preset {
            name: format!("{robot}-gather-hier"),
            description: format!("manager over frozen skills (--skills) on Gather ({robot}), T = 10"),
            source: GATHER,
            config: ExperimentConfig { switch_time: 10, ..gather.clone() },
        });
        out.push(random_switch(&format!("{robot}-gather-hier"), &format!("Gather ({robot})"), 10, &gather));
        out.push(learned_switch(&format!("{robot}-gather-hier"), &format!("Gather ({robot})"), 10, &gather));
        out.push(gru_manager(&format!("{robot}-gather-hier"), &format!("Gather ({robot})"), 10, &gather));
        out.push(fine_tune(&format!("{robot}-gather-hier"), &format!("Gather ({robot})"), 10, &gather));
        out.push(straight_through(&format!("{robot}-gather-hier"), &format!("Gather ({robot})"), 10, &gather));
        out.push(Preset {
            name: format!("{robot}-gather-trpo"),
            description: format!("flat TRPO on Gather ({robot}), apples +1, bombs −1"),
            source: GATHER,
            config: gather.clone(),
        });
        out.push(Preset {
            name: format!("{robot}-gather-com"),
            description: format!("CoM baseline on Gather ({robot}): flat TRPO + 1e-4 × CoM speed reward"),
            source: GATHER,
            config: ExperimentConfig { coef_inner_rew: 1e-4, ..gather.clone() },
        });
        let bench = ExperimentConfig {
            batch_size: 50_000,
            max_path_length: 500,
            activity_range: Some(6.0),
            sensor_span: Some(std::f64::consts::PI),
            ..gather
        };
        out.push(Preset {
            name: format!("{robot}-gather-benchmark-trpo"),
            description: format!(
                "flat TRPO on the benchmark Gather setting ({robot}): sensors span π, range 6, path 500"
            ),
            source: GATHER_BENCH,
            config: bench.clone(),
        });
        out.push(Preset {
            name: format!("{robot}-gather-benchmark-hier"),
            description: format!(
                "manager over frozen skills (--skills) on the benchmark Gather setting ({robot}), T = 10"
            ),
            source: GATHER_BENCH,
            config: ExperimentConfig { switch_time: 10, ..bench.clone() },
        });
        out.push(Preset {
            name: format!("{robot}-gather-benchmark-com"),
            description: format!(
                "CoM baseline on the benchmark Gather setting ({robot}): flat TRPO + 1e-4 × CoM speed reward"
            ),
            source: GATHER_BENCH,
            config: ExperimentConfig { coef_inner_rew: 1e-4, ..bench },
        });
    }
    out
}

/// The preset called `name`.
pub fn find(name: &str) -> Result<Preset, InputError> {
    let presets = all();
    let common = |a: &str| a.chars().zip(name.chars()).take_while(|(x, y)| x == y).count();
    let best = presets.iter().map(|p| common(&p.name)).max().unwrap_or(0);
    let near: Vec<&str> =
        presets.iter().filter(|p| best >= 3 && common(&p.name) == best).map(|p| p.name.as_str()).take(6).collect();
    let hint = if near.is_empty() { String::new() } else { format!(" (closest: {})", near.join(", ")) };
    let message = format!("unknown preset `{name}`{hint}; `snn4hrl presets` lists all {}", presets.len());
    presets.into_iter().find(|p| p.name == name).ok_or_else(|| InputError::new(message))
}

/// The configuration of preset `name` after `key=value` overrides, as `--set` applies them (not
/// yet checked: [`ExperimentConfig::resolve`] does that).
pub fn configured(name: &str, overrides: &[String]) -> Result<ExperimentConfig, InputError> {
    let mut config = find(name)?.config;
    for o in overrides {
        config.set(o)?;
    }
    Ok(config)
}

/// The arguments that configure a run as `params` records it: `--preset P --seed S`, then a
/// `--set key=value` for each value that differs from the preset's.
pub fn arguments_of(params: &RunParams) -> Result<Vec<String>, InputError> {
    let preset = find(&params.preset)?;
    let mut out = vec!["--preset".into(), params.preset.clone(), "--seed".into(), params.config.seed.to_string()];
    for o in params.config.overrides_from(&preset.config) {
        out.extend(["--set".into(), o]);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn4hrl_algo::fine_tune::ManagerGradient;

    #[test]
    fn every_preset_resolves_and_names_are_unique() {
        let ps = all();
        let mut names: Vec<&str> = ps.iter().map(|p| p.name.as_str()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ps.len());
        for p in &ps {
            p.config.resolve().unwrap_or_else(|e| panic!("{}: {e}", p.name));
        }
    }

    #[test]
    fn a_runs_arguments_name_its_preset_seed_and_overrides() {
        let mut config = configured("swimmer-snn-bilinear-mi", &["mi_bonus_coef=0.1".into()]).unwrap();
        config.seed = 70;
        let params =
            RunParams { preset: "swimmer-snn-bilinear-mi".into(), snn4hrl_version: "0".into(), config, skills: None };
        let args = arguments_of(&params).unwrap();
        assert_eq!(args, ["--preset", "swimmer-snn-bilinear-mi", "--seed", "70", "--set", "mi_bonus_coef=0.1"]);
        let unknown = RunParams { preset: "swimmer-gone".into(), ..params };
        assert!(arguments_of(&unknown).unwrap_err().to_string().contains("unknown preset `swimmer-gone`"));
    }

    #[test]
    fn the_mlp_posterior_presets_change_only_the_posterior() {
        for robot in ["swimmer", "snake", "ant"] {
            let mlp = find(&format!("{robot}-snn-bilinear-mi-mlp")).unwrap().config;
            let grid = find(&format!("{robot}-snn-bilinear-mi")).unwrap().config;
            assert_eq!((grid.mi_posterior.as_str(), mlp.mi_posterior.as_str()), ("grid", "mlp"));
            assert_eq!(mlp.overrides_from(&grid), ["mi_posterior=mlp"], "{robot}");
            let heading = find(&format!("{robot}-snn-bilinear-mi-mlp-heading")).unwrap().config;
            assert_eq!(heading.overrides_from(&mlp), ["mi_posterior_input=com-heading"], "{robot}");
            heading.resolve().unwrap();
        }
        // Only the MLP reads the heading.
        let mut grid = find("swimmer-snn-bilinear-mi").unwrap().config;
        grid.set("mi_posterior_input=com-heading").unwrap();
        let e = grid.resolve().err().expect("refused").to_string();
        assert!(e.contains("mi_posterior_input = com-heading is the MLP posterior's input"), "{e}");
    }

    #[test]
    fn the_switching_presets_change_only_the_latents_schedule() {
        for robot in ["swimmer", "snake", "ant"] {
            let switching = find(&format!("{robot}-snn-bilinear-mi-switching")).unwrap().config;
            let once = find(&format!("{robot}-snn-bilinear-mi")).unwrap().config;
            assert_eq!(switching.overrides_from(&once), ["switch_latent_every=100"], "{robot}");
            assert_eq!(switching.resolve().unwrap().trainer.switch_latent_every, 100);
        }
    }

    #[test]
    fn the_transition_presets_drive_half_of_the_gather_hierarchies_t() {
        for robot in ["swimmer", "snake", "ant"] {
            let c = find(&format!("{robot}-transition")).unwrap().config;
            let gather = find(&format!("{robot}-gather-hier")).unwrap().config;
            assert_eq!((c.transition_steps, c.transition_every), (5, gather.switch_time), "{robot}");
            assert_eq!((c.task.as_str(), c.batch_size, c.max_path_length), ("pretrain", 50_000, 500));
            c.resolve().unwrap();
            // The correction to the next skill changes its start and nothing else.
            let next = find(&format!("{robot}-transition-next-skill")).unwrap().config;
            assert_eq!(next.overrides_from(&c), ["transition_start=next-skill"], "{robot}");
            next.resolve().unwrap();
        }
        // Only a flat policy on the pre-training task, with a switch time above its steps.
        for (key, value) in [("task", "gather"), ("mi_bonus_coef", "0.01"), ("transition_every", "5")] {
            let mut c = find("swimmer-transition").unwrap().config;
            c.set(&format!("{key}={value}")).unwrap();
            assert!(c.resolve().is_err(), "{key}={value}");
        }
        let mut c = ExperimentConfig::default();
        c.set("transition_every=10").unwrap();
        let e = c.resolve().err().expect("refused").to_string();
        assert!(e.contains("set transition_steps ≥ 1 too"), "{e}");
        for (value, message) in
            [("next-skill", "set transition_steps ≥ 1 too"), ("skill", "must be `fresh` or `next-skill`")]
        {
            let mut c = ExperimentConfig::default();
            c.set(&format!("transition_start={value}")).unwrap();
            let e = c.resolve().err().expect("refused").to_string();
            assert!(e.contains(message), "{value}: {e}");
        }
    }

    #[test]
    fn the_random_switch_presets_draw_t_around_the_papers() {
        for (name, t) in [("swimmer-maze0-hier", 500), ("snake-maze3-hier", 500), ("snake-gather-hier", 10)] {
            let fixed = find(name).unwrap().config;
            let random = find(&format!("{name}-random-switch")).unwrap().config;
            let expected = [format!("switch_time={}", t / 2), format!("switch_time_max={}", 3 * t / 2)];
            assert_eq!(random.overrides_from(&fixed), expected, "{name}");
            assert_eq!((fixed.mean_switch_time(), random.mean_switch_time()), (t as f64, t as f64), "{name}");
            random.resolve().unwrap();
        }
    }

    #[test]
    fn the_learned_switch_presets_start_at_the_papers_t_and_pay_a_tenth_per_path_at_its_rate() {
        for (name, t, path, cost) in [
            ("swimmer-maze0-hier", 500, 10_000, 0.005),
            ("snake-maze0-hier", 500, 35_000, 0.1 / 70.0),
            ("snake-gather-hier", 10, 5000, 0.0002),
        ] {
            let fixed = find(name).unwrap().config;
            let learned = find(&format!("{name}-learned-switch")).unwrap().config;
            assert_eq!((learned.switch_time, learned.max_path_length), (t, path), "{name}");
            assert_eq!(
                learned.overrides_from(&fixed),
                ["max_kl_per=decision".into(), format!("switch_cost={cost}"), "termination=learned".into()]
            );
            assert!((learned.switch_cost * (path / t) as f64 - 0.1).abs() < 1e-12, "{name}");
            learned.resolve().unwrap();
        }
    }

    #[test]
    fn the_gru_manager_presets_read_the_last_skill_with_the_papers_width() {
        for robot in ["swimmer", "snake"] {
            let name = format!("{robot}-gather-hier");
            let fixed = find(&name).unwrap().config;
            let gru = find(&format!("{name}-gru")).unwrap().config;
            assert_eq!(gru.overrides_from(&fixed), ["hidden_sizes=[32]", "manager_network=gru"], "{name}");
            assert_eq!((gru.manager_window(), fixed.manager_window()), (10, 1));
            gru.resolve().unwrap();
        }
    }

    #[test]
    fn the_fine_tune_presets_are_the_papers_hierarchies_with_their_skills_trained() {
        for robot in ["swimmer", "snake"] {
            for task in ["maze0", "maze1", "maze2", "maze3", "gather"] {
                let name = format!("{robot}-{task}-hier");
                let (fixed, tuned) = (find(&name).unwrap().config, find(&format!("{name}-fine-tune")).unwrap().config);
                assert_eq!(tuned.overrides_from(&fixed), ["fine_tune=joint"], "{name}");
                assert_eq!(tuned.manager_label(), ", skills fine-tuned");
                tuned.resolve().unwrap();
                let straight = find(&format!("{name}-straight-through")).unwrap().config;
                assert_eq!(straight.overrides_from(&tuned), ["manager_gradient=straight_through"], "{name}");
                assert_eq!(straight.manager_label(), ", skills fine-tuned, straight-through");
                straight.resolve().unwrap();
            }
        }
        // Not over a random T, a learned termination or a GRU manager.
        let tuned = find("swimmer-gather-hier-fine-tune").unwrap().config;
        for bad in
            [&["switch_time_max=20"][..], &["termination=learned"], &["manager_network=gru", "hidden_sizes=[32]"]]
        {
            let mut c = tuned.clone();
            let e = bad.iter().try_for_each(|s| c.set(s)).and_then(|_| c.resolve().map(|_| ())).unwrap_err();
            assert!(
                e.to_string().contains("fine_tune = joint trains the skills of a hierarchy with a fixed T"),
                "{bad:?}: {e}"
            );
        }
    }

    #[test]
    fn the_straight_through_manager_is_refused_without_fine_tuned_skills_and_with_a_bad_temperature() {
        let refused = |preset: &str, sets: &[&str]| {
            let mut c = find(preset).unwrap().config;
            sets.iter().try_for_each(|s| c.set(s)).and_then(|_| c.resolve().map(|_| ())).unwrap_err().to_string()
        };
        let frozen = refused("snake-gather-hier", &["manager_gradient=straight_through"]);
        assert!(frozen.contains("needs fine_tune = joint"), "{frozen}");
        let stray = refused("snake-gather-hier-fine-tune", &["gumbel_temperature=0.5"]);
        assert!(stray.contains("set manager_gradient = straight_through too"), "{stray}");
        for bad in ["0", "-1", "1e9"] {
            let e = refused("snake-gather-hier-straight-through", &[&format!("gumbel_temperature={bad}")]);
            assert!(e.starts_with("gumbel_temperature must be in (0, 100]"), "{bad}: {e}");
        }
        let e = refused("snake-gather-hier-fine-tune", &["manager_gradient=pathwise"]);
        assert_eq!(e, "manager_gradient must be `score` or `straight_through`, got `pathwise`");
        let mut c = find("snake-gather-hier-straight-through").unwrap().config;
        c.set("gumbel_temperature=0.5").unwrap();
        c.resolve().unwrap();
        assert_eq!(c.manager_gradient(), ManagerGradient::StraightThrough { temperature: 0.5 });
    }

    #[test]
    fn paper_and_code_values() {
        let p = find("swimmer-snn-bilinear-mi").unwrap().config;
        assert_eq!((p.hidden_sizes.clone(), p.mesh_density, p.mi_bonus_coef), (vec![32, 32], 10.0, 0.01));
        assert_eq!((p.batch_size, p.max_path_length, p.num_skills, p.max_kl, p.discount), (50_000, 500, 6, 0.01, 0.99));
        let c = find("swimmer-snn-bilinear-mi-code").unwrap().config;
        assert_eq!((c.hidden_sizes.clone(), c.mesh_density, c.mi_bonus_coef), (vec![64, 64], 5.0, 0.05));
        assert_eq!(find("snake-snn-bilinear-mi").unwrap().config.mi_bonus_coef, 0.05);
        assert_eq!(find("swimmer-trpo").unwrap().config.num_skills, 0);
        assert!(find("swimmer-nope").is_err());
        let m = find("swimmer-maze0-com").unwrap().config;
        assert_eq!((m.batch_size, m.max_path_length, m.coef_inner_rew, m.goal_reward), (1_000_000, 10_000, 1.0, 1e6));
        assert_eq!(find("snake-maze0-com").unwrap().config.max_path_length, 35_000);
        assert_eq!(find("swimmer-maze0-com-code").unwrap().config.cell_size, Some(3.0));
        assert_eq!(find("swimmer-maze0-hier").unwrap().config.switch_time, 500);
        assert_eq!(find("snake-gather-hier").unwrap().config.switch_time, 10);
        let g = find("swimmer-gather-benchmark-trpo").unwrap().config;
        assert_eq!((g.max_path_length, g.batch_size, g.sensor_span), (500, 50_000, Some(std::f64::consts::PI)));
    }
}
