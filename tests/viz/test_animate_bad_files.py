"""``ringnav animate`` on a folder with a bad or truncated timeseries.csv: one line, exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from ringnav.cli import main
from ringnav.drivers.runner import read_timeseries, run, write_outputs
from ringnav.scenarios.loader import load_scenario


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("good")
    write_outputs(run(load_scenario("fig2", ["sim.t_final=0.5"])), out, figures=False)
    return out


def _truncated(text: str) -> str:
    return text[: len(text) // 2 + 7]  # cut inside a row


def _garbage_cell(text: str) -> str:
    lines = text.splitlines()
    lines[5] = lines[5].replace(",", ",abc,", 1).replace(",abc,", ",abc", 1)
    return "\n".join(lines) + "\n"


CORRUPTIONS = {
    "truncated": lambda text: _truncated(text).encode(),
    "empty": lambda text: b"",
    "header only": lambda text: text.splitlines()[0].encode() + b"\n",
    "not a number": lambda text: _garbage_cell(text).encode(),
    "not utf-8": lambda text: b"\xff\xfe" + text.encode(),
    "no x column": lambda text: text.replace("t,x,", "t,q,", 1).encode(),
    "duplicate column": lambda text: text.replace("t,x,y,", "t,x,x,", 1).encode(),
    "binary": lambda text: bytes(range(256)) * 4,
}


@pytest.mark.parametrize("kind", list(CORRUPTIONS))
def test_a_bad_timeseries_is_one_line_naming_the_file(
    kind: str, good: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "run"
    bad.mkdir()
    text = (good / "timeseries.csv").read_text("utf-8")
    (bad / "timeseries.csv").write_bytes(CORRUPTIONS[kind](text))
    (bad / "scenario.json").write_bytes((good / "scenario.json").read_bytes())
    assert main(["animate", str(bad), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("ringnav: error: timeseries: "), err
    assert str(bad / "timeseries.csv") in err[0]
    assert not (bad / "animation.gif").exists()


def test_a_bad_scenario_json_is_one_line(
    good: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "run"
    bad.mkdir()
    (bad / "timeseries.csv").write_bytes((good / "timeseries.csv").read_bytes())
    (bad / "scenario.json").write_text('{"reference.cx": ', "utf-8")
    assert main(["animate", str(bad), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert str(bad / "scenario.json") in err[0]


def test_a_good_timeseries_still_reads_exactly(good: Path) -> None:
    cols = read_timeseries(good / "timeseries.csv", require=("t", "x"))
    assert cols["t"].size == 501
    assert cols["t"][0] == 0.0
