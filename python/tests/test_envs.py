"""The Gymnasium environments: Gymnasium's own checker on every id, and every trajectory bitwise
the one a Rust run's environment takes (`snn4hrl env-trace`, the environments `snn4hrl train`
builds) for the same seed and actions."""

from __future__ import annotations

import json
import math
import os
import pathlib
import subprocess

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import snn4hrl

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("SNN4HRL_BIN", str(ROOT / "target" / "release" / "snn4hrl"))


def rust_trace(preset: str, seed: int, steps: int, options: dict, skills: pathlib.Path | None = None) -> list[dict]:
    """The path `snn4hrl env-trace` prints: the environment a run builds (over `skills`: hier's)."""
    sets = [f"--set={k}={json.dumps(v) if not isinstance(v, str) else v}" for k, v in options.items()]
    over = ["--skills", str(skills)] if skills else []
    out = subprocess.run(
        [BIN, "env-trace", "--preset", preset, "--seed", str(seed), "--steps", str(steps), *sets, *over],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return [json.loads(line) for line in out.splitlines()]


def action(t: int, n: int) -> np.ndarray:
    # The actions of `env-trace`: a_i = sin(0.37 t + 1.3 i), with the C library's sin as Rust's.
    return np.array([math.sin(0.37 * t + 1.3 * i) for i in range(n)])


@pytest.mark.parametrize("env_id", sorted(snn4hrl.env_ids()))
def test_every_registered_env_passes_gymnasiums_checker(env_id):
    env = gymnasium.make(env_id)
    # The unbounded robot coordinates draw Gymnasium's warning about infinite bounds; nothing else.
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float64 and env.observation_space.contains(obs)
    assert info["com"].shape == (2,)


@pytest.mark.parametrize(
    "env_id, options, steps",
    [
        ("snn4hrl/SwimmerGather-v0", {}, 300),
        ("snn4hrl/SwimmerMaze0-v0", {"cell_size": 3}, 300),
        ("snn4hrl/SnakeGatherBenchmark-v0", {}, 200),
        ("snn4hrl/SwimmerPretrain-v0", {"physics": "mujoco"}, 200),
        ("snn4hrl/AntPretrain-v0", {}, 100),
    ],
)
def test_trajectories_are_bitwise_the_rust_ones(env_id, options, steps):
    preset = snn4hrl.env_ids()[env_id]
    trace = rust_trace(preset, 5, steps, options)
    env = gymnasium.make(env_id, **options)
    obs, _ = env.reset(seed=5)
    assert obs.tolist() == trace[0]["obs"]
    for t, rust in enumerate(trace[1:]):
        obs, reward, terminated, _, info = env.step(action(t, env.action_space.shape[0]))
        assert obs.tolist() == rust["obs"], f"step {t}"
        assert (reward, terminated, info["com"].tolist()) == (rust["reward"], rust["done"], rust["com"]), f"step {t}"


def test_resets_go_on_with_the_stream_a_seed_starts():
    env = gymnasium.make("snn4hrl/SwimmerGather-v0")
    first, _ = env.reset(seed=11)
    second, _ = env.reset()
    again, _ = env.reset(seed=11)
    assert first.tolist() == again.tolist()
    assert first.tolist() != second.tolist(), "an unseeded reset draws a new start state"


def test_the_path_length_cut_is_truncation():
    env = gymnasium.make("snn4hrl/SwimmerMaze0-v0", max_path_length=3)
    env.reset(seed=1)
    flags = [env.step(np.zeros(2))[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]


def test_gather_reports_what_was_caught():
    env = gymnasium.make("snn4hrl/SnakeGather-v0")
    _, info = env.reset(seed=2)
    assert (info["apples"], info["bombs"]) == (0, 0)
    _, _, _, _, info = env.step(np.zeros(4))
    assert set(info) == {"com", "apples", "bombs"}


@pytest.mark.parametrize(
    "options, message",
    [
        ({"cell_size": -1}, "cell_size must be in (0, 100], got -1"),
        ({"no_such_key": 1}, "no_such_key"),
        ({"physics": "bullet"}, "unknown physics `bullet` (known: planar, mujoco)"),
    ],
)
def test_bad_options_are_one_line_value_errors(options, message):
    with pytest.raises(ValueError) as e:
        gymnasium.make("snn4hrl/SwimmerMaze0-v0", **options)
    assert message in str(e.value) and "\n" not in str(e.value)


def test_bad_actions_are_value_errors():
    env = gymnasium.make("snn4hrl/SwimmerPretrain-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action has 3 entries, the task takes 2"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))
