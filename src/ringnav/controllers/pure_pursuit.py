"""Pure pursuit on the ring with Nav2's lookahead rule: a path-following baseline.

Coulter, "Implementation of the pure pursuit path tracking algorithm", CMU-RI-
TR-92-01, 1992, as implemented by Nav2's Regulated Pure Pursuit controller
(Macenski, Singh, Martin and Gines, "Regulated pure pursuit for robot path
tracking", Autonomous Robots 47, 2023). The path is the ring, traversed in
``direction``, starting at the robot's projection (the nearest ring point).

Lookahead point (the "carrot"): the first point of the path, going forward from
the projection, at distance ``L`` from the robot. With the robot at distance
``r`` from the centre, the carrot is at central angle ``alpha`` ahead of the
projection with ``|p - carrot|^2 = r^2 + rho^2 - 2 r rho cos(alpha) = L^2``. If the
robot is farther than ``L`` from the ring, no path point is at distance ``L`` and,
as in Nav2 (the first pose at or beyond the lookahead distance), the carrot is
the projection itself. If ``L > r + rho`` it is the farthest ring point.

With the carrot at ``(x_L, y_L)`` in the robot frame and ``d^2 = x_L^2 + y_L^2``,
Nav2's curvature is ``kappa = 2 y_L / d^2`` (``2 y_L / L^2`` when ``d = L``) and

    v = speed,  omega = speed * kappa.

Nav2's rotate-to-heading behaviour is kept, because without it a robot facing
away from the carrot never turns back: when the carrot's bearing exceeds
``rotate_min_angle`` the robot turns on the spot, ``v = 0``,
``omega = sign(bearing) * rotate_speed``. Nav2's other regulations (curvature
and proximity speed scaling, collision checks) are off: the ring's radius is
above their default trigger radius.

The reference state of the closed loop is ignored.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ringnav.controllers.base import PathFollower
from ringnav.core.errors import ConfigError, require_fields
from ringnav.plants.unicycle import THETA, X, Y
from ringnav.references.base import FloatArray, ReferenceSignals


@dataclass(frozen=True, slots=True, kw_only=True)
class PurePursuitController(PathFollower):
    """Pure pursuit of the ring with a fixed lookahead distance.

    ``ring`` and ``speed`` (m/s) are those of :class:`~ringnav.controllers.base.PathFollower`.

    Parameters
    ----------
    lookahead : float
        Lookahead distance ``L``, m (> 0).
    rotate_min_angle : float
        Bearing of the carrot above which the robot rotates in place, rad, in (0, pi].
    rotate_speed : float
        Turn rate when rotating in place, rad/s (> 0).
    """

    lookahead: float
    rotate_min_angle: float
    rotate_speed: float

    def __post_init__(self) -> None:
        PathFollower.__post_init__(self)
        require_fields(self, positive=("lookahead", "rotate_min_angle", "rotate_speed"))
        if self.rotate_min_angle > np.pi:
            raise ConfigError(
                "rotate_min_angle", f"must be in (0, pi], got {self.rotate_min_angle}"
            )

    def carrot(self, p: FloatArray) -> FloatArray:
        """The lookahead point (..., 2) for robot positions ``p`` (..., 2)."""
        dx, dy = p[..., 0] - self.ring.cx, p[..., 1] - self.ring.cy
        r = np.hypot(dx, dy)
        polar = np.arctan2(dy, dx)
        with np.errstate(divide="ignore", invalid="ignore"):
            cos_a = (r * r + self.ring.rho**2 - self.lookahead**2) / (2.0 * r * self.ring.rho)
        cos_a = np.where(r > 0, cos_a, 1.0)
        alpha = np.arccos(np.clip(cos_a, -1.0, 1.0))  # 0 when the ring is beyond L
        # Clockwise motion decreases the polar angle.
        ang = polar - self.ring.sign * alpha
        c = self.ring
        return np.stack((c.cx + c.rho * np.cos(ang), c.cy + c.rho * np.sin(ang)), axis=-1)

    def __call__(self, q: FloatArray, e: FloatArray, ref: ReferenceSignals, h: float) -> FloatArray:
        """Inputs ``(..., 2)`` = (v, omega) at poses ``q``."""
        del e, ref, h
        c = self.carrot(q[..., :2])
        dx, dy = c[..., 0] - q[..., X], c[..., 1] - q[..., Y]
        ct, st = np.cos(q[..., THETA]), np.sin(q[..., THETA])
        xl, yl = ct * dx + st * dy, -st * dx + ct * dy
        d2 = np.maximum(xl * xl + yl * yl, 1e-12)
        kappa = 2.0 * yl / d2
        bearing = np.arctan2(yl, xl)
        rotate = np.abs(bearing) > self.rotate_min_angle
        v = np.where(rotate, 0.0, self.speed)
        w = np.where(rotate, np.sign(bearing) * self.rotate_speed, self.speed * kappa)
        return np.stack((v, w), axis=-1)
