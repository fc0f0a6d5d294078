"""Sweep resume trusts nothing on disk: damaged chunks are re-run, foreign folders refused."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path

import pytest

pytest.importorskip("pyarrow")
import pyarrow.parquet as pq
from specs import BASE  # and the `sweep` fixture of tests/sweep/conftest.py

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.sweep import execute, gather
from ringnav.sweep.chunks import checksum_path, chunk_path, verify_chunk
from ringnav.sweep.execute import run_sweep
from ringnav.sweep.spec import load_spec


def _run(spec: Path, out: Path, log: list[str] | None = None) -> dict[str, list[object]]:
    lines = log if log is not None else []
    path = run_sweep(load_spec(spec), out, progress=None, log=lines.append)
    return pq.read_table(path).to_pydict()


def _counting(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    ran: list[int] = []
    original = execute.run_chunk

    def counting(spec_, c, *a, **k):  # type: ignore[no-untyped-def]
        ran.append(c)
        return original(spec_, c, *a, **k)

    monkeypatch.setattr(execute, "run_chunk", counting)
    return ran


def _no_temp_files(out: Path) -> None:
    debris = [p for p in out.rglob("*") if ".tmp" in p.name or p.name.startswith(".ringnav-")]
    assert debris == []


def test_chunks_carry_run_ids_and_checksums(sweep: tuple[Path, Path]) -> None:
    spec_path, out = sweep
    rows = _run(spec_path, out)
    spec = load_spec(spec_path)
    assert rows["run"] == list(range(8))
    for c in range(spec.n_chunks):
        assert checksum_path(chunk_path(out, c)).read_text().endswith(f"chunk-{c:05d}.parquet\n")
        assert verify_chunk(spec, out, c) is None
    _no_temp_files(out)


@pytest.mark.parametrize("damage", ["truncate", "copy", "copy-with-checksum", "garbage", "delete"])
def test_resume_reruns_a_damaged_chunk_and_says_so(
    sweep: tuple[Path, Path], monkeypatch: pytest.MonkeyPatch, damage: str
) -> None:
    spec_path, out = sweep
    _run(spec_path, out)
    fresh = (out / "results.parquet").read_bytes()
    victim = chunk_path(out, 1)
    if damage == "truncate":
        data = victim.read_bytes()
        victim.write_bytes(data[: len(data) // 2])
    elif damage == "garbage":
        victim.write_bytes(b"not parquet at all")
    elif damage == "delete":
        victim.unlink()
    else:
        shutil.copyfile(chunk_path(out, 0), victim)
        if damage == "copy-with-checksum":
            shutil.copyfile(checksum_path(chunk_path(out, 0)), checksum_path(victim))
    ran = _counting(monkeypatch)
    log: list[str] = []
    again = _run(spec_path, out, log)
    assert ran == [1]
    assert (out / "results.parquet").read_bytes() == fresh  # bitwise the same results
    assert again["run"] == list(range(8))
    said = [line for line in log if "failed verification" in line]
    if damage == "delete":
        assert said == []
    else:
        assert len(said) == 1
        assert "chunk 1 " in said[0]
    _no_temp_files(out)


def test_a_folder_with_chunks_but_no_spec_json_is_refused(sweep: tuple[Path, Path]) -> None:
    spec_path, out = sweep
    _run(spec_path, out)
    (out / "spec.json").unlink()
    with pytest.raises(ConfigError, match=r"^--out: .*no spec\.json"):
        _run(spec_path, out)
    for c in range(load_spec(spec_path).n_chunks):  # the chunks are not touched
        chunk_path(out, c).unlink()
        checksum_path(chunk_path(out, c)).unlink()
    assert _run(spec_path, out)["run"] == list(range(8))  # empty: accepted


def test_editing_the_base_file_between_runs_is_refused(
    sweep: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    spec_path, out = sweep
    _run(spec_path, out)
    (spec_path.parent / "base.toml").write_text(BASE.replace("0.5", "0.6"))
    assert main(["sweep", str(spec_path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "different sweep" in err[0]
    assert "base scenario" in err[0]


def test_gather_leaves_no_temporary_file_on_error(
    sweep: tuple[Path, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    spec_path, out = sweep
    _run(spec_path, out)
    before = (out / "results.parquet").read_bytes()
    real = pq.read_table
    calls = {"n": 0}

    def failing(*a, **k):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(5, "Input/output error", str(chunk_path(out, 1)))
        return real(*a, **k)

    monkeypatch.setattr(pq, "read_table", failing)
    with pytest.raises(OSError, match="Input/output"):
        gather.gather(load_spec(spec_path), out)
    assert (out / "results.parquet").read_bytes() == before
    _no_temp_files(out)


def test_interrupt_inside_a_chunk_write_leaves_no_partial_file(
    sweep: tuple[Path, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    spec_path, out = sweep
    real = pq.write_table

    def half_then_interrupt(table, where, *a, **k):  # type: ignore[no-untyped-def]
        Path(where).write_bytes(b"PAR1 half a chunk")
        raise KeyboardInterrupt

    monkeypatch.setattr(pq, "write_table", half_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        _run(spec_path, out)
    assert sorted(p.name for p in (out / "chunks").iterdir()) == []
    _no_temp_files(out)
    monkeypatch.setattr(pq, "write_table", real)
    assert _run(spec_path, out)["run"] == list(range(8))


def test_a_second_sweep_into_the_same_folder_is_refused(
    sweep: tuple[Path, Path], other_writer: Callable[[Path], AbstractContextManager[None]]
) -> None:
    spec_path, out = sweep
    with (
        other_writer(out),
        pytest.raises(ConfigError, match="being written by another ringnav process"),
    ):
        _run(spec_path, out)
    assert not (out / "chunks").exists()
