"""PitchLoudness-v0 and SafePhonation-v0: the documented observation, targets from the measured voice map,
bad input, the reward terms, the map's entries against the env, the protocol's MFDR metrics and the
controller check.  The checkers, vector == single, the fuzz test and determinism run on every id of
``ENV_IDS`` in tests/test_envs.py."""

from __future__ import annotations

import os
import re
import sys

import gymnasium as gym
import numpy as np
import pytest

import vf_gym  # noqa: F401
from vf_gym.envs import ENV_IDS, TASKS
from vf_gym.envs import observations as ob
from vf_gym.envs.config import SIGMA_THRESHOLD_PA
from vf_gym.envs.layout import PARAMS
from vf_gym.envs.tasks import voice_map
from vf_gym.envs.tasks.pitch_loudness import PitchLoudnessEnv
from vf_gym.envs.tasks.safe_phonation import SafePhonationEnv

PL, SP = "vf_gym/PitchLoudness-v0", "vf_gym/SafePhonation-v0"


def test_both_ids_are_registered_and_in_env_ids():
    assert PL in ENV_IDS and SP in ENV_IDS
    assert gym.spec(PL).kwargs["task"] == "pitch_loudness" and gym.spec(SP).kwargs["task"] == "safe_phonation"


@pytest.mark.parametrize(
    "cls,task", [(PitchLoudnessEnv, "pitch_loudness"), (SafePhonationEnv, "safe_phonation")]
)
def test_observation_table_quotes_the_bounds(cls, task):
    doc = cls.__doc__.split("## Observation Space")[1].split("##")[0]
    rows = re.findall(r"^\s*\| (\d+) \|.*\| (\S+) \| (\S+) \|\s*$", doc, flags=re.M)
    names = TASKS[task].features(tension=True)
    low, high = (list(b) for b in ob.bounds(names, 0))
    assert [int(r[0]) for r in rows] == list(range(len(low)))
    assert [float(r[1]) for r in rows] == low and [float(r[2]) for r in rows] == high
    env = gym.make(PL if task == "pitch_loudness" else SP)
    np.testing.assert_array_equal(env.observation_space.low, np.float32(low))
    assert env.action_space.shape == (3,)


def _drawn(env_id, n=40, **kw):
    env = gym.make(env_id, **kw)
    par = env.unwrapped._b.a["PAR"]
    out = []
    for seed in range(n):
        env.reset(seed=seed)
        out.append((float(par[0, PARAMS.target]), float(par[0, PARAMS.mfdr_target])))  # [Hz], [m^3/s^2]
    return env.unwrapped.cfg, out


@pytest.mark.parametrize(
    "env_id,kw", [(PL, {}), (SP, {}), (SP, {"sigma_threshold": 1000.0}), (PL, {"p_range": (0.0, 1000.0)})]
)
def test_targets_are_measured_pairs_inside_the_action_box(env_id, kw):
    cfg, drawn = _drawn(env_id, **kw)
    pool = voice_map.load()
    idx = voice_map.targets_pool(cfg, 100.0, 105.0, safe=env_id == SP)
    pairs = {(float(pool.f0[k]), float(pool.mfdr[k])): k for k in idx}
    assert len(set(drawn)) > 30  # distinct draws per seed
    for pair in drawn:
        k = pairs[pair]  # a measured pair of this env's pool
        assert cfg.p_range[0] <= pool.p_lungs[k] <= cfg.p_range[1]
        assert voice_map.MFDR_RANGE[0] <= pool.mfdr[k] <= voice_map.MFDR_RANGE[1]
        if env_id == SP:
            assert pool.min_sigma[k] <= cfg.sigma_threshold
    if env_id == SP:  # a lower threshold keeps fewer targets
        assert len(idx) < len(voice_map.targets_pool(gym.make(PL).unwrapped.cfg, 100.0, 105.0, safe=False))


def test_defaults_and_the_threshold():
    pl, sp = gym.make(PL).unwrapped.cfg, gym.make(SP).unwrapped.cfg
    assert pl.tension and sp.tension and pl.w_mfdr == 1.0 and sp.w_safety == 3.0 and pl.w_safety == 0.0
    assert pl.sigma_threshold == sp.sigma_threshold == SIGMA_THRESHOLD_PA == 2000.0
    assert gym.make(SP, sigma_threshold=2500.0).unwrapped.cfg.sigma_threshold == 2500.0


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"f1": 120.0, "f2": 126.0}, "voice map was measured"),
        ({"randomize_tuning": True}, "voice map was measured"),
        ({"p_range": (0.0, 50.0), "init_p_lungs": 0.0}, "no measured"),
    ],
)
def test_bad_configurations_fail_at_reset_in_one_line(kw, match):
    env = gym.make(PL, **kw)
    with pytest.raises(ValueError, match=match) as e:
        env.reset(seed=0)
    assert "\n" not in str(e.value)


def test_bad_arguments_and_options_fail_in_one_line():
    with pytest.raises(ValueError, match="sigma_threshold"):
        gym.make(SP, sigma_threshold=0.0)
    env = gym.make(SP)
    with pytest.raises(ValueError, match="mfdr_target"):
        env.reset(seed=0, options={"mfdr_target": -1.0})
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.array([np.nan, 0.0, 0.0], dtype=np.float32))


def test_reward_is_the_sum_of_the_task_terms_and_safety_is_the_excess():
    env = gym.make(SP)
    env.reset(seed=1, options={"target": 150.0, "mfdr_target": 0.8})
    a = np.array([0.4, -0.6, -0.2], dtype=np.float32)  # loud, narrow gap: impacts above 2 kPa
    for _ in range(10):
        _, r, term, _, info = env.step(a)
    assert not term
    terms = TASKS["safe_phonation"].rewards
    assert r == pytest.approx(sum(info["reward_" + n] for n in terms))
    excess = info["sigma_max_pa"] / 2000.0
    assert excess > 1.0
    assert info["reward_safety"] == pytest.approx(-3.0 * min(excess - 1.0, 4.0))
    mfdr_err = abs(np.log2(info["mfdr_lps2"] / 800.0))
    assert info["reward_mfdr"] == pytest.approx(-min(mfdr_err, 2.0))


def test_voice_map_entries_reproduce_in_the_env():
    """Three pool entries held as the study held them (reset at the setting, its constant action for
    1 s): the median F0 and MFDR of the last half equal the stored values to their stored digits."""
    pool = voice_map.load()
    env = gym.make("vf_gym/HoldPitchTension-v0")
    cfg = env.unwrapped.cfg
    norm = env.unwrapped._b.norm
    for k in np.random.default_rng(0).choice(len(pool.f0), 3, replace=False):
        p, g, s = float(pool.p_lungs[k]), float(pool.gap[k]), float(pool.tension[k])
        env.reset(seed=0, options={"p_lungs": p, "gap": g, "tension": s})
        a = np.array([norm(p, cfg.p_range), norm(g, cfg.gap_range), norm(s, cfg.tension_range)])
        f0, mfdr = [], []
        for t in range(50):
            _, _, term, _, info = env.step(a.astype(np.float32))
            assert not term
            if t >= 25 and info["phonating"]:
                f0.append(info["f0_hz"])
                mfdr.append(info["mfdr_lps2"] * 1e-3)
        assert np.median(f0) == pytest.approx(pool.f0[k], rel=1e-4)  # stored to 5 digits
        assert np.median(mfdr) == pytest.approx(pool.mfdr[k], rel=1e-3)  # stored to 4 digits


def test_protocol_adds_the_mfdr_metrics_only_on_mfdr_tasks():
    from vf_gym.agents.protocol import JSON_KEYS, MFDR_KEYS, episode_options, evaluate

    m, logs = evaluate(SP, "constant", 2, max_episode_steps=20)
    assert set(JSON_KEYS + MFDR_KEYS) <= set(m)
    assert all(lg.mfdr_target > 0 for lg in logs)
    assert m["frac_sigma_over_threshold"] == 1.0  # the mid action presses at 2.2 kPa
    m, _ = evaluate("vf_gym/HoldPitch-v0", "constant", 1, max_episode_steps=10)
    assert not set(MFDR_KEYS) & set(m)
    cfg = gym.make(PL).unwrapped.cfg
    _, opts = episode_options(cfg, 0)
    assert opts["mfdr_target"] > 0 and "target" in opts
    with pytest.raises(ValueError, match="fair protocol"):
        episode_options(cfg, 0, protocol="legacy")


def test_controller_check_constant_fails_feedback_succeeds():
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "studies"))
    from controller_check import check

    for env_id in (PL, SP):
        res = check(env_id, episodes=4, n_steps=100)
        assert res["constant"]["hit_fraction"] == 0.0
        assert res["scripted"]["hit_fraction"] >= 0.5
    assert res["constant"]["frac_sigma_over_threshold"] > 0.5
    assert res["scripted"]["frac_sigma_over_threshold"] < 0.2
