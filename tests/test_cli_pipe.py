"""`ringnav ... | head` ends quietly, and `python -m ringnav` is the same command line."""

from __future__ import annotations

import subprocess
import sys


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
