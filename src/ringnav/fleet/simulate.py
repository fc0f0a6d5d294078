"""The fleet's sampled-data loop, and the record of a fleet run.

The timing is the single robot's (:mod:`ringnav.sim.sampled`): at each sample
``t_k = k dt`` every robot reads its pose and its reference, computes (22) and
its law, the safety filter corrects the inputs where a barrier condition
needs it, and the inputs are held until ``t_{k+1}``. Between samples the N
robots (1)-(3) and the N coupled, re-timed oscillators are integrated together
with the RK4 step of :mod:`ringnav.sim.rk4`. With one robot (or no coupling and
robots far apart) the arithmetic is the single-robot numpy engine's, bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ringnav.controllers.errors import E1, E2, E3
from ringnav.core.angles import nearest_turn, wrap
from ringnav.core.errors import ConfigError
from ringnav.core.progress import Progress
from ringnav.fleet.coordinate import Coordinated, Joins, coordinate, start_joins
from ringnav.fleet.model import Fleet, Slots, healthy
from ringnav.plants.unicycle import THETA, X, Y, unicycle_rhs
from ringnav.references.base import FloatArray
from ringnav.sim.loop import SimConfig
from ringnav.sim.rk4 import rk4_step
from ringnav.sim.trajectory import SIGNALS, STATUS_DIVERGED, STATUS_OK, Trajectory

#: The per-robot signals of a fleet run: the single run's, and the fleet's own.
FLEET_SIGNALS: tuple[str, ...] = (
    *SIGNALS[1:],
    "lambda",
    "v_nom",
    "omega_nom",
    "filtered",
    "infeasible",
    "heard",
)


@dataclass(frozen=True, kw_only=True)
class FleetTrajectory:
    """A fleet run: per-robot signals of shape ``(N, n_samples)`` and the slots.

    Attributes
    ----------
    t : array (n_samples,)
        Sample times, s.
    signals : mapping
        Every name of :data:`FLEET_SIGNALS` to an ``(N, n_samples)`` array
        (``filtered``, ``infeasible``: 1.0 where the filter changed the input /
        found no input in the box that keeps every barrier condition; ``heard``:
        the weight with which the others hear the robot's phase).
    order : array (N,)
        The robot in each slot (slot 0 leads).
    target_gaps : array (N,)
        Target gap ahead of each slot, rad.
    radius : float
        Footprint radius, m.
    safe_distance : float or None
        The distance the filter keeps between projection points, m (None: no filter).
    status, message, params
        As :class:`~ringnav.sim.trajectory.Trajectory`.
    """

    t: FloatArray
    signals: Mapping[str, FloatArray]
    order: np.ndarray
    target_gaps: FloatArray
    radius: float
    safe_distance: float | None = None
    status: str = STATUS_OK
    message: str = ""
    params: Mapping[str, Any] = field(default_factory=dict)

    @property
    def n_robots(self) -> int:
        """N."""
        return int(self.order.shape[0])

    @property
    def ok(self) -> bool:
        """True when the run finished without diverging."""
        return self.status == STATUS_OK

    def robot(self, i: int) -> Trajectory:
        """Robot ``i`` as a single-run :class:`~ringnav.sim.trajectory.Trajectory`."""
        sig = {name: self.signals[name][i] for name in SIGNALS[1:]}
        return Trajectory(
            signals={"t": self.t, **sig}, status=self.status, message=self.message,
            params=self.params,
        )  # fmt: skip


def simulate_fleet(
    fleet: Fleet,
    q0: FloatArray,
    s0: FloatArray,
    config: SimConfig,
    *,
    params: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
) -> FleetTrajectory:
    """Run the fleet from robot poses ``q0`` ``(N, 3)`` and oscillator states ``s0`` ``(N, 2)``."""
    q0 = np.asarray(q0, dtype=np.float64)
    s0 = np.asarray(s0, dtype=np.float64)
    if q0.ndim != 2 or q0.shape[1] != 3 or s0.shape != (q0.shape[0], 2):
        raise ConfigError("fleet.starts", f"need (N, 3) poses and (N, 2) references, got "
                          f"{q0.shape} and {s0.shape}")  # fmt: skip
    if config.record_every != 1:
        raise ConfigError("sim.record_every", "the fleet engine records every sample; set it to 1")
    with np.errstate(all="ignore"):
        return _run(fleet, q0, s0, config, dict(params or {}), progress)


@dataclass(frozen=True, slots=True)
class FleetState:
    """The numpy fleet loop's state at sample ``k`` (``t = k dt``): the robots' poses ``q``
    ``(N, 3)`` (headings wrapped), the oscillator states ``s`` ``(N, 2)``, the join and
    admission state ``joins`` and the law's state ``cstate`` (see :func:`fleet_init`)."""

    k: int
    q: FloatArray
    s: FloatArray
    joins: Joins
    cstate: Any


def fleet_init(fleet: Fleet, q0: FloatArray, s0: FloatArray) -> tuple[FleetState, Slots]:
    """The state at sample 0 of the fleet started from poses ``q0`` and oscillator states
    ``s0``, and its slots (fixed for the run).

    With :func:`fleet_decide` and :func:`fleet_advance` this is the loop of
    :func:`simulate_fleet` one sample at a time, for a driver that steps the fleet itself
    (an environment may replace the decision's inputs ``u`` before it advances)."""
    _, joins, slots = start_joins(fleet, s0)
    cstate = fleet.controller.init((q0.shape[0],))
    return FleetState(k=0, q=q0.copy(), s=s0.copy(), joins=joins, cstate=cstate), slots


def fleet_decide(fleet: Fleet, state: FleetState, slots: Slots, dt: float) -> Coordinated:
    """The fleet's decision at the sample of ``state``
    (:func:`~ringnav.fleet.coordinate.coordinate`: joins, admission, the re-timed
    references, the law, the limits and the filter)."""
    return coordinate(
        fleet, state.k * dt, state.q, state.s, joins=state.joins, slots=slots,
        cstate=state.cstate, dt=dt,
    )  # fmt: skip


def fleet_advance(
    fleet: Fleet, state: FleetState, slots: Slots, c: Coordinated, config: SimConfig
) -> FleetState:
    """The state at the next sample: the decision ``c``'s inputs ``c.u`` held over the
    period, ``config.substeps`` RK4 steps of the N unicycles (1)-(3) and the N coupled
    oscillators together (:meth:`~ringnav.fleet.model.Fleet.reference_rhs`)."""
    n_rob = state.q.shape[0]
    t, h = state.k * config.dt, config.dt / config.substeps
    u, psi, heard, held = c.u, c.joins.psi, c.heard, c.held

    def rhs(tau: float, z: FloatArray) -> FloatArray:
        return np.concatenate(
            (
                unicycle_rhs(z[:, :3], u, fleet.disturbance(tau, n_rob)),
                fleet.reference_rhs(z[:, 3:], slots.order, slots.delta, psi, heard, held),
            ),
            axis=-1,
        )

    z = np.concatenate((state.q, state.s), axis=-1)
    for j in range(config.substeps):
        z = rk4_step(rhs, t + j * h, z, h)
    q = z[:, :3].copy()
    q[:, THETA] = wrap(q[:, THETA])
    return FleetState(k=state.k + 1, q=q, s=z[:, 3:], joins=c.joins, cstate=c.cstate)


def _run(
    fleet: Fleet,
    q0: FloatArray,
    s0: FloatArray,
    config: SimConfig,
    params: dict[str, Any],
    progress: Progress | None,
) -> FleetTrajectory:
    ctrl = fleet.controller
    n_rob = q0.shape[0]
    n, dt = config.n_steps, config.dt
    state, slots = fleet_init(fleet, q0, s0)
    out = {name: np.full((n_rob, n + 1), np.nan) for name in FLEET_SIGNALS}
    theta_prev = state.q[:, THETA].copy()
    theta_r_prev: FloatArray | None = None
    report_every = max(1, n // 100)
    status, message = STATUS_OK, "completed"

    for k in range(n + 1):
        t = k * dt
        q = state.q
        c = fleet_decide(fleet, state, slots, dt)
        sig, e, u = c.sig, c.e, c.u
        d = fleet.disturbance(t, n_rob)
        theta_c = nearest_turn(q[:, THETA], theta_prev)
        theta_r_c = sig.theta_r if theta_r_prev is None else nearest_turn(sig.theta_r, theta_r_prev)
        theta_prev, theta_r_prev = theta_c, theta_r_c
        row = {
            "x": q[:, X], "y": q[:, Y], "theta": theta_c, "x_r": sig.x_r, "y_r": sig.y_r,
            "theta_r": theta_r_c, "v_r": sig.v_r, "omega_r": sig.omega_r, "e1": e[:, E1],
            "e2": e[:, E2], "e3": e[:, E3], "v": u[:, 0], "omega": u[:, 1], "d1": d[:, 0],
            "d2": d[:, 1], "V": ctrl.lyapunov(e), "lambda": c.lam, "v_nom": c.u_nom[:, 0],
            "omega_nom": c.u_nom[:, 1], "filtered": c.changed, "infeasible": c.infeasible,
            "heard": c.heard,
        }  # fmt: skip
        for name, value in row.items():
            out[name][:, k] = value
        if not _healthy(q, state.s, u, config.divergence_radius):
            status = STATUS_DIVERGED
            message = (
                f"diverged at t = {t:g} s (non-finite state or beyond "
                f"{config.divergence_radius:g} m)"
            )
            break
        if k == n:
            break
        state = fleet_advance(fleet, state, slots, c, config)
        if progress is not None and k % report_every == 0:
            progress(k, n)
    if progress is not None:
        progress(n, n)
    return fleet_record(fleet, out, dt, slots.order, status, message, params)


def fleet_record(
    fleet: Fleet,
    signals: Mapping[str, FloatArray],
    dt: float,
    order: np.ndarray,
    status: str,
    message: str,
    params: Mapping[str, Any],
) -> FleetTrajectory:
    """The :class:`FleetTrajectory` of ``fleet`` from its recorded ``signals`` (every sample,
    ``dt`` s apart) and slots ``order`` (the numpy loop's and the replica runtime's)."""
    n_samples = next(iter(signals.values())).shape[1]
    return FleetTrajectory(
        t=np.asarray(np.arange(n_samples) * dt, dtype=np.float64),
        signals=signals,
        order=order,
        target_gaps=fleet.target_gaps(order.shape[0]),
        radius=fleet.radius,
        safe_distance=None if fleet.safety is None else fleet.safety.safe_distance,
        status=status,
        message=message,
        params=dict(params),
    )


def _healthy(q: FloatArray, s: FloatArray, u: FloatArray, radius: float) -> bool:
    return bool(np.all(healthy(q.T, s.T, u.T, radius)))
