"""Metrics of a runtime run: the estimator against ground truth, the robot's own view
of its errors, the first-seconds peaks the paper's Section 6 quotes, the watchdog."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ringnav.metrics import TRANSIENT_WINDOW, peak_abs
from ringnav.sim.trajectory import Trajectory

#: The keys of :func:`runtime_metrics`, in order.
RUNTIME_METRIC_KEYS: tuple[str, ...] = (
    "peak_pos_error_5s",
    "peak_abs_e3_5s",
    "peak_abs_e1_hat",
    "peak_abs_e2_hat",
    "peak_abs_e3_hat",
    "peak_pos_error_5s_hat",
    "est_pos_error_max",
    "est_pos_error_rms",
    "est_pos_error_final",
    "est_theta_error_max",
    "est_theta_error_final",
    "watchdog_stops",
    "watchdog_time",
    "gyro_bias_estimate",
)


def runtime_metrics(traj: Trajectory) -> dict[str, Any]:
    """Extra keys for ``metrics.json`` of a runtime run.

    ``peak_pos_error_5s`` and ``peak_abs_e3_5s`` are the peaks of |e1|+|e2| and
    |e3| over the first 5 s (true errors), ``*_hat`` the same quantities as the
    robot's estimate saw them (what an experiment reports); ``est_pos_error_*``
    and ``est_theta_error_*`` the estimator's error against ground truth;
    ``watchdog_stops`` the number of stops and ``watchdog_time`` the seconds
    spent stopped.
    """
    t = traj.t
    sig = traj.signals
    first = t < TRANSIENT_WINDOW
    pos = np.abs(sig["e1"]) + np.abs(sig["e2"])
    pos_hat = np.abs(sig["e1_hat"]) + np.abs(sig["e2_hat"])
    ep = np.asarray(sig["est_pos_error"])
    et = np.asarray(sig["est_theta_error"])
    stops = sum(1 for e in traj.events if e.kind == "watchdog_stop")
    out = {
        "peak_pos_error_5s": peak_abs(pos[first]),
        "peak_abs_e3_5s": peak_abs(np.asarray(sig["e3"])[first]),
        "peak_abs_e1_hat": peak_abs(np.asarray(sig["e1_hat"])),
        "peak_abs_e2_hat": peak_abs(np.asarray(sig["e2_hat"])),
        "peak_abs_e3_hat": peak_abs(np.asarray(sig["e3_hat"])),
        "peak_pos_error_5s_hat": peak_abs(pos_hat[first]),
        "est_pos_error_max": peak_abs(ep),
        "est_pos_error_rms": float(np.sqrt(np.nanmean(ep**2))) if ep.size else math.nan,
        "est_pos_error_final": float(ep[-1]),
        "est_theta_error_max": peak_abs(et),
        "est_theta_error_final": float(et[-1]),
        "watchdog_stops": stops,
        "watchdog_time": float(np.nansum(sig["watchdog"]) * traj.dt),
        "gyro_bias_estimate": float(traj.params.get("runtime.gyro_bias_estimate", math.nan)),
    }
    assert tuple(out) == RUNTIME_METRIC_KEYS
    return out
