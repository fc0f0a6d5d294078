"""How the circle baseline's peaks depend on its unstated start phase and direction.

NOTES item 7: Fig. 4 gives no phase or direction for the circle. This study runs
the Fig. 4 closed loop for a grid of start phases in both directions and
records the peak |v| and |omega| of each.
"""

from __future__ import annotations

import numpy as np

from ringnav.core.errors import prefixed
from ringnav.dispatch import simulate
from ringnav.io.results import PhaseScan
from ringnav.references.base import FloatArray
from ringnav.scenarios.build import build_loop, build_ring
from ringnav.scenarios.loader import Scenario
from ringnav.sim.loop import ClosedLoop, SimConfig


def scan_circle_phase(
    scenario: Scenario, *, n_phases: int = 72, t_final: float = 10.0
) -> PhaseScan:
    """Run ``scenario`` (a circle scenario) for ``n_phases`` start phases per direction.

    The peaks of the paper's baseline occur in the first seconds, so the runs are
    shortened to ``t_final``.
    """
    phase = np.linspace(-np.pi, np.pi, n_phases, endpoint=False)
    pv: dict[str, FloatArray] = {}
    pw: dict[str, FloatArray] = {}
    sim = scenario.config.sim
    with prefixed("sim"):
        config = SimConfig(t_final=t_final, dt=sim.dt, max_step=sim.max_step)
    nearest = 0.0
    for direction in ("cw", "ccw"):
        sc = scenario.with_overrides({"reference.direction": direction, "reference.kind": "circle"})
        base = build_loop(sc)
        nearest = float(build_ring(sc).polar_angle(base.q0[0], base.q0[1]))
        loop = ClosedLoop(
            reference=base.reference,
            controller=base.controller,
            disturbance=base.disturbance,
            q0=np.tile(base.q0, (n_phases, 1)),
            s0=phase[:, None],
        )
        traj = simulate(loop, config)
        pv[direction] = np.nanmax(np.abs(traj.v), axis=-1)
        pw[direction] = np.nanmax(np.abs(traj.omega), axis=-1)
    return PhaseScan(phase=phase, peak_abs_v=pv, peak_abs_omega=pw, nearest_phase=nearest)
