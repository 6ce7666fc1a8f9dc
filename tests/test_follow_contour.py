"""vf_gym/FollowContour-v0: the contour reaches the env step by step, the observation table quotes the
bounds, the constant action fails where the scripted contour follower succeeds, bad input.

The checkers, the fuzz test, determinism and vector == single run over every registered id in
tests/test_envs.py; ``test_the_parametrised_env_tests_cover_the_id`` checks that they include this one.
"""

from __future__ import annotations

import math
import re

import gymnasium as gym
import numpy as np
import pytest

import vf_gym  # noqa: F401
from vf_gym.agents import protocol as ev
from vf_gym.agents.baselines import ContourFollower, make_baseline
from vf_gym.envs import ENV_IDS, TASKS
from vf_gym.envs import observations as ob
from vf_gym.envs.tasks import contours as ct
from vf_gym.envs.tasks.follow_contour import MAX_EPISODE_STEPS, FollowContourEnv

ID = "vf_gym/FollowContour-v0"


def test_the_parametrised_env_tests_cover_the_id():
    import test_envs

    assert ID in test_envs.IDS and test_envs.n_act(ID) == 3
    assert gym.spec(ID).max_episode_steps == MAX_EPISODE_STEPS == 250
    assert gym.spec(ID).vector_entry_point == "vf_gym.envs.vector:VoiceVectorEnv"
    assert ENV_IDS[ID] == {"tension": True}


def test_the_contour_reaches_the_env_step_by_step():
    """Target k of the episode (k = 0: the pre-roll and the reset observation) is value k of the contour
    that contours.draw makes from the episode's seed, and the observation shows it with its slope."""
    env = gym.make(ID)
    cfg = env.unwrapped.cfg
    names = env.unwrapped.feature_names
    i_t, i_s = names.index("target"), names.index("target_slope")
    for seed in (0, 1, 2):
        _, f0 = ct.draw(
            np.random.default_rng(seed),
            MAX_EPISODE_STEPS + 2,
            cfg.control_dt,
            ct.contour_band(100.0, (0.8, 2.4)),
        )
        obs, info = env.reset(seed=seed)
        got = [info["target_hz"]]
        for k in range(1, 40):
            assert obs[i_t] == np.float32(math.log2(got[-1] / 100.0))
            assert obs[i_s] == pytest.approx(math.log2(f0[k] / f0[k - 1]) / cfg.control_dt, abs=1e-4)
            obs, _, term, _, info = env.step(np.zeros(3, dtype=np.float32))
            assert not term
            got.append(info["target_hz"])
        assert np.array_equal(np.array(got), f0[:40])


def test_the_target_moves_and_stays_in_the_band():
    env = gym.make(ID)
    lo, hi = ct.contour_band(100.0, (0.8, 2.4))
    moved = 0
    for seed in range(6):
        env.reset(seed=seed)
        targets = []
        for _ in range(MAX_EPISODE_STEPS):
            *_, trunc, info = env.step(np.zeros(3, dtype=np.float32))
            targets.append(info["target_hz"])
        assert trunc
        assert lo * (1 - 1e-12) <= min(targets) and max(targets) <= hi * (1 + 1e-12)
        moved += max(targets) / min(targets) > 2 ** (20 / 1200)
    assert moved == 6


def test_observation_table_quotes_the_bounds():
    doc = FollowContourEnv.__doc__.split("## Observation Space")[1].split("##")[0]
    rows = re.findall(r"^\s*\| (\d+) \|.*\| (\S+) \| (\S+) \|\s*$", doc, flags=re.M)
    names = TASKS["follow_contour"].features(tension=True)
    assert names[-2:] == ("target_slope", "tension")
    low, high = (list(b) for b in ob.bounds(names, 0))
    assert [int(r[0]) for r in rows] == list(range(len(low)))
    assert [float(r[1]) for r in rows] == low
    assert [float(r[2]) for r in rows] == high
    space = gym.make(ID).observation_space
    np.testing.assert_array_equal(space.low, np.float32(low))
    np.testing.assert_array_equal(space.high, np.float32(high))


def test_constant_action_fails_and_the_contour_follower_succeeds():
    """The controller check on 4 episodes of the fair protocol (studies/controller_check.py runs more)."""
    env = gym.make(ID)
    scripted = make_baseline("scripted", env)
    assert isinstance(scripted, ContourFollower)
    out = {}
    for name, policy in (("constant", make_baseline("constant", env)), ("scripted", scripted)):
        logs = []
        for j in range(4):
            seed, opts, _ = ev.feasible_episode(env, j)
            assert "target" not in opts  # the env draws the contour
            logs.append(ev.run_episode(env, policy, seed, opts))
        out[name] = ev.step_metrics(logs) | ev.moving_target_metrics(logs)
    assert out["constant"]["median_abs_cents"] > 100.0
    assert out["scripted"]["median_abs_cents"] < 15.0 and out["scripted"]["frac_nonregular"] <= 0.01
    assert out["scripted"]["rms_abs_cents"] < out["constant"]["rms_abs_cents"] / 10


def test_bad_input():
    with pytest.raises(ValueError, match="target_schedule_every"):
        gym.make(ID, target_schedule_every=10)
    env = gym.make(ID, target_range=(100.0, 150.0))  # less than an octave: no glide fits
    with pytest.raises(ValueError, match="band"):
        env.reset(seed=0)
    env = gym.make(ID)
    cfg = env.unwrapped.cfg
    with pytest.raises(ValueError, match="edge"):
        ev.episode_options(cfg, 0, targets="edge")
    with pytest.raises(ValueError, match="legacy"):
        ev.episode_options(cfg, 0, protocol="legacy")
    with pytest.raises(ValueError, match="constants"):
        make_baseline("scripted", env, constants={"k_i": 0.1})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2, dtype=np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0.0, np.nan, 0.0], dtype=np.float32))


def test_a_target_option_replaces_the_contour():
    env = gym.make(ID)
    env.reset(seed=0, options={"target": 150.0})
    for _ in range(5):
        *_, info = env.step(np.zeros(3, dtype=np.float32))
        assert info["target_hz"] == 150.0
