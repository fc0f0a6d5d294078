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

from dataclasses import dataclass

import numpy as np

from ringnav.angles import wrap
from ringnav.errors import require_finite, require_nonnegative, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.lanes import LaneChangingVanDerPol
from ringnav.references.vdp import VanDerPol

X, Y, THETA, ARC, MODE, V_EXIT, KAPPA0, CLOCK, PHI_PREV = range(9)

RingReference = VanDerPol | LaneChangingVanDerPol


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
        require_finite("maneuver.exit_angle", self.angle)
        require_nonnegative("maneuver.exit_after", self.after)
        require_positive("maneuver.exit_ramp", self.ramp)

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

    def _kappa(self, state: FloatArray) -> FloatArray:
        return np.asarray(state[..., KAPPA0] * np.clip(1.0 - state[..., ARC] / self.ramp, 0.0, 1.0))

    def rhs(self, t: float | FloatArray, state: FloatArray) -> FloatArray:
        """Ring dynamics in mode 0, clothoid-then-straight kinematics in mode 1."""
        exiting = state[..., MODE] > 0.5
        ring = self.ring.rhs(t, state[..., :2])
        v = state[..., V_EXIT]
        th = state[..., THETA]
        out = np.zeros_like(state)
        out[..., X] = np.where(exiting, v * np.cos(th), ring[..., 0])
        out[..., Y] = np.where(exiting, v * np.sin(th), ring[..., 1])
        out[..., THETA] = np.where(exiting, self._kappa(state) * v, 0.0)
        out[..., ARC] = np.where(exiting, v, 0.0)
        out[..., CLOCK] = 1.0
        return out

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """The ring's signals before the exit, the exit path's after."""
        exiting = state[..., MODE] > 0.5
        ring = self.ring.signals(t, state[..., :2])
        v = state[..., V_EXIT]
        return ReferenceSignals(
            x_r=np.asarray(state[..., X], dtype=np.float64),
            y_r=np.asarray(state[..., Y], dtype=np.float64),
            theta_r=np.where(exiting, wrap(state[..., THETA]), ring.theta_r),
            v_r=np.where(exiting, v, ring.v_r),
            omega_r=np.where(exiting, self._kappa(state) * v, ring.omega_r),
        )

    def normalize(self, state: FloatArray) -> FloatArray:
        """Once per sample: detect the exit crossing and switch; wrap the heading."""
        out = np.array(state, dtype=np.float64, copy=True)
        around = self.ring.ring  # the Ring (its centre) of the circulating reference
        phi = around.polar_angle(out[..., X], out[..., Y])
        before = wrap(out[..., PHI_PREV] - self.angle)
        now = wrap(phi - self.angle)
        crossed = (np.sign(before) != np.sign(now)) & (np.abs(before - now) < np.pi)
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
