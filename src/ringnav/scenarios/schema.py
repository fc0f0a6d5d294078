"""The scenario schema: every key a scenario file or ``--set`` may use.

A scenario is a TOML file with sections ``[scenario]``, ``[reference]``,
``[robot]``, ``[controller]``, ``[disturbance]``, ``[sim]`` and ``[paper]``.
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
        if self.kind == "phase":
            if value == "nearest":
                return value
            try:
                return to_number(field, value)
            except ConfigError:
                raise ConfigError(
                    field, f"must be a number (rad) or 'nearest', got {value!r}"
                ) from None
        if not isinstance(value, str):
            raise ConfigError(field, f"must be a string, got {value!r}")
        return value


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
    "paper": {name: Key("number", REQUIRED, f"paper's reported {name}") for name in PAPER_KEYS},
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
