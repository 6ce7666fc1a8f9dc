"""The observation: one function per feature of the step record, with its bounds.

Each feature is an ``@njit(inline="always")`` function ``(rec, st) -> value``
of the step record ``rec`` (:data:`vf_gym.envs.layout.RECORD`) and the
settings row ``st``, registered by :func:`feature` with its bounds and whether
observation noise applies to it (a measurement).  The features are written
in the order they are defined here; :data:`FEATURE_NAMES`, :data:`FEATURE_LOW`,
:data:`FEATURE_HIGH` and :data:`MEASURED` are read off the registry, and the
observation table of :class:`~vf_gym.envs.hold_pitch.HoldPitchEnv` quotes
them (``tests/test_envs.py`` checks that it does).

After the features come, with ``tension=True``, the tension normalised like
its action (:data:`TENSION_BOUNDS`), and in the ``"waveform"`` mode ``n_wave``
samples of S(t) (:data:`WAVE_AREA_BOUNDS`) and of p(t)
(:data:`WAVE_PRESSURE_BOUNDS`) over the step.  Every component is clipped to
its bounds, and a non-finite one reads 0.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vf_gym.core import kernel as kn
from vf_gym.envs.layout import RECORD, SETTINGS

#: bounds of every action component (mapped linearly onto the config's ranges)
ACTION_LOW, ACTION_HIGH = -1.0, 1.0
#: observation units: glottal area in 10 mm^2 (× 1e5 from m^2), pressure in kPa (× 1e-3 from Pa)
TO_10MM2 = 1e5
TO_KPA = 1e-3
#: bounds of the tension component
TENSION_BOUNDS = (-1.0, 1.0)
#: bounds of the waveform samples of S(t) [10 mm^2] and p(t) [kPa]
WAVE_AREA_BOUNDS = (0.0, 10.0)
WAVE_PRESSURE_BOUNDS = (-20.0, 20.0)

_FEATURES: list[tuple[str, object, float, float, bool]] = []


def feature(low: float, high: float, measured: bool):
    """Register ``fn(rec, st) -> float`` as the next observation component, bounded to [low, high]."""

    def register(fn):
        f = njit(inline="always")(fn)
        _FEATURES.append((fn.__name__, f, float(low), float(high), bool(measured)))
        return f

    return register


@njit(inline="always")
def normalised(v, lo, hi):
    """v in [lo, hi] mapped to [-1, 1] (the inverse of the action map)."""
    return 2.0 * (v - lo) / (hi - lo) - 1.0


# ------------------------------------------------------------------ the features, in order
@feature(0.0, 20.0, measured=True)
def f0(rec, st):
    """F0 [100 Hz]; 0 when not phonating."""
    return rec[RECORD.f0] / 100.0


@feature(-1.0, 1.0, measured=True)
def pitch_error(rec, st):
    """Pitch error [12 semitones]; -1 when not phonating."""
    return rec[RECORD.pitch_error] / 12.0


@feature(0.0, 1.0, measured=True)
def oq(rec, st):
    """Open quotient."""
    return rec[RECORD.oq]


@feature(0.0, 10.0, measured=True)
def area_amplitude(rec, st):
    """Glottal-area amplitude over the step [10 mm^2]."""
    return rec[RECORD.area_amplitude] * TO_10MM2


@feature(0.0, 10.0, measured=True)
def area_mean(rec, st):
    """Mean glottal area over the step [10 mm^2]."""
    return rec[RECORD.area_mean] * TO_10MM2


@feature(0.0, 20.0, measured=True)
def pressure_amplitude(rec, st):
    """Glottal-pressure amplitude over the step [kPa]."""
    return rec[RECORD.pressure_amplitude] * TO_KPA


@feature(0.0, 1.0, measured=True)
def irregularity_period(rec, st):
    """irr_T."""
    return rec[RECORD.irregularity_period]


@feature(0.0, 1.0, measured=True)
def irregularity_amplitude(rec, st):
    """irr_A."""
    return rec[RECORD.irregularity_amplitude]


@feature(0.0, 1.0, measured=False)
def phonating(rec, st):
    """1 when phonating."""
    return rec[RECORD.phonating]


@feature(-1.0, 1.0, measured=False)
def pressure(rec, st):
    """Smoothed lung pressure, normalised like action 0."""
    return normalised(rec[RECORD.pressure], st[SETTINGS.p_lo], st[SETTINGS.p_hi])


@feature(-1.0, 1.0, measured=False)
def gap(rec, st):
    """Smoothed half-gap, normalised like action 1."""
    return normalised(rec[RECORD.gap], st[SETTINGS.g_lo], st[SETTINGS.g_hi])


@feature(-2.0, 2.0, measured=False)
def target(rec, st):
    """Target log2(target / 100 Hz) [octaves]."""
    return math.log2(rec[RECORD.target] / 100.0)


# ------------------------------------------------------------------ derived from the registry
FEATURE_NAMES = tuple(f[0] for f in _FEATURES)
FEATURE_LOW = np.array([f[2] for f in _FEATURES])
FEATURE_HIGH = np.array([f[3] for f in _FEATURES])
#: components that are measurements (observation noise applies to these)
MEASURED = np.array([f[4] for f in _FEATURES], dtype=bool)
N_FEATURES = len(_FEATURES)


def _link(prev, f, k):
    @njit(inline="always")
    def write(rec, st, obs):
        prev(rec, st, obs)
        obs[k] = f(rec, st)

    return write


@njit(inline="always")
def _nothing(rec, st, obs):
    pass


_write_features = _nothing
for _k, _f in enumerate(_FEATURES):
    _write_features = _link(_write_features, _f[1], _k)


@njit(cache=True)
def observe(rec, st, trace, widx, olo, ohi, obs):
    """Write the observation row ``obs`` from the step record ``rec`` and the step's trace."""
    _write_features(rec, st, obs)
    j = N_FEATURES
    if st[SETTINGS.tension] > 0.5:
        obs[j] = normalised(rec[RECORD.tension], st[SETTINGS.s_lo], st[SETTINGS.s_hi])
        j += 1
    nw = int(st[SETTINGS.n_wave])
    for k in range(nw):
        obs[j + k] = trace[widx[k], kn.TR_S] * TO_10MM2
        obs[j + nw + k] = trace[widx[k], kn.TR_P] * TO_KPA
    for k in range(obs.shape[0]):
        v = obs[k]
        if not math.isfinite(v):
            v = 0.0
        obs[k] = min(max(v, olo[k]), ohi[k])


def bounds(tension: bool, n_wave: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the observation (``n_wave`` = 0: features mode)."""
    lo, hi = list(FEATURE_LOW), list(FEATURE_HIGH)
    if tension:
        lo.append(TENSION_BOUNDS[0])
        hi.append(TENSION_BOUNDS[1])
    lo += [WAVE_AREA_BOUNDS[0]] * n_wave + [WAVE_PRESSURE_BOUNDS[0]] * n_wave
    hi += [WAVE_AREA_BOUNDS[1]] * n_wave + [WAVE_PRESSURE_BOUNDS[1]] * n_wave
    return np.array(lo), np.array(hi)


def measured(tension: bool, n_wave: int) -> np.ndarray:
    """Which observation components are measurements (the waveform samples are)."""
    m = np.zeros(N_FEATURES + int(tension) + 2 * n_wave, dtype=bool)
    m[:N_FEATURES] = MEASURED
    m[len(m) - 2 * n_wave :] = True
    return m


def names(tension: bool, n_wave: int) -> tuple[str, ...]:
    """The observation components' names."""
    out = list(FEATURE_NAMES) + (["tension"] if tension else [])
    return tuple(out + [f"S_{k}" for k in range(n_wave)] + [f"p_{k}" for k in range(n_wave)])
