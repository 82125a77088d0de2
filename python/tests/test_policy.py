"""snn4hrl.load: a run directory's policy acting as the CLI acts, on the same observations."""

from __future__ import annotations

import json
import subprocess

import gymnasium
import numpy as np
import pytest
from test_envs import BIN, ROOT

import snn4hrl

SNN = ROOT / "pretrained" / "swimmer-snn-bilinear-a0.01-s30"


def policy_trace(run_dir, latent: int, sample_seed: int | None = None) -> list[dict]:
    args = [BIN, "env-trace", "--preset", "swimmer-trpo", "--seed", "4", "--steps", "60"]
    args += ["--policy", str(run_dir), "--latent", str(latent)]
    if sample_seed is not None:
        args += ["--sample-seed", str(sample_seed)]
    out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    return [json.loads(line) for line in out.splitlines()]


@pytest.mark.parametrize("latent", [0, 4])
@pytest.mark.parametrize("sampled", [False, True])
def test_a_loaded_skill_acts_as_the_cli_on_the_same_observations(latent, sampled):
    policy = snn4hrl.load(SNN)
    assert (policy.obs_dim, policy.action_dim, policy.num_skills, policy.robot) == (8, 2, 6, "swimmer")
    trace = policy_trace(SNN, latent, 7 if sampled else None)
    env = gymnasium.make("snn4hrl/SwimmerPretrain-v0")
    obs, _ = env.reset(seed=4)
    policy.seed(7)
    for t, rust in enumerate(trace[1:]):
        action = policy.sample(obs, latent) if sampled else policy.act(obs, latent)
        assert action.tolist() == rust["action"], f"step {t}"
        obs, reward, *_ = env.step(action)
        assert obs.tolist() == rust["obs"] and reward == rust["reward"], f"step {t}"


def test_every_member_of_a_multi_policy_set_loads_as_a_flat_policy():
    for k in range(6):
        p = snn4hrl.load(ROOT / "pretrained" / "swimmer-multipolicy" / f"policy{k}")
        assert p.num_skills == 0 and p.act(np.zeros(8)).shape == (2,)
        assert np.all(p.std > 0)


def test_bad_policy_input_is_a_value_error():
    with pytest.raises(ValueError, match="params.json"):
        snn4hrl.load(ROOT / "python")
    p = snn4hrl.load(SNN)
    with pytest.raises(ValueError, match="observation has 3 entries, the policy takes 8"):
        p.act(np.zeros(3))
    with pytest.raises(ValueError, match="latent 6 is out of range: the policy has 6 skill"):
        p.act(np.zeros(8), latent=6)
