"""What each engine models, and the check that refuses a scenario it cannot run.

Every scenario key is honoured by an engine or refused by it, before anything
runs: no engine silently ignores a key. Two rules apply, in this order.

1. **The engine models the key.** Each :class:`Engine` lists the keys it
   honours (and, for the keys that select an engine, the values it accepts). A
   key it does not honour must keep its default; a key without a default
   (``robot.x0``, the gains, ...) must not be set by the scenario's own file or
   ``--set``. So a sweep on base ``exp6`` (``plant.kind = 'mujoco'``) or with
   ``reference.v_max`` set is refused by the batch engine, with what to run
   instead.
2. **The key does something in this scenario.** A key that the scenario's own
   file or ``--set`` gives (not one inherited through ``scenario.base``) must
   matter given the other values: ``reference.phase`` only for a circle,
   ``controller.phi`` only with ``controller.sign = 'saturation'``, a fault's
   start only with a non-zero duration, and so on (:data:`RELEVANCE`). A value
   from the file that an override makes moot is accepted:
   ``ringnav run fig2 --set reference.kind=circle`` keeps fig2's VdP start unused.

``scenario.*`` and ``paper.*`` describe a run and never change it; every engine
accepts them. :func:`engine_for` names the engine that ``ringnav run`` uses
for a scenario; the batch engine (``ringnav sweep``, the studies) checks its
base scenario and its varied columns with :func:`check_batch`, and the benchmark
(``ringnav benchmark --set``) its scenario with :data:`BENCHMARK` or
:data:`BENCHMARK_MUJOCO` (``ringnav.benchmark.scenario``).
``tests/scenarios/test_engine_coverage.py`` changes every key on every engine
and asserts that the result changes or this check refuses the key.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from typing import Any

from ringnav.core.errors import ConfigError, require_extra
from ringnav.scenarios.loader import Scenario
from ringnav.scenarios.runs import (
    Runner,
    run_filippov,
    run_fleet,
    run_fleet_replica,
    run_portrait,
    run_replica,
    run_sampled,
)
from ringnav.scenarios.schema import REQUIRED, SCHEMA
from ringnav.scenarios.sections import DISTURBANCE_KINDS

logger = logging.getLogger(__name__)

#: Sections that describe a run and never change it.
DESCRIPTIVE = ("scenario", "paper")


def _keys(*patterns: str) -> frozenset[str]:
    """Schema keys matching ``section.*`` or ``section.key`` patterns."""
    out: set[str] = set()
    for pattern in patterns:
        section, _, name = pattern.partition(".")
        names = SCHEMA[section] if name == "*" else (name,)
        for n in names:
            if n not in SCHEMA[section]:
                raise KeyError(f"{section}.{n} is not a schema key")
            out.add(f"{section}.{n}")
    return frozenset(out)


REFERENCE = _keys(
    "reference.kind",
    "reference.mu",
    "reference.eps",
    "reference.rho",
    "reference.direction",
    "reference.x0",
    "reference.y0",
    "reference.cx",
    "reference.cy",
    "reference.phase",
)
GOVERNOR = _keys("reference.v_max", "reference.omega_max")
LAW = _keys("controller.k1", "controller.k2", "controller.k3", "controller.ks", "controller.sign")
ROBOT_REPLICA = _keys("plant.*", "sensors.*", "estimator.*", "runtime.*", "faults.*")
#: What the kinematic plant has no model of: mass, motors' torque, servo, friction, slip.
MUJOCO_ONLY = _keys(
    "plant.chassis_mass",
    "plant.wheel_mass",
    "plant.max_wheel_torque",
    "plant.servo_gain",
    "plant.friction",
    "faults.slip_friction",
    "faults.slip_start",
    "faults.slip_duration",
)


@dataclass(frozen=True, slots=True, kw_only=True)
class Engine:
    """An engine and the scenario keys it models.

    Parameters
    ----------
    name : str
        As error messages name it, e.g. ``"batch"``.
    honours : frozenset of str
        ``section.key`` names the engine reads and models.
    values : mapping
        For keys whose value selects an engine (``sim.method``, ``plant.kind``,
        ...), the values this engine accepts.
    instead : str
        What to do for a key this engine does not model.
    extra : (str, str, str), optional
        ``(key, module, extra)`` when the engine needs an optional dependency:
        the key that selects the engine, the module and the ringnav extra that
        installs it. :func:`check_engine` imports it through
        :func:`~ringnav.core.errors.require_extra` before anything runs.
    run : callable, optional
        How the engine runs one checked scenario (:mod:`ringnav.scenarios.runs`):
        ``run(scenario, progress=..., kernel=...) -> Outcome``, the trajectory and
        its metrics. ``ringnav run``, the explorer and the fleet driver call it;
        None for the engines with their own driver (the batch engine runs packed
        batches, :func:`ringnav.scenarios.batch_runs.batch_runner`; the benchmark
        its methods).
    """

    name: str
    honours: frozenset[str]
    values: Mapping[str, tuple[Any, ...]] = field(default_factory=dict)
    instead: str = ""
    extra: tuple[str, str, str] | None = None
    run: Runner | None = None

    def models(self, key: str) -> bool:
        """True when the engine reads and models ``key``."""
        return key.partition(".")[0] in DESCRIPTIVE or key in self.honours


_SELECT = {"scenario.kind": ("closed-loop",), "plant.kind": ("ideal",)}
#: The disturbance kinds the sampled-data batch and fleet engines simulate: every kind of
#: the model but a user function (Python, not compiled into the kernels).
_ANY_DISTURBANCE = tuple(k for k in DISTURBANCE_KINDS if k != "function")


def _sampled(
    scenario: str, plant: str, disturbance: tuple[str, ...], reference: tuple[str, ...] = ()
) -> dict[str, tuple[str, ...]]:
    """The ``values`` of a sampled-data engine of ``scenario.kind`` on ``plant.kind``."""
    values: dict[str, tuple[str, ...]] = {
        "scenario.kind": (scenario,),
        "plant.kind": (plant,),
        "sim.method": ("sampled",),
    }
    if reference:
        values["reference.kind"] = reference
    return {**values, "disturbance.kind": disturbance}


_RUN = "run it with `ringnav run` (one run at a time)"

SAMPLED = Engine(
    name="sampled",
    run=run_sampled,
    honours=REFERENCE
    | GOVERNOR
    | _keys("robot.*", "controller.*", "disturbance.*", "maneuver.*")
    | _keys("sim.t_final", "sim.dt", "sim.max_step", "sim.record_every", "sim.method")
    | _keys("plant.kind"),
    values={**_SELECT, "sim.method": ("sampled",)},
    instead="the ideal plant (plant.kind = 'ideal') has no wheels, sensors or runtime; "
    "set plant.kind = 'kinematic' or 'mujoco' for the robot replica, or remove it",
)
FILIPPOV = Engine(
    name="filippov",
    run=run_filippov,
    honours=REFERENCE
    | GOVERNOR
    | LAW
    | _keys("robot.*", "disturbance.*", "maneuver.lanes", "maneuver.lane_change_time")
    | _keys("sim.t_final", "sim.dt", "sim.method", "sim.rtol", "sim.atol", "plant.kind"),
    # controller.sign chooses how a sampled law evaluates sign(e1); the continuous
    # law has the set-valued sign only. The ring exit switches at control samples.
    values={**_SELECT, "sim.method": ("filippov",), "controller.sign": ("explicit",)},
    instead="the Filippov engine solves the continuous law (26)-(27) with the set-valued "
    "sign(e1) and an adaptive solver (sim.rtol, sim.atol); sampled-data discretizations "
    "of the sign and the ring exit (a switch at control samples) need sim.method = 'sampled'",
)
_REPLICA_COMMON = (
    REFERENCE
    | GOVERNOR
    | _keys("robot.*", "controller.*", "maneuver.*")
    | _keys("sim.t_final", "sim.dt", "sim.method", "disturbance.kind")
)
KINEMATIC = Engine(
    name="runtime (plant.kind = 'kinematic')",
    run=run_replica,
    honours=_REPLICA_COMMON | (ROBOT_REPLICA - MUJOCO_ONLY),
    values=_sampled("closed-loop", "kinematic", ("none",)),
    instead="the kinematic replica has ideal wheels without mass, friction or slip, no "
    "injected disturbance (use [faults]) and integrates the reference with "
    "runtime.reference_step; set plant.kind = 'mujoco' for the physics, or remove it",
)
MUJOCO = Engine(
    name="runtime (plant.kind = 'mujoco')",
    run=run_replica,
    honours=_REPLICA_COMMON | ROBOT_REPLICA,
    values={**KINEMATIC.values, "plant.kind": ("mujoco",)},
    instead="the replica is disturbed by its physics and [faults], not by [disturbance], "
    "and integrates the reference with runtime.reference_step; remove it",
    extra=("plant.kind", "mujoco", "physics"),
)
PORTRAIT = Engine(
    name="portrait",
    run=run_portrait,
    honours=REFERENCE | GOVERNOR | _keys("maneuver.*", "sim.t_final", "sim.dt", "sim.max_step"),
    values={"scenario.kind": ("portrait",)},
    instead="scenario.kind = 'portrait' integrates the oscillator alone; "
    "set scenario.kind = 'closed-loop' to run the robot",
)
#: The batch engine (``ringnav sweep``, the studies), every backend.
BATCH = Engine(
    name="batch",
    honours=REFERENCE
    | GOVERNOR
    | _keys("robot.*", "controller.*", "disturbance.*", "maneuver.*")
    | _keys("sim.t_final", "sim.dt", "sim.max_step", "sim.method", "plant.kind"),
    values=_sampled("closed-loop", "ideal", _ANY_DISTURBANCE),
    instead=_RUN,
)

#: Several robots on one ring (``scenario.kind = 'fleet'``, docs/FLEET.md).
FLEET = Engine(
    name="fleet",
    run=run_fleet,
    honours=(REFERENCE - _keys("reference.x0", "reference.y0", "reference.phase"))
    | GOVERNOR
    | _keys("controller.*", "disturbance.*", "fleet.*")
    | _keys("sim.t_final", "sim.dt", "sim.max_step", "sim.method", "plant.kind"),
    values=_sampled("fleet", "ideal", _ANY_DISTURBANCE, ("vdp",)),
    instead="the fleet engine starts each robot and its reference at fleet.starts (or the "
    "seeded random starts) on the ideal plant, sampled-data (plant.kind = 'mujoco' runs the "
    "fleet replica); remove it",
)
#: N robot replicas in one MuJoCo world (``scenario.kind = 'fleet'``, ``plant.kind = 'mujoco'``).
FLEET_REPLICA = Engine(
    name="fleet replica (plant.kind = 'mujoco')",
    run=run_fleet_replica,
    honours=(REFERENCE - _keys("reference.x0", "reference.y0", "reference.phase"))
    | GOVERNOR
    | _keys("controller.*", "disturbance.kind")
    | (_keys("fleet.*") - _keys("fleet.seeds", "fleet.disturbance_scale"))
    | (ROBOT_REPLICA - _keys("plant.kind"))
    | _keys("sim.t_final", "sim.dt", "sim.method", "plant.kind"),
    values=_sampled("fleet", "mujoco", ("none",), ("vdp",)),
    instead="the fleet replica starts each robot at fleet.starts (or the seeded random "
    "starts), is disturbed by its physics and [faults], not by [disturbance] (nor "
    "fleet.seeds, fleet.disturbance_scale), steps its physics at plant.timestep and "
    "integrates the references with runtime.reference_step; remove it",
    extra=("plant.kind", "mujoco", "physics"),
)

_BENCHMARK_COMMON = (
    (REFERENCE - _keys("reference.kind", "reference.x0", "reference.y0", "reference.phase"))
    | GOVERNOR
    | _keys("controller.*", "sim.t_final", "sim.dt", "sim.method", "plant.kind")
)
_BENCHMARK_INSTEAD = (
    "the benchmark runs each method on its own reference from its own start set, "
    "with its own robot limits, one RK4 step per control period; "
    "run a scenario with `ringnav run` for that"
)
#: The entry benchmark (``ringnav benchmark``, ringnav.benchmark.scenario) on the unicycle.
BENCHMARK = Engine(
    name="benchmark",
    honours=_BENCHMARK_COMMON | _keys("disturbance.*"),
    values={**_SELECT, "sim.method": ("sampled",)},
    instead=_BENCHMARK_INSTEAD,
)
#: The entry benchmark on the MuJoCo replica (``ringnav benchmark --plant mujoco``).
BENCHMARK_MUJOCO = Engine(
    name="benchmark (plant.kind = 'mujoco')",
    honours=_BENCHMARK_COMMON | _keys("disturbance.kind"),
    values=MUJOCO.values,
    instead="the benchmark runs the bundled Section 6 replica, disturbed by its physics only, "
    "each method on its own reference from its own start set; "
    "run a scenario with `ringnav run` for that",
    extra=("plant.kind", "mujoco", "physics"),
)

ENGINES: tuple[Engine, ...] = (
    SAMPLED,
    FILIPPOV,
    KINEMATIC,
    MUJOCO,
    PORTRAIT,
    BATCH,
    FLEET,
    FLEET_REPLICA,
    BENCHMARK,
    BENCHMARK_MUJOCO,
)
#: What to do instead, for a section's keys on an engine that does not model the section.
SECTION_INSTEAD = {
    "fleet": "fleets run with scenario.kind = 'fleet' (e.g. `ringnav run fleet-splay`)",
}


def engine_for(sc: Scenario) -> Engine:
    """The engine ``ringnav run`` uses for ``sc``."""
    if sc.get("scenario.kind") == "portrait":
        return PORTRAIT
    if sc.get("scenario.kind") == "fleet":
        return FLEET_REPLICA if sc.get("plant.kind") == "mujoco" else FLEET
    plant = sc.get("plant.kind")
    if plant == "kinematic":
        return KINEMATIC
    if plant == "mujoco":
        return MUJOCO
    return FILIPPOV if sc.get("sim.method") == "filippov" else SAMPLED


def batch_engine_for(sc: Scenario) -> Engine:
    """The engine that runs a batch of members of ``sc`` (``ringnav sweep``, the studies);
    its batch run is :func:`ringnav.scenarios.batch_runs.batch_runner`."""
    return FLEET if sc.get("scenario.kind") == "fleet" else BATCH


@dataclass(frozen=True, slots=True)
class Relevance:
    """A key does something only when ``when(value of depends_on)`` holds."""

    depends_on: str
    when: Callable[[Any], bool]
    why: str

    def holds(self, sc: Scenario) -> bool:
        """True when the key matters given the other values of ``sc``."""
        return bool(self.when(sc.get(self.depends_on)))


def _is(key: str, *values: Any) -> Relevance:
    names = " or ".join(repr(v) for v in values)
    return Relevance(key, lambda v: v in values, f"applies to {key} = {names} only")


def _nonzero(key: str, zero: Any = 0.0) -> Relevance:
    return Relevance(
        key, lambda v: v is not None and v != zero, f"has no effect while {key} = {zero!r}"
    )


_VDP = _is("reference.kind", "vdp")
_SINUSOID = _is("disturbance.kind", "sinusoid")
_RANDOM = _is("disturbance.kind", "random")
_DISTURBED = Relevance(
    "disturbance.kind", lambda v: v != "none", "has no effect with disturbance.kind = 'none'"
)
_LANES = Relevance("maneuver.lanes", bool, "has no effect without maneuver.lanes")
_EXIT = Relevance(
    "maneuver.exit_angle", lambda v: v is not None, "has no effect without maneuver.exit_angle"
)

#: When a key set in a scenario does something.
RELEVANCE: dict[str, Relevance] = {
    "reference.eps": _VDP,
    "reference.x0": _VDP,
    "reference.y0": _VDP,
    "reference.v_max": _VDP,
    "reference.omega_max": _VDP,
    "reference.phase": _is("reference.kind", "circle"),
    "controller.phi": _is("controller.sign", "saturation"),
    "controller.observer_gain": _is("controller.sign", "implicit"),
    "disturbance.d1_amplitude": _DISTURBED,
    "disturbance.d2_amplitude": _DISTURBED,
    "disturbance.d1_frequency": _SINUSOID,
    "disturbance.d2_frequency": _SINUSOID,
    "disturbance.d1_phase": _SINUSOID,
    "disturbance.d2_phase": _SINUSOID,
    "disturbance.hold": _RANDOM,
    "disturbance.seed": _RANDOM,
    "disturbance.function": _is("disturbance.kind", "function"),
    "maneuver.lane_change_time": _LANES,
    "maneuver.exit_after": _EXIT,
    "maneuver.exit_ramp": _EXIT,
    "faults.slip_friction": _nonzero("faults.slip_duration"),
    "faults.slip_start": _nonzero("faults.slip_duration"),
    "faults.slip_duration": _nonzero("faults.slip_friction", 1.0),
    "faults.stall_wheel": _nonzero("faults.stall_duration"),
    "faults.stall_start": _nonzero("faults.stall_duration"),
    "faults.stall_duration": _nonzero("faults.stall_wheel", "none"),
    "faults.blackout_start": _nonzero("faults.blackout_duration"),
    "fleet.start_annulus": _is("fleet.start_region", "annulus"),
    "fleet.start_box": _is("fleet.start_region", "box"),
    "fleet.barrier_rate": _is("fleet.safety", True),
    "fleet.lookahead": _is("fleet.safety", True),
}


def _default(key: str) -> Any:
    section, _, name = key.partition(".")
    return SCHEMA[section][name].default


def _differs(key: str, value: Any) -> bool:
    default = _default(key)
    if default is REQUIRED:
        return True
    if isinstance(default, tuple):
        return tuple(value or ()) != default
    return bool(value != default)


#: Keys that select an engine, and the keys an override of them makes moot:
#: ``ringnav run exp6 --set plant.kind=ideal`` runs the ideal plant and leaves
#: exp6's sensors and runtime settings unused, as asked.
MOOT_BY: dict[str, frozenset[str]] = {
    "plant.kind": ROBOT_REPLICA,
    "scenario.kind": _keys("robot.*", "controller.*", "disturbance.*"),
    "sim.method": _keys("sim.max_step", "sim.rtol", "sim.atol"),
}


#: Overrides to a value that leaves keys without effect: ``--set disturbance.kind=none``
#: makes the file's amplitudes, frequencies and hold moot, so that
#: ``ringnav run fig3 --set plant.kind=kinematic --set disturbance.kind=none`` runs.
MOOT_WHEN: dict[tuple[str, Any], frozenset[str]] = {
    ("disturbance.kind", "none"): _keys("disturbance.*") - {"disturbance.kind"},
}


def _moot(sc: Scenario, key: str) -> bool:
    """True when an override of an engine selector, or an override to a value that
    leaves ``key`` without effect, makes the file's ``key`` moot."""
    if key in sc.overridden:
        return False
    return any(sel in sc.overridden and key in keys for sel, keys in MOOT_BY.items()) or any(
        sel in sc.overridden and sc.get(sel) == value and key in keys
        for (sel, value), keys in MOOT_WHEN.items()
    )


def refusal(sc: Scenario, engine: Engine, key: str, varied: Collection[str] = ()) -> str | None:
    """Why ``engine`` refuses ``key`` of ``sc`` (one line naming the key), or None.

    Whether a key matters is not decided here when what it depends on is in
    ``varied`` (a batch column; :func:`check_batch` decides).
    """
    value = sc.get(key)
    if key not in sc.values:
        return None
    if not engine.models(key):
        set_here = key in sc.explicit
        if (_default(key) is REQUIRED and not set_here) or _moot(sc, key):
            return None  # a required value inherited through scenario.base, or moot
        if _differs(key, value):
            instead = SECTION_INSTEAD.get(key.partition(".")[0], engine.instead)
            return f"{key}: = {value!r} is not modelled by the {engine.name} engine; {instead}"
        return None
    allowed = engine.values.get(key)
    if allowed is not None and value not in allowed:
        names = ", ".join(repr(v) for v in allowed)
        return (
            f"{key}: = {value!r} is not modelled by the {engine.name} engine "
            f"(it takes {names}); {engine.instead}"
        )
    rule = RELEVANCE.get(key)
    if rule is None or rule.depends_on in varied:
        return None
    if key in sc.explicit and _differs(key, value) and not rule.holds(sc):
        if key not in sc.overridden and rule.depends_on in sc.overridden:
            return None  # the file's value, made moot by an override (a VdP start for a circle)
        return f"{key}: = {value!r} {rule.why}; remove it or set {rule.depends_on}"
    return None


def check_engine(
    sc: Scenario, engine: Engine | None = None, varied: Collection[str] = ()
) -> Engine:
    """Refuse ``sc`` unless ``engine`` (default: :func:`engine_for`) models every key it sets.

    Returns the engine. Raises :class:`~ringnav.core.errors.ConfigError` naming the first
    offending key, the engine and what to do instead, and then
    :class:`~ringnav.core.errors.MissingExtraError` when the engine needs an optional
    extra that is not installed (``plant.kind = 'mujoco'`` without ``ringnav[physics]``).
    """
    engine = engine or engine_for(sc)
    for section, keys in SCHEMA.items():
        for name in keys:
            why = refusal(sc, engine, f"{section}.{name}", varied)
            if why is not None:
                key, _, detail = why.partition(": ")
                logger.debug("%s engine refuses %s", engine.name, key)
                raise ConfigError(key, detail)
    if engine.extra is not None:
        key, module, extra = engine.extra
        require_extra(module, extra, field=key)
    logger.debug("%s engine models every key %s sets", engine.name, sc.name)
    return engine


def check_batch(
    base: Scenario,
    columns: Mapping[str, Collection[Any] | None],
    *,
    relevance: bool = True,
) -> None:
    """Refuse a batch the batch engine cannot run as asked, before it runs.

    ``base`` is checked as a scenario. ``columns`` maps each varied key to the
    values it takes (None: numbers drawn at random). Each must be a key the engine
    models, with values it accepts, and (with ``relevance``) matter for at least
    one member: ``reference.phase`` varied over VdP members only is refused,
    varied over a mix of circles and VdP references it is not.
    """
    check_engine(base, BATCH, varied=columns)
    if relevance:
        _check_fixed_relevance(base, columns)
    for key, col in columns.items():
        _check_column_values(key, col)
        if relevance:
            _check_column_relevance(base, columns, key, col)


def _check_fixed_relevance(base: Scenario, columns: Mapping[str, Collection[Any] | None]) -> None:
    """Refuse a key ``base`` sets (to other than its default) that matters for no member:
    one whose rule's key is varied over values none of which makes it matter."""
    for key in base.explicit - set(columns):
        rule = RELEVANCE.get(key)
        deps = None if rule is None else columns.get(rule.depends_on, ())
        if rule is None or deps is None or not _differs(key, base.get(key)):
            continue
        if deps and not any(rule.when(v) for v in deps):
            raise ConfigError(key, f"= {base.get(key)!r} {rule.why} for every member of the batch")


def _check_column_values(key: str, col: Collection[Any] | None) -> None:
    """Refuse a varied key the batch engine does not model, or a value of it it does not."""
    if not BATCH.models(key):
        raise ConfigError(
            key, f"is not modelled by the {BATCH.name} engine and cannot vary; {_RUN}"
        )
    allowed = BATCH.values.get(key)
    bad = [] if allowed is None or col is None else [v for v in col if v not in allowed]
    if bad:
        names = ", ".join(repr(v) for v in allowed or ())
        raise ConfigError(
            key,
            f"= {bad[0]!r} is not modelled by the {BATCH.name} engine (it takes {names}); {_RUN}",
        )


def _check_column_relevance(
    base: Scenario,
    columns: Mapping[str, Collection[Any] | None],
    key: str,
    col: Collection[Any] | None,
) -> None:
    """Refuse a key varied (over values other than its default) that matters for no member:
    its rule's key, varied or fixed, never takes a value that makes it matter."""
    rule = RELEVANCE.get(key)
    if rule is None or (col is not None and not any(_differs(key, v) for v in col)):
        return
    deps = columns.get(rule.depends_on)
    dep_values = deps if deps is not None else (base.get(rule.depends_on),)
    if not any(rule.when(v) for v in dep_values):
        raise ConfigError(key, f"is varied but {rule.why}; vary {rule.depends_on} too, or drop it")


#: Short column names of :data:`ENGINES` for the coverage table.
SHORT_NAMES = {
    SAMPLED.name: "sampled",
    FILIPPOV.name: "filippov",
    KINEMATIC.name: "kinematic",
    MUJOCO.name: "mujoco",
    PORTRAIT.name: "portrait",
    BATCH.name: "batch",
    FLEET.name: "fleet",
    FLEET_REPLICA.name: "fleet-replica",
    BENCHMARK.name: "benchmark",
    BENCHMARK_MUJOCO.name: "benchmark mujoco",
}


def coverage(key: str, engine: Engine) -> str:
    """How ``engine`` treats ``key``: ``yes``, ``no`` (refused unless at its default),
    or the values it accepts."""
    if not engine.models(key):
        return "no"
    allowed = engine.values.get(key)
    return "yes" if allowed is None else " ".join(str(v) for v in allowed)


def coverage_table() -> str:
    """A markdown table: every non-descriptive key against every engine."""
    names = [SHORT_NAMES[e.name] for e in ENGINES]
    lines = [
        "| key | " + " | ".join(names) + " | a set key is refused when it |",
        "|---|" + "---|" * len(names) + "---|",
    ]
    for section, keys in SCHEMA.items():
        if section in DESCRIPTIVE:
            continue
        for name in keys:
            key = f"{section}.{name}"
            rule = RELEVANCE.get(key)
            when = "" if rule is None else rule.why
            cells = " | ".join(coverage(key, e) for e in ENGINES)
            lines.append(f"| `{key}` | {cells} | {when} |")
    return "\n".join(lines) + "\n"
