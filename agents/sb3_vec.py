"""Stable-Baselines3 ``VecEnv`` over the native HoldPitch vector env.

SB3 expects same-step autoreset (the observation returned with ``done`` is
already the first observation of the next episode, the last one is in
``info["terminal_observation"]``), the native vector env autoresets on the
next step (Gymnasium's NEXT_STEP mode).  :func:`make_sb3_vec_env` uses the
environment package's own adapter, ``vf_gym.envs.sb3.HoldPitchSB3VecEnv``,
when it is importable, and falls back to :class:`NativeSB3VecEnv` below
otherwise (written while that adapter did not exist yet).

The fallback resets finished rows in the same step through the vector env's
row reset (``HoldPitchVectorEnv._b.reset_rows``, the code path the vector
env itself uses for its NEXT_STEP reset), so rows draw their new episode from
their own generator exactly as the native autoreset would.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

import vf_gym  # noqa: F401  (registers the ids)

#: info keys copied into SB3's per-row info dicts
INFO_KEYS = ("f0_hz", "target_hz", "pitch_error_st", "regime", "phonating", "sigma_max_pa",
             "p_lungs_pa", "gap_mm", "q_lps", "termination_reason")


class NativeSB3VecEnv(VecEnv):
    """SB3 VecEnv over ``gymnasium.make_vec(env_id, num_envs=N)`` (the native vector env)."""

    def __init__(self, env_id: str, num_envs: int, seed: int | None = None, **env_kwargs: Any):
        self.venv = gym.make_vec(env_id, num_envs=num_envs, **env_kwargs)
        self.native = self.venv.unwrapped
        if not hasattr(self.native, "_b"):
            raise TypeError(f"{env_id} did not build the native HoldPitch vector env")
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self.env_id = env_id
        self._seed = seed
        self._actions: np.ndarray | None = None

    # SB3 calls seed() before reset(); we seed the native env on the first reset
    def seed(self, seed: int | None = None):
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)

    def step_wait(self):
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        done = term | trunc
        infos = [{k: (info[k][i].item() if hasattr(info[k][i], "item") else info[k][i]) for k in INFO_KEYS}
                 for i in range(self.num_envs)]
        rows = np.flatnonzero(done)
        if len(rows):
            nat = self.native
            for i in rows:
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            nat._b.reset_rows(rows, [nat._rngs[i] for i in rows], [None] * len(rows))
            nat._elapsed[rows] = 0
            nat._autoreset[rows] = False
            obs = obs.copy()
            obs[rows] = nat._b.observations(nat._rngs, rows)[rows]
        return obs, rew.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    # ---------------------------------------------------------------- attributes
    def get_attr(self, attr_name, indices=None):
        n = len(list(self._get_indices(indices)))
        return [getattr(self.native, attr_name, None)] * n

    def set_attr(self, attr_name, value, indices=None) -> None:
        setattr(self.native, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise NotImplementedError("env_method is not supported by the native vector env adapter")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(list(self._get_indices(indices)))


def make_sb3_vec_env(env_id: str, num_envs: int, seed: int | None = None, **env_kwargs: Any) -> VecEnv:
    """The SB3 VecEnv for ``env_id``, seeded (row i gets seed + i at the first reset).

    ``vf_gym.envs.sb3.HoldPitchSB3VecEnv`` (the environment package's adapter)
    if it is importable, else the fallback :class:`NativeSB3VecEnv`.
    """
    try:
        from vf_gym.envs.sb3 import HoldPitchSB3VecEnv
    except ImportError:
        return NativeSB3VecEnv(env_id, num_envs, seed=seed, **env_kwargs)
    venv = HoldPitchSB3VecEnv(env_id, num_envs=num_envs, **env_kwargs)
    venv.seed(seed)
    return venv
