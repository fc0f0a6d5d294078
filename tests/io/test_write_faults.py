"""A full disk or an I/O fault in any writer: one OSError naming the file, nothing half-written.

Every writer is run twice into the same place: once whole, then under a fault. The
fault must raise an :class:`OSError` whose file name is the public path (never a
temporary or staging name), leave no temporary file, and leave the first outputs
byte for byte as they were. ``write_limit`` (tests/conftest.py) makes a real native
write fail (``EFBIG`` under ``RLIMIT_FSIZE``, as ``ENOSPC`` on a full disk); an ``EIO``
is a write call replaced by one that raises.
"""

from __future__ import annotations

import errno
import os
import shutil
from collections.abc import Callable
from contextlib import AbstractContextManager
from fnmatch import fnmatch
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.drivers.fleet_run import run_fleet, write_fleet_outputs, write_fleet_run_bag
from ringnav.drivers.runner import run, write_outputs
from ringnav.io.outdir import LOCK_NAME, describe_os_error
from ringnav.io.results import FleetResult, RunResult
from ringnav.scenarios.loader import load_scenario
from ringnav.viz.frames import AnimationOptions

Limit = Callable[[int], AbstractContextManager[None]]
#: A short GIF: the fault, not the drawing, is under test.
FRAMES = AnimationOptions(max_frames=4)


@pytest.fixture(scope="module")
def single() -> RunResult:
    return run(load_scenario("fig2", ["sim.t_final=0.2"]))


@pytest.fixture(scope="module")
def tiny() -> RunResult:
    """A run whose CSV and JSON files are small: its figures are the first large files."""
    return run(load_scenario("fig2", ["sim.t_final=0.02"]))


@pytest.fixture(scope="module")
def fleet() -> FleetResult:
    return run_fleet(load_scenario("fleet-splay", ["sim.t_final=0.5"]))


@pytest.fixture(scope="module")
def tiny_fleet() -> FleetResult:
    return run_fleet(load_scenario("fleet-splay", ["sim.t_final=0.05"]))


def snapshot(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` (lock files aside) and its bytes."""
    return {
        str(p.relative_to(root)): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file() and not p.name.endswith(LOCK_NAME)
    }


def debris(root: Path) -> list[str]:
    """Hidden files or folders under ``root`` other than lock files: temporaries left behind."""
    return sorted(
        str(p.relative_to(root))
        for p in root.rglob(".*")
        if not (p.is_file() and p.name.endswith(LOCK_NAME))
    )


#: name -> (the write into a folder, the pattern of the public path a fault names, the
#: file size limit in bytes under which it fails).
Case = tuple[Callable[[Path, Any], object], str, int]


def _bag(root: Path, r: Any) -> object:
    pytest.importorskip("rosbags")
    from ringnav.io.bag import write_run_bag

    return write_run_bag(r["single"], root / "bag")


def _fleet_bag(root: Path, r: Any) -> object:
    pytest.importorskip("rosbags")
    return write_fleet_run_bag(r["fleet"], root / "bag")


def _parquet(root: Path, r: Any) -> object:
    pytest.importorskip("pyarrow")
    return write_outputs(r["single"], root / "run", figures=False, formats=("parquet",))


def _run_gif(root: Path, r: Any) -> object:
    from ringnav.viz.animate import animate_run

    return animate_run(r["single"], root / "run" / "animation.gif", FRAMES)


def _fleet_gif(root: Path, r: Any) -> object:
    from ringnav.viz.fleet_animate import animate_fleet

    return animate_fleet(r["fleet"], root / "run" / "animation.gif", FRAMES)


def _study_table(root: Path, r: Any) -> object:
    from ringnav.studies.tables import write_csv

    (root / "study").mkdir(exist_ok=True)
    return write_csv(root / "study" / "runs.csv", {"x": np.linspace(0.0, 1.0, 1000)})


CASES: dict[str, Case] = {
    "timeseries.csv": (
        lambda root, r: write_outputs(r["single"], root / "run", figures=False),
        "run/timeseries.csv", 8 << 10,
    ),
    "timeseries.parquet": (_parquet, "run/timeseries.parquet", 8 << 10),
    "run figures": (lambda root, r: write_outputs(r["tiny"], root / "run"), "run/*.png", 24 << 10),
    # (earlier outputs without figures: drawing the seven PNGs twice is the slow part)
    "fleet CSVs": (
        lambda root, r: write_fleet_outputs(r["fleet"], root / "run", figures=False),
        "run/robot_0.csv", 8 << 10,
    ),
    "fleet figures": (
        lambda root, r: write_fleet_outputs(r["tiny_fleet"], root / "run"),
        "run/fleet.png", 32 << 10,
    ),
    "run GIF": (_run_gif, "run/animation.gif", 8 << 10),
    "fleet GIF": (_fleet_gif, "run/animation.gif", 8 << 10),
    "run bag": (_bag, "bag*", 8 << 10),
    "fleet bag": (_fleet_bag, "bag*", 8 << 10),
    "study table": (_study_table, "study/runs.csv", 4 << 10),
}  # fmt: skip


@pytest.fixture
def results(
    single: RunResult, tiny: RunResult, fleet: FleetResult, tiny_fleet: FleetResult
) -> dict[str, Any]:
    return {"single": single, "tiny": tiny, "fleet": fleet, "tiny_fleet": tiny_fleet}


def _warm_up() -> None:
    """Import what the writers import lazily, so no first-use cache is written under the limit."""
    import matplotlib.font_manager  # noqa: F401
    from PIL import GifImagePlugin  # noqa: F401


@pytest.mark.parametrize("case", list(CASES))
def test_a_full_disk_names_the_file_and_leaves_the_earlier_outputs_whole(
    case: str, tmp_path: Path, results: dict[str, Any], write_limit: Limit
) -> None:
    write, pattern, nbytes = CASES[case]
    if case == "run figures":
        write_outputs(results["tiny"], tmp_path / "run", figures=False)
    else:
        write(tmp_path, results)  # the earlier outputs
    before = snapshot(tmp_path)
    _warm_up()
    with pytest.raises(OSError, match="File too large") as info, write_limit(nbytes):
        write(tmp_path, results)
    err = info.value
    assert err.errno == errno.EFBIG
    assert fnmatch(str(err.filename), str(tmp_path / pattern)), err.filename
    assert describe_os_error(err) == f"{err.filename}: {os.strerror(errno.EFBIG)}"
    assert debris(tmp_path) == []
    assert snapshot(tmp_path) == before


def _eio(*args: object, **kwargs: object) -> None:
    raise OSError(errno.EIO, os.strerror(errno.EIO))


def _fail_pil_save(monkeypatch: pytest.MonkeyPatch) -> None:
    from PIL import Image

    monkeypatch.setattr(Image.Image, "save", _eio)


def _fail_bag_write(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import Writer

    monkeypatch.setattr(Writer, "write", _eio)


def _fail_parquet_write(monkeypatch: pytest.MonkeyPatch) -> None:
    pq = pytest.importorskip("pyarrow.parquet")
    monkeypatch.setattr(pq, "write_table", _eio)


#: name -> (the case above, the write call that reports EIO, the path it names).
EIO_CASES: dict[str, tuple[str, Callable[[pytest.MonkeyPatch], None], str]] = {
    "timeseries.csv": (
        "timeseries.csv", lambda mp: mp.setattr(np, "savetxt", _eio), "run/timeseries.csv"
    ),
    "timeseries.parquet": ("timeseries.parquet", _fail_parquet_write, "run/timeseries.parquet"),
    "fleet CSVs": ("fleet CSVs", lambda mp: mp.setattr(np, "savetxt", _eio), "run/fleet.csv"),
    "GIF": ("fleet GIF", _fail_pil_save, "run/animation.gif"),
    "bag": ("fleet bag", _fail_bag_write, "bag"),
}  # fmt: skip


@pytest.mark.parametrize("name", list(EIO_CASES))
def test_an_io_fault_names_the_file_and_leaves_the_earlier_outputs_whole(
    name: str, tmp_path: Path, results: dict[str, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    case, fail, pattern = EIO_CASES[name]
    write = CASES[case][0]
    write(tmp_path, results)
    before = snapshot(tmp_path)
    fail(monkeypatch)
    with pytest.raises(OSError, match="Input/output error") as info:
        write(tmp_path, results)
    assert info.value.errno == errno.EIO
    assert fnmatch(str(info.value.filename), str(tmp_path / pattern)), info.value.filename
    assert debris(tmp_path) == []
    assert snapshot(tmp_path) == before


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert "Traceback" not in err
    return err.strip()


def test_cli_full_disk_in_a_run_is_one_line_and_exit_2(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    write_limit: Limit,
) -> None:
    import ringnav.drivers.runner

    out = tmp_path / "run"
    real = ringnav.drivers.runner.write_outputs

    def limited(*args: Any, **kwargs: Any) -> Any:
        with write_limit(8 << 10):  # only the writing: the run itself may fill caches
            return real(*args, **kwargs)

    monkeypatch.setattr(ringnav.drivers.runner, "write_outputs", limited)
    argv = ["run", "fig2", "--set", "sim.t_final=0.2", "--out", str(out), "--no-figures"]
    assert main([*argv, "--quiet"]) == 2
    assert _one_line(capsys) == f"ringnav: error: {out}/timeseries.csv: File too large"
    assert not out.exists()  # created for the run, and nothing in it was kept


def test_cli_io_fault_in_a_fleet_run_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "fleet"
    argv = ["run", "fleet-splay", "--set", "sim.t_final=0.2", "--out", str(out), "--quiet"]
    assert main([*argv, "--no-figures"]) == 0
    before = snapshot(out)
    monkeypatch.setattr(np, "savetxt", _eio)
    assert main([*argv, "--animate"]) == 2
    assert _one_line(capsys) == f"ringnav: error: {out}/fleet.csv: Input/output error"
    assert snapshot(out) == before
    assert debris(out) == []


def test_the_name_of_a_temporary_file_is_never_shown(tmp_path: Path) -> None:
    from ringnav.io.outdir import atomic_path, staged

    table = tmp_path / "table.csv"
    with pytest.raises(OSError, match="No space") as info, atomic_path(table) as tmp:
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp))
    assert info.value.filename == str(tmp_path / "table.csv")
    with pytest.raises(OSError, match="Input/output") as info, staged(tmp_path / "run") as stage:
        raise OSError(errno.EIO, "Input/output error", str(stage / "robot_3.csv"))
    assert info.value.filename == str(tmp_path / "run" / "robot_3.csv")
    elsewhere = str(tmp_path / "elsewhere.csv")
    with pytest.raises(OSError, match="Input/output") as info, staged(tmp_path / "run"):
        raise OSError(errno.EIO, "Input/output error", elsewhere)
    assert info.value.filename == elsewhere  # a file of its own name keeps it
    shutil.rmtree(tmp_path / "run", ignore_errors=True)
