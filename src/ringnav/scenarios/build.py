"""Turn a validated :class:`Scenario` into the library objects that simulate it."""

from __future__ import annotations

import importlib

import numpy as np

from ringnav.controllers.law import SlidingModeController
from ringnav.controllers.observer import ImplicitWithObserver
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.errors import ConfigError
from ringnav.plants.disturbances import (
    Disturbance,
    FunctionDisturbance,
    NoDisturbance,
    PiecewiseConstantRandom,
    Sinusoidal,
)
from ringnav.references.base import FloatArray, Reference
from ringnav.references.circle import Circle
from ringnav.references.exit import RingExit
from ringnav.references.governor import GovernedVanDerPol
from ringnav.references.lanes import LaneChangingVanDerPol
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol
from ringnav.scenarios.loader import Scenario
from ringnav.sim.loop import ClosedLoop, SimConfig


def build_ring(sc: Scenario) -> Ring:
    """The ring of ``[reference]`` (the first lane when there are lane changes)."""
    return Ring(
        cx=sc["reference.cx"],
        cy=sc["reference.cy"],
        rho=sc["reference.rho"],
        direction=sc["reference.direction"],
    )


def final_ring(sc: Scenario) -> Ring:
    """The ring the run should end on: the last lane of ``maneuver.lanes``, else ``[reference]``."""
    ring = build_ring(sc)
    lanes = sc.get("maneuver.lanes") or ()
    return ring.with_radius(lanes[-1][1]) if lanes else ring


def build_reference(sc: Scenario) -> Reference:
    """The reference generator of ``[reference]``."""
    ring = build_ring(sc)
    v_max, omega_max = sc["reference.v_max"], sc["reference.omega_max"]
    for name, value in (("reference.v_max", v_max), ("reference.omega_max", omega_max)):
        if value < 0:
            raise ConfigError(name, f"must be >= 0 (0 turns the governor off), got {value!r}")
    governed = bool(v_max or omega_max)
    maneuver = bool(sc["maneuver.lanes"]) or sc["maneuver.exit_angle"] is not None
    if sc["reference.kind"] == "circle":
        if governed:
            raise ConfigError(
                "reference.v_max", "the speed governor applies to kind = 'vdp' only; set it to 0"
            )
        if maneuver:
            raise ConfigError(
                "maneuver", "lane changes and exits need reference.kind = 'vdp', not 'circle'"
            )
        return Circle(rate=sc["reference.mu"], ring=ring)
    vdp = VanDerPol(mu=sc["reference.mu"], eps=sc["reference.eps"], ring=ring)
    if governed:
        if maneuver:
            raise ConfigError(
                "maneuver", "lane changes and exits are not available with the speed governor yet"
            )
        return GovernedVanDerPol(oscillator=vdp, v_max=v_max or None, omega_max=omega_max or None)
    circulate: VanDerPol | LaneChangingVanDerPol = vdp
    if sc["maneuver.lanes"]:
        circulate = LaneChangingVanDerPol.from_radii(
            base=vdp, schedule=sc["maneuver.lanes"], duration=sc["maneuver.lane_change_time"]
        )
    if sc["maneuver.exit_angle"] is None:
        return circulate
    return RingExit(
        ring=circulate,
        angle=sc["maneuver.exit_angle"],
        after=sc["maneuver.exit_after"],
        ramp=sc["maneuver.exit_ramp"],
    )


def reference_start(sc: Scenario, ref: Reference, robot_xy: tuple[float, float]) -> FloatArray:
    """Initial reference state: VdP from (x0, y0); circle from its phase or the nearest point."""
    if isinstance(ref, RingExit):
        ring = ref.ring.base if isinstance(ref.ring, LaneChangingVanDerPol) else ref.ring
        return ref.initial_state(ring.initial_state(sc["reference.x0"], sc["reference.y0"]))
    if isinstance(ref, LaneChangingVanDerPol):
        return ref.base.initial_state(sc["reference.x0"], sc["reference.y0"])
    if isinstance(ref, VanDerPol | GovernedVanDerPol):
        return ref.initial_state(sc["reference.x0"], sc["reference.y0"])
    assert isinstance(ref, Circle)
    phase = sc["reference.phase"]
    if phase == "nearest":
        phase = ref.nearest_phase(*robot_xy)
    return ref.initial_state(float(phase))


def build_disturbance(sc: Scenario) -> Disturbance:
    """The disturbance of ``[disturbance]``."""
    kind = sc["disturbance.kind"]
    amp = (sc["disturbance.d1_amplitude"], sc["disturbance.d2_amplitude"])
    if kind == "none":
        return NoDisturbance()
    if kind == "sinusoid":
        return Sinusoidal(
            amplitude=amp,
            frequency=(sc["disturbance.d1_frequency"], sc["disturbance.d2_frequency"]),
            phase=(sc["disturbance.d1_phase"], sc["disturbance.d2_phase"]),
        )
    if kind == "random":
        return PiecewiseConstantRandom(
            bound=amp,
            hold=sc["disturbance.hold"],
            seed=sc["disturbance.seed"],
            horizon=sc["sim.t_final"],
        )
    fn = _import(sc["disturbance.function"])
    if not callable(fn):
        raise ConfigError("disturbance.function", f"{sc['disturbance.function']!r} is not callable")
    return FunctionDisturbance(function=fn, bound=amp)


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
    gains = SlidingModeGains(
        k1=sc["controller.k1"],
        k2=sc["controller.k2"],
        k3=sc["controller.k3"],
        ks=sc["controller.ks"],
    )
    if sc["controller.observer_gain"] != 0.0:
        if sc["controller.sign"] != "implicit":
            raise ConfigError(
                "controller.observer_gain",
                "the drift observer needs controller.sign = 'implicit' "
                f"(got {sc['controller.sign']!r}); set it to 0 to turn it off",
            )
        return ImplicitWithObserver(gains=gains, observer_gain=sc["controller.observer_gain"])
    return SlidingModeController(gains=gains, sign=sc["controller.sign"], phi=sc["controller.phi"])


def build_sim(sc: Scenario) -> SimConfig:
    """The simulation settings of ``[sim]``."""
    return SimConfig(
        t_final=sc["sim.t_final"],
        dt=sc["sim.dt"],
        max_step=sc["sim.max_step"],
        method=sc["sim.method"],
        rtol=sc["sim.rtol"],
        atol=sc["sim.atol"],
    )


def build_loop(sc: Scenario) -> ClosedLoop:
    """The closed loop of a ``closed-loop`` scenario."""
    q0 = np.array([sc["robot.x0"], sc["robot.y0"], sc["robot.theta0"]], dtype=np.float64)
    ref = build_reference(sc)
    return ClosedLoop(
        reference=ref,
        controller=build_controller(sc),
        q0=q0,
        s0=reference_start(sc, ref, (float(q0[0]), float(q0[1]))),
        disturbance=build_disturbance(sc),
    )
