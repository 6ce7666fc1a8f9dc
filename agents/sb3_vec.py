"""The Stable-Baselines3 ``VecEnv`` used for training: the env package's adapter.

``vf_gym.envs.sb3.HoldPitchSB3VecEnv`` steps N folds in one numba call (the
native batch of the vector env) and follows SB3's conventions: same-step
reset, ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]``,
seeds from :meth:`seed` (row i gets seed + i at the next reset).
"""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.vec_env.base_vec_env import VecEnv

import vf_gym  # noqa: F401  (registers the ids)


def make_sb3_vec_env(env_id: str, num_envs: int, seed: int | None = None, **env_kwargs: Any) -> VecEnv:
    """The SB3 VecEnv of ``num_envs`` rows of ``env_id``, seeded (row i gets seed + i at the first reset)."""
    from vf_gym.envs.sb3 import HoldPitchSB3VecEnv

    venv = HoldPitchSB3VecEnv(env_id, num_envs=num_envs, **env_kwargs)
    venv.seed(seed)
    return venv
