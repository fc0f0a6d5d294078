"""The switching surface e1 = 0 of the law (26) as an object, for event-driven simulation.

Modelled on Drake's ``WitnessFunction``: a scalar function of ``(t, state)``
with a typed direction and a precise trigger rule, so that an engine can tell
"the surface was hit" from "the step started on the surface".

Along the plant (1)-(3) under (26)-(27), whatever value ``sigma`` the sign term
takes, the along-heading error obeys

    de1/dt = a - k1 e1 - ks sigma,     a = e2 (omega + d2) - d1,

where ``omega`` is (27) and does not depend on ``sigma``. (The paper's (23)
writes ``e2 omega + d1``: it drops the ``d2`` term and flips the sign of
``d1``; with the plant (1)-(3) as written, ``x' = (v + d1) cos(theta)``, the
expression above is exact, see ``docs/SLIDING-MODE.md``.) On the surface the
two one-sided fields give ``de1/dt = a - ks`` (from ``e1 > 0``) and
``a + ks`` (from ``e1 < 0``), so the surface attracts (Filippov sliding) while
``|a| < ks`` and the equivalent value of ``sign(e1)`` is ``a / ks``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ringnav.controllers.errors import E1, E2, body_frame_errors
from ringnav.controllers.sliding_mode import SlidingModeGains, turn_rate_law
from ringnav.core.errors import require_choice
from ringnav.plants.disturbances import Disturbance
from ringnav.plants.unicycle import THETA
from ringnav.references.base import FloatArray, Reference, ReferenceSignals

WitnessDirection = Literal[
    "crosses_zero", "positive_then_non_positive", "negative_then_non_negative"
]
WITNESS_DIRECTIONS: tuple[WitnessDirection, ...] = (
    "crosses_zero",
    "positive_then_non_positive",
    "negative_then_non_negative",
)

#: Discrete modes of the closed loop relative to the surface.
Mode = Literal["above", "below", "sliding"]


@dataclass(frozen=True, slots=True, kw_only=True)
class WitnessFunction:
    """A scalar ``w(t, state)`` whose zero marks an event, with a typed direction.

    Trigger rule (Drake's): over a step from ``w0`` to ``w1``,
    ``positive_then_non_positive`` fires iff ``w0 > 0 and w1 <= 0``;
    ``negative_then_non_negative`` iff ``w0 < 0 and w1 >= 0``;
    ``crosses_zero`` iff either does. A step that *starts* on the zero never
    fires, which is what lets an engine restart on the surface it just hit.

    Parameters
    ----------
    name : str
        What the event is called in the record.
    function : callable ``(t, state) -> float``
    direction : {"crosses_zero", "positive_then_non_positive", "negative_then_non_negative"}
    """

    name: str
    function: Callable[[float, FloatArray], float]
    direction: WitnessDirection

    def __post_init__(self) -> None:
        require_choice("direction", self.direction, WITNESS_DIRECTIONS)

    def __call__(self, t: float, state: FloatArray) -> float:
        """The witness value."""
        return float(self.function(t, state))

    def triggered(self, w0: float, w1: float) -> bool:
        """Whether a step from ``w0`` to ``w1`` fires the event (see the class docstring)."""
        down = w0 > 0.0 and w1 <= 0.0
        up = w0 < 0.0 and w1 >= 0.0
        if self.direction == "positive_then_non_positive":
            return down
        if self.direction == "negative_then_non_negative":
            return up
        return down or up


@dataclass(frozen=True, slots=True, kw_only=True)
class SlidingSurface:
    """The surface ``e1 = 0`` of (26) on the closed-loop state ``(x, y, theta, s_ref)``.

    Parameters
    ----------
    reference : Reference
        The reference generator (its state follows the robot pose in the state).
    gains : SlidingModeGains
        Gains of (26)-(27).
    disturbance : Disturbance
        The matched disturbance ``(d1, d2)(t)`` acting on the plant.
    """

    reference: Reference
    gains: SlidingModeGains
    disturbance: Disturbance

    def errors(self, t: float | FloatArray, z: FloatArray) -> tuple[FloatArray, ReferenceSignals]:
        """Body-frame errors (22) and the reference signals at the full state ``z``."""
        sig = self.reference.signals(t, z[..., 3:])
        return body_frame_errors(z[..., :3], sig.x_r, sig.y_r, sig.theta_r), sig

    def value(self, t: float, z: FloatArray) -> float:
        """``e1`` at ``z``: the surface is its zero set."""
        return float(self.errors(t, z)[0][..., E1])

    def drift(
        self, t: float | FloatArray, e: FloatArray, sig: ReferenceSignals
    ) -> tuple[FloatArray, FloatArray]:
        """``(a, omega)``: the sign-free part of de1/dt at ``e1 = 0`` and the turn rate (27)."""
        omega = turn_rate_law(e, sig.v_r, sig.omega_r, self.gains)
        d = self.disturbance(t)
        return np.asarray(e[..., E2] * (omega + d[..., 1]) - d[..., 0]), omega

    def classify(self, a: float) -> Mode:
        """Where the Filippov solution goes from a point of the surface with drift ``a``.

        ``a > ks``: both one-sided fields point up (to ``e1 > 0``); ``a < -ks``: both
        down; otherwise the surface attracts from both sides and the solution slides.
        """
        ks = self.gains.ks
        if a > ks:
            return "above"
        if a < -ks:
            return "below"
        return "sliding"

    def crossing(self, mode: Mode) -> WitnessFunction:
        """The witness that ends a regular mode: ``e1`` reaching zero from its side."""
        direction: WitnessDirection = (
            "positive_then_non_positive" if mode == "above" else "negative_then_non_negative"
        )
        return WitnessFunction(name="cross", function=self.value, direction=direction)

    def chart(self, t: float, z: FloatArray) -> FloatArray:
        """Coordinates on the surface: ``w = (theta, e2, s_ref)`` of a full state ``z``.

        The robot position is dropped; :meth:`lift` rebuilds it with ``e1 = 0``
        exactly, so a state taken through ``chart`` is projected onto the surface
        along the robot's heading (which leaves ``e2`` unchanged).
        """
        e, _ = self.errors(t, z)
        return np.concatenate((np.stack((z[..., THETA], e[..., E2]), axis=-1), z[..., 3:]), axis=-1)

    def lift(self, t: float | FloatArray, w: FloatArray) -> FloatArray:
        """The full state ``(x, y, theta, s_ref)`` on the surface with chart ``w``.

        ``x = x_r + e2 sin(theta)``, ``y = y_r - e2 cos(theta)``: then (22) gives
        ``e1 = 0`` and the same ``e2``.
        """
        theta, e2, s = w[..., 0], w[..., 1], w[..., 2:]
        sig = self.reference.signals(t, s)
        x = sig.x_r + e2 * np.sin(theta)
        y = sig.y_r - e2 * np.cos(theta)
        return np.concatenate((np.stack((x, y, theta), axis=-1), s), axis=-1)

    def exit_witness(self) -> WitnessFunction:
        """The witness that ends sliding: ``ks - |a|`` on chart coordinates reaching 0."""

        def margin(t: float, w: FloatArray) -> float:
            e, sig = self.errors(t, self.lift(t, w))
            a, _ = self.drift(t, e, sig)
            return float(self.gains.ks - abs(float(a)))

        return WitnessFunction(
            name="leave_sliding", function=margin, direction="positive_then_non_positive"
        )


def sign_of_mode(mode: Mode) -> float:
    """The value of ``sign(e1)`` in a regular mode."""
    return 1.0 if mode == "above" else -1.0
