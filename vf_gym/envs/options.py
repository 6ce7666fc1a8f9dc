"""``reset(options=...)`` of every env: the keys, their units, and one row's options out of a
vector env's.

A single env takes ``options`` as a dict of scalars.  The vector env takes the same dict, in which each
value is either one scalar for every row or a sequence with one value per row (``None`` = the row's
default), or a sequence of ``num_envs`` such dicts; ``"reset_mask"`` (a boolean array, as in
Gymnasium's ``SyncVectorEnv``) resets only the rows it marks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

#: reset option → (unit as written in messages, what it sets)
RESET_OPTIONS: dict[str, tuple[str, str]] = {
    "target": ("Hz", "the target F0"),
    "f1": ("Hz", "the first natural frequency"),
    "f2": ("Hz", "the second natural frequency"),
    "p_lungs": ("Pa", "the initial lung pressure"),
    "gap": ("m", "the initial glottal half-gap"),
    "tension": ("x natural frequencies", "the initial tension (tension=True only)"),
    "mfdr_target": ("m^3/s^2", "the target maximum flow declination rate"),
}


def _number(key: str, value: Any) -> float:
    unit = RESET_OPTIONS[key][0]
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"options[{key!r}] = {value!r} is not a number (in {unit})")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"options[{key!r}] = {value!r} is not finite (in {unit})")
    return v


def check_options(cfg, options: Mapping | None) -> dict[str, float]:
    """The options of one row, checked against the env's config: known keys, finite numbers in range.

    A bad option raises ``ValueError`` naming the key, the value, its unit and the valid range.
    """
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options = {options!r} is not a dict; expected keys among {sorted(RESET_OPTIONS)}")
    unknown = set(options) - set(RESET_OPTIONS)
    if unknown:
        raise ValueError(
            f"options = {sorted(unknown)!r} are unknown; expected keys among {sorted(RESET_OPTIONS)}"
        )
    out = {k: _number(k, v) for k, v in options.items()}
    if "tension" in out and not cfg.tension:
        raise ValueError(
            f"options['tension'] = {out['tension']!r} needs an env with tension=True "
            "(vf_gym/HoldPitchTension-v0); this env has no tension action"
        )
    ranges = {"p_lungs": cfg.p_range, "gap": cfg.gap_range, "tension": cfg.tension_range}
    for k, (lo, hi) in ranges.items():
        if k in out and not lo <= out[k] <= hi:
            unit = RESET_OPTIONS[k][0]
            hint = ""
            if k == "gap" and lo <= out[k] * 1e-3 <= hi:
                hint = f" (the gap is in metres: {out[k]:g} mm is {out[k] * 1e-3:g} m)"
            raise ValueError(
                f"options[{k!r}] = {out[k]!r} {unit} is outside the valid range [{lo}, {hi}] {unit}{hint}"
            )
    return out


def row_options(options: Mapping | Sequence | None, n: int) -> list[dict | None]:
    """Split a vector env's ``options`` (without ``"reset_mask"``) into one dict (or None) per row."""
    if options is None:
        return [None] * n
    if isinstance(options, Mapping):
        rows: list[dict] = [{} for _ in range(n)]
        for key, value in options.items():
            if isinstance(value, (str, bytes)) or np.ndim(value) == 0:
                for r in rows:
                    r[key] = value
                continue
            values = list(np.asarray(value, dtype=object).ravel()) if np.ndim(value) > 0 else [value]
            if len(values) != n:
                raise ValueError(
                    f"options[{key!r}] has {len(values)} values; expected one value or num_envs = {n}"
                )
            for r, v in zip(rows, values):
                if v is not None:
                    r[key] = v
        return [r or None for r in rows]
    if isinstance(options, Sequence) and not isinstance(options, (str, bytes)):
        if len(options) != n:
            raise ValueError(f"options is a sequence of {len(options)} entries; expected num_envs = {n}")
        return [None if o is None else dict(o) if isinstance(o, Mapping) else o for o in options]
    raise ValueError(f"options = {options!r} is not a dict or a sequence of num_envs dicts")


def reset_mask(options: Mapping | None, n: int) -> tuple[np.ndarray | None, Any]:
    """(mask or None, the options without ``"reset_mask"``), checked as Gymnasium's SyncVectorEnv does."""
    if not isinstance(options, Mapping) or "reset_mask" not in options:
        return None, options
    rest = {k: v for k, v in options.items() if k != "reset_mask"}
    mask = options["reset_mask"]
    if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (n,):
        raise ValueError(f"options['reset_mask'] must be a numpy bool array of shape ({n},); got {mask!r}")
    if not mask.any():
        raise ValueError("options['reset_mask'] marks no row; mark at least one")
    return mask, rest or None
