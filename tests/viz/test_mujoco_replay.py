"""MuJoCo's renderer replaying a run: frames, size, pose on screen; skipped without GL."""

from __future__ import annotations

import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from ringnav.cli import main
from ringnav.core.errors import MissingExtraError
from ringnav.drivers.runner import RunResult, run, write_outputs
from ringnav.references.ring import Ring
from ringnav.scenarios.loader import load_scenario
from ringnav.viz.animate import AnimationOptions, AnimationSummary, animate_run_dir
from ringnav.viz.mujoco_replay import RendererUnavailable, animate_mujoco


@pytest.fixture(scope="module")
def short_run() -> RunResult:
    return run(load_scenario("fig2", ["sim.t_final=1.0"]))


def render_or_skip(signals: Mapping[str, Any], path: Path, **kwargs: Any) -> AnimationSummary:
    pytest.importorskip("mujoco")
    try:
        return animate_mujoco(signals, path, **kwargs)
    except RendererUnavailable as exc:
        pytest.skip(f"no headless GL here: {exc}")


def test_gif_frames_and_size(short_run: RunResult, tmp_path: Path) -> None:
    opts = AnimationOptions(max_frames=12, size=2.5, dpi=64)
    summary = render_or_skip(
        short_run.trajectory.signals, tmp_path / "m.gif", ring=short_run.ring, options=opts
    )
    with Image.open(summary.path) as im:
        assert im.n_frames == summary.frames == 12
        assert im.size == (160, 160)
        im.seek(5)
        rgb = np.asarray(im.convert("RGB"), dtype=float)
    assert rgb.std() > 5.0  # not a blank frame
    assert 1_000 < summary.path.stat().st_size < 2_000_000


@pytest.mark.parametrize(("x", "y"), [(1.8, 0.0), (0.0, 1.5), (-1.0, -1.0)])
def test_robot_is_drawn_where_it_is(x: float, y: float, tmp_path: Path) -> None:
    """A parked robot shows up orange where it is: +x to the right, +y up."""
    t = np.linspace(0.0, 1.0, 11)
    sig = {"t": t, "x": np.full(11, x), "y": np.full(11, y), "theta": np.zeros(11)}
    opts = AnimationOptions(max_frames=2, size=2.0, dpi=100, min_body_fraction=0.1)
    summary = render_or_skip(sig, tmp_path / "p.gif", ring=Ring(rho=2.0), options=opts)
    with Image.open(summary.path) as im:
        rgb = np.asarray(im.convert("RGB"), dtype=int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    orange = (r > 200) & (r - b > 120) & (g > 90) & (g < 200)  # the chassis, lit or not
    cols = np.nonzero(orange.any(axis=0))[0]
    rows = np.nonzero(orange.any(axis=1))[0]
    assert cols.size > 0
    # the view is the ring's square plus 12 %: x, y in [-2.24, 2.24] over 200 px
    px_per_m = 200 / 4.48
    assert cols.mean() == pytest.approx(100 + x * px_per_m, abs=12)
    assert rows.mean() == pytest.approx(100 - y * px_per_m, abs=12)


def test_run_dir_and_cli(short_run: RunResult, tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    write_outputs(short_run, tmp_path, figures=False)
    try:
        summary = animate_run_dir(
            tmp_path, options=AnimationOptions(max_frames=4), renderer="mujoco"
        )
    except RendererUnavailable as exc:
        pytest.skip(f"no headless GL here: {exc}")
    assert summary.path == tmp_path / "animation-mujoco.gif"
    args = ["animate", str(tmp_path), "--renderer", "mujoco", "--max-frames", "3", "--quiet"]
    assert main(args) == 0


def test_missing_mujoco_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in [m for m in sys.modules if m == "mujoco" or m.startswith("mujoco.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "mujoco", None)
    sig = {"t": np.arange(3.0), "x": np.zeros(3), "y": np.zeros(3), "theta": np.zeros(3)}
    with pytest.raises(MissingExtraError, match=r"pip install 'ringnav\[physics\]'"):
        animate_mujoco(sig, tmp_path / "x.gif")
    assert not (tmp_path / "x.gif").exists()
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "timeseries.csv").write_text("t,x,y,theta\n0,0,0,0\n1,1,0,0\n")
    assert main(["animate", str(tmp_path / "run"), "--renderer", "mujoco"]) == 3  # missing extra
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "ringnav[physics]" in err[0]
