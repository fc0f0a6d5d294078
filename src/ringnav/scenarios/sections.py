"""The sections of a scenario that the simulation reads, and the typed views of their kinds.

``[scenario]``, ``[reference]``, ``[robot]``, ``[controller]``, ``[disturbance]``,
``[sim]``, ``[maneuver]`` and ``[paper]``; the robot replica's sections are in
:mod:`ringnav.scenarios.replica_sections`. Each field is declared with
:func:`~ringnav.scenarios.fields.setting` (its TOML kind, default, unit and meaning).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal, get_args

from ringnav.controllers.law import SIGN_MODES, SignMode
from ringnav.core.errors import ConfigError
from ringnav.references.base import DIRECTIONS, Direction
from ringnav.references.registry import REFERENCE_NAMES
from ringnav.scenarios.fields import NOT_SET, Pair, not_negative, setting, values_of
from ringnav.sim.loop import METHODS, Method

# Every choice list is the model's own (a registry, or the ``Literal`` of the
# model's field): the reference kinds, sign modes, directions and methods come
# from their models; the kinds that only a scenario chooses (what the run is,
# the disturbance) are the ``Literal`` types below, one list each.

#: What a run is: the engines' first selector (``scenarios.engines``).
ScenarioKind = Literal["closed-loop", "portrait", "fleet"]
SCENARIO_KINDS: tuple[ScenarioKind, ...] = get_args(ScenarioKind)
#: The disturbance kinds: none, or one of the typed views of :meth:`DisturbanceSection.select`.
DisturbanceKind = Literal["none", "sinusoid", "random", "function"]
DISTURBANCE_KINDS: tuple[DisturbanceKind, ...] = get_args(DisturbanceKind)

# --- descriptive sections ------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class ScenarioSection:
    """``[scenario]``: what the run is; it never changes the numbers (but ``kind``)."""

    SECTION: ClassVar[str] = "scenario"

    name: str = setting("str", "", "short name")
    description: str = setting("str", "", "one line shown by `ringnav scenarios`")
    kind: ScenarioKind = setting(
        "choice",
        "closed-loop",
        "closed-loop run, the oscillator alone, or several robots ([fleet])",
        SCENARIO_KINDS,
    )
    figure: str = setting("str", "", "the paper figure this reproduces, e.g. 'Fig. 2'")
    paper_source: str = setting("str", "", "where the [paper] numbers are stated")
    base: str = setting("str", "", "a bundled scenario (or path) whose values this file overrides")


def _paper(name: str) -> Any:
    return setting("number", doc=f"paper's reported {name}", unset=True)


@dataclass(frozen=True, slots=True, kw_only=True)
class PaperSection:
    """``[paper]``: the numbers the paper reports for this run (``None``: not quoted)."""

    SECTION: ClassVar[str] = "paper"

    peak_abs_v: float | None = _paper("peak_abs_v")
    peak_abs_omega: float | None = _paper("peak_abs_omega")
    peak_abs_e1: float | None = _paper("peak_abs_e1")
    peak_abs_e2: float | None = _paper("peak_abs_e2")
    peak_abs_e3: float | None = _paper("peak_abs_e3")
    peak_pos_error: float | None = _paper("peak_pos_error")
    final_radius_error: float | None = _paper("final_radius_error")
    time_to_ring: float | None = _paper("time_to_ring")
    peak_pos_error_5s: float | None = _paper("peak_pos_error_5s")
    peak_abs_e3_5s: float | None = _paper("peak_abs_e3_5s")


# --- the reference -------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class VdpReference:
    """The modified Van der Pol reference (14)-(21): its own values of ``[reference]``.

    ``mu`` rad/s, ``eps`` 1/(m^2 s), the start ``(x0, y0)`` m, and the speed
    governor's bounds ``v_max`` m/s and ``omega_max`` rad/s (0: off).
    """

    mu: float
    eps: float
    x0: float
    y0: float
    v_max: float
    omega_max: float

    @property
    def governed(self) -> bool:
        """True when the speed governor bounds the reference."""
        return bool(self.v_max or self.omega_max)


@dataclass(frozen=True, slots=True, kw_only=True)
class CircleReference:
    """The circle baseline: rate ``mu`` rad/s, start ``phase`` rad or ``"nearest"``."""

    mu: float
    phase: float | Literal["nearest"]


@dataclass(frozen=True, slots=True, kw_only=True)
class ReferenceSection:
    """``[reference]``: the reference generator and the ring it is about."""

    SECTION: ClassVar[str] = "reference"

    kind: str = setting("choice", "vdp", "reference generator", REFERENCE_NAMES)
    mu: float = setting("number", doc="angular rate on the cycle, rad/s (> 0); the circle's rate")
    eps: float = setting("number", 0.8, "VdP radial attraction, 1/(m^2 s) (> 0)")
    rho: float = setting("number", doc="ring radius, m (> 0)")
    direction: Direction = setting("choice", "cw", "direction of circulation", DIRECTIONS)
    x0: float | None = setting("number", doc="VdP reference start x, m", unset=True)
    y0: float | None = setting("number", doc="VdP reference start y, m", unset=True)
    cx: float = setting("number", 0.0, "ring centre x, m")
    cy: float = setting("number", 0.0, "ring centre y, m")
    phase: float | Literal["nearest"] = setting(
        "phase", "nearest", "circle start phase, rad, or 'nearest' to the robot"
    )
    v_max: float = setting("number", 0.0, "VdP speed governor: bound on v_r, m/s (0 = off)")
    omega_max: float = setting(
        "number", 0.0, "VdP speed governor: bound on |omega_r|, rad/s (0 = off)"
    )

    def __post_init__(self) -> None:
        for name in ("v_max", "omega_max"):
            not_negative(name, getattr(self, name), " (0 turns the governor off)")

    def select(self) -> VdpReference | CircleReference | None:
        """The typed view of ``kind``; a VdP reference needs its start ``(x0, y0)``.

        ``None`` for a kind registered beyond the two built-in ones: its registry
        entry reads and checks the values it uses
        (:mod:`ringnav.references.registry`).
        """
        if self.kind not in ("vdp", "circle"):
            return None
        if self.kind == "circle":
            if self.v_max or self.omega_max:
                raise ConfigError(
                    "reference.v_max",
                    "the speed governor applies to kind = 'vdp' only; set it to 0",
                )
            return CircleReference(mu=self.mu, phase=self.phase)
        if self.x0 is None:
            raise ConfigError("reference.x0", NOT_SET)
        if self.y0 is None:
            raise ConfigError("reference.y0", NOT_SET)
        return VdpReference(**values_of(self, ("mu", "eps", "x0", "y0", "v_max", "omega_max")))


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotSection:
    """``[robot]``: the start pose."""

    SECTION: ClassVar[str] = "robot"

    x0: float = setting("number", doc="start x, m")
    y0: float = setting("number", doc="start y, m")
    theta0: float = setting("number", doc="start heading, rad")

    @property
    def pose(self) -> tuple[float, float, float]:
        """``(x0, y0, theta0)``."""
        return (self.x0, self.y0, self.theta0)


@dataclass(frozen=True, slots=True, kw_only=True)
class ControllerSection:
    """``[controller]``: the law (26)-(27), its sign mode and the drift observer.

    The gains are checked by the law (``SlidingModeGains``), ``phi`` and
    ``observer_gain`` by the law and the observer, when the scenario is built.
    """

    SECTION: ClassVar[str] = "controller"

    k1: float = setting("number", doc="gain on e1, 1/s (> 0)")
    k2: float = setting("number", doc="lateral gain, rad/m^2 (> 0)")
    k3: float = setting("number", doc="heading gain, rad/s (> 0)")
    ks: float = setting("number", doc="switching gain, m/s (> 0)")
    sign: SignMode = setting("choice", "explicit", "discrete sign(e1)", SIGN_MODES)
    phi: float = setting("number", 0.01, "boundary-layer width for sign = 'saturation', m (> 0)")
    observer_gain: float = setting(
        "number", 0.0, "implicit sign: drift observer gain in (0, 2), 1 dead-beat; 0 off"
    )


# --- the disturbance -----------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class SinusoidDisturbance:
    """``d_i = amplitude_i sin(frequency_i t + phase_i)``: m/s and rad/s; rad/s; rad."""

    amplitude: Pair
    frequency: Pair
    phase: Pair


@dataclass(frozen=True, slots=True, kw_only=True)
class RandomDisturbance:
    """Uniform draws in ``[-bound_i, bound_i]`` held ``hold`` s, from ``seed``."""

    bound: Pair
    hold: float
    seed: int


@dataclass(frozen=True, slots=True, kw_only=True)
class FunctionDisturbance:
    """A user function ``'module:attr'``, ``f(t) -> (d1, d2)``, with its stated bound."""

    function: str
    bound: Pair


@dataclass(frozen=True, slots=True, kw_only=True)
class DisturbanceSection:
    """``[disturbance]``: the matched disturbance (d1, d2) on (v, omega)."""

    SECTION: ClassVar[str] = "disturbance"

    kind: DisturbanceKind = setting("choice", "none", "matched disturbance", DISTURBANCE_KINDS)
    d1_amplitude: float = setting("number", 0.0, "d1 amplitude (sinusoid) or bound (random), m/s")
    d1_frequency: float = setting("number", 0.0, "d1 angular frequency, rad/s")
    d1_phase: float = setting("number", 0.0, "d1 phase, rad")
    d2_amplitude: float = setting("number", 0.0, "d2 amplitude (sinusoid) or bound (random), rad/s")
    d2_frequency: float = setting("number", 0.0, "d2 angular frequency, rad/s")
    d2_phase: float = setting("number", 0.0, "d2 phase, rad")
    hold: float = setting("number", 1.0, "random: seconds each draw is held (> 0)")
    seed: int = setting("int", 0, "random: seed of the generator (>= 0)")
    function: str = setting("str", "", "function: 'module:attr', a callable f(t) -> (d1, d2)")

    def select(
        self,
    ) -> SinusoidDisturbance | RandomDisturbance | FunctionDisturbance | None:
        """The typed view of ``kind`` (``None`` for ``"none"``)."""
        amplitude = (self.d1_amplitude, self.d2_amplitude)
        if self.kind == "sinusoid":
            return SinusoidDisturbance(
                amplitude=amplitude,
                frequency=(self.d1_frequency, self.d2_frequency),
                phase=(self.d1_phase, self.d2_phase),
            )
        if self.kind == "random":
            return RandomDisturbance(bound=amplitude, hold=self.hold, seed=self.seed)
        if self.kind == "function":
            return FunctionDisturbance(function=self.function, bound=amplitude)
        return None


# --- simulation and maneuvers --------------------------------------------------------------


#: The largest ``sim.record_every``: far beyond any run's samples, small enough for the
#: kernels' 64-bit integers.
MAX_RECORD_EVERY = 2**31 - 1


@dataclass(frozen=True, slots=True, kw_only=True)
class SimSection:
    """``[sim]``: duration, control period and engine (checked by ``SimConfig``)."""

    SECTION: ClassVar[str] = "sim"

    t_final: float = setting("number", doc="duration, s (> 0)")
    dt: float = setting("number", 1e-3, "control period, s (> 0)")
    max_step: float = setting("number", 1e-3, "largest RK4 step between samples, s (> 0)")
    record_every: int = setting(
        "int", 1, "record every N-th control sample (>= 1); metrics still use every sample"
    )
    method: Method = setting(
        "choice", "sampled", "simulation engine: sampled-data, or event-driven Filippov", METHODS
    )
    rtol: float = setting(
        "number", 1e-9, "filippov: relative tolerance of the adaptive solver (> 0)"
    )
    atol: float = setting(
        "number", 1e-12, "filippov: absolute tolerance of the adaptive solver (> 0)"
    )

    def __post_init__(self) -> None:
        every = self.record_every
        if not 1 <= every <= MAX_RECORD_EVERY:  # the kernels take it as a 64-bit integer
            raise ConfigError(
                "record_every", f"must be an integer in [1, {MAX_RECORD_EVERY}] (1 records "
                f"every control sample), got {every!r}",
            )  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class ManeuverSection:
    """``[maneuver]``: lane changes and the ring exit (checked by the reference models)."""

    SECTION: ClassVar[str] = "maneuver"

    lanes: tuple[tuple[float, float], ...] = setting(
        "schedule", (), "lane changes: [[t_start, rho_new], ...] (VdP only)"
    )
    lane_change_time: float = setting("number", 4.0, "duration of each lane change, s (> 0)")
    exit_angle: float | None = setting(
        "optional", None, "leave the ring at this polar angle, rad (none: stay)"
    )
    exit_after: float = setting("number", 0.0, "earliest exit time, s (>= 0)")
    exit_ramp: float = setting("number", 1.0, "clothoid length from ring curvature to straight, m")

    @property
    def active(self) -> bool:
        """True when the scenario changes lanes or leaves the ring."""
        return bool(self.lanes) or self.exit_angle is not None
