"""Every choice list of the scenario schema is the model's own: none is typed out twice."""

from __future__ import annotations

import typing

import pytest

from ringnav.controllers.law import SIGN_CODES, SIGN_MODES
from ringnav.core.faults import WHEELS
from ringnav.fleet.model import Spacing
from ringnav.fleet.phase import COUPLINGS
from ringnav.references.base import DIRECTIONS
from ringnav.references.registry import REFERENCE_NAMES
from ringnav.scenarios import engines
from ringnav.scenarios.config import SECTIONS
from ringnav.scenarios.fleet_section import StartRegion
from ringnav.scenarios.replica_sections import PLANT_KINDS
from ringnav.scenarios.schema import SCHEMA, key_for
from ringnav.scenarios.sections import DISTURBANCE_KINDS, SCENARIO_KINDS, DisturbanceSection
from ringnav.sim.loop import METHODS

#: Each choice key and the model object its choices are.
SOURCES: dict[str, typing.Sequence[str]] = {
    "scenario.kind": SCENARIO_KINDS,
    "reference.kind": REFERENCE_NAMES,
    "reference.direction": DIRECTIONS,
    "controller.sign": SIGN_MODES,
    "disturbance.kind": DISTURBANCE_KINDS,
    "sim.method": METHODS,
    "plant.kind": PLANT_KINDS,
    "faults.stall_wheel": WHEELS,
    "fleet.start_region": typing.get_args(StartRegion),
    "fleet.spacing": typing.get_args(Spacing),
    "fleet.coupling": COUPLINGS,
}


def _choice_keys() -> list[str]:
    return [
        f"{section}.{name}"
        for section, keys in SCHEMA.items()
        for name, key in keys.items()
        if key.kind == "choice"
    ]


def test_every_choice_key_names_its_model_source() -> None:
    # a new choice key must say where its choices come from
    assert sorted(_choice_keys()) == sorted(SOURCES)


@pytest.mark.parametrize("name", sorted(SOURCES))
def test_the_choices_are_the_model_objects(name: str) -> None:
    choices = key_for(name).choices
    source = SOURCES[name]
    # the very object: a live registry view stays live, a Literal's arguments are its own
    assert choices is source
    assert len(set(choices)) == len(choices)


@pytest.mark.parametrize("name", sorted(SOURCES))
def test_the_field_type_is_the_choice_list(name: str) -> None:
    section, _, field = name.partition(".")
    hints = typing.get_type_hints(SECTIONS[section])
    args = typing.get_args(hints[field])
    if name == "reference.kind":  # a live registry: the type is str
        assert hints[field] is str
    else:
        assert args == tuple(SOURCES[name])


def test_the_registries_agree_with_their_choices() -> None:
    assert set(SIGN_CODES) == set(SIGN_MODES)
    # every disturbance kind but "none" has its typed view
    for kind in DISTURBANCE_KINDS:
        view = DisturbanceSection(kind=kind, function="m:f").select()
        assert (view is None) == (kind == "none")
    # every scenario kind and plant kind selects some engine
    taken = {
        key: {v for e in engines.ENGINES for v in e.values.get(key, ())}
        for key in ("scenario.kind", "plant.kind")
    }
    assert set(SCENARIO_KINDS) <= taken["scenario.kind"] | {"closed-loop"}
    assert set(PLANT_KINDS) <= taken["plant.kind"]


def test_the_batch_disturbance_kinds_are_the_models_compiled_ones() -> None:
    """The batch and fleet engines take every disturbance kind of the model but the
    user function, and the kernels have a code for each (``batch.layout.DIST_CODES``)."""
    from ringnav.batch.layout import DIST_CODES

    compiled = tuple(k for k in DISTURBANCE_KINDS if k != "function")
    assert engines.BATCH.values["disturbance.kind"] == compiled
    assert engines.FLEET.values["disturbance.kind"] == compiled
    assert tuple(DIST_CODES) == compiled
    assert len(set(DIST_CODES.values())) == len(DIST_CODES)
