"""Output folders: checked before computing, locked against a second writer, filled atomically."""

from __future__ import annotations

import os
from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path

import pytest

from ringnav.core.errors import ConfigError
from ringnav.io.outdir import (
    LOCK_NAME,
    atomic_path,
    check_out_dir,
    describe_os_error,
    locked,
    staged,
)

IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def _hidden(folder: Path) -> list[str]:
    return sorted(
        p.name for p in folder.iterdir() if p.name.startswith(".") and p.name != LOCK_NAME
    )


def test_a_new_folder_under_a_writable_one_passes_and_nothing_is_created(tmp_path: Path) -> None:
    check_out_dir(tmp_path / "a" / "b")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("make", ["file", "under-file"])
def test_a_file_is_not_a_folder(tmp_path: Path, make: str) -> None:
    f = tmp_path / "f"
    f.write_text("x")
    target = f if make == "file" else f / "sub"
    with pytest.raises(ConfigError, match=r"^--out: .*is a file, not a folder"):
        check_out_dir(target)


@pytest.mark.skipif(not Path("/dev/null").exists(), reason="no /dev/null")
def test_a_device_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"^--bag: /dev/null is a device"):
        check_out_dir(Path("/dev/null"), field="--bag")


@pytest.mark.skipif(IS_ROOT, reason="root writes into a 0o555 folder anyway")
def test_a_read_only_folder_is_refused(tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        for target in (ro, ro / "new"):
            with pytest.raises(ConfigError, match=r"^--out: .*not writable"):
                check_out_dir(target)
    finally:
        ro.chmod(0o755)


def test_staged_publishes_and_removes_what_an_earlier_run_owned(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    for name in ("events.csv", "stale.png", "timeseries.csv", "animation.gif", "notes.txt"):
        (out / name).write_text("old")
    with staged(out) as stage:
        (stage / "timeseries.csv").write_text("new")
        (stage / "figure.png").write_text("new")
    names = sorted(p.name for p in out.iterdir())
    assert names == ["figure.png", "notes.txt", "timeseries.csv"]
    assert (out / "timeseries.csv").read_text() == "new"
    assert _hidden(out) == []


@pytest.mark.parametrize("exc", [KeyboardInterrupt, OSError])
def test_staged_leaves_the_folder_unchanged_on_error(tmp_path: Path, exc: type) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "timeseries.csv").write_text("old")

    def interrupted() -> None:
        with staged(out) as stage:
            (stage / "timeseries.csv").write_text("half")
            raise exc()

    with pytest.raises(exc):
        interrupted()
    assert sorted(p.name for p in out.iterdir()) == ["timeseries.csv"]
    assert (out / "timeseries.csv").read_text() == "old"


def test_atomic_path_keeps_the_suffix_and_cleans_up(tmp_path: Path) -> None:
    target = tmp_path / "figure.png"
    with atomic_path(target) as tmp:
        assert tmp.suffix == ".png"
        assert tmp.parent == tmp_path
        tmp.write_text("ok")
    assert target.read_text() == "ok"

    def interrupted() -> None:
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        interrupted()
    assert target.read_text() == "ok"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figure.png"]


def test_a_second_writer_is_refused_while_the_first_holds_the_lock(
    tmp_path: Path, other_writer: Callable[[Path], AbstractContextManager[None]]
) -> None:
    out = tmp_path / "run"
    with (
        other_writer(out),
        pytest.raises(ConfigError, match="being written by another ringnav process"),
        locked(out),
    ):
        pass
    with locked(out), locked(out):  # free again, and re-entrant in one process
        pass


def test_os_errors_are_one_line_with_the_path() -> None:
    err = OSError(28, "No space left on device", "/data/run/timeseries.csv")
    assert describe_os_error(err) == "/data/run/timeseries.csv: No space left on device"


def test_an_os_error_without_a_file_name_gets_the_target_path(tmp_path: Path) -> None:
    def full_disk() -> None:
        with staged(tmp_path / "run") as stage:
            (stage / "timeseries.csv").write_text("part")
            raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space left") as info:
        full_disk()
    assert info.value.filename == str(tmp_path / "run")
    assert describe_os_error(info.value) == f"{tmp_path / 'run'}: No space left on device"
