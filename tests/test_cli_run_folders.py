"""Run folders of both kinds: a fleet run is locked while it computes, a bag and a GIF while
they are written, and a run never leaves the other kind's files beside its own."""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path

import pytest

import ringnav.fleet
from ringnav.cli import main
from ringnav.io.outdir import LOCK_NAME

FLEET = ["run", "fleet-splay", "--set", "sim.t_final=0.2", "--no-figures", "--quiet"]
SINGLE = ["run", "fig2", "--set", "sim.t_final=0.2", "--no-figures", "--quiet"]
Writer = Callable[[Path], AbstractContextManager[None]]


def _never(*args: object, **kwargs: object) -> None:
    raise AssertionError("computed while another process held the folder")


def _files(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir() if p.name != LOCK_NAME}


def test_a_second_fleet_run_into_a_folder_being_written_is_refused_before_computing(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    other_writer: Writer,
) -> None:
    out = tmp_path / "fleet"
    monkeypatch.setattr(ringnav.fleet, "simulate_fleet", _never)
    with other_writer(out):
        assert main([*FLEET, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"ringnav: error: --out: {out} is being written by another ringnav process; "
        "wait for it to finish or choose another folder\n"
    )
    assert not out.exists()  # made by the other process, which leaves no empty folder


def test_a_bag_being_written_is_refused_to_a_second_writer(tmp_path: Path) -> None:
    pytest.importorskip("rosbags")
    fcntl = pytest.importorskip("fcntl")
    from ringnav.core.errors import ConfigError
    from ringnav.io.bag import write_bag

    bag = tmp_path / "bags" / "run1"
    bag.parent.mkdir()
    signals = {"t": [0.0, 0.1, 0.2], "x": [0.0, 1.0, 2.0], "y": [0.0] * 3, "theta": [0.0] * 3}
    with open(bag.parent / f".run1{LOCK_NAME}", "a") as fh:
        # another open file holding the bag's lock, as a second ringnav process would
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(ConfigError, match="being written by another ringnav process"):
            write_bag(signals, bag)
        write_bag(signals, tmp_path / "bags" / "run2")  # another bag in the same folder: free
    assert not bag.exists()
    write_bag(signals, bag)  # free again
    assert (bag / "metadata.yaml").is_file()


def test_animating_a_folder_being_written_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], other_writer: Writer
) -> None:
    out = tmp_path / "run"
    assert main([*SINGLE, "--out", str(out)]) == 0
    with other_writer(out):
        assert main(["animate", str(out), "--max-frames", "2", "--quiet"]) == 2
    assert "is being written by another ringnav process" in capsys.readouterr().err
    assert not (out / "animation.gif").exists()


@pytest.mark.parametrize(
    ("first", "second", "gone", "kept"),
    [
        (FLEET, SINGLE, {"fleet.csv", "robot_0.csv", "robot_0.units.json"}, {"timeseries.csv"}),
        (SINGLE, FLEET, {"timeseries.csv", "timeseries.units.json"}, {"fleet.csv"}),
    ],
    ids=["single-into-fleet", "fleet-into-single"],
)
def test_a_run_clears_the_other_kinds_files_from_its_folder(
    tmp_path: Path, first: list[str], second: list[str], gone: set[str], kept: set[str]
) -> None:
    out = tmp_path / "run"
    assert main([*first, "--out", str(out)]) == 0
    (out / "notes.txt").write_text("mine")  # not a run's: left alone
    (out / "robot_notes.csv").write_text("mine")  # robot_<i> are numbered: left alone
    assert gone <= _files(out)
    assert main([*second, "--out", str(out)]) == 0
    files = _files(out)
    assert not gone & files
    assert kept <= files
    assert {"notes.txt", "robot_notes.csv", "metrics.json", "scenario.json"} <= files
