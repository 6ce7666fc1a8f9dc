"""Measure what a pitch contour may ask of ``vf_gym/HoldPitchTension-v0``: the regular F0 band over tension,
pressure and gap, the F0(tension) map at an operating point, and how fast F0 follows a tension step.

Run:  NUMBA_NUM_THREADS=2 .venv/bin/python studies/measure_contour_band.py [--quick]

Everything runs through the env itself (``gymnasium.make_vec``, f1/f2 = 100/105 Hz, default
``t_tension`` = 10 ms, 20 ms control steps), one row per grid point, with constant actions:

* **band**: each row is reset at (P, g, s) (the pre-roll runs there) and then holds the action that maps
  to (P, g, s) for ``N_HOLD`` steps; a point is *regular* when the row did not terminate and every one of
  the last ``N_HOLD // 2`` steps reports ``regime == "regular"``; its F0 is the median over those steps.
  Printed per tension: the regular F0 band [min, max] of the main branch (F0 / (f1 s) in ``MAIN_BRANCH``;
  the points of the high-frequency branch at narrow gaps are listed apart) and, per gap, the regular
  pressure interval.
* **map**: F0 at the operating point (``GAP_OP``, P = ``p_op(s)``) over a fine tension grid, the
  feedforward map of the contour baseline (printed also as the table of F0 / (f1 s) every 0.1 in s
  that :data:`vf_gym.agents.baselines.CONTOUR_MAP_RATIO` holds).
* **step response**: from the operating point at s_a (held 0.6 s), the tension action jumps to s_b (the
  pressure follows ``p_op``); printed: F0 per step after the jump, and the steps until F0 is within
  ``TOL_CENTS`` of its final value and stays there (the final value: the median of steps 20-30 after the
  jump).  The step after which F0 stays within tolerance bounds how fast a contour can move.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "2")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import vf_gym  # noqa: E402,F401

ENV_ID = "vf_gym/HoldPitchTension-v0"
#: steps a band point is held (the last half is classified)
N_HOLD = 40
#: operating point of the map and the step response: half-gap [m] and pressure schedule P(s) [Pa]
GAP_OP = 0.3e-3
P_OP_GAIN = 700.0
P_OP_MAX = 2400.0
#: the main branch: F0 / (f1 s) inside this (the high-frequency branch of narrow gaps lies near 3)
MAIN_BRANCH = (0.7, 1.4)
#: settled: within this many cents of the final F0
TOL_CENTS = 10.0


def p_op(s):
    """The operating point's lung pressure at tension s [Pa]: the onset pressure rises with tension."""
    return np.minimum(P_OP_GAIN * np.asarray(s, dtype=float) ** 2, P_OP_MAX)


def norm(v, rng):
    lo, hi = rng
    return 2.0 * (np.asarray(v, dtype=float) - lo) / (hi - lo) - 1.0


def hold(points: np.ndarray, n_steps: int, schedule=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows reset at ``points`` [N, 3] = (P [Pa], g [m], s), then stepped ``n_steps`` times with the action
    of ``points`` (or of ``schedule(k)`` [N, 3] at step k).  Returns F0 [Hz], regime == regular (bool)
    per step [n_steps, N], and whether the row terminated."""
    n = len(points)
    env = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point")
    cfg = env.unwrapped.cfg
    env.reset(seed=0, options={"p_lungs": points[:, 0], "gap": points[:, 1], "tension": points[:, 2]})

    def actions(pts):
        return np.stack(
            [
                norm(pts[:, 0], cfg.p_range),
                norm(pts[:, 1], cfg.gap_range),
                norm(pts[:, 2], cfg.tension_range),
            ],
            axis=1,
        ).astype(np.float32)

    f0 = np.zeros((n_steps, n))
    regular = np.zeros((n_steps, n), dtype=bool)
    dead = np.zeros(n, dtype=bool)
    for k in range(n_steps):
        a = actions(points if schedule is None else schedule(k))
        _, _, term, _, info = env.step(a)
        dead |= term
        f0[k] = info["f0_hz"]
        regular[k] = (info["regime"] == "regular") & ~dead
    env.close()
    return f0, regular, dead


def band(tensions, pressures, gaps) -> None:
    grid = np.array([(p, g, s) for s in tensions for g in gaps for p in pressures])
    f0, regular, dead = hold(grid, N_HOLD)
    half = N_HOLD // 2
    ok = regular[half:].all(axis=0)
    f0m = np.median(f0[half:], axis=0)
    print(
        f"band: {len(grid)} points, P = {pressures[0]:.0f}..{pressures[-1]:.0f} Pa ({len(pressures)}), "
        f"g = {gaps[0] * 1e3:.2f}..{gaps[-1] * 1e3:.2f} mm ({len(gaps)}), held {N_HOLD} steps, "
        f"last {half} classified; {int(dead.sum())} rows terminated"
    )
    lows, highs = [], []
    for s in tensions:
        m = (grid[:, 2] == s) & ok
        if not m.any():
            print(f"  s={s:4.2f}: no regular point")
            continue
        rel = f0m / (100.0 * grid[:, 2])
        branch = m & ((rel < MAIN_BRANCH[0]) | (rel > MAIN_BRANCH[1]))
        m = m & ~branch
        if branch.any():
            print(
                f"  s={s:4.2f}: {int(branch.sum())} regular points off the main branch: "
                + " ".join(
                    f"{grid[i, 0]:.0f}Pa/{grid[i, 1] * 1e3:.2f}mm:{f0m[i]:.0f}Hz"
                    for i in np.flatnonzero(branch)
                )
            )
        lo, hi = f0m[m].min(), f0m[m].max()
        lows.append(lo)
        highs.append(hi)
        per_gap = []
        for g in gaps:
            mg = m & (grid[:, 1] == g)
            if mg.any():
                ps = grid[mg, 0]
                per_gap.append(f"{g * 1e3:.2f}mm:{ps.min():.0f}-{ps.max():.0f}({mg.sum()})")
            else:
                per_gap.append(f"{g * 1e3:.2f}mm:-")
        i_lo, i_hi = (np.flatnonzero(m)[k] for k in (np.argmin(f0m[m]), np.argmax(f0m[m])))
        print(
            f"  s={s:4.2f}: regular F0 {lo:6.1f}..{hi:6.1f} Hz = [{lo / (100 * s):.3f}, {hi / (100 * s):.3f}]"
            f" x f1*s (min at {grid[i_lo, 0]:.0f} Pa/{grid[i_lo, 1] * 1e3:.2f} mm, max at "
            f"{grid[i_hi, 0]:.0f} Pa/{grid[i_hi, 1] * 1e3:.2f} mm)"
            f"; regular P [Pa] per gap (points): " + " ".join(per_gap)
        )
    print(f"  overall regular F0 on the main branch {min(lows):.1f}..{max(highs):.1f} Hz")


def f0_map(tensions) -> None:
    pts = np.stack([p_op(tensions), np.full(len(tensions), GAP_OP), tensions], axis=1)
    f0, regular, dead = hold(pts, 30)
    ok = regular[15:].all(axis=0)
    f0m = np.median(f0[15:], axis=0)
    print(
        f"map: F0 at the operating point g = {GAP_OP * 1e3:.2f} mm, "
        f"P = min({P_OP_GAIN:.0f} s^2, {P_OP_MAX:.0f}) Pa"
    )
    for s, f, r in zip(tensions, f0m, ok):
        print(
            f"  s={s:5.3f} P={float(p_op(s)):6.0f} Pa F0={f:7.2f} Hz F0/(f1 s)={f / (100 * s):.4f}"
            + ("" if r else " NOT regular")
        )
    every = tensions[np.isclose(np.round(tensions * 10) / 10, tensions)]
    sel = np.isin(tensions, every)
    print(f"  table (vf_gym.agents.baselines.CONTOUR_MAP_RATIO, s = {every[0]}..{every[-1]} by 0.1):")
    print("  (" + ", ".join(f"{r:.4f}" for r in (f0m / (100.0 * tensions))[sel]) + ")")
    good = ok
    c = np.polyfit(np.log(tensions[good]), np.log(f0m[good]), 1)
    fit = np.exp(np.polyval(c, np.log(tensions[good])))
    dev = 1200 * np.log2(f0m[good] / fit)
    print(
        f"  log-log fit F0 = {np.exp(c[1]):.2f} Hz x s^{c[0]:.4f}; "
        f"max |deviation| {np.abs(dev).max():.1f} cents"
    )


def step_response(pairs, n_before: int = 30, n_after: int = 30) -> None:
    sa = np.array([a for a, _ in pairs])
    sb = np.array([b for _, b in pairs])
    pts_a = np.stack([p_op(sa), np.full(len(sa), GAP_OP), sa], axis=1)
    pts_b = np.stack([p_op(sb), np.full(len(sb), GAP_OP), sb], axis=1)
    f0, regular, dead = hold(pts_a, n_before + n_after, lambda k: pts_a if k < n_before else pts_b)
    print(
        f"step response: tension action jumps at step {n_before} (operating point); F0 [Hz] per step "
        f"after the jump; settled = within {TOL_CENTS:.0f} cents of the final F0 and staying"
    )
    for j, (a, b) in enumerate(pairs):
        before = np.median(f0[n_before - 10 : n_before, j])
        after = f0[n_before:, j]
        final = np.median(after[20:])
        cents = 1200 * np.log2(np.maximum(after, 1e-9) / final)
        out = np.abs(cents) > TOL_CENTS
        settled = int(np.flatnonzero(out)[-1] + 1) if out.any() else 0
        irregular = int((~regular[n_before:, j]).sum())
        seq = " ".join(f"{x:.1f}" for x in after[:6])
        print(
            f"  s {a:4.2f}->{b:4.2f} ({1200 * np.log2(b / a):+6.0f} cents in tension): F0 {before:6.1f} -> "
            f"{final:6.1f} Hz; first steps {seq}; settled after {settled} steps; "
            f"{irregular} non-regular steps"
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="a coarse grid")
    args = ap.parse_args()
    if args.quick:
        tensions = np.linspace(0.8, 2.4, 5)
        pressures = np.linspace(200.0, 2500.0, 8)
        gaps = np.array([0.18e-3, 0.3e-3, 0.6e-3])
    else:
        tensions = np.round(np.linspace(0.8, 2.4, 17), 3)
        pressures = np.linspace(200.0, 2500.0, 24)
        gaps = np.array([0.18e-3, 0.24e-3, 0.3e-3, 0.4e-3, 0.5e-3, 0.6e-3])
    band(tensions, pressures, gaps)
    f0_map(np.round(np.linspace(0.8, 2.4, 9 if args.quick else 33), 4))
    pairs = [(1.0, 1.06), (1.0, 1.12), (1.0, 1.26), (1.0, 1.41), (1.0, 2.0), (1.2, 2.4), (1.6, 1.5)]
    pairs += [(2.0, 1.0), (1.41, 1.0), (2.4, 2.2), (0.9, 0.85)]
    step_response(pairs)


if __name__ == "__main__":
    main()
