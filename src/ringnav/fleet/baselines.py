"""The fleet baselines of docs/FLEET.md: other ways to share one ring, run as fleets.

Every method runs through the same loop (:func:`~ringnav.fleet.simulate_fleet`),
from the same starts, with the same input limits (``Fleet.v_limit``,
``Fleet.omega_limit``), the same safety filter (on or off for all) and the same
metrics (:func:`baseline_metrics`). They differ in what each robot steers by:

``ours``
    The fleet as given: re-timed VdP references, phase consensus, law (26)-(27).
``uncoordinated``
    The same VdP references without the consensus (``gain = 0``): no spacing.
``circle-splay``
    Circle references at rate ``mu`` whose phases are assigned once, at the
    start, to the target pattern (the slots in the order of the starting
    phases, the pattern turned to the circular mean of the starts), tracked
    with law (26)-(27).
``dcf``
    The distributed circular formation of de Marina et al. (IROS 2017;
    Paparazzi ``modules/multi/dcf``): each robot follows the guiding vector
    field (:class:`~ringnav.controllers.gvf.GuidingVectorFieldController`) of a
    circle of radius ``rho + u_i``, ``u_i = k sum_j (wrap(psi_i - psi_j) -
    psi*_ij)`` over the edges of a chain of slots (a tree; on a closed ring graph
    the synchronized state is an equilibrium), at constant speed ``mu rho``.
``paley``
    The constant-speed circular-formation steering law of Sepulchre, Paley and
    Leonard (IEEE TAC 52(5) 2007 and 53(3) 2008), about the ring centre:
    ``omega_k = omega_0 (1 + kappa <r_k - c, e^{i theta_k}>) + K_p sum_m sum_j
    sin(m (theta_k - theta_j)) / (m N)``, ``m = 1 .. floor(N / 2)`` (splay; for
    explicit gaps, the synchronizing term of the shifted headings).

The gains of the baselines are matched to ours (docs/FLEET.md): the linear rate
at which their gap errors decay on the ring is ours, and the change of their
phase rate is bounded by ours (``max_scale``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any, Literal

import numpy as np

from ringnav.controllers.base import PathFollower
from ringnav.controllers.gvf import GuidingVectorFieldController
from ringnav.core.angles import wrap
from ringnav.core.errors import require_choice, require_fields
from ringnav.fleet.metrics import (
    SPACING_TOLERANCE_DEG,
    collisions,
    gap_errors,
    min_distance_series,
    settling_time,
)
from ringnav.fleet.model import Fleet
from ringnav.fleet.phase import offsets, predicted_rate, ring_phase, slot_order
from ringnav.fleet.safety import SafetyFilter
from ringnav.fleet.simulate import FleetTrajectory, simulate_fleet
from ringnav.metrics import RING_TOLERANCE
from ringnav.metrics import peak_event as _peak  # max of finite values, 0 if none
from ringnav.plants.unicycle import THETA, X, Y
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.circle import circle_signals
from ringnav.references.ring import Ring
from ringnav.sim.loop import SimConfig

#: The methods of :func:`run_method`, ours first.
METHODS: tuple[str, ...] = ("ours", "uncoordinated", "circle-splay", "dcf", "paley")

#: One line per method (the study's help and the table's legend).
METHOD_LINES: dict[str, str] = {
    "ours": "VdP references re-timed by phase consensus, law (26)-(27)",
    "uncoordinated": "VdP references, no consensus (gain 0), law (26)-(27)",
    "circle-splay": "circle references with splay phases assigned at the start, law (26)-(27)",
    "dcf": "de Marina circular-formation GVF: radius rho + u, constant speed",
    "paley": "Sepulchre-Paley-Leonard constant-speed steering, splay potential",
}

#: The communication graphs of the dcf baseline (:class:`DcfController`).
DcfGraph = Literal["chain", "ring", "all"]
DCF_GRAPHS: tuple[DcfGraph, ...] = ("chain", "ring", "all")

#: Seconds a robot stays within 1 % of rho of the ring before it counts as circulating.
SETTLE_TIME = 2.0

#: The columns of :func:`baseline_metrics`, in table order.
BASELINE_METRIC_KEYS: tuple[str, ...] = (
    "collisions",
    "min_distance",
    "time_to_spacing",
    "final_max_gap_error_deg",
    "peak_abs_v",
    "peak_abs_omega",
    "entry_overshoot",
    "peak_slowdown",
    "peak_deceleration",
    "filter_activity",
    "status",
)


@dataclass(frozen=True, slots=True, kw_only=True)
class BaselineGains:
    """The baselines' own gains (the coupling gains are matched to ours, see the module).

    Parameters
    ----------
    gvf_k_e : float
        The dcf's guiding-field gain, 1/m (> 0; the single-robot benchmark's).
    gvf_k_n : float
        The dcf's heading gain, rad/s (> 0; the single-robot benchmark's).
    paley_kappa : float
        Sepulchre-Paley-Leonard's circular-control gain ``kappa``, 1/m (> 0).
    dcf_graph : {"chain", "ring", "all"}
        The dcf's communication graph (:class:`DcfController`; ``chain``: a tree).
    """

    gvf_k_e: float = 1.0
    gvf_k_n: float = 4.0
    paley_kappa: float = 0.5
    dcf_graph: DcfGraph = "chain"

    def __post_init__(self) -> None:
        require_fields(self, positive=("gvf_k_e", "gvf_k_n", "paley_kappa"))
        require_choice("dcf_graph", self.dcf_graph, DCF_GRAPHS)


class CircleFleet(Fleet):
    """A fleet whose references are points moving round the ring at ``mu`` (no VdP).

    The reference state ``s_i`` is the point itself, ``ds_i/dt = -sign mu J (s_i - c)``;
    its signals are the circle's (:func:`~ringnav.references.circle.circle_signals`)
    at the point's polar angle, so the recorded reference stays on the ring.
    """

    def oscillator_signals(self, s: FloatArray) -> tuple[Any, Any, Any, Any, Any]:
        """The circle's ``(x_r, y_r, theta_r, v_r, omega_r)`` at the points ``s`` ``(N, 2)``."""
        r = self.ring
        phi = np.arctan2(s[:, 1] - r.cy, s[:, 0] - r.cx)
        x_r, y_r, th, v_r, w_r = circle_signals(phi, r.cx, r.cy, r.rho, self.oscillator.mu, r.sign)
        one = np.ones_like(phi)
        return x_r, y_r, th, v_r * one, w_r * one

    def scales(
        self, s: FloatArray, psi_slots: FloatArray, order: np.ndarray, delta: FloatArray,
        v_r: Any, omega_r: Any, heard: FloatArray | None = None,
        held: np.ndarray | None = None,
    ) -> FloatArray:  # fmt: skip
        """No re-timing: ``lambda = 1`` (no admission: the circle fleet is built without it)."""
        return np.ones(s.shape[0])

    def reference_rhs(
        self, s: FloatArray, order: np.ndarray, delta: FloatArray, psi_prev: FloatArray,
        heard: FloatArray | None = None, held: np.ndarray | None = None,
    ) -> FloatArray:  # fmt: skip
        """Rotation about the centre at ``-sign mu`` rad/s."""
        r = self.ring
        rate = -r.sign * self.oscillator.mu
        return np.stack((-rate * (s[:, 1] - r.cy), rate * (s[:, 0] - r.cx)), axis=-1)


def ring_points(ring: Ring, psi: FloatArray) -> FloatArray:
    """The ring points ``(N, 2)`` at the ring phases ``psi`` (counted along circulation)."""
    a = -ring.sign * psi
    return np.stack((ring.cx + ring.rho * np.cos(a), ring.cy + ring.rho * np.sin(a)), axis=-1)


def splay_phases(fleet: Fleet, q0: FloatArray) -> tuple[np.ndarray, FloatArray]:
    """``(order, psi)``: the slots of the starts and the phase assigned to each robot.

    The slots are ours (:meth:`Fleet.slots`); slot ``k`` gets ``A - delta_k``, with
    ``A`` the circular mean of ``psi_k + delta_k``: the target pattern turned to
    sit as near the starting phases as one rotation can.
    """
    ring, n = fleet.ring, q0.shape[0]
    psi0 = np.asarray(ring_phase(ring, q0[:, X], q0[:, Y]))
    order = slot_order(psi0, by_index=fleet.gaps is not None)
    delta = offsets(fleet.target_gaps(n))
    z = np.exp(1j * (psi0[order] + delta))
    anchor = float(np.angle(np.sum(z))) if abs(np.sum(z)) > 1e-9 * n else float(psi0[order][0])
    psi = np.empty(n)
    psi[order] = anchor - delta
    return order, psi


def dcf_edges(n: int, graph: str) -> list[tuple[int, int]]:
    """The edges ``(a, b)`` (slots, each pair once) of the dcf's communication graph."""
    require_choice("graph", graph, DCF_GRAPHS)
    if graph == "all":
        return [(a, b) for a in range(n) for b in range(a + 1, n)]
    edges = [(k, k - 1) for k in range(1, n)]
    if graph == "ring" and n > 2:
        edges.append((0, n - 1))
    return edges


def laplacian(n: int, edges: list[tuple[int, int]]) -> FloatArray:
    """The graph Laplacian ``(n, n)`` of ``edges``."""
    lap = np.zeros((n, n))
    for a, b in edges:
        lap[a, a] += 1.0
        lap[b, b] += 1.0
        lap[a, b] -= 1.0
        lap[b, a] -= 1.0
    return lap


@dataclass(frozen=True, slots=True, kw_only=True)
class DcfController(PathFollower):
    """de Marina's distributed circular formation on the ring, for the whole fleet at once.

    Robot ``i`` (slot ``k``) follows the guiding field of the circle of radius
    ``rho + u_i`` with ``u_i = clip(k sum_{j in N(i)} (wrap(psi_i - psi_j) - psi*_ij),
    u_min, u_max)`` (Paparazzi ``dcf.c``: ``e = atan2(...) - s td``, ``u = -s k sum e``;
    here the ring phase ``psi`` already counts along circulation, so ``s`` drops out).

    The graph: ``chain`` (slot ``k`` hears ``k - 1`` and ``k + 1``, no edge from the last
    slot to the first: a tree, as de Marina et al. require), ``ring`` (the chain closed:
    every state whose edge errors are all one multiple of ``2 pi / N`` is an equilibrium,
    the synchronized one included) or ``all``.

    Parameters
    ----------
    ring : Ring
        The ring.
    speed : float
        Constant forward speed, m/s (> 0).
    k : float
        Radius gain, m/rad (>= 0).
    u_min, u_max : float
        Bounds on the radius change, m (``u_min > -rho``).
    order : array (N,)
        The robot in each slot.
    delta : array (N,)
        The slots' target offsets (:func:`~ringnav.fleet.phase.offsets`), rad.
    graph : {"chain", "ring", "all"}
        Who hears whom (above).
    k_e, k_n : float
        The guiding field's gains, 1/m and rad/s.
    """

    k: float
    u_min: float
    u_max: float
    order: np.ndarray
    delta: FloatArray
    graph: str
    k_e: float
    k_n: float

    def radius_offsets(self, q: FloatArray) -> FloatArray:
        """``u_i`` of every robot (robot order), m."""
        n = q.shape[0]
        psi = np.asarray(ring_phase(self.ring, q[:, X], q[:, Y]))[self.order]
        e = np.zeros(n)
        for a, b in dcf_edges(n, self.graph):
            # psi*_ab = -(delta_a - delta_b), as dcf's desired sigma, in (-pi, pi].
            err = wrap(psi[a] - psi[b]) - wrap(self.delta[b] - self.delta[a])
            e[a] += err
            e[b] -= err
        u = np.empty(n)
        u[self.order] = np.clip(self.k * e, self.u_min, self.u_max)
        return u

    def step(
        self, q: FloatArray, e: FloatArray, ref: ReferenceSignals, h: float, state: None
    ) -> tuple[FloatArray, None]:
        """``(v, omega)`` of every robot: the field of its own circle (``e``, ``ref`` unused)."""
        u = self.radius_offsets(q)
        out = np.empty((q.shape[0], 2))
        for i, du in enumerate(u):
            gvf = GuidingVectorFieldController(
                ring=self.ring.with_radius(self.ring.rho + float(du)), speed=self.speed,
                k_e=self.k_e, k_n=self.k_n,
            )  # fmt: skip
            out[i] = gvf(q[i], e[i], ref, h)
        return out, None


@dataclass(frozen=True, slots=True, kw_only=True)
class PaleyController(PathFollower):
    """Sepulchre-Paley-Leonard circular formation at constant speed, about the ring centre.

    ``omega_k = omega_0 (1 + kappa <r_k - c, e^{i theta_k}>) + clip(p_k, -b, b)`` with
    ``omega_0 = -sign mu`` (the ring's turn rate: radius ``speed / |omega_0| = rho``).
    Without ``shift`` (splay) the phase term is ``p_k = -K_p dU/dtheta_k = K_p
    sum_{m=1}^{N/2} sum_j sin(m (theta_k - theta_j)) / (m N)``, the descent of
    ``U = sum_m N |p_m|^2 / (2 m^2)`` (``p_m`` the m-th moment of the headings), which is
    least exactly at the splay (in any order of the robots). With ``shift`` (explicit
    gaps) it is the synchronizing term of the shifted headings ``theta~_k = theta_k -
    shift_k``: ``p_k = K_p sum_j sin(theta~_j - theta~_k) / N``, the ascent of
    ``N |p_1(theta~)|^2 / 2``, which is greatest exactly when every ``theta~`` is one.

    Parameters
    ----------
    ring : Ring
        Its centre is the beacon; its radius and direction set ``omega_0``.
    speed : float
        Constant forward speed, m/s (> 0).
    omega0 : float
        ``omega_0``, rad/s (its sign is the direction of turn).
    kappa : float
        Circular-control gain, 1/m (> 0).
    k_phase : float
        ``K_p``, rad/s (>= 0).
    bound : float
        ``b``, rad/s: the largest change of the turn rate the phase term may make.
    shift : array (N,) or None
        Per robot, the heading offset of its target pattern, rad (None: splay).
    """

    omega0: float
    kappa: float
    k_phase: float
    bound: float
    shift: FloatArray | None = None

    def phase_term(self, theta: FloatArray) -> FloatArray:
        """``clip(p_k, -b, b)``, rad/s, of the headings ``theta`` ``(N,)``."""
        n = theta.shape[0]
        if self.shift is not None:
            th = theta - self.shift
            p = np.sum(np.sin(th[None, :] - th[:, None]), axis=1) / n
        else:
            diff = theta[:, None] - theta[None, :]
            p = np.zeros(n)
            for m in range(1, n // 2 + 1):
                p += np.sum(np.sin(m * diff), axis=1) / (m * n)
        return np.asarray(np.clip(self.k_phase * p, -self.bound, self.bound))

    def step(
        self, q: FloatArray, e: FloatArray, ref: ReferenceSignals, h: float, state: None
    ) -> tuple[FloatArray, None]:
        """``(v, omega)`` of every robot (``e``, ``ref`` unused)."""
        del e, ref, h, state
        th = q[:, THETA]
        radial = (q[:, X] - self.ring.cx) * np.cos(th) + (q[:, Y] - self.ring.cy) * np.sin(th)
        omega = self.omega0 * (1.0 + self.kappa * radial) + self.phase_term(th)
        return np.stack((np.full_like(omega, self.speed), omega), axis=-1), None


def coupling_degree(fleet: Fleet, n: int) -> int:
    """``d``: how many robots each robot hears in our consensus."""
    return 2 if fleet.coupling == "neighbours" and n > 2 else max(1, n - 1)


def method_setup(
    method: str, fleet: Fleet, q0: FloatArray, s0: FloatArray, gains: BaselineGains
) -> tuple[Fleet, FloatArray]:
    """The fleet and the reference states that run ``method`` from ``q0`` (``s0``: ours)."""
    require_choice("method", method, METHODS)
    n = q0.shape[0]
    ring, mu = fleet.ring, fleet.oscillator.mu
    if method == "ours":
        return fleet, s0
    if method == "uncoordinated":
        return replace(fleet, gain=0.0), s0
    circle = CircleFleet(**{f.name: getattr(fleet, f.name) for f in fields(fleet)})
    circle = replace(circle, gain=0.0, hold_gap=0.0)  # a circle point is never held
    if method == "circle-splay":
        _, psi = splay_phases(fleet, q0)
        return circle, ring_points(ring, psi)
    s_near = ring_points(ring, np.asarray(ring_phase(ring, q0[:, X], q0[:, Y])))
    c, speed = fleet.max_scale, mu * ring.rho
    if method == "dcf":
        order = slot_order(np.asarray(ring_phase(ring, q0[:, X], q0[:, Y])), fleet.gaps is not None)
        # On a circle of radius rho + u the phase rate is mu rho / (rho + u) ~ mu (1 - u / rho),
        # so unsaturated dpsi/dt = mu 1 - (mu k / rho) L psi~: k makes the slowest mode decay
        # at our rate, and the bounds keep the phase rate within [1 - c, 1 + c] mu, as ours.
        k = 0.0
        if n > 1:
            lam2 = np.sort(np.linalg.eigvalsh(laplacian(n, dcf_edges(n, gains.dcf_graph))))[1]
            k = ring.rho * predicted_rate(n, fleet.coupling, fleet.gain) / (mu * lam2)
        law: Any = DcfController(
            ring=ring, speed=speed, k=float(k),
            u_min=ring.rho * (1.0 / (1.0 + c) - 1.0), u_max=ring.rho * (1.0 / (1.0 - c) - 1.0),
            order=order, delta=offsets(fleet.target_gaps(n)), graph=gains.dcf_graph,
            k_e=gains.gvf_k_e, k_n=gains.gvf_k_n,
        )  # fmt: skip
        return replace(circle, controller=law), s_near
    # Linearized at the target every mode of the phase term decays at K_p / 2 (splay) or K_p
    # (shifted synchrony): K_p matches our slowest rate. The term changes the turn rate by at
    # most c mu, as ours changes the phase rate.
    rate = predicted_rate(n, fleet.coupling, fleet.gain) if n > 1 else 0.0
    shift = None
    if fleet.gaps is not None:
        order, _, delta = fleet.slots(s0)
        shift = np.empty(n)
        shift[order] = ring.sign * delta  # theta = -sign psi + const on the circle
    law = PaleyController(
        ring=ring, speed=speed, omega0=-ring.sign * mu, kappa=gains.paley_kappa,
        k_phase=rate if shift is not None else 2.0 * rate, bound=c * mu, shift=shift,
    )  # fmt: skip
    return replace(circle, controller=law), s_near


def run_method(
    method: str,
    fleet: Fleet,
    q0: FloatArray,
    s0: FloatArray,
    config: SimConfig,
    *,
    safety: SafetyFilter | None,
    gains: BaselineGains | None = None,
) -> FleetTrajectory:
    """Run ``method`` from the poses ``q0`` with the filter ``safety`` (None: off) for every method.

    ``fleet`` and ``s0`` are ours (as :func:`~ringnav.scenarios.build_fleet.build_fleet`
    makes them); the limits, disturbances, ring and coupling gain are taken from it.
    """
    setup, s = method_setup(method, replace(fleet, safety=safety), q0, s0, gains or BaselineGains())
    return simulate_fleet(setup, q0, s, config, params={"method": method})


def _after_arrival(r_err: FloatArray, tol: float) -> np.ndarray:
    """``(N, n)``: True from each robot's first sample within ``tol`` of the ring on."""
    inside = r_err < tol
    return np.asarray(np.cumsum(inside, axis=1) > 0)


def _settled(r_err: FloatArray, tol: float, samples: int) -> np.ndarray:
    """``(N, n)``: True where a robot has been within ``tol`` of the ring for the last
    ``samples`` samples (this one included), or since the start (a robot that starts
    on the ring circulates from the start)."""
    inside = (r_err < tol).astype(np.int64)
    c = np.cumsum(inside, axis=1)
    run = c.copy()
    run[:, samples:] -= c[:, :-samples]  # samples within tol in the window ending here
    full = run >= samples
    head = min(samples - 1, c.shape[1])
    full[:, :head] = c[:, :head] == np.arange(1, head + 1)
    return np.asarray(full)


def circulating_robots(traj: FleetTrajectory, ring: Ring) -> np.ndarray:
    """``(N, n)``: where a robot circulates in :func:`baseline_metrics`' sense."""
    sig, t = traj.signals, traj.t
    r_err = np.abs(np.hypot(sig["x"] - ring.cx, sig["y"] - ring.cy) - ring.rho)
    r_err = np.where(np.isfinite(r_err), r_err, np.inf)
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    return _settled(r_err, RING_TOLERANCE * ring.rho, max(1, round(SETTLE_TIME / dt)))


def robot_slowdowns(traj: FleetTrajectory, *, ring: Ring, mu: float) -> FloatArray:
    """Each robot's ``peak_slowdown`` (:func:`baseline_metrics`), m/s, ``(N,)``."""
    slow = np.where(circulating_robots(traj, ring), mu * ring.rho - traj.signals["v"], np.nan)
    return np.array([max(0.0, _peak(row)) for row in slow])


def spacing_errors(traj: FleetTrajectory, ring: Ring) -> FloatArray:
    """Largest gap error over time, deg, ``(n_samples,)``.

    Explicit gaps: slot by slot (:func:`~ringnav.fleet.metrics.gap_errors`; the order
    is part of the target). Splay: the gaps between robots next to each other on the
    ring now, whatever their order, since an even spacing in another order is as good
    (the Paley law does not keep the order).
    """
    n = traj.n_robots
    if n < 2:
        return np.zeros(traj.t.shape)
    if not np.allclose(traj.target_gaps, traj.target_gaps[0]):
        return np.asarray(np.degrees(np.max(np.abs(gap_errors(traj, ring)), axis=0)))
    sig = traj.signals
    psi = np.sort(np.mod(ring_phase(ring, sig["x"], sig["y"]), 2.0 * math.pi), axis=0)
    gaps = np.diff(np.concatenate((psi, psi[:1] + 2.0 * math.pi)), axis=0)
    return np.asarray(np.degrees(np.max(np.abs(gaps - 2.0 * math.pi / n), axis=0)))


def baseline_metrics(traj: FleetTrajectory, *, ring: Ring, mu: float) -> dict[str, Any]:
    """The columns of the baselines' table (:data:`BASELINE_METRIC_KEYS`) for one run.

    The same for every method, from the robots' own motion and applied inputs (not
    their references, which the dcf and Paley laws do not have):

    * ``time_to_spacing``: the first time after which the largest gap error
      (:func:`spacing_errors`) stays within +-2 deg to the end (NaN if it does not
      end there); ``final_max_gap_error_deg`` its value at the end;
    * ``peak_abs_v``/``peak_abs_omega``: over every robot and sample;
    * ``entry_overshoot``: after a robot first comes within 1 % of rho of the ring,
      its largest distance from the ring (m; NaN if none arrives);
    * ``peak_slowdown`` (largest ``mu rho - v``, m/s) and ``peak_deceleration``
      (largest ``-dv/dt`` over a sample, m/s^2) of robots circulating: within 1 % of
      rho of the ring for the last :data:`SETTLE_TIME` s (for the deceleration, at
      the start of the sample);
    * ``collisions``, ``min_distance``, ``filter_activity``, ``status``: as
      :func:`~ringnav.fleet.metrics.fleet_metrics`.
    """
    sig, t = traj.signals, traj.t
    ok = np.all(np.isfinite(sig["x"]), axis=0)
    err = spacing_errors(traj, ring)
    r_err = np.abs(np.hypot(sig["x"] - ring.cx, sig["y"] - ring.cy) - ring.rho)
    r_err = np.where(np.isfinite(r_err), r_err, np.inf)
    after = _after_arrival(r_err, RING_TOLERANCE * ring.rho)
    circ = circulating_robots(traj, ring)
    v = sig["v"]
    decel = np.full(v.shape, np.nan)
    if t.size > 1:
        decel[:, 1:] = -np.diff(v, axis=1) / np.diff(t)
    was = np.zeros_like(circ)
    was[:, 1:] = circ[:, :-1]  # circulating when the step to this sample began
    dmin = min_distance_series(traj)
    return {
        "collisions": collisions(traj),
        "min_distance": float(np.nanmin(dmin)),
        "time_to_spacing": settling_time(t[ok], err[ok], SPACING_TOLERANCE_DEG),
        "final_max_gap_error_deg": float(err[ok][-1]),
        "peak_abs_v": _peak(np.abs(v)),
        "peak_abs_omega": _peak(np.abs(sig["omega"])),
        "entry_overshoot": _peak(np.where(after, r_err, np.nan)) if after.any() else math.nan,
        "peak_slowdown": max(0.0, _peak(np.where(circ, mu * ring.rho - v, np.nan))),
        "peak_deceleration": max(0.0, _peak(np.where(was, decel, np.nan))),
        "filter_activity": float(np.nanmean(sig["filtered"])),
        "status": traj.status,
    }


__all__ = [
    "BASELINE_METRIC_KEYS",
    "DCF_GRAPHS",
    "METHODS",
    "METHOD_LINES",
    "SETTLE_TIME",
    "BaselineGains",
    "CircleFleet",
    "DcfController",
    "PaleyController",
    "baseline_metrics",
    "circulating_robots",
    "dcf_edges",
    "method_setup",
    "robot_slowdowns",
    "run_method",
    "spacing_errors",
    "splay_phases",
]
