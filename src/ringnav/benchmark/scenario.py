"""The benchmark's inputs as a scenario: the keys it honours, the others refused.

:func:`benchmark_scenario` writes a set-up (Section 5's on the unicycle,
Section 6's on the MuJoCo replica) as scenario keys; ``ringnav benchmark --set
KEY=VALUE`` changes them, and :func:`benchmark_inputs` turns the scenario back
into the set-up and the run settings, after
:func:`~ringnav.scenarios.engines.check_engine` has refused every key the
benchmark does not model (:data:`~ringnav.scenarios.engines.BENCHMARK`). The
benchmark reads:

- the ring and the oscillator (``reference.mu, eps, rho, direction, cx, cy``)
  and the governor (``reference.v_max``, ``reference.omega_max``, both > 0: the
  governed methods need them); every method starts its own reference, so
  ``reference.kind``, its start and phase are the methods';
- the law (``controller.*``): the sliding-mode methods use the gains, the sign
  mode (the explicit method keeps the explicit sign), the boundary layer and
  the drift observer; Kanayama runs with ``kx = k1``, ``ky = k2``,
  ``ktheta = k3 / (mu rho)`` and the path followers at the cruise speed
  ``mu rho``, as both bundled set-ups;
- ``[disturbance]`` on the unicycle (the replica is disturbed by its physics);
- ``sim.t_final`` and ``sim.dt`` (one RK4 step per control period);
- ``plant.kind``: ``'ideal'`` (the unicycle, the benchmark's ``kinematic``
  plant) or ``'mujoco'``.

The start set, the robot limits and the baselines' own tuning are the set-up's.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ringnav.benchmark.methods import BenchmarkSetup, replica_setup
from ringnav.benchmark.run import DISTURBANCES, BenchmarkConfig, DisturbanceName, Plant
from ringnav.controllers.kanayama import KanayamaController
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.core.errors import ConfigError, prefixed
from ringnav.plants.disturbances import Disturbance, NoDisturbance
from ringnav.scenarios.build import build_disturbance, build_ring
from ringnav.scenarios.config import parse_values
from ringnav.scenarios.engines import BENCHMARK, BENCHMARK_MUJOCO, Engine, check_engine
from ringnav.scenarios.loader import Scenario

#: The scenario keys of ``--disturbance fig3``.
FIG3: dict[str, Any] = {
    "disturbance.kind": "sinusoid",
    "disturbance.d1_amplitude": 0.25,
    "disturbance.d1_frequency": 0.5,
    "disturbance.d1_phase": 0.0,
    "disturbance.d2_amplitude": 0.15,
    "disturbance.d2_frequency": 0.7,
    "disturbance.d2_phase": np.pi / 2,
}


def benchmark_scenario(
    plant: Plant = "kinematic", disturbance: DisturbanceName = "none"
) -> Scenario:
    """The benchmark's set-up on ``plant`` as a scenario (the base of ``--set``)."""
    setup = replica_setup() if plant == "mujoco" else BenchmarkSetup()
    config = BenchmarkConfig(plant=plant)
    ring, smc = setup.ring, setup.smc
    raw: dict[str, Any] = {
        "scenario.name": "benchmark",
        "scenario.description": f"the entry benchmark on the {plant} plant",
        "reference.mu": setup.mu,
        "reference.eps": setup.eps,
        "reference.rho": ring.rho,
        "reference.direction": ring.direction,
        "reference.cx": ring.cx,
        "reference.cy": ring.cy,
        "reference.v_max": setup.governor_v_max,
        "reference.omega_max": setup.governor_omega_max,
        "controller.k1": smc.k1,
        "controller.k2": smc.k2,
        "controller.k3": smc.k3,
        "controller.ks": smc.ks,
        "controller.sign": setup.smc_sign,
        "sim.t_final": config.t_final,
        "sim.dt": config.dt,
        "plant.kind": "mujoco" if plant == "mujoco" else "ideal",
    }
    if disturbance == "fig3":
        raw |= FIG3
    return Scenario(
        name="benchmark", values=parse_values(raw), source="benchmark", explicit=frozenset(raw)
    )


#: The benchmark's own option names of the scenario's sim keys.
_SIM_KEYS = {"benchmark.t_final": "sim.t_final", "benchmark.dt": "sim.dt"}


def benchmark_engine(sc: Scenario) -> Engine:
    """The declared engine that runs ``sc`` as a benchmark."""
    return BENCHMARK_MUJOCO if sc.get("plant.kind") == "mujoco" else BENCHMARK


def benchmark_inputs(sc: Scenario) -> tuple[BenchmarkSetup, BenchmarkConfig]:
    """The set-up and run settings of ``sc``; refuses a key the benchmark does not model.

    Raises :class:`~ringnav.core.errors.ConfigError` naming the key, the engine and
    what to do instead (and :class:`~ringnav.core.errors.MissingExtraError` for the
    replica without ``ringnav[physics]``).
    """
    engine = check_engine(sc, benchmark_engine(sc))
    mujoco = engine is BENCHMARK_MUJOCO
    ref, ctrl, sim = sc.config.reference, sc.config.controller, sc.config.sim
    for key in ("reference.v_max", "reference.omega_max"):
        if not sc[key] > 0.0:  # 0 turns the governor off elsewhere
            raise ConfigError(
                key, f"must be > 0 (the benchmark's governed methods need it), got {sc[key]!r}"
            )
    ring = build_ring(sc)
    base = replica_setup() if mujoco else BenchmarkSetup()
    # The models name their own fields; the user set the scenario's keys.
    with prefixed("controller", {"kx": "k1", "ky": "k2", "ktheta": "k3"}):
        smc = SlidingModeGains(k1=ctrl.k1, k2=ctrl.k2, k3=ctrl.k3, ks=ctrl.ks)
        kanayama = KanayamaController(kx=ctrl.k1, ky=ctrl.k2, ktheta=ctrl.k3 / (ref.mu * ring.rho))
    setup = replace(
        base,
        ring=ring,
        mu=ref.mu,
        eps=ref.eps,
        smc=smc,
        smc_sign=ctrl.sign,
        smc_phi=ctrl.phi if ctrl.sign == "saturation" else None,
        smc_observer_gain=ctrl.observer_gain,
        kanayama=kanayama,
        governor_v_max=ref.v_max,
        governor_omega_max=ref.omega_max,
        path_speed=ref.mu * ring.rho,
    )
    model = NoDisturbance() if mujoco else build_disturbance(sc)
    disturbance: DisturbanceName | Disturbance = model
    for name in DISTURBANCES:  # by its name in the report when it is a named one
        if model == BenchmarkConfig(disturbance=name).disturbance_model():
            disturbance = name
    try:
        config = BenchmarkConfig(
            t_final=sim.t_final,
            dt=sim.dt,
            plant="mujoco" if mujoco else "kinematic",
            disturbance=disturbance,
        )
    except ConfigError as exc:  # the run's options, named as the scenario's keys
        raise exc.renamed(_SIM_KEYS.get) from None
    return setup, config
