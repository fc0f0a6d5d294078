"""The sampled-data step of one robot, with explicit state: what the member kernels loop over.

As diffrax's solvers (``init(...) -> state``, ``step(..., state) -> state``), one
step here is written once and its state travels:

- :func:`prepare` turns a packed parameter row (:mod:`ringnav.batch.layout`), the
  disturbance table and the run's clock (:class:`Run`) into the constant
  :class:`Member` (named tuples of scalars: reference, law, disturbance, limits,
  ring exit, the ring the metrics measure against);
- :func:`init` gives the :class:`State` at ``t = 0`` from the start pose ``q0`` and the
  reference start ``s0``;
- :func:`step` does sample ``k`` (``t = k dt``): reference, errors (22), the law
  (26)-(27) with the robot's input limits, the health check and the streamed
  metrics (:func:`ringnav.metrics.stream.metrics_update`), then, if the run is
  alive and ``k < n``, the control period to ``t + dt`` (zero-order hold of
  ``(v, omega)``, ``sub`` RK4 steps of robot and reference,
  :func:`ringnav.batch.closed_loop.advance`). It returns the next state and the
  :class:`Sample` (what a recorder or an agent observes at ``t``);
- :func:`finish` gives the metrics row (:data:`ringnav.metrics.stream.STREAMED_METRICS`)
  and :func:`final_pose` the final state.

The member kernel (:func:`ringnav.batch.scalar.run_member`) and the single-run
kernel (:func:`ringnav.batch.scalar.run_record`) are ``init``, a loop of ``step``
and ``finish``. Everything is plain arithmetic on floats through
:mod:`ringnav.core.elementary`: numba compiles it into those kernels
(:func:`ringnav.core.elementary.rebind`), and it runs as it is in the interpreter
(``rebind(step, SCALAR)``), one step at a time.

Driving it from outside a kernel (a Gymnasium environment, one ``step`` per
``env.step``): ``mb = prepare(row, Table(table, 0, len(table)), Run(n, dt, sub,
radius))``, ``state = init(mb, q0, s0)``, then ``state, obs = step(mb, state, k,
action)`` with ``k`` counting samples; ``state.alive`` false is the end of the
episode (diverged) and ``k == n`` its truncation. ``action`` is an :class:`Action`:
:data:`NO_ACTION` runs the law; ``Action(ACT_OVERRIDE, v, omega)`` replaces the
law's output by ``(v, omega)``; ``Action(ACT_RESIDUAL, dv, domega)`` adds
``(dv, domega)`` to it. Either way the robot's input limits apply afterwards and
the metrics score what was applied. The state is a named tuple of floats, so an
environment can copy, store and restore it.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from ringnav.batch.closed_loop import (
    Disturbance,
    Law,
    Reference,
    Table,
    advance,
    control,
    exit_reference,
    exit_start,
    healthy,
    kind_args,
    kind_phase,
    lane_state,
)
from ringnav.batch.layout import (
    A1,
    A2,
    CX,
    CY,
    DIST_KIND,
    DSIGN,
    EPS,
    EXIT_AFTER,
    EXIT_ANGLE,
    EXIT_ON,
    EXIT_RAMP,
    HOLD,
    K1,
    K2,
    K3,
    KS,
    LANE_DUR,
    LANE_R,
    LANE_T,
    LIM_HALF,
    LIM_RADIUS,
    LIM_V,
    LIM_W,
    LIM_WHEEL,
    MU,
    OBS,
    P1,
    P2,
    PHI,
    REF_GOVERNED,
    REF_KIND,
    REF_LANES,
    REF_VDP,
    RHO,
    SIGN_MODE,
    VMAX,
    W1,
    W2,
    WMAX,
)  # fmt: skip
from ringnav.controllers.base import limit_inputs
from ringnav.metrics.stream import (
    MetricsClock,
    MetricsRing,
    MetricsState,
    finish_metrics,
    metrics_clock,
    metrics_init,
    metrics_ring,
    metrics_update,
)

F = Any
NAN = math.nan

#: :class:`Action` kinds: run the law; replace its output; add to its output.
ACT_NONE, ACT_OVERRIDE, ACT_RESIDUAL = 0.0, 1.0, 2.0


class Run(NamedTuple):
    """The run's clock and stop rule: ``n`` control periods of ``dt`` s, ``sub`` RK4
    steps per period, divergence ``radius`` (m)."""

    n: int
    dt: float
    sub: int
    radius: float


class Action(NamedTuple):
    """What an outside driver does to the law's output at a sample (see the module
    docstring): ``kind`` is ``ACT_NONE``, ``ACT_OVERRIDE`` or ``ACT_RESIDUAL``;
    ``v`` (m/s) and ``omega`` (rad/s) the inputs or their residuals."""

    kind: float
    v: float
    omega: float


#: The law as it is.
NO_ACTION = Action(ACT_NONE, 0.0, 0.0)


class Member(NamedTuple):
    """The constants of one run (:func:`prepare`)."""

    ref: Reference
    law: Law
    dist: Disturbance
    tab: Table
    #: ``(on, (max_v, max_omega, max_wheel, half separation, wheel radius))``.
    limits: tuple[Any, tuple[F, F, F, F, F]]
    #: ``(on, angle, after, ramp)``: the ring exit (:func:`.closed_loop.exit_start`).
    exit: tuple[Any, F, F, F]
    run: Run
    #: RK4 step, s.
    h: F
    ring: MetricsRing
    clock: MetricsClock


class State(NamedTuple):
    """What one sample hands the next: robot pose, reference state ``(sa, sb)``, the
    drift observer's ``(drift, pred)``, the ring exit's state ``ex``, whether the run is
    still ``alive`` and the streamed metrics."""

    x: F
    y: F
    th: F
    sa: F
    sb: F
    drift: F
    pred: F
    ex: tuple[F, ...]
    alive: Any
    metrics: MetricsState


class Sample(NamedTuple):
    """The signals at one sample: ``ok`` (healthy), the reference, the errors (22) and
    the inputs ``(v, omega)`` applied (after the action and the limits)."""

    ok: Any
    xr: F
    yr: F
    thr: F
    vr: F
    wr: F
    e1: F
    e2: F
    e3: F
    v: F
    omega: F


def reference_of(p: Any) -> Reference:
    """The :class:`~ringnav.batch.closed_loop.Reference` of a packed row: the VdP
    reference's codes, or a registered kind's (its formulas' values from its fields)."""
    kind = p[REF_KIND]
    gov, lane = kind == REF_GOVERNED, kind == REF_LANES
    starts = (p[LANE_T], p[LANE_T + 1], p[LANE_T + 2], p[LANE_T + 3])
    radii = (p[LANE_R], p[LANE_R + 1], p[LANE_R + 2], p[LANE_R + 3])
    return Reference(
        (kind == REF_VDP) | gov | lane, gov, lane, kind, kind_phase(kind), p[CX], p[CY], p[MU],
        p[EPS], p[RHO], p[DSIGN], p[VMAX], p[WMAX], (p[LANE_DUR], starts, radii),
        kind_args(kind, p),
    )  # fmt: skip


def prepare(p: Any, tab: Table, run: Run) -> Member:
    """The :class:`Member` of the packed row ``p`` with its disturbance table ``tab``."""
    ref = reference_of(p)
    law = Law(p[K1], p[K2], p[K3], p[KS], p[SIGN_MODE], p[PHI], True, p[OBS])
    dist = Disturbance(p[DIST_KIND], p[A1], p[A2], p[W1], p[W2], p[P1], p[P2], p[HOLD])
    lim = (p[LIM_V], p[LIM_W], p[LIM_WHEEL], p[LIM_HALF], p[LIM_RADIUS])
    limits = ((lim[0] > 0.0) | (lim[1] > 0.0) | (lim[2] > 0.0), lim)
    exit_ = (p[EXIT_ON] > 0.5, p[EXIT_ANGLE], p[EXIT_AFTER], p[EXIT_RAMP])
    ring = p[LANE_R + 3] if ref.lane else p[RHO]  # the metrics' ring: the last lane
    return Member(
        ref, law, dist, tab, limits, exit_, run, run.dt / run.sub,
        metrics_ring(ref.cx, ref.cy, ring), metrics_clock(run.n, run.dt),
    )  # fmt: skip


def init(mb: Member, q0: Any, s0: Any) -> State:
    """The state at ``t = 0``: pose ``q0 = (x, y, theta)``, reference state ``s0``
    (a phase uses ``s0[0]``)."""
    ex = exit_start(mb.exit, s0[0], s0[1], mb.ref.cx, mb.ref.cy)
    return State(q0[0], q0[1], q0[2], s0[0], s0[1], 0.0, NAN, ex, True, metrics_init(0.0))


def acted(v: F, om: F, action: Action) -> tuple[F, F]:
    """The law's ``(v, omega)`` after ``action``."""
    if action.kind == ACT_OVERRIDE:
        return action.v, action.omega
    if action.kind == ACT_RESIDUAL:
        return v + action.v, om + action.omega
    return v, om


def sample(mb: Member, st: State, t: F, action: Action) -> tuple[Sample, F, F]:
    """Control sample at ``t`` of the state ``st``: the :class:`Sample` and the drift
    observer's next ``(drift, pred)``."""
    rho_t, rate = lane_state(mb.ref.lane, t, mb.ref.rho, mb.ref.lanes)
    xr, yr, thr, vr, wr, e1, e2, e3, v, om, drift, pred = control(
        mb.ref, mb.law, (st.x, st.y, st.th), st.sa, st.sb, (rho_t, rate), mb.run.dt,
        (st.drift, st.pred), exit_reference(mb.exit, st.ex),
    )  # fmt: skip
    v, om = acted(v, om, action)
    if mb.limits[0]:
        lim = mb.limits[1]
        v, om = limit_inputs(v, om, lim[0], lim[1], lim[2], lim[3], lim[4])
    ok = healthy(st.x, st.y, st.th, v, om, xr, yr, mb.run.radius, mb.run.dt)
    return Sample(ok, xr, yr, thr, vr, wr, e1, e2, e3, v, om), drift, pred


def step(mb: Member, st: State, k: int, action: Action) -> tuple[State, Sample]:
    """Sample ``k`` and the control period after it: ``(next state, sample)``.

    A run that is not healthy at the sample is stopped there (``alive`` false; its
    pose stays); so is one at ``k == n``, the last sample (no period follows).
    """
    t = k * mb.run.dt
    smp, drift, pred = sample(mb, st, t, action)
    obs = (st.x, st.y, smp.v, smp.omega, smp.e1, smp.e2, smp.e3)
    metrics = metrics_update(st.metrics, st.alive, smp.ok, k, obs, mb.ring, mb.clock)
    alive = st.alive & smp.ok
    x, y, th, sa, sb, ex = st.x, st.y, st.th, st.sa, st.sb, st.ex
    if alive and k < mb.run.n:
        x, y, th, sa, sb, ex = advance(
            (x, y, th, sa, sb), (smp.v, smp.omega), t, mb.h, mb.run.sub, mb.ref,
            (mb.dist, mb.tab), mb.exit, ex,
        )  # fmt: skip
    return State(x, y, th, sa, sb, drift, pred, ex, alive, metrics), smp


def finish(mb: Member, st: State) -> tuple[F, ...]:
    """The metrics row of the run that ended in ``st``."""
    return finish_metrics(st.metrics, mb.clock)


def final_pose(mb: Member, st: State) -> tuple[F, F, F, F, F]:
    """``(x, y, theta, sa, sb)`` of ``st`` (``sb`` 0 for a phase, which has none)."""
    return st.x, st.y, st.th, st.sa, 0.0 if mb.ref.phase else st.sb
