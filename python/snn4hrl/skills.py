"""The manager's MDP over a frozen skill set, as a Gymnasium environment, so that any Python RL
library can train the manager of the paper's hierarchy:

    env = snn4hrl.SkillEnv("snn4hrl/SwimmerMaze0-v0", skills="pretrained/swimmer-snn-bilinear-a0.01-s10")

=================  ==========================================================================
Observation        The task's (``snn4hrl.TaskEnv``): the robot's coordinates and the sensors.
                   With ``manager_network="gru"`` (and one hidden width, ``hidden_sizes=[32]``),
                   a recurrent manager's input: the task observations after each of the last
                   ``switch_time`` robot steps, oldest first (at reset, the first one repeated).
Action             ``Discrete(K)``: skill ``k`` (the SNN's latent ``k``, or the ``k``-th policy
                   of a Multi-policy set) runs for ``switch_time`` robot steps (with
                   ``switch_time_max``, a number drawn uniformly from
                   ``switch_time…switch_time_max`` each decision), its actions sampled from
                   its Gaussian, or until the task ends.
Reward             The task's rewards summed over those robot steps.
Termination        The task's own end. Truncation: ``⌈max_path_length / switch_time⌉``
                   decisions, the paths ``snn4hrl hier`` samples; with ``switch_time_max``,
                   ``max_path_length`` robot steps (the last decision cut to fit).
``info``           ``com``, ``robot_steps`` (of this decision) and, in Gather, ``apples`` and
                   ``bombs``.
=================  ==========================================================================

The skills and the task are those of ``snn4hrl hier --preset ROBOT-TASK-hier --skills DIR``:
the same switch time (the paper's: 500 in the mazes, 10 in Gather) unless ``switch_time=`` says
otherwise, and bitwise the same robot trajectories for the same seed and skill choices.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from snn4hrl import _native
from snn4hrl.envs import _override, check_render_mode, env_ids, frame, observation_box


def hier_preset(env_id: str) -> str:
    """The ``*-hier`` preset of a downstream id (``snn4hrl/SwimmerMaze0-v0`` → ``swimmer-maze0-hier``)."""
    preset = env_ids().get(env_id)
    if preset is None:
        raise ValueError(f"unknown id {env_id!r}; snn4hrl.env_ids() lists them")
    if not preset.endswith(("-trpo", "-hier")) or preset.count("-") < 2:
        raise ValueError(f"{env_id} is not a downstream task (a maze or Gather), so it has no skills to switch")
    return preset.rsplit("-", 1)[0] + "-hier"


class SkillEnv(gymnasium.Env):
    """A downstream task seen through frozen skills (see the module's table)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        env_id: str,
        skills: str | os.PathLike,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        **options: Any,
    ) -> None:
        check_render_mode(render_mode)
        self.render_mode, self.width, self.height = render_mode, int(width), int(height)
        self.preset = hier_preset(env_id)
        overrides = [_override(k, v) for k, v in options.items()]
        self._task = _native.Task(self.preset, overrides, os.fspath(skills))
        self.num_skills, self.switch_time, self.switch_time_max = self._task.skills
        self.max_path_length = self._task.max_path_length
        # One frame per decision: the state at the end of its T robot steps (on average).
        mean_t = (self.switch_time + self.switch_time_max) / 2 if self.switch_time_max else self.switch_time
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / (self._task.dt * mean_t)))}
        self.observation_space = observation_box(self._task.obs_dim, self._task.sensor_dim, self._task.window)
        self.action_space = spaces.Discrete(self.num_skills)
        self._steps, self._started = 0, False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is None and not self._started:
            seed = int(self.np_random.integers(2**63))
        self._started, self._steps = True, 0
        obs = self._task.reset(seed)
        return obs, self._info(self._task.com, (0, 0), 0)

    def step(self, action):
        k = int(action)
        if not 0 <= k < self.num_skills:
            raise ValueError(f"skill {k} is out of range: the set has {self.num_skills}")
        choice = np.zeros(self.num_skills)
        choice[k] = 1.0
        obs, reward, done, com, caught, robot_steps, spent = self._task.step(choice)
        self._steps += 1
        truncated = not done and (self._steps >= self.max_path_length or spent)
        return obs, float(reward), bool(done), truncated, self._info(com, caught, robot_steps)

    def render(self):
        """The state after the last decision as an RGB frame (``render_mode="rgb_array"``)."""
        return frame(self)

    def _info(self, com, caught, robot_steps: int) -> dict[str, Any]:
        info: dict[str, Any] = {"com": np.array(com), "robot_steps": robot_steps}
        if self._task.kind == "gather":
            info["apples"], info["bombs"] = caught
        return info
