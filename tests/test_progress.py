"""Progress: a tqdm bar on a terminal, plain lines in logs, nothing with --quiet."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ringnav.core.errors import ConfigError
from ringnav.core.progress import INTERVAL, progress_bar

SWEEP = """
[sweep]
base = "fig2"
set = ["sim.t_final=0.5"]
seed = 1
chunk_size = 2

[sweep.link]
"reference.x0" = "robot.x0"

[grid]
"robot.x0" = {start = -2, stop = 2, num = 6}
"""


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _feed(stream: io.StringIO, steps: int = 5) -> str:
    with progress_bar("work", unit="items", stream=stream) as show:
        assert show is not None
        for done in range(steps + 1):
            show(done, steps)
    return stream.getvalue()


def test_a_log_gets_plain_lines(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(INTERVAL, "0")
    text = _feed(io.StringIO())
    assert "\r" not in text
    lines = text.splitlines()
    assert lines[0].startswith("work:   0% 0/5 items")
    assert lines[-1].startswith("work: 100% 5/5 items")
    assert len(lines) == 6  # one a step; the final redraw is not repeated


def test_short_work_in_a_log_prints_no_progress(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(INTERVAL, raising=False)  # the default: a line every 10 s
    assert _feed(io.StringIO()) == ""


def test_a_terminal_gets_a_bar_redrawn_in_place(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    text = _feed(_Terminal())
    assert text.startswith("\rwork:   0%|")  # redrawn at most every 0.1 s: first and last
    assert text.endswith("| 5/5 [00:00<00:00, " + text.split(", ")[-1])
    assert text.endswith("items/s]\n")


def test_a_resumed_count_starts_where_it_is(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(INTERVAL, "0")
    stream = io.StringIO()
    with progress_bar("sweep", unit="chunks", stream=stream) as show:
        assert show is not None
        show(3, 4)
        show(4, 4)
    assert stream.getvalue().splitlines()[0].startswith("sweep:  75% 3/4 chunks")


def test_disabled_is_none() -> None:
    with progress_bar("x", unit="items", enabled=False) as show:
        assert show is None


@pytest.mark.parametrize("value", ["soon", "-1", "nan"])
def test_a_bad_interval_is_refused_before_the_work(
    value: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(INTERVAL, value)
    with (
        pytest.raises(ConfigError, match=f"{INTERVAL}: must be a number of seconds >= 0"),
        progress_bar("x", unit="items", stream=io.StringIO()),
    ):
        pass


def _cli(*args: str, interval: str = "0") -> subprocess.CompletedProcess[str]:
    env = {**os.environ, INTERVAL: interval}
    return subprocess.run(
        [sys.executable, "-m", "ringnav", *args],
        capture_output=True,
        text=True,
        check=False,
        env=env,
    )


def test_cli_run_progress_in_a_log_has_no_carriage_return(tmp_path: Path) -> None:
    # the Filippov engine reports along the run (the compiled kernel only at its end)
    sets = ["--set", "sim.t_final=1", "--set", "sim.method=filippov", "--no-figures"]
    proc = _cli("run", "fig2", *sets, "--out", str(tmp_path / "run"))
    assert proc.returncode == 0, proc.stderr
    assert "\r" not in proc.stdout + proc.stderr
    assert "fig2: 100% 1000/1000 samples" in proc.stderr
    quiet = _cli("run", "fig2", *sets, "--out", str(tmp_path / "quiet"), "--quiet")
    assert quiet.returncode == 0, quiet.stderr
    assert quiet.stdout == quiet.stderr == ""


def test_cli_sweep_progress_in_a_log_has_no_carriage_return(tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    spec = tmp_path / "spec.toml"
    spec.write_text(SWEEP)
    proc = _cli("-v", "sweep", str(spec), "--out", str(tmp_path / "sweep"), "--backend", "numpy")
    assert proc.returncode == 0, proc.stderr
    assert "\r" not in proc.stdout + proc.stderr
    sweep_log = "ringnav: INFO ringnav.sweep.execute: sweep: 6 runs in 3 chunks of 2;"
    assert f"{sweep_log} 3 to run, 0 verified on disk" in proc.stderr.splitlines()
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("sweep:")]
    assert [ln.split(" chunks")[0] for ln in lines] == [
        "sweep:   0% 0/3",
        "sweep:  33% 1/3",
        "sweep:  67% 2/3",
        "sweep: 100% 3/3",
    ]
    quiet = _cli(
        "sweep", str(spec), "--out", str(tmp_path / "quiet"), "--quiet", "--backend", "numpy"
    )
    assert quiet.returncode == 0, quiet.stderr
    assert quiet.stdout == quiet.stderr == ""
