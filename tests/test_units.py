"""Every column and metric ringnav writes has a unit in the one table, ringnav.core.units."""

from __future__ import annotations

import re

import numpy as np
import pytest

from ringnav.core.units import TEXT, UNITS, unit_column, unit_of, units_of
from ringnav.drivers.fleet_run import REPLICA_METRIC_KEYS
from ringnav.drivers.runner import run
from ringnav.estimation.metrics import RUNTIME_METRIC_KEYS
from ringnav.fleet import FLEET_SIGNALS
from ringnav.fleet.batch import EPISODE_METRICS
from ringnav.fleet.metrics import FLEET_SERIES
from ringnav.metrics import METRIC_KEYS, REFERENCE_METRIC_KEYS, compute_metrics
from ringnav.metrics.stream import STREAMED_METRICS
from ringnav.references.ring import Ring
from ringnav.runtime.fleet import FLEET_RUNTIME_SIGNALS
from ringnav.runtime.loop import RUNTIME_SIGNALS
from ringnav.scenarios.loader import load_scenario
from ringnav.scenarios.schema import key_for
from ringnav.sim.reference_only import REFERENCE_SIGNALS
from ringnav.sim.trajectory import SIGNALS, Trajectory
from ringnav.studies.fleet import SUMMARY_COLUMNS
from ringnav.sweep.spec import SWEEPABLE

#: Every name a writer puts in a file: time-series and event columns, metrics of every
#: engine, the other columns of a sweep table, and the keys a sweep may vary.
DECLARED = {
    "signals": (*SIGNALS, *RUNTIME_SIGNALS, *REFERENCE_SIGNALS),
    "events": ("t", "kind"),
    "fleet signals": ("t", *FLEET_SIGNALS),
    "fleet series": FLEET_SERIES,
    "metrics": METRIC_KEYS,
    "reference metrics": REFERENCE_METRIC_KEYS,
    "runtime metrics": RUNTIME_METRIC_KEYS,
    "batch metrics": STREAMED_METRICS,
    "fleet replica": (*REPLICA_METRIC_KEYS, *FLEET_RUNTIME_SIGNALS, "contact_pairs"),
    "sweep columns": ("run", "seed", "status", "error", "circulation"),
    "sweep fields": SWEEPABLE,
    "fleet episode metrics": EPISODE_METRICS,
    "fleet study table": SUMMARY_COLUMNS,
}
#: What a text-valued name holds; everything else is a number.
TEXT_VALUED = {"kind", "circulation", "status", "error", "scenario", "method"}
#: ... and the text columns of the study and benchmark tables.
TEXT_VALUED |= {"heading", "gain", "fault", "severity_unit", "direction"}


@pytest.mark.parametrize("group", sorted(DECLARED))
def test_every_declared_column_and_metric_has_a_unit(group: str) -> None:
    missing = [name for name in DECLARED[group] if name not in UNITS]
    assert not missing, f"{group}: no unit in ringnav.core.units for {missing}"


def test_a_name_without_a_unit_is_refused_with_the_table_named() -> None:
    with pytest.raises(
        KeyError, match=r"'speed_of_light' has no unit: add it to ringnav.core.units"
    ):
        unit_of("speed_of_light")
    assert units_of(["t", "v"]) == {"t": "s", "v": "m/s"}


def test_text_is_the_unit_of_text_values_only() -> None:
    texts = {name for name, unit in UNITS.items() if unit == TEXT}
    # choices, and lane schedules (written as the text `--set` reads back)
    choices = {name for name in SWEEPABLE if key_for(name).kind in ("choice", "schedule")}
    assert texts == TEXT_VALUED | choices


def test_units_are_udunits_strings() -> None:
    # products with spaces, quotients with /, powers with ^; "1" for a number or a count
    term = r"[a-z]+(\^\d)?"
    product = rf"{term}( {term})*"
    pattern = re.compile(rf"^(1|{product})(/({product}|\({product}\)))?$")
    assert pattern.match("1/(m^2 s)")
    assert not pattern.match("m/s/s")
    bad = {
        n: u
        for n, u in UNITS.items()
        if u != TEXT and unit_column(u) is None and not pattern.match(u)
    }
    assert not bad


def test_a_mixed_unit_column_names_a_text_unit_column() -> None:
    mixed = {n: unit_column(u) for n, u in UNITS.items() if unit_column(u) is not None}
    assert mixed == {"severity": "severity_unit"}
    assert all(UNITS[column] == TEXT for column in mixed.values())
    assert units_of(["severity", "severity_unit"]) == {
        "severity": "{severity_unit}",
        "severity_unit": TEXT,
    }
    with pytest.raises(KeyError, match="'severity' takes its unit from column 'severity_unit'"):
        units_of(["severity"])


@pytest.mark.parametrize("name", [k for k in SWEEPABLE if key_for(k).kind != "choice"])
def test_a_swept_key_has_the_unit_its_key_documents(name: str) -> None:
    doc = key_for(name).doc
    unit = unit_of(name)
    if unit == "1":
        assert not re.search(r", (m|s|rad)\b", doc), (name, doc)
    else:
        assert f", {unit}" in doc or (unit == "s" and "seconds" in doc), (name, unit, doc)


def _trajectory(n: int = 50) -> Trajectory:
    t = np.arange(n) * 0.1
    sig = {name: np.sin(t + i) for i, name in enumerate(SIGNALS)}
    sig["t"] = t
    return Trajectory(signals=sig)


def test_metric_values_match_their_units_text_or_number() -> None:
    metrics = compute_metrics(_trajectory(), ring=Ring(cx=0.0, cy=0.0, rho=1.0, direction="cw"))
    portrait = run(load_scenario("fig1", ["sim.t_final=2"])).metrics
    for name, value in (metrics | portrait).items():
        assert isinstance(value, str) == (unit_of(name) == TEXT), (name, value)
