"""What the explorer page shows, computed by the library (no browser, no Bokeh here).

An :class:`Explorer` holds the scenario the page was opened with and the text of
every control. :meth:`Explorer.scenario` turns the texts into a scenario the way
``ringnav run SCENARIO --set KEY=VALUE`` does (same parser, same loader, same
one-line errors); :func:`run_view` runs it with :func:`ringnav.drivers.runner.run`, the
call behind ``ringnav run``, and returns the series the page draws.
:func:`baseline_runs` and :func:`entry_layer` compute the overlays: the
benchmark's baselines from the same start, and an entry map on the batch engine.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ringnav.batch import simulate_batch
from ringnav.benchmark.methods import BenchmarkSetup, method_named
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.core.errors import ConfigError, prefixed
from ringnav.dispatch import simulate
from ringnav.drivers.runner import check_budget, run
from ringnav.io.results import RunResult
from ringnav.scenarios.build import build_loop, build_ring, final_ring
from ringnav.scenarios.config import VdpReference
from ringnav.scenarios.engines import check_engine
from ringnav.scenarios.export import scenario_toml
from ringnav.scenarios.loader import Scenario, load_scenario, parse_assignment
from ringnav.scenarios.pack import pack
from ringnav.scenarios.schema import key_for
from ringnav.sim.loop import SimConfig

#: The page's controls: (scenario key, label with its unit), in the order shown.
CONTROLS: tuple[tuple[str, str], ...] = (
    ("reference.mu", "mu, rate on the cycle (rad/s)"),
    ("reference.eps", "eps, radial attraction (1/(m² s))"),
    ("reference.rho", "rho, ring radius (m)"),
    ("reference.direction", "direction"),
    ("controller.k1", "k1 (1/s)"),
    ("controller.k2", "k2 (rad/m²)"),
    ("controller.k3", "k3 (rad/s)"),
    ("controller.ks", "ks, switching gain (m/s)"),
    ("controller.sign", "sign(e1) mode"),
    ("sim.dt", "dt, control period (s)"),
    ("sim.t_final", "t_final, duration (s)"),
    ("reference.v_max", "governor v_max (m/s, 0 = off)"),
    ("reference.omega_max", "governor omega_max (rad/s, 0 = off)"),
    ("disturbance.kind", "disturbance"),
    ("disturbance.d1_amplitude", "d1 amplitude (m/s)"),
    ("disturbance.d1_frequency", "d1 frequency (rad/s)"),
    ("disturbance.d2_amplitude", "d2 amplitude (rad/s)"),
    ("disturbance.d2_frequency", "d2 frequency (rad/s)"),
    ("robot.x0", "start x (m)"),
    ("robot.y0", "start y (m)"),
    ("robot.theta0", "start heading (rad)"),
)
CONTROL_KEYS: tuple[str, ...] = tuple(k for k, _ in CONTROLS)
#: The baselines the page overlays (names of :mod:`ringnav.benchmark.methods`).
BASELINES: tuple[tuple[str, str], ...] = (
    ("smc-circle-fair", "fair circle (SMC)"),
    ("gvf", "guiding vector field"),
    ("pure-pursuit", "pure pursuit"),
)
#: Control period of the path-following baselines, s: they run on the numpy engine
#: (the compiled kernel models only the paper's law), so the page runs them at 100 Hz.
PATH_FOLLOWER_DT = 0.01
#: The entry-map layer's metrics (batch metric name, label with its unit).
ENTRY_METRICS: tuple[tuple[str, str], ...] = (
    ("peak_abs_omega", "peak |omega| (rad/s)"),
    ("time_to_ring", "time to ring (s)"),
)
#: The series the page plots.
SERIES = ("t", "x", "y", "theta", "x_r", "y_r", "e1", "e2", "e3", "v", "omega", "V")
#: The signals of the time plots.
TIME_SIGNALS = ("e1", "e2", "e3", "v", "omega", "V")
#: At most this many samples of the path are sent to the page (a 560 px plot).
PATH_POINTS = 2500
#: Buckets of the time plots: each sends its minimum and maximum sample.
TIME_BUCKETS = 700


def format_value(value: Any) -> str:
    """The text a control shows for a scenario value (numbers exact, as ``repr``)."""
    if isinstance(value, float):
        return repr(value)
    return str(value)


@dataclass(frozen=True, slots=True)
class Explorer:
    """The scenario the page was opened with, and the current text of its controls."""

    base: Scenario
    texts: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def open(cls, name_or_path: str) -> Explorer:
        """Load the scenario (bundled name or TOML path); refuse one the page cannot run."""
        sc = load_scenario(name_or_path)
        if sc.config.scenario.kind != "closed-loop" or sc.config.plant.kind != "ideal":
            raise ConfigError(
                "scenario",
                f"{name_or_path!r} is not a closed-loop run on the ideal plant; the explorer "
                "shows those (e.g. fig2, fig3)",
            )
        check_engine(sc)
        texts = {k: format_value(sc.values[k]) for k in CONTROL_KEYS if k in sc.values}
        return cls(base=sc, texts=texts)

    def with_text(self, key: str, text: str) -> Explorer:
        """A copy with control ``key`` set to ``text`` (not validated yet)."""
        key_for(key)
        return replace(self, texts={**self.texts, key: text})

    def overrides(self) -> dict[str, Any]:
        """The controls that differ from the scenario, parsed as ``--set KEY=VALUE`` is."""
        out: dict[str, Any] = {}
        for key, text in self.texts.items():
            original = format_value(self.base.values.get(key))
            if text.strip() != original:
                k, v = parse_assignment(f"{key}={text}")
                out[k] = v
        return out

    def scenario(self) -> Scenario:
        """The scenario the controls describe; raises the CLI's one-line ConfigError."""
        sc = self.base.with_overrides(self.overrides())
        check_engine(sc)
        check_budget(sc)
        build_loop(sc)  # the ring's and the gains' ranges are checked by the models
        return sc

    def start_moved(self, x: float, y: float, theta: float) -> Explorer:
        """A copy with the start pose moved; the VdP reference start moves with it.

        The scenario's offset between the robot's and the reference's start is kept
        (Fig. 2 starts the reference 0.1 m from the robot).
        """
        texts = dict(self.texts)
        texts.update({"robot.x0": repr(x), "robot.y0": repr(y), "robot.theta0": repr(theta)})
        new = replace(self, texts=texts)
        cfg = self.base.config
        vdp = cfg.reference.select()
        if isinstance(vdp, VdpReference):
            dx, dy = x - cfg.robot.x0, y - cfg.robot.y0
            return new.with_reference_start(vdp.x0 + dx, vdp.y0 + dy)
        return new

    def with_reference_start(self, x: float, y: float) -> Explorer:
        """A copy with the VdP reference start ``(x, y)`` (not a control of the page)."""
        texts = {**self.texts, "reference.x0": repr(x), "reference.y0": repr(y)}
        return replace(self, texts=texts)


def export_toml(sc: Scenario) -> str:
    """The TOML file of what the page shows: ``ringnav run`` on it gives the same metrics."""
    header = (
        f"Exported by `ringnav explore` from {sc.source or sc.name}.\n"
        "Run it with: ringnav run THIS_FILE.toml --out DIR"
    )
    return scenario_toml(sc, header=header, include=CONTROL_KEYS)


@dataclass(frozen=True, slots=True)
class RunView:
    """One run as the page draws it: the series, the metrics and the ring."""

    series: dict[str, np.ndarray]
    metrics: dict[str, Any]
    status: str
    message: str
    ring: tuple[float, float, float]  # centre x, centre y, radius (m)


def run_view(sc: Scenario) -> RunView:
    """Run ``sc`` with :func:`ringnav.drivers.runner.run` (as ``ringnav run``) for the page."""
    result: RunResult = run(sc)
    traj = result.trajectory
    series = {name: np.asarray(traj.signals[name], dtype=float) for name in SERIES}
    ring = final_ring(sc)
    return RunView(
        series=series,
        metrics=dict(result.metrics),
        status=str(traj.status),
        message=traj.message,
        ring=(ring.cx, ring.cy, ring.rho),
    )


def path_samples(series: Mapping[str, np.ndarray], points: int = PATH_POINTS) -> dict[str, Any]:
    """Every k-th sample of the path (and the last), at most about ``points``.

    The path is smooth at the sampling rate, so a plot of these samples is the
    plot of all of them; the time cursor reads its pose from them too.
    """
    n = len(series["t"])
    step = max(1, -(-n // points))
    idx = np.unique(np.r_[np.arange(0, n, step), n - 1])
    return {k: series[k][idx] for k in ("t", "x", "y", "theta", "x_r", "y_r")}


def envelope(t: np.ndarray, y: np.ndarray, buckets: int = TIME_BUCKETS) -> tuple[Any, Any]:
    """The samples of ``y`` that a plot ``buckets`` pixels wide shows: each bucket's min and max.

    Every peak is kept exactly (a chattering input stays a band, not an alias);
    the samples stay in time order.
    """
    n = len(t)
    if n <= 2 * buckets:
        return t, y
    k = -(-n // buckets)  # samples per bucket; the last bucket is padded with the last sample
    padded = np.concatenate([y, np.full(k * buckets - n, y[-1])]).reshape(buckets, k)
    base = np.arange(buckets)[:, None] * k
    pair = np.sort(np.stack([padded.argmin(axis=1), padded.argmax(axis=1)], axis=1), axis=1)
    idx = np.minimum(pair + base, n - 1).ravel()
    return t[idx], y[idx]


def time_samples(series: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """``t_<signal>`` and ``<signal>`` columns of each time plot's :func:`envelope`."""
    out: dict[str, Any] = {}
    for name in TIME_SIGNALS:
        out[f"t_{name}"], out[name] = envelope(series["t"], series[name])
    return out


def baseline_setup(sc: Scenario) -> BenchmarkSetup:
    """The entry benchmark's set-up on this scenario's ring, oscillator and law.

    Robot limits and the path followers' tuning are the benchmark's
    (``docs/BENCHMARKS.md``).
    """
    cfg = sc.config.controller
    with prefixed("controller"):
        smc = SlidingModeGains(k1=cfg.k1, k2=cfg.k2, k3=cfg.k3, ks=cfg.ks)
    return BenchmarkSetup(
        ring=build_ring(sc),
        mu=float(sc.config.reference.mu),
        eps=float(sc.config.reference.eps),
        smc=smc,
        smc_sign=cfg.sign,
        smc_phi=cfg.phi if cfg.sign == "saturation" else None,
        smc_observer_gain=cfg.observer_gain,
    )


def baseline_runs(sc: Scenario, names: tuple[str, ...]) -> dict[str, dict[str, np.ndarray]]:
    """Path ``{"t", "x", "y"}`` of each named baseline from the scenario's start.

    The fair circle runs at the scenario's ``sim.dt`` on the compiled kernel; the
    path followers, which only the numpy engine models, at :data:`PATH_FOLLOWER_DT`.
    """
    setup = baseline_setup(sc)
    q0 = np.array([[sc.config.robot.x0, sc.config.robot.y0, sc.config.robot.theta0]], dtype=float)
    t_final, dt = float(sc.config.sim.t_final), float(sc.config.sim.dt)
    out = {}
    for name in names:
        loop = method_named(name).build(setup, q0)
        loop = replace(loop, q0=loop.q0[0], s0=loop.s0[0])  # one run, not a batch of one
        step = dt if name == "smc-circle-fair" else max(dt, PATH_FOLLOWER_DT)
        with prefixed("sim"):
            config = SimConfig(t_final=t_final, dt=step, max_step=min(step, 1e-3))
        traj = simulate(loop, config)
        out[name] = {k: np.asarray(traj.signals[k], dtype=float) for k in ("t", "x", "y")}
    return out


@dataclass(frozen=True, slots=True)
class EntryLayer:
    """An entry map over a grid of starts with the current heading."""

    x: np.ndarray  # grid axis, m
    y: np.ndarray  # grid axis, m
    values: np.ndarray  # (n, n): rows y, columns x; NaN where the robot never reaches the ring
    metric: str
    heading: float


def entry_layer(sc: Scenario, metric: str, n: int = 21) -> EntryLayer:
    """The batch engine's ``metric`` over ``n x n`` starts in ``[-3 rho, 3 rho]^2``.

    Every start has the scenario's heading; the VdP reference keeps the
    scenario's offset from the robot (as a drag of the start does).
    """
    names = [m for m, _ in ENTRY_METRICS]
    if metric not in names:
        raise ConfigError(
            "entry map metric", f"must be one of {', '.join(map(repr, names))}, got {metric!r}"
        )
    ring = build_ring(sc)
    axis = np.linspace(-3.0 * ring.rho, 3.0 * ring.rho, n)
    gx, gy = np.meshgrid(ring.cx + axis, ring.cy + axis)
    x0, y0 = gx.ravel(), gy.ravel()
    heading = float(sc.config.robot.theta0)
    cols: dict[str, np.ndarray] = {
        "robot.x0": x0,
        "robot.y0": y0,
        "robot.theta0": np.full(x0.size, heading),
    }
    vdp = sc.config.reference.select()
    if isinstance(vdp, VdpReference):
        cols["reference.x0"] = x0 + (vdp.x0 - sc.config.robot.x0)
        cols["reference.y0"] = y0 + (vdp.y0 - sc.config.robot.y0)
    result = simulate_batch(pack(sc, cols))
    values = np.where(result.status == "ok", result.column(metric), np.nan)
    at_centre = np.hypot(x0 - ring.cx, y0 - ring.cy) <= 1e-9 * ring.rho
    values = np.where(at_centre, np.nan, values)
    return EntryLayer(
        x=ring.cx + axis,
        y=ring.cy + axis,
        values=values.reshape(n, n),
        metric=metric,
        heading=heading,
    )


def heading_of(dx: float, dy: float) -> float:
    """The heading (rad) of the direction ``(dx, dy)``."""
    return math.atan2(dy, dx)
