"""One batch member's closed loop, composed once from the model formulas.

The member kernel (:mod:`ringnav.batch.scalar`) and the SIMD block kernel
(:mod:`ringnav.batch.block`) call these on floats; the numpy kernel
(:mod:`ringnav.batch.kernel_numpy`) calls the model formulas directly on
arrays. Nothing here restates a formula: the reference is
:func:`~ringnav.references.vdp.vdp_signals` or
:func:`~ringnav.references.circle.circle_signals`, the errors
:func:`~ringnav.controllers.errors.tracking_errors` (22), the law
:func:`~ringnav.controllers.law.sliding_mode_inputs` (26)-(27), the plant
:func:`~ringnav.plants.unicycle.unicycle_field` (1)-(3) and the step the RK4
tableau of :mod:`ringnav.sim.rk4`.

Their parameters travel in the named tuples below (:class:`Reference`,
:class:`Law`, :class:`Disturbance`, :class:`Table`), which numba passes and
inlines as it does floats. :class:`Reference`'s ``vdp`` selects the VdP
reference's branches (governor, lane changes, exit); every other kind is its
``code``, dispatched to its registered formulas (``registry.KernelKind``) by
:func:`kind_signals`, :func:`kind_rate` and :func:`kind_phase`. Compiled, those are
chains ``if code == k: return f_k(...)`` generated from the registry
(:func:`kind_env`): no branch runs one kind as another, and a code without formulas
(refused when the batch is packed, and by the engine) gives NaN, which stops the
member at its first sample.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

from ringnav.batch.layout import (
    DIST_NONE,
    DIST_RANDOM,
    DIST_SINUSOID,
    SIGN_OBSERVER,
    kind_columns,
)
from ringnav.controllers.errors import tracking_errors
from ringnav.controllers.law import sliding_mode_inputs
from ringnav.controllers.observer import observer_inputs
from ringnav.core.elementary import SCALAR, atan2, hypot, isfinite, rebind, sincos, wrap
from ringnav.core.fastmath import ARGUMENT_BOUND
from ringnav.plants.disturbances import hold_index, sinusoid
from ringnav.plants.unicycle import unicycle_field
from ringnav.references.exit import exit_crossed, exit_field, exit_signals
from ringnav.references.governor import governor_scale
from ringnav.references.lanes import lane_radius, lane_signals
from ringnav.references.registry import MAX_KERNEL_FIELDS, kernel_kinds
from ringnav.references.vdp import vdp_field, vdp_signals, vdp_turn_rate
from ringnav.sim.rk4 import rk4_combine, rk4_full, rk4_half, rk4_stage_times

F = Any


class Reference(NamedTuple):
    """A member's reference: which one (``vdp``: the VdP reference, ``gov``: re-timed by
    the speed governor, bounds ``vmax``, ``wmax``; ``lane``: changing lanes on the
    schedule ``lanes``; else the registered kind ``code``, whose state is a phase when
    ``phase``, with its formulas' values ``args``) and its parameters."""

    vdp: Any
    gov: Any
    lane: Any
    code: F
    phase: Any
    cx: F
    cy: F
    mu: F
    eps: F
    rho: F
    sgn: F
    vmax: F
    wmax: F
    #: ``(duration, starts, radii)`` of :func:`lane_state`.
    lanes: tuple[F, Any, Any]
    #: ``a`` of the kind's formulas (``registry.KernelKind``).
    args: tuple[F, F, F, F]


#: What a code without formulas gives: NaN signals and rates (unreachable: the packer
#: and the engine refuse such codes).
NAN = math.nan
MISS_SIGNALS = (NAN, NAN, NAN, NAN, NAN)
MISS_RATE = (NAN, NAN)
#: ``args`` of a kind without fields (:data:`~ringnav.references.registry.MAX_KERNEL_FIELDS`).
NO_ARGS = (0.0, 0.0, 0.0, 0.0)


_SCALAR_COPIES: dict[Any, Any] = {}
#: The default ``sincos`` and SCALAR's, and ``rebind`` itself, in tuples: no binding
#: rebinds them (a rebound copy of :func:`bound` sees them as they are).
_SINCOS = (sincos, SCALAR[sincos])
_REBIND = (rebind,)


def bound(fn: Callable[..., Any], seen: Any) -> Callable[..., Any]:
    """``fn`` with the elementary functions of the copy that calls it: ``seen`` is that
    copy's ``sincos`` (:func:`~ringnav.core.elementary.rebind` replaced it), the default
    one or :data:`~ringnav.core.elementary.SCALAR`'s. So a kind's formulas, looked up in
    the registry as the interpreter runs, round as the code around them does."""
    if seen is _SINCOS[0]:
        return fn
    if seen is not _SINCOS[1]:
        raise TypeError("the registered kinds' formulas take the default or the SCALAR binding")
    if fn not in _SCALAR_COPIES:
        _SCALAR_COPIES[fn] = _REBIND[0](fn, SCALAR)
    return _SCALAR_COPIES[fn]


def kind_signals(code: F, sa: F, sb: F, cx: F, cy: F, rho: F, sgn: F, a: Any) -> tuple[F, ...]:
    """``(x_r, y_r, theta_r, v_r, omega_r)`` of the registered kind ``code``."""
    kind = kernel_kinds().get(code)
    if kind is None:
        return MISS_SIGNALS
    return bound(kind.signals, sincos)(sa, sb, cx, cy, rho, sgn, a)


def kind_rate(code: F, sa: F, sb: F, cx: F, cy: F, rho: F, sgn: F, a: Any) -> tuple[F, F]:
    """``(d sa / dt, d sb / dt)`` of the registered kind ``code``."""
    kind = kernel_kinds().get(code)
    if kind is None:
        return MISS_RATE
    return bound(kind.rate, sincos)(sa, sb, cx, cy, rho, sgn, a)


def kind_phase(code: F) -> Any:
    """Whether the state of the registered kind ``code`` is a phase (False for others)."""
    kind = kernel_kinds().get(code)
    return False if kind is None else kind.phase


def kind_args(code: F, p: Any) -> tuple[F, F, F, F]:
    """``a`` of the formulas of the registered kind ``code`` from the packed row ``p``."""
    kind = kernel_kinds().get(code)
    if kind is None:
        return NO_ARGS
    cols = kind_columns(kind)
    a0, a1, a2, a3 = (p[cols[j]] if j < len(cols) else 0.0 for j in range(MAX_KERNEL_FIELDS))
    return a0, a1, a2, a3


_CALL = "(sa, sb, cx, cy, rho, sgn, a)"


def _kind_copy(
    fn: Any, env: Mapping[Any, Any], jit: Callable[[Any], Any] | None, memo: dict[Any, Any]
) -> Any:
    """``fn`` rebound to ``env`` and passed through ``jit``, with the functions of its own
    module that it calls copied the same way (``rebind`` follows ``ringnav`` functions
    only; a kind may live in a package of its own)."""
    if fn not in memo:
        own = {
            name: _kind_copy(value, env, jit, memo)
            for name in fn.__code__.co_names
            if inspect.isfunction(value := fn.__globals__.get(name))
            and value.__module__ == fn.__module__
            and not value.__module__.startswith("ringnav.")
            and value is not fn
        }
        copy = rebind(fn, env, jit=jit, names=own)
        memo[fn] = copy if jit is None else jit(copy)
    return memo[fn]


def kind_env(env: Mapping[Any, Any], jit: Callable[[Any], Any] | None = None) -> dict[Any, Any]:
    """:func:`kind_signals`, :func:`kind_rate`, :func:`kind_phase` and :func:`kind_args`
    as chains generated from the registry's kinds as they are now, each formula
    rebound to ``env`` (:func:`~ringnav.core.elementary.rebind`) and passed through
    ``jit``: the entries to add to ``env`` for a kernel that runs those kinds."""
    kinds = kernel_kinds()
    codes = sorted(kinds)
    glob: dict[str, Any] = {"MISS_SIGNALS": MISS_SIGNALS, "MISS_RATE": MISS_RATE}
    glob["NO_ARGS"] = NO_ARGS
    memo: dict[Any, Any] = {}
    for i, c in enumerate(codes):
        for name in ("signals", "rate"):
            glob[f"{name}_{i}"] = _kind_copy(getattr(kinds[c], name), env, jit, memo)
    src = {
        "kind_signals": (
            "code, sa, sb, cx, cy, rho, sgn, a",
            "signals_{i}" + _CALL,
            "MISS_SIGNALS",
        ),
        "kind_rate": ("code, sa, sb, cx, cy, rho, sgn, a", "rate_{i}" + _CALL, "MISS_RATE"),
        "kind_phase": ("code", "{phase}", "False"),
        "kind_args": ("code, p", "{args}", "NO_ARGS"),
    }
    out: dict[Any, Any] = {}
    for name, (params, branch, miss) in src.items():
        lines = [f"def {name}({params}):"]
        for i, c in enumerate(codes):
            cols = kind_columns(kinds[c])
            args = ", ".join(
                f"p[{cols[j]}]" if j < len(cols) else "0.0" for j in range(MAX_KERNEL_FIELDS)
            )
            body = branch.format(i=i, phase=kinds[c].phase, args=f"({args})")
            lines.append(f"    if code == {c}:\n        return {body}")
        lines.append(f"    return {miss}")
        namespace: dict[str, Any] = {}
        exec(compile("\n".join(lines), __file__, "exec"), glob, namespace)
        fn = namespace[name]
        fn.__module__ = __name__
        out[globals()[name]] = fn if jit is None else jit(fn)
    return out


class Law(NamedTuple):
    """The law (26)-(27): gains, sign ``mode`` and boundary layer ``phi``; the drift
    observer's ``gain`` when ``observed`` and ``mode`` is ``SIGN_OBSERVER``."""

    k1: F
    k2: F
    k3: F
    ks: F
    mode: F
    phi: F
    observed: Any
    gain: F


class Disturbance(NamedTuple):
    """The member's disturbance: ``kind`` (a ``DIST_*`` code), the sinusoids'
    amplitudes, frequencies and phases, the random table's ``hold`` time."""

    kind: F
    a1: F
    a2: F
    w1: F
    w2: F
    p1: F
    p2: F
    hold: F


class Table(NamedTuple):
    """All members' random-disturbance tables ``(M, 2)`` and this member's rows."""

    table: Any
    start: F
    length: F


def lane_state(lane: bool, t: F, rho: F, lanes: tuple[F, Any, Any]) -> tuple[F, F]:
    """``(rho(t), d rho / dt)``: the lane schedule ``lanes = (duration, starts, radii)``
    from the first lane ``rho`` when ``lane``, else ``(rho, 0)``."""
    if lane:
        duration, starts, radii = lanes
        return lane_radius(t, rho, duration, starts, radii)
    return rho, 0.0


def lane_stage_radii(lane: bool, tau: F, h: F, rho: F, lanes: tuple[F, Any, Any]) -> tuple[F, F, F]:
    """The radius at the three distinct stage times of an RK4 step from ``tau``."""
    if lane:
        t_mid, t_end = rk4_stage_times(tau, h)
        rho_a, _ = lane_state(lane, tau, rho, lanes)
        rho_b, _ = lane_state(lane, t_mid, rho, lanes)
        rho_c, _ = lane_state(lane, t_end, rho, lanes)
        return rho_a, rho_b, rho_c
    return rho, rho, rho


def reference_signals(ref: Reference, sa: F, sb: F, rho: F, rate: F) -> tuple[F, F, F, F, F]:
    """``(x_r, y_r, theta_r, v_r, omega_r)`` of the member's reference at the state
    ``(sa, sb)``, with the radius ``rho`` moving at ``rate`` (:func:`lane_state`)."""
    if not ref.vdp:
        return kind_signals(ref.code, sa, sb, ref.cx, ref.cy, rho, ref.sgn, ref.args)
    if ref.lane:
        return lane_signals(sa, sb, ref.cx, ref.cy, ref.mu, ref.eps, rho, rate, ref.sgn)
    xr, yr, thr, vr, wr = vdp_signals(sa, sb, ref.cx, ref.cy, ref.mu, ref.eps, rho, ref.sgn)
    if ref.gov:
        lam = governor_scale(vr, wr, ref.vmax, ref.wmax)
        return xr, yr, thr, lam * vr, lam * wr
    return xr, yr, thr, vr, wr


def reference_rate(ref: Reference, sa: F, sb: F, rho: F) -> tuple[F, F]:
    """Time derivative of the reference state ``(sa, sb)`` at radius ``rho``: the VdP
    flow (re-timed when governed) or the registered kind's rate."""
    if not ref.vdp:
        return kind_rate(ref.code, sa, sb, ref.cx, ref.cy, rho, ref.sgn, ref.args)
    mu, eps, sgn = ref.mu, ref.eps, ref.sgn
    rx = sa - ref.cx
    ry = sb - ref.cy
    ka, kb = vdp_field(rx, ry, mu, eps, rho, sgn)
    if ref.gov:
        wr = vdp_turn_rate(rx, ry, mu, eps, rho, sgn) if ref.wmax > 0.0 else 1.0
        lam = governor_scale(hypot(ka, kb), wr, ref.vmax, ref.wmax)
        return lam * ka, lam * kb
    return ka, kb


def control(
    ref: Reference, law: Law, pose: tuple[F, F, F], sa: F, sb: F, radius: tuple[F, F], dt: F,
    memory: tuple[F, F], exiting: tuple[Any, ...],
) -> tuple[F, F, F, F, F, F, F, F, F, F, F, F]:  # fmt: skip
    """One control sample of the robot at ``pose = (x, y, theta)``: ``(x_r, y_r, theta_r,
    v_r, omega_r, e1, e2, e3, v, omega, drift, pred)``; the last two are the drift
    observer's state ``memory = (drift, pred)``, passed through unchanged by the other laws.

    ``radius = (rho, rate)`` is the radius and its rate at this sample (:func:`lane_state`).
    ``exiting`` is :func:`exit_reference`: whether the reference has left the ring,
    and its exit path. ``ref.gov``, ``ref.lane``, ``law.observed`` and ``exiting[0]`` are
    constants where a kernel never meets the speed governor, lane changes, the observer
    or the ring exit (the SIMD block kernel), so that the compiler drops their branches;
    the member kernels pass the member's values.
    """
    xr, yr, thr, vr, wr = reference_signals(ref, sa, sb, radius[0], radius[1])
    if exiting[0]:
        _, eth, arc, vex, k0, ramp = exiting
        xr, yr, thr, vr, wr = exit_signals(sa, sb, eth, arc, vex, k0, ramp)
    e1, e2, e3 = tracking_errors(pose[0], pose[1], pose[2], xr, yr, thr)
    k1, k2, k3, ks, mode, phi, observed, gain = law
    drift, pred = memory
    if observed and mode == SIGN_OBSERVER:
        v, om, drift, pred = observer_inputs(
            e1, e2, e3, vr, wr, k1, k2, k3, ks, gain, dt, drift, pred
        )
    else:
        v, om = sliding_mode_inputs(e1, e2, e3, vr, wr, k1, k2, k3, ks, mode, phi, dt)
    return xr, yr, thr, vr, wr, e1, e2, e3, v, om, drift, pred


#: ``exiting`` of :func:`control` for a kernel without the ring exit.
NO_EXIT = (False, 0.0, 0.0, 0.0, 0.0, 1.0)
#: ``Reference.lanes`` of a reference that does not change lanes.
NO_LANES = (1.0, (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0))


def exit_start(xp: tuple[Any, F, F, F], sa: F, sb: F, cx: F, cy: F) -> tuple[F, ...]:
    """The exit state ``(mode, theta, arc, v, kappa0, clock, phi_prev)`` of a member
    whose reference starts on the ring at ``(sa, sb)`` (as ``RingExit.initial_state``);
    ``xp = (on, angle, after, ramp)`` are its exit parameters."""
    phi = atan2(sb - cy, sa - cx) if xp[0] else 0.0
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, phi


def exit_reference(xp: tuple[Any, F, F, F], ex: tuple[F, ...]) -> tuple[Any, F, F, F, F, F]:
    """``exiting`` of :func:`control`: whether the reference is on its exit path, and
    that path's ``(theta, arc, v, kappa0, ramp)``."""
    mode, eth, arc, vex, k0, _, _ = ex
    return xp[0] and mode > 0.5, eth, arc, vex, k0, xp[3]


def exit_substep(x: F, y: F, th: F, arc: F, v: F, k0: F, ramp: F, h: F) -> tuple[F, F, F, F]:
    """One RK4 step of the reference along its exit path (:func:`exit_field`)."""
    k1x, k1y, k1t, k1a = exit_field(th, arc, v, k0, ramp)
    k2x, k2y, k2t, k2a = exit_field(rk4_half(th, k1t, h), rk4_half(arc, k1a, h), v, k0, ramp)
    k3x, k3y, k3t, k3a = exit_field(rk4_half(th, k2t, h), rk4_half(arc, k2a, h), v, k0, ramp)
    k4x, k4y, k4t, k4a = exit_field(rk4_full(th, k3t, h), rk4_full(arc, k3a, h), v, k0, ramp)
    return (
        rk4_combine(x, k1x, k2x, k3x, k4x, h),
        rk4_combine(y, k1y, k2y, k3y, k4y, h),
        rk4_combine(th, k1t, k2t, k3t, k4t, h),
        rk4_combine(arc, k1a, k2a, k3a, k4a, h),
    )


def exit_switch(
    sa: F, sb: F, ref: Reference, xp: tuple[Any, F, F, F], ex: tuple[F, ...]
) -> tuple[F, ...]:
    """The exit state after a control period (``RingExit.normalize``): the switch to the
    exit path when the reference crossed the exit's polar angle after the earliest exit
    time, with the heading, speed and curvature it had on the ring; heading wrapped."""
    _, angle, after, _ = xp
    mode, eth, arc, vex, k0, clock, phi_prev = ex
    phi = atan2(sb - ref.cy, sa - ref.cx)
    if mode < 0.5 and clock >= after and exit_crossed(phi_prev, phi, angle):
        radius = lane_state(ref.lane, clock, ref.rho, ref.lanes)
        ring = Reference(
            True, False, ref.lane, ref.code, False, ref.cx, ref.cy, ref.mu, ref.eps, ref.rho,
            ref.sgn, 0.0, 0.0, ref.lanes, ref.args,
        )  # fmt: skip
        _, _, thr, vr, wr = reference_signals(ring, sa, sb, radius[0], radius[1])
        eth, vex, k0, mode = thr, vr, wr / vr, 1.0
    return mode, wrap(eth), arc, vex, k0, clock, phi


def healthy(x: F, y: F, th: F, v: F, om: F, xr: F, yr: F, radius: F, dt: F) -> Any:
    """Every value finite, robot and reference inside ``radius`` of the origin, and
    ``|v|`` and the heading's reach over the coming period, ``|theta| + dt |omega|``
    (the arguments of sin/cos in its RK4 stages), below
    :data:`~ringnav.core.fastmath.ARGUMENT_BOUND`: the accuracy contract of every backend."""
    ok = isfinite(x) & isfinite(y) & isfinite(th) & isfinite(v) & isfinite(om)
    ok = ok & isfinite(xr) & isfinite(yr) & (abs(v) < ARGUMENT_BOUND)
    ok = ok & (abs(th) + dt * abs(om) < ARGUMENT_BOUND)
    return ok & (hypot(x, y) < radius) & (hypot(xr, yr) < radius)


def disturbance_at(ts: F, dist: Disturbance, tab: Table) -> tuple[F, F]:
    """``(d1, d2)`` at time ``ts`` of the member's disturbance (none, sinusoid or table);
    NaN for a code without a branch (refused when the batch is packed, and by the engine)."""
    if dist.kind == DIST_SINUSOID:
        return sinusoid(dist.a1, dist.w1, dist.p1, ts), sinusoid(dist.a2, dist.w2, dist.p2, ts)
    if dist.kind == DIST_RANDOM:
        row = int(hold_index(ts, dist.hold, tab.length - 1) + tab.start)
        return tab.table[row, 0], tab.table[row, 1]
    if dist.kind == DIST_NONE:
        return 0.0, 0.0
    return NAN, NAN


def disturbance(  # noqa: PLR0913, RUF100 (the fleet kernel calls it flat)
    ts: F, dkind: F, a1: F, a2: F, w1: F, w2: F, p1: F, p2: F, hold: F, table: Any,
    tstart: F, tlen: F,
) -> tuple[F, F]:  # fmt: skip
    """:func:`disturbance_at` with the parameters one by one."""
    return disturbance_at(
        ts, Disturbance(dkind, a1, a2, w1, w2, p1, p2, hold), Table(table, tstart, tlen)
    )


def rk4_disturbances(tau: F, h: F, dist: Disturbance, tab: Table) -> tuple[F, F, F, F, F, F]:
    """The disturbance at the three distinct stage times of an RK4 step from ``tau``.

    ``(d1, d2)`` at the start, the midpoint (stages 2 and 3) and the end.
    """
    t_mid, t_end = rk4_stage_times(tau, h)
    d1a, d2a = disturbance_at(tau, dist, tab)
    d1b, d2b = disturbance_at(t_mid, dist, tab)
    d1c, d2c = disturbance_at(t_end, dist, tab)
    return d1a, d2a, d1b, d2b, d1c, d2c


def stage(
    th: F, sa: F, sb: F, u: tuple[F, F], d1: F, d2: F, ref: Reference, rho: F
) -> tuple[F, F, F, F, F]:
    """Derivatives of ``(x, y, theta, sa, sb)`` with ``u = (v, omega)`` held: unicycle
    (1)-(3) and the reference flow at radius ``rho``."""
    kx, ky, kt = unicycle_field(th, u[0], u[1], d1, d2)
    ka, kb = reference_rate(ref, sa, sb, rho)
    return kx, ky, kt, ka, kb


def rk4_substep(
    z: tuple[F, F, F, F, F], u: tuple[F, F], d: tuple[F, F, F, F, F, F], h: F, ref: Reference,
    radii: tuple[F, F, F],
) -> tuple[F, F, F, F, F]:  # fmt: skip
    """One RK4 step of robot and reference ``z = (x, y, theta, sa, sb)`` with
    ``u = (v, omega)`` held.

    ``d = (d1a, d2a, d1b, d2b, d1c, d2c)``: the disturbance at the step's start,
    midpoint (stages 2 and 3) and end (:func:`rk4_disturbances`); ``radii`` the
    ring radius at those times (the same value without lane changes).
    """
    x, y, th, sa, sb = z
    k1x, k1y, k1t, k1a, k1b = stage(th, sa, sb, u, d[0], d[1], ref, radii[0])
    zt, za, zb = rk4_half(th, k1t, h), rk4_half(sa, k1a, h), rk4_half(sb, k1b, h)
    k2x, k2y, k2t, k2a, k2b = stage(zt, za, zb, u, d[2], d[3], ref, radii[1])
    zt, za, zb = rk4_half(th, k2t, h), rk4_half(sa, k2a, h), rk4_half(sb, k2b, h)
    k3x, k3y, k3t, k3a, k3b = stage(zt, za, zb, u, d[2], d[3], ref, radii[1])
    zt, za, zb = rk4_full(th, k3t, h), rk4_full(sa, k3a, h), rk4_full(sb, k3b, h)
    k4x, k4y, k4t, k4a, k4b = stage(zt, za, zb, u, d[4], d[5], ref, radii[2])
    return (
        rk4_combine(x, k1x, k2x, k3x, k4x, h),
        rk4_combine(y, k1y, k2y, k3y, k4y, h),
        rk4_combine(th, k1t, k2t, k3t, k4t, h),
        rk4_combine(sa, k1a, k2a, k3a, k4a, h),
        rk4_combine(sb, k1b, k2b, k3b, k4b, h),
    )


def advance(
    z: tuple[F, F, F, F, F], u: tuple[F, F], t: F, h: F, sub: int, ref: Reference,
    forcing: tuple[Disturbance, Table], xp: tuple[Any, F, F, F], ex: tuple[F, ...],
) -> tuple[F, F, F, F, F, tuple[F, ...]]:  # fmt: skip
    """One control period from ``t``: ``sub`` RK4 steps of ``h`` of robot and reference
    ``z = (x, y, theta, sa, sb)`` with ``u = (v, omega)`` held (zero-order hold), then
    the heading (and a phase, ``ref.phase``) wrapped.

    ``forcing`` is the member's disturbance and its table. ``xp = (on, angle, after,
    ramp)`` and ``ex`` are the ring exit's parameters and state (:func:`exit_start`);
    the exit state comes back with the robot's and the reference's, after
    :func:`exit_switch`.
    """
    x, y, th, sa, sb = z
    on = xp[0]
    exiting, eth, arc, vex, k0, ramp = exit_reference(xp, ex)
    clock = ex[5]
    for j in range(sub):
        tau = t + j * h
        d = rk4_disturbances(tau, h, forcing[0], forcing[1])
        radii = lane_stage_radii(ref.lane, tau, h, ref.rho, ref.lanes)
        x, y, th, ra, rb = rk4_substep((x, y, th, sa, sb), u, d, h, ref, radii)
        if exiting:
            sa, sb, eth, arc = exit_substep(sa, sb, eth, arc, vex, k0, ramp, h)
        else:
            sa, sb = ra, rb
        if on:
            clock = rk4_combine(clock, 1.0, 1.0, 1.0, 1.0, h)
    th = wrap(th)
    if ref.phase:
        sa = wrap(sa)
    if on:
        ex = exit_switch(sa, sb, ref, xp, (ex[0], eth, arc, vex, k0, clock, ex[6]))
    return x, y, th, sa, sb, ex
