"""The metrics of a fleet run: spacing, distances, collisions, the filter, imposed slow-downs.

Gaps are measured on the robots' own polar angles about the ring centre (and,
for the law's claim, on the references'), slot by slot, against the target
gap ahead of each slot; errors are wrapped to (-pi, pi].
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ringnav.core.elementary import wrap
from ringnav.fleet.model import ring_offset
from ringnav.fleet.phase import ring_phase
from ringnav.fleet.simulate import FleetTrajectory
from ringnav.metrics import RING_TOLERANCE, compute_metrics
from ringnav.metrics import peak_event as _peak  # max of finite values, 0 if none
from ringnav.references.base import FloatArray
from ringnav.references.ring import Ring

#: Spacing tolerance of ``time_to_spacing``, deg.
SPACING_TOLERANCE_DEG = 2.0

#: The metrics of :func:`fleet_metrics` that the compiled fleet kernel streams too
#: (:data:`ringnav.fleet.kernel.KERNEL_METRICS`, its column order).
STREAMED_FLEET_METRICS: tuple[str, ...] = (
    "final_max_gap_error_deg",
    "time_to_spacing",
    "final_max_ref_gap_error_deg",
    "min_distance",
    "collisions",
    "filter_activity",
    "filter_infeasible_samples",
    "min_lambda",
    "max_lambda",
    "peak_slowdown_circulating",
    "peak_deceleration_circulating",
    "peak_filter_speed_cut",
)

#: The keys of :func:`fleet_metrics` (besides ``robots``), in the order of ``metrics.json``.
FLEET_METRIC_KEYS: tuple[str, ...] = ("n_robots", *STREAMED_FLEET_METRICS, "status")


# The formulas of the metrics, written once: plain arithmetic on floats and arrays, called
# on a run's arrays here (:func:`fleet_metrics`) and on each sample's floats by the compiled
# fleet kernel, which streams the metrics (:mod:`ringnav.fleet.kernel`, ``stream_*``).


def gap_error(ahead: Any, behind: Any, target: Any) -> Any:
    """The gap error ``wrap(psi_ahead - psi_behind - target)`` of a slot whose ring phase is
    ``behind`` and the slot ahead's ``ahead``, against its target gap, rad."""
    return wrap(ahead - behind - target)


def contact_bound(radius: Any) -> Any:
    """The squared centre distance below which two footprints of ``radius`` m overlap, m^2."""
    return (2.0 * radius) * (2.0 * radius)


def in_contact(dx: Any, dy: Any, bound: Any) -> tuple[Any, Any]:
    """``(d2, contact)``: the squared centre distance of two robots whose centres are
    ``(dx, dy)`` apart, and whether their footprints overlap (``bound``: :func:`contact_bound`)."""
    d2 = dx * dx + dy * dy
    return d2, d2 < bound


def circulates(x: Any, y: Any, x_r: Any, y_r: Any, heard: Any, ring: Any) -> Any:
    """Whether a robot circulates: fully heard by the others (so not still timing its own
    entry) with the robot at ``(x, y)`` and its reference at ``(x_r, y_r)`` within
    :data:`~ringnav.metrics.RING_TOLERANCE` rho of the ring."""
    tol = RING_TOLERANCE * ring.rho
    on = ring_offset(x, y, ring) <= tol
    return on & (ring_offset(x_r, y_r, ring) <= tol) & (heard >= 1.0)


def slowdown(v_r: Any, mu: Any, rho: Any) -> Any:
    """The slow-down ``mu rho - v_r`` of a reference, m/s (the law bounds it by ``c mu rho``)."""
    return mu * rho - v_r


def speed_cut(v_nom: Any, v: Any) -> Any:
    """The speed ``v_nom - v`` the filter took off the law's input, m/s."""
    return v_nom - v


def deceleration(v_r: Any, v_prev: Any, t: Any, t_prev: Any) -> Any:
    """``-dv_r/dt`` between two samples, m/s^2."""
    return -(v_r - v_prev) / (t - t_prev)


def gap_errors(traj: FleetTrajectory, ring: Ring, *, reference: bool = False) -> FloatArray:
    """Gap error ahead of each slot over time, ``(N, n_samples)``, rad in (-pi, pi]."""
    x, y = ("x_r", "y_r") if reference else ("x", "y")
    psi = np.asarray(ring_phase(ring, traj.signals[x], traj.signals[y]))[traj.order]
    return np.asarray(gap_error(np.roll(psi, 1, axis=0), psi, traj.target_gaps[:, None]))


def pair_distances(traj: FleetTrajectory) -> FloatArray:
    """Centre distances of every pair over time, ``(n_pairs, n_samples)``, m."""
    i, j = np.triu_indices(traj.n_robots, 1)
    x, y = traj.signals["x"], traj.signals["y"]
    return np.asarray(np.hypot(x[i] - x[j], y[i] - y[j]))


def min_distance_series(traj: FleetTrajectory) -> FloatArray:
    """The smallest centre distance over the pairs at each sample, m (inf for one robot)."""
    d = pair_distances(traj)
    return np.min(d, axis=0) if d.size else np.full(traj.t.shape, np.inf)


def settling_time(t: FloatArray, err: FloatArray, tol: float) -> float:
    """The first time after which ``err <= tol`` holds to the end (NaN if not at the end)."""
    bad = ~(err <= tol)
    if bad[-1]:
        return math.nan
    last = np.flatnonzero(bad)
    return float(t[0] if last.size == 0 else t[last[-1] + 1])


def collisions(traj: FleetTrajectory) -> int:
    """Contacts: the times a pair's centre distance drops below ``2 radius`` (onsets)."""
    i, j = np.triu_indices(traj.n_robots, 1)
    x, y = traj.signals["x"], traj.signals["y"]
    _, contact = in_contact(x[i] - x[j], y[i] - y[j], contact_bound(traj.radius))
    inside = np.asarray(contact)
    if inside.size == 0:
        return 0
    onsets = inside[:, 1:] & ~inside[:, :-1]
    return int(np.sum(inside[:, 0]) + np.sum(onsets))


def circulating(traj: FleetTrajectory, ring: Ring) -> np.ndarray:
    """Where a robot circulates, ``(N, n_samples)``: fully heard by the others (so not still
    timing its own entry) with the robot and its reference within 1 % of rho of the ring."""
    sig = traj.signals
    return np.asarray(circulates(sig["x"], sig["y"], sig["x_r"], sig["y_r"], sig["heard"], ring))


def fleet_metrics(traj: FleetTrajectory, *, ring: Ring, mu: float) -> dict[str, Any]:
    """The fleet's metrics and, under ``robots``, each robot's single-run metrics.

    ``peak_slowdown_circulating`` is the largest ``mu rho - v_r`` of a circulating
    robot's reference (m/s; the law bounds it by ``c mu rho``);
    ``peak_deceleration_circulating`` the largest ``-dv_r/dt`` there (m/s^2);
    ``peak_filter_speed_cut`` the largest ``v_nom - v`` the filter imposed on a
    circulating robot (m/s).
    """
    sig, t = traj.signals, traj.t
    n = traj.n_robots
    err = np.degrees(np.max(np.abs(gap_errors(traj, ring)), axis=0)) if n > 1 else np.zeros(t.shape)
    err_r = (
        np.degrees(np.max(np.abs(gap_errors(traj, ring, reference=True)), axis=0))
        if n > 1 else np.zeros(t.shape)
    )  # fmt: skip
    dmin = min_distance_series(traj)
    circ = circulating(traj, ring)
    v_r = sig["v_r"]
    decel = np.full(v_r.shape, np.nan)
    if t.size > 1:
        decel[:, 1:] = deceleration(v_r[:, 1:], v_r[:, :-1], t[1:], t[:-1])
    both = circ.copy()
    both[:, 1:] &= circ[:, :-1]
    slow = np.where(circ, slowdown(v_r, mu, ring.rho), np.nan)
    cut = np.where(circ, speed_cut(sig["v_nom"], sig["v"]), np.nan)
    lam = sig["lambda"][np.isfinite(sig["lambda"])]
    out: dict[str, Any] = {
        "n_robots": n,
        "final_max_gap_error_deg": float(err[-1]),
        "time_to_spacing": settling_time(t, err, SPACING_TOLERANCE_DEG),
        "final_max_ref_gap_error_deg": float(err_r[-1]),
        "min_distance": float(np.min(dmin)),
        "collisions": collisions(traj),
        "filter_activity": float(np.nanmean(sig["filtered"])),
        "filter_infeasible_samples": int(np.nansum(sig["infeasible"])),
        "min_lambda": float(np.min(lam)) if lam.size else math.nan,
        "max_lambda": float(np.max(lam)) if lam.size else math.nan,
        "peak_slowdown_circulating": _peak(slow),
        "peak_deceleration_circulating": _peak(np.where(both, decel, np.nan)),
        "peak_filter_speed_cut": _peak(cut),
        "status": traj.status,
    }
    out["robots"] = [compute_metrics(traj.robot(i), ring=ring) for i in range(n)]
    return out


#: The columns of ``fleet.csv`` (:func:`fleet_series`), each with its unit in
#: :mod:`ringnav.core.units`.
FLEET_SERIES: tuple[str, ...] = (
    "t", "max_gap_error_deg", "max_ref_gap_error_deg", "min_distance", "filtered_robots",
)  # fmt: skip


def fleet_series(traj: FleetTrajectory, ring: Ring) -> dict[str, FloatArray]:
    """The fleet's own time series: max gap error (robots, references), deg; min distance, m."""
    n = traj.n_robots
    zero = np.zeros(traj.t.shape)
    return {
        "t": traj.t,
        "max_gap_error_deg": np.degrees(np.max(np.abs(gap_errors(traj, ring)), axis=0))
        if n > 1 else zero,
        "max_ref_gap_error_deg": np.degrees(
            np.max(np.abs(gap_errors(traj, ring, reference=True)), axis=0)
        ) if n > 1 else zero,
        "min_distance": min_distance_series(traj),
        "filtered_robots": np.nansum(traj.signals["filtered"], axis=0),
    }  # fmt: skip
