"""The packed batch: everything the kernels read, one row per member.

:func:`ringnav.scenarios.pack.pack` fills it from a scenario and its sweep
columns; the engine (:func:`ringnav.batch.simulate_batch`) runs it. It reads no
scenario, so the engines' layer never imports the configuration above it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ringnav.references.base import FloatArray
from ringnav.sim.loop import SimConfig


@dataclass(frozen=True, kw_only=True)
class BatchInputs:
    """Everything the kernels need, one row per member.

    Attributes
    ----------
    params : array (N, N_PARAMS)
        Packed parameters (:mod:`ringnav.batch.layout`).
    q0 : array (N, 3)
        Robot start poses.
    s0 : array (N, 2)
        Reference start states (circle: phase, 0).
    table : array (M, 2)
        Random-disturbance tables of all members, concatenated (row 0 is zero).
    table_start, table_len : int arrays (N,)
        Each member's slice of ``table``.
    valid : bool array (N,)
        False for members whose parameters are refused; they are not simulated.
    errors : tuple of str
        ``""`` for valid members, else the one-line reason.
    config : SimConfig
        Duration, control period and integrator step shared by the batch.
    """

    params: FloatArray
    q0: FloatArray
    s0: FloatArray
    table: FloatArray
    table_start: NDArray[np.int64]
    table_len: NDArray[np.int64]
    valid: NDArray[np.bool_]
    errors: tuple[str, ...]
    config: SimConfig

    @property
    def size(self) -> int:
        """Number of members."""
        return int(self.params.shape[0])
