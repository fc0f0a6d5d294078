"""Guiding-vector-field path following on the ring: a path-following baseline.

Kapitanyuk, Proskurnikov and Cao, "A guiding vector field algorithm for path
following control of nonholonomic mobile robots", IEEE Transactions on Control
Systems Technology 26(4), 2018 (arXiv:1610.04391). The path is the zero level
set of a smooth function; here

    phi(p) = (|p - c|^2 - rho^2) / (2 rho),   n = grad(phi) = (p - c) / rho,

a polynomial (so its Hessian ``I / rho`` is constant) that equals the signed
distance ``r - rho`` to first order near the ring, so ``k_e`` is in 1/m. The
guiding field and its normalized direction are

    chi = s_d E n - k_e phi n,    m_d = chi / |chi|,

with ``E = [[0, 1], [-1, 0]]`` (``E n`` is the tangent) and ``s_d = +1`` for
clockwise, ``-1`` for counter-clockwise circulation. ``|chi| = |n| sqrt(1 + k_e^2
phi^2)`` vanishes only at the centre. The robot drives at a chosen constant
forward speed ``v = s`` and turns with

    omega = omega_d + k_n (m x m_d),

where ``m = (cos theta, sin theta)``, ``a x b = a_x b_y - a_y b_x`` and
``omega_d`` is the rate of change of the desired direction along the motion:
with ``J = d chi / d p = (s_d E - k_e phi I) / rho - k_e n n^T`` and the
nominal velocity ``dp/dt = s m``,

    omega_d = (chi x (J dp/dt)) / |chi|^2.

This is the paper's heading controller (its Theorem 2) written with the planar
cross product: ``m x m_d = sin(theta_d - theta)``.

The reference state of the closed loop is ignored; the ring is given by this
controller's own parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ringnav.controllers.base import PathFollower
from ringnav.core.errors import require_fields
from ringnav.plants.unicycle import THETA, X, Y
from ringnav.references.base import FloatArray, ReferenceSignals


def _cross(ax: FloatArray, ay: FloatArray, bx: FloatArray, by: FloatArray) -> FloatArray:
    return np.asarray(ax * by - ay * bx)


@dataclass(frozen=True, slots=True, kw_only=True)
class GuidingVectorFieldController(PathFollower):
    """GVF path following of the circle (Kapitanyuk et al. 2018).

    ``ring`` and the constant forward speed ``s`` (``speed``, m/s) are those of
    :class:`~ringnav.controllers.base.PathFollower`.

    Parameters
    ----------
    k_e : float
        Field gain on the level-set error, 1/m (> 0).
    k_n : float
        Heading gain, rad/s (> 0).
    """

    k_e: float
    k_n: float

    def __post_init__(self) -> None:
        PathFollower.__post_init__(self)
        require_fields(self, positive=("k_e", "k_n"))

    def field(self, p: FloatArray) -> FloatArray:
        """The guiding field ``chi`` at positions ``p`` (..., 2)."""
        nx, ny, phi = self._level(p[..., 0], p[..., 1])
        sd = self.ring.sign
        return np.stack((sd * ny - self.k_e * phi * nx, -sd * nx - self.k_e * phi * ny), axis=-1)

    def _level(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        dx, dy = x - self.ring.cx, y - self.ring.cy
        phi = (dx * dx + dy * dy - self.ring.rho**2) / (2.0 * self.ring.rho)
        return dx / self.ring.rho, dy / self.ring.rho, np.asarray(phi)

    def __call__(self, q: FloatArray, e: FloatArray, ref: ReferenceSignals, h: float) -> FloatArray:
        """Inputs ``(..., 2)`` = (s, omega) at poses ``q``."""
        del e, ref, h
        sd = self.ring.sign
        nx, ny, phi = self._level(q[..., X], q[..., Y])
        chi_x = sd * ny - self.k_e * phi * nx
        chi_y = -sd * nx - self.k_e * phi * ny
        mx, my = np.cos(q[..., THETA]), np.sin(q[..., THETA])
        px, py = self.speed * mx, self.speed * my  # nominal dp/dt
        # J dp/dt with J = (sd E - k_e phi I) / rho - k_e n n^T.
        n_dot_p = nx * px + ny * py
        jx = (sd * py - self.k_e * phi * px) / self.ring.rho - self.k_e * nx * n_dot_p
        jy = (-sd * px - self.k_e * phi * py) / self.ring.rho - self.k_e * ny * n_dot_p
        norm2 = chi_x * chi_x + chi_y * chi_y
        omega_d = _cross(chi_x, chi_y, jx, jy) / norm2
        norm = np.sqrt(norm2)
        heading = _cross(mx, my, chi_x / norm, chi_y / norm)
        omega = omega_d + self.k_n * heading
        return np.stack((np.full_like(omega, self.speed), omega), axis=-1)
