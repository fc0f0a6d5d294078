"""Scenarios as data: bundled TOML files, their typed configs (the schema), and builders."""

from ringnav.scenarios.build import (
    build_controller,
    build_disturbance,
    build_loop,
    build_reference,
    build_ring,
    build_sim,
    final_ring,
)
from ringnav.scenarios.config import ScenarioConfig
from ringnav.scenarios.loader import Scenario, bundled_names, load_scenario, parse_assignment
from ringnav.scenarios.schema import SCHEMA, Key

__all__ = [
    "SCHEMA",
    "Key",
    "Scenario",
    "ScenarioConfig",
    "build_controller",
    "build_disturbance",
    "build_loop",
    "build_reference",
    "build_ring",
    "build_sim",
    "bundled_names",
    "final_ring",
    "load_scenario",
    "parse_assignment",
]
