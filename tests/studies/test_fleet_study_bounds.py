"""The fleet study is bounded like any sweep: refused in one line before anything runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.studies.fleet import study_spec


def _refused(capsys: pytest.CaptureFixture[str], tmp_path: Path, *args: str) -> str:
    out = tmp_path / "study"
    assert main(["study", "fleet", "--out", str(out), "--quiet", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert not (out / "sweep" / "results.parquet").exists()
    return err[0]


def test_a_size_given_twice_is_refused(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    # refused, not deduplicated: "2,2" is more likely a typo of "2,20" than a wish
    line = _refused(capsys, tmp_path, "--n", "2,5,2", "--episodes", "3")
    assert line == (
        "ringnav: error: --n: lists fleet size 2 more than once (2,5,2); give each size once"
    )
    assert study_spec(episodes=3, sizes=(2, 5)).size == 6  # each episode counted once


def test_a_slow_reference_makes_episodes_too_long(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    base = tmp_path / "slow.toml"
    base.write_text('[scenario]\nbase = "fleet-study"\n[reference]\nmu = 1e-6\n')
    line = _refused(capsys, tmp_path, "--base", str(base), "--n", "2", "--episodes", "3")
    assert line.startswith(
        "ringnav: error: reference.mu: = 1e-06 rad/s makes each episode 3 laps + 1 s = "
        "1.88e+07 s long (sim.t_final): asks for 1.88e+09 RK4 steps"
    )
    assert "RINGNAV_MAX_STEPS" in line


def test_a_reference_too_slow_to_count_is_one_line(tmp_path: Path) -> None:
    base = tmp_path / "frozen.toml"
    base.write_text('[scenario]\nbase = "fleet-study"\n[reference]\nmu = 1e-320\n')
    with pytest.raises(ConfigError, match=r"^reference\.mu: asks for inf steps"):
        study_spec(base=str(base), sizes=(2,), episodes=1)


def test_the_episodes_are_counted_in_total(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    monkeypatch.setenv("RINGNAV_MAX_RUNS", "100")
    line = _refused(capsys, tmp_path, "--n", "2,5", "--episodes", "60")
    assert line.startswith("ringnav: error: --episodes: x 2 sizes: the sweep has 120 runs")
    assert "RINGNAV_MAX_RUNS" in line


def test_each_episode_counts_its_robots_squared(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    monkeypatch.setenv("RINGNAV_MAX_STEPS", "1e6")
    study_spec(episodes=3, sizes=(2, 5))  # 3900 steps x 25
    line = _refused(capsys, tmp_path, "--n", "2,20", "--episodes", "3")
    assert line.startswith(
        "ringnav: error: --n: 2,20: its largest fleet that fits the ring, fleet.n 20 robots: "
        "3900 RK4 steps x 20^2"
    )
