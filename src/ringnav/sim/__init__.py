"""Closed-loop simulation engines and their result record."""

from ringnav.sim.loop import METHODS, ClosedLoop, SimConfig
from ringnav.sim.reference_only import REFERENCE_SIGNALS, simulate_reference
from ringnav.sim.sampled import simulate_numpy
from ringnav.sim.trajectory import SIGNALS, STATUS_DIVERGED, STATUS_OK, Event, Trajectory

__all__ = [
    "METHODS",
    "REFERENCE_SIGNALS",
    "SIGNALS",
    "STATUS_DIVERGED",
    "STATUS_OK",
    "ClosedLoop",
    "Event",
    "SimConfig",
    "Trajectory",
    "simulate_numpy",
    "simulate_reference",
]
