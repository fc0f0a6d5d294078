"""Bounded fleet sweeps (each run one episode of the fleet kernel), refused in one line
before anything runs; and lane schedules of one length varied as a whole."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import pytest

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.sweep.chunks import run_chunk
from ringnav.sweep.spec import load_spec, parse_spec, schedule_literal


def _fleet_spec(sets: list[str], grid: str = '"fleet.n" = {values = [2, 5]}', **sweep: int) -> str:
    extra = "".join(f"{k} = {v}\n" for k, v in sweep.items())
    quoted = ", ".join(f'"{s}"' for s in sets)
    return f'[sweep]\nbase = "fleet-study"\nset = [{quoted}]\n{extra}[grid]\n{grid}\n'


def _refused(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str) -> str:
    spec = tmp_path / "spec.toml"
    spec.write_text(text)
    tracemalloc.start()
    try:
        assert main(["sweep", str(spec), "--out", str(tmp_path / "o")]) == 2
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 64 * 2**20
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert not (tmp_path / "o").exists()
    return err[0]


def test_a_huge_t_final_is_refused_as_on_fig2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    line = _refused(tmp_path, capsys, _fleet_spec(["sim.t_final=1e9"]))
    assert line.startswith("ringnav: error: sim.t_final: asks for 1e+11 RK4 steps")
    assert "RINGNAV_MAX_STEPS" in line


def test_the_largest_fleet_counts_n_squared(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("RINGNAV_MAX_STEPS", "1e6")
    # 6000 steps (60 s at 0.01 s) pass alone; x 20^2 robot pairs they do not
    line = _refused(tmp_path, capsys, _fleet_spec([], '"fleet.n" = {values = [2, 20]}'))
    assert line.startswith("ringnav: error: fleet.n: = 20 robots: 6000 RK4 steps x 20^2")
    assert "RINGNAV_MAX_STEPS" in line


def test_a_slow_reference_with_admission_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    line = _refused(tmp_path, capsys, _fleet_spec(["fleet.hold_gap=1", "reference.mu=1e-7"]))
    assert line.startswith("ringnav: error: reference.mu: = 1e-07 rad/s: admission predicts")
    assert "RINGNAV_MAX_STEPS" in line


def test_a_huge_hold_gap_is_bounded_by_the_starts() -> None:
    # held where they start (at most 4 m off the 2 m ring): steps of 0.03 s
    spec = parse_spec(
        {"sweep": {"base": "fleet-study", "set": ["fleet.hold_gap=1e9"]},
         "grid": {"fleet.n": {"values": [2, 5]}}}
    )  # fmt: skip
    spec.check(spec.scenario())


def test_a_chunk_of_episodes_is_bounded(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("RINGNAV_MAX_MEMORY", "1MiB")
    text = _fleet_spec(["disturbance.kind=random", "disturbance.hold=0.01"], chunk_size=500)
    text += "[random]\nn = 1000\n"
    line = _refused(tmp_path, capsys, text)
    assert line.startswith("ringnav: error: sweep.chunk_size: the 500 episodes of a chunk (5 ")
    assert "RINGNAV_MAX_MEMORY" in line


def test_sizes_that_do_not_fit_are_left_to_each_run() -> None:
    # 10^6 robots do not fit the 2 m ring: each such run is refused when it is built
    # (invalid, with the reason), so the sweep is counted with the most that fit (31).
    spec = parse_spec(
        {"sweep": {"base": "fleet-study"}, "grid": {"fleet.n": {"values": [2, 1000000]}}}
    )
    spec.check(spec.scenario())


def test_lane_schedules_of_one_length_are_one_value_each(tmp_path: Path) -> None:
    spec_file = tmp_path / "lanes.toml"
    spec_file.write_text(
        '[sweep]\nbase = "lane-change"\nset = ["sim.t_final=1.2", "sim.dt=0.01"]\n'
        '[grid]\n"maneuver.lanes" = {values = [[[0.3, 1.7]], [[0.5, 2.4]]]}\n'
        '[random]\nn = 2\n"maneuver.lane_change_time" = {dist = "choice", values = [0.3]}\n'
    )
    spec = load_spec(spec_file)
    spec.check(spec.scenario())
    cols, _ = spec.rows(0, spec.size)
    assert cols["maneuver.lanes"].shape == (4,)
    assert list(cols["maneuver.lanes"]) == [((0.3, 1.7),)] * 2 + [((0.5, 2.4),)] * 2
    out = run_chunk(spec, 0, backend="python")
    assert list(out["status"]) == ["ok"] * 4
    assert (
        list(out["maneuver.lanes"])
        == [schedule_literal([(0.3, 1.7)])] * 2 + [schedule_literal([(0.5, 2.4)])] * 2
    )


def test_drawn_schedules_of_one_length_stay_schedules() -> None:
    spec = parse_spec(
        {"sweep": {"base": "lane-change", "set": ["sim.t_final=1.2", "sim.dt=0.01"]},
         "random": {"n": 3, "maneuver.lanes": {"dist": "choice",
                                               "values": [[[0.3, 1.7]], [[0.5, 2.4]]]}}}
    )  # fmt: skip
    cols, _ = spec.rows(0, 3)
    assert cols["maneuver.lanes"].shape == (3,)
    assert all(v in (((0.3, 1.7),), ((0.5, 2.4),)) for v in cols["maneuver.lanes"])
    bad = parse_spec(
        {"sweep": {"base": "fleet-study"}, "grid": {"robot.x0": {"values": [0.0, 1.0]}}}
    )
    with pytest.raises(ConfigError, match="cannot vary in a sweep of fleets"):
        bad.check(bad.scenario())
