"""What the closed-loop engines ask of a controller, and the robot's input limits."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ringnav.core.elementary import clip, maximum, minimum, select
from ringnav.core.errors import require_fields
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.ring import Ring, require_ring


class Controller(Protocol):
    """A sampled feedback law, evaluated once per control period, that carries its state.

    ``init(batch_shape)`` gives the state before the first sample (``None`` for a
    memoryless law); ``step(q, e, ref, h, state)`` returns the inputs ``(..., 2)``
    = (v, omega) to hold until the next sample and the state for the next one.
    ``q`` is the robot pose ``(..., 3)`` as the controller sees it, ``e`` the
    body-frame errors (22) against ``ref``, ``h`` the control period. Every
    engine (sampled, runtime, benchmark) threads the state the same way, so a
    law with memory behaves alike on the ideal plant and on the robot.
    """

    def init(self, batch_shape: tuple[int, ...]) -> Any:
        """The state before the first sample (``None`` when the law has no memory)."""
        ...

    def step(
        self, q: FloatArray, e: FloatArray, ref: ReferenceSignals, h: float, state: Any
    ) -> tuple[FloatArray, Any]:
        """Inputs (v, omega) for this sample and the state for the next."""
        ...

    def lyapunov(self, e: FloatArray) -> FloatArray:
        """A Lyapunov function of the errors for the record (NaN if the law has none)."""
        ...


class Memoryless:
    """Base of a law without memory: its state is ``None`` and :meth:`step` calls the law.

    Subclasses define ``__call__(q, e, ref, h) -> u``, the pure law.
    """

    __slots__ = ()

    def __call__(self, q: FloatArray, e: FloatArray, ref: ReferenceSignals, h: float) -> FloatArray:
        """Inputs ``(..., 2)`` = (v, omega)."""
        raise NotImplementedError

    def init(self, batch_shape: tuple[int, ...]) -> None:
        """No state."""
        del batch_shape

    def step(
        self, q: FloatArray, e: FloatArray, ref: ReferenceSignals, h: float, state: None
    ) -> tuple[FloatArray, None]:
        """The law's inputs; the state stays ``None``."""
        del state
        return self(q, e, ref, h), None


@dataclass(frozen=True, slots=True, kw_only=True)
class PathFollower(Memoryless):
    """Base of a memoryless law that follows the ring as a path at a forward ``speed``,
    whatever the reference's timing (the baselines GVF and pure pursuit).

    Parameters
    ----------
    ring : Ring
        The path: centre, radius ``rho`` and direction of circulation.
    speed : float
        Forward speed, m/s (> 0).
    """

    ring: Ring
    speed: float

    def __post_init__(self) -> None:
        require_ring("ring", self.ring)
        require_fields(self, positive=("speed",))

    def lyapunov(self, e: FloatArray) -> FloatArray:
        """Not applicable (a path follower is analysed on the path, not on (22)): NaN."""
        return np.full(e.shape[:-1], np.nan)


def limit_inputs(
    v: Any, omega: Any, max_v: Any, max_omega: Any, max_wheel: Any, half: Any, radius: Any
) -> tuple[Any, Any]:
    """``(v, omega)`` clipped to ``|v| <= max_v``, ``|omega| <= max_omega``, then both scaled
    by one factor so that no wheel exceeds ``max_wheel`` (rad/s; ``half`` is half the
    wheel separation and ``radius`` the wheel radius, m). A bound ``<= 0`` is off.

    Floats or arrays (element-wise); THE formula of :class:`InputLimits`, which the
    single-run engine and the kernels call.
    """
    v = select(max_v > 0.0, clip(v, -max_v, max_v), v)
    omega = select(max_omega > 0.0, clip(omega, -max_omega, max_omega), omega)
    peak = (abs(v) + abs(omega) * half) / radius
    scale = select(max_wheel > 0.0, minimum(1.0, max_wheel / maximum(peak, 1e-300)), 1.0)
    return v * scale, omega * scale


@dataclass(frozen=True, slots=True, kw_only=True)
class InputLimits:
    """Limits of a differential-drive robot applied to the commanded (v, omega).

    The command is first clipped to ``|v| <= max_v`` and ``|omega| <= max_omega``,
    then, if a wheel would exceed ``max_wheel_speed``, both are scaled down by the
    same factor (the curvature ``omega / v`` is kept, as ros2_control's
    diff_drive_controller does when it limits wheel speeds).

    Parameters
    ----------
    max_v : float
        m/s (> 0).
    max_omega : float
        rad/s (> 0).
    max_wheel_speed : float or None
        rad/s (> 0), with ``wheel_separation`` and ``wheel_radius`` in m.
    """

    max_v: float
    max_omega: float
    max_wheel_speed: float | None = None
    wheel_separation: float = 0.20
    wheel_radius: float = 0.066

    def __post_init__(self) -> None:
        require_fields(
            self,
            positive=("max_v", "max_omega", "max_wheel_speed", "wheel_separation", "wheel_radius"),
            optional=("max_wheel_speed",),
        )

    def apply(self, u: FloatArray) -> FloatArray:
        """The limited inputs ``(..., 2)`` (:func:`limit_inputs`)."""
        v, w = limit_inputs(
            u[..., 0],
            u[..., 1],
            self.max_v,
            self.max_omega,
            self.max_wheel_speed or 0.0,
            0.5 * self.wheel_separation,
            self.wheel_radius,
        )
        return np.stack(np.broadcast_arrays(v, w), axis=-1)
