"""Per-episode realism: ``obs_noise_range``, ``action_delay_range`` and ``pressure_drift_range`` draw each
row's observation noise, action delay and lung-pressure drift at its reset, from the row's generator."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vf_gym  # noqa: F401
from vf_gym.envs import HoldPitchVectorEnv
from vf_gym.envs.config import Config
from vf_gym.envs.layout import CONTROL

RANGES = dict(obs_noise_range=(0.0, 0.03), action_delay_range=(0, 2), pressure_drift_range=(0.0, 200.0))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"obs_noise_range": (0.02, 0.01)}, "obs_noise_range"),
        ({"obs_noise_range": (0.0, 0.03), "obs_noise": 0.01}, "obs_noise"),
        ({"action_delay_range": (0, 1.5)}, "action_delay_range"),
        ({"action_delay_range": (-1, 2)}, "action_delay_range"),
        ({"pressure_drift_range": (0.0, 2e4)}, "pressure_drift_range"),
        ({"pressure_drift_range": (0.0, 100.0), "pressure_drift": 50.0}, "pressure_drift"),
    ],
)
def test_bad_ranges_raise_naming_the_field(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Config(**kwargs)


def test_draws_per_row_inside_the_ranges_and_vector_equals_single():
    n, steps = 12, 5
    venv = HoldPitchVectorEnv(num_envs=n, **RANGES)
    obs, _ = venv.reset(seed=300)
    b = venv._b
    noise, delay, drift = b.obs_noise.copy(), b.action_delay.copy(), b.pressure_drift.copy()
    assert np.all((noise >= 0.0) & (noise <= 0.03)) and len(set(noise)) == n
    assert set(delay) == {0, 1, 2}  # (12 rows: every value is drawn)
    assert np.all((drift >= 0.0) & (drift <= 200.0)) and len(set(drift)) == n
    acts = np.random.default_rng(3).uniform(-0.6, 0.2, (steps, n, 2)).astype(np.float32)
    V = [obs]
    for a in acts:
        V.append(venv.step(a)[0])
    for i in range(n):
        env = gym.make("vf_gym/HoldPitch-v0", **RANGES)
        rows = [env.reset(seed=300 + i)[0]]
        u = env.unwrapped._b
        assert (u.obs_noise[0], u.action_delay[0], u.pressure_drift[0]) == (noise[i], delay[i], drift[i])
        for k, a in enumerate(acts[:, i]):
            rows.append(env.step(a)[0])
            applied = u.a["CTRL"][0, CONTROL.action0 : CONTROL.action0 + 2]
            if k >= delay[i]:  # the action that acts is the one of delay steps before
                np.testing.assert_array_equal(applied, acts[k - delay[i], i])
        for k, o in enumerate(rows):
            np.testing.assert_array_equal(V[k][i], o)


def test_a_new_episode_draws_again_and_fixed_values_stay_fixed():
    env = gym.make("vf_gym/HoldPitch-v0", **RANGES)
    env.reset(seed=1)
    first = (env.unwrapped._b.obs_noise[0], env.unwrapped._b.pressure_drift[0])
    env.reset()
    assert (env.unwrapped._b.obs_noise[0], env.unwrapped._b.pressure_drift[0]) != first
    fixed = gym.make("vf_gym/HoldPitch-v0", obs_noise=0.01, action_delay=1, pressure_drift=50.0)
    for seed in (1, 2):
        fixed.reset(seed=seed)
        u = fixed.unwrapped._b
        assert (u.obs_noise[0], u.action_delay[0], u.pressure_drift[0]) == (0.01, 1, 50.0)


def test_noise_free_episode_of_a_noisy_range_draws_no_noise():
    # a zero-width draw is impossible (lo < hi), so check the row-wise skip: rows with noise 0 stay exact
    venv = HoldPitchVectorEnv(num_envs=2, obs_noise_range=(0.0, 0.03))
    venv.reset(seed=0)
    venv._b.obs_noise[0] = 0.0
    obs = venv._b.observations(venv._rngs, [0, 1])
    np.testing.assert_array_equal(obs[0], venv._b.a["OBS"][0].astype(np.float32))
    assert not np.array_equal(obs[1], venv._b.a["OBS"][1].astype(np.float32))
