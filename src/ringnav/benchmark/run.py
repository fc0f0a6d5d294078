"""Run the entry benchmark: every method from every start, under the same limits."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from ringnav.benchmark.methods import METHODS, BenchmarkSetup, Method
from ringnav.benchmark.metrics import run_metrics
from ringnav.benchmark.starts import StartSet
from ringnav.core.errors import ConfigError, require_choice, require_positive
from ringnav.core.progress import Progress
from ringnav.dispatch import simulate
from ringnav.plants.disturbances import Disturbance, NoDisturbance, Sinusoidal
from ringnav.references.base import FloatArray
from ringnav.sim.loop import ClosedLoop, SimConfig
from ringnav.sim.trajectory import Trajectory

Plant = Literal["kinematic", "mujoco"]
PLANTS: tuple[Plant, ...] = ("kinematic", "mujoco")
DisturbanceName = Literal["none", "fig3"]
DISTURBANCES: tuple[DisturbanceName, ...] = ("none", "fig3")
Log = Callable[[str], None]


@dataclass(frozen=True, slots=True, kw_only=True)
class BenchmarkConfig:
    """How the benchmark is run.

    Parameters
    ----------
    t_final : float
        Duration of every run, s (> 0). 40 s covers the slowest entry (the
        governed VdP reference from 4 rho needs about 20 s to reach its cycle).
    dt : float or None
        Control period and RK4 step, s (> 0). None (the default): 2 ms on the
        kinematic plant, 20 ms (the replica runtime's 50 Hz, Section 6) on the
        MuJoCo robot, whose encoders sample at 100 Hz: a faster loop only turns
        their quantization steps into input chatter.
    plant : {"kinematic", "mujoco"}
        Robot model: the unicycle (1)-(3), or the MuJoCo robot.
    disturbance : {"none", "fig3"} or Disturbance
        Matched disturbance applied to every run: none, the paper's Fig. 3
        ``d1 = 0.25 sin(0.5 t)`` m/s, ``d2 = 0.15 cos(0.7 t)`` rad/s, or a
        model (a scenario's ``[disturbance]``, :mod:`ringnav.benchmark.scenario`).
        Kinematic plant only: the replica is disturbed by its physics.
    keep_every : int
        Keep every ``keep_every``-th sample of the paths for the plots (>= 1).
    """

    t_final: float = 40.0
    dt: float | None = None
    plant: Plant = "kinematic"
    disturbance: DisturbanceName | Disturbance = "none"
    keep_every: int = 10

    def __post_init__(self) -> None:
        require_positive("benchmark.t_final", self.t_final)
        dt = self.dt if self.dt is not None else (2e-2 if self.plant == "mujoco" else 2e-3)
        object.__setattr__(self, "dt", dt)
        require_positive("benchmark.dt", dt)
        require_choice("benchmark.plant", self.plant, PLANTS)
        if isinstance(self.disturbance, str):
            require_choice("benchmark.disturbance", self.disturbance, DISTURBANCES)
        if self.plant == "mujoco" and not isinstance(self.disturbance_model(), NoDisturbance):
            raise ConfigError(
                "benchmark.disturbance",
                "the replica (plant 'mujoco') is disturbed by its physics only, not by an "
                "injected disturbance; use the kinematic plant for a disturbance, or drop it",
            )
        if self.keep_every < 1:
            raise ConfigError("benchmark.keep_every", f"must be >= 1, got {self.keep_every}")

    @property
    def sim(self) -> SimConfig:
        """The engine settings: one RK4 step per control period."""
        assert self.dt is not None
        return SimConfig(t_final=self.t_final, dt=self.dt, max_step=self.dt)

    def disturbance_model(self) -> Disturbance:
        """The disturbance every run gets."""
        if not isinstance(self.disturbance, str):
            return self.disturbance
        if self.disturbance == "fig3":
            return Sinusoidal(amplitude=(0.25, 0.15), frequency=(0.5, 0.7), phase=(0.0, np.pi / 2))
        return NoDisturbance()


@dataclass(frozen=True, kw_only=True)
class MethodResult:
    """One method over every start."""

    method: Method
    metrics: dict[str, np.ndarray]
    t: FloatArray  # decimated sample times (n_kept,)
    x: FloatArray  # (N, n_kept)
    y: FloatArray
    omega: FloatArray
    seconds: float  # wall-clock time of the simulation


@dataclass(frozen=True, kw_only=True)
class BenchmarkResult:
    """Every method's results, with what made them."""

    setup: BenchmarkSetup
    starts: StartSet
    config: BenchmarkConfig
    results: dict[str, MethodResult] = field(default_factory=dict)

    @property
    def start_rows(self) -> list[dict[str, float | str | int]]:
        """The start table."""
        return self.starts.table()


def simulate_plant(
    plant: Plant, loop: ClosedLoop, config: SimConfig, progress: Progress | None = None
) -> Trajectory:
    """Simulate ``loop`` on the chosen robot model (``progress`` in starts, on the replica)."""
    if plant == "kinematic":
        return simulate(loop, config)
    from ringnav.benchmark.replica import simulate_on_replica
    from ringnav.core.errors import require_extra

    require_extra("mujoco", "physics", field="--plant")

    return simulate_on_replica(loop, config, plant="mujoco", progress=progress)


def run_benchmark(
    *,
    setup: BenchmarkSetup,
    starts: StartSet,
    config: BenchmarkConfig,
    methods: Sequence[Method] = METHODS,
    log: Log | None = None,
    progress: Progress | None = None,
) -> BenchmarkResult:
    """Run ``methods`` from every start of ``starts``: one batched simulation per method.

    ``progress(done, total)`` counts runs (methods x starts): after each method,
    and after each start on the replica.
    """
    if (starts.ring.cx, starts.ring.cy, starts.ring.rho) != (
        setup.ring.cx,
        setup.ring.cy,
        setup.ring.rho,
    ):
        raise ConfigError(
            "benchmark.starts", "the starts must surround the set-up's ring (same centre and rho)"
        )
    q0 = starts.poses()
    out: dict[str, MethodResult] = {}
    k = config.keep_every
    n, total = q0.shape[0], q0.shape[0] * len(methods)
    for j, method in enumerate(methods):
        t0 = time.perf_counter()
        loop = replace(method.build(setup, q0), disturbance=config.disturbance_model())
        starts_done = _offset(progress, j * n, total)
        starts_done(0, n)
        traj = simulate_plant(config.plant, loop, config.sim, starts_done)
        seconds = time.perf_counter() - t0
        metrics = run_metrics(traj, ring=setup.ring, limits=setup.limits)
        out[method.name] = MethodResult(
            method=method,
            metrics=metrics,
            t=np.asarray(traj.t[::k]),
            x=np.asarray(traj.x[..., ::k]),
            y=np.asarray(traj.y[..., ::k]),
            omega=np.asarray(traj.omega[..., ::k]),
            seconds=seconds,
        )
        if log is not None:
            ok = int(np.sum(metrics["success"]))
            log(f"{method.name}: {ok}/{q0.shape[0]} reached the ring ({seconds:.1f} s)")
        starts_done(n, n)
    return BenchmarkResult(setup=setup, starts=starts, config=config, results=out)


def _offset(progress: Progress | None, before: int, total: int) -> Progress:
    """``progress`` of one method's starts, counted after the ``before`` runs already done."""

    def show(done: int, _: int) -> None:
        if progress is not None:
            progress(before + done, total)

    return show
