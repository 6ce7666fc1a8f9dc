"""The measured region of vf_gym/HoldPitchRandomized-v0 (vf_gym/envs/tasks/data/randomized_region.json):
consistent with itself, and reproduced by studies/measure_randomized_region.py on some of its tunings."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "studies"))
import measure_randomized_region as mrr  # noqa: E402

from vf_gym.envs.layout import CONTROL as C  # noqa: E402

DATA = Path(__file__).resolve().parents[1] / "vf_gym" / "envs" / "tasks" / "data" / "randomized_region.json"


@pytest.fixture(scope="module")
def region() -> dict:
    return json.loads(DATA.read_text())


def test_grid_covers_the_issue_ranges(region):
    # issue 11: "at least f1 in [85, 200] Hz and f2/f1 in [1.02, 1.35]"
    assert region["f1_hz"][0] <= 85.0 and region["f1_hz"][-1] >= 200.0
    assert region["ratio"][0] <= 1.02 and region["ratio"][-1] >= 1.35
    assert len(region["tunings"]) == len(region["f1_hz"]) * len(region["ratio"])
    assert min(region["p_lungs_pa"]) > 0.0 and max(region["p_lungs_pa"]) <= 2500.0
    assert min(region["gap_m"]) >= 0.18e-3 and max(region["gap_m"]) <= 0.6e-3


def test_summary_agrees_with_the_points(region):
    cls = np.array(region["point_class"])
    f0 = np.array(region["point_f0_hz"], dtype=float)
    n_r = len(region["ratio"])
    for k, t in enumerate(region["tunings"]):
        i, j = divmod(k, n_r)
        assert (t["f1_hz"], t["ratio"]) == (region["f1_hz"][i], region["ratio"][j])
        c, f = cls[i, j], f0[i, j]
        assert t["counts"]["regular"] == int((c == 0).sum())
        assert np.isfinite(f).sum() == t["counts"]["regular"]  # F0 exactly at the regular points
        assert t["phonates_regularly"] == (t["counts"]["regular"] >= region["method"]["min_points"])
        if t["phonates_regularly"]:
            lo, hi = t["band_hz"]
            inside = f[(f >= lo - 0.01) & (f <= hi + 0.01)]
            assert len(inside) == t["band_points"] >= region["method"]["min_points"]
            assert lo < hi and t["band_rel_f1"][0] == pytest.approx(lo / t["f1_hz"], abs=1e-5)


def test_branches_split_at_the_relative_gap():
    br = mrr.branches(np.array([100.0, 101.0, np.nan, 102.5, 110.0, 250.0, 251.0]), 0.03)
    assert br == [(100.0, 102.5, 3), (110.0, 110.0, 1), (250.0, 251.0, 2)]
    assert mrr.branches(np.array([np.nan]), 0.03) == []


def test_the_study_reproduces_stored_tunings(region):
    # rerun two corner tunings of the grid with the stored method: same classes, same F0 (stored to 0.01 Hz)
    m = region["method"]
    args = SimpleNamespace(rows=40, steps=m["steps"], window=m["window"])
    ps, gs = np.array(region["p_lungs_pa"]), np.array(region["gap_m"])
    n_r = len(region["ratio"])
    for i, j in ((0, 0), (len(region["f1_hz"]) - 1, n_r - 1)):
        f1, r = region["f1_hz"][i], region["ratio"][j]
        P, G = np.meshgrid(ps, gs, indexing="ij")
        jobs = np.stack([np.full(P.size, f1), np.full(P.size, f1 * r), P.ravel(), G.ravel()], axis=1)
        codes, f0 = mrr.simulate(jobs, args, SimpleNamespace(update=lambda n: None))
        assert codes.tolist() == np.ravel(region["point_class"][i][j]).tolist()
        stored = np.array(region["point_f0_hz"][i][j], dtype=float).ravel()
        np.testing.assert_allclose(f0, stored, atol=0.006, equal_nan=True)


# ---------------------------------------------------------------- vf_gym/HoldPitchRandomized-v0
RAND = "vf_gym/HoldPitchRandomized-v0"


def test_every_grid_tuning_phonates_regularly(region):
    # the env draws over the whole rectangle: that rests on this measurement
    assert all(t["phonates_regularly"] for t in region["tunings"])


def test_band_is_inside_every_corner_band_of_its_cell(region):
    from vf_gym.envs.tasks import hold_pitch_randomized as hr

    rng = np.random.default_rng(0)
    m = 2.0 ** (hr.BAND_MARGIN_CENTS / 1200.0)
    f1s, ratios = np.array(region["f1_hz"]), np.array(region["ratio"])
    n_r = len(ratios)
    for _ in range(200):
        f1, r = rng.uniform(*hr.F1_RANGE), rng.uniform(*hr.RATIO_RANGE)
        lo, hi = hr.band(None, f1, f1 * r)
        assert lo < hi
        i = int(np.searchsorted(f1s, f1)) - 1
        j = int(np.searchsorted(ratios, r)) - 1
        for a in (i, i + 1):
            for b in (j, j + 1):
                t = region["tunings"][a * n_r + b]
                assert lo >= t["band_rel_f1"][0] * f1 * m * (1 - 1e-12)
                assert hi <= t["band_rel_f1"][1] * f1 / m * (1 + 1e-12)


def test_randomized_draws_stay_inside_the_region_and_ranges():
    import gymnasium as gym

    from vf_gym.envs.tasks import hold_pitch_randomized as hr

    venv = gym.make_vec(RAND, num_envs=64)
    _, info = venv.reset(seed=5)
    cfg, b = venv.unwrapped.cfg, venv.unwrapped._b
    f1, f2, tg = info["f1_hz"], info["f2_hz"], info["target_hz"]
    assert np.all((f1 >= 85.0) & (f1 <= 200.0)) and np.ptp(f1) > 80.0
    assert np.all((f2 / f1 >= 1.02) & (f2 / f1 <= 1.35)) and np.ptp(f2 / f1) > 0.2
    for a, c, t in zip(f1, f2, tg):
        lo, hi = hr.band(cfg, a, c)
        assert lo <= t <= hi and cfg.target_band(a, c) == (lo, hi)
    assert np.all((b.obs_noise >= 0.0) & (b.obs_noise <= 0.03))
    assert set(b.action_delay.tolist()) == {0, 1, 2}
    assert np.all((b.pressure_drift >= 0.0) & (b.pressure_drift <= 200.0))
    # the drawn initial operating point (the pre-roll ran at it: the smoothed commands sit on it)
    p, g = b.a["CTRL"][:, C.pressure_cmd], b.a["CTRL"][:, C.gap_cmd]
    assert np.all((p >= 300.0) & (p <= 1500.0)) and np.ptp(p) > 600.0
    assert np.all((g >= 0.2e-3) & (g <= 0.5e-3)) and np.ptp(g) > 0.15e-3
    venv.close()


def test_randomized_spaces_are_holdpitch_and_a_fixed_loop_is_holdpitch_with_a_wide_fold():
    import gymnasium as gym

    env, hold = gym.make(RAND), gym.make("vf_gym/HoldPitch-v0")
    assert env.observation_space == hold.observation_space and env.action_space == hold.action_space
    assert env.unwrapped.feature_names == hold.unwrapped.feature_names
    # with every range fixed and the tuning and operating point given, the episode is HoldPitch-v0's
    fixed = dict(
        obs_noise_range=None,
        action_delay_range=None,
        pressure_drift_range=None,
        init_p_lungs_range=None,
        init_gap_range=None,
        randomize_tuning=False,
    )
    a = gym.make(RAND, **fixed)
    opts = {"target": 101.0}
    o1, _ = a.reset(seed=3, options=opts)
    o2, _ = hold.reset(seed=3, options=opts)
    np.testing.assert_array_equal(o1, o2)
    for u in np.random.default_rng(1).uniform(-0.5, 0.3, (5, 2)).astype(np.float32):
        s1, s2 = a.step(u), hold.step(u)
        np.testing.assert_array_equal(s1[0], s2[0])
        assert s1[1] == s2[1]
