"""One sample of the fleet's coordination: who is heard, the re-timed references, law, filter.

This is the per-sample block of the fleet engine's loop
(:func:`~ringnav.fleet.simulate.simulate_fleet`, which feeds it the true poses of
the N unicycles (1)-(3)), for loops where something else moves the robots: the
replica's runtime (:mod:`ringnav.runtime.fleet`) feeds it each robot's own
odometry + gyro estimate. ``tests/fleet/test_coordinate.py`` checks that a loop
built on it reproduces the fleet engine bit for bit. Given the poses ``q`` and
the oscillator states ``s`` at ``t`` it

1. updates the join bookkeeping (the weights with which the robots are heard, and
   who joins now), the continuous slot phases and the admission stages
   (:meth:`~ringnav.fleet.model.Fleet.admit`: who is held outside the ring),
2. evaluates each reference re-timed by its ``lambda_i``
   (:meth:`~ringnav.fleet.model.Fleet.scales`),
3. computes the errors (22) and the law (any
   :class:`~ringnav.controllers.base.Controller`) on ``q``, limits its inputs to
   the robots' limits and passes them through the CBF filter (if any).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ringnav.controllers.errors import body_frame_errors
from ringnav.fleet.model import HOLD, Fleet, Slots, join_step, retime
from ringnav.references.base import FloatArray, ReferenceSignals


@dataclass(frozen=True, slots=True)
class Coordinated:
    """What one sample of :func:`coordinate` decided (arrays in robot order).

    ``heard`` the join weights, ``psi`` the slot phases (slot order), ``joined_at``
    when each robot joined (NaN: not yet), ``stage``/``lead`` the admission
    stages and leads (:meth:`~ringnav.fleet.model.Fleet.admit`), ``held`` who is
    held (its reference stands still: pass it to ``reference_rhs``), ``lam`` the
    time scalings, ``sig`` the re-timed reference signals, ``e`` the errors (22) on the given poses,
    ``u_nom`` the law's inputs within the robots' limits, ``u`` the filtered
    inputs, ``changed``/``infeasible`` the filter's flags and ``cstate`` the law's
    state for the next sample.
    """

    heard: FloatArray
    psi: FloatArray
    joined_at: FloatArray
    stage: np.ndarray
    lead: FloatArray
    held: np.ndarray
    lam: FloatArray
    sig: ReferenceSignals
    e: FloatArray
    u_nom: FloatArray
    u: FloatArray
    changed: np.ndarray
    infeasible: np.ndarray
    cstate: Any

    @property
    def joins(self) -> Joins:
        """The join and admission state for the next sample."""
        return Joins(psi=self.psi, joined_at=self.joined_at, stage=self.stage, lead=self.lead)


class Joins(NamedTuple):
    """The join and admission state a fleet loop carries from sample to sample: the slot
    phases ``psi`` (slot order), the join times ``joined_at`` (NaN: not yet), the admission
    ``stage`` and ``lead`` (:meth:`~ringnav.fleet.model.Fleet.admission_start` at the start)."""

    psi: FloatArray
    joined_at: FloatArray
    stage: np.ndarray
    lead: FloatArray


def start_joins(fleet: Fleet, s: FloatArray) -> tuple[FloatArray, Joins, Slots]:
    """The phases of the references at ``s`` ``(N, 2)`` (slot order), their join and
    admission state at the start (a reference on the ring is heard from the start, the
    others join later) and the slots (:meth:`~ringnav.fleet.model.Fleet.slots`)."""
    order, psi, delta = fleet.slots(s)
    return psi, Joins(psi, fleet.joined_start(s), *fleet.admission_start(s)), Slots(order, delta)


def coordinate(
    fleet: Fleet,
    t: float,
    q: FloatArray,
    s: FloatArray,
    *,
    joins: Joins,
    slots: Slots,
    cstate: Any,
    dt: float,
) -> Coordinated:
    """The fleet's decision at ``t`` for poses ``q`` ``(N, 3)``, oscillator states ``s`` ``(N, 2)``.

    ``joins`` is the join and admission state so far (:class:`Joins`; the previous
    sample's :attr:`Coordinated.joins`), ``slots`` the slots and offsets of
    :meth:`~ringnav.fleet.model.Fleet.slots`, ``cstate`` the law's state and ``dt`` the
    sample period, s.
    """
    n = s.shape[0]
    order, delta = slots.order, slots.delta
    stage, lead = joins.stage, joins.lead
    psi = np.array(joins.psi, dtype=np.float64)
    joined_at = np.array(joins.joined_at, dtype=np.float64)
    heard, w, ref_phase = np.empty(n), np.empty(n), np.empty(n)
    z = np.asarray(s, dtype=np.float64)
    join_step(
        t, np.ascontiguousarray(z[:, 0]), np.ascontiguousarray(z[:, 1]), slots,
        psi, joined_at, heard, w, ref_phase, fleet.fleet_params(),
    )  # fmt: skip
    stage, lead = fleet.admit(s, order, psi, delta, heard, stage, lead)
    held = stage == HOLD
    # The Fleet's methods (a baseline fleet has its own references), and the kernel's retime.
    x_r, y_r, theta_r, v_r0, omega_r0 = fleet.oscillator_signals(s)
    lam = fleet.scales(s, psi, order, delta, v_r0, omega_r0, heard, held)
    v_r, omega_r = retime(lam, v_r0, omega_r0)
    sig = ReferenceSignals(
        x_r=np.asarray(x_r), y_r=np.asarray(y_r), theta_r=np.asarray(theta_r),
        v_r=np.asarray(v_r), omega_r=np.asarray(omega_r),
    )  # fmt: skip
    e = body_frame_errors(q, sig.x_r, sig.y_r, sig.theta_r)
    u_law, cstate = fleet.controller.step(q, e, sig, dt, cstate)
    u_nom = fleet.limit(u_law)
    n_rob = q.shape[0]
    if fleet.safety is not None:
        u, changed, infeasible = fleet.safety.apply(q, u_nom)
    else:
        u, changed, infeasible = u_nom, np.zeros(n_rob, bool), np.zeros(n_rob, bool)
    return Coordinated(
        heard=heard, psi=psi, joined_at=joined_at, stage=stage, lead=lead, held=held, lam=lam,
        sig=sig, e=e, u_nom=u_nom, u=u, changed=changed, infeasible=infeasible, cstate=cstate,
    )  # fmt: skip
