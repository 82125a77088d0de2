//! Simulations stepped together in lanes against the same simulations stepped alone: bitwise
//! the same states, accelerations, clocks and substep counts, on every model the planar path
//! steps, over paths that cross joint limits (and MuJoCo's Newton iterations), push into walls
//! and reset, with joint limits solved natively or sent to MuJoCo, at widths 1, 4 and 8,
//! compiled portably and for the CPU.

use snn4hrl_core::Rng;
use snn4hrl_envs::{
    GatherConfig, LaneCounts, MazeConfig, MazeId, PretrainConfig, Robot, Sim, SimLanes, SubstepCounts, TaskConfig,
    TaskEnv,
};

/// Simulations per group: not a multiple of 4 or 8, so the last register is part-filled.
const SIMS: usize = 11;
/// Control steps per comparison.
const STEPS: usize = 200;

fn configs() -> Vec<(String, TaskConfig)> {
    let mut out = Vec::new();
    for robot in [Robot::Swimmer, Robot::Snake] {
        out.push((format!("{} pretrain", robot.name()), TaskConfig::Pretrain(PretrainConfig::new(robot))));
        for maze in [MazeId::Maze0, MazeId::Maze1, MazeId::Maze2] {
            out.push((format!("{} {maze:?}", robot.name()), TaskConfig::Maze(MazeConfig::paper(robot, maze))));
        }
        out.push((format!("{} gather", robot.name()), TaskConfig::Gather(GatherConfig::paper(robot))));
    }
    out
}

/// `SIMS` environments of `config`, on one shared model.
fn envs(config: &TaskConfig) -> Vec<TaskEnv> {
    let model = config.model().unwrap();
    (0..SIMS).map(|_| config.make(model.clone()).unwrap()).collect()
}

/// A start state for simulation `i`: near the origin for some, scattered over the maze's
/// neighbourhood (often against a wall) for others, joints anywhere in their range and
/// beyond, velocities gentle to violent.
fn start(sim: &Sim, rng: &mut Rng, spread: f64) -> (Vec<f64>, Vec<f64>) {
    let nv = sim.qvel().len();
    let mut qpos = vec![0.0; nv];
    qpos[0] = rng.uniform_range(-spread, spread);
    qpos[1] = rng.uniform_range(-spread, spread);
    qpos[2] = rng.uniform_range(-4.0, 4.0);
    for j in 3..nv {
        let [lo, hi] = sim.model().jnt_range()[j];
        qpos[j] = rng.uniform_range(lo - 0.05, hi + 0.05);
    }
    let scale = [0.1, 1.0, 5.0][rng.below(3)];
    (qpos, (0..nv).map(|_| scale * rng.normal()).collect())
}

/// For every third simulation, bang-bang controls with noise held for 40 steps (which press
/// the joints against their limits until the active set changes within MuJoCo's solve); for the
/// others, random controls, partly out of range.
fn action(rng: &mut Rng, sim: usize, step: usize, out: &mut [f64]) {
    for (i, a) in out.iter_mut().enumerate() {
        *a = if sim.is_multiple_of(3) {
            let sign = if (step / 40 + i + sim).is_multiple_of(2) { 1.0 } else { -1.0 };
            sign + 0.4 * rng.normal()
        } else if (step / 15 + i).is_multiple_of(2) {
            rng.uniform_range(-1.0, 1.0)
        } else {
            rng.uniform_range(-3.0, 3.0)
        };
    }
}

struct Trace {
    states: Vec<Vec<u64>>,
    counts: Vec<SubstepCounts>,
}

/// Runs every simulation `STEPS` control steps (resetting each now and then), alone or in
/// `lanes`, and records the bits of every state.
fn run(config: &TaskConfig, mut lanes: Option<&mut SimLanes>) -> Trace {
    let mut envs = envs(config);
    // Every fourth simulation sends its joint-limit substeps to MuJoCo.
    for (i, env) in envs.iter_mut().enumerate() {
        env.sim_mut().set_native_limits(i % 4 != 1);
    }
    let spread = if matches!(config, TaskConfig::Maze(_)) { 5.0 } else { 1.0 };
    let mut rngs: Vec<Rng> = (0..SIMS as u64).map(|i| Rng::stream(&[7, i])).collect();
    let mut states = Vec::new();
    let mut action_buf = vec![0.0; envs[0].sim_mut().action_dim()];
    for step in 0..STEPS {
        for (i, env) in envs.iter_mut().enumerate() {
            let sim = env.sim_mut();
            if (step + 13 * i) % 97 == 0 {
                let (qpos, qvel) = start(sim, &mut rngs[i], spread);
                sim.set_state(&qpos, &qvel);
            }
            action(&mut rngs[i], i, step, &mut action_buf);
            sim.set_action(&action_buf);
        }
        match lanes.as_deref_mut() {
            Some(lanes) => {
                let mut sims: Vec<&mut Sim> = envs.iter_mut().map(TaskEnv::sim_mut).collect();
                lanes.step_raw(&mut sims);
            }
            None => envs.iter_mut().for_each(|e| e.sim_mut().step_raw_set()),
        }
        for env in &mut envs {
            let sim = env.sim_mut();
            sim.refresh();
            let d = sim.data();
            let bits = [sim.qpos(), sim.qvel(), d.qacc_warmstart(), d.qacc(), &[d.time()], &sim.com()]
                .concat()
                .iter()
                .map(|x| x.to_bits())
                .collect();
            states.push(bits);
        }
    }
    Trace { states, counts: envs.iter_mut().map(|e| e.sim_mut().substep_counts()).collect() }
}

#[test]
fn lanes_give_the_bits_of_each_simulation_stepped_alone() {
    let mut widths = vec![(1, false), (4, false), (8, false)];
    for native in [4, 8] {
        if snn4hrl_envs::cpu_lane_width() >= native {
            widths.push((native, true));
        }
    }
    let (mut total, mut in_lanes) = (SubstepCounts::default(), LaneCounts::default());
    for (name, config) in configs() {
        let alone = run(&config, None);
        for &(width, native) in &widths {
            let probe = envs(&config).swap_remove(0);
            let mut probe = probe;
            let mut lanes = SimLanes::with_width(probe.sim_mut(), width, native).expect("planar model without damping");
            let together = run(&config, Some(&mut lanes));
            for (k, (a, b)) in alone.states.iter().zip(&together.states).enumerate() {
                assert!(
                    a == b,
                    "{name}, width {width} (native {native}): simulation {} differs at step {}",
                    k % SIMS,
                    k / SIMS
                );
            }
            assert_eq!(alone.counts, together.counts, "{name}, width {width}: substep counts");
            let taken = lanes.take_counts();
            in_lanes.lanes += taken.lanes;
            in_lanes.lanes_limit += taken.lanes_limit;
            in_lanes.scalar += taken.scalar;
        }
        alone.counts.iter().for_each(|c| total.add(c));
    }
    // The paths met what the lanes hand to the scalar path, and the lanes took the rest.
    assert!(total.limit > 10_000 && total.limit_iterated > 20, "{}", total.summary());
    assert!(total.contact_planar > 1_000 && total.smooth > 50_000, "{}", total.summary());
    assert!(in_lanes.lanes > in_lanes.scalar && in_lanes.lanes_limit > 100_000, "{in_lanes:?}");
    assert!(total.limit_handoff > 1_000, "{}", total.summary());
}
