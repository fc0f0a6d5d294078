"""Build the fleet replica of a ``scenario.kind = 'fleet'``, ``plant.kind = 'mujoco'`` scenario.

N replicas of the Section 6 robot in one MuJoCo world
(:class:`~ringnav.plants.mujoco_world.MujocoWorld`), each with its own encoders
and gyro (``[sensors]``; robot ``i``'s noise, bias and dropouts are seeded with
``sensors.seed + i``), the faults of ``[faults]`` (every robot has them), its own
estimator (``[estimator]``) and 50 Hz loop (``[runtime]``); the fleet
(``[fleet]``, ``[reference]``, ``[controller]``) and its starts are those of
:func:`~ringnav.scenarios.build_fleet.build_fleet`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ringnav.core.progress import Progress
from ringnav.runtime.fleet import FleetReplicaRun, run_fleet_runtime
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.build_robot import (
    build_params,
    build_runtime_config,
    build_sensors,
    simulated_robot,
)
from ringnav.scenarios.loader import Scenario


def run_fleet_replica(
    sc: Scenario,
    *,
    params: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
) -> FleetReplicaRun:
    """Build the world, the robots and the fleet of ``sc`` and run their runtimes."""
    from ringnav.plants.mujoco_world import MujocoWorld

    setup = build_fleet(sc)
    config = build_runtime_config(sc)
    enc, _, _ = build_sensors(sc)
    world = MujocoWorld(build_params(sc), setup.q0.shape[0])
    world.place(setup.q0)
    seed = sc.config.sensors.seed
    robots = [simulated_robot(sc, world.plant(i), seed + i) for i in range(world.n)]
    return run_fleet_runtime(
        world, robots, setup.fleet, setup.q0, setup.s0, enc, config, params=params,
        progress=progress,
    )  # fmt: skip


__all__ = ["run_fleet_replica"]
