"""Scenario keys reference.v_max / reference.omega_max turn the speed governor on."""

from __future__ import annotations

import pytest

from ringnav.core.errors import ConfigError
from ringnav.references.governor import GovernedVanDerPol
from ringnav.references.vdp import VanDerPol
from ringnav.scenarios.build import build_loop, build_reference
from ringnav.scenarios.loader import load_scenario


def test_absent_or_zero_means_off() -> None:
    assert isinstance(build_reference(load_scenario("fig2")), VanDerPol)
    sc = load_scenario("fig2", ["reference.v_max=0", "reference.omega_max=0"])
    assert isinstance(build_reference(sc), VanDerPol)


def test_bounds_build_a_governed_reference() -> None:
    sc = load_scenario("fig2", ["reference.v_max=2.4", "reference.omega_max=3"])
    ref = build_reference(sc)
    assert isinstance(ref, GovernedVanDerPol)
    assert (ref.v_max, ref.omega_max) == (2.4, 3.0)
    only_v = build_reference(load_scenario("fig2", ["reference.v_max=2.4"]))
    assert isinstance(only_v, GovernedVanDerPol)
    assert only_v.omega_max is None
    loop = build_loop(sc)
    assert loop.s0.tolist() == [-3.0, 0.25]


@pytest.mark.parametrize(
    ("scenario", "setting", "field"),
    [
        ("fig2", "reference.v_max=-1", "reference.v_max"),
        ("fig2", "reference.omega_max=-2", "reference.omega_max"),
        ("fig4", "reference.v_max=2", "reference.v_max"),
    ],
)
def test_bad_settings_name_the_field(scenario: str, setting: str, field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        build_reference(load_scenario(scenario, [setting]))
