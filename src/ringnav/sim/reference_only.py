"""Integrate a reference generator on its own (the phase portrait of Fig. 1)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ringnav.core.angles import nearest_turn
from ringnav.references.base import FloatArray, Reference
from ringnav.sim.loop import SimConfig
from ringnav.sim.rk4 import rk4_step
from ringnav.sim.trajectory import STATUS_DIVERGED, STATUS_OK, Trajectory

REFERENCE_SIGNALS = ("t", "x_r", "y_r", "theta_r", "v_r", "omega_r")
#: A reference this far from the origin, m, has run away (as in :class:`~ringnav.sim.SimConfig`).
DIVERGENCE_RADIUS = 1e6


def simulate_reference(
    reference: Reference,
    s0: FloatArray,
    config: SimConfig,
    *,
    params: Mapping[str, Any] | None = None,
) -> Trajectory:
    """RK4 solution of the reference generator alone, sampled every ``config.dt``.

    The result carries only the reference signals ``t, x_r, y_r, theta_r, v_r,
    omega_r`` (theta_r continuous).
    """
    n, dt = config.n_steps, config.dt
    h = dt / config.substeps
    s = reference.normalize(np.asarray(s0, dtype=np.float64).copy())
    out = {k: np.full((*s.shape[:-1], n + 1), np.nan) for k in REFERENCE_SIGNALS}
    out["t"] = np.arange(n + 1) * dt
    prev: FloatArray | None = None
    status, message = STATUS_OK, "completed"
    for k in range(n + 1):
        t = k * dt
        with np.errstate(all="ignore"):
            sig = reference.signals(t, s)
        if not np.all(np.isfinite(sig.x_r) & np.isfinite(sig.y_r)) or np.any(
            np.hypot(sig.x_r, sig.y_r) >= DIVERGENCE_RADIUS
        ):
            # A VdP started far from its ring with a large eps runs away: stop, as the
            # closed-loop engines do (the samples from here on stay NaN).
            status = STATUS_DIVERGED
            message = f"reference non-finite or beyond {DIVERGENCE_RADIUS:g} m at t = {t:g} s"
            break
        theta = sig.theta_r if prev is None else nearest_turn(sig.theta_r, prev)
        prev = theta
        out["x_r"][..., k] = sig.x_r
        out["y_r"][..., k] = sig.y_r
        out["theta_r"][..., k] = theta
        out["v_r"][..., k] = sig.v_r
        out["omega_r"][..., k] = sig.omega_r
        with np.errstate(all="ignore"):
            for j in range(config.substeps):
                s = rk4_step(reference.rhs, t + j * h, s, h)
        s = reference.normalize(s)
    return Trajectory(signals=out, status=status, message=message, params=dict(params or {}))
