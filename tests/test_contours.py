"""The pitch contours of FollowContour-v0 (vf_gym/envs/tasks/contours.py): inside the band, within their
slope limits, of the documented sizes, deterministic given the seed, every family drawn."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vf_gym.envs.tasks import contours as ct

N, DT = 250, 0.02
BAND = ct.contour_band(100.0, (0.8, 2.4))
SEEDS = range(200)
#: samples strictly before LEAD_IN (a sample at exactly LEAD_IN may already have moved)
N_LEAD = int(math.ceil(ct.LEAD_IN / DT - 1e-9))


def octaves(f):
    return np.log2(f)


def test_band_is_the_documented_one():
    assert BAND == pytest.approx((85.0, 240.0), rel=1e-12)


@pytest.mark.parametrize("family", list(ct.FAMILIES))
@pytest.mark.parametrize("band", [BAND, (100.0, 200.0)])
def test_inside_the_band_with_a_lead_in(family, band):
    fn = ct.FAMILIES[family]
    for seed in SEEDS:
        f = fn(np.random.default_rng(seed), N, DT, band)
        assert f.shape == (N,) and np.isfinite(f).all()
        assert f.min() >= band[0] * (1 - 1e-12) and f.max() <= band[1] * (1 + 1e-12), (family, seed)
        assert np.all(f[:N_LEAD] == f[0]), (family, seed)


@pytest.mark.parametrize("family", ["glide", "intonation"])
def test_slope_limit(family):
    fn = ct.FAMILIES[family]
    worst = 0.0
    for seed in SEEDS:
        f = fn(np.random.default_rng(seed), N, DT, BAND)
        worst = max(worst, float(np.abs(np.diff(octaves(f))).max()))
    assert worst <= ct.MAX_RATE * DT * (1 + 1e-9)
    assert worst > 0.5 * ct.MAX_RATE * DT  # the limit is approached, not an empty test


def test_glide_size_and_shape():
    sizes = []
    for seed in SEEDS:
        x = octaves(ct.glide(np.random.default_rng(seed), N, DT, BAND))
        d = np.diff(x)
        # monotonic: one direction only
        assert (d >= -1e-15).all() or (d <= 1e-15).all()
        sizes.append(abs(x[-1] - x[0]))
    sizes = np.array(sizes)
    assert sizes.max() <= ct.GLIDE_OCTAVES[1] + 1e-12
    assert sizes.min() >= 0.5 * ct.GLIDE_OCTAVES[0]  # a long glide may be cut by the episode's end
    assert sizes.max() > 0.9  # up to an octave


def test_vibrato_rate_and_extent():
    for seed in SEEDS:
        x = octaves(ct.vibrato(np.random.default_rng(seed), N, DT, BAND))
        cents = 1200.0 * (x - x[0])  # the held note is the centre
        assert np.abs(cents).max() <= ct.VIBRATO_EXTENT[1] + 1e-9
        # past the onset and the fade, find the oscillation and count its crossings of the centre
        moving = np.flatnonzero(np.abs(cents) > 1e-9)
        tail = cents[moving[0] + int(ct.VIBRATO_FADE / DT) + 1 :]
        assert np.abs(tail).max() >= ct.VIBRATO_EXTENT[0] * math.cos(math.pi * ct.VIBRATO_RATE[1] * DT)
        crossings = np.flatnonzero(np.sign(tail[1:]) != np.sign(tail[:-1]))
        rate = 0.5 * (len(crossings) - 1) / ((crossings[-1] - crossings[0]) * DT)
        assert ct.VIBRATO_RATE[0] * 0.9 <= rate <= ct.VIBRATO_RATE[1] * 1.1, (seed, rate)
        # slope bound: 2 pi rate extent (+ the fade)
        bound = (2 * math.pi * ct.VIBRATO_RATE[1] + 1 / ct.VIBRATO_FADE) * ct.VIBRATO_EXTENT[1] * DT
        assert np.abs(np.diff(cents)).max() <= bound


def test_intonation_segments():
    counts = set()
    for seed in SEEDS:
        x = octaves(ct.intonation(np.random.default_rng(seed), N, DT, BAND))
        # piecewise linear: a kink between two samples shows in at most two second differences
        kinks = int((np.abs(np.diff(x, 2)) > 1e-9).sum())
        assert kinks <= 2 * ct.SEGMENTS[1]
        counts.add(kinks)
    assert len(counts) > 3


def test_deterministic_given_the_seed():
    for family, fn in ct.FAMILIES.items():
        a = fn(np.random.default_rng(7), N, DT, BAND)
        b = fn(np.random.default_rng(7), N, DT, BAND)
        c = fn(np.random.default_rng(8), N, DT, BAND)
        assert np.array_equal(a, b), family
        assert not np.array_equal(a, c), family
    n1, f1 = ct.draw(np.random.default_rng(3), N, DT, BAND)
    n2, f2 = ct.draw(np.random.default_rng(3), N, DT, BAND)
    assert n1 == n2 and np.array_equal(f1, f2)


def test_every_family_drawn():
    names = [ct.draw(np.random.default_rng(s), N, DT, BAND)[0] for s in range(60)]
    assert set(names) == set(ct.FAMILIES)
    for name in ct.FAMILIES:  # roughly uniform
        assert 8 <= names.count(name) <= 35


@pytest.mark.parametrize(
    "kw, word",
    [
        ({"n": 0}, "n = 0"),
        ({"n": 2.5}, "n = 2.5"),
        ({"dt": -0.02}, "dt = -0.02"),
        ({"dt": float("nan")}, "dt = nan"),
        ({"band": (100.0, 150.0)}, "band"),
        ({"band": (float("nan"), 200.0)}, "band"),
        ({"band": (-1.0, 200.0)}, "band"),
    ],
)
def test_bad_input(kw, word):
    args = {"n": N, "dt": DT, "band": BAND} | kw
    for fn in ct.FAMILIES.values():
        with pytest.raises(ValueError, match=word.replace("(", r"\(")):
            fn(np.random.default_rng(0), args["n"], args["dt"], args["band"])
