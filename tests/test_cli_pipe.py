"""`ringnav ... | head` and Ctrl-C end quietly; `python -m ringnav` is the same command line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest


def test_a_reader_that_leaves_early_is_not_a_traceback() -> None:
    with subprocess.Popen(
        [sys.executable, "-m", "ringnav", "scenarios", "--keys"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    ) as cli:
        assert cli.stdout is not None
        assert cli.stderr is not None
        assert cli.stdout.readline().startswith(b"scenario.name")
        cli.stdout.close()  # like `| head -1`
        err = cli.stderr.read().decode()
        assert cli.wait(timeout=60) == 0
    assert "Traceback" not in err
    assert "BrokenPipe" not in err


def test_python_m_ringnav() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "ringnav", "--version"], capture_output=True, text=True, check=True
    )
    assert done.stdout.startswith("ringnav ")


@pytest.mark.parametrize("args", [["study", "--help"], ["benchmark", "--methods", "list"]])
def test_what_the_parser_prints_ends_quietly_too(args: list[str]) -> None:
    with subprocess.Popen(
        [sys.executable, "-m", "ringnav", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    ) as cli:
        assert cli.stdout is not None
        assert cli.stderr is not None
        cli.stdout.close()  # the reader left before anything was written
        err = cli.stderr.read().decode()
        assert cli.wait(timeout=60) == 0
    assert err == ""


def test_ctrl_c_is_one_line_and_status_130(tmp_path: Path) -> None:
    env = {**os.environ, "RINGNAV_PROGRESS_INTERVAL": "0"}
    sets = ["--set", "sim.method=filippov", "--set", "sim.t_final=300", "--no-figures"]
    with subprocess.Popen(
        [sys.executable, "-m", "ringnav", "run", "fig2", *sets, "--out", str(tmp_path / "run")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    ) as cli:
        assert cli.stderr is not None
        first = cli.stderr.readline()  # a progress line: the run is under way
        cli.send_signal(signal.SIGINT)
        rest = cli.stderr.read()
        assert cli.wait(timeout=60) == 130
    assert first.startswith("fig2:   0% ")
    assert "/300000 samples [" in first
    assert rest.endswith("ringnav: interrupted\n")
    assert "Traceback" not in rest
    assert "\r" not in first + rest
    assert not (tmp_path / "run" / "timeseries.csv").exists()
