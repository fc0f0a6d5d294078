"""The typed scenario: configs are the schema, validate their fields, prefix their errors."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.scenarios import build_loop, load_scenario
from ringnav.scenarios.config import (
    SECTIONS,
    CircleReference,
    RandomDisturbance,
    ScenarioConfig,
    SinusoidDisturbance,
    VdpReference,
    prefixed,
    section_keys,
)
from ringnav.scenarios.loader import bundled_names
from ringnav.scenarios.schema import REQUIRED, SCHEMA

KEYS_LISTING = Path(__file__).with_name("scenario_keys.txt")


def test_keys_listing_is_unchanged(capsys: pytest.CaptureFixture[str]) -> None:
    """``ringnav scenarios --keys`` prints what it printed before the schema was derived."""
    assert main(["scenarios", "--keys"]) == 0
    assert capsys.readouterr().out == KEYS_LISTING.read_text("utf-8")


def test_schema_is_the_fields_of_the_section_configs() -> None:
    assert list(SCHEMA) == list(SECTIONS)
    for section, cls in SECTIONS.items():
        assert SCHEMA[section] == section_keys(cls)
        for f in dataclasses.fields(cls):
            key = f.metadata["key"]
            if key.default is REQUIRED:
                assert f.default in (dataclasses.MISSING, None)
            else:
                assert f.default == key.default
            if key.kind == "choice":
                assert key.choices
                assert key.default in (*key.choices, REQUIRED)


@pytest.mark.parametrize("name", bundled_names())
def test_typed_view_agrees_with_the_flat_view(name: str) -> None:
    sc = load_scenario(name)
    assert isinstance(sc.config, ScenarioConfig)
    for section in SCHEMA:
        if section in sc.config.unset:
            assert sc.config.unset[section] not in sc.values
            continue
        typed = getattr(sc.config, section)
        for key in SCHEMA[section]:
            flat = sc.values.get(f"{section}.{key}")
            assert getattr(typed, key) == flat, f"{section}.{key}"


def test_sections_are_frozen_slotted_and_keyword_only() -> None:
    for section, cls in SECTIONS.items():
        sc = load_scenario("fleet-splay" if section == "fleet" else "fig2")
        params = cls.__dataclass_params__  # type: ignore[attr-defined]
        assert params.frozen, section
        assert hasattr(cls, "__slots__"), section
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(getattr(sc.config, section), next(iter(SCHEMA[section])), 0)


def test_overrides_rebuild_the_typed_view() -> None:
    sc = load_scenario("fig2").with_overrides({"reference.mu": 1.5, "controller.ks": "pi/4"})
    assert sc.config.reference.mu == 1.5
    assert sc.config.controller.ks == sc["controller.ks"]


def test_kinds_have_their_own_typed_views() -> None:
    vdp = load_scenario("fig2").config.reference.select()
    assert isinstance(vdp, VdpReference)
    assert (vdp.x0, vdp.y0) == (-3.0, 0.25)
    circle = load_scenario("fig4").config.reference.select()
    assert circle == CircleReference(mu=1.0, phase="nearest")
    fig3 = load_scenario("fig3").config.disturbance.select()
    assert isinstance(fig3, SinusoidDisturbance)
    rnd = load_scenario("fig2", ["disturbance.kind=random", "disturbance.seed=4"])
    assert rnd.config.disturbance.select() == RandomDisturbance(bound=(0.0, 0.0), hold=1.0, seed=4)
    assert load_scenario("fig2").config.disturbance.select() is None


def test_sections_name_their_fields_bare_and_the_loader_prefixes() -> None:
    with pytest.raises(ConfigError) as info:
        dataclasses.replace(load_scenario("fig2").config.reference, v_max=-1.0)
    assert info.value.field == "v_max"
    with pytest.raises(ConfigError) as info:
        load_scenario("fig2", ["reference.v_max=-1"])
    assert info.value.field == "reference.v_max"
    assert str(info.value) == "reference.v_max: must be >= 0 (0 turns the governor off), got -1.0"
    with pytest.raises(ConfigError, match=r"^sensors\.seed: must be >= 0, got -2$"):
        load_scenario("exp6", ["sensors.seed=-2"])
    with pytest.raises(ConfigError, match=r"^sim\.dt: must be a number"):
        load_scenario("fig2", ["sim.dt=fast"])
    # A model's range check is the model's, once; the message reads the same.
    with pytest.raises(ConfigError, match=r"^reference\.rho: must be > 0, got -1\.0$"):
        build_loop(load_scenario("fig2", ["reference.rho=-1"]))


def test_prefixed_leaves_a_named_key_alone() -> None:
    with pytest.raises(ConfigError) as info, prefixed("reference"):
        raise ConfigError("rho", "must be > 0, got -1")
    assert str(info.value) == "reference.rho: must be > 0, got -1"
    with pytest.raises(ConfigError) as info, prefixed("reference"):
        raise ConfigError("maneuver.lanes", "bad")
    assert info.value.field == "maneuver.lanes"


def test_an_incomplete_section_is_reported_when_read(tmp_path: Path) -> None:
    portrait = load_scenario("fig1").config
    assert portrait.reference.rho == 2.0
    with pytest.raises(ConfigError, match=r"^robot\.x0: is required but not set"):
        _ = portrait.robot
    with pytest.raises(ConfigError, match=r"^controller\.k1: is required but not set"):
        _ = portrait.controller
    no_start = tmp_path / "no_start.toml"
    no_start.write_text("[reference]\nmu = 1\nrho = 2\n[sim]\nt_final = 1\n")
    reference = load_scenario(str(no_start)).config.reference
    assert (reference.x0, reference.y0) == (None, None)
    with pytest.raises(ConfigError, match=r"^reference\.x0: is required but not set"):
        reference.select()
    circle = dataclasses.replace(reference, kind="circle")
    assert circle.select() == CircleReference(mu=1.0, phase="nearest")


def test_base_resolves_relative_to_the_file_that_names_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "bases").mkdir()
    (tmp_path / "bases" / "parent.toml").write_text(
        '[scenario]\nbase = "fig3"\n[controller]\nks = 2.5\n'
    )
    (tmp_path / "runs").mkdir()
    child = tmp_path / "runs" / "child.toml"
    child.write_text('[scenario]\nbase = "../bases/parent.toml"\n[robot]\nx0 = 0.5\n')
    monkeypatch.chdir(tmp_path / "runs")  # not where the parent is
    for path in (str(child), "child.toml"):
        sc = load_scenario(path)
        assert sc.config.controller.ks == 2.5
        assert sc.config.robot.x0 == 0.5
        assert sc.config.disturbance.kind == "sinusoid"


def test_faults_section_is_the_faults_record() -> None:
    from ringnav.core.faults import Faults

    assert tuple(SCHEMA["faults"]) == tuple(f.name for f in dataclasses.fields(Faults))
    faults = load_scenario("exp6", ["faults.latency=0.02"]).config.faults
    assert Faults(**faults.as_kwargs()).latency == 0.02


BAD_VALUE = {
    "number": "fast",
    "int": 1.5,
    "bool": "maybe",
    "choice": "no-such-choice",
    "phase": "abc",
    "optional": "abc",
    "schedule": 5,
    "str": 5,
    "numbers": "abc",
    "ints": [1.5],
    "poses": 5,
}
FLAT_KEYS = [
    f"{s}.{k}" for s, keys in SCHEMA.items() for k in keys if f"{s}.{k}" != "scenario.base"
]


@pytest.mark.parametrize("key", FLAT_KEYS)
def test_a_bad_value_is_refused_at_load_naming_its_key(key: str) -> None:
    section, _, name = key.partition(".")
    bad = BAD_VALUE[SCHEMA[section][name].kind]
    with pytest.raises(ConfigError) as info:
        load_scenario("fig2").with_overrides({key: bad})
    assert info.value.field == key
    assert str(info.value).startswith(f"{key}: must be")
