"""Gymnasium environments over the Rust tasks of snn4hrl.

Every environment is the task a run of the command line trains on, built by the same code from
the same preset: ``gymnasium.make("snn4hrl/SwimmerMaze0-v0", cell_size=3)`` steps exactly what
``snn4hrl train --preset swimmer-maze0-trpo --set cell_size=3`` samples.

=================  ==========================================================================
Observation        ``Box(float64)``: the robot's own coordinates (``qpos[2:]``, ``qvel``;
                   unbounded), then in the mazes the wall and goal readings of the rays and in
                   Gather the apple and bomb bins (each in ``[0, 1]``).
Action             ``Box(-1, 1, float64)``, one entry per actuator, scaled to the control range
                   and clipped (rllab's convention).
Reward             Pre-training: the speed of the centre of mass minus the control cost.
                   Mazes: ``goal_reward`` (1) on reaching the goal, else 0. Gather: +1 per
                   apple, -1 per bomb (and -10 when the Ant falls).
Start state        The robot's initial pose plus small noise, drawn from the stream that
                   ``reset(seed=...)`` starts (later resets go on with it).
Termination        The task's own end: a maze goal reached, no objects left in Gather, the
                   Ant fallen. Truncation: the run's ``max_path_length`` robot steps.
``info``           ``com``: the robot's centre of mass ``(x, y)``; in Gather also ``apples``
                   and ``bombs``, caught so far in the episode.
Rendering          ``render_mode="rgb_array"``: ``render()`` is a ``(height, width, 3)`` frame
                   (480 × 480 by default, at most 640 × 480) by MuJoCo's offscreen renderer
                   (EGL, headless), the camera following the robot.
=================  ==========================================================================

Options are the run's configuration keys (``README.md``, "Settings"), checked as the command
line checks them; a bad one raises ``ValueError`` with the command line's message.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from snn4hrl import _native


def _override(key: str, value: Any) -> str:
    """``key=value`` as ``--set`` reads it (JSON for numbers, lists and booleans)."""
    if isinstance(value, str):
        return f"{key}={value}"
    return f"{key}={json.dumps(value)}"


_RENDERER_READY = False


def before_first_frame() -> None:
    """Loads triton (when installed) before MuJoCo's renderer first opens a GL context.

    With Mesa's software renderer (llvmpipe, the headless default), the process holds Mesa's
    LLVM; triton, which PyTorch's CUDA wheels install and ``torch`` imports lazily (e.g. when an
    optimizer is made), brings its own LLVM and crashes if it is loaded after Mesa's. Loaded
    before, both work, so a frame does not break a PyTorch learner in the same process.
    """
    global _RENDERER_READY
    if not _RENDERER_READY:
        if importlib.util.find_spec("triton") is not None:
            importlib.import_module("triton")
        _RENDERER_READY = True


def frame(env) -> np.ndarray | None:
    """``env.render()`` for an environment over a native task (``TaskEnv``, ``SkillEnv``)."""
    if env.render_mode is None:
        gymnasium.logger.warn("render() without render_mode: make the env with render_mode='rgb_array'")
        return None
    before_first_frame()
    return env._task.render(env.width, env.height)


def check_render_mode(render_mode: str | None) -> None:
    """``None`` or ``"rgb_array"`` (frames by MuJoCo's offscreen renderer)."""
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode {render_mode!r} is not supported (supported: 'rgb_array')")


def observation_box(obs_dim: int, sensor_dim: int, window: int = 1) -> spaces.Box:
    """The robot's own coordinates unbounded, then ``sensor_dim`` readings in ``[0, 1]``; with a
    ``window``, that many task observations of ``obs_dim // window`` numbers, one after another."""
    one = obs_dim // window
    low = np.concatenate([np.full(one - sensor_dim, -np.inf), np.zeros(sensor_dim)])
    high = np.concatenate([np.full(one - sensor_dim, np.inf), np.ones(sensor_dim)])
    return spaces.Box(np.tile(low, window), np.tile(high, window), dtype=np.float64)


class TaskEnv(gymnasium.Env):
    """One snn4hrl task as a Gymnasium environment (see the module's table)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self, preset: str, render_mode: str | None = None, width: int = 480, height: int = 480, **options: Any
    ) -> None:
        check_render_mode(render_mode)
        self.render_mode, self.width, self.height = render_mode, int(width), int(height)
        self.preset = preset
        self._task = _native.Task(preset, [_override(k, v) for k, v in options.items()])
        self.max_path_length = self._task.max_path_length
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self._task.dt)}
        self.observation_space = observation_box(self._task.obs_dim, self._task.sensor_dim)
        self.action_space = spaces.Box(-1.0, 1.0, (self._task.action_dim,), dtype=np.float64)
        self._steps = 0
        self._started = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is None and not self._started:
            # Gymnasium's convention: an unseeded first reset draws its own seed.
            seed = int(self.np_random.integers(2**63))
        self._started = True
        self._steps = 0
        obs = self._task.reset(seed)
        return obs, self._info(self._task.com, (0, 0))

    def step(self, action):
        action = np.ascontiguousarray(action, dtype=np.float64).reshape(-1)
        obs, reward, done, com, caught, _, _ = self._task.step(action)
        self._steps += 1
        truncated = not done and self._steps >= self.max_path_length
        return obs, float(reward), bool(done), truncated, self._info(com, caught)

    def render(self):
        """The current state as an RGB frame, ``(height, width, 3)`` uint8 (``render_mode="rgb_array"``)."""
        return frame(self)

    def _info(self, com: tuple[float, float], caught: tuple[int, int]) -> dict[str, Any]:
        info: dict[str, Any] = {"com": np.array(com)}
        if self._task.kind == "gather":
            info["apples"], info["bombs"] = caught
        return info


#: Robot name in an id, its preset stem, and the tasks it has presets for.
_ROBOTS = {
    "Swimmer": ("swimmer", ["pretrain", "maze0", "maze1", "maze2", "maze3", "gather", "gather-benchmark"]),
    "Snake": ("snake", ["pretrain", "maze0", "maze1", "maze2", "maze3", "gather", "gather-benchmark"]),
    "Ant": ("ant", ["pretrain", "gather"]),
}

_TASK_IDS = {
    "pretrain": "",
    "maze0": "Maze0",
    "maze1": "Maze1",
    "maze2": "Maze2",
    "maze3": "Maze3",
    "gather": "Gather",
    "gather-benchmark": "GatherBenchmark",
}


def _preset(robot: str, task: str) -> str:
    """The preset whose task settings an id uses: the flat TRPO run of that task."""
    if task == "pretrain":
        return f"{robot}-trpo"
    if robot == "ant" and task == "gather":
        return "ant-gather-hier"
    return f"{robot}-{task}-trpo"


def env_ids() -> dict[str, str]:
    """Every registered id (``snn4hrl/SwimmerGather-v0``, ...) and the preset behind it."""
    ids = {}
    for name, (robot, tasks) in _ROBOTS.items():
        for task in tasks:
            ids[f"snn4hrl/{name}{_TASK_IDS[task] or 'Pretrain'}-v0"] = _preset(robot, task)
    return ids


def register_all() -> None:
    """Registers every id with Gymnasium (done on ``import snn4hrl``)."""
    for env_id, preset in env_ids().items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                env_id,
                entry_point="snn4hrl.envs:TaskEnv",
                vector_entry_point="snn4hrl.vector:TaskVectorEnv",
                kwargs={"preset": preset},
            )
