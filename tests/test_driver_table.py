"""``ringnav run`` drives each engine of the table with that engine's driver."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from ringnav.cli import main
from ringnav.drivers import table
from ringnav.drivers.table import DRIVERS, FLEET_DRIVER, SINGLE, driver_for
from ringnav.scenarios.engines import ENGINES, FLEET, FLEET_REPLICA, engine_for
from ringnav.scenarios.loader import load_scenario


def test_fleet_engines_have_the_fleet_driver_and_the_others_the_single_one() -> None:
    assert set(DRIVERS) <= {e.name for e in ENGINES}  # keyed by entries of the table
    for engine in ENGINES:
        fleet = engine in (FLEET, FLEET_REPLICA)
        assert driver_for(engine) is (FLEET_DRIVER if fleet else SINGLE)
    assert driver_for(engine_for(load_scenario("fleet-merge"))) is FLEET_DRIVER
    assert driver_for(engine_for(load_scenario("fig2"))) is SINGLE


def test_the_fleet_driver_refuses_parquet_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("pyarrow")
    assert main(["run", "fleet-splay", "--format", "parquet", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ringnav: error: --format: = 'parquet': fleet runs write CSV only")
    assert "\n" not in err
    assert not (tmp_path / "o").exists()  # refused before anything ran or was written


def test_run_goes_through_the_driver_of_the_scenarios_engine(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    calls: list[str] = []

    class Traj:
        status, ok = "ok", True

    class Result:
        trajectory, metrics = Traj(), {"time_to_spacing": 1.5, "collisions": 0}

    def fake_run(sc: Any, **kw: Any) -> Result:
        calls.append(sc.name)
        return Result()

    fake = table.Driver(
        what="fake runs", formats=None, check_budget=lambda sc: None, run=fake_run,
        write_outputs=lambda r, out, **kw: calls.append("write"), write_bag=lambda *a: None,
        animate=lambda *a: None, summary=FLEET_DRIVER.summary,
    )  # fmt: skip
    monkeypatch.setitem(DRIVERS, FLEET.name, fake)
    assert main(["run", "fleet-splay", "--quiet", "--out", str(tmp_path / "o")]) == 0
    assert calls == ["fleet-splay", "write"]
    assert fake.status_line(Result()) == ("ok", "time_to_spacing=1.5, collisions=0")
