"""Leaving the ring: a hybrid reference that exits along the tangent through a clothoid.

The paper's future work asks for "safe transitions from the stabilized limit
cycle to exit trajectories". The reference here circulates with a ring
generator (the VdP oscillator, possibly with lane changes) until it passes the
exit's polar angle after a given time; it then leaves on a clothoid whose
curvature falls linearly from the ring's to zero over ``ramp`` metres, and goes
on straight at the speed it had. Position, heading and turn rate are all
continuous through the switch, so the tracking errors see no jump.

State (last axis): ``x, y`` (position), ``theta`` (heading after the exit),
``arc`` (distance along the exit), ``mode`` (0 on the ring, 1 exiting),
``v_exit``, ``kappa0`` (speed and curvature at the switch), ``clock`` (time),
``phi_prev`` (polar angle at the previous sample, to detect the crossing).
The switch is a discrete update at the control sample (``normalize``), so its
timing resolution is the control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ringnav.core.angles import wrap
from ringnav.core.elementary import clip, sign, sincos
from ringnav.core.errors import require_finite, require_nonnegative, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.lanes import LaneChangingVanDerPol
from ringnav.references.vdp import VanDerPol

X, Y, THETA, ARC, MODE, V_EXIT, KAPPA0, CLOCK, PHI_PREV = range(9)

RingReference = VanDerPol | LaneChangingVanDerPol


def exit_curvature(kappa0: Any, arc: Any, ramp: Any) -> Any:
    """Curvature of the exit path ``arc`` metres after the switch: the clothoid from
    ``kappa0`` to zero over ``ramp`` metres, then straight."""
    return kappa0 * clip(1.0 - arc / ramp, 0.0, 1.0)


def exit_field(theta: Any, arc: Any, v: Any, kappa0: Any, ramp: Any) -> tuple[Any, Any, Any, Any]:
    """Derivatives of ``(x, y, theta, arc)`` along the exit path at speed ``v``."""
    s, c = sincos(theta)
    return v * c, v * s, exit_curvature(kappa0, arc, ramp) * v, v


def exit_signals(
    x: Any, y: Any, theta: Any, arc: Any, v: Any, kappa0: Any, ramp: Any
) -> tuple[Any, Any, Any, Any, Any]:
    """``(x_r, y_r, theta_r, v_r, omega_r)`` of the reference on the exit path."""
    return x, y, wrap(theta), v, exit_curvature(kappa0, arc, ramp) * v


def exit_crossed(phi_prev: Any, phi: Any, angle: Any) -> Any:
    """True where the polar angle went from ``phi_prev`` to ``phi`` across ``angle``
    (a change of sign of the wrapped difference that is not the jump at +-pi)."""
    before = wrap(phi_prev - angle)
    now = wrap(phi - angle)
    return (sign(before) != sign(now)) & (abs(before - now) < math.pi)


@dataclass(frozen=True, slots=True, kw_only=True)
class RingExit:
    """A ring reference that exits tangentially at a polar angle.

    Parameters
    ----------
    ring : VanDerPol or LaneChangingVanDerPol
        The reference while circulating.
    angle : float
        Polar angle of the exit around the ring centre, rad.
    after : float
        Earliest exit time, s (>= 0): the first crossing of ``angle`` after it.
    ramp : float
        Length of the clothoid from the ring's curvature to straight, m (> 0).
    """

    ring: RingReference
    angle: float
    after: float = 0.0
    ramp: float = 1.0

    def __post_init__(self) -> None:
        require_finite("angle", self.angle)
        require_nonnegative("after", self.after)
        require_positive("ramp", self.ramp)

    @property
    def state_dim(self) -> int:
        """Nine values (see the module docstring)."""
        return 9

    def initial_state(self, ring_state: FloatArray) -> FloatArray:
        """The hybrid state on the ring at ``ring_state = (x_r, y_r)``."""
        rs = np.asarray(ring_state, dtype=np.float64)
        out = np.zeros((*rs.shape[:-1], 9))
        out[..., X] = rs[..., 0]
        out[..., Y] = rs[..., 1]
        around = self.ring.ring  # the Ring (its centre) of the circulating reference
        out[..., PHI_PREV] = around.polar_angle(rs[..., 0], rs[..., 1])
        return out

    def rhs(self, t: float | FloatArray, state: FloatArray) -> FloatArray:
        """Ring dynamics in mode 0, clothoid-then-straight kinematics in mode 1
        (:func:`exit_field`)."""
        exiting = state[..., MODE] > 0.5
        ring = self.ring.rhs(t, state[..., :2])
        dx, dy, dth, darc = exit_field(
            state[..., THETA], state[..., ARC], state[..., V_EXIT], state[..., KAPPA0], self.ramp
        )
        out = np.zeros_like(state)
        out[..., X] = np.where(exiting, dx, ring[..., 0])
        out[..., Y] = np.where(exiting, dy, ring[..., 1])
        out[..., THETA] = np.where(exiting, dth, 0.0)
        out[..., ARC] = np.where(exiting, darc, 0.0)
        out[..., CLOCK] = 1.0
        return out

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """The ring's signals before the exit, the exit path's after (:func:`exit_signals`)."""
        exiting = state[..., MODE] > 0.5
        ring = self.ring.signals(t, state[..., :2])
        _, _, theta_r, v_r, omega_r = exit_signals(
            state[..., X], state[..., Y], state[..., THETA], state[..., ARC],
            state[..., V_EXIT], state[..., KAPPA0], self.ramp,
        )  # fmt: skip
        return ReferenceSignals(
            x_r=np.asarray(state[..., X], dtype=np.float64),
            y_r=np.asarray(state[..., Y], dtype=np.float64),
            theta_r=np.where(exiting, theta_r, ring.theta_r),
            v_r=np.where(exiting, v_r, ring.v_r),
            omega_r=np.where(exiting, omega_r, ring.omega_r),
        )

    def normalize(self, state: FloatArray) -> FloatArray:
        """Once per sample: detect the exit crossing and switch; wrap the heading."""
        out = np.array(state, dtype=np.float64, copy=True)
        around = self.ring.ring  # the Ring (its centre) of the circulating reference
        phi = around.polar_angle(out[..., X], out[..., Y])
        crossed = exit_crossed(out[..., PHI_PREV], phi, self.angle)
        switch = (out[..., MODE] < 0.5) & (out[..., CLOCK] >= self.after) & crossed
        if np.any(switch):
            ring = self.ring.signals(out[..., CLOCK], out[..., :2])
            out[..., THETA] = np.where(switch, ring.theta_r, out[..., THETA])
            out[..., V_EXIT] = np.where(switch, ring.v_r, out[..., V_EXIT])
            out[..., KAPPA0] = np.where(switch, ring.omega_r / ring.v_r, out[..., KAPPA0])
            out[..., MODE] = np.where(switch, 1.0, out[..., MODE])
        out[..., PHI_PREV] = phi
        out[..., THETA] = wrap(out[..., THETA])
        return out
