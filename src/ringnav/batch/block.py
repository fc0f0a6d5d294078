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

import numpy as np

from ringnav.batch import layout as L
from ringnav.batch.closed_loop import (
    NO_EXIT,
    NO_LANES,
    Disturbance,
    Law,
    Reference,
    Table,
    control,
    healthy,
    kind_args,
    kind_phase,
    rk4_disturbances,
    rk4_substep,
)
from ringnav.controllers.law import SIGN_EXPLICIT, SIGN_IMPLICIT
from ringnav.core.elementary import atan2, sin, wrap
from ringnav.metrics import RING_TOLERANCE, TRANSIENT_WINDOW
from ringnav.metrics.stream import (
    MetricsRing,
    MetricsState,
    finish_metrics,
    metrics_clock,
    metrics_every,
    metrics_half,
    metrics_init,
    metrics_last,
    metrics_tail,
    metrics_transient,
    ring_error,
)

#: Members per block: two AVX-512 registers of 8 doubles (four AVX2 ones) per row. Each
#: step of the sample is a chain of dependent operations; two registers per row give the
#: core two independent chains to interleave, which measured faster than 8 lanes
#: (latency-bound) and 32 (more spills) (benchmarks/RESULTS-batch.md).
LANES = 16

# Rows of the work array. Parameters first, then state, then from ``MET`` on the
# fields of the streamed metrics' state (:class:`ringnav.metrics.stream.MetricsState`).
(
    MU, EPS, RHO, CX, CY, SGN, K1, K2, K3, KS, PHI, A1, A2, W1, W2, P1, P2, HOLD, TS, TL, TOL,
    X, Y, TH, SA, SB, V, OM, XR, YR, E1, E2, E3, AS3, ALIVE,
    D1A, D2A, D1B, D2B, D1C, D2C, KA0, KA1, KA2, KA3,
    MET,
) = range(46)  # fmt: skip
ROWS = MET + len(MetricsState._fields)


def lane_metrics(Z, i):  # type: ignore[no-untyped-def]
    """The metrics state of lane ``i`` (rows ``MET`` on)."""
    return MetricsState(
        Z[MET, i], Z[MET + 1, i], Z[MET + 2, i], Z[MET + 3, i], Z[MET + 4, i], Z[MET + 5, i],
        Z[MET + 6, i], Z[MET + 7, i], Z[MET + 8, i], Z[MET + 9, i], Z[MET + 10, i],
        Z[MET + 11, i], Z[MET + 12, i], Z[MET + 13, i], Z[MET + 14, i], Z[MET + 15, i],
        Z[MET + 16, i], Z[MET + 17, i], Z[MET + 18, i], Z[MET + 19, i], Z[MET + 20, i],
    )  # fmt: skip


def store_metrics(Z, i, s):  # type: ignore[no-untyped-def]
    """Write the metrics state ``s`` of lane ``i`` into rows ``MET`` on."""
    Z[MET, i], Z[MET + 1, i], Z[MET + 2, i], Z[MET + 3, i] = s[0], s[1], s[2], s[3]
    Z[MET + 4, i], Z[MET + 5, i], Z[MET + 6, i], Z[MET + 7, i] = s[4], s[5], s[6], s[7]
    Z[MET + 8, i], Z[MET + 9, i], Z[MET + 10, i], Z[MET + 11, i] = s[8], s[9], s[10], s[11]
    Z[MET + 12, i], Z[MET + 13, i], Z[MET + 14, i] = s[12], s[13], s[14]
    Z[MET + 15, i], Z[MET + 16, i], Z[MET + 17, i] = s[15], s[16], s[17]
    Z[MET + 18, i], Z[MET + 19, i], Z[MET + 20, i] = s[18], s[19], s[20]


def lane_reference(Z, i, vdp):  # type: ignore[no-untyped-def]
    """The reference of lane ``i``: the VdP reference (neither governed nor changing
    lanes) or the circle (its registered formulas, their values in rows ``KA0`` on)."""
    return Reference(
        vdp, False, False, L.REF_CIRCLE, False if vdp else kind_phase(L.REF_CIRCLE), Z[CX, i],
        Z[CY, i], Z[MU, i], Z[EPS, i], Z[RHO, i], Z[SGN, i], 0.0, 0.0, NO_LANES,
        (Z[KA0, i], Z[KA1, i], Z[KA2, i], Z[KA3, i]),
    )  # fmt: skip


def sample_lanes(Z, vdp, mode, dt):  # type: ignore[no-untyped-def]
    """One control sample of every lane: reference, errors (22) and law (26)-(27) into
    the rows ``V``, ``OM``, ``XR``, ``YR`` and ``E1`` to ``E3``."""
    for i in range(LANES):
        # Governed, lane-changing or observed members run on the member kernel:
        # constant False lets the compiler drop those branches here.
        law = Law(Z[K1, i], Z[K2, i], Z[K3, i], Z[KS, i], mode, Z[PHI, i], False, 0.0)
        xr, yr, _, _, _, e1, e2, e3, v, om, _, _ = control(
            lane_reference(Z, i, vdp), law, (Z[X, i], Z[Y, i], Z[TH, i]), Z[SA, i], Z[SB, i],
            (Z[RHO, i], 0.0), dt, (0.0, 0.0), NO_EXIT,
        )  # fmt: skip
        Z[V, i] = v
        Z[OM, i] = om
        Z[XR, i] = xr
        Z[YR, i] = yr
        Z[E1, i] = e1
        Z[E2, i] = e2
        Z[E3, i] = e3
        Z[AS3, i] = abs(sin(e3))  # with the law's sin(e3): one argument reduction


def metrics_lanes(Z, k, clock, radius):  # type: ignore[no-untyped-def]
    """The health check of sample ``k`` into ``ALIVE`` and the streamed metrics into rows
    ``MET`` on, every lane: the parts of :func:`ringnav.metrics.stream.metrics_update`,
    each window's in its own loop so that no loop over the lanes branches."""
    for i in range(LANES):
        x = Z[X, i]
        y = Z[Y, i]
        v = Z[V, i]
        om = Z[OM, i]
        ok = healthy(x, y, Z[TH, i], v, om, Z[XR, i], Z[YR, i], radius, clock.dt)
        was = Z[ALIVE, i] > 0.5
        obs = (x, y, v, om, Z[E1, i], Z[E2, i], Z[E3, i])
        store_metrics(
            Z, i, metrics_every(lane_metrics(Z, i), was, ok, k, obs, lane_ring(Z, i), clock)
        )
        Z[ALIVE, i] = 1.0 if was & ok else 0.0
    if k >= clock.half:
        for i in range(LANES):
            live = Z[ALIVE, i] > 0.5
            store_metrics(Z, i, metrics_half(lane_metrics(Z, i), live, abs(Z[E1, i]), Z[AS3, i]))
    if k * clock.dt < TRANSIENT_WINDOW:
        for i in range(LANES):
            live = Z[ALIVE, i] > 0.5
            ae = (abs(Z[E1, i]), abs(Z[E2, i]), abs(Z[E3, i]))
            store_metrics(Z, i, metrics_transient(lane_metrics(Z, i), live, ae[0], ae[1], ae[2]))
    if k >= clock.tail:
        first = k == clock.tail
        for i in range(LANES):
            live = Z[ALIVE, i] > 0.5
            ang = atan2(Z[Y, i] - Z[CY, i], Z[X, i] - Z[CX, i])
            store_metrics(Z, i, metrics_tail(lane_metrics(Z, i), live, ang, first))
    if k == clock.n:
        for i in range(LANES):
            live = Z[ALIVE, i] > 0.5
            rerr = ring_error(Z[X, i], Z[Y, i], Z[CX, i], Z[CY, i], Z[RHO, i])
            final = (abs(Z[E1, i]), abs(Z[E2, i]), abs(Z[E3, i]), rerr)
            store_metrics(Z, i, metrics_last(lane_metrics(Z, i), live, final))


def lane_ring(Z, i):  # type: ignore[no-untyped-def]
    """The ring the metrics of lane ``i`` measure against."""
    return MetricsRing(Z[CX, i], Z[CY, i], Z[RHO, i], Z[TOL, i])


def load_block(Z, P, Q0, S0, idx, tabs):  # type: ignore[no-untyped-def]
    """The parameters and start states of members ``idx`` into the lanes of ``Z``, and
    the metrics' start state."""
    for i in range(LANES):
        m = idx[i]
        for r, c in (
            (MU, L.MU), (EPS, L.EPS), (RHO, L.RHO), (CX, L.CX), (CY, L.CY), (SGN, L.DSIGN),
            (K1, L.K1), (K2, L.K2), (K3, L.K3), (KS, L.KS), (PHI, L.PHI), (A1, L.A1),
            (A2, L.A2), (W1, L.W1), (W2, L.W2), (P1, L.P1), (P2, L.P2), (HOLD, L.HOLD),
        ):  # fmt: skip
            Z[r, i] = P[m, c]
        Z[TS, i] = tabs[1][m]
        Z[TL, i] = tabs[2][m]
        Z[X, i] = Q0[m, 0]
        Z[Y, i] = Q0[m, 1]
        Z[TH, i] = Q0[m, 2]
        Z[SA, i] = S0[m, 0]
        Z[SB, i] = S0[m, 1]
        Z[KA0, i], Z[KA1, i], Z[KA2, i], Z[KA3, i] = kind_args(P[m, L.REF_KIND], P[m])
    start = metrics_init(0.0)
    for i in range(LANES):
        Z[TOL, i] = RING_TOLERANCE * Z[RHO, i]
        Z[ALIVE, i] = 1.0
        store_metrics(Z, i, start)
        for r in (D1A, D2A, D1B, D2B, D1C, D2C):
            Z[r, i] = 0.0


def sample_block(Z, vdp, mode, k, clock, radius):  # type: ignore[no-untyped-def]
    """Sample ``k`` of every lane (:func:`sample_lanes`, :func:`metrics_lanes`), with the
    block's reference kind and sign mode as constants where they are the common ones:
    the compiler then drops the other reference and the other sign modes (each
    evaluated and selected in a generic copy)."""
    if vdp and mode == SIGN_EXPLICIT:
        sample_lanes(Z, True, SIGN_EXPLICIT, clock.dt)
    elif vdp and mode == SIGN_IMPLICIT:
        sample_lanes(Z, True, SIGN_IMPLICIT, clock.dt)
    elif vdp:
        sample_lanes(Z, True, mode, clock.dt)
    else:
        sample_lanes(Z, False, mode, clock.dt)
    metrics_lanes(Z, k, clock, radius)


def disturb_lanes(Z, dkind, tau, h, table):  # type: ignore[no-untyped-def]
    """The disturbance of every lane at the three distinct stage times of the RK4 step
    from ``tau`` (stages 2 and 3 share one) into rows ``D1A`` to ``D2C``."""
    for i in range(LANES):
        dist = Disturbance(
            dkind, Z[A1, i], Z[A2, i], Z[W1, i], Z[W2, i], Z[P1, i], Z[P2, i], Z[HOLD, i]
        )
        d1a, d2a, d1b, d2b, d1c, d2c = rk4_disturbances(
            tau, h, dist, Table(table, Z[TS, i], Z[TL, i])
        )
        Z[D1A, i] = d1a
        Z[D2A, i] = d2a
        Z[D1B, i] = d1b
        Z[D2B, i] = d2b
        Z[D1C, i] = d1c
        Z[D2C, i] = d2c


def rk4_lanes(Z, vdp, h):  # type: ignore[no-untyped-def]
    """The four RK4 stages of robot and reference, lane by lane, in registers; stopped
    lanes keep their state."""
    for i in range(LANES):
        x = Z[X, i]
        y = Z[Y, i]
        th = Z[TH, i]
        sa = Z[SA, i]
        sb = Z[SB, i]
        rho = Z[RHO, i]
        d = (Z[D1A, i], Z[D2A, i], Z[D1B, i], Z[D2B, i], Z[D1C, i], Z[D2C, i])
        nx, ny, nt, na, nb_ = rk4_substep(
            (x, y, th, sa, sb), (Z[V, i], Z[OM, i]), d, h, lane_reference(Z, i, vdp),
            (rho, rho, rho),
        )  # fmt: skip
        al = Z[ALIVE, i] > 0.5
        Z[X, i] = nx if al else x
        Z[Y, i] = ny if al else y
        Z[TH, i] = nt if al else th
        Z[SA, i] = na if al else sa
        Z[SB, i] = nb_ if al else sb


def period_block(Z, vdp, dkind, t, run, table):  # type: ignore[no-untyped-def]
    """The control period from ``t`` of every lane: ``sub`` RK4 steps with ``(v, omega)``
    held, then the heading (and the circle's phase) wrapped."""
    h = run.dt / run.sub
    for j in range(run.sub):
        # A block without a disturbance keeps the zeros its rows start with.
        if dkind != L.DIST_NONE:
            disturb_lanes(Z, dkind, t + j * h, h, table)
        rk4_lanes(Z, vdp, h)
    # wrap is evaluated for every lane and then selected: a call under the condition
    # would be a branch per lane, which keeps the loop from vectorizing.
    for i in range(LANES):
        w = wrap(Z[TH, i])
        Z[TH, i] = w if Z[ALIVE, i] > 0.5 else Z[TH, i]
    if not vdp and kind_phase(L.REF_CIRCLE):
        for i in range(LANES):
            w = wrap(Z[SA, i])
            Z[SA, i] = w if Z[ALIVE, i] > 0.5 else Z[SA, i]


def write_block(Z, idx, nb, vdp, clock, M, F):  # type: ignore[no-untyped-def]
    """The metrics rows and final states of the block's ``nb`` members."""
    for i in range(nb):
        m = idx[i]
        row = finish_metrics(lane_metrics(Z, i), clock)
        for c in range(L.N_METRICS):
            M[m, c] = row[c]
        F[m, 0] = Z[X, i]
        F[m, 1] = Z[Y, i]
        F[m, 2] = Z[TH, i]
        F[m, 3] = Z[SA, i]
        F[m, 4] = Z[SB, i] if vdp else 0.0


def run_block(P, Q0, S0, tabs, idx, nb, run, M, F):  # type: ignore[no-untyped-def]
    """Simulate members ``idx[:nb]`` (``idx`` has ``LANES`` entries; extra lanes repeat one).

    All members of a block share ``REF_KIND`` (plain VdP or circle), ``SIGN_MODE`` and
    ``DIST_KIND``; none is governed, changes lanes, exits, is observed or has input limits
    (:func:`on_members`). ``tabs = (table, tstart, tlen)`` and ``run`` as for
    :func:`ringnav.batch.scalar.run_members`.
    """
    Z = np.empty((ROWS, LANES))
    first = idx[0]
    vdp = P[first, L.REF_KIND] == L.REF_VDP
    mode = P[first, L.SIGN_MODE]
    dkind = P[first, L.DIST_KIND]
    clock = metrics_clock(run.n, run.dt)
    load_block(Z, P, Q0, S0, idx, tabs)
    for k in range(run.n + 1):
        sample_block(Z, vdp, mode, k, clock, run.radius)
        alive = 0
        for i in range(LANES):
            alive += Z[ALIVE, i] > 0.5
        if alive == 0 or k == run.n:
            break
        period_block(Z, vdp, dkind, k * run.dt, run, tabs[0])
    write_block(Z, idx, nb, vdp, clock, M, F)


def on_members(P, valid):  # type: ignore[no-untyped-def]
    """Valid members the block kernel leaves to the member kernel: every reference but
    the plain VdP one and the circle (the governor, the lane changes, registered kinds),
    the ring exit, the observed implicit law and input limits (their branches would keep
    the block loop from vectorizing)."""
    kind = P[:, L.REF_KIND]
    special = ~np.isin(kind, (L.REF_VDP, L.REF_CIRCLE))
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


def run_blocks(P, Q0, S0, tabs, blocks, counts, run, M, F):  # type: ignore[no-untyped-def]
    """Every block; ``prange`` is bound to ``numba.prange`` when compiled."""
    for b in prange(blocks.shape[0]):
        block(P, Q0, S0, tabs, blocks[b], counts[b], run, M, F)


def run_blocks_serial(P, Q0, S0, tabs, blocks, counts, run, M, F):  # type: ignore[no-untyped-def]
    """Every block on the calling thread.

    A separate function from :func:`run_blocks` because numba's disk cache keys
    entries by function and signature, not by the ``parallel`` flag.
    """
    for b in range(blocks.shape[0]):
        block(P, Q0, S0, tabs, blocks[b], counts[b], run, M, F)


prange = range
block = run_block
