"""How each engine runs one scenario: the ``run`` of its entry in :mod:`ringnav.scenarios.engines`.

Each function takes a checked scenario and returns its :class:`Outcome`, the
trajectory and its metrics (``metrics.json``); the engine table names which
function runs which engine, so that ``ringnav run``, the explorer and the fleet
driver dispatch through the table and a new engine is one entry. ``kernel``
asks for the compiled path where the engine has one (the single-run kernel of
the sampled engine, the fleet kernel); the others ignore it. The heavy engines
(Filippov's solver, the runtime replica, the fleet replica) are imported when
they run.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

from ringnav.core.progress import Progress
from ringnav.scenarios.build import (
    build_loop,
    build_reference,
    build_ring,
    build_sim,
    final_ring,
    reference_start,
)
from ringnav.scenarios.loader import Scenario

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.fleet.simulate import FleetTrajectory
    from ringnav.sim.trajectory import Trajectory


class Outcome(NamedTuple):
    """What an engine's run gives: the trajectory and its metrics."""

    trajectory: Trajectory | FleetTrajectory
    metrics: dict[str, Any]


class Runner(Protocol):
    """``run(scenario, progress=..., kernel=...) -> Outcome``: one engine's run."""

    def __call__(
        self, sc: Scenario, *, progress: Progress | None = None, kernel: bool = True
    ) -> Outcome: ...


def run_sampled(sc: Scenario, *, progress: Progress | None = None, kernel: bool = True) -> Outcome:
    """The sampled-data loop: the single-run kernel when it models the loop, else numpy."""
    from ringnav.dispatch import simulate
    from ringnav.metrics import compute_metrics

    config = build_sim(sc)
    traj = simulate(
        build_loop(sc),
        config,
        params=dict(sc.values),
        progress=progress,
        engine="auto" if kernel else "numpy",
    )
    if traj.metrics is not None:  # streamed over every sample: the series is decimated
        return Outcome(traj, dict(traj.metrics))
    return Outcome(traj, compute_metrics(traj, ring=final_ring(sc)))


def run_filippov(sc: Scenario, *, progress: Progress | None = None, kernel: bool = True) -> Outcome:
    """The exact Filippov solution of the continuous law."""
    from ringnav.metrics import compute_metrics
    from ringnav.sim.filippov import simulate_filippov

    del kernel
    config = build_sim(sc)
    traj = simulate_filippov(build_loop(sc), config, params=dict(sc.values), progress=progress)
    return Outcome(traj, compute_metrics(traj, ring=final_ring(sc)))


def run_replica(sc: Scenario, *, progress: Progress | None = None, kernel: bool = True) -> Outcome:
    """The robot replica through the runtime loop (``plant.kind`` kinematic or mujoco)."""
    from ringnav.estimation.metrics import runtime_metrics
    from ringnav.metrics import compute_metrics
    from ringnav.scenarios.build_robot import run_robot

    del kernel
    build_sim(sc)  # [sim] is checked first, as by every engine
    traj = run_robot(sc, params=dict(sc.values), progress=progress)
    return Outcome(traj, compute_metrics(traj, ring=final_ring(sc)) | runtime_metrics(traj))


def run_portrait(sc: Scenario, *, progress: Progress | None = None, kernel: bool = True) -> Outcome:
    """The oscillator alone (``scenario.kind = 'portrait'``)."""
    from ringnav.metrics import reference_metrics
    from ringnav.sim.reference_only import simulate_reference

    del progress, kernel
    config = build_sim(sc)
    ref = build_reference(sc)
    s0 = reference_start(sc, ref, (0.0, 0.0))
    traj = simulate_reference(ref, s0, config, params=dict(sc.values))
    return Outcome(traj, reference_metrics(traj, ring=final_ring(sc)))


def run_fleet(sc: Scenario, *, progress: Progress | None = None, kernel: bool = True) -> Outcome:
    """A fleet on the ideal plant: the compiled fleet kernel when it models it, else numpy."""
    from ringnav.fleet import simulate_fleet
    from ringnav.fleet.batch import simulate_fleet_compiled
    from ringnav.fleet.metrics import fleet_metrics
    from ringnav.scenarios.build_fleet import build_fleet

    setup = build_fleet(sc)
    args = (setup.fleet, setup.q0, setup.s0, build_sim(sc))
    traj = None
    if kernel:
        traj = simulate_fleet_compiled(*args, params=dict(sc.values), progress=progress)
    if traj is None:
        traj = simulate_fleet(*args, params=dict(sc.values), progress=progress)
    metrics = fleet_metrics(traj, ring=build_ring(sc), mu=setup.fleet.oscillator.mu)
    return Outcome(traj, metrics)


def run_fleet_replica(
    sc: Scenario, *, progress: Progress | None = None, kernel: bool = True
) -> Outcome:
    """A fleet of robot replicas in one MuJoCo world; its metrics add the body contacts."""
    from ringnav.estimation.metrics import runtime_metrics
    from ringnav.fleet.metrics import fleet_metrics
    from ringnav.metrics import compute_metrics
    from ringnav.scenarios.build_fleet_replica import run_fleet_replica as run_world

    del kernel
    run = run_world(sc, params=dict(sc.values), progress=progress)
    ring = build_ring(sc)
    traj = run.trajectory
    metrics = fleet_metrics(traj, ring=ring, mu=sc.config.reference.mu)
    robots = metrics.pop("robots")
    metrics["body_contacts"] = run.contacts
    metrics["body_contact_time"] = run.contact_time
    metrics["robots"] = [
        compute_metrics(run.robot(i), ring=ring) | runtime_metrics(run.robot(i))
        for i in range(len(robots))
    ]
    return Outcome(traj, metrics)
