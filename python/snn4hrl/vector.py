"""A Gymnasium vector environment whose copies step in native threads without the GIL (in the
manner of EnvPool): ``snn4hrl.make_vec("snn4hrl/SwimmerGather-v0", num_envs=16, threads=2)``.

Copy ``i`` is the single environment (:class:`snn4hrl.TaskEnv`) of the same id and options;
``reset(seed=s)`` seeds copy ``i`` with ``s + i`` (Gymnasium's convention), and an episode that
ends is reset at the next ``step`` (``AutoresetMode.NEXT_STEP``, as ``SyncVectorEnv``): that
step ignores the copy's action and returns the reset's observation, reward 0 and neither flag.
The results are the same for any thread count. The worker threads keep their copies and spin
for up to 0.3 ms after a step before they sleep (waking a sleeping thread costs more than a
Swimmer's step), so they take CPU while the caller thinks between steps. ``infos`` holds
``com`` (``(num_envs, 2)``) and in Gather ``apples`` and ``bombs``, each with its ``_key`` mask.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from snn4hrl import _native
from snn4hrl.envs import _override, env_ids, observation_box


class TaskVectorEnv(VectorEnv):
    """``num_envs`` copies of one snn4hrl task, stepped on ``threads`` native threads."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, preset: str, num_envs: int, threads: int | None = None, **options: Any) -> None:
        threads = threads if threads is not None else (os.cpu_count() or 1)
        self._batch = _native.TaskBatch(preset, [_override(k, v) for k, v in options.items()], num_envs, threads)
        self.preset, self.num_envs, self.threads = preset, num_envs, threads
        obs_dim, sensor_dim, action_dim, self.max_path_length = self._batch.dims
        self.single_observation_space = observation_box(obs_dim, sensor_dim)
        self.single_action_space = spaces.Box(-1.0, 1.0, (action_dim,), dtype=np.float64)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._gather = self._batch.kind == "gather"

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None):
        if isinstance(seed, int):
            seed = [seed + i for i in range(self.num_envs)]
        obs, com = self._batch.reset(seed)
        return obs, self._infos(com, np.zeros((self.num_envs, 2), dtype=np.uintp))

    def step(self, actions):
        actions = np.ascontiguousarray(actions, dtype=np.float64).reshape(self.num_envs, -1)
        obs, reward, terminated, truncated, com, caught = self._batch.step(actions)
        return obs, reward, terminated, truncated, self._infos(com, caught)

    def _infos(self, com: np.ndarray, caught: np.ndarray) -> dict[str, Any]:
        mask = np.ones(self.num_envs, dtype=bool)
        infos: dict[str, Any] = {"com": com, "_com": mask}
        if self._gather:
            infos.update(apples=caught[:, 0], _apples=mask, bombs=caught[:, 1], _bombs=mask)
        return infos


def make_vec(env_id: str, num_envs: int, threads: int | None = None, **options: Any) -> TaskVectorEnv:
    """The vector environment of a registered id (``snn4hrl/SwimmerGather-v0``, ...)."""
    ids = env_ids()
    if env_id not in ids:
        raise ValueError(f"unknown id {env_id!r}; snn4hrl.env_ids() lists all {len(ids)}")
    return TaskVectorEnv(ids[env_id], num_envs, threads, **options)

