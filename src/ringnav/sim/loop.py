"""Definition of a closed loop (what is simulated) and of a simulation (how)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ringnav.controllers.base import Controller, InputLimits
from ringnav.core.errors import ConfigError, require_choice, require_finite, require_positive
from ringnav.plants.disturbances import Disturbance, NoDisturbance
from ringnav.references.base import FloatArray, Reference

Method = Literal["sampled", "filippov"]
METHODS: tuple[Method, ...] = ("sampled", "filippov")


@dataclass(frozen=True, kw_only=True)
class ClosedLoop:
    """Robot (1)-(3), reference generator and controller, with initial states.

    Parameters
    ----------
    reference : Reference
        A :class:`~ringnav.references.VanDerPol` or :class:`~ringnav.references.Circle`.
    controller : Controller
        The feedback law, e.g. :class:`~ringnav.controllers.SlidingModeController`.
    q0 : array (3,)
        Robot start pose ``(x, y, theta)``, m, m, rad.
    s0 : array
        Reference start state (``reference.state_dim`` values).
    disturbance : Disturbance
        Matched disturbance ``(d1, d2)(t)``.
    limits : InputLimits or None
        Robot input limits applied to every command (None: unlimited).
    """

    reference: Reference
    controller: Controller
    q0: FloatArray
    s0: FloatArray
    disturbance: Disturbance = field(default_factory=NoDisturbance)
    limits: InputLimits | None = None

    def __post_init__(self) -> None:
        q0 = np.asarray(self.q0, dtype=np.float64)
        s0 = np.asarray(self.s0, dtype=np.float64)
        if q0.shape[-1:] != (3,):
            raise ConfigError("q0", f"start pose must have 3 values, got shape {q0.shape}")
        for name, value in zip(("x0", "y0", "theta0"), q0.reshape(-1, 3).T, strict=True):
            if not np.all(np.isfinite(value)):
                raise ConfigError(name, f"must be finite, got {value}")
        if s0.shape[-1:] != (self.reference.state_dim,):
            raise ConfigError("s0", f"start state must have {self.reference.state_dim} values")
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "s0", s0)


@dataclass(frozen=True, slots=True, kw_only=True)
class SimConfig:
    """How to simulate a closed loop.

    Parameters
    ----------
    t_final : float
        Duration, s (> 0).
    dt : float
        Control period, s (> 0): the controller samples and holds its inputs
        (zero-order hold) every ``dt``. ``t_final`` must be a whole number of
        periods. Default 1 ms.
    max_step : float
        Largest Runge-Kutta step between samples, s (> 0); each period is split
        into ``ceil(dt / max_step)`` equal RK4 steps. Default 1 ms.
    method : {"sampled", "filippov"}
        Simulation engine: the sampled-data loop of :func:`ringnav.dispatch.simulate`,
        or the event-driven continuous-time Filippov solution of
        :func:`ringnav.sim.filippov.simulate_filippov` (outputs still every ``dt``).
    rtol, atol : float or None
        Relative and absolute tolerances of the adaptive solver of ``filippov``
        (> 0). Required for ``filippov`` (no silent default); unused by ``sampled``.
    divergence_radius : float
        A run whose robot or reference leaves this distance from the origin, m,
        or produces a non-finite value is stopped and marked ``diverged``.
    record_every : int
        Record every ``record_every``-th control sample (>= 1, from the first); the
        metrics are still streamed over every sample. Only the single-run kernel
        decimates (:func:`ringnav.batch.single.simulate_single`); the other
        engines refuse a value other than 1.
    """

    t_final: float
    dt: float = 1e-3
    max_step: float = 1e-3
    method: Method = "sampled"
    divergence_radius: float = 1e6
    rtol: float | None = None
    atol: float | None = None
    record_every: int = 1

    def __post_init__(self) -> None:
        every = self.record_every
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ConfigError("record_every", f"must be an integer >= 1, got {every!r}")
        require_positive("t_final", self.t_final)
        require_positive("dt", self.dt)
        require_positive("max_step", self.max_step)
        require_positive("divergence_radius", self.divergence_radius)
        require_choice("method", self.method, METHODS)
        for name in ("rtol", "atol"):
            value = getattr(self, name)
            if value is not None:
                require_positive(name, value)
            elif self.method == "filippov":
                raise ConfigError(
                    name, "must be set (> 0) when $method = 'filippov'", mentions=("method",)
                )
        require_finite("t_final", self.t_final)
        if self.dt > self.t_final:
            raise ConfigError(
                "dt",
                f"must be <= $t_final = {self.t_final}, got {self.dt}",
                mentions=("t_final",),
            )
        n = self.t_final / self.dt
        if not np.isfinite(n):
            raise ConfigError(
                "t_final", f"{self.t_final!r} s is too many control periods of {self.dt!r} s"
            )
        if abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise ConfigError(
                "t_final",
                f"must be a whole number of control periods $dt = {self.dt}, got {self.t_final}",
                mentions=("dt",),
            )

    @property
    def n_steps(self) -> int:
        """Number of control periods."""
        return round(self.t_final / self.dt)

    @property
    def substeps(self) -> int:
        """RK4 steps per control period."""
        return max(1, int(np.ceil(self.dt / self.max_step - 1e-9)))
