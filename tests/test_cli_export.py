"""``ringnav run --bag/--animate`` and ``ringnav animate``: outputs, and one-line errors."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from PIL import Image

from ringnav.cli import main

SHORT = ["--set", "sim.t_final=0.5", "--no-figures", "--quiet"]


def test_run_writes_bag_and_animation(tmp_path: Path) -> None:
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import Reader

    out, bag = tmp_path / "run", tmp_path / "run" / "bag"
    code = main(["run", "fig2", "--out", str(out), *SHORT, "--bag", str(bag), "--animate"])
    assert code == 0
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/cmd_vel"] == 51  # 0.5 s at the default 100 Hz
    with Image.open(out / "animation.gif") as im:
        assert im.n_frames == 10  # 0.5 s at 20 fps
    # the same command again replaces the bag
    assert main(["run", "fig2", "--out", str(out), *SHORT, "--bag", str(bag)]) == 0


def test_bag_rate_zero_publishes_every_sample(tmp_path: Path) -> None:
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import Reader

    bag = tmp_path / "bag"
    args = ["run", "fig2", "--out", str(tmp_path), *SHORT, "--bag", str(bag), "--bag-rate", "0"]
    assert main(args) == 0
    with Reader(bag) as reader:
        assert {c.topic: c.msgcount for c in reader.connections}["/odom"] == 501


def test_missing_extra_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "rosbags", None)
    out = tmp_path / "run"
    code = main(["run", "fig2", "--out", str(out), *SHORT, "--bag", str(tmp_path / "bag")])
    assert code == 3  # a missing extra, not bad input
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "pip install 'ringnav[ros]'" in err[0]
    assert not out.exists()  # refused before simulating


def test_bad_bag_flags_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("rosbags")
    out = tmp_path / "run"
    args = ["run", "fig2", "--out", str(out), *SHORT, "--bag", str(tmp_path / "b")]
    assert main([*args, "--bag-rate", "-3"]) == 2
    assert "rate" in capsys.readouterr().err
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    args = ["run", "fig2", "--out", str(out), *SHORT, "--bag", str(tmp_path / "mine")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "not a bag folder" in err[0]
    assert not out.exists()  # refused before simulating
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep"


def test_animate_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "fig2", "--out", str(tmp_path), *SHORT]) == 0
    gif = tmp_path / "movie.gif"
    assert main(["animate", str(tmp_path), "--out", str(gif), "--max-frames", "6"]) == 0
    assert "6 frames" in capsys.readouterr().out
    with Image.open(gif) as im:
        assert im.n_frames == 6
    assert main(["animate", str(tmp_path / "missing")]) == 2
    assert "timeseries.csv" in capsys.readouterr().err
    assert main(["animate", str(tmp_path), "--fps", "0"]) == 2
