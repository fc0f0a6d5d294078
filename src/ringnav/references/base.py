"""What every reference generator provides to the closed loop."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

Direction = Literal["cw", "ccw"]
DIRECTIONS: tuple[Direction, ...] = ("cw", "ccw")

FloatArray = NDArray[np.float64]


def direction_sign(direction: Direction) -> float:
    """+1 for clockwise, -1 for counter-clockwise (the sign convention of (14)-(15))."""
    return 1.0 if direction == "cw" else -1.0


@dataclass(frozen=True, slots=True)
class ReferenceSignals:
    """The reference configuration and velocities of (18) at one or more instants.

    Every field has the shape of the batch (the state's leading axes).

    Attributes
    ----------
    x_r, y_r : reference position, m.
    theta_r : tangent heading, rad, wrapped to (-pi, pi]; the simulator makes it
        continuous along a run.
    v_r : reference speed (19), m/s, >= 0.
    omega_r : reference turn rate (21), rad/s.
    """

    x_r: FloatArray
    y_r: FloatArray
    theta_r: FloatArray
    v_r: FloatArray
    omega_r: FloatArray

    @classmethod
    def of(cls, outputs: tuple[Any, Any, Any, Any, Any]) -> ReferenceSignals:
        """The signals of a model function's ``(x_r, y_r, theta_r, v_r, omega_r)``
        (floats or arrays), as arrays; positions as float64."""
        x_r, y_r, theta_r, v_r, omega_r = outputs
        return cls(
            x_r=np.asarray(x_r, dtype=np.float64),
            y_r=np.asarray(y_r, dtype=np.float64),
            theta_r=np.asarray(theta_r),
            v_r=np.asarray(v_r),
            omega_r=np.asarray(omega_r),
        )


class Reference(Protocol):
    """A reference generator: an autonomous ODE plus an output map.

    Implementations are frozen dataclasses whose fields are the parameters; the
    methods are pure functions of ``(t, state)``. States have the batch on the
    leading axes and the reference's own coordinates on the last axis.
    """

    @property
    def state_dim(self) -> int:
        """Length of the last axis of the state."""
        ...

    def rhs(self, t: float | FloatArray, state: FloatArray) -> FloatArray:
        """Time derivative of the reference state."""
        ...

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """Position, tangent heading, speed and turn rate at ``state``."""
        ...

    def normalize(self, state: FloatArray) -> FloatArray:
        """Map a state to its canonical representative (e.g. wrap a phase)."""
        ...
