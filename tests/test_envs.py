"""Tests of the HoldPitch environments (checkers, vector == single, fuzz, determinism, pickling, bad
input)."""

from __future__ import annotations

import os
import pickle
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from numba.core.errors import NumbaPerformanceWarning

import vf_gym  # noqa: F401
from vf_gym.envs import ENV_IDS, MAX_EPISODE_STEPS, TASKS, HoldPitchVectorEnv
from vf_gym.envs.batch import TERMINATION_REASONS
from vf_gym.envs.layout import RECORD

IDS = list(ENV_IDS)
REASONS = set(TERMINATION_REASONS.values())


def n_act(env_id: str) -> int:
    from vf_gym.envs.config import Config

    return Config.of(**gym.spec(env_id).kwargs).n_act


def rollout(env, actions, seed):
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, False, False, info["f0_hz"])]
    for a in actions:
        obs, r, te, tr, info = env.step(a)
        out.append((obs, r, te, tr, info["f0_hz"]))
        if te or tr:
            break
    return out


# ------------------------------------------------------------------ checkers
class _every_warning_an_error(warnings.catch_warnings):
    """Every warning raises, except the one notice vf_gym.core.kernel filters on import:
    numba's "parallel=True but no transformation" for kernel.advance, which a
    cold numba cache emits while compiling during the first step."""

    def __enter__(self):
        super().__enter__()
        warnings.simplefilter("error")
        warnings.filterwarnings(
            "ignore",
            message=r"\s*The keyword argument 'parallel=True' was specified "
            r"but no transformation",
            category=NumbaPerformanceWarning,
        )


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_gymnasium_check_env(env_id, render_mode):
    env = gym.make(env_id, render_mode=render_mode)
    with _every_warning_an_error():
        gym_check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env

    with _every_warning_an_error():
        check_env(gym.make(env_id), warn=True)


def test_registration():
    for env_id in IDS:
        spec = gym.spec(env_id)
        task = TASKS[spec.kwargs["task"]]
        assert env_id in task.ids and spec.max_episode_steps == task.max_episode_steps
        assert spec.vector_entry_point == "vf_gym.envs.vector:VoiceVectorEnv"
        assert spec.entry_point == task.entry_point
    assert gym.spec("vf_gym/HoldPitch-v0").max_episode_steps == MAX_EPISODE_STEPS
    env = gym.make("vf_gym/HoldPitch-v0")
    assert env.metadata["render_fps"] == pytest.approx(50.0)
    assert gym.make("vf_gym/HoldPitch-v0", control_dt=0.01).metadata["render_fps"] == pytest.approx(100.0)


# ------------------------------------------------------------------ vector env
def test_make_vec_is_native():
    venv = gym.make_vec("vf_gym/HoldPitch-v0", num_envs=8)
    assert isinstance(venv.unwrapped, HoldPitchVectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert venv.observation_space.shape == (8, 12)
    venv.close()


@pytest.mark.parametrize("env_id", IDS)
def test_vector_equals_single(env_id):
    """make_vec's native env = n single envs, bit for bit.  n = 11 gives three
    lockstep blocks of the lane kernel (vf_gym.core.lanes.W = 4), the last
    part-filled, and autoreset rows leave lanes idle."""
    n, steps, horizon = 11, 16, 6
    rng = np.random.default_rng(3)
    acts = rng.uniform(-1, 1, (steps, n, n_act(env_id))).astype(np.float32)
    acts[:, 0, :] = 1.0  # one row at the extreme: terminations and autoreset
    venv = gym.make_vec(env_id, num_envs=n, max_episode_steps=horizon)
    obs, info = venv.reset(seed=11)
    V = [(obs, np.zeros(n), np.zeros(n, bool), np.zeros(n, bool), info["f0_hz"])]
    for a in acts:
        obs, r, te, tr, info = venv.step(a)
        V.append((obs, r, te, tr, info["f0_hz"]))
    for i in range(n):
        env = gym.make(env_id, max_episode_steps=horizon)
        obs, info = env.reset(seed=11 + i)
        rows = [(obs, 0.0, False, False, info["f0_hz"])]
        done = False
        for a in acts[:, i]:
            if done:  # NEXT_STEP autoreset: this step resets
                obs, info = env.reset()
                rows.append((obs, 0.0, False, False, info["f0_hz"]))
                done = False
                continue
            obs, r, te, tr, info = env.step(a)
            rows.append((obs, r, te, tr, info["f0_hz"]))
            done = te or tr
        for k, (o, r, te, tr, f0) in enumerate(rows):
            vo, vr, vte, vtr, vf0 = V[k]
            assert np.array_equal(vo[i], o)  # the acceptance asks for 1e-12; they are equal
            assert vr[i] == r and vte[i] == te and vtr[i] == tr
            assert vf0[i] == f0


def test_vector_reset_options_and_bad_input():
    venv = HoldPitchVectorEnv(num_envs=2)
    obs, info = venv.reset(seed=0, options={"target": 101.0})
    assert np.all(info["target_hz"] == 101.0)
    with pytest.raises(ValueError):
        venv.step(np.full((2, 2), np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="num_envs"):
        HoldPitchVectorEnv(num_envs=0)


# ------------------------------------------------------------------ fuzz
def _fuzz_actions(kind: int, rng, steps: int, k: int) -> np.ndarray:
    if kind == 0:
        return rng.uniform(-1, 1, (steps, k))
    if kind == 1:
        return np.ones((steps, k))
    if kind == 2:
        return -np.ones((steps, k))
    if kind == 3:
        return np.where(np.arange(steps)[:, None] % 2 == 0, 1.0, -1.0) * np.ones((steps, k))
    return rng.choice([-1.0, 1.0], (steps, k))  # random corners


@pytest.mark.parametrize("env_id", IDS)
def test_fuzz(env_id):
    """200 short episodes of random and extreme actions: finite, in-space, reasoned ends."""
    env = gym.make(env_id, max_episode_steps=6, preroll=0.04)
    rng = np.random.default_rng(0)
    k = n_act(env_id)
    ended = 0
    for ep in range(200):
        obs, info = env.reset(seed=ep)
        assert env.observation_space.contains(obs)
        for a in _fuzz_actions(ep % 5, rng, 6, k).astype(np.float32):
            obs, r, te, tr, info = env.step(a)
            assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
            assert np.isfinite(r)
            if te:
                assert info["termination_reason"] in REASONS
                ended += 1
            else:
                assert info["termination_reason"] == "none"
            if te or tr:
                break
    # wild actions do leave the model's validity sometimes; each time with a reason
    assert ended > 0


# ------------------------------------------------------------------ determinism, pickling
@pytest.mark.parametrize("env_id", IDS)
def test_determinism(env_id):
    acts = np.random.default_rng(1).uniform(-1, 1, (10, n_act(env_id))).astype(np.float32)
    a = rollout(gym.make(env_id), acts, seed=7)
    b = rollout(gym.make(env_id), acts, seed=7)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert np.array_equal(x[0], y[0]) and x[1:] == y[1:]
    c = rollout(gym.make(env_id), acts, seed=8)
    assert not np.array_equal(a[0][0], c[0][0])  # another target


def test_realism_options_deterministic():
    kw = dict(
        obs_noise=0.01, action_delay=2, pressure_drift=50.0, target_schedule_every=3, obs_mode="waveform"
    )
    acts = np.random.default_rng(2).uniform(-0.5, 0.2, (10, 2)).astype(np.float32)
    a = rollout(gym.make("vf_gym/HoldPitch-v0", **kw), acts, seed=3)
    b = rollout(gym.make("vf_gym/HoldPitch-v0", **kw), acts, seed=3)
    for x, y in zip(a, b):
        assert np.array_equal(x[0], y[0]) and x[1:] == y[1:]
    assert a[0][0].shape == (12 + 64,)


def test_pickle_continues_identically():
    env = gym.make("vf_gym/HoldPitchRandomFold-v0")
    env.reset(seed=4)
    acts = np.random.default_rng(5).uniform(-0.5, 0.3, (6, 2)).astype(np.float32)
    for a in acts[:3]:
        env.step(a)
    clone = pickle.loads(pickle.dumps(env))
    for a in acts[3:]:
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        assert np.array_equal(o1, o2) and r1 == r2
    pickle.loads(pickle.dumps(gym.make_vec("vf_gym/HoldPitch-v0", num_envs=2)))


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nonfinite_action_raises(bad):
    env = gym.make("vf_gym/HoldPitch-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.array([0.0, bad], dtype=np.float32))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"control_dt": -1.0}, "control_dt"),
        ({"control_dt": 0.02001}, "control_dt"),
        ({"p_range": (2000.0, 100.0)}, "p_range"),
        ({"gap_range": (0.0, 1e-3)}, "gap_range"),
        ({"smoothing": "cubic"}, "smoothing"),
        ({"f2": 90.0}, "f2"),
        ({"obs_mode": "pixels"}, "obs_mode"),
        ({"action_delay": -1}, "action_delay"),
        ({"init_p_lungs": 1e5}, "init_p_lungs"),
        ({"v1_max": 3.0}, "v1_max"),
        ({"w_air": float("nan")}, "w_air"),
        ({"no_such_argument": 1}, "no_such_argument"),
    ],
)
def test_bad_constructor_args(kwargs, name):
    with pytest.raises(ValueError, match=name):
        gym.make("vf_gym/HoldPitch-v0", **kwargs)


def test_bad_render_mode():
    from vf_gym.envs import HoldPitchEnv

    with pytest.raises(ValueError, match="render_mode"):
        HoldPitchEnv(render_mode="ascii")


def test_bad_reset_options():
    env = gym.make("vf_gym/HoldPitch-v0")
    with pytest.raises(ValueError, match="gap"):
        env.reset(options={"gap": 1.0})
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"pitch": 100.0})
    obs, info = env.reset(options={"target": 102.0, "f1": 110.0, "p_lungs": 700.0, "gap": 0.25e-3})
    assert info["target_hz"] == 102.0 and info["p_lungs_pa"] == 700.0


# ------------------------------------------------------------------ physics sanity and render
def test_phonates_after_reset_and_info():
    env = gym.make("vf_gym/HoldPitch-v0")
    obs, info = env.reset(seed=0)
    assert info["phonating"] and info["regime"] == "regular"
    assert 90.0 < info["f0_hz"] < 110.0
    for key in (
        "oq",
        "p_lungs_pa",
        "gap_mm",
        "q_lps",
        "sigma_max_pa",
        "contact_fraction",
        "reward_pitch",
        "reward_irregular",
        "reward_rest",
        "reward_action",
        "reward_air",
        "termination_reason",
    ):
        assert key in info
    obs, r, *_, info = env.step(np.zeros(2, dtype=np.float32))
    terms = sum(info[k] for k in info if k.startswith("reward_"))
    assert r == pytest.approx(terms)


def test_info_impact_stress_is_eq34_of_the_contact_force():
    """info["sigma_max_pa"] = contact.impact_stress (Eq. 34) of the recent cycles' largest
    Hertz force, for every variant (the mid action closes the glottis: impacts)."""
    from vf_gym.model.contact import impact_stress

    for env_id in IDS:
        env = gym.make(env_id)
        env.reset(seed=1)
        for _ in range(5):
            *_, info = env.step(np.zeros(n_act(env_id), dtype=np.float32))
        b = env.unwrapped._b
        assert info["contact_fraction"] > 0.0
        expected = impact_stress(b.folds[0], float(b.a["REC"][0, RECORD.fh_max]))
        assert expected > 100.0
        assert info["sigma_max_pa"] == pytest.approx(expected, rel=1e-12)


def test_extreme_action_terminates_with_reason():
    env = gym.make("vf_gym/HoldPitch-v0")
    env.reset(seed=0)
    for _ in range(50):
        obs, r, te, tr, info = env.step(np.ones(2, dtype=np.float32))
        assert np.all(np.isfinite(obs))
        if te:
            break
    assert te and info["termination_reason"] in REASONS


def test_render_rgb_array():
    env = gym.make("vf_gym/HoldPitch-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros(2, dtype=np.float32))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3


def test_controller_check():
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "studies"))
    from controller_check import check

    for env_id in ("vf_gym/HoldPitch-v0", "vf_gym/HoldPitchTension-v0"):
        res = check(env_id, episodes=6, n_steps=60)
        assert res["constant"]["hit_fraction"] <= 0.34
        assert res["feedback"]["hit_fraction"] >= 0.66


# ------------------------------------------------------------------ SB3 adapter
def test_sb3_adapter_same_step_reset():
    from stable_baselines3.common.vec_env import VecEnv

    from vf_gym.envs.sb3 import HoldPitchSB3VecEnv

    venv = HoldPitchSB3VecEnv("vf_gym/HoldPitch-v0", num_envs=3, max_episode_steps=4)
    assert isinstance(venv, VecEnv)
    venv.seed(21)
    obs = venv.reset()
    acts = np.random.default_rng(0).uniform(-0.5, 0.3, (5, 3, 2)).astype(np.float32)
    rows = []
    for a in acts:
        o, r, d, infos = venv.step(a)
        rows.append((o, r, d, infos))
    assert rows[3][2].all() and not rows[2][2].any()
    for info in rows[3][3]:
        assert "terminal_observation" in info and info["TimeLimit.truncated"]
    # row 1 equals a single env seeded 22 (same-step reset)
    env = gym.make("vf_gym/HoldPitch-v0", max_episode_steps=4)
    o0, _ = env.reset(seed=22)
    np.testing.assert_array_equal(obs[1], o0)
    for k, a in enumerate(acts[:, 1]):
        o, r, te, tr, _ = env.step(a)
        if te or tr:
            np.testing.assert_array_equal(rows[k][3][1]["terminal_observation"], o)
            o, _ = env.reset()
        np.testing.assert_array_equal(rows[k][0][1], o)
        assert rows[k][1][1] == np.float32(r)


def test_sb3_ppo_smoke():
    from stable_baselines3 import PPO

    from vf_gym.envs.sb3 import HoldPitchSB3VecEnv

    venv = HoldPitchSB3VecEnv("vf_gym/HoldPitch-v0", num_envs=2)
    PPO("MlpPolicy", venv, n_steps=16, batch_size=16, n_epochs=1, device="cpu").learn(32)


def test_vector_equals_single_with_realism_options():
    kw = dict(
        obs_noise=0.02,
        action_delay=1,
        pressure_drift=80.0,
        target_schedule_every=2,
        randomize_tuning=True,
        loudness_target=15e-6,
    )
    n, steps = 3, 6
    acts = np.random.default_rng(9).uniform(-0.7, 0.3, (steps, n, 2)).astype(np.float32)
    venv = HoldPitchVectorEnv(num_envs=n, **kw)
    obs, _ = venv.reset(seed=100)
    V = [obs]
    for a in acts:
        V.append(venv.step(a)[0])
    for i in range(n):
        env = gym.make("vf_gym/HoldPitch-v0", **kw)
        rows = [env.reset(seed=100 + i)[0]]
        targets = set()
        for a in acts[:, i]:
            o, r, te, tr, info = env.step(a)
            rows.append(o)
            targets.add(info["target_hz"])
            assert info["reward_loudness"] < 0.0
        assert len(targets) > 1  # the schedule moved the target
        for k, o in enumerate(rows):
            np.testing.assert_array_equal(V[k][i], o)


def test_failed_preroll_ends_first_step():
    env = gym.make("vf_gym/HoldPitch-v0", preroll=0.3)
    obs, info = env.reset(seed=0, options={"p_lungs": 2500.0, "gap": 0.6e-3})
    assert np.all(np.isfinite(obs)) and info["termination_reason"] == "v1_bound"
    obs, r, te, tr, info = env.step(np.zeros(2, dtype=np.float32))
    assert te and info["termination_reason"] == "v1_bound" and np.isfinite(r)


def test_async_vector_env_in_subprocesses():
    """The env runs in worker processes ("module:id" imports vf_gym there) with the same numbers."""
    env_id = "vf_gym:vf_gym/HoldPitch-v0"
    # forkserver: a fork of a process whose numba already runs GNU OpenMP threads aborts
    venv = gym.vector.AsyncVectorEnv([lambda: gym.make(env_id)] * 2, context="forkserver")
    try:
        obs, _ = venv.reset(seed=5)
        a = np.array([[-0.5, 0.0], [-0.2, -0.5]], dtype=np.float32)
        obs, r, *_ = venv.step(a)
    finally:
        venv.close()
    for i in range(2):
        env = gym.make("vf_gym/HoldPitch-v0")
        env.reset(seed=5 + i)
        o, ri, *_ = env.step(a[i])
        np.testing.assert_array_equal(obs[i], o)
        assert r[i] == ri


def test_vector_num_threads_same_numbers():
    acts = np.random.default_rng(4).uniform(-0.6, 0.3, (12, 4, 2)).astype(np.float32)
    out = []
    for threads in ("auto", None, 1):
        venv = HoldPitchVectorEnv(num_envs=4, num_threads=threads)
        obs = [venv.reset(seed=1)[0]] + [venv.step(a)[0] for a in acts]
        out.append(np.array(obs))
    np.testing.assert_array_equal(out[0], out[1])
    np.testing.assert_array_equal(out[0], out[2])
    with pytest.raises(ValueError, match="num_threads"):
        HoldPitchVectorEnv(num_envs=2, num_threads=0)


def test_vector_infos_equal_single_infos():
    n = 3
    acts = np.random.default_rng(6).uniform(-0.7, 0.2, (3, n, 2)).astype(np.float32)
    venv = HoldPitchVectorEnv(num_envs=n)
    venv.reset(seed=30)
    vinfos = [venv.step(a)[4] for a in acts]
    for i in range(n):
        env = gym.make("vf_gym/HoldPitch-v0")
        env.reset(seed=30 + i)
        for k, a in enumerate(acts[:, i]):
            info = env.step(a)[4]
            for key, val in info.items():
                assert vinfos[k][key][i] == val, key


def test_last_area_trace_and_tuning_in_info():
    env = gym.make("vf_gym/HoldPitchRandomFold-v0")
    _, info = env.reset(seed=3)
    obs, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    tr = env.unwrapped.last_area_trace()
    assert tr.shape[1] == 2 and len(tr) > 10
    assert np.all(np.diff(tr[:, 0]) > 0) and np.all(tr[:, 1] >= 0)
    assert tr[-1, 0] - tr[0, 0] == pytest.approx(0.02, rel=0.05)  # one 20 ms control step
    assert 90.0 <= info["f1_hz"] <= 130.0 and 1.03 <= info["f2_hz"] / info["f1_hz"] <= 1.08
    vec = gym.make_vec("vf_gym/HoldPitchRandomFold-v0", num_envs=2)
    _, vinfo = vec.reset(seed=3)
    assert vinfo["f1_hz"].shape == (2,)


# ------------------------------------------------------------------ layout of the code
def test_observation_table_quotes_the_bounds():
    """The docstring's observation table has one row per feature of the task (in order) plus the
    tension row, and its Min and Max are the registered bounds of those features."""
    import re

    from vf_gym.envs import HoldPitchEnv
    from vf_gym.envs import observations as ob

    doc = HoldPitchEnv.__doc__.split("## Observation Space")[1].split("##")[0]
    rows = re.findall(r"^\s*\| (\d+) \|.*\| (\S+) \| (\S+) \|\s*$", doc, flags=re.M)
    names = TASKS["hold_pitch"].features(tension=True)
    assert names[-1] == "tension"
    assert tuple(float(b[0]) for b in ob.bounds(("tension",), 0)) == ob.TENSION_BOUNDS
    low, high = (list(b) for b in ob.bounds(names, 0))
    assert [int(r[0]) for r in rows] == list(range(len(low)))
    assert [float(r[1]) for r in rows] == low
    assert [float(r[2]) for r in rows] == high
    space = gym.make("vf_gym/HoldPitchTension-v0").observation_space
    np.testing.assert_array_equal(space.low, np.float32(low))
    np.testing.assert_array_equal(space.high, np.float32(high))


def test_every_reward_term_has_its_weight_and_info_key():
    """A term x of vf_gym.envs.rewards is weighted by the config field w_x and reported as
    info["reward_x"]; the reward is their sum."""
    import dataclasses

    from vf_gym.envs import rewards
    from vf_gym.envs.config import Config
    from vf_gym.envs.layout import SETTINGS_WEIGHTS

    fields = {f.name for f in dataclasses.fields(Config)}
    env = gym.make("vf_gym/HoldPitch-v0", loudness_target=2e-6, w_air=0.25)
    env.reset(seed=3)
    _, r, *_, info = env.step(np.zeros(2, dtype=np.float32))
    for k, name in enumerate(rewards.NAMES):
        assert "w_" + name in fields
        assert env.unwrapped._b.settings[SETTINGS_WEIGHTS + k] == getattr(env.unwrapped.cfg, "w_" + name)
    task = TASKS["hold_pitch"]
    assert sorted(k for k in info if k.startswith("reward_")) == sorted("reward_" + n for n in task.rewards)
    assert info["reward_loudness"] < 0.0 and info["reward_air"] == pytest.approx(-0.25 * info["q_lps"])
    # the terms HoldPitch does not name weigh 0 there, so the reward is the sum of its own
    assert all(getattr(env.unwrapped.cfg, "w_" + n) == 0.0 for n in rewards.NAMES if n not in task.rewards)
    assert r == pytest.approx(sum(info["reward_" + n] for n in task.rewards))


def test_config_is_frozen_and_derives_its_values():
    import dataclasses

    from vf_gym.envs.config import Config

    cfg = Config(control_dt=0.01, tension=True)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.tau = 1e-5
    assert (cfg.n_steps, cfg.n_act, cfg.n_pre) == (200, 3, 10)
    assert set(vars(cfg)) == {f.name for f in dataclasses.fields(Config)}  # no undeclared attributes
