"""The typed scenario: one frozen, validated dataclass per TOML section.

Each ``[section]`` of a scenario file is parsed into the dataclass of
:data:`SECTIONS` (``[reference]`` into :class:`ReferenceSection`, ...), and the
sections into one :class:`ScenarioConfig`. Every field carries its scenario
:class:`~ringnav.scenarios.keys.Key` in its metadata (TOML kind, choices,
default, unit and meaning); :mod:`ringnav.scenarios.schema` derives ``SCHEMA``
from them, so the keys a file may use are exactly the fields read here.

A section checks its own fields and names them bare (``rho: must be > 0``);
the loader adds the section (:func:`prefixed`), so the message reads
``reference.rho: must be > 0``. A range the model checks (the ring's radius,
the gains, ...) is checked by the model only, when the scenario is built.

Where the kinds of a section differ, :meth:`ReferenceSection.select` and
:meth:`DisturbanceSection.select` give the typed view of the kind in use
(:class:`VdpReference` or :class:`CircleReference`; :class:`SinusoidDisturbance`,
:class:`RandomDisturbance`, :class:`FunctionDisturbance` or ``None``).

A required key that the scenario does not give (``robot.x0`` in a phase
portrait, say) leaves its section unset; reading that section raises
``robot.x0: is required but not set``, as the flat view does.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import MISSING, dataclass, field, fields
from typing import Any, ClassVar, Literal, TypeVar

from ringnav.errors import ConfigError, require_nonnegative
from ringnav.scenarios.keys import REQUIRED, Key

#: The message for a required key that is not set.
NOT_SET = "is required but not set (in the file or with --set)"

Pair = tuple[float, float]


def setting(
    kind: str,
    default: Any = REQUIRED,
    doc: str = "",
    choices: tuple[str, ...] = (),
    *,
    unset: bool = False,
) -> Any:
    """A section field and its scenario key.

    Parameters
    ----------
    kind : str
        The TOML kind (:class:`~ringnav.scenarios.keys.Key`): ``number``, ``int``,
        ``bool``, ``choice``, ``phase``, ``optional``, ``schedule`` or ``str``.
    default : optional
        The value when the file does not give one; ``REQUIRED`` for none.
    doc : str
        Meaning and unit, as ``ringnav scenarios --keys`` prints them.
    choices : tuple of str
        The allowed values of a ``choice``.
    unset : bool
        For a key without a default that only some uses need (the VdP start, the
        paper's numbers): the field is ``None`` when the file does not give it,
        instead of leaving the whole section unset.
    """
    meta = {"key": Key(kind, default, doc, tuple(choices))}
    if default is not REQUIRED:
        return field(default=default, metadata=meta)
    if unset:
        return field(default=None, metadata=meta)
    return field(metadata=meta)


def section_keys(cls: type) -> dict[str, Key]:
    """The scenario keys of a section dataclass, in field order."""
    return {f.name: f.metadata["key"] for f in fields(cls)}


@contextmanager
def prefixed(section: str) -> Iterator[None]:
    """Re-raise a :class:`ConfigError` that names a bare field as ``section.field``."""
    try:
        yield
    except ConfigError as exc:
        if "." in exc.field:
            raise
        raise ConfigError(f"{section}.{exc.field}", exc.detail) from None


def _not_negative(name: str, value: float, why: str = "") -> None:
    if value < 0:
        raise ConfigError(name, f"must be >= 0{why}, got {value!r}")


# --- descriptive sections ------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class ScenarioSection:
    """``[scenario]``: what the run is; it never changes the numbers (but ``kind``)."""

    SECTION: ClassVar[str] = "scenario"

    name: str = setting("str", "", "short name")
    description: str = setting("str", "", "one line shown by `ringnav scenarios`")
    kind: Literal["closed-loop", "portrait"] = setting(
        "choice",
        "closed-loop",
        "closed-loop run, or the oscillator alone",
        ("closed-loop", "portrait"),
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

    kind: Literal["vdp", "circle"] = setting(
        "choice", "vdp", "reference generator", ("vdp", "circle")
    )
    mu: float = setting("number", doc="angular rate on the cycle, rad/s (> 0); the circle's rate")
    eps: float = setting("number", 0.8, "VdP radial attraction, 1/(m^2 s) (> 0)")
    rho: float = setting("number", doc="ring radius, m (> 0)")
    direction: Literal["cw", "ccw"] = setting(
        "choice", "cw", "direction of circulation", ("cw", "ccw")
    )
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
            _not_negative(name, getattr(self, name), " (0 turns the governor off)")

    def select(self) -> VdpReference | CircleReference:
        """The typed view of ``kind``; a VdP reference needs its start ``(x0, y0)``."""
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
        return VdpReference(
            mu=self.mu,
            eps=self.eps,
            x0=self.x0,
            y0=self.y0,
            v_max=self.v_max,
            omega_max=self.omega_max,
        )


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
    sign: Literal["explicit", "implicit", "saturation"] = setting(
        "choice", "explicit", "discrete sign(e1)", ("explicit", "implicit", "saturation")
    )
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

    kind: Literal["none", "sinusoid", "random", "function"] = setting(
        "choice", "none", "matched disturbance", ("none", "sinusoid", "random", "function")
    )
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


@dataclass(frozen=True, slots=True, kw_only=True)
class SimSection:
    """``[sim]``: duration, control period and engine (checked by ``SimConfig``)."""

    SECTION: ClassVar[str] = "sim"

    t_final: float = setting("number", doc="duration, s (> 0)")
    dt: float = setting("number", 1e-3, "control period, s (> 0)")
    max_step: float = setting("number", 1e-3, "largest RK4 step between samples, s (> 0)")
    method: Literal["sampled", "filippov"] = setting(
        "choice",
        "sampled",
        "simulation engine: sampled-data, or event-driven Filippov",
        ("sampled", "filippov"),
    )
    rtol: float = setting(
        "number", 1e-9, "filippov: relative tolerance of the adaptive solver (> 0)"
    )
    atol: float = setting(
        "number", 1e-12, "filippov: absolute tolerance of the adaptive solver (> 0)"
    )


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


# --- the robot replica of Section 6 (docs/ROBOT-INTERFACE.md) ------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class PlantSection:
    """``[plant]``: which plant, and the replica's physical parameters.

    A plant other than ``ideal`` runs the runtime loop (sensors -> estimator ->
    law -> wheels); the parameters are checked by ``DiffDriveParams``.
    """

    SECTION: ClassVar[str] = "plant"

    kind: Literal["ideal", "kinematic", "mujoco"] = setting(
        "choice",
        "ideal",
        "ideal: exact state feedback on (1)-(3); kinematic: unicycle through wheels, "
        "sensors and estimator; mujoco: physics replica (extra ringnav[physics])",
        ("ideal", "kinematic", "mujoco"),
    )
    timestep: float = setting("number", 1e-3, "physics step, s (1e-4 .. 5e-3)")
    wheel_separation: float = setting("number", 0.20, "wheelbase (track width), m (> 0)")
    wheel_radius: float = setting("number", 0.066, "wheel radius, m (> 0)")
    chassis_mass: float = setting("number", 1.4, "chassis mass, kg (> 0)")
    wheel_mass: float = setting("number", 0.06, "mass of each wheel, kg (> 0)")
    max_wheel_speed: float = setting("number", 15.0, "motor speed limit, rad/s (> 0)")
    max_wheel_torque: float = setting("number", 0.6, "motor torque limit, N m (> 0)")
    servo_gain: float = setting("number", 0.3, "wheel speed servo gain, N m s/rad (> 0)")
    friction: float = setting("number", 0.9, "wheel/floor sliding friction (> 0)")


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorsSection:
    """``[sensors]``: encoders and IMU (rates and noise checked by the sensor models)."""

    SECTION: ClassVar[str] = "sensors"

    seed: int = setting("int", 0, "seed of the sensor noise, bias and dropouts (>= 0)")
    encoder_cpr: int = setting("int", 1320, "encoder counts per wheel revolution (> 0)")
    encoder_rate: float = setting("number", 100.0, "encoder sample rate, Hz (> 0)")
    gyro_rate: float = setting("number", 200.0, "gyro sample rate, Hz (> 0)")
    gyro_noise_density: float = setting(
        "number", 0.005 * math.pi / 180, "gyro noise density, rad/s/sqrt(Hz) (>= 0)"
    )
    gyro_bias_sigma: float = setting("number", math.pi / 180, "per-run gyro bias std, rad/s (>= 0)")
    accel: bool = setting("bool", False, "also sample the accelerometer (recorded, not used)")

    def __post_init__(self) -> None:
        require_nonnegative("seed", self.seed)


@dataclass(frozen=True, slots=True, kw_only=True)
class EstimatorSection:
    """``[estimator]``: wheel odometry fused with the gyro."""

    SECTION: ClassVar[str] = "estimator"

    calibration_time: float = setting("number", 1.0, "gyro bias calibration at rest, s (>= 0)")
    max_gyro_gap: float = setting("number", 0.05, "longer gyro gaps are bridged by the encoders, s")


@dataclass(frozen=True, slots=True, kw_only=True)
class RuntimeSection:
    """``[runtime]``: the fixed-rate loop on the robot (checked by ``RuntimeConfig``)."""

    SECTION: ClassVar[str] = "runtime"

    linear_x_max_velocity: float = setting("number", 1.0, "diff_drive linear.x.max_velocity, m/s")
    linear_x_max_acceleration: float = setting(
        "number", 2.0, "diff_drive linear.x.max_acceleration, m/s^2"
    )
    angular_z_max_velocity: float = setting(
        "number", 4.0, "diff_drive angular.z.max_velocity, rad/s"
    )
    angular_z_max_acceleration: float = setting(
        "number", 8.0, "diff_drive angular.z.max_acceleration, rad/s^2"
    )
    cmd_vel_timeout: float = setting("number", 0.5, "watchdog: largest estimate age, s (> 0)")
    reference_step: float = setting("number", 0.02, "largest RK4 step of the reference, s (> 0)")
    hold_reference: bool = setting("bool", False, "freeze the reference while the watchdog stops")


@dataclass(frozen=True, slots=True, kw_only=True)
class FaultsSection:
    """``[faults]``: what goes wrong on the replica (checked by ``Faults``)."""

    SECTION: ClassVar[str] = "faults"

    encoder_dropout: float = setting("number", 0.0, "probability an encoder sample is lost [0, 1)")
    gyro_dropout: float = setting("number", 0.0, "probability a gyro sample is lost [0, 1)")
    latency: float = setting("number", 0.0, "measurement delivery delay, s (>= 0)")
    gyro_bias_drift: float = setting("number", 0.0, "gyro bias drift after calibration, rad/s^2")
    dead_zone: float = setting("number", 0.0, "motor dead zone on wheel setpoints, rad/s (>= 0)")
    slip_friction: float = setting("number", 1.0, "friction factor in the slip window (> 0)")
    slip_start: float = setting("number", 0.0, "slip window start, s")
    slip_duration: float = setting("number", 0.0, "slip window length, s (0: none)")
    stall_wheel: Literal["none", "left", "right"] = setting(
        "choice", "none", "wheel held at zero", ("none", "left", "right")
    )
    stall_start: float = setting("number", 0.0, "stall window start, s")
    stall_duration: float = setting("number", 0.0, "stall window length, s (0: none)")
    blackout_start: float = setting("number", 0.0, "all-sensor blackout start, s")
    blackout_duration: float = setting("number", 0.0, "all-sensor blackout length, s (0: none)")

    def as_kwargs(self) -> dict[str, Any]:
        """The fields by name, as ``Faults(**...)`` takes them."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: The sections of a scenario file, in the order of ``ringnav scenarios --keys``.
SECTIONS: dict[str, type] = {
    cls.SECTION: cls
    for cls in (
        ScenarioSection,
        ReferenceSection,
        RobotSection,
        ControllerSection,
        DisturbanceSection,
        SimSection,
        ManeuverSection,
        PaperSection,
        PlantSection,
        SensorsSection,
        EstimatorSection,
        RuntimeSection,
        FaultsSection,
    )
}

_S = TypeVar("_S")

#: Per section: (field name, its ``section.key``, its Key, whether it must be given).
_FIELDS: dict[str, tuple[tuple[str, str, Key, bool], ...]] = {
    section: tuple(
        (f.name, f"{section}.{f.name}", f.metadata["key"], f.default is MISSING)
        for f in fields(cls)
    )
    for section, cls in SECTIONS.items()
}


def parse_values(raw: Mapping[str, Any]) -> dict[str, Any]:
    """Parse flat ``section.key`` values by their key kinds; fill in the defaults.

    Keys that ``raw`` does not give and that have no default are left out. Each
    value is checked under its bare name and reported as ``section.key``.
    """
    values: dict[str, Any] = {}
    for section in SECTIONS:
        with prefixed(section):
            for name, fname, key, _ in _FIELDS[section]:
                if fname in raw:
                    values[fname] = key.parse(name, raw[fname])
                elif key.default is not REQUIRED:
                    values[fname] = key.default
    return values


@dataclass(frozen=True, slots=True, kw_only=True)
class ScenarioConfig:
    """The typed scenario: one validated section dataclass per ``[section]``.

    Built from the flat parsed values by :meth:`from_values` (the loader does it
    when a scenario is loaded). A section whose required key is not set is left
    unset; reading it raises :class:`~ringnav.errors.ConfigError` naming that key.
    """

    sections: Mapping[str, object]
    unset: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> ScenarioConfig:
        """Build and validate every section that has all its required keys."""
        sections: dict[str, object] = {}
        unset: dict[str, str] = {}
        for section, section_cls in SECTIONS.items():
            kwargs: dict[str, Any] = {}
            for name, fname, _, required in _FIELDS[section]:
                if fname in values:
                    kwargs[name] = values[fname]
                elif required:
                    unset.setdefault(section, fname)
            if section in unset:
                continue
            with prefixed(section):
                sections[section] = section_cls(**kwargs)
        return cls(sections=sections, unset=unset)

    def _section(self, name: str, kind: type[_S]) -> _S:
        if name in self.unset:
            raise ConfigError(self.unset[name], NOT_SET)
        out = self.sections[name]
        assert isinstance(out, kind)
        return out

    @property
    def scenario(self) -> ScenarioSection:
        """``[scenario]``."""
        return self._section("scenario", ScenarioSection)

    @property
    def reference(self) -> ReferenceSection:
        """``[reference]``."""
        return self._section("reference", ReferenceSection)

    @property
    def robot(self) -> RobotSection:
        """``[robot]``."""
        return self._section("robot", RobotSection)

    @property
    def controller(self) -> ControllerSection:
        """``[controller]``."""
        return self._section("controller", ControllerSection)

    @property
    def disturbance(self) -> DisturbanceSection:
        """``[disturbance]``."""
        return self._section("disturbance", DisturbanceSection)

    @property
    def sim(self) -> SimSection:
        """``[sim]``."""
        return self._section("sim", SimSection)

    @property
    def maneuver(self) -> ManeuverSection:
        """``[maneuver]``."""
        return self._section("maneuver", ManeuverSection)

    @property
    def paper(self) -> PaperSection:
        """``[paper]``."""
        return self._section("paper", PaperSection)

    @property
    def plant(self) -> PlantSection:
        """``[plant]``."""
        return self._section("plant", PlantSection)

    @property
    def sensors(self) -> SensorsSection:
        """``[sensors]``."""
        return self._section("sensors", SensorsSection)

    @property
    def estimator(self) -> EstimatorSection:
        """``[estimator]``."""
        return self._section("estimator", EstimatorSection)

    @property
    def runtime(self) -> RuntimeSection:
        """``[runtime]``."""
        return self._section("runtime", RuntimeSection)

    @property
    def faults(self) -> FaultsSection:
        """``[faults]``."""
        return self._section("faults", FaultsSection)
