"""Kernel speed on the Fig. 6 case (U0 = 1.6 m/s, g = 0.2 mm, 100/105 Hz).

Prints ns per RK4 step and simulated seconds per wall second at the paper's
τ = 20 µs and at the default τ, against a baseline measured in the same run:
the plain-NumPy reference right-hand side (vf_gym.reference) in an RK4 loop.
Also prints what a change of operating point costs: a new pressure only
rescales the coefficients inside the kernel (free), a new gap needs the 48
shape coefficients (timed here) — compared with one 20 ms control step.

    python benchmarks/bench_kernel.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from vf_gym import FoldParams, simulate
from vf_gym.aero import shape_vector
from vf_gym.reference import rhs
from vf_gym.simulate import DEFAULT_TAU


def best_of(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def numpy_reference_ns_per_step(fold, u0, p, n=400, tau=20e-6):
    y = np.array([0.0, 1e-4, 0.0, 0.0])

    def f(y):
        r = rhs(fold, y, 0, u0, p)
        return np.r_[y[2:], r["Vdd"]]

    t = time.perf_counter()
    for _ in range(n):  # open-glottis RK4 (the baseline ignores the contact switch)
        k1 = f(y)
        k2 = f(y + 0.5 * tau * k1)
        k3 = f(y + 0.5 * tau * k2)
        k4 = f(y + tau * k3)
        y = y + tau / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return (time.perf_counter() - t) / n * 1e9


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per timing (default 5)")
    a = ap.parse_args()
    fold = FoldParams(g=0.2e-3)
    simulate(fold, u0=1.6, duration=0.01)  # compile / load the numba cache
    base = numpy_reference_ns_per_step(fold, 1.6, 379.3)
    print(f"baseline: NumPy reference RK4, {base:,.0f} ns/step")
    print(f"{'tau (us)':>9} {'ns/step':>9} {'sim s / wall s':>15} {'x NumPy':>9}")
    for tau in (20e-6, DEFAULT_TAU):
        n = a.seconds / tau
        wall = best_of(lambda tau=tau: simulate(fold, u0=1.6, duration=a.seconds, tau=tau, record_every=1000))
        ns = wall / n * 1e9
        print(f"{tau * 1e6:9.0f} {ns:9.1f} {a.seconds / wall:15.1f} {base / ns:9.0f}"
              + ("   (default)" if tau == DEFAULT_TAU else "   (paper)"))
    # cost of a new operating point
    gaps = np.linspace(0.15e-3, 1.0e-3, 200)
    t = time.perf_counter()
    for g in gaps:
        shape_vector(fold, g)
    us = (time.perf_counter() - t) / len(gaps) * 1e6
    step = best_of(lambda: simulate(fold, u0=1.6, duration=0.02, record_every=1000), repeat=20)
    print(f"new gap: shape coefficients {us:.1f} us = {us * 1e-6 / step:.1%} of one 20 ms control step "
          f"({step * 1e6:.0f} us); new pressure: no recomputation (U0 powers in the kernel)")


if __name__ == "__main__":
    main()
