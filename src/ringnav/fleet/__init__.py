"""Fleets on one ring: phase-coordinated VdP references, a CBF safety filter, fleet metrics.

See docs/FLEET.md. The models are the single robot's (:mod:`ringnav.references`,
:mod:`ringnav.controllers`, :mod:`ringnav.plants`, :mod:`ringnav.sim`); this
package adds the coupling between robots.
"""

from ringnav.fleet.model import Fleet
from ringnav.fleet.safety import SafetyFilter, project_polygon
from ringnav.fleet.simulate import FLEET_SIGNALS, FleetTrajectory, simulate_fleet

__all__ = [
    "FLEET_SIGNALS",
    "Fleet",
    "FleetTrajectory",
    "SafetyFilter",
    "project_polygon",
    "simulate_fleet",
]
