"""``ringnav study fleet``: a few seeded episodes through the sweep machinery, and its summary."""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pa = pytest.importorskip("pyarrow")
pytest.importorskip("numba")

from ringnav.cli import main  # noqa: E402
from ringnav.core.errors import ConfigError  # noqa: E402
from ringnav.scenarios.loader import load_scenario  # noqa: E402
from ringnav.studies.fleet import (  # noqa: E402
    BASE,
    LAPS,
    SUMMARY_COLUMNS,
    horizon,
    study_spec,
    summarize,
)
from ringnav.sweep.chunks import run_chunk  # noqa: E402
from ringnav.sweep.spec import parse_spec, replay_command  # noqa: E402


def test_study_writes_its_table_and_refuses_a_fleet_that_does_not_fit(
    tmp_path: Path, tables_described: Callable[..., Any]
) -> None:
    out = tmp_path / "fleet"
    code = main(["study", "fleet", "--out", str(out), "--episodes", "3", "--n", "2,30", "--quiet"])
    assert code == 0
    with (out / "fleet_study.csv").open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == SUMMARY_COLUMNS
    two, thirty = rows
    assert (two["fleet.n"], two["episodes_run"], two["diverged"]) == ("2", "3", "0")
    assert two["collisions"] == "0"
    assert 0.0 <= float(two["spacing_within_3_laps"]) <= 1.0
    assert float(two["min_min_distance"]) >= 0.3  # above twice the robot radius
    assert thirty["episodes_run"] == "0"  # 30 x 0.5 m > 2 pi 2 m
    md = (out / "fleet_study.md").read_text("utf-8")
    assert "does not fit: fleet.n: 30 robots 0.5 m apart" in md
    assert "at most 25 fit" in md
    assert (out / "sweep" / "results.parquet").is_file()
    record = tables_described(out, "fleet", ["fleet_study.csv"])
    assert record["options"] == {"episodes": 3, "sizes": [2, 30], "seed": 2026}
    assert list(record["provenance"]["scenario_sha256"]) == [BASE]
    # A rerun resumes: every chunk verified, the same table.
    before = (out / "fleet_study.csv").read_text("utf-8")
    assert (
        main(["study", "fleet", "--out", str(out), "--episodes", "3", "--n", "2,30", "--quiet"])
        == 0
    )
    assert (out / "fleet_study.csv").read_text("utf-8") == before


def test_each_run_is_the_episode_of_its_seed() -> None:
    """A run's seed is its fleet.start_seed: the chunk row equals that episode run alone."""
    spec = study_spec(episodes=2, sizes=(3,))
    cols = run_chunk(spec, 0)
    assert list(cols["status"]) == ["ok", "ok"]
    seed = int(cols["seed"][1])
    alone = parse_spec(
        {"sweep": {"base": BASE, "set": [f"sim.t_final={horizon(0.5)!r}", "fleet.n=3"]},
         "grid": {"fleet.start_seed": {"values": [seed]}}}
    )  # fmt: skip
    one = run_chunk(alone, 0)
    for name in ("time_to_spacing", "min_distance", "collisions", "filter_activity"):
        np.testing.assert_array_equal(one[name][0], cols[name][1])
    # ... and `--replay` gives the `ringnav run` command of that episode.
    command = replay_command(spec, {"fleet.n": float(cols["fleet.n"][1])}, seed)
    assert f"--set fleet.n=3 --set fleet.start_seed={seed} " in command


def test_the_base_is_fleet_splay_with_a_smaller_eps_and_a_faster_barrier() -> None:
    study, splay = load_scenario(BASE), load_scenario("fleet-splay")
    differ = {
        k for k in set(study.values) | set(splay.values)
        if k.split(".")[0] != "scenario" and study.values.get(k) != splay.values.get(k)
    }  # fmt: skip
    assert differ == {"reference.eps", "fleet.barrier_rate"}
    assert study.get("reference.eps") < splay.get("reference.eps")
    assert study.get("fleet.barrier_rate") > splay.get("fleet.barrier_rate")


def _variant(tmp_path: Path, text: str) -> str:
    path = tmp_path / "variant.toml"
    path.write_text(f'[scenario]\nbase = "{BASE}"\n{text}', encoding="utf-8")
    return str(path)


def _time_to_spacing(base: str, n: int, episodes: int) -> np.ndarray:
    cols = run_chunk(study_spec(episodes=episodes, sizes=(n,), base=base), 0)
    assert not np.any(cols["collisions"])
    return np.asarray(cols["time_to_spacing"], dtype=np.float64)


def test_far_starts_reach_the_ring_in_time_with_the_study_eps(tmp_path: Path) -> None:
    """The study's first 8 episodes of 5 robots all space within 3 laps; with fleet-splay's
    eps = 0.8 the approach from the far starts is slower and some do not."""
    laps = LAPS * 2.0 * math.pi / 0.5
    assert np.all(_time_to_spacing(BASE, 5, 8) <= laps)
    slow = _time_to_spacing(_variant(tmp_path, "[reference]\neps = 0.8\n"), 5, 8)
    assert not np.all(slow <= laps)


def test_a_crowded_ring_needs_the_study_barrier_rate(tmp_path: Path) -> None:
    """20 robots on the 2 m ring: with the study's barrier rate the first 4 episodes space
    within 3 laps; with fleet-splay's 3 1/s the filter lets no robot close in fast enough
    and none does."""
    laps = LAPS * 2.0 * math.pi / 0.5
    assert np.all(_time_to_spacing(BASE, 20, 4) <= laps)
    jam = _time_to_spacing(_variant(tmp_path, "[fleet]\nbarrier_rate = 3.0\n"), 20, 4)
    assert not np.any(jam <= laps)


def test_summary_counts() -> None:
    table = pa.table(
        {
            "fleet.n": [2.0, 2.0, 2.0, 5.0],
            "status": ["ok", "ok", "diverged", "ok"],
            "collisions": [0.0, 2.0, 0.0, 0.0],
            "time_to_spacing": [10.0, 40.0, float("nan"), float("nan")],
            "min_distance": [0.5, 0.2, float("nan"), 0.6],
        }
    )
    s = summarize(table, (2, 5), episodes=3, mu=0.5)  # 3 laps: 37.7 s
    assert s["episodes_run"] == [3, 1]
    assert s["diverged"] == [1, 0]
    assert s["collisions"] == [2, 0]
    assert s["episodes_with_collision"] == [1, 0]
    assert s["spacing_within_3_laps"] == [0.5, 0.0]  # 10 s yes, 40 s no (of the 2 ok)
    assert s["median_time_to_spacing"][0] == 25.0
    assert math.isnan(s["median_time_to_spacing"][1])
    assert s["min_min_distance"] == [0.2, 0.6]


def test_bad_input_is_one_line() -> None:
    with pytest.raises(ConfigError, match="--episodes"):
        study_spec(episodes=0)
    with pytest.raises(ConfigError, match="--base"):
        study_spec(base="fig2")
    spec = parse_spec(
        {"sweep": {"base": "fleet-splay"}, "grid": {"controller.k1": {"values": [1.0]}}}
    )
    with pytest.raises(ConfigError, match=r"controller\.k1"):
        spec.check(spec.scenario())


def test_bad_sizes_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["study", "fleet", "--out", str(tmp_path / "x"), "--n", "2,zero"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "--n" in err[0]
