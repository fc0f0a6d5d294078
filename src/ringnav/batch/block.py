"""Blocks of members in lock-step: the vectorized source of the compiled kernel.

:func:`run_block` advances ``LANES`` members of the same kinds (reference,
sign mode, disturbance) together, sample by sample. Every per-member quantity
lives in a row of one ``(rows, LANES)`` work array and every step is a short
loop over the lanes with no branches and no library calls, so that LLVM (via
numba) turns it into SIMD instructions: the members of a block fill the vector
lanes and hide each other's latencies, where a lone member's time loop is one
long dependency chain. Each step calls the same model formulas as
:func:`ringnav.batch.scalar.run_member` (:mod:`ringnav.batch.closed_loop`,
:mod:`ringnav.metrics.stream`), so results agree with it and with the numpy
kernel to rounding. Plain Python; :mod:`ringnav.batch.kernel_numba` compiles
it with the scalar elementary functions inlined (``hypot`` is
``sqrt(x*x + y*y)`` here, which vectorizes).
"""

from __future__ import annotations

import math

import numpy as np

from ringnav.batch import layout as L
from ringnav.batch.closed_loop import NO_EXIT, control, healthy, rk4_disturbances, rk4_substep
from ringnav.controllers.law import SIGN_EXPLICIT, SIGN_IMPLICIT
from ringnav.core.elementary import atan2, sin, wrap
from ringnav.metrics import RING_TOLERANCE, TRANSIENT_WINDOW
from ringnav.metrics.stream import (
    NAN,
    finish_metrics,
    neumaier,
    peaks,
    ring_error,
    unwrap_correction,
)

#: Members per block: two AVX-512 registers of 8 doubles (four AVX2 ones) per row. Each
#: step of the sample is a chain of dependent operations; two registers per row give the
#: core two independent chains to interleave, which measured faster than 8 lanes
#: (latency-bound) and 32 (more spills) (benchmarks/RESULTS-batch.md).
LANES = 16

# Rows of the work array. Parameters first, then state, then metrics.
(
    MU, EPS, RHO, CX, CY, SGN, K1, K2, K3, KS, PHI, A1, A2, W1, W2, P1, P2, HOLD, TS, TL, TOL,
    X, Y, TH, SA, SB, V, OM, XR, YR, ALIVE,
    D1A, D2A, D1B, D2B, D1C, D2C,
    PK_V, PK_W, PK_E1, PK_E2, PK_E3, PK_POS, ULT_E1, ULT_S3,
    IAE_POS, C_POS, IAE_E3, C_E3, AE1, AE2, AE3, AS3, RERR,
    LAST_OUT, ANG_FIRST, ANG_PREV, CORR, DIED,
    FE1, FE2, FE3, FRERR,
    ROWS,
) = range(64)  # fmt: skip


def sample_lanes(Z, vdp, mode, dt):  # type: ignore[no-untyped-def]
    """One control sample of every lane: reference, errors (22) and law (26)-(27) into
    the rows ``V``, ``OM``, ``XR``, ``YR`` and the absolute errors of the metrics."""
    for i in range(LANES):
        # Governed, lane-changing or observed members run on the member kernel:
        # constant False lets the compiler drop those branches here.
        xr, yr, _, _, _, e1, e2, e3, v, om, _, _ = control(
            vdp, False, False, Z[X, i], Z[Y, i], Z[TH, i], Z[SA, i], Z[SB, i], Z[CX, i],
            Z[CY, i], Z[MU, i], Z[EPS, i], Z[RHO, i], 0.0, Z[SGN, i], 0.0, 0.0, Z[K1, i],
            Z[K2, i], Z[K3, i], Z[KS, i], mode, Z[PHI, i], dt, False, 0.0, 0.0, 0.0, NO_EXIT,
        )  # fmt: skip
        Z[V, i] = v
        Z[OM, i] = om
        Z[XR, i] = xr
        Z[YR, i] = yr
        Z[AE1, i] = abs(e1)
        Z[AE2, i] = abs(e2)
        Z[AE3, i] = abs(e3)
        Z[AS3, i] = abs(sin(e3))


def run_block(P, Q0, S0, table, idx, nb, tstart, tlen, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Simulate members ``idx[:nb]`` (``idx`` has ``LANES`` entries; extra lanes repeat one).

    All members of a block share ``REF_KIND`` (VdP or circle), ``SIGN_MODE`` and
    ``DIST_KIND``; none is governed, changes lanes, exits, is observed or has input limits
    (:func:`on_members`).
    """
    Z = np.empty((ROWS, LANES))
    first = idx[0]
    vdp = P[first, L.REF_KIND] != L.REF_CIRCLE
    mode = P[first, L.SIGN_MODE]
    dkind = P[first, L.DIST_KIND]
    h = dt / sub
    n_samples = n + 1
    tail = n_samples - max(2, n_samples // 10)
    half = n // 2
    for i in range(LANES):
        m = idx[i]
        for r, c in (
            (MU, L.MU), (EPS, L.EPS), (RHO, L.RHO), (CX, L.CX), (CY, L.CY), (SGN, L.DSIGN),
            (K1, L.K1), (K2, L.K2), (K3, L.K3), (KS, L.KS), (PHI, L.PHI), (A1, L.A1),
            (A2, L.A2), (W1, L.W1), (W2, L.W2), (P1, L.P1), (P2, L.P2), (HOLD, L.HOLD),
        ):  # fmt: skip
            Z[r, i] = P[m, c]
        Z[TS, i] = tstart[m]
        Z[TL, i] = tlen[m]
        Z[X, i] = Q0[m, 0]
        Z[Y, i] = Q0[m, 1]
        Z[TH, i] = Q0[m, 2]
        Z[SA, i] = S0[m, 0]
        Z[SB, i] = S0[m, 1]
    for i in range(LANES):
        Z[TOL, i] = RING_TOLERANCE * Z[RHO, i]
        Z[ALIVE, i] = 1.0
        for r in (PK_V, PK_W, PK_E1, PK_E2, PK_E3, PK_POS, ULT_E1, ULT_S3):
            Z[r, i] = -math.inf
        for r in (IAE_POS, C_POS, IAE_E3, C_E3, ANG_FIRST, ANG_PREV, CORR):
            Z[r, i] = 0.0
        Z[LAST_OUT, i] = -1.0
        for r in (DIED, FE1, FE2, FE3, FRERR):
            Z[r, i] = NAN
        for r in (D1A, D2A, D1B, D2B, D1C, D2C):
            Z[r, i] = 0.0

    for k in range(n + 1):
        t = k * dt
        # The sample, with the block's reference kind and sign mode as constants where
        # they are the common ones: the compiler then drops the other reference and
        # the other sign modes (each evaluated and selected in a generic copy).
        if vdp and mode == SIGN_EXPLICIT:
            sample_lanes(Z, True, SIGN_EXPLICIT, dt)
        elif vdp and mode == SIGN_IMPLICIT:
            sample_lanes(Z, True, SIGN_IMPLICIT, dt)
        elif vdp:
            sample_lanes(Z, True, mode, dt)
        else:
            sample_lanes(Z, False, mode, dt)
        for i in range(LANES):
            x = Z[X, i]
            y = Z[Y, i]
            ok = healthy(x, y, Z[TH, i], Z[V, i], Z[OM, i], Z[XR, i], Z[YR, i], radius, dt)
            was = Z[ALIVE, i] > 0.5
            dies = was & (not ok)
            al = was & ok
            Z[DIED, i] = t if dies else Z[DIED, i]
            Z[LAST_OUT, i] = n if dies else Z[LAST_OUT, i]
            Z[ALIVE, i] = 1.0 if al else 0.0
            pv, pw, p1, p2, p3, pp = peaks(
                Z[PK_V, i], Z[PK_W, i], Z[PK_E1, i], Z[PK_E2, i], Z[PK_E3, i], Z[PK_POS, i],
                Z[V, i], Z[OM, i], Z[AE1, i], Z[AE2, i], Z[AE3, i],
            )  # fmt: skip
            Z[PK_V, i] = pv if al else Z[PK_V, i]
            Z[PK_W, i] = pw if al else Z[PK_W, i]
            Z[PK_E1, i] = p1 if al else Z[PK_E1, i]
            Z[PK_E2, i] = p2 if al else Z[PK_E2, i]
            Z[PK_E3, i] = p3 if al else Z[PK_E3, i]
            Z[PK_POS, i] = pp if al else Z[PK_POS, i]
            rerr = ring_error(x, y, Z[CX, i], Z[CY, i], Z[RHO, i])
            Z[RERR, i] = rerr
            outside = al & (not (rerr < Z[TOL, i]))
            Z[LAST_OUT, i] = k if outside else Z[LAST_OUT, i]
        if k >= half:
            for i in range(LANES):
                al = Z[ALIVE, i] > 0.5
                Z[ULT_E1, i] = max(Z[ULT_E1, i], Z[AE1, i]) if al else Z[ULT_E1, i]
                Z[ULT_S3, i] = max(Z[ULT_S3, i], Z[AS3, i]) if al else Z[ULT_S3, i]
        if k == n:
            for i in range(LANES):
                al = Z[ALIVE, i] > 0.5
                Z[FE1, i] = Z[AE1, i] if al else NAN
                Z[FE2, i] = Z[AE2, i] if al else NAN
                Z[FE3, i] = Z[AE3, i] if al else NAN
                Z[FRERR, i] = Z[RERR, i] if al else NAN
        if t < TRANSIENT_WINDOW:
            for i in range(LANES):
                al = Z[ALIVE, i] > 0.5
                tot, comp = neumaier(Z[IAE_POS, i], Z[C_POS, i], Z[AE1, i] + Z[AE2, i])
                Z[IAE_POS, i] = tot if al else Z[IAE_POS, i]
                Z[C_POS, i] = comp if al else Z[C_POS, i]
                tot, comp = neumaier(Z[IAE_E3, i], Z[C_E3, i], Z[AE3, i])
                Z[IAE_E3, i] = tot if al else Z[IAE_E3, i]
                Z[C_E3, i] = comp if al else Z[C_E3, i]
        if k >= tail:
            first_tail = k == tail
            for i in range(LANES):
                al = Z[ALIVE, i] > 0.5
                ang = atan2(Z[Y, i] - Z[CY, i], Z[X, i] - Z[CX, i])
                corr = unwrap_correction(ang, Z[ANG_PREV, i], Z[CORR, i])
                Z[ANG_FIRST, i] = ang if al & first_tail else Z[ANG_FIRST, i]
                Z[CORR, i] = corr if al & (not first_tail) else Z[CORR, i]
                Z[ANG_PREV, i] = ang if al else Z[ANG_PREV, i]
        alive = 0
        for i in range(LANES):
            alive += Z[ALIVE, i] > 0.5
        if alive == 0 or k == n:
            break
        for j in range(sub):
            tau = t + j * h
            # Disturbance at the three distinct stage times (stages 2 and 3 share one);
            # a block without one keeps the zeros its rows start with.
            if dkind != L.DIST_NONE:
                for i in range(LANES):
                    d1a, d2a, d1b, d2b, d1c, d2c = rk4_disturbances(
                        tau, h, dkind, Z[A1, i], Z[A2, i], Z[W1, i], Z[W2, i], Z[P1, i], Z[P2, i],
                        Z[HOLD, i], table, Z[TS, i], Z[TL, i],
                    )  # fmt: skip
                    Z[D1A, i] = d1a
                    Z[D2A, i] = d2a
                    Z[D1B, i] = d1b
                    Z[D2B, i] = d2b
                    Z[D1C, i] = d1c
                    Z[D2C, i] = d2c
            # The four RK4 stages of robot and reference, lane by lane, in registers.
            for i in range(LANES):
                x = Z[X, i]
                y = Z[Y, i]
                th = Z[TH, i]
                sa = Z[SA, i]
                sb = Z[SB, i]
                nx, ny, nt, na, nb_ = rk4_substep(
                    x, y, th, sa, sb, Z[V, i], Z[OM, i], Z[D1A, i], Z[D2A, i], Z[D1B, i],
                    Z[D2B, i], Z[D1C, i], Z[D2C, i], h, vdp, False, Z[CX, i], Z[CY, i],
                    Z[MU, i], Z[EPS, i], Z[RHO, i], Z[RHO, i], Z[RHO, i], Z[SGN, i], 0.0, 0.0,
                )  # fmt: skip
                al = Z[ALIVE, i] > 0.5
                Z[X, i] = nx if al else x
                Z[Y, i] = ny if al else y
                Z[TH, i] = nt if al else th
                Z[SA, i] = na if al else sa
                Z[SB, i] = nb_ if al else sb
        # wrap is evaluated for every lane and then selected: a call under the condition
        # would be a branch per lane, which keeps the loop from vectorizing.
        for i in range(LANES):
            w = wrap(Z[TH, i])
            Z[TH, i] = w if Z[ALIVE, i] > 0.5 else Z[TH, i]
        if not vdp:
            for i in range(LANES):
                w = wrap(Z[SA, i])
                Z[SA, i] = w if Z[ALIVE, i] > 0.5 else Z[SA, i]

    for i in range(nb):
        m = idx[i]
        row = finish_metrics(
            (Z[PK_V, i], Z[PK_W, i], Z[PK_E1, i], Z[PK_E2, i], Z[PK_E3, i], Z[PK_POS, i]),
            (Z[ULT_E1, i], Z[ULT_S3, i]),
            (Z[IAE_POS, i], Z[C_POS, i], Z[IAE_E3, i], Z[C_E3, i]),
            (Z[FE1, i], Z[FE2, i], Z[FE3, i], Z[FRERR, i]),
            int(Z[LAST_OUT, i]),
            (Z[ANG_PREV, i] + Z[CORR, i]) - Z[ANG_FIRST, i],
            Z[DIED, i],
            n,
            dt,
        )
        for c in range(L.N_METRICS):
            M[m, c] = row[c]
        F[m, 0] = Z[X, i]
        F[m, 1] = Z[Y, i]
        F[m, 2] = Z[TH, i]
        F[m, 3] = Z[SA, i]
        F[m, 4] = Z[SB, i] if vdp else 0.0


def on_members(P, valid):  # type: ignore[no-untyped-def]
    """Valid members the block kernel leaves to the member kernel: the governed VdP
    reference, the lane changes, the ring exit, the observed implicit law and input
    limits (their branches would keep the block loop from vectorizing)."""
    kind = P[:, L.REF_KIND]
    special = (kind == L.REF_GOVERNED) | (kind == L.REF_LANES)
    special = special | (P[:, L.SIGN_MODE] == L.SIGN_OBSERVER)
    lim = (P[:, L.LIM_V] > 0) | (P[:, L.LIM_W] > 0) | (P[:, L.LIM_WHEEL] > 0)
    special = special | lim | (P[:, L.EXIT_ON] > 0.5)
    return valid & special


def block_plan(P, valid):  # type: ignore[no-untyped-def]
    """Group valid members by kind into blocks of ``LANES``: (idx (B, LANES), counts (B,)).

    ``valid`` should exclude :func:`on_members`."""
    keys = (P[:, L.REF_KIND] * 100 + P[:, L.SIGN_MODE] * 10 + P[:, L.DIST_KIND]).astype(np.int64)
    members = np.flatnonzero(valid)
    order = members[np.argsort(keys[members], kind="stable")]
    blocks = []
    counts = []
    start = 0
    while start < order.size:
        key = keys[order[start]]
        stop = start
        while stop < order.size and stop - start < LANES and keys[order[stop]] == key:
            stop += 1
        chunk = order[start:stop]
        pad = np.full(LANES, chunk[-1], dtype=np.int64)
        pad[: chunk.size] = chunk
        blocks.append(pad)
        counts.append(chunk.size)
        start = stop
    if not blocks:
        return np.zeros((0, LANES), dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.stack(blocks), np.asarray(counts, dtype=np.int64)


def run_blocks(P, Q0, S0, table, tstart, tlen, blocks, counts, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Every block; ``prange`` is bound to ``numba.prange`` when compiled."""
    for b in prange(blocks.shape[0]):
        block(P, Q0, S0, table, blocks[b], counts[b], tstart, tlen, n, dt, sub, radius, M, F)


def run_blocks_serial(P, Q0, S0, table, tstart, tlen, blocks, counts, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Every block on the calling thread.

    A separate function from :func:`run_blocks` because numba's disk cache keys
    entries by function and signature, not by the ``parallel`` flag.
    """
    for b in range(blocks.shape[0]):
        block(P, Q0, S0, table, blocks[b], counts[b], tstart, tlen, n, dt, sub, radius, M, F)


prange = range
block = run_block
