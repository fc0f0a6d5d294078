"""The scenario schema: every key a scenario file or ``--set`` may use.

A scenario is a TOML file with sections ``[scenario]``, ``[reference]``,
``[robot]``, ``[controller]``, ``[disturbance]``, ``[sim]`` and ``[paper]``,
and for the robot replica ``[plant]``, ``[sensors]``, ``[estimator]``,
``[runtime]`` and ``[faults]``.
This module lists every allowed key with its type, default and meaning; any
other key is an error. Numbers may be written as TOML numbers or as simple
expressions in ``pi`` (``"pi/4"``, ``"-3*pi/2"``).
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ringnav.errors import ConfigError

REQUIRED: Any = object()


@dataclass(frozen=True, slots=True)
class Key:
    """One scenario key: its type, default and description."""

    kind: str  # "number" | "int" | "str" | "choice" | "phase" | "bool"
    default: Any = REQUIRED
    doc: str = ""
    choices: tuple[str, ...] = ()

    def parse(self, field: str, value: Any) -> Any:
        """Check and convert ``value``; raise :class:`ConfigError` naming ``field``."""
        if self.kind == "number":
            return to_number(field, value)
        if self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(field, f"must be an integer, got {value!r}")
            return value
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise ConfigError(field, f"must be true or false, got {value!r}")
            return value
        if self.kind == "choice":
            if value not in self.choices:
                allowed = ", ".join(repr(c) for c in self.choices)
                raise ConfigError(field, f"must be one of {allowed}, got {value!r}")
            return value
        if self.kind == "phase":  # a number or "nearest"
            if value == "nearest":
                return value
            try:
                return to_number(field, value)
            except ConfigError:
                raise ConfigError(
                    field, f"must be a number (rad) or 'nearest', got {value!r}"
                ) from None
        if self.kind == "optional":
            return None if value in (None, "none") else to_number(field, value)
        if self.kind == "schedule":
            return to_schedule(field, value)
        if not isinstance(value, str):
            raise ConfigError(field, f"must be a string, got {value!r}")
        return value


def to_schedule(field: str, value: Any) -> tuple[tuple[float, float], ...]:
    """A list of ``[time, value]`` pairs, e.g. ``[[10, 2.5], [30, 2.0]]``."""
    if not isinstance(value, list | tuple):
        raise ConfigError(field, f"must be a list of [time, value] pairs, got {value!r}")
    pairs = []
    for item in value:
        if not isinstance(item, list | tuple) or len(item) != 2:
            raise ConfigError(field, f"must be a list of [time, value] pairs, got {value!r}")
        pairs.append((to_number(field, item[0]), to_number(field, item[1])))
    return tuple(pairs)


_BINOPS: dict[type, Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
}


def to_number(field: str, value: Any) -> float:
    """A finite float from a number or a ``pi`` expression string."""
    if isinstance(value, bool):
        raise ConfigError(field, f"must be a number, got {value!r}")
    if isinstance(value, int | float):
        out = float(value)
    elif isinstance(value, str):
        try:
            out = float(_eval(ast.parse(value.strip(), mode="eval").body))
        except (SyntaxError, ValueError, ZeroDivisionError, KeyError):
            raise ConfigError(
                field, f"must be a number (or an expression in pi such as 'pi/4'), got {value!r}"
            ) from None
    else:
        raise ConfigError(field, f"must be a number, got {value!r}")
    if not math.isfinite(out):
        raise ConfigError(field, f"must be finite, got {value!r}")
    return out


def _eval(node: ast.AST) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
        if isinstance(node.value, bool):
            raise ValueError("bool")
        return float(node.value)
    if isinstance(node, ast.Name) and node.id == "pi":
        return math.pi
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        x = _eval(node.operand)
        return -x if isinstance(node.op, ast.USub) else x
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        return _BINOPS[type(node.op)](_eval(node.left), _eval(node.right))
    raise ValueError("unsupported expression")


#: The metrics a ``[paper]`` section may quote (see :mod:`ringnav.metrics`).
PAPER_KEYS = (
    "peak_abs_v",
    "peak_abs_omega",
    "peak_abs_e1",
    "peak_abs_e2",
    "peak_abs_e3",
    "peak_pos_error",
    "final_radius_error",
    "time_to_ring",
    "peak_pos_error_5s",
    "peak_abs_e3_5s",
)

SCHEMA: dict[str, dict[str, Key]] = {
    "scenario": {
        "name": Key("str", "", "short name"),
        "description": Key("str", "", "one line shown by `ringnav scenarios`"),
        "kind": Key(
            "choice",
            "closed-loop",
            "closed-loop run, or the oscillator alone",
            ("closed-loop", "portrait"),
        ),
        "figure": Key("str", "", "the paper figure this reproduces, e.g. 'Fig. 2'"),
        "paper_source": Key("str", "", "where the [paper] numbers are stated"),
        "base": Key("str", "", "a bundled scenario (or path) whose values this file overrides"),
    },
    "reference": {
        "kind": Key("choice", "vdp", "reference generator", ("vdp", "circle")),
        "mu": Key("number", REQUIRED, "angular rate on the cycle, rad/s (> 0); the circle's rate"),
        "eps": Key("number", 0.8, "VdP radial attraction, 1/(m^2 s) (> 0)"),
        "rho": Key("number", REQUIRED, "ring radius, m (> 0)"),
        "direction": Key("choice", "cw", "direction of circulation", ("cw", "ccw")),
        "x0": Key("number", REQUIRED, "VdP reference start x, m"),
        "y0": Key("number", REQUIRED, "VdP reference start y, m"),
        "cx": Key("number", 0.0, "ring centre x, m"),
        "cy": Key("number", 0.0, "ring centre y, m"),
        "phase": Key("phase", "nearest", "circle start phase, rad, or 'nearest' to the robot"),
        "v_max": Key("number", 0.0, "VdP speed governor: bound on v_r, m/s (0 = off)"),
        "omega_max": Key("number", 0.0, "VdP speed governor: bound on |omega_r|, rad/s (0 = off)"),
    },
    "robot": {
        "x0": Key("number", REQUIRED, "start x, m"),
        "y0": Key("number", REQUIRED, "start y, m"),
        "theta0": Key("number", REQUIRED, "start heading, rad"),
    },
    "controller": {
        "k1": Key("number", REQUIRED, "gain on e1, 1/s (> 0)"),
        "k2": Key("number", REQUIRED, "lateral gain, rad/m^2 (> 0)"),
        "k3": Key("number", REQUIRED, "heading gain, rad/s (> 0)"),
        "ks": Key("number", REQUIRED, "switching gain, m/s (> 0)"),
        "sign": Key(
            "choice", "explicit", "discrete sign(e1)", ("explicit", "implicit", "saturation")
        ),
        "phi": Key("number", 0.01, "boundary-layer width for sign = 'saturation', m (> 0)"),
        "observer_gain": Key(
            "number", 0.0, "implicit sign: drift observer gain in (0, 2), 1 dead-beat; 0 off"
        ),
    },
    "disturbance": {
        "kind": Key(
            "choice", "none", "matched disturbance", ("none", "sinusoid", "random", "function")
        ),
        "d1_amplitude": Key("number", 0.0, "d1 amplitude (sinusoid) or bound (random), m/s"),
        "d1_frequency": Key("number", 0.0, "d1 angular frequency, rad/s"),
        "d1_phase": Key("number", 0.0, "d1 phase, rad"),
        "d2_amplitude": Key("number", 0.0, "d2 amplitude (sinusoid) or bound (random), rad/s"),
        "d2_frequency": Key("number", 0.0, "d2 angular frequency, rad/s"),
        "d2_phase": Key("number", 0.0, "d2 phase, rad"),
        "hold": Key("number", 1.0, "random: seconds each draw is held (> 0)"),
        "seed": Key("int", 0, "random: seed of the generator (>= 0)"),
        "function": Key("str", "", "function: 'module:attr', a callable f(t) -> (d1, d2)"),
    },
    "sim": {
        "t_final": Key("number", REQUIRED, "duration, s (> 0)"),
        "dt": Key("number", 1e-3, "control period, s (> 0)"),
        "max_step": Key("number", 1e-3, "largest RK4 step between samples, s (> 0)"),
        "method": Key(
            "choice",
            "sampled",
            "simulation engine: sampled-data, or event-driven Filippov",
            ("sampled", "filippov"),
        ),
        "rtol": Key("number", 1e-9, "filippov: relative tolerance of the adaptive solver (> 0)"),
        "atol": Key("number", 1e-12, "filippov: absolute tolerance of the adaptive solver (> 0)"),
    },
    "maneuver": {
        "lanes": Key("schedule", (), "lane changes: [[t_start, rho_new], ...] (VdP only)"),
        "lane_change_time": Key("number", 4.0, "duration of each lane change, s (> 0)"),
        "exit_angle": Key("optional", None, "leave the ring at this polar angle, rad (none: stay)"),
        "exit_after": Key("number", 0.0, "earliest exit time, s (>= 0)"),
        "exit_ramp": Key("number", 1.0, "clothoid length from ring curvature to straight, m"),
    },
    "paper": {name: Key("number", REQUIRED, f"paper's reported {name}") for name in PAPER_KEYS},
    # The robot replica of Section 6 (see docs/ROBOT-INTERFACE.md): a plant other
    # than "ideal" runs the runtime loop (sensors -> estimator -> law -> wheels).
    "plant": {
        "kind": Key(
            "choice",
            "ideal",
            "ideal: exact state feedback on (1)-(3); kinematic: unicycle through wheels, "
            "sensors and estimator; mujoco: physics replica (extra ringnav[physics])",
            ("ideal", "kinematic", "mujoco"),
        ),
        "timestep": Key("number", 1e-3, "physics step, s (1e-4 .. 5e-3)"),
        "wheel_separation": Key("number", 0.20, "wheelbase (track width), m (> 0)"),
        "wheel_radius": Key("number", 0.066, "wheel radius, m (> 0)"),
        "chassis_mass": Key("number", 1.4, "chassis mass, kg (> 0)"),
        "wheel_mass": Key("number", 0.06, "mass of each wheel, kg (> 0)"),
        "max_wheel_speed": Key("number", 15.0, "motor speed limit, rad/s (> 0)"),
        "max_wheel_torque": Key("number", 0.6, "motor torque limit, N m (> 0)"),
        "servo_gain": Key("number", 0.3, "wheel speed servo gain, N m s/rad (> 0)"),
        "friction": Key("number", 0.9, "wheel/floor sliding friction (> 0)"),
    },
    "sensors": {
        "seed": Key("int", 0, "seed of the sensor noise, bias and dropouts (>= 0)"),
        "encoder_cpr": Key("int", 1320, "encoder counts per wheel revolution (> 0)"),
        "encoder_rate": Key("number", 100.0, "encoder sample rate, Hz (> 0)"),
        "gyro_rate": Key("number", 200.0, "gyro sample rate, Hz (> 0)"),
        "gyro_noise_density": Key(
            "number", 0.005 * math.pi / 180, "gyro noise density, rad/s/sqrt(Hz) (>= 0)"
        ),
        "gyro_bias_sigma": Key("number", math.pi / 180, "per-run gyro bias std, rad/s (>= 0)"),
        "accel": Key("bool", False, "also sample the accelerometer (recorded, not used)"),
    },
    "estimator": {
        "calibration_time": Key("number", 1.0, "gyro bias calibration at rest, s (>= 0)"),
        "max_gyro_gap": Key("number", 0.05, "longer gyro gaps are bridged by the encoders, s"),
    },
    "runtime": {
        "linear_x_max_velocity": Key("number", 1.0, "diff_drive linear.x.max_velocity, m/s"),
        "linear_x_max_acceleration": Key(
            "number", 2.0, "diff_drive linear.x.max_acceleration, m/s^2"
        ),
        "angular_z_max_velocity": Key("number", 4.0, "diff_drive angular.z.max_velocity, rad/s"),
        "angular_z_max_acceleration": Key(
            "number", 8.0, "diff_drive angular.z.max_acceleration, rad/s^2"
        ),
        "cmd_vel_timeout": Key("number", 0.5, "watchdog: largest estimate age, s (> 0)"),
        "reference_step": Key("number", 0.02, "largest RK4 step of the reference, s (> 0)"),
        "hold_reference": Key("bool", False, "freeze the reference while the watchdog stops"),
    },
    "faults": {
        "encoder_dropout": Key("number", 0.0, "probability an encoder sample is lost [0, 1)"),
        "gyro_dropout": Key("number", 0.0, "probability a gyro sample is lost [0, 1)"),
        "latency": Key("number", 0.0, "measurement delivery delay, s (>= 0)"),
        "gyro_bias_drift": Key("number", 0.0, "gyro bias drift after calibration, rad/s^2"),
        "dead_zone": Key("number", 0.0, "motor dead zone on wheel setpoints, rad/s (>= 0)"),
        "slip_friction": Key("number", 1.0, "friction factor in the slip window (> 0)"),
        "slip_start": Key("number", 0.0, "slip window start, s"),
        "slip_duration": Key("number", 0.0, "slip window length, s (0: none)"),
        "stall_wheel": Key("choice", "none", "wheel held at zero", ("none", "left", "right")),
        "stall_start": Key("number", 0.0, "stall window start, s"),
        "stall_duration": Key("number", 0.0, "stall window length, s (0: none)"),
        "blackout_start": Key("number", 0.0, "all-sensor blackout start, s"),
        "blackout_duration": Key("number", 0.0, "all-sensor blackout length, s (0: none)"),
    },
}


def key_for(field: str) -> Key:
    """The schema entry of ``section.key``; unknown fields raise :class:`ConfigError`."""
    section, _, name = field.partition(".")
    if section not in SCHEMA:
        allowed = ", ".join(SCHEMA)
        raise ConfigError(field, f"unknown section {section!r}; sections are {allowed}")
    keys = SCHEMA[section]
    if name not in keys:
        allowed = ", ".join(keys)
        raise ConfigError(field, f"unknown key; [{section}] allows {allowed}")
    return keys[name]


def flatten(doc: Mapping[str, Any]) -> dict[str, Any]:
    """``{"robot": {"x0": 1}}`` -> ``{"robot.x0": 1}``, rejecting unknown keys."""
    flat: dict[str, Any] = {}
    for section, body in doc.items():
        if not isinstance(body, Mapping):
            raise ConfigError(section, "must be a [section] table of key = value lines")
        for name, value in body.items():
            field = f"{section}.{name}"
            key_for(field)
            flat[field] = value
    return flat
