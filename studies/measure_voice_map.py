"""Measure the voice map of the paper's fold over the tension action box: F0, MFDR and σ_max per setting.

Run:  NUMBA_NUM_THREADS=2 .venv/bin/python studies/measure_voice_map.py [--quick] [--no-write]

A grid of constant settings (lung pressure P, half-gap g, tension s) over the
``vf_gym/HoldPitchTension-v0`` action box (P 0..2500 Pa, g 0.18..0.6 mm, s
0.8..2.4) on the paper's fold (f1 = 100 Hz, f2 = 105 Hz) is run in the native
vector env: each row is reset with ``options`` p_lungs/gap/tension, so that
the pre-roll (0.1 s from rest) runs at the setting, and then holds the
constant action of the setting for ``--hold`` seconds (default 1 s).  Over the
last half of the hold, per setting:

* median F0 of the phonating steps [Hz];
* the fraction of steps in the regular regime;
* median MFDR [l/s²] of the phonating steps, the step record's
  (``info["mfdr_lps2"]``, ``docs/tasks.md``): sqrt(2 P / ρ) · max over
  consecutive trace samples of −(S[r] − S[r−1]) / Δt, the largest declination
  of the quasi-steady flow U = S sqrt(2 P / ρ) (the flow the audio output uses)
  within the control step, P the step's smoothed lung pressure at its end,
  Δt = rec_every · τ (100 µs);
* median and 95th percentile of σ_max (Eq. 34, ``info["sigma_max_pa"]``) [Pa];
* mean Q (Eq. 31) [l/s].

The *pool* (PitchLoudness-v0's targets) is the (F0, MFDR) of the settings
whose every measured step is regular, that did not fail, whose MFDR is steady
(|log2| change between the two quarters of the measured half <= 0.1: near the
onset the amplitude still grows after a second) and whose F0 lies on the main
branch, 0.8..1.2 f1 s (a few settings at the narrowest gap and lowest tension
lock to about 3 f1 s; they are reported and left out).  From the pool the
script derives (printed as markdown for ``docs/envs.md``):

1. the pitch–loudness coupling: the MFDR range per 1/6-octave F0 band, and
   ``docs/figures/voice_map.png``;
2. the safety trade-off: for every pool entry as a target, the settings that
   meet it (F0 within ±20 cents, |log2(MFDR / target)| <= 0.15), the lowest and
   highest median σ_max among them, against the median σ_max of the loudest
   setting at that F0 (within ±20 cents);
3. the default ``sigma_threshold`` (the rule is in :func:`choose_threshold`).

It writes ``vf_gym/envs/tasks/data/voice_map.json`` (package data: the grid,
the per-setting values, the target pool, the bands, the trade-off summary and
the threshold) unless ``--no-write``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "2")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

import vf_gym  # noqa: E402,F401

ROOT = Path(__file__).resolve().parents[1]
OUT_JSON = ROOT / "vf_gym" / "envs" / "tasks" / "data" / "voice_map.json"
OUT_FIG = ROOT / "docs" / "figures" / "voice_map.png"
ENV_ID = "vf_gym/HoldPitchTension-v0"

#: target-meeting tolerances of the trade-off (the issue's PitchLoudness targets)
PITCH_TOL_CENTS = 20.0
MFDR_TOL_OCT = 0.15
#: the fold's first natural frequency [Hz] (f2 = 105 Hz): the paper's tuning
F1_HZ, F2_HZ = 100.0, 105.0
#: F0 relative to f1 x tension of the main branch (the regular settings off it, a branch near 3 f1 s at the
#: narrowest gap and a few near 1.4-1.5 f1 s without contact, are reported and left out of the pool)
MAIN_BRANCH_REL = (0.8, 1.2)
#: the largest |log2| change of the MFDR between the two quarters of the measured half of a steady setting
#: (near the onset the amplitude still grows after 1 s: such settings are reported and left out of the pool)
MAX_MFDR_DRIFT_OCT = 0.1
#: F0 band width of the coupling table [octaves]
BAND_OCT = 1.0 / 6.0
#: the σ_max the paper reports for regular phonation (Sec. 5.3, Fig. 11: "0 < σ_max < 3 kPa") [Pa]
PAPER_SIGMA_MAX_PA = 3000.0


def grid(quick: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pressures [Pa], gaps [m], tensions) of the grid; 0 Pa is left out (no phonation)."""
    if quick:
        return np.linspace(250.0, 2500.0, 10), np.linspace(0.18e-3, 0.6e-3, 4), np.linspace(0.8, 2.4, 5)
    return np.arange(100.0, 2500.0 + 1.0, 50.0), np.linspace(0.18e-3, 0.6e-3, 8), np.linspace(0.8, 2.4, 33)


def measure(settings: np.ndarray, hold: float, num_envs: int) -> dict[str, np.ndarray]:
    """Per-setting measurements over the last half of a ``hold`` [s] of each (P [Pa], g [m], s) row."""
    env = gym.make_vec(ENV_ID, num_envs=num_envs, f1=F1_HZ, f2=F2_HZ)
    u = env.unwrapped
    cfg = u.cfg
    b = u._b
    n_hold = int(round(hold / cfg.control_dt))
    first = n_hold - n_hold // 2
    n = len(settings)
    out = {k: np.full(n, np.nan) for k in ("f0", "frac_regular", "mfdr", "sigma_med", "sigma_p95", "q")}
    out["mfdr_drift"] = np.full(n, np.nan)
    out["failed"] = np.zeros(n, dtype=bool)
    out["frac_phonating"] = np.zeros(n)
    for start in tqdm(range(0, n, num_envs), desc="voice map", unit="batch", file=sys.stderr):
        chunk = settings[start : start + num_envs]
        m = len(chunk)
        pad = np.concatenate([chunk, np.repeat(chunk[-1:], num_envs - m, axis=0)])
        env.reset(seed=0, options={"p_lungs": pad[:, 0], "gap": pad[:, 1], "tension": pad[:, 2]})
        act = np.stack(
            [
                b.norm(pad[:, 0], cfg.p_range),
                b.norm(pad[:, 1], cfg.gap_range),
                b.norm(pad[:, 2], cfg.tension_range),
            ],
            axis=1,
        )
        failed = np.zeros(num_envs, dtype=bool)
        f0s, regs, mfdrs, sigs, qs, phons = [], [], [], [], [], []
        for k in range(n_hold):
            _, _, term, trunc, info = env.step(act)
            failed |= term | trunc
            if k >= first:
                phons.append(info["phonating"] & ~failed)
                f0s.append(info["f0_hz"])
                regs.append((info["regime"] == "regular") & ~failed)
                mfdrs.append(info["mfdr_lps2"] * 1e-3)  # the step record's MFDR [m^3/s^2]
                sigs.append(info["sigma_max_pa"])
                qs.append(info["q_lps"])
        ph = np.array(phons)
        # MFDR drift over the last half: log2(median of its second half / median of its first half)
        mf = np.where(ph, np.array(mfdrs), np.nan)
        h = len(mf) // 2
        for j in range(m):
            a, c = mf[:h, j], mf[h:, j]
            a, c = a[np.isfinite(a) & (a > 0)], c[np.isfinite(c) & (c > 0)]
            if len(a) and len(c):
                out["mfdr_drift"][start + j] = math.log2(np.median(c) / np.median(a))
        for name, series in (("f0", f0s), ("mfdr", mfdrs)):
            a = np.where(ph, np.array(series), np.nan)
            with np.errstate(all="ignore"):
                med = np.array(
                    [np.median(c[np.isfinite(c)]) if np.isfinite(c).any() else np.nan for c in a.T]
                )
            out[name][start : start + m] = med[:m]
        sg = np.where(ph, np.array(sigs), np.nan)
        for j in range(m):
            c = sg[:, j][np.isfinite(sg[:, j])]
            if len(c):
                out["sigma_med"][start + j] = np.median(c)
                out["sigma_p95"][start + j] = np.percentile(c, 95)
        out["frac_regular"][start : start + m] = np.array(regs).mean(axis=0)[:m]
        out["frac_phonating"][start : start + m] = ph.mean(axis=0)[:m]
        out["q"][start : start + m] = np.array(qs).mean(axis=0)[:m]
        out["failed"][start : start + m] = failed[:m]
    env.close()
    return out


def bands(f0: np.ndarray, mfdr: np.ndarray, sigma: np.ndarray) -> list[dict]:
    """MFDR [l/s²] and σ_max [Pa] range of the regular settings per F0 band of :data:`BAND_OCT`."""
    k = np.floor(np.log2(f0 / 100.0) / BAND_OCT).astype(int)
    rows = []
    for kk in range(k.min(), k.max() + 1):
        sel = k == kk
        if sel.sum() == 0:
            continue
        lo, hi = 100.0 * 2.0 ** (kk * BAND_OCT), 100.0 * 2.0 ** ((kk + 1) * BAND_OCT)
        m, s = mfdr[sel], sigma[sel]
        rows.append(
            {
                "f0_lo_hz": lo,
                "f0_hi_hz": hi,
                "n": int(sel.sum()),
                "mfdr_min_lps2": float(m.min()),
                "mfdr_p05_lps2": float(np.percentile(m, 5)),
                "mfdr_median_lps2": float(np.median(m)),
                "mfdr_p95_lps2": float(np.percentile(m, 95)),
                "mfdr_max_lps2": float(m.max()),
                "mfdr_range_5_95_oct": float(np.log2(np.percentile(m, 95) / np.percentile(m, 5))),
                "sigma_min_pa": float(s.min()),
                "sigma_max_pa": float(s.max()),
                "sigma_of_loudest_pa": float(s[np.argmax(m)]),
            }
        )
    return rows


def tradeoff(f0: np.ndarray, mfdr: np.ndarray, sigma: np.ndarray, gap: np.ndarray, q: np.ndarray) -> dict:
    """For each regular setting's (F0, MFDR) as a target: the settings meeting it (F0 within
    :data:`PITCH_TOL_CENTS`, MFDR within :data:`MFDR_TOL_OCT`), the lowest and highest σ_max among them, and
    the σ_max of the loudest setting at its F0 (inputs: the regular settings' medians, σ [Pa], gap, Q)."""
    n = len(f0)
    lf, lm = np.log2(f0), np.log2(mfdr)
    order = np.argsort(lf)
    lfs = lf[order]
    safest, stressed, loudest = (np.empty(n, dtype=np.int64) for _ in range(3))
    n_meet = np.zeros(n, dtype=np.int64)
    rho = []
    tol = PITCH_TOL_CENTS / 1200.0
    for i in range(n):
        # the settings within the pitch tolerance of target i (a window of the F0-sorted settings)
        at = order[np.searchsorted(lfs, lf[i] - tol, "left") : np.searchsorted(lfs, lf[i] + tol, "right")]
        meet = at[np.abs(lm[at] - lm[i]) <= MFDR_TOL_OCT]
        safest[i], stressed[i], n_meet[i] = (
            meet[np.argmin(sigma[meet])],
            meet[np.argmax(sigma[meet])],
            len(meet),
        )
        loudest[i] = at[np.argmax(mfdr[at])]
        if len(at) >= 5:  # does σ_max rise with MFDR at this F0? (Spearman rank correlation)
            rm = np.argsort(np.argsort(mfdr[at])).astype(float)
            rs = np.argsort(np.argsort(sigma[at])).astype(float)
            rho.append(np.corrcoef(rm, rs)[0, 1])
    s_min, s_max, s_loud = sigma[safest], sigma[stressed], sigma[loudest]
    other = (loudest != np.arange(n)) & (s_loud > 0)
    two = n_meet >= 2
    return {
        "summary": {
            "targets": int(n),
            "median_settings_meeting_a_target": float(np.median(n_meet)),
            "fraction_targets_with_2plus_settings": float(np.mean(two)),
            "median_spearman_mfdr_sigma_at_f0": float(np.median(rho)) if rho else float("nan"),
            "median_sigma_loudest_pa": float(np.median(s_loud)),
            "median_min_sigma_meeting_pa": float(np.median(s_min)),
            "median_ratio_min_meeting_to_loudest": float(np.median(s_min[other] / s_loud[other])),
            "fraction_min_meeting_below_loudest": float(np.mean(s_min[other] < s_loud[other])),
            "median_spread_meeting_pa": float(np.median((s_max - s_min)[two])),
            "median_ratio_min_to_max_meeting": float(
                np.median(s_min[two & (s_max > 0)] / s_max[two & (s_max > 0)])
            ),
            "fraction_safest_has_wider_gap": float(np.mean(gap[safest][two] > gap[stressed][two])),
            "median_q_ratio_safest_to_most_stressed": float(np.median((q[safest] / q[stressed])[two])),
        },
        "safest": safest,
        "stressed": stressed,
        "loudest": loudest,
        "n_meet": n_meet,
    }


def choose_threshold(sigma_pool: np.ndarray, s_min_meet: np.ndarray, s_max_meet: np.ndarray) -> dict:
    """The default ``sigma_threshold`` [Pa]: the median σ_max of the pool settings rounded to 0.5 kPa,
    capped at the paper's upper end of regular σ_max (3 kPa, Fig. 11).  Per candidate it reports the
    share of the pool settings at or below it, the share of the targets that a setting at or below it
    meets ("feasible"), and the share of the feasible targets that a setting above it also meets
    ("contested": the agent has to choose)."""

    def stats(c: float) -> dict:
        feasible = s_min_meet <= c
        return {
            "sigma_pa": float(c),
            "fraction_settings_below": float(np.mean(sigma_pool <= c)),
            "fraction_targets_feasible": float(np.mean(feasible)),
            "fraction_feasible_contested": float(np.mean(s_max_meet[feasible] > c))
            if feasible.any()
            else 0.0,
        }

    c = min(round(float(np.median(sigma_pool)) / 500.0) * 500.0, PAPER_SIGMA_MAX_PA)
    return {
        "sigma_threshold_pa": float(c),
        **{k: v for k, v in stats(c).items() if k != "sigma_pa"},
        "sigma_pool_p05_pa": float(np.percentile(sigma_pool, 5)),
        "sigma_pool_median_pa": float(np.median(sigma_pool)),
        "sigma_pool_p95_pa": float(np.percentile(sigma_pool, 95)),
        "sigma_pool_max_pa": float(sigma_pool.max()),
        "per_candidate": [stats(x) for x in np.arange(1000.0, 4500.0 + 1.0, 500.0)],
    }


def figure(path: Path, f0, mfdr, sigma, band_rows) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.0), dpi=120)
    order = np.argsort(sigma)
    sc = ax.scatter(f0[order], mfdr[order], c=sigma[order] / 1e3, s=6, cmap="viridis")
    for r in band_rows:
        ax.plot([r["f0_lo_hz"], r["f0_hi_hz"]], [r["mfdr_min_lps2"]] * 2, "k-", lw=0.8)
        ax.plot([r["f0_lo_hz"], r["f0_hi_hz"]], [r["mfdr_max_lps2"]] * 2, "k-", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("F0 (Hz)")
    ax.set_ylabel("MFDR of the quasi-steady flow S·sqrt(2P/ρ) (l/s²)")
    ax.set_title("Voice map, f1/f2 = 100/105 Hz, regular settings (lines: band min/max, 1/6 octave)")
    ax.title.set_fontsize(9)
    fig.colorbar(sc, ax=ax, label="median σ_max (kPa, Eq. 34)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


#: JSON columns written to 3 decimals (name: measurement)
DECIMALS = {
    "frac_regular": "frac_regular",
    "frac_phonating": "frac_phonating",
    "mfdr_drift_oct": "mfdr_drift",
}


def sig(x, n: int = 4):
    """x rounded to n significant digits (None for NaN), to keep the JSON small."""
    x = float(x)
    if not math.isfinite(x):
        return None
    return float(f"{x:.{n}g}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a coarse grid (a smoke test)")
    ap.add_argument("--hold", type=float, default=1.0, help="hold per setting [s] (default 1)")
    ap.add_argument("--num-envs", type=int, default=256, help="rows of the vector env (default 256)")
    ap.add_argument("--no-write", action="store_true", help="print only; write neither JSON nor figure")
    ap.add_argument("--json", type=Path, default=OUT_JSON, help=f"output JSON (default {OUT_JSON})")
    ap.add_argument("--figure", type=Path, default=OUT_FIG, help=f"output figure (default {OUT_FIG})")
    ap.add_argument(
        "--cache",
        type=Path,
        help="an .npz of the measurements: read if it exists (same grid and hold), else written",
    )
    args = ap.parse_args()
    if args.hold <= 0.0 or args.num_envs < 1:
        ap.error("--hold must be > 0 and --num-envs >= 1")
    ps, gs, ss = grid(args.quick)
    settings = np.array([(p, g, s) for s in ss for g in gs for p in ps])
    print(
        f"grid: P {ps[0]:.0f}..{ps[-1]:.0f} Pa ({len(ps)}), g {gs[0] * 1e3:.2f}..{gs[-1] * 1e3:.2f} mm "
        f"({len(gs)}), tension {ss[0]:.2f}..{ss[-1]:.2f} ({len(ss)}): {len(settings)} settings, "
        f"hold {args.hold:g} s (last half measured)"
    )
    if args.cache is not None and args.cache.exists():
        with np.load(args.cache) as z:
            if not (np.array_equal(z["settings"], settings) and float(z["hold"]) == args.hold):
                sys.exit(f"error: {args.cache} holds another grid or hold; delete it or pass another --cache")
            m = {k: z[k] for k in z.files if k not in ("settings", "hold")}
        print(f"measurements read from {args.cache}")
    else:
        t0 = time.perf_counter()
        m = measure(settings, args.hold, min(args.num_envs, len(settings)))
        print(f"measured in {time.perf_counter() - t0:.0f} s")
        if args.cache is not None:
            np.savez(args.cache, settings=settings, hold=args.hold, **m)
    sel = select(settings, m)
    report(settings, m, sel)
    if not args.no_write:
        write(args, ps, gs, ss, settings, m, sel)


def select(settings: np.ndarray, m: dict) -> dict:
    """The settings of the target pool (regular, steady, main branch) and the analyses on them."""
    mfdr_l = m["mfdr"] * 1e3  # [l/s^2]
    rel = m["f0"] / (F1_HZ * settings[:, 2])  # F0 / (f1 s)
    regular_any = (m["frac_regular"] == 1.0) & ~m["failed"] & np.isfinite(m["f0"]) & (mfdr_l > 0)
    steady = np.abs(np.nan_to_num(m["mfdr_drift"], nan=np.inf)) <= MAX_MFDR_DRIFT_OCT
    main_branch = (rel >= MAIN_BRANCH_REL[0]) & (rel <= MAIN_BRANCH_REL[1])
    pool = regular_any & steady & main_branch
    f0, mfdr, sigma = m["f0"][pool], mfdr_l[pool], m["sigma_med"][pool]
    tr = tradeoff(f0, mfdr, sigma, settings[pool, 1], m["q"][pool])
    th = choose_threshold(sigma, sigma[tr["safest"]], sigma[tr["stressed"]])
    return {
        "mfdr_l": mfdr_l,
        "rel": rel,
        "regular_any": regular_any,
        "not_steady": regular_any & ~steady,
        "off_branch": regular_any & steady & ~main_branch,
        "pool": pool,
        "idx": np.flatnonzero(pool),
        "f0": f0,
        "mfdr": mfdr,
        "sigma": sigma,
        "bands": bands(f0, mfdr, sigma),
        "tradeoff": tr,
        "threshold": th,
    }


def span(x: np.ndarray, fmt: str) -> str:
    return f"{format(x.min(), fmt)}..{format(x.max(), fmt)}"


def report(settings: np.ndarray, m: dict, sel: dict) -> None:
    """Print the counts, the coupling table, the trade-off and the threshold tables (markdown)."""
    pool, mfdr_l, rel = sel["pool"], sel["mfdr_l"], sel["rel"]
    f0r, mr, sr = sel["f0"], sel["mfdr"], sel["sigma"]
    not_phon = (m["frac_phonating"] > 0) & ~sel["regular_any"] & ~m["failed"]
    print(
        f"regular settings: {sel['regular_any'].sum()} of {len(settings)}; in the pool (steady, MFDR drift "
        f"<= {MAX_MFDR_DRIFT_OCT} octave; main branch, F0 in {MAIN_BRANCH_REL} x f1 s): {pool.sum()}; "
        f"failed: {m['failed'].sum()}; phonating but not always regular: {not_phon.sum()}"
    )
    grow = sel["not_steady"]
    if grow.any():
        print(
            f"regular but not steady ({grow.sum()}; the amplitude still grows or decays): MFDR "
            f"{span(mfdr_l[grow], '.1f')} l/s^2 (median {np.median(mfdr_l[grow]):.0f}), "
            f"P {span(settings[grow, 0], '.0f')} Pa"
        )
    off = sel["off_branch"]
    if off.any():
        print(
            f"off the main branch ({off.sum()}): F0 {span(m['f0'][off], '.1f')} Hz = {span(rel[off], '.2f')} "
            f"x f1 s, at g {span(settings[off, 1] * 1e3, '.2f')} mm, tension {span(settings[off, 2], '.2f')}"
        )
    print(
        f"pool: F0 {span(f0r, '.1f')} Hz, MFDR {span(mr, '.0f')} l/s^2, "
        f"median sigma_max {span(sr, '.0f')} Pa (p95 up to {m['sigma_p95'][pool].max():.0f} Pa)"
    )
    # 1. the coupling
    print(
        "\n| F0 band [Hz] | settings | MFDR min [l/s²] | 5 % | median | 95 % | max | 5–95 % [octaves] "
        "| σ_max range [kPa] | σ_max of the loudest [kPa] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in sel["bands"]:
        print(
            f"| {r['f0_lo_hz']:.0f}–{r['f0_hi_hz']:.0f} | {r['n']} | {r['mfdr_min_lps2']:.0f} | "
            f"{r['mfdr_p05_lps2']:.0f} | {r['mfdr_median_lps2']:.0f} | {r['mfdr_p95_lps2']:.0f} | "
            f"{r['mfdr_max_lps2']:.0f} | {r['mfdr_range_5_95_oct']:.2f} | "
            f"{r['sigma_min_pa'] / 1e3:.2f}–{r['sigma_max_pa'] / 1e3:.2f} | "
            f"{r['sigma_of_loudest_pa'] / 1e3:.2f} |"
        )
    # 2. the trade-off
    tr = sel["tradeoff"]
    print(
        f"\ntrade-off (targets = the pool's (F0, MFDR); meet = F0 within ±{PITCH_TOL_CENTS:g} c "
        f"and |log2(MFDR / target)| <= {MFDR_TOL_OCT}; σ_max = the setting's median):"
    )
    for k, v in tr["summary"].items():
        print(f"  {k}: {v:.3g}")
    # 3. the threshold
    th = sel["threshold"]
    one = np.abs(settings[pool, 2] - 1.0) < 1e-9
    if one.any():  # the paper's Fig. 11 is at tension 1
        g1 = settings[pool, 1][one]
        print(
            "\npool at tension 1 (Fig. 11's fold), largest median σ_max per gap: "
            + ", ".join(f"{g * 1e3:.2f} mm {sr[one][g1 == g].max():.0f} Pa" for g in np.unique(g1))
        )
    print(
        f"\nsigma_threshold = {th['sigma_threshold_pa']:.0f} Pa; pool σ_max p5/median/p95/max = "
        f"{th['sigma_pool_p05_pa']:.0f}/{th['sigma_pool_median_pa']:.0f}/"
        f"{th['sigma_pool_p95_pa']:.0f}/{th['sigma_pool_max_pa']:.0f} Pa"
    )
    print("\n| σ threshold [kPa] | settings at or below | targets feasible | feasible targets contested |")
    print("|---|---|---|---|")
    for c in th["per_candidate"]:
        print(
            f"| {c['sigma_pa'] / 1e3:.1f} | {100 * c['fraction_settings_below']:.0f} % | "
            f"{100 * c['fraction_targets_feasible']:.0f} % | {100 * c['fraction_feasible_contested']:.0f} % |"
        )
    # examples: per band the target nearest the band's median MFDR among those met by >= 3 settings
    print(
        "\n| target F0 [Hz], MFDR [l/s²] | settings meeting it | safest: P [Pa], g [mm], s → σ_max [kPa], "
        "Q [l/s] | most stressed: P, g, s → σ_max, Q | loudest at the F0: MFDR, σ_max |"
    )
    print("|---|---|---|---|---|")
    setr, qr = settings[pool], m["q"][pool]

    def desc(j: int) -> str:
        return f"{setr[j, 0]:.0f}, {setr[j, 1] * 1e3:.2f}, {setr[j, 2]:.2f} → {sr[j] / 1e3:.2f}, {qr[j]:.2f}"

    n_meet = tr["n_meet"]
    for r in sel["bands"]:
        cand = np.flatnonzero((f0r >= r["f0_lo_hz"]) & (f0r < r["f0_hi_hz"]) & (n_meet >= 3))
        if not len(cand):
            continue
        i = cand[np.argmin(np.abs(np.log2(mr[cand] / r["mfdr_median_lps2"])))]
        j = tr["loudest"][i]
        print(
            f"| {f0r[i]:.1f}, {mr[i]:.0f} | {n_meet[i]} | {desc(tr['safest'][i])} | "
            f"{desc(tr['stressed'][i])} | {mr[j]:.0f}, {sr[j] / 1e3:.2f} |"
        )


def write(args, ps, gs, ss, settings: np.ndarray, m: dict, sel: dict) -> None:
    """The JSON (package data) and the figure."""
    tr, th, sr = sel["tradeoff"], sel["threshold"], sel["sigma"]
    cols = {
        "p_lungs_pa": settings[:, 0],
        "gap_mm": settings[:, 1] * 1e3,
        "tension": settings[:, 2],
        "f0_hz": m["f0"],
        "mfdr_lps2": sel["mfdr_l"],
        "sigma_max_median_pa": m["sigma_med"],
        "sigma_max_p95_pa": m["sigma_p95"],
        "q_lps": m["q"],
    }
    command = "python studies/measure_voice_map.py" + (" --quick" if args.quick else "")
    if args.hold != 1.0:
        command += f" --hold {args.hold:g}"
    doc = {
        "what": f"voice map of {ENV_ID}'s action box on the paper's fold (studies/measure_voice_map.py)",
        "command": command,
        "fold": {"f1_hz": F1_HZ, "f2_hz": F2_HZ},
        "hold_s": args.hold,
        "grid": {
            "p_lungs_pa": [sig(x) for x in ps],
            "gap_mm": [sig(x * 1e3) for x in gs],
            "tension": [sig(x) for x in ss],
        },
        "mfdr_definition": "the step record's mfdr (info['mfdr_lps2']): sqrt(2 P/rho) * max over consecutive "
        "trace samples of -(S[r]-S[r-1])/dt, dt = rec_every*tau; per setting the median over the phonating "
        "steps of the last half",
        "settings": {k: [sig(x) for x in v] for k, v in cols.items()}
        | {
            k: [None if not math.isfinite(x) else round(float(x), 3) for x in m[c]]
            for k, c in DECIMALS.items()
        }
        | {"failed": [int(x) for x in m["failed"]]},
        "pool_definition": "every step of the last half regular, none failed, steady "
        f"(|mfdr_drift_oct| <= {MAX_MFDR_DRIFT_OCT}), on the main branch "
        f"(F0 in {list(MAIN_BRANCH_REL)} x f1 x tension)",
        "pool": {
            "what": "(F0 [Hz], MFDR [l/s^2]) of every pool setting: PitchLoudness-v0's targets; the lowest "
            "and highest median sigma_max among the pool settings that meet each "
            "(within tradeoff.pitch_tol_cents and tradeoff.mfdr_tol_oct)",
            "setting": [int(i) for i in sel["idx"]],
            "f0_hz": [sig(x, 5) for x in sel["f0"]],
            "mfdr_lps2": [sig(x, 4) for x in sel["mfdr"]],
            "min_sigma_meeting_pa": [sig(x, 4) for x in sr[tr["safest"]]],
            "max_sigma_meeting_pa": [sig(x, 4) for x in sr[tr["stressed"]]],
        },
        "bands": [{k: sig(v) if isinstance(v, float) else v for k, v in r.items()} for r in sel["bands"]],
        "tradeoff": {k: sig(v) for k, v in tr["summary"].items()}
        | {"pitch_tol_cents": PITCH_TOL_CENTS, "mfdr_tol_oct": MFDR_TOL_OCT},
        "threshold": {
            k: (sig(v) if not isinstance(v, list) else [{kk: sig(vv) for kk, vv in c.items()} for c in v])
            for k, v in th.items()
        },
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(doc, separators=(",", ":")) + "\n")
    print(f"\nwrote {args.json} ({args.json.stat().st_size / 1e3:.0f} kB)")
    figure(args.figure, sel["f0"], sel["mfdr"], sr, sel["bands"])
    print(f"wrote {args.figure}")
    if args.json == OUT_JSON:
        env_pools()


def env_pools() -> None:
    """The targets PitchLoudness-v0 and SafePhonation-v0 draw from (their default configs), read back
    from the package data just written."""
    from vf_gym.envs.tasks import voice_map

    voice_map.load.cache_clear()
    pool = voice_map.load()
    for env_id, safe in (("vf_gym/PitchLoudness-v0", False), ("vf_gym/SafePhonation-v0", True)):
        cfg = gym.make(env_id).unwrapped.cfg
        i = voice_map.targets_pool(cfg, F1_HZ, F2_HZ, safe)
        f0, mf = pool.f0[i], pool.mfdr[i] * 1e3
        print(
            f"{env_id} targets: {len(i)} pairs, F0 {span(f0, '.1f')} Hz, MFDR {span(mf, '.0f')} l/s^2 "
            f"(median {np.median(mf):.0f})"
            + (f", met at or below {cfg.sigma_threshold:.0f} Pa" if safe else "")
        )


if __name__ == "__main__":
    main()
