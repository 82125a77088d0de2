"""Frames by MuJoCo's offscreen renderer: the right shape, not blank, following the state."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from test_skills import SNN

import snn4hrl


def looks_like_a_scene(frame: np.ndarray) -> bool:
    # A shaded robot on the background: many colours, and a good share of the pixels not the
    # background's (a blank frame has one colour).
    pixels = frame.reshape(-1, 3)
    colours, counts = np.unique(pixels, axis=0, return_counts=True)
    return len(colours) > 50 and counts.max() < 0.98 * len(pixels)


@pytest.mark.parametrize("env_id", ["snn4hrl/SwimmerMaze0-v0", "snn4hrl/SnakeGather-v0", "snn4hrl/AntPretrain-v0"])
def test_rgb_array_frames_show_the_robot_and_follow_the_state(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array", width=320, height=240)
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8
    assert looks_like_a_scene(first)
    for t in range(30):
        env.step(np.sin(0.3 * t + np.arange(env.action_space.shape[0])))
    later = env.render()
    assert looks_like_a_scene(later) and not np.array_equal(first, later), "the robot moved"


def test_gymnasiums_render_check_and_the_skill_env():
    check_env(gymnasium.make("snn4hrl/SwimmerGather-v0", render_mode="rgb_array").unwrapped)
    env = snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=SNN, render_mode="rgb_array")
    env.reset(seed=0)
    frames = [env.step(k)[0] is not None and env.render() for k in range(3)]
    assert all(f.shape == (480, 480, 3) and looks_like_a_scene(f) for f in frames)


def test_bad_render_input_is_an_error():
    with pytest.raises(ValueError, match="render_mode 'ansi' is not supported"):
        snn4hrl.TaskEnv("swimmer-gather-trpo", render_mode="ansi")
    env = gymnasium.make("snn4hrl/SwimmerGather-v0", render_mode="rgb_array", width=2000, height=10)
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match=r"a frame must be 1×1 to 640×480"):
        env.render()
