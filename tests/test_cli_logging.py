"""``ringnav -v``: the library's loggers reach stderr only when asked."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from ringnav.cli import main
from ringnav.dispatch import simulate
from ringnav.drivers.runner import run
from ringnav.scenarios import load_scenario
from ringnav.scenarios.build import build_loop, build_sim

RUN = ["fig2", "--set", "sim.t_final=0.5", "--no-figures"]
QUIET = [*RUN, "--quiet"]


def _ringnav(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """stderr of a successful command (stdout holds its result lines, if any)."""
    capsys.readouterr()
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert "--quiet" not in argv or out == ""
    return err


def test_no_log_lines_by_default(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _ringnav(["run", *QUIET, "--out", str(tmp_path)], capsys) == ""


@pytest.mark.parametrize("where", ["before", "after"])
def test_v_logs_which_engine_ran(
    where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["-v", "run", *RUN] if where == "before" else ["run", "-v", *RUN]
    lines = _ringnav([*argv, "--out", str(tmp_path)], capsys).splitlines()
    assert (
        "ringnav: INFO ringnav.drivers.runner: fig2: the sampled engine, "
        "0.5 s at sim.dt = 0.001" in lines
    )
    assert (
        "ringnav: INFO ringnav.dispatch.single: engine: the single-run kernel (500 samples)"
        in lines
    )
    assert any(ln.startswith("ringnav: INFO ringnav.io.outdir: published 4 files") for ln in lines)
    assert not any(" DEBUG " in ln for ln in lines)


def test_vv_adds_the_details(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = _ringnav(["-vv", "run", *RUN, "--out", str(tmp_path)], capsys)
    assert "ringnav: DEBUG ringnav.core.limits: sim.t_final: 0.5 s at sim.dt = 0.001 records" in err
    assert "ringnav: DEBUG ringnav.io.outdir: staging outputs in" in err


def test_the_cli_leaves_logging_as_it_found_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = logging.getLogger("ringnav")
    before = (list(root.handlers), root.level)
    _ringnav(["-vv", "run", *RUN, "--out", str(tmp_path)], capsys)
    assert (list(root.handlers), root.level) == before
    assert all(isinstance(h, logging.NullHandler) for h in root.handlers)


def test_the_library_logs_but_prints_nothing(
    caplog: pytest.LogCaptureFixture, capsys: pytest.CaptureFixture[str]
) -> None:
    sc = load_scenario("fig2", ["sim.t_final=0.2"])
    with caplog.at_level(logging.INFO, logger="ringnav"):
        run(sc)
        simulate(build_loop(sc), build_sim(sc), engine="numpy")
    assert capsys.readouterr() == ("", "")
    messages = [(r.name, r.getMessage()) for r in caplog.records]
    assert ("ringnav.dispatch.single", "engine: the single-run kernel (200 samples)") in messages
    assert ("ringnav.dispatch.single", "engine: numpy (200 samples; engine='numpy')") in messages


@pytest.mark.parametrize("verbose", ["-v", "-vv"])
def test_quiet_wins_over_verbose(
    verbose: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # --quiet with -v: neither log lines nor progress, wherever -v is given.
    assert _ringnav([verbose, "run", *QUIET, "--out", str(tmp_path / "a")], capsys) == ""
    assert _ringnav(["run", verbose, *QUIET, "--out", str(tmp_path / "b")], capsys) == ""
    # ... while -v alone logs (test_v_logs_which_engine_ran) ...
    assert "ringnav: INFO" in _ringnav([verbose, "run", *RUN, "--out", str(tmp_path / "d")], capsys)
    # ... and an error is still one line on stderr.
    bad = ["run", verbose, *QUIET, "--set", "controller.k1=-1", "--out", str(tmp_path / "c")]
    capsys.readouterr()
    assert main(bad) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.startswith("ringnav: error: controller.k1")
    assert err.count("\n") == 1
