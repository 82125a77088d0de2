//! The planar solver against MuJoCo: every stage and whole substeps from random states, paths
//! under random controls, a maze path that keeps pushing into walls, and the models it refuses.

use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel};
use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::planar::{Handoff, PlanarModel, PlanarSolver, Substep};
use snn4hrl_envs::{
    GatherConfig, MazeConfig, MazeEnv, MazeId, Physics, PretrainConfig, PretrainEnv, Robot, TaskConfig,
};

/// `max |a − b| ≤ tol · max(‖b‖∞, 1)`, with a message naming what differs.
fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let err = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(err <= tol * scale, "{what}: planar {a:?} vs MuJoCo {b:?} (error {err:e}, scale {scale:e})");
}

/// Every model the planar path steps: both robots, plain and in every task.
fn models() -> Vec<(String, Arc<MjModel>)> {
    let mut out = Vec::new();
    for robot in [Robot::Swimmer, Robot::Snake] {
        out.push((format!("{} pretrain", robot.name()), robot.model().unwrap()));
        for maze in [MazeId::Maze0, MazeId::Maze1, MazeId::Maze2, MazeId::Maze3] {
            let c = TaskConfig::Maze(MazeConfig::paper(robot, maze));
            out.push((format!("{} {maze:?}", robot.name()), c.model().unwrap()));
        }
        out.push((format!("{} gather", robot.name()), TaskConfig::Gather(GatherConfig::paper(robot)).model().unwrap()));
    }
    out
}

/// A random state: any position and heading; each hinge inside, exactly at, or beyond a limit;
/// velocities from gentle to violent; controls partly outside the control range.
fn random_state(rng: &mut Rng, model: &MjModel, spread: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let nv = model.ffi().nv as usize;
    let mut qpos = vec![0.0; nv];
    qpos[0] = rng.uniform_range(-spread, spread);
    qpos[1] = rng.uniform_range(-spread, spread);
    qpos[2] = rng.uniform_range(-10.0, 10.0);
    for j in 3..nv {
        let [lo, hi] = model.jnt_range()[j];
        qpos[j] = match rng.below(5) {
            0 => lo,
            1 => hi,
            2 => lo - rng.uniform_range(0.0, 0.1),
            3 => hi + rng.uniform_range(0.0, 0.1),
            _ => rng.uniform_range(lo, hi),
        };
    }
    let scale = [0.1, 1.0, 10.0, 50.0][rng.below(4)];
    let qvel = (0..nv).map(|_| scale * rng.normal()).collect();
    let ctrl = (0..model.ffi().nu as usize).map(|_| rng.uniform_range(-70.0, 70.0)).collect();
    (qpos, qvel, ctrl)
}

fn mujoco_forward(data: &mut MjData<Arc<MjModel>>, qpos: &[f64], qvel: &[f64], ctrl: &[f64]) {
    data.qpos_mut().copy_from_slice(qpos);
    data.qvel_mut().copy_from_slice(qvel);
    data.ctrl_mut().copy_from_slice(ctrl);
    data.forward();
}

#[test]
fn one_substep_matches_mujoco_from_random_states_on_every_model() {
    for (name, model) in models() {
        let planar = Arc::new(PlanarModel::from_mujoco(&model).unwrap_or_else(|e| panic!("{name}: {e}")));
        let nv = planar.nv();
        let mut solver = PlanarSolver::new(planar);
        let mut data = MjData::new(model.clone());
        let mut rng = Rng::new(7);
        let mut seen = std::collections::HashMap::new();
        let (spread, states) = if name.contains("pretrain") { (1e3, 1000) } else { (8.0, 3000) };
        for i in 0..states {
            let (qpos, qvel, ctrl) = random_state(&mut rng, &model, spread);
            mujoco_forward(&mut data, &qpos, &qvel, &ctrl);
            let kind = solver.forward(&qpos, &qvel, &ctrl);
            *seen.entry(kind).or_insert(0) += 1;
            match kind {
                // Walls, and limit sets that change within MuJoCo's solve, are MuJoCo's.
                Substep::Handoff(Handoff::Contact | Handoff::Limit) => continue,
                Substep::Handoff(why) => panic!("{name}: state {i} handed to MuJoCo ({why:?})"),
                _ => {}
            }
            // The wall test is conservative: a substep the planar path takes has no contact.
            assert_eq!(data.ncon(), 0, "{name}: state {i} has a contact the wall test missed");
            let ctx = |stage: &str| format!("{name}, state {i}, {stage}");
            if i < 200 {
                solver.forward_parts(&qpos, &qvel);
                let mut m = vec![0.0; nv * nv];
                data.full_m(&mut m).unwrap();
                assert_close(&ctx("mass matrix"), &solver.data().mass_matrix(), &m, 1e-12);
                assert_close(&ctx("bias force"), solver.data().bias(), data.qfrc_bias(), 1e-11);
                assert_close(&ctx("fluid force"), solver.data().fluid(), data.qfrc_fluid(), 1e-11);
            }
            assert_close(&ctx("qacc"), solver.data().qacc(), data.qacc(), 1e-10);
            let (mut p, mut v) = (qpos.clone(), qvel.clone());
            solver.substep(&mut p, &mut v, &ctrl);
            data.step();
            assert_close(&ctx("qvel"), &v, data.qvel(), 1e-10);
            assert_close(&ctx("qpos"), &p, data.qpos(), 1e-10);
        }
        // Decisive: both kinds of substep were compared, many times, and no limit substep went
        // to MuJoCo.
        let count = |k: Substep| seen.get(&k).copied().unwrap_or(0);
        let (smooth, limit, handed) =
            (count(Substep::Smooth), count(Substep::Limit), count(Substep::Handoff(Handoff::Limit)));
        assert!(
            smooth >= 20 && limit >= 200,
            "{name}: only {smooth} smooth and {limit} limit substeps compared ({seen:?})"
        );
        let iterated = count(Substep::LimitIterated);
        assert!(handed == 0, "{name}: {handed} limit substeps went to MuJoCo against {limit} solved ({seen:?})");
        println!("{name}: {smooth} smooth, {limit} limit, {iterated} with MuJoCo's Newton iterations replayed");
    }
}

fn pretrain_env(robot: Robot, physics: Physics) -> PretrainEnv {
    let mut c = PretrainConfig::new(robot);
    c.physics = physics;
    PretrainEnv::new(c).unwrap()
}

#[test]
fn paths_under_random_controls_follow_mujoco() {
    for robot in [Robot::Swimmer, Robot::Snake] {
        let (mut planar, mut mujoco) = (pretrain_env(robot, Physics::Planar), pretrain_env(robot, Physics::MuJoCo));
        assert_eq!((planar.sim().physics(), mujoco.sim().physics()), (Physics::Planar, Physics::MuJoCo));
        let (mut op, mut om) = (vec![0.0; planar.obs_dim()], vec![0.0; mujoco.obs_dim()]);
        for path in 0..3u64 {
            planar.reset(&mut Rng::new(100 + path), &mut op);
            mujoco.reset(&mut Rng::new(100 + path), &mut om);
            assert_eq!(op, om);
            let mut rng = Rng::new(200 + path);
            for t in 0..500 {
                // Controls up to 1.5: some are clipped.
                let a: Vec<f64> = (0..robot.nu()).map(|_| rng.uniform_range(-1.5, 1.5)).collect();
                let (sp, sm) = (planar.step(&a, &mut op), mujoco.step(&a, &mut om));
                let at = format!("{} path {path} step {t}", robot.name());
                assert_close(&format!("{at}: qpos"), planar.sim().qpos(), mujoco.sim().qpos(), 1e-8);
                assert!((sp.reward - sm.reward).abs() <= 1e-9, "{at}: reward {} vs {}", sp.reward, sm.reward);
                assert_close(&format!("{at}: observation"), &op, &om, 1e-7);
            }
        }
        let counts = planar.sim().substep_counts();
        assert!(counts.limit > 0 && counts.smooth > 0, "{counts:?}");
        assert_eq!(
            counts.smooth + counts.limit + counts.limit_iterated,
            counts.total(),
            "nothing went to MuJoCo: {counts:?}"
        );
    }
}

/// A Swimmer in Maze 0 at `x`, heading `heading`, swimming with a travelling wave: it bumps
/// into the corridor walls again and again.
fn maze_pushing(physics: Physics) -> MazeEnv {
    let mut c = MazeConfig::paper(Robot::Swimmer, MazeId::Maze0);
    c.physics = physics;
    let mut e = MazeEnv::new(c).unwrap();
    let mut obs = vec![0.0; e.obs_dim()];
    e.reset(&mut Rng::new(3), &mut obs);
    e.sim_mut().set_state(&[2.0, 0.0, 0.7, 0.0, 0.0], &[0.0; 5]);
    e
}

fn wave(t: usize) -> [f64; 2] {
    let phase = 0.6 * t as f64;
    [phase.sin(), (phase + 1.2).sin()]
}

#[test]
fn a_maze_path_that_keeps_pushing_into_walls_stays_with_mujoco() {
    // The swimmer's own dynamics amplify rounding over long paths: MuJoCo against itself, with
    // one velocity nudged by 1e-15, parts by 1e-6 after about 1,000 steps of such a gait (docs/
    // RESULTS.md). So the path is compared free-running over its first 500 steps, and over all
    // 2,000 steps in windows of 50 that start from MuJoCo's state.
    let (mut planar, mut mujoco) = (maze_pushing(Physics::Planar), maze_pushing(Physics::MuJoCo));
    let (mut op, mut om) = (vec![0.0; planar.obs_dim()], vec![0.0; mujoco.obs_dim()]);
    let mut free_running = 0.0f64;
    for t in 0..2000 {
        if t >= 500 && t % 50 == 0 {
            let (q, v) = (mujoco.sim().qpos().to_vec(), mujoco.sim().qvel().to_vec());
            planar.sim_mut().set_state(&q, &v);
        }
        let (sp, sm) = (planar.step(&wave(t), &mut op), mujoco.step(&wave(t), &mut om));
        let err = planar.sim().qpos().iter().zip(mujoco.sim().qpos()).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        let bound = if t < 500 { 1e-8 } else { 1e-9 };
        assert!(err <= bound, "step {t}: qpos {:?} vs {:?}", planar.sim().qpos(), mujoco.sim().qpos());
        assert!((sp.reward - sm.reward).abs() <= 1e-9 && sp.done == sm.done, "step {t}");
        assert_close(&format!("step {t}: observation (sensors)"), &op, &om, 1e-6);
        if t < 500 {
            free_running = free_running.max(err);
        }
    }
    let counts = planar.sim().substep_counts();
    // It did push: part of the substeps had wall contacts, and the planar path solved them.
    assert!(counts.contact_planar as f64 > 0.002 * counts.total() as f64 && counts.contact == 0, "{counts:?}");
    assert!(counts.smooth > counts.total() / 2 && counts.limit > 0, "{counts:?}");
    println!("free-running over 500 steps: {free_running:e}; {}", counts.summary());
}

#[test]
fn mujoco_against_itself_parts_on_such_a_path_once_a_velocity_is_nudged_by_1e_15() {
    // Why the maze path above is compared free-running over 500 steps only: the swimmer's own
    // dynamics amplify a rounding-sized difference, with MuJoCo on both sides.
    let (mut a, mut b) = (maze_pushing(Physics::MuJoCo), maze_pushing(Physics::MuJoCo));
    let mut qvel = b.sim().qvel().to_vec();
    qvel[0] += 1e-15;
    let qpos = b.sim().qpos().to_vec();
    b.sim_mut().set_state(&qpos, &qvel);
    let (mut oa, mut ob) = (vec![0.0; a.obs_dim()], vec![0.0; b.obs_dim()]);
    let mut parted = None;
    for t in 0..2000 {
        a.step(&wave(t), &mut oa);
        b.step(&wave(t), &mut ob);
        let err = a.sim().qpos().iter().zip(b.sim().qpos()).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        if err > 1e-6 {
            parted = Some(t);
            break;
        }
    }
    let t = parted.expect("the nudged copy should part by 1e-6 within 2,000 steps");
    assert!(t > 500, "parted at step {t}, inside the free-running window of the test above");
    println!("MuJoCo and its nudged copy part by 1e-6 at step {t}");
}

/// The Snake held against its limits by bang-bang controls for `substeps`, stepped by MuJoCo
/// (`model` may change its options); the planar `qacc` compared with MuJoCo's at every substep.
/// Returns how many substeps replayed MuJoCo's Newton iterations and how many went to MuJoCo.
fn snake_against_its_limits(model: Arc<MjModel>, substeps: usize) -> (usize, usize) {
    let mut solver = PlanarSolver::new(Arc::new(PlanarModel::from_mujoco(&model).unwrap()));
    let mut data = MjData::new(model.clone());
    let mut rng = Rng::new(3);
    let (mut iterated, mut handed) = (0, 0);
    for t in 0..substeps {
        let ctrl: Vec<f64> = (0..4)
            .map(|i| 50.0 * ((t / 3000) as f64 * 1.3 + 0.5 * i as f64).sin().signum() + 20.0 * rng.normal())
            .collect();
        data.ctrl_mut().copy_from_slice(&ctrl);
        data.forward();
        let (q, v) = (data.qpos().to_vec(), data.qvel().to_vec());
        match solver.forward(&q, &v, &ctrl) {
            Substep::Handoff(Handoff::Limit) => handed += 1,
            Substep::Handoff(why) => panic!("substep {t}: {why:?}"),
            kind => {
                iterated += usize::from(kind == Substep::LimitIterated);
                let what =
                    format!("substep {t} ({kind:?}, {} Newton iterations in MuJoCo): qacc", data.solver_niter()[0]);
                assert_close(&what, solver.data().qacc(), data.qacc(), 1e-10);
            }
        }
        data.step();
    }
    (iterated, handed)
}

#[test]
fn a_snake_whose_limit_set_changes_within_the_solve_follows_mujocos_newton_iterations() {
    // The Snake held against its limits by bang-bang controls. At some substeps two rows are
    // active at the unconstrained acceleration and one is not at the optimum; MuJoCo's Newton
    // solver then stops where its tolerances say, e.g. after one iteration 1.4e-3 away from the
    // exact optimum (which the planar solver once returned). The replay of its iterations must
    // stop at the same place, with islands (the default: the tolerances scale with trace M) and
    // without (they scale with the mean inertia).
    let model = Robot::Snake.model().unwrap();
    let (iterated, handed) = snake_against_its_limits(model.clone(), 20_000);
    println!("islands: {iterated} of 20,000 substeps replayed MuJoCo's Newton iterations");
    assert!(iterated >= 200 && handed == 0, "{iterated} replayed, {handed} handed to MuJoCo");
    let mut no_islands = (*model).clone();
    no_islands.opt_mut().disableflags |= mujoco_rs::mujoco_c::mjtDisableBit::mjDSBL_ISLAND as i32;
    let (iterated, handed) = snake_against_its_limits(Arc::new(no_islands), 20_000);
    assert!(iterated >= 200 && handed == 0, "without islands: {iterated} replayed, {handed} handed to MuJoCo");
}

#[test]
fn armature_damping_and_stiffness_follow_mujoco() {
    // With damping the solver forms the mass matrix (implicit damping needs it); without, it
    // runs the articulated-body algorithm, where armature enters each joint's D.
    for joint in [
        r#"<joint armature="0.3" damping="2" stiffness="40"/>"#,
        r#"<joint armature="0.3" damping="0" stiffness="40"/>"#,
    ] {
        let xml = Robot::Swimmer
            .mjcf()
            .replace(r#"<joint armature="0" damping="0" stiffness="0"/>"#, joint)
            .replace("<!--TASK_WORLDBODY-->", "")
            .replace("<!--TASK_CONTACT-->", "");
        let model = Arc::new(MjModel::from_xml_string(&xml).unwrap());
        assert!(model.jnt_stiffness()[4] > 0.0 && model.dof_armature()[2] > 0.0);
        let mut solver = PlanarSolver::new(Arc::new(PlanarModel::from_mujoco(&model).unwrap()));
        let mut data = MjData::new(model.clone());
        let mut rng = Rng::new(11);
        for i in 0..300 {
            let (qpos, qvel, ctrl) = random_state(&mut rng, &model, 5.0);
            mujoco_forward(&mut data, &qpos, &qvel, &ctrl);
            match solver.forward(&qpos, &qvel, &ctrl) {
                Substep::Handoff(Handoff::Limit) => continue,
                Substep::Handoff(why) => panic!("state {i}: {why:?}"),
                _ => {}
            }
            let at = |what: &str| format!("{joint}, state {i}: {what}");
            assert_close(&at("qacc"), solver.data().qacc(), data.qacc(), 1e-10);
            let (mut p, mut v) = (qpos.clone(), qvel.clone());
            solver.substep(&mut p, &mut v, &ctrl);
            data.step();
            assert_close(&at("qvel"), &v, data.qvel(), 1e-10);
            assert_close(&at("qpos"), &p, data.qpos(), 1e-10);
        }
    }
}

#[test]
fn the_avx2_compilation_steps_bitwise_as_the_portable_one() {
    // Every model, and the Swimmer with armature, damping and stiffness: 60 random starts per
    // model, 300 substeps each under random controls, through smooth, limit, Newton and
    // handoff substeps alike.
    let xml = Robot::Swimmer
        .mjcf()
        .replace(
            r#"<joint armature="0" damping="0" stiffness="0"/>"#,
            r#"<joint armature="0.3" damping="2" stiffness="40"/>"#,
        )
        .replace("<!--TASK_WORLDBODY-->", "")
        .replace("<!--TASK_CONTACT-->", "");
    let mut all = models();
    all.push(("swimmer, damped".into(), Arc::new(MjModel::from_xml_string(&xml).unwrap())));
    let mut kinds = std::collections::HashSet::new();
    for (name, model) in all {
        let planar = Arc::new(PlanarModel::from_mujoco(&model).unwrap());
        let (mut wide, mut portable) = (PlanarSolver::new(planar.clone()), PlanarSolver::new(planar));
        portable.set_avx2(false);
        assert!(!portable.avx2());
        if !wide.avx2() {
            eprintln!("this CPU has no AVX2: only the portable compilation runs here");
            return;
        }
        let mut rng = Rng::new(13);
        for start in 0..60 {
            let (qpos, qvel, _) = random_state(&mut rng, &model, 8.0);
            let ((mut p1, mut v1), (mut p2, mut v2)) = ((qpos.clone(), qvel.clone()), (qpos, qvel));
            for t in 0..300 {
                let ctrl: Vec<f64> = (0..model.ffi().nu as usize).map(|_| rng.uniform_range(-2.0, 2.0)).collect();
                let (k1, k2) = (wide.substep(&mut p1, &mut v1, &ctrl), portable.substep(&mut p2, &mut v2, &ctrl));
                assert_eq!(k1, k2, "{name}, start {start}, substep {t}");
                assert!(p1 == p2 && v1 == v2, "{name}, start {start}, substep {t}: {p1:?} {v1:?} vs {p2:?} {v2:?}");
                assert_eq!(wide.data().qacc(), portable.data().qacc());
                kinds.insert(k1);
                if matches!(k1, Substep::Handoff(_)) {
                    break;
                }
            }
        }
    }
    for kind in [Substep::Smooth, Substep::Limit, Substep::LimitIterated, Substep::Handoff(Handoff::Contact)] {
        assert!(kinds.contains(&kind), "no {kind:?} substep was compared: {kinds:?}");
    }
}

#[test]
fn models_it_cannot_reproduce_are_refused_with_what_they_lack() {
    let swimmer = Robot::Swimmer.mjcf().replace("<!--TASK_WORLDBODY-->", "").replace("<!--TASK_CONTACT-->", "");
    let refusal = |xml: &str| {
        let model = MjModel::from_xml_string(xml).unwrap();
        PlanarModel::from_mujoco(&model).unwrap_err().to_string()
    };
    let cases = [
        (swimmer.replace(r#"integrator="Euler""#, r#"integrator="RK4""#), "integrator is not Euler"),
        (swimmer.replace(r#"viscosity="0.1""#, r#"viscosity="0.1" wind="1 0 0""#), "wind"),
        (
            swimmer.replace(
                r#"name="mid_geom" type="capsule""#,
                r#"name="mid_geom" fluidshape="ellipsoid" type="capsule""#,
            ),
            "ellipsoid",
        ),
        (
            swimmer.replace(r#"name="rot3" type="hinge" axis="0 0 1""#, r#"name="rot3" type="hinge" axis="0 1 0""#),
            "`rot3` does not turn about the z axis",
        ),
        (
            swimmer
                .replace(
                    r#"<joint name="rot3" type="hinge" axis="0 0 1" pos="0 0 0" range="-100 100"/>"#,
                    r#"<joint name="rot3" type="ball" pos="0 0 0"/>"#,
                )
                .replace(r#"<motor joint="rot3" ctrlrange="-50 50" gear="1"/>"#, ""),
            "`rot3` is a",
        ),
        (
            swimmer.replace(
                "<actuator>",
                r#"<tendon><fixed name="t"><joint joint="rot2" coef="1"/></fixed></tendon><actuator>"#,
            ),
            "tendons",
        ),
        (
            swimmer
                .replace(r#"<motor joint="rot3" ctrlrange="-50 50" gear="1"/>"#, r#"<position joint="rot3" kp="10"/>"#),
            "not a fixed-gain motor",
        ),
        (swimmer.replace("</actuator>", r#"</actuator><sensor><jointpos joint="rot2"/></sensor>"#), "sensors"),
        (
            swimmer.replace(r#"<flag warmstart="disable"/>"#, r#"<flag warmstart="disable" energy="enable"/>"#),
            "enabled option flags",
        ),
    ];
    for (xml, want) in cases {
        let message = refusal(&xml);
        assert!(message.contains(want) && message.contains("physics = mujoco"), "{message:?} should name {want:?}");
    }
    // Solver settings where MuJoCo's Newton iterations may stop short of the optimum (a loose
    // tolerance, a warm start): the model is accepted, but its limit substeps go to MuJoCo.
    let beyond_limit = [0.0, 0.0, 0.3, 1.9, -0.2];
    for (from, to) in
        [(r#"iterations="1000""#, r#"iterations="1000" tolerance="1e-2""#), (r#"<flag warmstart="disable"/>"#, "")]
    {
        let model = MjModel::from_xml_string(&swimmer.replace(from, to)).unwrap();
        let mut solver = PlanarSolver::new(Arc::new(PlanarModel::from_mujoco(&model).unwrap()));
        assert_eq!(solver.forward(&beyond_limit, &[0.0; 5], &[10.0, 10.0]), Substep::Handoff(Handoff::Limit), "{to}");
        assert_eq!(solver.forward(&[0.0; 5], &[0.0; 5], &[10.0, 10.0]), Substep::Smooth, "{to}");
    }
    // The Ant walks in 3-d: its environments refuse the planar path at construction.
    let mut c = PretrainConfig::new(Robot::Ant);
    assert_eq!(c.physics, Physics::MuJoCo);
    c.physics = Physics::Planar;
    let err = PretrainEnv::new(c).err().unwrap().to_string();
    assert!(err.contains("not the ant"), "{err}");
    let ant = PlanarModel::from_mujoco(&Robot::Ant.model().unwrap()).unwrap_err().to_string();
    assert!(ant.contains("not Euler"), "{ant}");
}
