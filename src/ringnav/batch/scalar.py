"""One batch member, scalar code: the source of the compiled member kernel.

:func:`run_member` simulates one member with its whole time loop: the
operations, in their order, of the single-run engine :func:`ringnav.dispatch.simulate`
(reference, errors (22), the law (26)-(27) with the sampled sign, a zero-order
hold, RK4 steps of the unicycle (1)-(3) with the reference between samples).
Each sample and the period after it is one :func:`ringnav.batch.stepper.step`
(the model formulas composed in :mod:`ringnav.batch.closed_loop`); the metrics
of :func:`ringnav.metrics.compute_metrics` are accumulated sample by sample
(:mod:`ringnav.metrics.stream`) instead of storing the time series.

It is plain Python. :mod:`ringnav.batch.kernel_numba` compiles a copy in which
the elementary functions are the scalar ones (:func:`ringnav.core.elementary.rebind`);
:func:`run_members_python` runs the same copy through the interpreter (the
"plain Python loop" of the benchmark).
"""

from __future__ import annotations

import math

import numpy as np

from ringnav.batch.closed_loop import Table, disturbance_at, kind_env
from ringnav.batch.layout import N_METRICS
from ringnav.batch.stepper import NO_ACTION, Run, final_pose, finish, init, prepare, step
from ringnav.core.elementary import SCALAR, rebind
from ringnav.core.fastmath import fast_atan2 as fast_atan2
from ringnav.core.fastmath import fast_sincos as fast_sincos
from ringnav.core.fastmath import fast_wrap as fast_wrap

PI = math.pi
TWO_PI = 2.0 * math.pi
NAN = math.nan


def run_member(p, q0, s0, tab, run, m_out, f_out):  # type: ignore[no-untyped-def]
    """Simulate one member and write its metrics row ``m_out`` and final state ``f_out``.

    Parameters
    ----------
    p : array (N_PARAMS,)
        The member's packed parameters (:mod:`ringnav.batch.layout`).
    q0 : array (3,)
        Robot start pose.
    s0 : array (2,)
        Reference start state (the circle uses the first value, its phase).
    tab : Table
        All members' random-disturbance tables ``(M, 2)``, concatenated, and where
        this member's starts and its length.
    run : Run
        Control periods, period (s), RK4 steps per period, divergence radius (m).
    """
    mb = prepare(p, tab, run)
    st = init(mb, q0, s0)
    for k in range(run.n + 1):
        st, _ = step(mb, st, k, NO_ACTION)
        if not st.alive:
            break
    row = finish(mb, st)
    for i in range(N_METRICS):
        m_out[i] = row[i]
    f_out[0], f_out[1], f_out[2], f_out[3], f_out[4] = final_pose(mb, st)


#: Columns of the record written by :func:`run_record`: the signals of
#: :data:`ringnav.sim.trajectory.SIGNALS` but ``t`` and ``V`` (both derived afterwards).
RECORD: tuple[str, ...] = ("x", "y", "theta", "x_r", "y_r", "theta_r", "v_r", "omega_r")
RECORD += ("e1", "e2", "e3", "v", "omega", "d1", "d2")


def continued(w, previous):  # type: ignore[no-untyped-def]
    """``w + 2 pi k`` with the integer ``k`` that lands nearest ``previous``
    (:func:`ringnav.core.angles.nearest_turn` for one float)."""
    return w + TWO_PI * float(round((previous - w) / TWO_PI))


def run_record(p, q0, s0, tab, run, every, rec, m_out):  # type: ignore[no-untyped-def]
    """One run with its time series: row ``j`` of ``rec`` (shape
    ``(n // every + 1, len(RECORD))``, NaN-filled by the caller) gets the signals of
    :data:`RECORD` at ``t = j every dt`` (every ``every``-th sample, ``sim.record_every``);
    ``m_out`` the streamed metrics of every sample (those of :func:`run_member`).

    The steps of :func:`run_member`, with the headings made continuous as
    :func:`ringnav.dispatch.simulate` records them. Returns the time of divergence (NaN
    when the run completed); the rows from that sample on stay NaN.
    """
    mb = prepare(p, tab, run)
    st = init(mb, q0, s0)
    th_c = st.th
    thr_c = NAN
    died = NAN
    for k in range(run.n + 1):
        t = k * run.dt
        nxt, smp = step(mb, st, k, NO_ACTION)
        if not smp.ok:
            died = t
            st = nxt
            break
        th_c = continued(st.th, th_c)
        thr_c = smp.thr if k == 0 else continued(smp.thr, thr_c)
        if k % every == 0:
            record_row(rec[k // every], st, smp, (th_c, thr_c), disturbance_at(t, mb.dist, mb.tab))
        st = nxt
    row = finish(mb, st)
    for i in range(N_METRICS):
        m_out[i] = row[i]
    return died


def record_row(row, st, smp, headings, d):  # type: ignore[no-untyped-def]
    """Write one sample into the record ``row``: the pose of ``st`` with the continuous
    ``headings = (theta, theta_r)``, the signals of ``smp`` and the disturbance ``d``."""
    row[0] = st.x
    row[1] = st.y
    row[2] = headings[0]
    row[3] = smp.xr
    row[4] = smp.yr
    row[5] = headings[1]
    row[6] = smp.vr
    row[7] = smp.wr
    row[8] = smp.e1
    row[9] = smp.e2
    row[10] = smp.e3
    row[11] = smp.v
    row[12] = smp.omega
    row[13] = d[0]
    row[14] = d[1]


#: Bound to ``numba.prange`` in the compiled copy of :func:`run_members_parallel`.
prange = range
member = run_member


def run_members(P, Q0, S0, tabs, valid, run, M, F):  # type: ignore[no-untyped-def]
    """Every valid member in turn; ``tabs = (table, tstart, tlen)``: the concatenated
    disturbance tables and each member's start and length in them."""
    table, tstart, tlen = tabs
    for i in range(P.shape[0]):
        if valid[i]:
            member(P[i], Q0[i], S0[i], Table(table, tstart[i], tlen[i]), run, M[i], F[i])


def run_members_parallel(P, Q0, S0, tabs, valid, run, M, F):  # type: ignore[no-untyped-def]
    """Every valid member, in parallel once compiled."""
    table, tstart, tlen = tabs
    for i in prange(P.shape[0]):
        if valid[i]:
            member(P[i], Q0[i], S0[i], Table(table, tstart[i], tlen[i]), run, M[i], F[i])


def kernel_args(args):  # type: ignore[no-untyped-def]
    """The arguments of :func:`run_members` from the flat ones of
    :func:`ringnav.batch.kernel_numba.run_compiled` ``(P, Q0, S0, table, tstart, tlen,
    valid, n, dt, sub, radius, M, F)``."""
    P, Q0, S0, table, tstart, tlen, valid, n, dt, sub, radius, M, F = args
    run = Run(int(n), float(dt), int(sub), float(radius))
    return P, Q0, S0, (table, tstart, tlen), valid, run, M, F


def interpreted(fn):  # type: ignore[no-untyped-def]
    """``fn`` with the scalar elementary functions and the registered kinds' formulas
    (:func:`ringnav.batch.closed_loop.kind_env`), for the interpreter."""
    return rebind(fn, {**SCALAR, **kind_env(SCALAR)})


#: :func:`run_record` for the interpreter: the single run without numba (the kinds it
#: takes are built in, :mod:`ringnav.batch.single`).
interpreted_record = interpreted(run_record)


def run_members_python(*args):  # type: ignore[no-untyped-def]
    """Every valid member through the interpreter (the benchmark's plain Python loop);
    the flat arguments of :func:`ringnav.batch.kernel_numba.run_compiled`."""
    P, Q0, S0, (table, tstart, tlen), valid, run, M, F = kernel_args(args)
    interpreted_member = interpreted(run_member)  # the kinds registered now
    with np.errstate(all="ignore"):  # numpy floats: inf and NaN as in the compiled kernel
        for i in range(P.shape[0]):
            if valid[i]:
                tab = Table(table, tstart[i], tlen[i])
                interpreted_member(P[i], Q0[i], S0[i], tab, run, M[i], F[i])
