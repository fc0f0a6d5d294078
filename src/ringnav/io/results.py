"""Typed results of runs and studies: what ``runner`` and ``studies`` return and ``viz`` draws.

These records sit below both their producers (:mod:`ringnav.drivers.runner`,
:mod:`ringnav.studies`) and their consumers (:mod:`ringnav.viz`, :mod:`ringnav.io`),
so that plotting a result never imports the code that computed it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ringnav.references.base import FloatArray
from ringnav.references.ring import Ring
from ringnav.scenarios.build import final_ring
from ringnav.sim.trajectory import Trajectory

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.fleet.simulate import FleetTrajectory
    from ringnav.scenarios.loader import Scenario


@dataclass(frozen=True)
class RunResult:
    """A scenario's trajectory and metrics."""

    scenario: Scenario
    trajectory: Trajectory
    metrics: dict[str, Any]

    @property
    def ring(self) -> Ring:
        """The ring the run should end on (the last lane after lane changes)."""
        return final_ring(self.scenario)


@dataclass(frozen=True)
class PhaseScan:
    """Peak inputs against the circle's start phase, for each direction."""

    phase: FloatArray  # (n,)
    peak_abs_v: dict[str, FloatArray]
    peak_abs_omega: dict[str, FloatArray]
    nearest_phase: float


@dataclass(frozen=True, slots=True)
class FaultCase:
    """One fault at one severity: a label, the severity shown on plots and the keys set."""

    fault: str
    severity: float
    unit: str
    overrides: dict[str, Any]


@dataclass(frozen=True)
class FaultRow:
    """The outcome of one case of the fault study."""

    case: FaultCase
    result: RunResult
    hold_error: float  # max true radius error over the study's hold window, m
    holds_ring: bool
    time_to_ring: float
    est_pos_error_max: float
    watchdog_stops: int
    watchdog_time: float
    first_stop: float  # time of the first watchdog stop, s (NaN if none)
    stopped_within: float  # s from the first stop until true speed < 0.01 m/s (NaN if none)


@dataclass(frozen=True)
class FleetResult:
    """A fleet scenario's run (:class:`~ringnav.fleet.FleetTrajectory`), its metrics and ring."""

    scenario: Scenario
    trajectory: FleetTrajectory
    metrics: dict[str, Any]
    ring: Ring
