"""Trained policies from run directories: ``snn4hrl.load("pretrained/swimmer-snn-bilinear-a0-s10")``.

A loaded policy acts as the Rust sampler acts: ``act(obs, latent)`` is the mean action of skill
``latent`` (0 for a flat policy), ``sample(obs, latent)`` draws ``μ + σ ε`` from the policy's
own stream (``seed(s)`` restarts it), bitwise the actions ``snn4hrl`` computes for the same
observations. A Multi-policy set is a directory of such runs (``policy0`` ...).
"""

from __future__ import annotations

import os

import numpy as np

from snn4hrl import _native


class Policy:
    """A Gaussian policy of a ``pretrain`` or ``train`` run (an SNN, a flat policy)."""

    def __init__(self, run_dir: str | os.PathLike) -> None:
        self.run_dir = os.fspath(run_dir)
        self._native = _native.Policy(self.run_dir)
        self.obs_dim, self.action_dim, self.num_skills = self._native.dims
        self.robot = self._native.robot

    @property
    def std(self) -> np.ndarray:
        """The standard deviation of each action entry."""
        return self._native.std

    def act(self, obs, latent: int = 0) -> np.ndarray:
        """The mean action at ``obs`` under skill ``latent``."""
        return self._native.mean(np.ascontiguousarray(obs, dtype=np.float64), int(latent))

    def sample(self, obs, latent: int = 0) -> np.ndarray:
        """An action drawn from the policy at ``obs`` under skill ``latent``."""
        return self._native.sample(np.ascontiguousarray(obs, dtype=np.float64), int(latent))

    def seed(self, seed: int) -> None:
        """Restarts the stream ``sample`` draws from."""
        self._native.seed(int(seed))

    def __repr__(self) -> str:
        kind = f"{self.num_skills} skills" if self.num_skills else "flat"
        return f"Policy({self.run_dir!r}: {self.robot}, {kind}, obs {self.obs_dim}, action {self.action_dim})"


def load(run_dir: str | os.PathLike) -> Policy:
    """The trained policy of a run directory (see :class:`Policy`)."""
    return Policy(run_dir)
