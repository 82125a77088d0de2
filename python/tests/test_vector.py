"""The native vector environment against Gymnasium's own SyncVectorEnv over the same
environments: the same observations, rewards, flags and infos step for step, autoresets
included, for any thread count."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import snn4hrl


def rollout(envs, steps: int, seed: int) -> list:
    rng = np.random.default_rng(0)
    obs, infos = envs.reset(seed=seed)
    out = [(obs.copy(), infos["com"].copy())]
    for _ in range(steps):
        actions = rng.uniform(-1, 1, (envs.num_envs, envs.single_action_space.shape[0]))
        obs, reward, terminated, truncated, infos = envs.step(actions)
        caught = [infos[k].copy() for k in ("apples", "bombs") if k in infos]
        out.append((obs.copy(), reward.copy(), terminated.copy(), truncated.copy(), infos["com"].copy(), caught))
    return out


def same(a: list, b: list) -> None:
    assert len(a) == len(b)
    for t, (x, y) in enumerate(zip(a, b)):
        for u, v in zip(x, y):
            if isinstance(u, list):
                for p, q in zip(u, v):
                    np.testing.assert_array_equal(p, q, err_msg=f"step {t}")
            else:
                np.testing.assert_array_equal(u, v, err_msg=f"step {t}")


@pytest.mark.parametrize("env_id", ["snn4hrl/SwimmerGather-v0", "snn4hrl/SnakeMaze0-v0"])
@pytest.mark.parametrize("threads", [1, 2])
def test_the_native_vector_env_is_gymnasiums_sync_vector_env(env_id, threads):
    # Paths of 7 steps, so every copy autoresets several times in 30 steps.
    options = {"max_path_length": 7}
    sync = gymnasium.vector.SyncVectorEnv([lambda: gymnasium.make(env_id, **options) for _ in range(5)])
    native = snn4hrl.make_vec(env_id, num_envs=5, threads=threads, **options)
    assert native.single_observation_space == sync.single_observation_space
    assert native.single_action_space == sync.single_action_space
    same(rollout(native, 30, seed=4), rollout(sync, 30, seed=4))


def test_gymnasium_make_vec_reaches_the_native_vector_env():
    envs = gymnasium.make_vec("snn4hrl/SwimmerPretrain-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(envs, snn4hrl.TaskVectorEnv)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (3, envs.single_observation_space.shape[0])


def test_bad_vector_input_is_a_value_error():
    with pytest.raises(ValueError, match="at least one environment"):
        snn4hrl.make_vec("snn4hrl/SwimmerGather-v0", num_envs=0)
    envs = snn4hrl.make_vec("snn4hrl/SwimmerGather-v0", num_envs=2, threads=1)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions have shape \[2, 3\], the vector environment takes \(2, 2\)"):
        envs.step(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="unknown id"):
        snn4hrl.make_vec("snn4hrl/SwimmerJump-v0", num_envs=2)
