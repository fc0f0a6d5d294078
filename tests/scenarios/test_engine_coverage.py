"""Every scenario key on every engine: changing it changes the result, or the engine refuses it.

For each engine (sampled, Filippov, batch numpy, batch numba, the kinematic and
MuJoCo replicas, the oscillator portrait, the fleet and its MuJoCo replica, the
entry benchmark on the unicycle and on the replica, the Gymnasium env) and each key of the schema,
the key is changed from its value in the engine's base scenario (:data:`CHANGES`,
with the companion keys that make it matter on both sides of the comparison). Either the
run refuses it with a ConfigError that names the key, or the result differs.
"Silently ignored" fails the test (and a self-check shows that it does, on an
engine made deaf to one key), and a new schema key without an entry in
:data:`CHANGES` fails it too.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ringnav.batch import simulate_batch
from ringnav.benchmark import METHODS, StartSet, method_named, run_benchmark
from ringnav.benchmark.scenario import benchmark_inputs, benchmark_scenario
from ringnav.core.errors import ConfigError
from ringnav.drivers.fleet_run import run_fleet
from ringnav.drivers.runner import run
from ringnav.scenarios.engines import DESCRIPTIVE, check_engine, coverage_table, engine_for
from ringnav.scenarios.loader import Scenario, load_scenario
from ringnav.scenarios.pack import pack_scenarios
from ringnav.scenarios.schema import SCHEMA


def gust(t: float) -> tuple[float, float]:
    """A user disturbance function (``disturbance.function``)."""
    return (0.2 * np.sin(3.0 * t), 0.1)


def calm(t: float) -> tuple[float, float]:
    """Another one."""
    return (0.05, -0.02)


LANE = [[0.05, 2.4]]
FLEET_GAPS = ["pi/2", "pi/2", "pi/4", "3*pi/4"]
#: Four robots, one crossing the ring towards another: the filter acts at once.
FLEET_STARTS = [
    [2.0, 0.0, "-pi/2"],
    [1.911, 0.591, "0.3 - pi/2"],
    [-1.6, 1.2, 2.5],
    [2.0, -0.7, "pi/2"],
]
FLEET = {
    "sim.t_final": 0.3,
    "fleet.n": 4,
    "fleet.starts": FLEET_STARTS,
    "fleet.start_annulus": [],
    "fleet.start_seed": 0,
    "fleet.gain": 0.2,
    "fleet.max_scale": 0.2,
}
BLACKOUT = {"faults.blackout_start": 0.1, "faults.blackout_duration": 1.0}
#: The fleet replica at Section 6 scale: four robots, one heading at another (the filter acts).
FLEET_REPLICA = {
    "sim.t_final": 1.0,
    "estimator.calibration_time": 0.1,
    "fleet.n": 4,
    "fleet.starts": [
        [0.69, 0.0, "-pi/2"],
        [0.527, 0.445, "0.7 - pi/2"],
        [-1.0, 0.6, 2.5],
        [0.69, -0.5, "pi/2"],
    ],
    "fleet.gain": 0.2,
    "fleet.max_scale": 0.2,
}

#: key -> (new value, companion keys set on both sides of the comparison). A list of
#: values for a choice: the first that differs from the engine's base is taken.
CHANGES: dict[str, tuple[Any, dict[str, Any]]] = {
    "scenario.kind": (["portrait", "closed-loop"], {}),
    "reference.kind": ("circle", {}),
    "reference.mu": (1.3, {}),
    "reference.eps": (1.7, {}),
    "reference.rho": (2.3, {}),
    "reference.direction": ("ccw", {}),
    "reference.x0": (-2.9, {}),
    "reference.y0": (0.4, {}),
    "reference.cx": (0.1, {}),
    "reference.cy": (-0.1, {}),
    "reference.phase": (1.0, {"reference.kind": "circle"}),
    "reference.v_max": (0.2, {}),
    "reference.omega_max": (0.3, {}),
    "robot.x0": (-0.8, {}),
    "robot.y0": (0.1, {}),
    "robot.theta0": (1.0, {}),
    "controller.k1": (1.7, {}),
    "controller.k2": (2.9, {}),
    "controller.k3": (4.1, {}),
    "controller.ks": (0.7, {}),
    "controller.sign": (["implicit", "explicit"], {}),
    "controller.phi": (0.05, {"controller.sign": "saturation"}),
    "controller.observer_gain": (1.0, {"controller.sign": "implicit"}),
    "disturbance.kind": ("random", {}),
    "disturbance.d1_amplitude": (0.4, {}),
    "disturbance.d1_frequency": (2.0, {}),
    "disturbance.d1_phase": (1.0, {}),
    "disturbance.d2_amplitude": (0.3, {}),
    "disturbance.d2_frequency": (2.0, {}),
    "disturbance.d2_phase": (0.5, {}),
    "disturbance.hold": (0.07, {"disturbance.kind": "random"}),
    "disturbance.seed": (3, {"disturbance.kind": "random"}),
    "disturbance.function": (
        "test_engine_coverage:gust",
        {"disturbance.kind": "function", "disturbance.function": "test_engine_coverage:calm"},
    ),
    "sim.t_final": (0.4, {}),
    "sim.dt": (0.002, {}),
    "sim.max_step": (0.0004, {}),
    "sim.record_every": (2, {}),
    "sim.method": (["filippov", "sampled"], {}),
    "sim.rtol": (1e-5, {}),
    "sim.atol": (1e-6, {}),
    "maneuver.lanes": (LANE, {}),
    "maneuver.lane_change_time": (0.2, {"maneuver.lanes": LANE}),
    "maneuver.exit_angle": (2.9, {"sim.t_final": 1.0}),
    "maneuver.exit_after": (0.8, {"maneuver.exit_angle": 2.9, "sim.t_final": 1.0}),
    "maneuver.exit_ramp": (0.3, {"maneuver.exit_angle": 2.9, "sim.t_final": 1.0}),
    "plant.kind": (["kinematic", "ideal"], {}),
    "plant.timestep": (0.002, {}),
    "plant.wheel_separation": (0.25, {}),
    "plant.wheel_radius": (0.05, {}),
    "plant.chassis_mass": (3.0, {}),
    "plant.wheel_mass": (0.3, {}),
    "plant.max_wheel_speed": (2.0, {}),
    "plant.max_wheel_torque": (0.05, {}),
    "plant.servo_gain": (0.05, {}),
    "plant.friction": (0.2, {}),
    "sensors.seed": (9, {}),
    "sensors.encoder_cpr": (200, {}),
    "sensors.encoder_rate": (40.0, {}),
    "sensors.gyro_rate": (80.0, {}),
    "sensors.gyro_noise_density": (0.01, {}),
    "sensors.gyro_bias_sigma": (0.05, {}),
    "sensors.accel": (True, {}),
    "estimator.calibration_time": (0.3, {}),
    "estimator.max_gyro_gap": (2.0, BLACKOUT),
    "runtime.linear_x_max_velocity": (0.1, {}),
    "runtime.linear_x_max_acceleration": (0.3, {}),
    "runtime.angular_z_max_velocity": (0.3, {}),
    "runtime.angular_z_max_acceleration": (0.5, {}),
    "runtime.cmd_vel_timeout": (0.05, BLACKOUT),
    "runtime.reference_step": (0.005, {}),
    "runtime.hold_reference": (True, BLACKOUT),
    "faults.encoder_dropout": (0.5, {}),
    "faults.gyro_dropout": (0.5, {}),
    "faults.latency": (0.05, {}),
    "faults.gyro_bias_drift": (0.05, {}),
    "faults.dead_zone": (2.0, {}),
    "faults.slip_friction": (0.1, {"faults.slip_duration": 0.4}),
    "faults.slip_start": (0.1, {"faults.slip_friction": 0.1, "faults.slip_duration": 0.4}),
    "faults.slip_duration": (0.4, {"faults.slip_friction": 0.1}),
    "faults.stall_wheel": ("left", {"faults.stall_duration": 0.4}),
    "faults.stall_start": (0.1, {"faults.stall_wheel": "left", "faults.stall_duration": 0.4}),
    "faults.stall_duration": (0.4, {"faults.stall_wheel": "left"}),
    "faults.blackout_start": (0.2, {"faults.blackout_duration": 0.3}),
    "faults.blackout_duration": (0.3, {}),
    "fleet.n": (3, {}),
    "fleet.starts": (
        [[2.0, 0.0, "-pi/2"], [0.0, 2.0, 0.0], [-2.0, 0.0, "pi/2"], [0, -2, "pi"]],
        {},
    ),
    "fleet.start_region": ("box", {"fleet.start_box": [-3.0, 3.0, -3.0, 3.0]}),
    "fleet.start_annulus": ([0.6, 5.0], {}),
    "fleet.start_box": ([-3.0, 3.0, -3.0, 3.0], {"fleet.start_region": "box"}),
    "fleet.start_seed": (4, {}),
    "fleet.spacing": ("gaps", {"fleet.gaps": FLEET_GAPS}),
    "fleet.gaps": (FLEET_GAPS, {"fleet.spacing": "gaps"}),
    "fleet.coupling": ("all", {}),
    "fleet.gain": (0.4, {}),
    "fleet.max_scale": (0.05, {}),
    "fleet.join_band": (0.1, {}),
    "fleet.join_phase": (3.0, {"fleet.join_band": 0.059}),
    "fleet.join_time": (0.05, {"fleet.join_band": 0.059, "fleet.join_phase": 3.0}),
    "fleet.hold_gap": (0.6, {}),
    "fleet.radius": (0.2, {}),
    "fleet.margin": (0.07, {}),
    "fleet.safety": (False, {}),
    "fleet.barrier_rate": (8.0, {}),
    "fleet.lookahead": (0.02, {}),
    "fleet.v_limit": (0.5, {}),
    "fleet.omega_limit": (0.5, {}),
    "fleet.seeds": ([5, 6, 7, 8], {"disturbance.kind": "random", "disturbance.d1_amplitude": 0.2}),
    "fleet.disturbance_scale": (
        [0.5, 1.0, 1.0, 2.0],
        {
            "disturbance.kind": "sinusoid",
            "disturbance.d1_amplitude": 0.2,
            "disturbance.d1_frequency": 1.0,
        },
    ),
}

SHORT = {"sim.t_final": 0.3}
REPLICA = {"sim.t_final": 2.0, "estimator.calibration_time": 0.1}
#: engine -> (base scenario, its overrides, how to run it).
BASES: dict[str, tuple[str, dict[str, Any], str]] = {
    "sampled": ("fig3", SHORT, "run"),
    "filippov": ("fig3", {**SHORT, "sim.method": "filippov"}, "run"),
    "batch-numpy": ("fig3", SHORT, "numpy"),
    "batch-numba": ("fig3", SHORT, "numba"),
    "kinematic": ("exp6", {**REPLICA, "plant.kind": "kinematic"}, "run"),
    "mujoco": ("exp6", REPLICA, "run"),
    "portrait": ("fig1", SHORT, "run"),
    "fleet": ("fleet-splay", FLEET, "fleet"),
    "fleet-replica": ("fleet-replica", FLEET_REPLICA, "fleet"),
    # The benchmark's own set-ups (ringnav.benchmark.scenario), the unicycle one under
    # the Fig. 3 disturbance (so that every [disturbance] key can matter).
    "benchmark": ("benchmark:kinematic:fig3", {**SHORT, "sim.dt": 0.004}, "benchmark"),
    "benchmark-mujoco": ("benchmark:mujoco:none", SHORT, "benchmark"),
    # The Gymnasium env (ringnav.envs) on the batch stepper, started as the scenario is,
    # at the scenario's own period (the env's defaults are overridden).
    "env": ("fig3", {**SHORT, "sim.dt": 0.001, "sim.max_step": 0.001}, "env"),
}
KEYS = [f"{s}.{k}" for s, keys in SCHEMA.items() if s not in DESCRIPTIVE for k in keys]


def _available(engine: str) -> bool:
    need = {
        "batch-numba": "numba",
        "mujoco": "mujoco",
        "benchmark-mujoco": "mujoco",
        "fleet-replica": "mujoco",
        "env": "gymnasium",
    }.get(engine)
    return need is None or importlib.util.find_spec(need) is not None


def _load(engine: str, overrides: dict[str, Any]) -> Scenario:
    name, base, _ = BASES[engine]
    if name.startswith("benchmark:"):
        _, plant, disturbance = name.split(":")
        scenario = benchmark_scenario(plant, disturbance)  # type: ignore[arg-type]
    else:
        scenario = load_scenario(name)
    return scenario.with_overrides({**base, **overrides})


def _benchmark(sc: Scenario) -> dict[str, np.ndarray]:
    """Every method's paths and metrics from one start (the replica: the governed SMC,
    which reads every key the benchmark honours, to keep the replica runs few)."""
    setup, config = benchmark_inputs(sc)
    starts = StartSet(ring=setup.ring, n_directions=1, distances=(1.5,), headings=("along",))
    methods = METHODS if config.plant == "kinematic" else (method_named("smc-vdp-gov"),)
    res = run_benchmark(
        setup=setup,
        starts=starts,
        config=dataclasses.replace(config, keep_every=1),
        methods=methods,
    )
    out: dict[str, np.ndarray] = {}
    for name, r in res.results.items():
        out |= {f"{name}:t": r.t, f"{name}:x": r.x, f"{name}:y": r.y, f"{name}:omega": r.omega}
        out |= {f"{name}:metric:{k}": np.asarray(v) for k, v in r.metrics.items()}
    return out


def _outcome(engine: str, overrides: tuple[tuple[str, Any], ...]) -> dict[str, np.ndarray]:
    """What a run produces: every signal and metric (batch: metrics and final state)."""
    sc = _load(engine, {k: _unfreeze(v) for k, v in overrides})
    how = BASES[engine][2]
    if how == "run":
        res = run(sc)
        out = {f"signal:{k}": np.asarray(v) for k, v in res.trajectory.signals.items()}
        for k, v in res.metrics.items():
            out[f"metric:{k}"] = np.asarray(v, dtype=object if isinstance(v, str) else None)
        return out
    if how == "fleet":
        fleet = run_fleet(sc)
        out = {f"signal:{k}": np.asarray(v) for k, v in fleet.trajectory.signals.items()}
        scalars = {k: v for k, v in fleet.metrics.items() if k != "robots"}
        return out | {f"metric:{k}": np.asarray(v, dtype=object) for k, v in scalars.items()}
    if how == "benchmark":
        return _benchmark(sc)
    if how == "env":
        return _env_rollout(sc)
    result = simulate_batch(pack_scenarios([sc]), backend=how)  # type: ignore[arg-type]
    return {"metrics": result.metrics, "final": result.final, "status": result.status}


def _env_rollout(sc: Scenario) -> dict[str, np.ndarray]:
    """The env's observations, rewards and ends over one episode of the law alone."""
    from ringnav.envs import RingEntryEnv

    overrides = {k: v for k, v in sc.values.items() if k in sc.overridden}
    env = RingEntryEnv(scenario=sc.name, overrides=overrides, start="scenario")
    obs, _ = env.reset(seed=0)
    rows, rewards, ends = [obs], [], []
    while True:
        obs, r, term, trunc, _ = env.step(np.zeros(2))
        rows.append(obs)
        rewards.append(r)
        ends.append((term, trunc))
        if term or trunc:
            break
    return {"obs": np.array(rows), "reward": np.array(rewards), "ends": np.array(ends)}


def _freeze(v: Any) -> Any:
    return tuple(_freeze(x) for x in v) if isinstance(v, list) else v


def _unfreeze(v: Any) -> Any:
    return [_unfreeze(x) for x in v] if isinstance(v, tuple) else v


@functools.cache
def _cached(engine: str, overrides: tuple[tuple[str, Any], ...]) -> Any:
    try:
        return _outcome(engine, overrides)
    except ConfigError as exc:
        return exc


def _same(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    if a.keys() != b.keys():
        return False
    for k in a:
        x, y = a[k], b[k]
        if x.shape != y.shape:
            return False
        if x.dtype.kind in "fc" and y.dtype.kind in "fc":
            if not np.array_equal(x, y, equal_nan=True):
                return False
        elif not np.array_equal(x, y):
            return False
    return True


def test_every_key_has_a_change() -> None:
    missing = sorted(set(KEYS) - set(CHANGES))
    assert not missing, f"add a change for {missing} to CHANGES (and model or refuse the key)"


Outcome = Callable[[str, tuple[tuple[str, Any], ...]], Any]


def _freeze_all(d: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    return tuple(sorted((k, _freeze(v)) for k, v in d.items()))


def silently_ignored(engine: str, keys: list[str], outcome: Outcome = _cached) -> list[str]:
    """The keys of ``keys`` whose change leaves ``engine``'s result as it was, unrefused.

    ``outcome(engine, overrides)`` is the result of a run, or the ConfigError
    that refused it; a refusal must be the one line that names a key.
    """
    base = outcome(engine, ())
    assert not isinstance(base, ConfigError), f"the {engine} base scenario is refused: {base}"
    silent = []
    for key in keys:
        value, companions = CHANGES[key]
        if isinstance(value, list) and isinstance(value[0], str):  # choices
            current = _load(engine, {}).get(key)
            value = next(v for v in value if v != current)
        before = outcome(engine, _freeze_all(companions))
        after = outcome(engine, _freeze_all({**companions, key: value}))
        if isinstance(before, ConfigError):
            # The companions need the key (a fault's wheel and its duration), or the
            # engine refuses what the key needs: compare with the base instead.
            before = base
        if isinstance(after, ConfigError):
            # Refused, with the one-line message that names a key (this one, or one
            # the change makes unsupported, e.g. a disturbance on the replica).
            assert after.field, after
            assert str(after).startswith(f"{after.field}: "), after
            assert "\n" not in str(after), after
            continue
        if _same(before, after):
            silent.append(key)
    return silent


@pytest.mark.parametrize("engine", list(BASES))
def test_every_key_is_honoured_or_refused(engine: str) -> None:
    if not _available(engine):
        pytest.skip(f"{engine} needs its optional extra")
    silent = silently_ignored(engine, KEYS)
    assert not silent, f"the {engine} engine silently ignores {silent}"


DEAF_TO = ("reference.eps", "controller.observer_gain")


@functools.cache
def _deaf(engine: str, overrides: tuple[tuple[str, Any], ...]) -> Any:
    """The engine's outcome, had it dropped the keys of DEAF_TO while declaring them."""
    return _cached(engine, tuple((k, v) for k, v in overrides if k not in DEAF_TO))


@pytest.mark.parametrize("engine", ["sampled", "benchmark", "env"])
def test_the_property_catches_a_silently_ignored_key(engine: str) -> None:
    if not _available(engine):
        pytest.skip(f"{engine} needs its optional extra")
    # The check itself can fail: an engine that declares eps and the observer but
    # drops them is caught on exactly those keys, next to a key it honours
    # (mu) and one it refuses (robot.x0 on the benchmark, cmd_vel_timeout on sampled).
    keys = ["reference.mu", *DEAF_TO, "robot.x0", "runtime.cmd_vel_timeout"]
    assert silently_ignored(engine, keys, _cached) == []
    assert silently_ignored(engine, keys, _deaf) == list(DEAF_TO)


@pytest.mark.parametrize(
    ("name", "sets", "field", "words"),
    [
        # The examples: each used to run and report "ok" (the governor, the
        # observer, lane changes and the ring exit are now modelled by the batch engine:
        # tests/batch).
        ("exp6", {}, "plant.kind", "batch"),
        ("fig2", {"sim.method": "filippov"}, "sim.method", "batch"),
    ],
)
def test_the_batch_engine_refuses_what_it_does_not_model(
    name: str, sets: dict[str, Any], field: str, words: str
) -> None:
    sc = load_scenario(name).with_overrides({"sim.t_final": 0.2, **sets})
    with pytest.raises(ConfigError, match=words) as info:
        pack_scenarios([sc])
    assert info.value.field == field
    assert "ringnav run" in str(info.value)


def test_run_refuses_keys_its_engine_does_not_model() -> None:
    sc = load_scenario("fig2", ["runtime.cmd_vel_timeout=0.1", "sim.t_final=0.1"])
    assert engine_for(sc).name == "sampled"
    with pytest.raises(ConfigError, match=r"runtime\.cmd_vel_timeout: .*sampled engine"):
        run(sc)
    # ... and keys that do nothing in the scenario.
    with pytest.raises(ConfigError, match=r"reference\.phase: .*'circle' only"):
        check_engine(load_scenario("fig2", ["reference.phase=1.0"]))
    with pytest.raises(ConfigError, match=r"faults\.stall_start: .*stall_duration"):
        check_engine(load_scenario("exp6", ["faults.stall_start=1.0"]))


def test_an_override_may_make_the_files_values_moot() -> None:
    # fig2's VdP start is unused by a circle; exp6's sensors by the ideal plant.
    check_engine(load_scenario("fig2", ["reference.kind=circle"]))
    check_engine(load_scenario("exp6", ["plant.kind=ideal"]))
    # but a key set on the command line must matter.
    with pytest.raises(ConfigError, match=r"sensors\.seed"):
        check_engine(load_scenario("fig2", ["sensors.seed=3"]))


def test_disturbance_kind_none_makes_the_files_amplitudes_moot() -> None:
    # fig3's sinusoid on the kinematic replica, which models no injected disturbance:
    # once disturbance.kind=none is asked for, its amplitudes need not be blanked one by one
    sc = load_scenario("fig3", ["plant.kind=kinematic", "disturbance.kind=none"])
    check_engine(sc)
    with pytest.raises(ConfigError, match=r"disturbance\.kind: = 'sinusoid'"):
        check_engine(load_scenario("fig3", ["plant.kind=kinematic"]))
    # an amplitude given on the command line beside kind=none still matters
    with pytest.raises(ConfigError, match=r"disturbance\.d1_amplitude"):
        check_engine(
            load_scenario(
                "fig3",
                ["plant.kind=kinematic", "disturbance.kind=none", "disturbance.d1_amplitude=1"],
            )
        )


def test_every_engine_but_the_fleet_refuses_fleet_keys_in_one_line() -> None:
    for name, sets in (("fig2", ["fleet.n=5"]), ("fig2", ["fleet.coupling=all"])):
        with pytest.raises(ConfigError, match=r"fleets run with scenario.kind = 'fleet'") as info:
            run(load_scenario(name, [*sets, "sim.t_final=0.1"]))
        assert info.value.field == sets[0].partition("=")[0]
        assert "\n" not in str(info.value)
    with pytest.raises(ConfigError, match=r"fleet\.n: .*batch engine"):
        pack_scenarios([load_scenario("fig3", ["fleet.n=2", "sim.t_final=0.1"])])


def test_scenario_base_cannot_be_overridden() -> None:
    with pytest.raises(ConfigError, match=r"scenario\.base"):
        load_scenario("fig2", ["scenario.base=fig3"])


def test_the_docs_table_is_the_declared_one() -> None:
    doc = (Path(__file__).parents[2] / "docs" / "ENGINES.md").read_text("utf-8")
    assert coverage_table() in doc, "regenerate the table: ringnav scenarios --engines"
