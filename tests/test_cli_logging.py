"""``ringnav -v``: the library's loggers reach stderr only when asked."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from ringnav.cli import main
from ringnav.runner import run
from ringnav.scenarios import load_scenario
from ringnav.scenarios.build import build_loop, build_sim
from ringnav.sim import simulate

RUN = ["fig2", "--set", "sim.t_final=0.5", "--no-figures", "--quiet"]


def _ringnav(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    capsys.readouterr()
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert out == ""
    return err


def test_no_log_lines_by_default(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _ringnav(["run", *RUN, "--out", str(tmp_path)], capsys) == ""


@pytest.mark.parametrize("where", ["before", "after"])
def test_v_logs_which_engine_ran(
    where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["-v", "run", *RUN] if where == "before" else ["run", "-v", *RUN]
    lines = _ringnav([*argv, "--out", str(tmp_path)], capsys).splitlines()
    assert (
        "ringnav: INFO ringnav.runner: fig2: the sampled engine, 0.5 s at sim.dt = 0.001" in lines
    )
    assert "ringnav: INFO ringnav.sim.sampled: engine: the single-run kernel (500 samples)" in lines
    assert any(ln.startswith("ringnav: INFO ringnav.io.outdir: published 4 files") for ln in lines)
    assert not any(" DEBUG " in ln for ln in lines)


def test_vv_adds_the_details(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = _ringnav(["-vv", "run", *RUN, "--out", str(tmp_path)], capsys)
    assert "ringnav: DEBUG ringnav.limits: sim.t_final: 0.5 s at sim.dt = 0.001 records" in err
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
    assert ("ringnav.sim.sampled", "engine: the single-run kernel (200 samples)") in messages
    assert ("ringnav.sim.sampled", "engine: numpy (200 samples; engine='numpy')") in messages
