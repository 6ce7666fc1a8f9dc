"""The envs' inputs: vector seeds and per-row options, reset_mask, the SyncVectorEnv attribute API,
and hostile actions and reset options (property-based, with hypothesis)."""

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import vf_gym  # noqa: F401

ID = "vf_gym/HoldPitch-v0"


@pytest.fixture(scope="module")
def venv4():
    v = gym.make_vec(ID, num_envs=4)
    yield v
    v.close()


def single_reset(seed, options=None, env_id=ID):
    env = gym.make(env_id)
    return env, *env.reset(seed=seed, options=options)


def test_vector_reset_with_a_list_of_seeds_equals_single_envs(venv4):
    obs, info = venv4.reset(seed=[5, 1, 9, 2])
    for i, s in enumerate([5, 1, 9, 2]):
        _, o, inf = single_reset(s)
        assert np.array_equal(obs[i], o)
        assert info["target_hz"][i] == inf["target_hz"]


def test_vector_reset_list_of_seeds_with_none_and_bad_entries(venv4):
    venv4.reset(seed=[1, None, 3, None])
    with pytest.raises(ValueError, match="num_envs"):
        venv4.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="seed entry"):
        venv4.reset(seed=[1, 2, "x", 4])


def test_vector_per_row_options(venv4):
    targets = [98.0, 100.0, 102.0, 104.0]
    obs, info = venv4.reset(seed=0, options={"target": np.array(targets), "gap": 0.3e-3})
    assert np.array_equal(info["target_hz"], targets)
    _, o2, inf2 = single_reset(2, {"target": 102.0, "gap": 0.3e-3})
    assert np.array_equal(obs[2], o2)
    obs, info = venv4.reset(seed=0, options=[{"target": 99.0}, None, {"target": 101.0}, None])
    assert info["target_hz"][0] == 99.0 and info["target_hz"][2] == 101.0
    with pytest.raises(ValueError, match="num_envs = 4"):
        venv4.reset(options={"target": [100.0, 101.0]})


def test_reset_mask_resets_only_marked_rows():
    a = gym.make_vec(ID, num_envs=4)
    b = gym.make_vec(ID, num_envs=4)
    a.reset(seed=3)
    b.reset(seed=3)
    act = np.tile(np.array([[-0.6, -0.43]], dtype=np.float32), (4, 1))
    for _ in range(3):
        a.step(act)
        ob, *_ = b.step(act)
    mask = np.array([False, True, False, False])
    obs, info = a.reset(options={"reset_mask": mask, "target": 101.0})
    assert np.array_equal(obs[0], ob[0]) and np.array_equal(obs[3], ob[3])
    assert info["target_hz"][1] == 101.0 and np.array_equal(info["_target_hz"], mask)
    oa, ra, *_ = a.step(act)
    obb, rb, *_ = b.step(act)
    assert np.array_equal(oa[[0, 2, 3]], obb[[0, 2, 3]]) and np.array_equal(ra[[0, 2, 3]], rb[[0, 2, 3]])
    with pytest.raises(ValueError, match="reset_mask"):
        a.reset(options={"reset_mask": np.zeros(4, dtype=bool)})
    with pytest.raises(ValueError, match="reset_mask"):
        a.reset(options={"reset_mask": [True, False, False, False]})
    a.close()
    b.close()


def test_get_attr_set_attr_call(venv4):
    obs, info = venv4.reset(seed=1)
    u = venv4.unwrapped
    assert u.get_attr("target_hz") == tuple(info["target_hz"].tolist())
    assert u.get_attr("tau") == (50e-6,) * 4
    u.set_attr("max_episode_steps", 7)
    assert u.max_episode_steps == 7
    with pytest.raises(ValueError, match="frozen"):
        u.set_attr("tau", 1e-5)
    with pytest.raises(ValueError, match="share"):
        u.set_attr("max_episode_steps", [1, 2, 3, 4])
    assert u.call("target_hz") == u.get_attr("target_hz")
    r = gym.make_vec(ID, num_envs=2, render_mode="rgb_array")
    r.reset(seed=0)
    frames = r.unwrapped.call("render")
    assert len(frames) == 2 and frames[0].ndim == 3
    r.close()


def test_single_env_refuses_a_batched_action():
    env, *_ = single_reset(0)
    with pytest.raises(ValueError, match=r"expected \(2,\)"):
        env.step(np.zeros((1, 2), dtype=np.float32))


def test_tension_option_on_an_env_without_tension_is_refused():
    env = gym.make(ID)
    with pytest.raises(ValueError, match="tension=True"):
        env.reset(seed=0, options={"tension": 5})


def test_gap_option_names_its_unit():
    env = gym.make(ID)
    with pytest.raises(ValueError, match=r"metres: 0.3 mm is 0.0003 m"):
        env.reset(seed=0, options={"gap": 0.3})


def test_human_render_without_a_display_fails_at_once(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    from vf_gym.envs.tasks.hold_pitch import HoldPitchEnv
    from vf_gym.envs.voice import display_available

    assert not display_available()
    with pytest.raises(ValueError, match="display"):
        HoldPitchEnv(render_mode="human")


# ------------------------------------------------------------------ property-based
NUMBERS = st.one_of(
    st.sampled_from([np.nan, np.inf, -np.inf, 0.0, -0.0, 1e300, -1e300, 1e-300]),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
)


@pytest.fixture(scope="module")
def env():
    e = gym.make(ID)
    e.reset(seed=0)
    yield e
    e.close()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(a0=NUMBERS, a1=NUMBERS)
def test_any_action_gives_a_finite_observation_or_one_clear_error(env, a0, a1):
    action = np.array([a0, a1], dtype=np.float64)
    if not np.isfinite(action).all():
        with pytest.raises(ValueError, match="not finite"):
            env.step(action)
        return
    obs, r, te, tr, info = env.step(action)
    assert np.isfinite(obs).all() and np.isfinite(r)
    assert env.observation_space.contains(obs)
    if te:
        assert info["termination_reason"] in ("nonfinite", "v1_bound", "sliding_contact")
        env.reset(seed=0)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(["target", "f1", "f2", "p_lungs", "gap", "tension"]), value=NUMBERS)
def test_any_reset_option_gives_a_finite_observation_or_one_clear_error(env, key, value):
    try:
        obs, info = env.reset(seed=0, options={key: value})
    except ValueError as e:
        msg = str(e)
        assert "\n" not in msg and key in msg
        return
    assert np.isfinite(obs).all() and env.observation_space.contains(obs)
