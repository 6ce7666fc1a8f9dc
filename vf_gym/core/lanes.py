"""The integrator of :mod:`vf_gym.core.kernel` over W folds in lockstep, vectorised across folds.

:func:`advance_lanes` advances up to :data:`W` folds by the same number of
RK4 sub-steps and gives, fold by fold, exactly the numbers of
:func:`vf_gym.core.kernel.advance` (bit for bit: tests/test_kernel_lanes.py), but
the common work of a sub-step runs as one loop over the W folds that LLVM
compiles to SIMD instructions (AVX2: 4 folds per instruction): about half the
time per fold of the scalar kernel on one thread (benchmarks/bench_kernel.py).

How the result stays bit-identical:

* the vector loop evaluates Eq. 27 by the very functions the scalar kernel
  calls (:mod:`vf_gym.core.rhs`, inlined): in *both* force laws (open,
  Eqs. 11–13; contact, Eq. 21), selecting each fold's mode, or in the open
  law alone when no live fold is in contact.  IEEE arithmetic is lane-wise
  exact; there is no fast-math and no FMA contraction.  (The contact law
  multiplies by 1/a2 and 1/(2l), so that here the reciprocals are computed
  once per sub-step instead of once per stage.)
* everything a fold does rarely — a located switch (closing, opening), a
  cycle marker, a failure — is flagged by the vector loop and finished in a
  scalar pass that calls the scalar kernel's own functions
  (:func:`vf_gym.core.kernel._switching_step`, :func:`vf_gym.core.kernel._cycle_marker`)
  with the fold's coefficients.  Trace rows are written by the vector loop
  into the workspace (the probe pressure by a second, small vector loop,
  only where a row is recorded) and copied out per fold at the end of the call.

Why one flat workspace: LLVM vectorises the loop only if it can prove that
its stores do not alias its loads.  All per-fold inputs, intermediate values
and outputs live in one float64 vector ``L`` at ``L[row * W + j]`` (fold j)
with W a compile-time constant, so every access is a constant offset from one
base pointer and no runtime alias checks are needed.  ``error_model="numpy"``
removes numba's division-by-zero branches, which would also stop the
vectoriser (a zero divisor cannot occur on a live fold; an unused or dead
fold's lane computes on a copy that is never read).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vf_gym.core import kernel as kn
from vf_gym.core.layout import (
    F_B,
    F_K,
    F_L,
    F_L1,
    F_M,
    F_MINV,
    FATAL,
    IFHMAX,
    IMODE,
    ISMAX,
    ITIME,
    IV1,
    IV2,
    IZ1,
    IZ2,
    NF,
    NROWS,
    NSHAPE,
    NTRACE,
    R_A1,
    R_A2,
    R_ALIVE,
    R_ATTN,
    R_FHMAX,
    R_FOLD,
    R_GA,
    R_GB,
    R_H0,
    R_MODE,
    R_NV1,
    R_NV2,
    R_NZ1,
    R_NZ2,
    R_P,
    R_PA,
    R_PB,
    R_SH,
    R_SHA,
    R_SHB,
    R_SMAX,
    R_SWITCH,
    R_T0,
    R_TRACE,
    R_U0,
    R_V1,
    R_V2,
    R_XM,
    R_Z1,
    R_Z2,
    SH_INT1,
    SH_INT2,
    SH_K15,
    SH_K16,
    SH_PROBE,
    SMOOTH_HOLD,
    ST_NONFINITE,
    ST_V1_BOUND,
    TR_MODE,
    TR_P,
    TR_V1,
    TR_V2,
    TR_Z1,
    TR_Z2,
    F_a1,
    F_a2,
    F_aL,
    F_amax,
    F_bH,
    F_h,
    F_kH,
    F_l,
    F_rho,
    F_v1max,
    F_xp,
)
from vf_gym.core.rhs import (
    LAW_EITHER,
    LAW_OPEN,
    first_stage,
    gap_delta,
    lerp,
    mass_inverse,
    probe_pressure,
    rk4_step,
    switched,
    write_trace,
)
from vf_gym.model.aero import inlet_velocity

#: folds per lockstep block (a compile-time constant of the vector loop): one
#: AVX2 vector.  Measured against 8 (benchmarks/bench_kernel.py, one thread):
#: 2.2-2.5x the scalar kernel against 1.7-2.0x; fewer lanes per block are more
#: often all open (the cheaper loop), and N folds make more blocks to share
#: among threads.
W = 4


@njit(cache=True, inline="always")
def _at(L, r, j):
    return L[r * W + j]


@njit(cache=True, inline="always")
def _row14(L, r, j):
    """Rows r..r+13 of lane j (the terms of a block of shape coefficients)."""
    o = r * W + j
    return (
        L[o],
        L[o + W],
        L[o + 2 * W],
        L[o + 3 * W],
        L[o + 4 * W],
        L[o + 5 * W],
        L[o + 6 * W],
        L[o + 7 * W],
        L[o + 8 * W],
        L[o + 9 * W],
        L[o + 10 * W],
        L[o + 11 * W],
        L[o + 12 * W],
        L[o + 13 * W],
    )


@njit(cache=True, error_model="numpy")
def _blend_shapes(L, s):
    """Rows R_SH = the shape coefficients of every lane blended for the sub-step
    (kernel.advance's blend, :func:`vf_gym.core.rhs.lerp`)."""
    for r in range(NSHAPE * W):
        L[R_SH * W + r] = lerp(L[R_SHA * W + r], L[R_SHB * W + r], s)


@njit(cache=True, inline="always")
def _coefficients(L, j):
    """The coefficient tuple of :mod:`vf_gym.core.rhs` of lane j from its blended
    rows (what kernel.advance holds for the fold: the same values)."""
    f = R_FOLD * W + j  # row r of the fold vector at f + r * W
    sh = R_SH
    rho = L[f + F_rho * W]
    mo = mass_inverse(
        (L[f + F_M * W], L[f + (F_M + 1) * W], L[f + (F_M + 2) * W], L[f + (F_M + 3) * W]),
        rho,
        L[(sh + SH_INT1 + SH_K15) * W + j],
        L[(sh + SH_INT1 + SH_K16) * W + j],
        L[(sh + SH_INT2 + SH_K15) * W + j],
        L[(sh + SH_INT2 + SH_K16) * W + j],
    )
    G = (
        L[f + F_a1 * W],
        L[f + F_a2 * W],
        L[f + F_L * W],
        L[f + F_L1 * W],
        L[f + F_l * W],
        L[f + F_h * W],
        L[f + F_kH * W],
        L[f + F_bH * W],
    )
    B = (L[f + F_B * W], L[f + (F_B + 1) * W], L[f + (F_B + 2) * W], L[f + (F_B + 3) * W])
    K = (L[f + F_K * W], L[f + (F_K + 1) * W], L[f + (F_K + 2) * W], L[f + (F_K + 3) * W])
    MI = (L[f + F_MINV * W], L[f + (F_MINV + 1) * W], L[f + (F_MINV + 2) * W], L[f + (F_MINV + 3) * W])
    return (B, K, MI, mo, rho, G, _row14(L, sh + SH_INT1, j), _row14(L, sh + SH_INT2, j))


@njit(cache=True, inline="always")
def _lockstep_body(L, k, s, tau, mixed):
    """Sub-step k of all W lanes in their current modes: the vectorised loop.

    Per lane: the coefficients (blended beforehand by :func:`_blend_shapes`),
    the effective mass inverse, P, U0, H0, the first RK4 stage, the trace row
    of the start state (all but the probe pressure, which
    :func:`_lockstep_probe` adds where a row is recorded), the running
    maxima, the other three stages, the switch test on δ, the cycle-marker,
    finiteness and rotation tests, all by the functions of
    :mod:`vf_gym.core.rhs` that kernel.advance calls.  A lane none of which
    fires is committed here; the others are flagged (R_ATTN) for the scalar
    pass.  ``mixed`` false means every lane is open: the contact law is not
    evaluated.  It is a compile-time constant of the two ``_lockstep_*``
    entry points, so each is one branch-free vector loop.
    """
    # np.int64, np.bool_: not literals, so that the functions of vf_gym.core.rhs compile once for
    # both lockstep loops and the scalar kernel (LLVM still folds the constant law after inlining)
    law = np.int64(LAW_EITHER if mixed else LAW_OPEN)
    fb = R_FOLD
    for j in range(W):
        c = _coefficients(L, j)
        V1 = L[R_V1 * W + j]
        V2 = L[R_V2 * W + j]
        Z1 = L[R_Z1 * W + j]
        Z2 = L[R_Z2 * W + j]
        m = np.bool_(L[R_MODE * W + j] > 0.5) if mixed else np.bool_(False)
        P = lerp(L[R_PA * W + j], L[R_PB * W + j], s)
        H0 = L[(fb + F_amax) * W + j] + lerp(L[R_GA * W + j], L[R_GB * W + j], s)
        U0 = inlet_velocity(P, H0, L[(fb + F_aL) * W + j], c[4])
        L[R_P * W + j] = P
        L[R_U0 * W + j] = U0
        L[R_H0 * W + j] = H0
        A1, A2, S, FH, _d, xm = first_stage(V1, V2, Z1, Z2, law, m, c, U0, P, H0)
        L[R_A1 * W + j] = A1
        L[R_A2 * W + j] = A2
        L[R_XM * W + j] = xm
        t = L[R_T0 * W + j] + k * tau
        write_trace(L, R_TRACE * W + j, W, t, V1, V2, Z1, Z2, S, 0.0, FH, 1.0 if m else 0.0)
        alive = L[R_ALIVE * W + j] > 0.5
        smax = L[R_SMAX * W + j]
        L[R_SMAX * W + j] = S if (S > smax) & alive else smax
        fhmax = L[R_FHMAX * W + j]
        L[R_FHMAX * W + j] = FH if (FH > fhmax) & alive else fhmax
        nV1, nV2, nZ1, nZ2 = rk4_step(V1, V2, Z1, Z2, A1, A2, tau, law, m, c, U0, P, H0)
        L[R_NV1 * W + j] = nV1
        L[R_NV2 * W + j] = nV2
        L[R_NZ1 * W + j] = nZ1
        L[R_NZ2 * W + j] = nZ2
        # the tests of kernel.advance at the new state
        sw = switched(m, gap_delta(nV1, nV2, c[5], H0)[0])
        marker = (Z2 > 0.0) & (nZ2 <= 0.0)
        finite = (abs(nV1) < math.inf) & (abs(nV2) < math.inf) & (abs(nZ1) < math.inf) & (abs(nZ2) < math.inf)
        bound = abs(nV1) > L[(fb + F_v1max) * W + j]
        attn = sw | marker | (not finite) | bound
        L[R_SWITCH * W + j] = 1.0 if sw else 0.0
        L[R_ATTN * W + j] = 1.0 if attn else 0.0
        commit = (not attn) & alive
        L[R_V1 * W + j] = nV1 if commit else V1
        L[R_V2 * W + j] = nV2 if commit else V2
        L[R_Z1 * W + j] = nZ1 if commit else Z1
        L[R_Z2 * W + j] = nZ2 if commit else Z2


@njit(cache=True, error_model="numpy")
def _lockstep_mixed(L, k, s, tau):
    _lockstep_body(L, k, s, tau, True)


@njit(cache=True, error_model="numpy")
def _lockstep_open(L, k, s, tau):
    _lockstep_body(L, k, s, tau, False)


@njit(cache=True, error_model="numpy")
def _lockstep_probe(L):
    """The probe pressure of the trace row the last lockstep wrote, for every lane
    (:func:`vf_gym.core.rhs.probe_pressure` of the start state, from the rows it stored)."""
    tb = R_TRACE
    fb = R_FOLD
    sh = R_SH + SH_PROBE
    for j in range(W):
        kp = _row14(L, sh, j) + (L[(sh + SH_K15) * W + j], L[(sh + SH_K16) * W + j])
        L[(tb + TR_P) * W + j] = probe_pressure(
            L[(tb + TR_V1) * W + j],
            L[(tb + TR_V2) * W + j],
            L[(tb + TR_Z1) * W + j],
            L[(tb + TR_Z2) * W + j],
            L[R_A1 * W + j],
            L[R_A2 * W + j],
            np.int64(LAW_EITHER),
            L[(tb + TR_MODE) * W + j] > 0.5,
            L[(fb + F_rho) * W + j],
            kp,
            L[R_U0 * W + j],
            L[R_P * W + j],
            L[R_XM * W + j],
            L[(fb + F_xp) * W + j],
        )


@njit(cache=True)
def _finish(L, j, i, k, tau, t0, FV, EV, status, nev):
    """The scalar end of a flagged sub-step of lane j (fold i), as in kernel.advance.

    Returns (alive, time at which the lane stopped if it did not survive)."""
    fold = FV[i]
    events = EV[i]
    V1 = _at(L, R_V1, j)
    V2 = _at(L, R_V2, j)
    Z1 = _at(L, R_Z1, j)
    Z2 = _at(L, R_Z2, j)
    mode = int(_at(L, R_MODE, j))
    A1 = _at(L, R_A1, j)
    A2 = _at(L, R_A2, j)
    nV1 = _at(L, R_NV1, j)
    nV2 = _at(L, R_NV2, j)
    nZ1 = _at(L, R_NZ1, j)
    nZ2 = _at(L, R_NZ2, j)
    t = t0 + k * tau
    c = _coefficients(L, j)  # the fold's coefficients as the scalar kernel holds them
    U0 = _at(L, R_U0, j)
    P = _at(L, R_P, j)
    H0 = _at(L, R_H0, j)
    if _at(L, R_SWITCH, j) > 0.5:
        nV1, nV2, nZ1, nZ2, mode, ne, st = kn._switching_step(
            A1, A2, V1, V2, Z1, Z2, mode, tau, t, c, U0, P, H0, events, nev[j], status[j], nV1, nV2, nZ1, nZ2
        )
        nev[j] = ne
        status[j] = st
        if st & FATAL:
            return False, t
    if Z2 > 0.0 and nZ2 <= 0.0:
        tm = kn._cycle_marker(Z2, A2, nV1, nV2, nZ1, nZ2, mode, tau, t, c, U0, P, H0)
        nev[j], status[j] = kn.record_cycle(
            events, nev[j], status[j], tm, _at(L, R_SMAX, j), _at(L, R_FHMAX, j)
        )
        L[R_SMAX * W + j] = 0.0
        L[R_FHMAX * W + j] = 0.0
    if not (math.isfinite(nV1) and math.isfinite(nV2) and math.isfinite(nZ1) and math.isfinite(nZ2)):
        status[j] |= ST_NONFINITE
        return False, t
    L[R_V1 * W + j] = nV1
    L[R_V2 * W + j] = nV2
    L[R_Z1 * W + j] = nZ1
    L[R_Z2 * W + j] = nZ2
    L[R_MODE * W + j] = float(mode)
    if abs(nV1) > fold[F_v1max]:
        status[j] |= ST_V1_BOUND
        return False, t0 + (k + 1) * tau
    return True, 0.0


@njit(cache=True)
def advance_lanes(
    rows,
    Y,
    FV,
    SHA,
    SHB,
    p_a,
    p_b,
    g_a,
    g_b,
    smooth_kind,
    t_smooth,
    tau,
    n_steps,
    rec_every,
    stab,
    TR,
    EV,
    out,
):
    """:func:`vf_gym.core.kernel.advance` of the folds ``rows`` (W row indices; −1 = unused lane).

    Per fold i = rows[j] the arguments are row i of Y, FV, SHA, SHB, p_a, p_b,
    g_a, g_b, TR and EV; ``stab[k]`` must be
    ``kernel.smooth_fraction((k + 0.5) tau, smooth_kind, t_smooth, n_steps tau)``
    (computed once per control step for all blocks).  ``out[i] = (status,
    rows recorded, events recorded)``.  The workspace is allocated once per
    call, nothing inside the sub-step loop.
    """
    L = np.zeros(NROWS * W)
    status = np.zeros(W, dtype=np.int64)
    nrec = np.zeros(W, dtype=np.int64)
    nev = np.zeros(W, dtype=np.int64)
    t_stop = np.zeros(W)
    first = -1
    for j in range(W):
        if rows[j] >= 0:
            first = rows[j]
            break
    if first < 0:
        return
    n_alive = 0
    for j in range(W):
        i = rows[j] if rows[j] >= 0 else first  # an unused lane computes on a copy, never read
        y = Y[i]
        L[R_V1 * W + j] = y[IV1]
        L[R_V2 * W + j] = y[IV2]
        L[R_Z1 * W + j] = y[IZ1]
        L[R_Z2 * W + j] = y[IZ2]
        L[R_MODE * W + j] = float(int(y[IMODE]))
        L[R_SMAX * W + j] = y[ISMAX]
        L[R_FHMAX * W + j] = y[IFHMAX]
        L[R_PA * W + j] = p_a[i]
        L[R_PB * W + j] = p_b[i]
        L[R_GA * W + j] = g_a[i]
        L[R_GB * W + j] = g_b[i]
        L[R_ALIVE * W + j] = 1.0 if rows[j] >= 0 else 0.0
        n_alive += 1 if rows[j] >= 0 else 0
        for c in range(NF):
            L[(R_FOLD + c) * W + j] = FV[i, c]
        # kernel.advance blends only when the gap moves, else it uses shape_b,
        # which a blend of shape_b with itself reproduces exactly
        blend = smooth_kind != SMOOTH_HOLD and g_a[i] != g_b[i]
        for c in range(NSHAPE):
            L[(R_SHB + c) * W + j] = SHB[i, c]
            L[(R_SHA + c) * W + j] = SHA[i, c] if blend else SHB[i, c]
        L[R_T0 * W + j] = y[ITIME]
    # trace buffer: [record][column][lane]
    n_cap = 0
    if rec_every > 0:
        n_cap = min(TR.shape[1], (n_steps + rec_every - 1) // rec_every)
    TB = np.empty(n_cap * NTRACE * W)
    n_rec = 0
    for k in range(n_steps):
        record = rec_every > 0 and k % rec_every == 0 and n_rec < n_cap
        mixed = False
        for j in range(W):
            if L[R_MODE * W + j] > 0.5 and L[R_ALIVE * W + j] > 0.5:
                mixed = True
        _blend_shapes(L, stab[k])
        if mixed:
            _lockstep_mixed(L, k, stab[k], tau)
        else:
            _lockstep_open(L, k, stab[k], tau)
        if record:
            _lockstep_probe(L)
            o = n_rec * NTRACE * W
            for c in range(NTRACE * W):
                TB[o + c] = L[R_TRACE * W + c]
            n_rec += 1
        for j in range(W):
            if _at(L, R_ATTN, j) > 0.5 and _at(L, R_ALIVE, j) > 0.5:
                ok, ts = _finish(L, j, rows[j], k, tau, _at(L, R_T0, j), FV, EV, status, nev)
                if not ok:
                    L[R_ALIVE * W + j] = 0.0
                    t_stop[j] = ts
                    nrec[j] = n_rec
                    n_alive -= 1
        if n_alive == 0:
            break
    for j in range(W):
        i = rows[j]
        if i < 0:
            continue
        y = Y[i]
        y[IV1] = _at(L, R_V1, j)
        y[IV2] = _at(L, R_V2, j)
        y[IZ1] = _at(L, R_Z1, j)
        y[IZ2] = _at(L, R_Z2, j)
        y[IMODE] = _at(L, R_MODE, j)
        y[ITIME] = t_stop[j] if status[j] & FATAL else _at(L, R_T0, j) + n_steps * tau
        if not status[j] & FATAL:
            nrec[j] = n_rec
        for r in range(nrec[j]):
            for c in range(NTRACE):
                TR[i, r, c] = TB[(r * NTRACE + c) * W + j]
        y[ISMAX] = _at(L, R_SMAX, j)
        y[IFHMAX] = _at(L, R_FHMAX, j)
        out[i, 0] = status[j]
        out[i, 1] = nrec[j]
        out[i, 2] = nev[j]
