"""A fleet on one ring: N robots (1)-(3), each tracking its own re-timed VdP reference.

The parts are the single-robot models, not copies: the oscillator (14)-(15) and
its outputs (16), (19), (21) (:class:`~ringnav.references.vdp.VanDerPol`), the
governor's formula (:func:`~ringnav.references.governor.governor_scale`), the
errors (22) and the law (26)-(27) (any :class:`~ringnav.controllers.base.Controller`),
the unicycle (1)-(3) and the RK4 step. :mod:`ringnav.fleet.phase` adds the
phase coordination (the time scaling ``lambda_i``) and :mod:`ringnav.fleet.safety`
the filter on the inputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple

import numpy as np

from ringnav.controllers.base import Controller, limit_inputs
from ringnav.core.angles import TWO_PI, nearest_turn, wrap
from ringnav.core.elementary import atan2, hypot, isfinite, minimum, select, sincos
from ringnav.core.errors import ConfigError, require_choice, require_nonnegative, require_positive
from ringnav.fleet.phase import (
    COUPLINGS,
    Coupling,
    consensus,
    join_weight,
    offsets,
    polar_phase,
    ring_phase,
    slot_order,
    time_scale,
    turn_nearest,
    unwrap_start,
)
from ringnav.fleet.safety import SafetyFilter
from ringnav.plants.disturbances import Disturbance
from ringnav.references.base import FloatArray
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol, vdp_field, vdp_signals, vdp_turn_rate
from ringnav.sim.rk4 import rk4_combine, rk4_full, rk4_half

Spacing = Literal["splay", "gaps"]

#: Admission stages (:meth:`Fleet.admit`): a reference on its way to the holding
#: distance ``hold_gap``, held there, or admitted (it runs and may join).
APPROACH, HOLD, ADMITTED = 0, 1, 2


#: The arrival prediction's largest RK4 step, s, and its laps (:meth:`Fleet.entry_lead`).
ENTRY_MAX_STEP, ENTRY_LAPS = 0.05, 2.0


def entry_step(mu: float, eps: float, rho: float, offset: Any) -> Any:
    """The arrival prediction's RK4 step, s, for a reference ``offset`` m off the ring.

    Half the inverse of the oscillator's stiffness there, ``eps ((rho + d)^2 - rho^2) + mu``
    (1/s), at most :data:`ENTRY_MAX_STEP`: well inside RK4's stability limit. The reference
    approaches the ring, so the step stays stable along its path (:func:`arrival_lead`).
    """
    stiff = eps * (2.0 * rho * offset + offset * offset) + mu
    return minimum(ENTRY_MAX_STEP, 0.5 / stiff)


def entry_horizon(mu: float) -> float:
    """The arrival prediction's horizon, s: :data:`ENTRY_LAPS` laps at the phase rate ``mu``."""
    return ENTRY_LAPS * TWO_PI / mu


class FleetParams(NamedTuple):
    """The fleet's numbers that the model functions of this module read by name (the joins,
    admission, the coupled references): the numpy loop passes these
    (:meth:`Fleet.fleet_params`), the compiled kernel its parameter record, which has fields
    of the same names (:class:`ringnav.fleet.kernel.EpisodeParams` is made from these fields
    and those of the law, the filter and the disturbance). ``all_to_all`` is 1.0 for the
    coupling ``all``, else 0.0."""

    mu: float
    eps: float
    rho: float
    cx: float
    cy: float
    sign: float
    v_max: float
    omega_max: float
    gain: float
    max_scale: float
    all_to_all: float
    join_band: float
    join_phase: float
    join_time: float
    hold_gap: float


# The coupled references and the start, written once: plain arithmetic on floats and arrays
# of floats, called as they are by the numpy loop (on arrays, robot order) and compiled into
# the fleet kernel (on floats, robot by robot).


def ring_offset(x: Any, y: Any, p: Any) -> Any:
    """``| |(x, y) - centre| - rho |``: the distance from the ring, m."""
    return abs(hypot(x - p.cx, y - p.cy) - p.rho)


def on_ring(x: Any, y: Any, p: Any) -> Any:
    """Whether a reference at ``(x, y)`` is within ``join_band rho`` of the ring."""
    return ring_offset(x, y, p) <= p.join_band * p.rho


def start_joins_stage(x: Any, y: Any, p: Any) -> tuple[Any, Any]:
    """``(joined_at, stage)`` of references that start at ``(x, y)``: one on the ring is
    heard from the start (``joined_at = -inf``; the others NaN: not yet) and admitted; with
    admission (``hold_gap > 0``) one off it approaches (:data:`APPROACH`)."""
    on = on_ring(x, y, p)
    stage = select(on, ADMITTED, select(p.hold_gap > 0.0, APPROACH, ADMITTED))
    return select(on, -math.inf, math.nan), stage


def scale(u: Any, held: Any, v_r: Any, omega_r: Any, p: Any) -> Any:
    """``lambda`` of references with consensus input ``u`` and oscillator speed (19) ``v_r``,
    turn rate (21) ``omega_r`` (:func:`~ringnav.fleet.phase.time_scale`); 0 for a ``held``
    one (it waits for admission)."""
    lam = time_scale(u, p.mu, p.max_scale, v_r, omega_r, p.v_max, p.omega_max)
    return select(held, 0.0, lam)


def oscillator_field(x: Any, y: Any, p: Any) -> tuple[Any, Any]:
    """The field ``f(s)`` (14)-(15) of the un-scaled oscillator at ``(x, y)``."""
    return vdp_field(x - p.cx, y - p.cy, p.mu, p.eps, p.rho, p.sign)


def scaled_field(fx: Any, fy: Any, u: Any, held: Any, v_r: Any, omega_r: Any, p: Any) -> Any:
    """``ds/dt = lambda f(s)`` of a reference whose field is ``(fx, fy)``, speed (19)
    ``v_r = |f|`` and turn rate (21) ``omega_r``, with consensus input ``u``."""
    lam = scale(u, held, v_r, omega_r, p)
    return lam * fx, lam * fy


def reference_rate(x: Any, y: Any, u: Any, held: Any, p: Any) -> tuple[Any, Any]:
    """``ds/dt = lambda f(s)`` of references at ``(x, y)`` with consensus input ``u``: the
    coupled, re-timed oscillator (14)-(15) (the governor's ``v_r`` is ``|f|``, as
    :meth:`ringnav.references.governor.GovernedVanDerPol.rhs` computes it)."""
    fx, fy = oscillator_field(x, y, p)
    omega_r = vdp_turn_rate(x - p.cx, y - p.cy, p.mu, p.eps, p.rho, p.sign)
    return scaled_field(fx, fy, u, held, hypot(fx, fy), omega_r, p)


def retime(lam: Any, v_r: Any, omega_r: Any) -> tuple[Any, Any]:
    """The speed (19) and turn rate (21) of a reference re-timed by ``lambda`` (at a sample:
    :func:`~ringnav.fleet.coordinate.coordinate` and the kernel's ``sample_inputs``)."""
    return lam * v_r, lam * omega_r


def healthy(q: Any, s: Any, u: Any, radius: Any) -> Any:
    """Whether a robot's pose ``q = (x, y, theta)``, its reference's state ``s = (a, b)`` and
    inputs ``u = (v, omega)`` (tuples of floats or of arrays) are finite and it is within
    ``radius`` m of the origin (else the run has diverged)."""
    fin = isfinite(q[0]) & isfinite(q[1]) & isfinite(q[2]) & isfinite(s[0]) & isfinite(s[1])
    return fin & isfinite(u[0]) & isfinite(u[1]) & (hypot(q[0], q[1]) < radius)


# Admission, written once: plain functions on floats and arrays of floats, called as they
# are by the numpy loop (Fleet.admit, Fleet.entry_lead) and compiled into the fleet kernel.


def governed_field(x: Any, y: Any, p: Any) -> tuple[Any, Any]:
    """``lambda f`` of a reference run alone, governed (``lambda = time_scale(0)``), at
    ``(x, y)`` (the field of :meth:`ringnav.fleet.model.Fleet.entry_lead`)."""
    mu, eps, rho, sgn = p.mu, p.eps, p.rho, p.sign
    rx = x - p.cx
    ry = y - p.cy
    fx, fy = vdp_field(rx, ry, mu, eps, rho, sgn)
    omega = vdp_turn_rate(rx, ry, mu, eps, rho, sgn)
    lam = time_scale(0.0, mu, 0.0, hypot(fx, fy), omega, p.v_max, p.omega_max)
    return lam * fx, lam * fy


def arrival_lead(x: Any, y: Any, p: Any) -> Any:
    """Predicted ``dpsi - mu T`` of a reference released at ``(x, y)``, rad
    (:meth:`ringnav.fleet.model.Fleet.entry_lead` of one reference: run alone, governed,
    by RK4 until it is within ``join_band rho`` of the ring, at most two laps; its step is
    that of its own distance from the ring, :func:`ringnav.fleet.model.entry_step`)."""
    mu, rho, cx, cy, sgn = p.mu, p.rho, p.cx, p.cy, p.sign
    h = entry_step(mu, p.eps, rho, minimum(p.hold_gap, ring_offset(x, y, p)))
    band = p.join_band * rho
    horizon = entry_horizon(mu)
    psi0 = polar_phase(x, y, cx, cy, sgn)
    psi = psi0
    t_arrive = horizon
    done = ring_offset(x, y, p) <= band
    if done:
        t_arrive = 0.0
    t = 0.0
    while not done and t < horizon:
        k1x, k1y = governed_field(x, y, p)  # the field is autonomous: no stage times
        k2x, k2y = governed_field(rk4_half(x, k1x, h), rk4_half(y, k1y, h), p)
        k3x, k3y = governed_field(rk4_half(x, k2x, h), rk4_half(y, k2y, h), p)
        k4x, k4y = governed_field(rk4_full(x, k3x, h), rk4_full(y, k3y, h), p)
        x = rk4_combine(x, k1x, k2x, k3x, k4x, h)
        y = rk4_combine(y, k1y, k2y, k3y, k4y, h)
        t += h
        psi = turn_nearest(polar_phase(x, y, cx, cy, sgn), psi)
        if ring_offset(x, y, p) <= band:
            t_arrive = t
            done = True
    return psi - psi0 - mu * t_arrive


def hold_arrivals(sa: Any, sb: Any, stage: Any, lead: Any, p: Any, nr: int) -> bool:
    """An approaching reference within ``hold_gap`` of the ring holds there, and its
    :func:`arrival_lead` is computed once; whether anyone holds."""
    waiting = False
    for r in range(nr):
        if stage[r] == APPROACH and ring_offset(sa[r], sb[r], p) <= p.hold_gap:
            stage[r] = HOLD
            lead[r] = arrival_lead(sa[r], sb[r], p)
        if stage[r] == HOLD:
            waiting = True
    return waiting


def release_into_slots(psi: Any, delta: Any, order: Any, heard: Any, stage: Any, lead: Any,
                       p: Any, nr: int) -> None:  # fmt: skip
    """Release each held robot whose predicted arrival error ``wrap(e + lead)`` is in
    ``[-join_phase, 0]``, ``e`` its slot's phase error against the circular mean of the
    heard robots' shifted phases; while nobody is heard, one robot at a time."""
    any_heard = False
    sum_c = 0.0
    sum_s = 0.0
    for kk in range(nr):
        w = heard[order[kk]]
        if w > 0.0:
            any_heard = True
        s_k, c_k = sincos(psi[kk] + delta[kk])
        sum_c += w * c_k
        sum_s += w * s_k
    if not any_heard:
        release_one(heard, stage, nr)
        return
    anchor = atan2(sum_s, sum_c)
    for kk in range(nr):
        r = order[kk]
        if stage[r] == HOLD:
            arrival = wrap(wrap(psi[kk] + delta[kk] - anchor) + lead[r])
            if arrival <= 0.0 and arrival >= -p.join_phase:
                stage[r] = ADMITTED


def release_one(heard: Any, stage: Any, nr: int) -> None:
    """While nobody is heard: release the first held robot, unless the one released before
    is not heard yet."""
    for r in range(nr):
        if stage[r] == ADMITTED and heard[r] <= 0.0:
            return
    for r in range(nr):
        if stage[r] == HOLD:
            stage[r] = ADMITTED
            return


def admit(
    sa: Any, sb: Any, psi: Any, delta: Any, order: Any, heard: Any, stage: Any, lead: Any,
    p: Any, nr: int,
) -> bool:  # fmt: skip
    """The next admission ``stage``, ``lead`` (robot order; :meth:`ringnav.fleet.model.Fleet.admit`)
    from the slot phases ``psi`` and the weights ``heard``; whether anyone is still not
    admitted.

    An approaching reference within ``hold_gap`` of the ring holds there and its
    :func:`entry_lead` is computed once (:func:`hold_arrivals`). A held robot is released
    when its predicted arrival error ``wrap(e + lead)`` is in ``[-join_phase, 0]``, ``e``
    its slot's phase error against the circular mean of the heard robots' shifted phases;
    while nobody is heard, one robot at a time is released (:func:`release_into_slots`)."""
    if hold_arrivals(sa, sb, stage, lead, p, nr):
        release_into_slots(psi, delta, order, heard, stage, lead, p, nr)
    pending = False
    for r in range(nr):
        if stage[r] != ADMITTED:
            pending = True
    return pending


class Slots(NamedTuple):
    """The slots of a fleet (:meth:`Fleet.slots`): ``order[k]`` the robot in slot ``k``,
    ``delta`` each slot's phase offset, rad (the fleet kernel passes its episode's arrays,
    which have fields of the same names)."""

    order: Any
    delta: Any


def slot_phases(sa: Any, sb: Any, slots: Any, psi: Any, heard: Any, w: Any, ref_phase: Any,
                p: Any) -> tuple[int, bool]:  # fmt: skip
    """The references' ring phases ``ref_phase`` (robot order), the weights ``w`` (slot
    order) and the continuous slot phases ``psi`` (see :func:`join_step`); the most heard
    slot (0 when nobody is heard) and whether anyone is heard."""
    order, delta = slots.order, slots.delta
    nr = order.shape[0]
    any_heard = False
    best = 0
    for kk in range(nr):
        r = order[kk]
        ref_phase[r] = polar_phase(sa[r], sb[r], p.cx, p.cy, p.sign)
        psi[kk] = turn_nearest(ref_phase[r], psi[kk])
        w[kk] = heard[r]
        if w[kk] > w[best]:
            best = kk
        if w[kk] > 0.0:
            any_heard = True
    any_free = False
    for kk in range(nr):
        if w[kk] <= 0.0:
            any_free = True
    if any_free:
        anchor = psi[best] + delta[best] if any_heard else psi[0] + delta[0]
        for kk in range(nr):
            th_k = psi[kk] + delta[kk]
            if w[kk] <= 0.0:
                th_k = turn_nearest(th_k, anchor)
            psi[kk] = th_k - delta[kk]
    return best, any_heard


def join_step(
    t: Any, sa: Any, sb: Any, slots: Any, psi: Any, joined: Any, heard: Any, w: Any,
    ref_phase: Any, p: Any,
) -> None:  # fmt: skip
    """One sample's slot phases and joins at ``t``, in place, for oscillator states
    ``(sa, sb)`` (robot order) and the :class:`Slots` ``slots``.

    ``heard`` (robot order) and ``w`` (slot order) get the join weights; ``psi`` (slot
    order) the continuous slot phases, each the turn of the ring phase nearest its
    previous value, and a robot nobody hears yet put on the turn nearest its target
    (relative to the most heard robot, or to slot 0 when none is heard: it has no lap
    count of its own); ``ref_phase`` (robot order) the references' ring phases. A robot
    not joined yet (``joined`` NaN) joins now when its reference is within
    ``join_band rho`` of the ring and, once anyone is heard, within ``join_phase`` rad of
    its slot relative to the most heard robot (the first robot on the ring joins on the
    band alone)."""
    order, delta = slots.order, slots.delta
    nr = order.shape[0]
    for r in range(nr):
        heard[r] = join_weight(t, joined[r], p.join_time)
    best, any_heard = slot_phases(sa, sb, slots, psi, heard, w, ref_phase, p)
    ref_theta = psi[best] + delta[best]
    joins = False
    for kk in range(nr):
        r = order[kk]
        if joined[r] == joined[r]:
            continue
        on = on_ring(sa[r], sb[r], p)
        near = True
        if any_heard:
            near = abs(wrap(psi[kk] + delta[kk] - ref_theta)) <= p.join_phase
        if on and near:
            joined[r] = t
            joins = True
    if joins:
        for r in range(nr):
            heard[r] = join_weight(t, joined[r], p.join_time)
        for kk in range(nr):
            w[kk] = heard[order[kk]]


@dataclass(frozen=True, kw_only=True)
class Fleet:
    """What a fleet run simulates (the starts are given to :func:`~ringnav.fleet.simulate_fleet`).

    Parameters
    ----------
    oscillator : VanDerPol
        Every robot's reference oscillator (14)-(15) and its ring.
    controller : Controller
        The law applied by every robot to its own errors (22), e.g. (26)-(27).
    v_max, omega_max : float
        The governor's bounds on each reference's ``v_r`` m/s and ``|omega_r|`` rad/s (0: off).
    coupling : {"neighbours", "all"}
        Who each robot's phase consensus hears.
    gain : float
        Consensus gain ``K``, 1/s (>= 0; 0: the references are not coordinated).
    max_scale : float
        ``c`` in [0, 1): the coordination keeps ``lambda`` in ``[1 - c, 1 + c]``.
    gaps : tuple of float or None
        Target gaps, rad, robot ``i + 1`` behind robot ``i`` (sum 2 pi); None: splay.
    safety : SafetyFilter or None
        The CBF filter on the inputs (None: the nominal law's inputs are applied).
    radius : float
        Footprint radius, m (> 0): a collision is a centre distance below ``2 radius``.
    disturbances : tuple of Disturbance
        One matched disturbance per robot (empty: none).
    join_band : float
        A robot is heard by the others once its reference is within ``join_band rho``
        of the ring (> 0; a reference that starts there is heard from the start).
    join_phase : float
        ... and once it is within ``join_phase`` rad of its slot, relative to a heard
        robot (> 0; the first robot on the ring joins on the band alone).
    join_time : float
        Seconds over which a joining robot's weight ramps from 0 to 1 (>= 0).
    hold_gap : float
        Admission, m (>= 0; 0: none): an entering robot's reference is held (``lambda = 0``)
        once it is within ``hold_gap`` of the ring, and released when its predicted
        arrival on the ring falls in its slot (docs/FLEET.md, Admission). A reference that
        starts on the ring (within ``join_band rho``) is admitted from the start; one
        that starts off it but within ``hold_gap`` holds from the start.
    v_limit, omega_limit : float
        The robots' input limits ``|v|`` m/s, ``|omega|`` rad/s, applied to the law's
        inputs as :func:`~ringnav.controllers.base.limit_inputs` does (0: none).
    """

    oscillator: VanDerPol
    controller: Controller
    v_max: float = 0.0
    omega_max: float = 0.0
    coupling: Coupling = "neighbours"
    gain: float = 0.0
    max_scale: float = 0.0
    gaps: tuple[float, ...] | None = None
    safety: SafetyFilter | None = None
    radius: float = 0.15
    disturbances: tuple[Disturbance, ...] = field(default_factory=tuple)
    v_limit: float = 0.0
    omega_limit: float = 0.0
    join_band: float = 0.05
    join_phase: float = 0.1
    join_time: float = 5.0
    hold_gap: float = 0.0

    def __post_init__(self) -> None:
        require_choice("coupling", self.coupling, COUPLINGS)
        require_nonnegative("gain", self.gain)
        require_nonnegative("v_max", self.v_max)
        require_nonnegative("omega_max", self.omega_max)
        require_positive("radius", self.radius)
        require_positive("join_band", self.join_band)
        require_positive("join_phase", self.join_phase)
        require_nonnegative("join_time", self.join_time)
        require_nonnegative("hold_gap", self.hold_gap)
        require_nonnegative("v_limit", self.v_limit)
        require_nonnegative("omega_limit", self.omega_limit)
        if not 0.0 <= self.max_scale < 1.0:
            raise ConfigError("max_scale", f"must be in [0, 1), got {self.max_scale!r}")

    @property
    def ring(self) -> Ring:
        """The ring every reference circulates on."""
        return self.oscillator.ring

    def target_gaps(self, n: int) -> FloatArray:
        """Target gap ahead of each slot, rad (slot ``k`` follows slot ``k - 1``)."""
        if self.gaps is None:
            return np.full(n, TWO_PI / n)
        if len(self.gaps) != n:
            raise ConfigError("fleet.gaps", f"needs one gap per robot ({n}), got {len(self.gaps)}")
        # gaps[i]: robot i+1 behind robot i; slot k = robot k, so slot k's gap ahead is gaps[k-1].
        return np.roll(np.asarray(self.gaps, dtype=np.float64), 1)

    def slots(self, s0: FloatArray) -> tuple[np.ndarray, FloatArray, FloatArray]:
        """``(order, psi0, delta)``: the robot of each slot, the slots' continuous start
        phases and the offsets that make the target a consensus (:mod:`ringnav.fleet.phase`)."""
        n = s0.shape[0]
        psi = np.asarray(ring_phase(self.ring, s0[:, 0], s0[:, 1]))
        order = slot_order(psi, by_index=self.gaps is not None)
        delta = offsets(self.target_gaps(n))
        if self.gaps is None:
            return order, unwrap_start(psi[order]), delta
        # Explicit gaps keep the index order: each robot takes the turn of its phase
        # nearest its target, so it never goes most of a lap round to reach its slot.
        return order, nearest_turn(psi[order] + delta, psi[order][0]) - delta, delta

    def oscillator_signals(self, s: FloatArray) -> tuple[Any, Any, Any, Any, Any]:
        """``(x_r, y_r, theta_r, v_r, omega_r)`` of the un-scaled oscillator at ``s`` ``(N, 2)``."""
        r = self.ring
        return vdp_signals(s[:, 0], s[:, 1], r.cx, r.cy, self.oscillator.mu,
                           self.oscillator.eps, r.rho, r.sign)  # fmt: skip

    def consensus_inputs(
        self, psi_slots: FloatArray, order: np.ndarray, delta: FloatArray,
        heard: FloatArray | None = None,
    ) -> FloatArray:  # fmt: skip
        """The consensus input ``u_i`` of every robot (robot order) for the continuous slot
        phases ``psi_slots``; ``heard`` is each robot's weight (robot order; default: all heard)."""
        w = None if heard is None else heard[order]
        u_slots = consensus(psi_slots + delta, self.coupling, self.gain, w)
        u = np.empty_like(u_slots)
        u[order] = u_slots
        return u

    def scales(
        self, s: FloatArray, psi_slots: FloatArray, order: np.ndarray, delta: FloatArray,
        v_r: Any, omega_r: Any, heard: FloatArray | None = None,
        held: np.ndarray | None = None,
    ) -> FloatArray:  # fmt: skip
        """``lambda_i`` of every robot (robot order) at the oscillator states ``s``
        (:func:`scale`). ``heard`` is each robot's weight (robot order; default: all heard);
        a ``held`` robot's reference waits for admission (``lambda = 0``)."""
        u = self.consensus_inputs(psi_slots, order, delta, heard)
        held_ = np.zeros(u.shape, dtype=bool) if held is None else held
        return np.asarray(scale(u, held_, v_r, omega_r, self.fleet_params()))

    def phases(self, s: FloatArray, order: np.ndarray, previous: FloatArray) -> FloatArray:
        """Continuous slot phases at ``s``, each the turn of ``psi`` nearest ``previous``."""
        psi = ring_phase(self.ring, s[order, 0], s[order, 1])
        return nearest_turn(psi, previous)

    def on_ring(self, s: FloatArray) -> np.ndarray:
        """Which references are within ``join_band rho`` of the ring (:func:`on_ring`)."""
        return np.asarray(on_ring(s[:, 0], s[:, 1], self.fleet_params()))

    def reference_rhs(
        self, s: FloatArray, order: np.ndarray, delta: FloatArray, psi_prev: FloatArray,
        heard: FloatArray | None = None, held: np.ndarray | None = None,
    ) -> FloatArray:  # fmt: skip
        """``ds_i/dt = lambda_i f(s_i)``: the coupled, re-timed oscillators (robot order;
        :func:`reference_rate` of each robot's consensus input)."""
        u = self.consensus_inputs(self.phases(s, order, psi_prev), order, delta, heard)
        held_ = np.zeros(u.shape, dtype=bool) if held is None else held
        ka, kb = reference_rate(s[:, 0], s[:, 1], u, held_, self.fleet_params())
        return np.stack((ka, kb), axis=-1)

    def ring_offset(self, s: FloatArray) -> FloatArray:
        """``| |s_i - centre| - rho |``: each reference's distance from the ring, m."""
        return np.asarray(ring_offset(s[:, 0], s[:, 1], self.fleet_params()))

    def admission_start(self, s: FloatArray) -> tuple[np.ndarray, FloatArray]:
        """``(stage, lead)`` at the start (:func:`start_joins_stage`): with admission
        (``hold_gap > 0``) every robot whose reference is not on the ring is ``APPROACH``
        (it holds at once if it starts within ``hold_gap``, :meth:`admit`), the others
        ``ADMITTED``; ``lead`` is 0 until a robot holds."""
        _, stage = start_joins_stage(s[:, 0], s[:, 1], self.fleet_params())
        return np.asarray(stage, dtype=np.int8), np.zeros(s.shape[0])

    def joined_start(self, s: FloatArray) -> FloatArray:
        """When each reference at ``s`` counts as joined at the start: ``-inf`` on the ring,
        NaN (not yet) off it (:func:`start_joins_stage`)."""
        joined_at, _ = start_joins_stage(s[:, 0], s[:, 1], self.fleet_params())
        return np.asarray(joined_at, dtype=np.float64)

    def fleet_params(self) -> FleetParams:
        """The numbers of the model functions (:class:`FleetParams`)."""
        r, osc = self.ring, self.oscillator
        return FleetParams(
            mu=osc.mu, eps=osc.eps, rho=r.rho, cx=r.cx, cy=r.cy, sign=r.sign, v_max=self.v_max,
            omega_max=self.omega_max, gain=self.gain, max_scale=self.max_scale,
            all_to_all=1.0 if self.coupling == "all" else 0.0, join_band=self.join_band,
            join_phase=self.join_phase, join_time=self.join_time, hold_gap=self.hold_gap,
        )  # fmt: skip

    def entry_lead(self, s: FloatArray) -> FloatArray:
        """Predicted ``dpsi - mu T`` of references released at ``s`` ``(M, 2)``, rad
        (:func:`arrival_lead` of each)."""
        p = self.fleet_params()
        z = np.asarray(s, dtype=np.float64)
        return np.array([arrival_lead(z[i, 0], z[i, 1], p) for i in range(z.shape[0])])

    def admit(
        self, s: FloatArray, order: np.ndarray, psi_slots: FloatArray, delta: FloatArray,
        heard: FloatArray, stage: np.ndarray, lead: FloatArray,
    ) -> tuple[np.ndarray, FloatArray]:  # fmt: skip
        """The next admission ``(stage, lead)`` (robot order; :data:`APPROACH`, :data:`HOLD`,
        :data:`ADMITTED`): :func:`admit`, the compiled kernel's, on copies."""
        if self.hold_gap <= 0.0 or not np.any(stage != ADMITTED):
            return stage, lead
        new_stage = np.asarray(stage, dtype=np.int64).copy()
        new_lead = np.asarray(lead, dtype=np.float64).copy()
        z = np.asarray(s, dtype=np.float64)
        admit(
            np.ascontiguousarray(z[:, 0]), np.ascontiguousarray(z[:, 1]), psi_slots, delta,
            order, heard, new_stage, new_lead, self.fleet_params(), z.shape[0],
        )  # fmt: skip
        return new_stage.astype(stage.dtype), new_lead

    def limit(self, u: FloatArray) -> FloatArray:
        """The law's inputs ``(N, 2)`` within the robots' limits (unchanged without limits)."""
        if not (self.v_limit or self.omega_limit):
            return u
        v, w = limit_inputs(u[:, 0], u[:, 1], self.v_limit, self.omega_limit, 0.0, 1.0, 1.0)
        return np.stack((v, w), axis=-1)

    def disturbance(self, t: float, n: int) -> FloatArray:
        """``(N, 2)`` matched disturbances at ``t``."""
        if not self.disturbances:
            return np.zeros((n, 2))
        return np.stack([np.asarray(d(t), dtype=np.float64).reshape(2) for d in self.disturbances])
