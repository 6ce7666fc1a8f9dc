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
