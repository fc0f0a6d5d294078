"""Scalar metrics of a run, as written to ``metrics.json``.

Every function takes a single-run :class:`~ringnav.sim.Trajectory` and the
:class:`~ringnav.references.Ring` it should reach (its centre and radius; the
direction is measured, not assumed).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from ringnav.core.jsonio import strict
from ringnav.references.base import FloatArray
from ringnav.references.ring import Ring
from ringnav.sim.trajectory import Trajectory

#: The keys of :func:`compute_metrics`, in the order of ``metrics.json``.
METRIC_KEYS: tuple[str, ...] = (
    "peak_abs_v",
    "peak_abs_omega",
    "peak_abs_e1",
    "peak_abs_e2",
    "peak_abs_e3",
    "peak_pos_error",
    "iae_pos_5s",
    "iae_e3_5s",
    "final_abs_e1",
    "final_abs_e2",
    "final_abs_e3",
    "final_radius_error",
    "time_to_ring",
    "circulation",
    "status",
)

#: The keys of :func:`reference_metrics` (the oscillator alone), in order.
REFERENCE_METRIC_KEYS: tuple[str, ...] = (
    "peak_v_r",
    "peak_abs_omega_r",
    "final_radius_error",
    "time_to_ring",
    "circulation",
    "period",
    "status",
)

#: Fraction of rho within which the robot counts as on the ring.
RING_TOLERANCE = 0.01
#: Window over which the transient integrals of the paper's Fig. 8 are taken, s.
TRANSIENT_WINDOW = 5.0


def radius_error(traj: Trajectory, ring: Ring) -> FloatArray:
    """``| distance of the robot from the centre - rho |`` at every sample, m."""
    return np.asarray(np.abs(ring.radius_error(traj.x, traj.y)))


def time_to_ring(t: FloatArray, err: FloatArray, tol: float) -> float:
    """First time after which ``err`` stays below ``tol``; NaN if it never settles."""
    outside = np.flatnonzero(~(err < tol))
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return float(t[last + 1]) if last + 1 < t.size else math.nan


def circulation(traj: Trajectory, ring: Ring) -> str:
    """``cw`` or ``ccw`` from the robot's swept polar angle over the last tenth of the run."""
    return swept_direction(traj.x, traj.y, ring)


def swept_direction(x: FloatArray, y: FloatArray, ring: Ring) -> str:
    """``cw``, ``ccw`` (or ``none``) from the polar angle swept over the last tenth of a path."""
    n = x.size
    tail = slice(n - max(2, n // 10), n)
    phi = np.unwrap(ring.polar_angle(x[tail], y[tail]))
    swept = float(phi[-1] - phi[0])
    if not math.isfinite(swept) or swept == 0.0:
        return "none"
    return "ccw" if swept > 0 else "cw"


def peak(a: FloatArray) -> float:
    """The largest value of ``a``, NaNs skipped; NaN (without numpy's warning) when every
    value is NaN, as for a run that diverged at its first sample."""
    return float(np.nanmax(a)) if np.any(~np.isnan(a)) else math.nan


def peak_abs(a: FloatArray) -> float:
    """The largest ``|a|``, NaNs skipped; NaN when ``a`` is empty or has no finite value
    (an estimate that was never formed)."""
    a = np.asarray(a)
    return float(np.nanmax(np.abs(a))) if a.size and np.any(np.isfinite(a)) else math.nan


def peak_event(a: FloatArray) -> float:
    """The largest finite value of ``a``; 0.0 when there is none (the event, a slowdown
    or a cut, never happened: NaN marks the samples where it cannot)."""
    a = a[np.isfinite(a)]
    return float(np.max(a)) if a.size else 0.0


def _integral(t: FloatArray, f: FloatArray, t_end: float) -> float:
    # Rectangle rule matching the zero-order hold of the sampled signals.
    mask = t < t_end
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    return float(np.sum(f[mask]) * dt)


def compute_metrics(traj: Trajectory, *, ring: Ring) -> dict[str, Any]:
    """Every metric of ``metrics.json`` for one run (NaN where a diverged run has none).

    Keys: ``peak_abs_v``, ``peak_abs_omega``, ``peak_abs_e1``, ``peak_abs_e2``,
    ``peak_abs_e3``, ``peak_pos_error`` (max of |e1|+|e2|), ``iae_pos_5s`` and
    ``iae_e3_5s`` (integrals over the first 5 s), ``final_abs_e1/e2/e3``,
    ``final_radius_error``, ``time_to_ring`` (radius error below 1% of rho for
    good), ``circulation``, ``status``.
    """
    # A run that diverged at its first sample has only NaN: its peaks are NaN, quietly.
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return _metrics(traj, ring)


def _metrics(traj: Trajectory, ring: Ring) -> dict[str, Any]:
    """The metrics of :func:`compute_metrics`, warnings not silenced."""
    t = traj.t
    e1, e2, e3 = np.abs(traj.e1), np.abs(traj.e2), np.abs(traj.e3)
    pos = e1 + e2
    rerr = radius_error(traj, ring)
    out: dict[str, Any] = {
        "peak_abs_v": peak(np.abs(traj.v)),
        "peak_abs_omega": peak(np.abs(traj.omega)),
        "peak_abs_e1": peak(e1),
        "peak_abs_e2": peak(e2),
        "peak_abs_e3": peak(e3),
        "peak_pos_error": peak(pos),
        "iae_pos_5s": _integral(t, pos, TRANSIENT_WINDOW),
        "iae_e3_5s": _integral(t, e3, TRANSIENT_WINDOW),
        "final_abs_e1": float(e1[-1]),
        "final_abs_e2": float(e2[-1]),
        "final_abs_e3": float(e3[-1]),
        "final_radius_error": float(rerr[-1]),
        "time_to_ring": time_to_ring(t, rerr, RING_TOLERANCE * ring.rho),
        "circulation": circulation(traj, ring),
        "status": str(traj.status),
    }
    assert tuple(out) == METRIC_KEYS
    return out


def jsonable(metrics: dict[str, Any]) -> dict[str, Any]:
    """Replace non-finite floats by None for standard JSON (:func:`~ringnav.core.jsonio.strict`)."""
    out: dict[str, Any] = strict(metrics)
    return out


def reference_metrics(traj: Trajectory, *, ring: Ring) -> dict[str, Any]:
    """Metrics of a reference-only run (Fig. 1): how the oscillator reaches its cycle.

    Keys: ``peak_v_r``, ``peak_abs_omega_r``, ``final_radius_error``,
    ``time_to_ring`` (of the reference), ``circulation``, ``period`` (time of the
    last full revolution, s) and ``status``.
    """
    t = traj.t
    rerr = np.abs(ring.radius_error(traj.x_r, traj.y_r))
    phi = np.unwrap(ring.polar_angle(traj.x_r, traj.y_r))
    turns = (phi - phi[-1]) / (2 * np.pi)
    back = np.flatnonzero(np.abs(turns) >= 1.0)
    period = float(t[-1] - t[back[-1]]) if back.size else math.nan
    out = {
        "peak_v_r": float(np.max(traj.v_r)),
        "peak_abs_omega_r": float(np.max(np.abs(traj.omega_r))),
        "final_radius_error": float(rerr[-1]),
        "time_to_ring": time_to_ring(t, rerr, RING_TOLERANCE * ring.rho),
        "circulation": swept_direction(traj.x_r, traj.y_r, ring),
        "period": period,
        "status": str(traj.status),
    }
    assert tuple(out) == REFERENCE_METRIC_KEYS
    return out
