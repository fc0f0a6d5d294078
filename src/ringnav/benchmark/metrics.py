"""Per-run metrics of the entry benchmark, computed on a whole batch at once.

All functions take a batch :class:`~ringnav.sim.Trajectory` (signals of shape
``(N, n_samples)``) and return one value per run.
"""

from __future__ import annotations

import numpy as np

from ringnav.controllers.base import InputLimits
from ringnav.metrics import RING_TOLERANCE
from ringnav.references.base import FloatArray
from ringnav.references.ring import Ring
from ringnav.sim.trajectory import Trajectory

#: Column order of the per-run table (after the start description).
RUN_METRICS: tuple[str, ...] = (
    "success",
    "time_to_ring",
    "peak_dist_after_reach",
    "peak_abs_v",
    "peak_abs_omega",
    "effort_v2",
    "effort_omega2",
    "tv_v",
    "tv_omega",
    "saturated_s",
    "final_radius_error",
    "residual_last_quarter",
    "circulation",
)

#: Relative slack for deciding that a limited input sits on its bound.
_ON_BOUND = 1e-9


def ring_distance(traj: Trajectory, ring: Ring) -> FloatArray:
    """``| |p - c| - rho |`` at every sample, m, shape ``(N, n)``."""
    return np.asarray(np.abs(ring.radius_error(traj.x, traj.y)))


def _first_index(mask: np.ndarray) -> np.ndarray:
    # Index of the first True along the last axis; n when there is none.
    n = mask.shape[-1]
    return np.where(mask.any(axis=-1), np.argmax(mask, axis=-1), n)


def saturated(u_v: FloatArray, u_w: FloatArray, limits: InputLimits) -> np.ndarray:
    """True where the held command lies on one of the robot's limits."""
    on = np.abs(u_v) >= limits.max_v * (1 - _ON_BOUND)
    on |= np.abs(u_w) >= limits.max_omega * (1 - _ON_BOUND)
    if limits.max_wheel_speed is not None:
        wheel = (np.abs(u_v) + 0.5 * limits.wheel_separation * np.abs(u_w)) / limits.wheel_radius
        on |= wheel >= limits.max_wheel_speed * (1 - _ON_BOUND)
    return np.asarray(on)


def run_metrics(traj: Trajectory, *, ring: Ring, limits: InputLimits) -> dict[str, np.ndarray]:
    """Every metric of :data:`RUN_METRICS`, one value per run.

    ``time_to_ring``: first time after which the distance from the ring stays
    below ``RING_TOLERANCE * rho`` (1 %) to the end; NaN if it never settles.
    ``peak_dist_after_reach``: largest distance from the ring after the robot first
    comes within that tolerance (the overshoot of the entry); NaN if it never does.
    ``effort_*``: integrals of ``v^2`` and ``omega^2`` (rectangle rule, as the
    inputs are held). ``tv_*``: total variation ``sum |u_{k+1} - u_k|``.
    ``saturated_s``: seconds during which the held command sits on a limit.
    ``success``: distance from the ring below the tolerance at the end, and the
    run did not diverge. ``residual_last_quarter``: largest distance from the ring
    over the last quarter of the run (the band a persistent disturbance leaves).
    ``circulation``: swept direction over the last tenth.
    """
    t = traj.t
    dt = traj.dt
    n = t.size
    dist = ring_distance(traj, ring)
    tol = RING_TOLERANCE * ring.rho
    inside = dist < tol
    first = _first_index(inside)
    after = np.arange(n) >= first[..., None]
    peak_after = np.where(first < n, np.nanmax(np.where(after, dist, -np.inf), axis=-1), np.nan)
    outside = ~inside
    last_out = np.where(outside.any(axis=-1), n - 1 - np.argmax(outside[..., ::-1], axis=-1), -1)
    ttr = np.where(last_out < n - 1, t[np.minimum(last_out + 1, n - 1)], np.nan)
    v, w = traj.v, traj.omega
    status_ok = np.asarray(traj.status) == "ok"
    tail = slice(n - max(2, n // 10), n)
    phi = np.unwrap(ring.polar_angle(traj.x[..., tail], traj.y[..., tail]), axis=-1)
    swept = phi[..., -1] - phi[..., 0]
    circ = np.where(swept > 0, "ccw", np.where(swept < 0, "cw", "none"))
    return {
        "success": np.asarray(inside[..., -1] & status_ok),
        "time_to_ring": np.asarray(ttr, dtype=np.float64),
        "peak_dist_after_reach": np.asarray(peak_after, dtype=np.float64),
        "peak_abs_v": np.nanmax(np.abs(v), axis=-1),
        "peak_abs_omega": np.nanmax(np.abs(w), axis=-1),
        "effort_v2": np.nansum(v[..., :-1] ** 2, axis=-1) * dt,
        "effort_omega2": np.nansum(w[..., :-1] ** 2, axis=-1) * dt,
        "tv_v": np.nansum(np.abs(np.diff(v, axis=-1)), axis=-1),
        "tv_omega": np.nansum(np.abs(np.diff(w, axis=-1)), axis=-1),
        "saturated_s": np.sum(saturated(v[..., :-1], w[..., :-1], limits), axis=-1) * dt,
        "final_radius_error": dist[..., -1],
        "residual_last_quarter": np.nanmax(dist[..., n - max(1, n // 4) :], axis=-1),
        "circulation": np.asarray(circ),
    }
