"""Numerical checks of the errata listed in our reading notes of the paper.

Each function measures one claim, so the report quotes a number that a run made.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from ringnav.references.vdp import VanDerPol


def tangent_heading_at(ref: VanDerPol, x0: float, y0: float) -> float:
    """theta_r(0) from the tangent (16) read as atan2 (NOTES items 1-2), rad."""
    return float(ref.heading(np.array([x0, y0])))


def polar_rate_on_cycle(ref: VanDerPol) -> float:
    """d(polar angle)/dt on the cycle, rad/s: -mu for (14)-(15) (NOTES item 3)."""
    p = np.array([ref.ring.cx + ref.ring.rho, ref.ring.cy])
    f = ref.rhs(0.0, p)
    return float(f[1] / ref.ring.rho)


def reversed_field_escape_time(
    ref: VanDerPol, x0: float, y0: float, *, limit: float = 1e3, t_max: float = 60.0
) -> float:
    """Time for the paper's reversed field -f to carry (x0, y0) past ``limit`` m (NOTES item 4).

    NaN if it does not escape within ``t_max``.
    """

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        return np.asarray(-ref.rhs(t, z))

    def escaped(t: float, z: np.ndarray) -> float:
        return float(np.hypot(z[0] - ref.ring.cx, z[1] - ref.ring.cy) - limit)

    escaped.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (0.0, t_max), [x0, y0], events=escaped, rtol=1e-9, atol=1e-9)
    return float(sol.t_events[0][0]) if sol.t_events[0].size else math.nan


def speed_at(ref: VanDerPol, x: float, y: float) -> float:
    """Reference speed (19) at a point, m/s (NOTES item 6)."""
    return float(ref.speed(np.array([x, y])))


def errata_checks(ref: VanDerPol, x0: float, y0: float) -> dict[str, Any]:
    """All checks for one oscillator and start point."""
    return {
        "theta_r0_tangent": tangent_heading_at(ref, x0, y0),
        "theta_r0_paper": math.pi / 4,
        "polar_rate_on_cycle": polar_rate_on_cycle(ref),
        "reversed_escape_time": reversed_field_escape_time(ref, x0, y0),
        "speed_at_3rho": speed_at(ref, ref.ring.cx, ref.ring.cy + 3 * ref.ring.rho),
        "speed_on_cycle": ref.mu * ref.ring.rho,
    }
