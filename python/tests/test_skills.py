"""SkillEnv: the manager's MDP over a shipped skill set, against Gymnasium's checker and against
the environment `snn4hrl hier` trains on (`env-trace --skills`)."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from test_envs import ROOT, rust_trace

import snn4hrl

SNN = ROOT / "pretrained" / "swimmer-snn-bilinear-a0-s10"
MULTI = ROOT / "pretrained" / "swimmer-multipolicy"


@pytest.mark.parametrize("skills", [SNN, MULTI])
def test_skill_env_passes_gymnasiums_checker(skills):
    env = snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=skills)
    assert (env.action_space.n, env.switch_time) == (6, 10)
    check_env(env, skip_render_check=True)


@pytest.mark.parametrize("env_id, options", [("snn4hrl/SwimmerGather-v0", {}), ("snn4hrl/SwimmerMaze0-v0", {"switch_time": 50})])
def test_skill_choices_give_the_hierarchys_trajectory(env_id, options):
    env = snn4hrl.SkillEnv(env_id, skills=SNN, **options)
    trace = rust_trace(env.preset, 9, 30, options, skills=SNN)
    obs, _ = env.reset(seed=9)
    assert obs.tolist() == trace[0]["obs"]
    for t, rust in enumerate(trace[1:]):
        obs, reward, terminated, _, info = env.step(t % env.action_space.n)
        assert obs.tolist() == rust["obs"], f"decision {t}"
        assert (reward, terminated, info["com"].tolist()) == (rust["reward"], rust["done"], rust["com"])
        assert info["robot_steps"] == env.switch_time or terminated


def test_a_random_switch_time_gives_the_hierarchys_trajectory_and_cuts_the_path_at_its_robot_steps():
    options = {"switch_time": 5, "switch_time_max": 15, "max_path_length": 100}
    env = snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=SNN, **options)
    assert (env.switch_time, env.switch_time_max) == (5, 15)
    trace = rust_trace(env.preset, 9, 100, options, skills=SNN)
    obs, _ = env.reset(seed=9)
    assert obs.tolist() == trace[0]["obs"]
    lengths = []
    for t, rust in enumerate(trace[1:]):
        obs, reward, terminated, truncated, info = env.step(t % env.action_space.n)
        assert obs.tolist() == rust["obs"], f"decision {t}"
        assert (reward, terminated, info["robot_steps"]) == (rust["reward"], rust["done"], rust["robot_steps"])
        lengths.append(info["robot_steps"])
        # Cut once its 100 robot steps are spent, and not before.
        assert truncated == (sum(lengths) == 100), f"decision {t}: {lengths}"
    assert sum(lengths) == 100 and not terminated
    assert all(5 <= n <= 15 for n in lengths[:-1]) and len(set(lengths[:-1])) > 1, lengths


def test_a_gru_managers_window_is_the_hierarchys_last_task_observations():
    options = {"manager_network": "gru", "hidden_sizes": [32]}
    env = snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=SNN, **options)
    plain = snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=SNN)
    one = plain.observation_space.shape[0]
    assert (env._task.window, env.observation_space.shape) == (10, (10 * one,))
    check_env(env, skip_render_check=True)
    trace = rust_trace(env.preset, 9, 5, options, skills=SNN)
    obs, _ = env.reset(seed=9)
    assert obs.tolist() == trace[0]["obs"] and obs.tolist() == plain.reset(seed=9)[0].tolist() * 10
    for t, rust in enumerate(trace[1:]):
        obs, *_ = env.step(t % env.action_space.n)
        newest, _, *_ = plain.step(t % env.action_space.n)
        assert obs.tolist() == rust["obs"], f"decision {t}"
        # The newest task observation of the window is the plain hierarchy's, bitwise.
        assert obs[-one:].tolist() == newest.tolist(), f"decision {t}"


def test_a_path_is_the_hierarchys_number_of_decisions():
    # max_path_length 25 robot steps at T = 10: ⌈25 / 10⌉ = 3 decisions, as `hier` samples.
    env = snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=SNN, max_path_length=25)
    env.reset(seed=0)
    assert [env.step(0)[3] for _ in range(3)] == [False, False, True]


def test_bad_skill_input_is_a_value_error():
    with pytest.raises(ValueError, match="holds no skills"):
        snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=ROOT / "python")
    with pytest.raises(ValueError, match="not a downstream task"):
        snn4hrl.SkillEnv("snn4hrl/SwimmerPretrain-v0", skills=SNN)
    with pytest.raises(ValueError, match="trained for robot `swimmer`"):
        snn4hrl.SkillEnv("snn4hrl/SnakeGather-v0", skills=SNN)
    with pytest.raises(ValueError, match="termination = learned is trained with `snn4hrl hier`"):
        snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=SNN, termination="learned")
    with pytest.raises(ValueError, match="fine_tune = joint is trained with `snn4hrl hier`"):
        snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=SNN, fine_tune="joint")
    env = snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=SNN)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="skill 6 is out of range"):
        env.step(6)
    assert isinstance(env.step(np.int64(2))[1], float)


def test_a_transition_runs_trajectory_is_the_hierarchys_and_differs_only_after_switches(tmp_path):
    run = snn4hrl.transition(
        "swimmer-transition", out=tmp_path / "transition", skills=SNN, batch_size=600, max_path_length=200,
        n_iterations=1, visit_rollouts=1, verbose=False,
    )
    env = snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=run)
    plain = snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=SNN)
    trace = rust_trace(env.preset, 9, 6, {}, skills=run)
    obs, _ = env.reset(seed=9)
    assert obs.tolist() == trace[0]["obs"] == plain.reset(seed=9)[0].tolist()
    # env-trace's choices, 0, 1, 2, …: a switch at every decision after the first, so only the
    # first (no transition) is the bare SNN's.
    for t, rust in enumerate(trace[1:]):
        obs, reward, terminated, _, _ = env.step(t % env.action_space.n)
        bare, *_ = plain.step(t % env.action_space.n)
        assert (obs.tolist(), reward, terminated) == (rust["obs"], rust["reward"], rust["done"]), f"decision {t}"
        assert (obs.tolist() == bare.tolist()) == (t == 0), f"decision {t}"
    # One skill kept: no switch, no transition, the bare SNN's steps bitwise.
    env.reset(seed=3)
    plain.reset(seed=3)
    for _ in range(4):
        assert env.step(2)[0].tolist() == plain.step(2)[0].tolist()
