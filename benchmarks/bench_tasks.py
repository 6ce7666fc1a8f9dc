"""Per-step cost of every registered task's env against HoldPitch-v0, measured in the same process.

Run:  NUMBA_NUM_THREADS=2 .venv/bin/python benchmarks/bench_tasks.py [--quick] [--envs ID,ID]

For each id (default: every id of ``vf_gym.envs.ENV_IDS``) and for ``vf_gym/HoldPitch-v0``, the single
env (``gym.make``, with its wrappers) and the native vector env at N = 64 (on one thread: the ratio, not
the parallel speed-up) replay the same pressure and gap actions as ``benchmarks/bench_env.py`` (a slow
random walk in the phonating part of the box); an env with the tension action holds it at tension 1
(action -0.75), so that every env integrates the same fold and the ratio is the cost of the task itself
(its target process, features and reward).  The contenders take turns chunk by chunk and each chunk
counts with its fastest time over the passes (``bench_env.time_passes``).
Target (issue 10): a new task's step costs at most 1.1x HoldPitch-v0's.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "2")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import vf_gym  # noqa: E402,F401
from vf_gym.envs import ENV_IDS  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_env import actions, time_passes  # noqa: E402

BASE = "vf_gym/HoldPitch-v0"
#: the tension action at tension 1 over the default range (0.8, 2.4)
TENSION_AT_1 = -0.75


def with_tension(env_id: str, acts: np.ndarray) -> np.ndarray:
    """The pressure and gap actions, plus the tension action at tension 1 for an env that has it."""
    if not gym.spec(env_id).kwargs.get("tension", False):
        return acts
    return np.concatenate([acts, np.full(acts.shape[:-1] + (1,), TENSION_AT_1, dtype=np.float32)], axis=-1)


def bench(ids, n_single: int, n_vec: int, repeats: int) -> dict:
    out = {}
    for env_id in ids:
        runs = {}
        for key in (BASE, env_id):
            env = gym.make(key)
            acts = with_tension(key, actions(n_single, 1)[:, 0])

            def step(a, env=env):
                _, _, te, tr, _ = env.step(a)
                if te or tr:
                    env.reset(seed=0)

            runs[key] = (step, lambda env=env: env.reset(seed=0), acts)
        # the two envs take different action widths: time each with its own actions, interleaved
        t = time_passes(
            {k: (lambda i, s=s, a=a: s(a[i]), r) for k, (s, r, a) in runs.items()}, range(n_single), repeats
        )
        single = t[env_id] / t[BASE]
        vruns = {}
        for key in (BASE, env_id):
            venv = gym.make_vec(key, num_envs=64, num_threads=1)
            acts = with_tension(key, actions(n_vec, 64))
            vruns[key] = (lambda i, v=venv, a=acts: v.step(a[i]), lambda v=venv: v.reset(seed=0))
        tv = time_passes(vruns, range(n_vec), repeats)
        out[env_id] = {
            "single_us": t[env_id] / n_single * 1e6,
            "single_base_us": t[BASE] / n_single * 1e6,
            "single_ratio": single,
            "vector_us_per_fold": tv[env_id] / (n_vec * 64) * 1e6,
            "vector_base_us_per_fold": tv[BASE] / (n_vec * 64) * 1e6,
            "vector_ratio": tv[env_id] / tv[BASE],
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer steps (for a smoke run)")
    ap.add_argument("--envs", default=None, help="comma-separated ids (default: every registered id)")
    args = ap.parse_args()
    ids = [e for e in (args.envs.split(",") if args.envs else ENV_IDS) if e != BASE]
    bad = [e for e in ids if e not in ENV_IDS]
    if bad:
        ap.exit(2, f"bench_tasks.py: error: envs {bad} are not registered; expected among {list(ENV_IDS)}\n")
    n_single, n_vec, repeats = (60, 10, 3) if args.quick else (240, 60, 7)
    print(f"NUMBA_NUM_THREADS={os.environ['NUMBA_NUM_THREADS']}, cores={os.cpu_count()}; base {BASE}")
    for env_id, r in bench(ids, n_single, n_vec, repeats).items():
        print(
            f"{env_id}: single {r['single_us']:.1f} us/step vs {r['single_base_us']:.1f} "
            f"= {r['single_ratio']:.3f}x; vector N=64 {r['vector_us_per_fold']:.1f} us/fold-step vs "
            f"{r['vector_base_us_per_fold']:.1f} = {r['vector_ratio']:.3f}x (target <= 1.1x)"
        )


if __name__ == "__main__":
    main()
