"""Turn a validated :class:`Scenario` into the library objects that simulate it.

The builders read the typed view ``sc.config`` (:mod:`ringnav.scenarios.config`);
the models they build check their own ranges and name their fields bare; each
builder adds the scenario section (:func:`~ringnav.core.errors.prefixed`), so a bad
``[controller]`` gain reads ``controller.k1: must be > 0, got -1``.
"""

from __future__ import annotations

import importlib

import numpy as np

from ringnav.controllers.law import SlidingModeController
from ringnav.controllers.observer import ImplicitWithObserver
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.core.errors import ConfigError, prefixed, renamed
from ringnav.plants.disturbances import (
    Disturbance,
    FunctionDisturbance,
    NoDisturbance,
    PiecewiseConstantRandom,
    Sinusoidal,
)
from ringnav.references.base import FloatArray, Reference
from ringnav.references.registry import reference_kind
from ringnav.references.ring import Ring
from ringnav.scenarios.config import RandomDisturbance, SinusoidDisturbance
from ringnav.scenarios.fields import checking, values_of
from ringnav.scenarios.loader import Scenario
from ringnav.sim.loop import ClosedLoop, SimConfig

#: Scenario keys of the start a :class:`ClosedLoop` refuses.
LOOP_KEYS = {
    "q0": "robot",
    "x0": "robot.x0",
    "y0": "robot.y0",
    "theta0": "robot.theta0",
    "s0": "reference",
}


def build_ring(sc: Scenario) -> Ring:
    """The ring of ``[reference]`` (the first lane when there are lane changes)."""
    with checking(sc.config.reference) as cfg:
        return Ring(cx=cfg.cx, cy=cfg.cy, rho=cfg.rho, direction=cfg.direction)


def final_ring(sc: Scenario) -> Ring:
    """The ring the run should end on: the last lane of ``maneuver.lanes``, else ``[reference]``."""
    ring = build_ring(sc)
    lanes = sc.config.maneuver.lanes
    return ring.with_radius(lanes[-1][1]) if lanes else ring


def build_reference(sc: Scenario) -> Reference:
    """The reference generator of ``[reference]`` and ``[maneuver]``: the builder of
    ``reference.kind`` in :mod:`ringnav.references.registry`, after the typed checks
    of ``[reference]`` (a VdP start, no governor on a circle)."""
    build_ring(sc)
    sc.config.reference.select()
    return reference_kind(sc.config.reference.kind).build(sc.config)


def reference_start(sc: Scenario, ref: Reference, robot_xy: tuple[float, float]) -> FloatArray:
    """Initial reference state (the registry entry's ``start``): VdP from (x0, y0);
    circle from its phase or the nearest point."""
    return reference_kind(sc.config.reference.kind).start(sc.config, ref, robot_xy)


def build_disturbance(sc: Scenario) -> Disturbance:
    """The disturbance of ``[disturbance]``."""
    kind = sc.config.disturbance.select()
    if kind is None:
        return NoDisturbance()
    with prefixed("disturbance", {"horizon": "sim.t_final"}):
        if isinstance(kind, SinusoidDisturbance):
            return Sinusoidal(amplitude=kind.amplitude, frequency=kind.frequency, phase=kind.phase)
        if isinstance(kind, RandomDisturbance):
            return PiecewiseConstantRandom(
                bound=kind.bound, hold=kind.hold, seed=kind.seed, horizon=sc.config.sim.t_final
            )
        fn = _import(kind.function)
        if not callable(fn):
            raise ConfigError("function", f"{kind.function!r} is not callable")
        return FunctionDisturbance(function=fn, bound=kind.bound)


def _import(spec: str) -> object:
    module, sep, attr = spec.partition(":")
    if not sep or not module or not attr:
        raise ConfigError("disturbance.function", f"must be 'module:attr', got {spec!r}")
    try:
        obj: object = importlib.import_module(module)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise ConfigError("disturbance.function", f"cannot import {spec!r}: {exc}") from None
    return obj


def build_controller(sc: Scenario) -> SlidingModeController | ImplicitWithObserver:
    """The law (26)-(27) of ``[controller]`` (implicit with a drift observer if asked)."""
    with checking(sc.config.controller) as cfg:
        gains = SlidingModeGains(k1=cfg.k1, k2=cfg.k2, k3=cfg.k3, ks=cfg.ks)
        if cfg.observer_gain != 0.0:
            if cfg.sign != "implicit":
                raise ConfigError(
                    "observer_gain",
                    f"the drift observer needs $sign = 'implicit' (got {cfg.sign!r}); "
                    "set it to 0 to turn it off",
                    mentions=("sign",),
                )
            return ImplicitWithObserver(gains=gains, observer_gain=cfg.observer_gain)
        return SlidingModeController(gains=gains, sign=cfg.sign, phi=cfg.phi)


def build_sim(sc: Scenario) -> SimConfig:
    """The simulation settings of ``[sim]``."""
    with checking(sc.config.sim) as cfg:
        names = ("t_final", "dt", "max_step", "record_every", "method", "rtol", "atol")
        return SimConfig(**values_of(cfg, names))


def build_loop(sc: Scenario) -> ClosedLoop:
    """The closed loop of a ``closed-loop`` scenario."""
    q0 = np.array(sc.config.robot.pose, dtype=np.float64)
    ref = build_reference(sc)
    controller = build_controller(sc)
    s0 = reference_start(sc, ref, (float(q0[0]), float(q0[1])))
    disturbance = build_disturbance(sc)
    with renamed(LOOP_KEYS):
        return ClosedLoop(
            reference=ref, controller=controller, q0=q0, s0=s0, disturbance=disturbance
        )
