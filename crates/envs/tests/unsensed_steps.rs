//! Steps that leave the sensors out (`Env::step_unsensed`, what a hierarchy takes between its
//! decisions) give, once `Env::sense` has run, bitwise the observation, reward and end of plain
//! steps, on every task with sensors.

use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::{GatherConfig, MazeConfig, MazeId, ObservationKind, Robot, TaskConfig};

#[test]
fn unsensed_steps_then_sensing_equal_plain_steps() {
    let tasks = [
        TaskConfig::Maze(MazeConfig::paper(Robot::Swimmer, MazeId::Maze0)),
        TaskConfig::Maze(MazeConfig::paper(Robot::Snake, MazeId::Maze1)),
        TaskConfig::Gather(GatherConfig::paper(Robot::Swimmer)),
    ];
    for task in tasks {
        let model = task.model().unwrap();
        let (mut plain, mut unsensed) = (task.make(model.clone()).unwrap(), task.make(model).unwrap());
        let (n, d) = (task.obs_dim(), task.robot().obs_dim(ObservationKind::Ego));
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        plain.reset(&mut Rng::new(3), &mut a);
        unsensed.reset(&mut Rng::new(3), &mut b);
        let mut actions = Rng::new(4);
        let mut stale = 0;
        for t in 1..=300 {
            let action: Vec<f64> = (0..plain.action_dim()).map(|_| actions.normal()).collect();
            let (sa, sb) = (plain.step(&action, &mut a), unsensed.step_unsensed(&action, &mut b));
            assert_eq!(sa, sb, "{task:?}: step {t}");
            assert_eq!(a[..d], b[..d], "{task:?}: the robot's observation at step {t}");
            stale += (a[d..] != b[d..]) as usize;
            if t % 7 == 0 || sa.done {
                unsensed.sense(&mut b);
                assert_eq!(a, b, "{task:?}: the sensed observation at step {t}");
            }
            if sa.done {
                break;
            }
        }
        // The sensors really were left out between the senses (else this test proves nothing).
        assert!(stale > 100, "{task:?}: only {stale} steps with stale sensors");
    }
}
