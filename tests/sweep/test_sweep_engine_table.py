"""A sweep's chunks run on the base's entry in the engine table (its batch run)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from ringnav.batch import simulate_batch
from ringnav.core.errors import ConfigError
from ringnav.scenarios.batch_runs import (
    BATCH_RUNS,
    BatchRun,
    batch_runner,
    run_batch,
    run_fleet_batch,
)
from ringnav.scenarios.engines import BATCH, ENGINES, FLEET, SAMPLED, batch_engine_for
from ringnav.scenarios.loader import load_scenario
from ringnav.scenarios.pack import pack
from ringnav.sweep import chunks
from ringnav.sweep import spec as spec_module
from ringnav.sweep.chunks import run_chunk
from ringnav.sweep.spec import GridAxis, SweepSpec


def test_batch_engines_have_a_batch_run_and_the_others_refuse() -> None:
    assert batch_engine_for(load_scenario("fig2")) is BATCH
    assert batch_engine_for(load_scenario("fleet-splay")) is FLEET
    assert set(BATCH_RUNS) <= {e.name for e in ENGINES}  # keyed by entries of the table
    assert batch_runner(BATCH) is run_batch
    assert batch_runner(FLEET) is run_fleet_batch
    for engine in ENGINES:
        if engine.name not in (BATCH.name, FLEET.name):
            with pytest.raises(ConfigError) as info:
                batch_runner(engine)
            assert info.value.field == "scenario.kind"
            assert engine.name in str(info.value)
            assert "\n" not in str(info.value)


def _spec() -> SweepSpec:
    return SweepSpec(
        base="fig3",
        overrides=("sim.t_final=0.5", "disturbance.kind=random"),
        chunk_size=4,
        grid=(
            GridAxis(name="robot.x0", values=(-1.0, 1.0)),
            GridAxis(name="sim.dt", values=(0.01, 0.02)),
        ),
    )


def test_run_chunk_calls_the_table_entry(monkeypatch: pytest.MonkeyPatch) -> None:
    spec = _spec()
    calls: list[dict[str, Any]] = []

    def fake(sc: Any, columns: Any, seeds: Any, **kwargs: Any) -> BatchRun:
        calls.append({"columns": dict(columns), "seeds": seeds, **kwargs})
        marker = np.arange(len(seeds), dtype=float)
        return BatchRun(columns={"marker": marker}, error=np.full(len(seeds), ""), backend="x")

    looked_up: list[Any] = []

    def lookup(engine: Any) -> Any:
        looked_up.append(engine)
        return fake

    monkeypatch.setattr(chunks, "batch_runner", lookup)
    out = run_chunk(spec, 0, backend="numpy", threads=1)
    assert looked_up == [BATCH]
    assert len(calls) == 1
    call = calls[0]
    # the sim.* column is passed through (the entry groups by it) and so is the seed
    # column of the random disturbance
    assert set(call["columns"]) == {"robot.x0", "sim.dt", "disturbance.seed"}
    np.testing.assert_array_equal(call["columns"]["disturbance.seed"], out["seed"])
    assert call["backend"] == "numpy"
    assert call["threads"] == 1
    np.testing.assert_array_equal(out["marker"], np.arange(4, dtype=float))


def test_run_chunk_refuses_an_engine_without_run_batch(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(chunks, "batch_engine_for", lambda sc: SAMPLED)
    with pytest.raises(ConfigError, match="the sampled engine runs one scenario at a time"):
        run_chunk(_spec(), 0, backend="numpy")


def test_the_batch_entry_gives_the_packed_batch_numbers() -> None:
    spec = _spec()
    out = run_chunk(spec, 0, backend="numpy")
    cols, seeds = spec.rows(0, 4)
    for dt in (0.01, 0.02):
        idx = np.flatnonzero(cols["sim.dt"] == dt)
        rows = {"robot.x0": cols["robot.x0"][idx], "disturbance.seed": seeds[idx]}
        group = spec.scenario().with_overrides({"sim.dt": dt})
        whole = simulate_batch(pack(group, rows), backend="numpy").table()
        assert list(out["status"][idx]) == list(whole["status"]) == ["ok", "ok"]
        np.testing.assert_array_equal(out["peak_abs_v"][idx], whole["peak_abs_v"])


@pytest.mark.parametrize(("base", "engine"), [("fig3", BATCH), ("fleet-splay", FLEET)])
def test_a_spec_is_checked_by_its_bases_entry(
    monkeypatch: pytest.MonkeyPatch, base: str, engine: Any
) -> None:
    """SweepSpec.check has no branch of its own on the scenario kind: the base's entry
    in the engine table checks the batch, and its size check is the engine's."""
    checked: list[tuple[str, set[str]]] = []
    entry = BATCH_RUNS[engine.name]
    fake = replace(entry, check=lambda sc, columns: checked.append((sc.name, set(columns))))
    monkeypatch.setitem(BATCH_RUNS, engine.name, fake)
    sized: list[int] = []
    monkeypatch.setitem(spec_module.SWEEP_BUDGETS, engine.name, lambda *a: sized.append(a[3]))
    spec = SweepSpec(base=base, grid=(GridAxis(name="sim.dt", values=(0.01, 0.02)),))
    spec.check(spec.scenario())
    assert checked == [(base, {"sim.dt"})]
    assert sized == [2]


def test_the_fleet_entry_refuses_a_key_a_fleet_cannot_vary() -> None:
    spec = SweepSpec(base="fleet-splay", grid=(GridAxis(name="robot.x0", values=(0.0, 1.0)),))
    with pytest.raises(ConfigError, match="cannot vary in a sweep of fleets") as info:
        spec.check(spec.scenario())
    assert info.value.field == "robot.x0"
    assert BATCH_RUNS[FLEET.name].seed_key == "fleet.start_seed"
    assert BATCH_RUNS[BATCH.name].seed_key is None  # a random disturbance's seed is a column
