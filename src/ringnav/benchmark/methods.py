"""The methods of the entry benchmark and the shared set-up they run under.

Every method is a closed loop of the library (reference generator + controller)
built for a batch of start poses, with the same robot limits. Path-following
baselines (GVF, pure pursuit) ignore the reference; they are given the fair
circle as a reference only so that the record has one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ringnav.controllers.base import Controller, InputLimits
from ringnav.controllers.gvf import GuidingVectorFieldController
from ringnav.controllers.kanayama import KanayamaController
from ringnav.controllers.law import SignMode, SlidingModeController
from ringnav.controllers.observer import ImplicitWithObserver
from ringnav.controllers.pure_pursuit import PurePursuitController
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.core.errors import ConfigError, require_positive
from ringnav.references.base import Direction, FloatArray, Reference
from ringnav.references.circle import Circle
from ringnav.references.governor import GovernedVanDerPol
from ringnav.references.ring import Ring, require_ring
from ringnav.references.vdp import VanDerPol
from ringnav.scenarios.fields import values_of
from ringnav.sim.loop import ClosedLoop


@dataclass(frozen=True, slots=True, kw_only=True)
class BenchmarkSetup:
    """Everything the methods share: the ring, the robot limits and each method's gains.

    Defaults are the paper's simulation (Section 5: ``mu = 1``, ``eps = 0.8``,
    ``rho = 2``, gains ``k1 = 0.8, k2 = 2, k3 = 12.5, ks = 2.5``); the robot limits
    and the baselines' tuning are ours and are stated in docs/BENCHMARKS.md.
    Units: m, s, rad.
    """

    ring: Ring = field(default_factory=lambda: Ring(rho=2.0))
    mu: float = 1.0
    eps: float = 0.8
    limits: InputLimits = field(
        default_factory=lambda: InputLimits(max_v=3.0, max_omega=6.0, max_wheel_speed=50.0)
    )
    smc: SlidingModeGains = field(
        default_factory=lambda: SlidingModeGains(k1=0.8, k2=2.0, k3=12.5, ks=2.5)
    )
    smc_sign: SignMode = "implicit"
    smc_phi: float | None = None
    smc_observer_gain: float = 0.0
    kanayama: KanayamaController = field(
        default_factory=lambda: KanayamaController(kx=0.8, ky=2.0, ktheta=6.25)
    )
    governor_v_max: float = 2.4
    governor_omega_max: float = 3.0
    path_speed: float = 2.0
    gvf_k_e: float = 1.0
    gvf_k_n: float = 4.0
    pp_lookahead: float = 1.0
    pp_rotate_min_angle: float = np.pi / 4
    pp_rotate_speed: float = 1.8

    def __post_init__(self) -> None:
        require_ring("benchmark.ring", self.ring)
        for name in (
            "mu",
            "eps",
            "governor_v_max",
            "governor_omega_max",
            "path_speed",
            "gvf_k_e",
            "gvf_k_n",
            "pp_lookahead",
            "pp_rotate_min_angle",
            "pp_rotate_speed",
        ):
            require_positive(f"benchmark.{name}", getattr(self, name))
        self.sliding_mode()  # the law's own checks: a saturation width, the observer's gain
        if self.smc_observer_gain != 0.0 and self.smc_sign != "implicit":
            raise ConfigError(
                "controller.observer_gain",
                "the drift observer needs controller.sign = 'implicit' "
                f"(got {self.smc_sign!r}); set it to 0 to turn it off",
            )

    @property
    def oscillator(self) -> VanDerPol:
        """The ungoverned modified Van der Pol reference."""
        return VanDerPol(mu=self.mu, eps=self.eps, ring=self.ring)

    @property
    def governed(self) -> GovernedVanDerPol:
        """The governed reference."""
        return GovernedVanDerPol(
            oscillator=self.oscillator,
            v_max=self.governor_v_max,
            omega_max=self.governor_omega_max,
        )

    def circle(self, direction: Direction) -> Circle:
        """The time-parameterized circle at the cycle's rate ``mu``."""
        return Circle(rate=self.mu, ring=replace(self.ring, direction=direction))

    def sliding_mode(self, sign: SignMode | None = None) -> Controller:
        """The law (26)-(27) with the set-up's gains and sign discretization.

        With ``smc_observer_gain`` > 0 the implicit law carries the drift observer
        (its state threaded by every engine, :class:`~ringnav.controllers.base.Controller`);
        a law asked for another sign (the explicit method) has none.
        """
        mode = sign or self.smc_sign
        if mode == "implicit" and self.smc_observer_gain != 0.0:
            return ImplicitWithObserver(gains=self.smc, observer_gain=self.smc_observer_gain)
        return SlidingModeController(gains=self.smc, sign=mode, phi=self.smc_phi)


def replica_setup() -> BenchmarkSetup:
    """The benchmark at the scale of the paper's robot (Section 6), for ``--plant mujoco``.

    The Section 5 set-up (a 2 m ring at 2 m/s, 6 rad/s allowed) is beyond what the
    small replica can do without its tyres skidding, so on the replica the ring,
    oscillator and SMC gains are those of Section 6 (``rho = 0.69``, ``eps = 2``,
    ``k1 = 2.5, k2 = 35, k3 = 2.5, ks = 0.015``) with the matched ``mu = 0.45``
    (NOTES item 8), the limits those of the runtime (1 m/s, 4 rad/s, the 15 rad/s
    motors), and the baselines scaled to the same cruise speed ``mu rho``.
    """
    mu, rho = 0.45, 0.69
    return BenchmarkSetup(
        ring=Ring(rho=rho),
        mu=mu,
        eps=2.0,
        limits=InputLimits(max_v=1.0, max_omega=4.0, max_wheel_speed=15.0),
        smc=SlidingModeGains(k1=2.5, k2=35.0, k3=2.5, ks=0.015),
        kanayama=KanayamaController(kx=2.5, ky=35.0, ktheta=2.5 / (mu * rho)),
        governor_v_max=0.8,
        governor_omega_max=2.0,
        path_speed=mu * rho,
        pp_lookahead=0.35,
        pp_rotate_speed=1.0,
    )


@dataclass(frozen=True, slots=True)
class Method:
    """A named way of entering the ring."""

    name: str
    label: str
    build: Callable[[BenchmarkSetup, FloatArray], ClosedLoop]


def _loop(
    setup: BenchmarkSetup, ref: Reference, ctrl: Controller, q0: FloatArray, s0: FloatArray
) -> ClosedLoop:
    return ClosedLoop(reference=ref, controller=ctrl, q0=q0, s0=s0, limits=setup.limits)


def _polar(setup: BenchmarkSetup, q0: FloatArray) -> FloatArray:
    return setup.ring.polar_angle(q0[:, 0], q0[:, 1])[:, None]


def _circle(
    direction_of: Callable[[BenchmarkSetup], Direction],
) -> Callable[[BenchmarkSetup, FloatArray], ClosedLoop]:
    def build(setup: BenchmarkSetup, q0: FloatArray) -> ClosedLoop:
        ref = setup.circle(direction_of(setup))
        return _loop(setup, ref, setup.sliding_mode(), q0, _polar(setup, q0))

    return build


def _opposite(d: Direction) -> Direction:
    return "ccw" if d == "cw" else "cw"


def _vdp(
    ctrl_of: Callable[[BenchmarkSetup], Controller], governed: bool
) -> Callable[[BenchmarkSetup, FloatArray], ClosedLoop]:
    def build(setup: BenchmarkSetup, q0: FloatArray) -> ClosedLoop:
        ref: Reference = setup.governed if governed else setup.oscillator
        # The reference starts where the robot is (the paper starts it nearby).
        s0 = np.stack([setup.oscillator.initial_state(x, y) for x, y in q0[:, :2]])
        return _loop(setup, ref, ctrl_of(setup), q0, s0)

    return build


def _path(
    ctrl_of: Callable[[BenchmarkSetup], Controller],
) -> Callable[[BenchmarkSetup, FloatArray], ClosedLoop]:
    def build(setup: BenchmarkSetup, q0: FloatArray) -> ClosedLoop:
        circle = setup.circle(setup.ring.direction)
        return _loop(setup, circle, ctrl_of(setup), q0, _polar(setup, q0))

    return build


def _gvf(s: BenchmarkSetup) -> Controller:
    return GuidingVectorFieldController(
        ring=s.ring, speed=s.path_speed, k_e=s.gvf_k_e, k_n=s.gvf_k_n
    )


def _pp(s: BenchmarkSetup) -> Controller:
    gains = values_of(s, ("lookahead", "rotate_min_angle", "rotate_speed"), prefix="pp_")
    return PurePursuitController(ring=s.ring, speed=s.path_speed, **gains)


def _smc(s: BenchmarkSetup) -> Controller:
    return s.sliding_mode()


def _smc_explicit(s: BenchmarkSetup) -> Controller:
    return s.sliding_mode("explicit")


def _kanayama(s: BenchmarkSetup) -> Controller:
    return s.kanayama


#: Every method of the benchmark, in the order of the tables.
METHODS: tuple[Method, ...] = (
    Method(
        "smc-circle-paper",
        "SMC on the paper's circle (Fig. 4: opposite direction, robot's polar angle)",
        _circle(lambda s: _opposite(s.ring.direction)),
    ),
    Method(
        "smc-circle-fair",
        "SMC on the fair circle (nearest point, traffic direction)",
        _circle(lambda s: s.ring.direction),
    ),
    Method("smc-vdp", "SMC on the VdP reference, no governor (the paper)", _vdp(_smc, False)),
    Method("smc-vdp-gov", "SMC on the governed VdP reference", _vdp(_smc, True)),
    Method(
        "smc-vdp-gov-explicit",
        "SMC with the explicit sign(e1) at the sampling rate (as the paper), governed VdP",
        _vdp(_smc_explicit, True),
    ),
    Method("kanayama-vdp-gov", "Kanayama on the governed VdP reference", _vdp(_kanayama, True)),
    Method("gvf", "Guiding vector field path following", _path(_gvf)),
    Method("pure-pursuit", "Pure pursuit (Nav2 lookahead, rotate to heading)", _path(_pp)),
)


def method_named(name: str) -> Method:
    """The method called ``name``."""
    for m in METHODS:
        if m.name == name:
            return m
    allowed = ", ".join(m.name for m in METHODS)
    raise ConfigError("benchmark.methods", f"unknown method {name!r}; methods are {allowed}")
