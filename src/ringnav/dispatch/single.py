"""One closed loop on the single-run kernel when it models the loop, else on the numpy engine.

The single-run kernel (:func:`ringnav.batch.single.simulate_single`) returns
``None`` for a loop it does not model; :func:`ringnav.sim.sampled.simulate_numpy`
runs any loop. The choice is made here, above both, so that ``sim`` never
imports ``batch`` (docs/ARCHITECTURE.md).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

import numpy as np

from ringnav.batch.single import simulate_single
from ringnav.core.errors import ConfigError
from ringnav.core.progress import Progress
from ringnav.sim.loop import ClosedLoop, SimConfig
from ringnav.sim.sampled import simulate_numpy
from ringnav.sim.trajectory import Trajectory

logger = logging.getLogger(__name__)

#: Engines :func:`simulate` may use for a loop.
ENGINES = ("auto", "kernel", "numpy")


def simulate(
    loop: ClosedLoop,
    config: SimConfig,
    *,
    params: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
    engine: str = "auto",
) -> Trajectory:
    """Run the sampled-data closed loop (:mod:`ringnav.sim.sampled`) on an engine.

    Parameters
    ----------
    loop : ClosedLoop
        What to simulate; ``loop.q0`` and ``loop.s0`` may carry leading batch axes
        (the numpy engine runs those).
    config : SimConfig
        Duration, control period and integrator step.
    params : mapping, optional
        Flattened scenario stored in the result for replay.
    progress : callable, optional
        Called as ``progress(done, total)`` about a hundred times along the run.
    engine : {"auto", "kernel", "numpy"}
        ``auto`` (default): the batch kernel for one run
        (:func:`ringnav.batch.single.simulate_single`, compiled with the ``fast``
        extra) when it models the loop, else the numpy engine; ``kernel``
        refuses what the kernel does not model; ``numpy``: always the numpy engine.
        Only the kernel decimates (``config.record_every`` > 1); the numpy engine
        refuses it.

    Returns
    -------
    Trajectory
    """
    if engine not in ENGINES:
        raise ConfigError(
            "engine", f"must be one of {', '.join(map(repr, ENGINES))}, got {engine!r}"
        )
    if engine != "numpy":
        fast = simulate_single(loop, config, params=params)
        if fast is not None:
            logger.info("engine: the single-run kernel (%d samples)", config.n_steps)
            if progress is not None:
                progress(config.n_steps, config.n_steps)
            return fast
        if engine == "kernel":
            raise ConfigError(
                "engine", "the kernel does not model this loop; use engine='numpy' or 'auto'"
            )
    if config.record_every != 1:
        raise ConfigError(
            "sim.record_every",
            f"{config.record_every} needs the single-run kernel, which does not model this "
            "loop (another reference, law or disturbance, more than four lane changes, a batch "
            "of starts) or was not chosen (engine='numpy'); the numpy engine records every sample",
        )
    logger.info(
        "engine: numpy (%d samples; %s)",
        config.n_steps,
        "engine='numpy'" if engine == "numpy" else "the single-run kernel does not model this loop",
    )
    with np.errstate(all="ignore"):  # a diverging run overflows before the engine stops it
        return simulate_numpy(loop, config, params=params, progress=progress)
