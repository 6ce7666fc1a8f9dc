"""Environment benchmarks, all ratios against baselines measured in the same process.

Run:  NUMBA_NUM_THREADS=2 .venv/bin/python benchmarks/bench_env.py [--quick]

1. single env (``gym.make``, with its wrappers) step time vs the bare kernel
   time of the same control steps: the exact inputs of each env step (state,
   pressures, gaps, shape coefficients) are recorded and replayed through
   ``vf_gym.kernel.advance`` alone;
2. the native vector env at N = 1, 8, 64, 256 vs a loop of N single envs and
   vs ``SyncVectorEnv`` over the single env (per fold-step);
3. gymnasium's ``Pendulum-v1`` step time, as a yardstick;
4. cold start (import, make, reset and first step) in a fresh interpreter
   with a warm numba cache.

Actions are a fixed pseudo-random sequence in the phonating part of the box.
Targets: (1) ratio <= 1.3; (2) at N = 64 >= 1.7x faster per fold than the
loop of single envs and >= 5x faster than SyncVectorEnv (on 2 cores).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "2")

import gymnasium as gym  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402

import vf_gym  # noqa: E402,F401
from vf_gym import kernel as kn  # noqa: E402
from vf_gym.aero import shape_from_table  # noqa: E402
from vf_gym.envs import features as ft  # noqa: E402

ENV_ID = "vf_gym/HoldPitch-v0"


def actions(n_steps: int, n_envs: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    # slow random walk inside pressure in [-0.8, 0.2], gap in [-0.5, 0.5]
    a = np.cumsum(rng.normal(0, 0.05, (n_steps, n_envs, 2)), axis=0)
    a[..., 0] = -0.3 + 0.5 * np.tanh(a[..., 0])
    a[..., 1] = 0.5 * np.tanh(a[..., 1])
    return a.astype(np.float32)


def bench_single(n_steps: int) -> dict:
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    acts = actions(n_steps, 1)[:, 0]
    u = env.unwrapped
    b = u._b
    A = b.a
    cfg = u.cfg
    for a in acts[:20]:  # warm-up
        env.step(a)
    env.reset(seed=0)
    rec = []
    # record the kernel inputs of every step (outside the timed loop)
    for a in acts:
        y0 = A["Y"][0].copy()
        sha = A["SHA"][0].copy()
        c = A["CTRL"][0]
        pa, ga = c[ft.C_PCUR], c[ft.C_GCUR]
        _, _, term, trunc, _ = env.step(a)
        rec.append((y0, sha, A["SHA"][0].copy(), pa, A["OUT"][0, ft.O_PB], ga, A["OUT"][0, ft.O_GB]))
        if term or trunc:
            env.reset(seed=0)
    best_env = np.inf
    best_k = np.inf
    best_kb = np.inf
    best_ks = np.inf
    table = u._b.table
    fv = A["FV"][0].copy()
    tr = np.empty_like(A["TR"][0])
    ev = np.empty_like(A["EV"][0])
    sc = np.zeros(64)
    for _ in range(9):  # env and kernel passes alternate: load changes touch both
        env.reset(seed=0)
        t = time.perf_counter()
        for a in acts:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset(seed=0)
        best_env = min(best_env, (time.perf_counter() - t) / n_steps)
        ys = [r[0].copy() for r in rec]
        t = time.perf_counter()
        for y, (_, sa, sb, pa, pb, ga, gb) in zip(ys, rec):
            kn.advance(y, fv, sa, sb, pa, pb, ga, gb, kn.SMOOTH_LAG, cfg.t_smooth, cfg.tau,
                       cfg.n_steps, cfg.rec_every, tr, ev, sc)
        best_k = min(best_k, (time.perf_counter() - t) / n_steps)
        # the same calls through the kernel's own batch entry point at N = 1
        # (arguments prebuilt outside the timed loop)
        out = np.zeros((1, 3), dtype=np.int64)
        TR, EV, SC, FV = tr[None].copy(), ev[None].copy(), sc[None].copy(), fv[None].copy()
        args = [(r[1][None], r[2][None], np.array([r[3]]), np.array([r[4]]), np.array([r[5]]),
                 np.array([r[6]]), float(r[6]), np.empty(48)) for r in rec]
        prev = numba.get_num_threads()
        numba.set_num_threads(1)  # one row: no worker threads
        for with_shape in (False, True):
            ys = [r[0].copy()[None] for r in rec]
            t = time.perf_counter()
            for y, (sa, sb, pa, pb, ga, gb, g, shb) in zip(ys, args):
                if with_shape:  # the aerodynamic coefficients at the new gap (the env's table)
                    shape_from_table(table.edges, table.coef, g, shb)
                kn.advance_batch(y, FV, sa, sb, pa, pb, ga, gb, kn.SMOOTH_LAG, cfg.t_smooth, cfg.tau,
                                 cfg.n_steps, cfg.rec_every, TR, EV, SC, out)
            dt = (time.perf_counter() - t) / n_steps
            if with_shape:
                best_ks = min(best_ks, dt)
            else:
                best_kb = min(best_kb, dt)
        numba.set_num_threads(prev)
    return {"env_step_us": best_env * 1e6, "kernel_us": best_k * 1e6, "ratio": best_env / best_k,
            "kernel_batch_us": best_kb * 1e6, "ratio_batch": best_env / best_kb,
            "kernel_shape_us": best_ks * 1e6, "ratio_shape": best_env / best_ks,
            "steps_per_s": 1.0 / best_env}


def time_passes(runs: dict, acts, repeats: int, chunk: int = 10) -> dict:
    """Best time of ``repeats`` passes over ``acts`` for each named (step, reset) pair.

    The contenders take turns every ``chunk`` steps within a pass, so a change
    of the machine's load (other jobs share it) touches every contender alike;
    of the passes, the fastest (least disturbed) counts."""
    best = {name: np.inf for name in runs}
    for _ in range(repeats):
        total = dict.fromkeys(runs, 0.0)
        for step_fn, reset_fn in runs.values():
            reset_fn()
            for a in acts[:3]:
                step_fn(a)
        for k0 in range(0, len(acts), chunk):
            for name, (step_fn, _) in runs.items():
                t = time.perf_counter()
                for a in acts[k0:k0 + chunk]:
                    step_fn(a)
                total[name] += time.perf_counter() - t
        for name in runs:
            best[name] = min(best[name], total[name])
    return best


def time_loop(step_fn, reset_fn, acts, repeats: int = 3) -> float:
    return time_passes({"x": (step_fn, reset_fn)}, acts, repeats)["x"]


def bench_vector(ns, n_steps: int, repeats: int) -> list[dict]:
    rows = []
    for n in ns:
        acts = actions(n_steps, n)
        venv = gym.make_vec(ENV_ID, num_envs=n)
        assert type(venv.unwrapped).__name__ == "HoldPitchVectorEnv"
        singles = [gym.make(ENV_ID) for _ in range(n)]

        def loop_step(a, singles=singles):
            for e, ai in zip(singles, a):
                _, _, te, tr, _ = e.step(ai)
                if te or tr:
                    e.reset()

        def loop_reset(singles=singles):
            for i, e in enumerate(singles):
                e.reset(seed=i)

        sync = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="sync")
        t = time_passes({"native": (venv.step, lambda v=venv: v.reset(seed=0)),
                         "loop": (loop_step, loop_reset),
                         "sync": (sync.step, lambda s=sync: s.reset(seed=0))}, acts, repeats)
        t_vec, t_loop, t_sync = t["native"], t["loop"], t["sync"]
        per = lambda t, n=n: t / (n_steps * n) * 1e6  # noqa: E731
        rows.append({"N": n, "native_us_per_fold": per(t_vec), "loop_us_per_fold": per(t_loop),
                     "sync_us_per_fold": per(t_sync), "speedup_vs_loop": t_loop / t_vec,
                     "speedup_vs_sync": t_sync / t_vec,
                     "native_fold_steps_per_s": n * n_steps / t_vec})
        venv.close()
        sync.close()
    return rows


def bench_pendulum(n_steps: int) -> float:
    env = gym.make("Pendulum-v1")
    a = np.zeros(1, dtype=np.float32)

    def step(_):
        _, _, te, tr, _ = env.step(a)
        if te or tr:
            env.reset()

    return time_loop(step, lambda: env.reset(seed=0), range(n_steps)) / n_steps * 1e6


COLD = """
import time; t0 = time.perf_counter()
import gymnasium as gym, numpy as np, vf_gym
t1 = time.perf_counter()
env = gym.make("vf_gym/HoldPitch-v0"); env.reset(seed=0); env.step(np.zeros(2, np.float32))
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def bench_cold() -> tuple[float, float]:
    subprocess.run([sys.executable, "-c", COLD], check=True, capture_output=True)  # warm the cache
    out = subprocess.run([sys.executable, "-c", COLD], check=True, capture_output=True, text=True)
    a, b = (float(x) for x in out.stdout.split())
    return a, b


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer steps (for a smoke run)")
    args = ap.parse_args()
    # inside one episode (250 steps): a reset's pre-roll is not a step
    n_single = 100 if args.quick else 240
    n_vec = 10 if args.quick else 200
    print(f"NUMBA_NUM_THREADS={os.environ['NUMBA_NUM_THREADS']}, cores={os.cpu_count()}")
    s = bench_single(n_single)
    print(f"single env: {s['env_step_us']:.1f} us/step ({s['steps_per_s']:.0f} steps/s, "
          f"{s['steps_per_s'] * 0.02:.1f}x real time); bare kernel {s['kernel_us']:.1f} us; "
          f"ratio {s['ratio']:.3f} (target <= 1.3)")
    print(f"  vs kernel.advance_batch at N=1 (the faster, prange'd build of the same kernel): "
          f"{s['kernel_batch_us']:.1f} us; ratio {s['ratio_batch']:.3f}")
    print(f"  vs that plus the shape coefficients at each new gap (aero.shape_from_table): "
          f"{s['kernel_shape_us']:.1f} us; ratio {s['ratio_shape']:.3f}")
    pend = bench_pendulum(2000)
    print(f"Pendulum-v1: {pend:.1f} us/step; HoldPitch single step = {s['env_step_us'] / pend:.1f}x Pendulum")
    for r in bench_vector((1, 8, 64, 256), n_vec, 3 if args.quick else 5):
        print(f"N={r['N']:4d}: native {r['native_us_per_fold']:7.1f} us/fold-step "
              f"({r['native_fold_steps_per_s']:.0f} fold-steps/s), loop {r['loop_us_per_fold']:7.1f}, "
              f"sync {r['sync_us_per_fold']:7.1f}; speed-up vs loop {r['speedup_vs_loop']:.2f}x, "
              f"vs sync {r['speedup_vs_sync']:.2f}x")
    imp, first = bench_cold()
    print(f"cold start (warm numba cache): import {imp:.2f} s, make+reset+first step {first:.2f} s")


if __name__ == "__main__":
    main()
