"""Output targets are checked before computing; I/O faults and Ctrl-C are one line, no debris."""

from __future__ import annotations

import os
from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path

import pytest

import ringnav.dispatch
import ringnav.drivers.runner
from ringnav.cli import main
from ringnav.io.outdir import LOCK_NAME

SHORT = ["--set", "sim.t_final=0.2"]
IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def _bad_targets(tmp_path: Path) -> list[Path]:
    f = tmp_path / "a-file"
    f.write_text("keep me")
    targets = [f, f / "under-a-file"]
    if Path("/dev/null").exists():
        targets.append(Path("/dev/null"))
    if not IS_ROOT:  # root writes into a 0o555 folder anyway
        ro = tmp_path / "read-only"
        ro.mkdir()
        ro.chmod(0o555)
        targets.append(ro)
    return targets


def _never(*a: object, **k: object) -> None:
    raise AssertionError("computed before the output target was checked")


COMMANDS = {
    "run": (["run", "fig2", *SHORT], "ringnav.drivers.runner.run"),
    "reproduce": (["reproduce", *SHORT], "ringnav.reports.reproduce.reproduce"),
    "benchmark": (["benchmark"], "ringnav.benchmark.benchmark"),
    "study": (["study", "gains", "--quick"], "ringnav.studies.gains.run_study"),
    "sweep": (["sweep", "SPEC"], "ringnav.sweep.execute._run_locked"),
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_bad_out_is_refused_before_computing(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    command: str,
) -> None:
    argv, target = COMMANDS[command]
    if command == "sweep":
        pytest.importorskip("pyarrow")
        spec = tmp_path / "spec.toml"
        spec.write_text(
            '[sweep]\nbase = "fig2"\nset = ["sim.t_final=0.2"]\n'
            '[grid]\n"robot.x0" = {values = [1.0]}\n'
        )
        argv = ["sweep", str(spec)]
    monkeypatch.setattr(target, _never)
    try:
        for out in _bad_targets(tmp_path):
            assert main([*argv, "--out", str(out), "--quiet"]) == 2
            line = _one_line(capsys)
            assert line.startswith(f"ringnav: error: --out: {out} "), line
    finally:
        if (tmp_path / "read-only").exists():
            (tmp_path / "read-only").chmod(0o755)
    assert (tmp_path / "a-file").read_text() == "keep me"


def test_bad_bag_target_is_refused_before_simulating(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("rosbags")
    monkeypatch.setattr(ringnav.dispatch, "simulate", _never)
    f = tmp_path / "a-file"
    f.write_text("x")
    for bag in (f, f / "bag", Path("/dev/null")):
        argv = ["run", "fig2", *SHORT, "--out", str(tmp_path / "o"), "--bag", str(bag)]
        assert main(argv) == 2
        assert "bag" in _one_line(capsys).split(":")[2]
    assert not (tmp_path / "o").exists()


def test_rerun_into_a_folder_leaves_nothing_stale(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    out.mkdir()
    stale = ("events.csv", "events.units.json", "timeseries.parquet", "old-panel.png")
    for name in (*stale, "animation.gif"):
        (out / name).write_text("from an earlier run")
    (out / "mine.txt").write_text("not a run file")
    assert main(["run", "fig2", *SHORT, "--out", str(out), "--no-figures", "--quiet"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        LOCK_NAME,
        "metrics.json",
        "mine.txt",
        "scenario.json",
        "timeseries.csv",
        "timeseries.units.json",
    ]


@pytest.mark.parametrize(
    ("fault", "code", "says"),
    [
        (KeyboardInterrupt(), 130, "ringnav: interrupted"),
        (OSError(28, "No space left on device", "DISK"), 2, "No space left on device"),
    ],
)
def test_fault_while_writing_leaves_the_old_outputs_and_no_debris(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    fault: BaseException,
    code: int,
    says: str,
) -> None:
    out = tmp_path / "run"
    assert main(["run", "fig2", *SHORT, "--out", str(out), "--no-figures", "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real = ringnav.drivers.runner.write_timeseries

    def failing(traj: object, path: Path) -> None:
        real(traj, path)  # type: ignore[arg-type]
        path.write_text("half a file")
        raise fault

    monkeypatch.setattr(ringnav.drivers.runner, "write_timeseries", failing)
    argv = ["run", "fig2", "--set", "sim.t_final=0.3", "--out", str(out), "--quiet"]
    assert main(argv) == code
    line = _one_line(capsys)
    assert says in line
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after == before


def test_a_second_writer_into_a_run_folder_is_refused_before_simulating(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    other_writer: Callable[[Path], AbstractContextManager[None]],
) -> None:
    out = tmp_path / "run"
    monkeypatch.setattr(ringnav.dispatch, "simulate", _never)
    with other_writer(out):
        assert main(["run", "fig2", *SHORT, "--out", str(out), "--quiet"]) == 2
        line = _one_line(capsys)
    assert line == (
        f"ringnav: error: --out: {out} is being written by another ringnav process; "
        "wait for it to finish or choose another folder"
    )
