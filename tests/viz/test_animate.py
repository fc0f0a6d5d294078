"""The GIF of a run: frame count, size, timing, and the robot's drawn pose."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.figure import Figure
from PIL import Image

from ringnav.core.errors import ConfigError
from ringnav.drivers.runner import RunResult, run, write_outputs
from ringnav.scenarios.loader import load_scenario
from ringnav.viz.animate import (
    AnimationOptions,
    animate,
    animate_run,
    animate_run_dir,
    body_outline,
    frame_indices,
    placed,
)


@pytest.fixture(scope="module")
def short_run() -> RunResult:
    return run(load_scenario("fig2", ["sim.t_final=2.0"]))


def gif_facts(path: Path) -> tuple[int, tuple[int, int], list[int]]:
    with Image.open(path) as im:
        durations = []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
        return im.n_frames, im.size, durations


def test_real_time_gif(short_run: RunResult, tmp_path: Path) -> None:
    summary = animate_run(short_run, tmp_path / "a.gif")
    assert summary.frames == 40  # 2 s at 20 fps
    n, size, durations = gif_facts(tmp_path / "a.gif")
    assert n == 40
    assert size == (640, 640)  # 6.4 in at 100 dpi
    assert set(durations) == {50}
    assert 5_000 < (tmp_path / "a.gif").stat().st_size < 2_000_000


def test_gif_fonts_are_readable_and_the_legend_is_below_the_plot(
    short_run: RunResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import ringnav.viz.animate as module

    figures: list[Figure] = []
    render = module._render

    def keep(fig: Figure, *args: Any) -> Any:
        figures.append(fig)
        return render(fig, *args)

    monkeypatch.setattr(module, "_render", keep)
    animate_run(short_run, tmp_path / "a.gif")
    (fig,) = figures
    ax = fig.axes[0]
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    assert ax.get_legend() is None
    (legend,) = fig.legends
    assert not legend.get_window_extent(renderer).overlaps(ax.get_window_extent(renderer))
    assert min(t.get_fontsize() for t in legend.get_texts()) >= 10
    assert ax.xaxis.label.get_fontsize() >= 10
    assert min(t.get_fontsize() for t in ax.get_xticklabels()) >= 10
    assert ax.get_title() == "Fig. 2 (scenario fig2)"


def test_frame_cap_and_duration(short_run: RunResult, tmp_path: Path) -> None:
    opts = AnimationOptions(fps=10.0, duration=30.0, max_frames=25, size=3.0, dpi=50, trail=0.5)
    summary = animate_run(short_run, tmp_path / "b.gif", opts)
    n, size, durations = gif_facts(tmp_path / "b.gif")
    assert summary.frames == n == 25
    assert size == (150, 150)
    assert set(durations) == {100}


def test_run_dir_round_trip(short_run: RunResult, tmp_path: Path) -> None:
    write_outputs(short_run, tmp_path, figures=False)
    summary = animate_run_dir(tmp_path, options=AnimationOptions(max_frames=12))
    assert summary.path == tmp_path / "animation.gif"
    assert gif_facts(summary.path)[0] == 12
    with pytest.raises(ConfigError, match=r"timeseries\.csv"):
        animate_run_dir(tmp_path / "nowhere")


def test_reference_only_and_estimate(short_run: RunResult, tmp_path: Path) -> None:
    portrait = run(load_scenario("fig1", ["sim.t_final=1.0"]))
    assert animate_run(portrait, tmp_path / "p.gif").frames == 20
    sig: dict[str, Any] = dict(short_run.trajectory.signals)
    sig |= {"x_hat": sig["x"] + 0.05, "y_hat": sig["y"], "theta_hat": sig["theta"]}
    summary = animate(sig, tmp_path / "e.gif", ring=short_run.ring, options=AnimationOptions())
    assert gif_facts(summary.path)[0] == summary.frames == 40


def test_robot_is_scaled_for_visibility(short_run: RunResult, tmp_path: Path) -> None:
    big = animate_run(short_run, tmp_path / "s.gif", AnimationOptions(min_body_fraction=0.2))
    assert big.body_scale > 4.0
    real = animate_run(short_run, tmp_path / "r.gif", AnimationOptions(min_body_fraction=0.0))
    assert real.body_scale == 1.0


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 5000),
    fps=st.floats(1.0, 60.0),
    cap=st.integers(2, 400),
    duration=st.one_of(st.none(), st.floats(0.1, 100.0)),
)
def test_frame_indices(n: int, fps: float, cap: int, duration: float | None) -> None:
    t = np.arange(n) * 1e-3
    idx = frame_indices(t, AnimationOptions(fps=fps, max_frames=cap, duration=duration))
    assert idx[0] == 0
    assert idx[-1] == n - 1
    assert np.all(np.diff(idx) > 0)
    assert idx.size <= min(cap, n)


@given(x=st.floats(-10, 10), y=st.floats(-10, 10), theta=st.floats(-2 * np.pi, 2 * np.pi))
def test_body_nose_points_along_heading(x: float, y: float, theta: float) -> None:
    corners = placed(body_outline(0.23, 0.12), x, y, theta)
    nose = corners[2]
    np.testing.assert_allclose(
        nose, [x + 0.115 * np.cos(theta), y + 0.115 * np.sin(theta)], atol=1e-12
    )
    tail = 0.5 * (corners[0] + corners[4])
    np.testing.assert_allclose(
        tail, [x - 0.115 * np.cos(theta), y - 0.115 * np.sin(theta)], atol=1e-12
    )


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"fps": 0.0}, "fps"),
        ({"max_frames": 1}, "max_frames"),
        ({"max_frames": 2.5}, "max_frames"),
        ({"duration": -1.0}, "duration"),
        ({"trail": 0.0}, "trail"),
        ({"body_length": float("inf")}, "body_length"),
        ({"min_body_fraction": 0.7}, "min_body_fraction"),
        ({"dpi": 5}, "dpi"),
    ],
)
def test_options_are_validated(kwargs: dict[str, Any], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        AnimationOptions(**kwargs)
