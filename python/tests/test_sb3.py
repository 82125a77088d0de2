"""Stable-Baselines3 trains a manager on SkillEnv over a tiny SNN pre-trained from Python."""

from __future__ import annotations

from stable_baselines3 import PPO
from stable_baselines3.common.env_checker import check_env

import snn4hrl


def test_ppo_trains_a_manager_over_skills_pretrained_from_python(tmp_path, monkeypatch):
    # Stable-Baselines3's logger makes a folder of its own, in /tmp unless told otherwise.
    monkeypatch.setenv("SB3_LOGDIR", str(tmp_path / "sb3"))
    skills = snn4hrl.pretrain(
        "swimmer-snn-bilinear-mi", tmp_path / "snn", n_iterations=2, batch_size=2000, max_path_length=100, visit_rollouts=6
    )
    env = snn4hrl.SkillEnv("snn4hrl/SwimmerGather-v0", skills=skills, max_path_length=500)
    check_env(env)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=64, n_epochs=2, seed=0, device="cpu")
    model.learn(total_timesteps=2048)
    assert model.num_timesteps >= 2048
    # 2,048 decisions of T = 10 robot steps, in paths of ⌈500 / 10⌉ = 50 decisions.
    assert len(model.ep_info_buffer) >= 2048 // 50 - 1
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert 0 <= int(action) < env.action_space.n
