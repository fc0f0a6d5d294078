"""A GIF of a run seen from above: the ring, the reference point, the robot and their trails.

Frames are subsampled from the run (``fps`` frames per second of GIF, at most
``max_frames``), the figure is small and only a handful of artists change per
frame, so a 20 s run animates in a few seconds. Written with matplotlib's
:class:`~matplotlib.animation.PillowWriter` (Pillow comes with matplotlib).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from PIL import Image

from ringnav.core.errors import ConfigError, prefixed, require_choice
from ringnav.io.outdir import locked
from ringnav.io.timeseries import find_timeseries, read_run_timeseries
from ringnav.references.ring import Ring
from ringnav.viz.figures import draw_ring
from ringnav.viz.frames import (
    TRAIL_POINTS,
    AnimationOptions,
    AnimationSummary,
    body_outline,
    body_scale,
    float_signals,
    frame_indices,
    placed,
    save_gif,
    to_palette,
    trail_samples,
    trail_window,
    view_limits,
)

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.io.results import RunResult


def animate(
    signals: Mapping[str, Any],
    path: Path,
    *,
    ring: Ring | None = None,
    title: str = "",
    options: AnimationOptions | None = None,
) -> AnimationSummary:
    """Write a GIF of one run (``Trajectory.signals`` or the columns of ``timeseries.csv``).

    Draws the ring (dashed), the reference point and its trail (red), the robot as an
    oriented body and its trail (black), the estimate's trail when the run has
    ``x_hat, y_hat`` (grey, dotted), and the time.
    """
    opts = options or AnimationOptions()
    sig, fig, ax, moving, outline, scale = _scene(signals, ring, title, opts)
    t = sig["t"]
    frames = frame_indices(t, opts)
    fine = trail_samples(t, TRAIL_POINTS)
    for artist in moving.values():
        artist.set_animated(True)

    def update(k: int) -> None:
        _draw(moving, sig, outline, k, trail_window(t, fine, k, opts.trail))

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    images = _render(fig, ax, list(moving.values()), update, frames)
    save_gif(images, path, opts.fps)
    return AnimationSummary(path=path, frames=len(images), fps=opts.fps, body_scale=scale)


def render_frame(
    signals: Mapping[str, Any],
    *,
    ring: Ring | None = None,
    title: str = "",
    options: AnimationOptions | None = None,
) -> np.ndarray:
    """The GIF's drawing of the last sample of ``signals`` as an RGB array (H, W, 3),
    uint8: what an environment's ``render()`` returns (``render_mode="rgb_array"``)."""
    opts = options or AnimationOptions()
    sig, fig, _, moving, outline, _ = _scene(signals, ring, title, opts)
    t = sig["t"]
    k = t.shape[0] - 1
    _draw(moving, sig, outline, k, trail_window(t, trail_samples(t, TRAIL_POINTS), k, opts.trail))
    canvas = fig.canvas
    if not isinstance(canvas, FigureCanvasAgg):
        canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.array(canvas.buffer_rgba())[..., :3]


def _scene(
    signals: Mapping[str, Any], ring: Ring | None, title: str, opts: AnimationOptions
) -> tuple[dict[str, np.ndarray], Figure, Axes, dict[str, Any], np.ndarray, float]:
    """The figure of a run: its float signals, the figure, its axes (the ring, the
    legend), the artists that move, the robot's outline and the scale it is drawn at."""
    sig = float_signals(signals)
    if "t" not in sig:
        raise ConfigError("animation", "the run has no time signal 't'")
    limits = view_limits(sig, ring)
    scale = body_scale(limits[1] - limits[0], opts)
    outline = body_outline(opts.body_length * scale, opts.body_width * scale)
    fig = Figure(figsize=(opts.size, opts.size), dpi=opts.dpi, layout="constrained")
    ax = _axes(fig, limits, title, ring)
    moving = _artists(ax, sig, outline, scale)
    handles, labels = ax.get_legend_handles_labels()
    # below the axes: inside, the legend would cover part of the ring or a trail
    fig.legend(handles, labels, loc="outside lower center", ncols=min(4, len(labels)), fontsize=10)
    return sig, fig, ax, moving, outline, scale


def _axes(
    fig: Figure, limits: tuple[float, float, float, float], title: str, ring: Ring | None
) -> Axes:
    """The square axes of ``limits`` ``(x0, x1, y0, y1)`` with the ring drawn (dashed)."""
    ax = fig.subplots()
    ax.set_xlim(limits[0], limits[1])
    ax.set_ylim(limits[2], limits[3])
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=10)
    ax.set_xlabel("x [m]", fontsize=11)
    ax.set_ylabel("y [m]", fontsize=11)
    if title:
        ax.set_title(title, fontsize=12)
    if ring is not None:
        draw_ring(ax, ring, lw=1.0)
    return ax


def _artists(
    ax: Axes, sig: Mapping[str, np.ndarray], outline: np.ndarray, scale: float
) -> dict[str, Any]:
    """The artists that change per frame, for the signals the run has: the reference's
    trail and point, the estimate's trail, the robot's trail and body, and the clock."""
    moving: dict[str, Any] = {}
    has_ref = all(n in sig for n in ("x_r", "y_r"))
    if has_ref:
        style = {"color": "tab:red", "lw": 2.2, "alpha": 0.45}
        (moving["ref"],) = ax.plot([], [], label="reference", **style)  # type: ignore[arg-type]
    if all(n in sig for n in ("x_hat", "y_hat")):
        (moving["est"],) = ax.plot([], [], color="0.5", lw=1.0, ls=":", label="estimate")
    if all(n in sig for n in ("x", "y", "theta")):
        (moving["robot"],) = ax.plot([], [], color="k", lw=1.0)
        label = "robot" if scale == 1.0 else f"robot (drawn x{scale:.1f})"
        moving["body"] = Polygon(outline, closed=True, fc="tab:orange", ec="k", lw=0.8, label=label)
        ax.add_patch(moving["body"])
    if has_ref:  # drawn over the body: the point the robot chases
        (moving["ref_dot"],) = ax.plot([], [], "o", color="tab:red", ms=4)
    moving["clock"] = ax.text(0.03, 0.96, "", transform=ax.transAxes, va="top", fontsize=11)
    return moving


def _draw(
    moving: dict[str, Any], sig: Mapping[str, np.ndarray], outline: np.ndarray, k: int,
    past: np.ndarray,
) -> None:  # fmt: skip
    """Move the artists of :func:`_artists` to sample ``k``, trails through ``past``."""
    if "ref" in moving:
        moving["ref"].set_data(sig["x_r"][past], sig["y_r"][past])
        moving["ref_dot"].set_data([sig["x_r"][k]], [sig["y_r"][k]])
    if "est" in moving:
        moving["est"].set_data(sig["x_hat"][past], sig["y_hat"][past])
    if "robot" in moving:
        moving["robot"].set_data(sig["x"][past], sig["y"][past])
        moving["body"].set_xy(placed(outline, sig["x"][k], sig["y"][k], sig["theta"][k]))
    moving["clock"].set_text(f"t = {sig['t'][k]:5.2f} s")


def _render(
    fig: Figure,
    ax: Axes,
    moving: list[Any],
    update: Callable[[int], None],
    frames: np.ndarray,
) -> list[Image.Image]:
    """Blit each frame: the static background is drawn once, then only the moving artists.

    matplotlib's ``Animation.save`` redraws the whole figure (axes, ticks, layout)
    several times per frame, which for 200 frames takes about a minute on a small
    machine; blitting onto a saved background takes a few seconds.
    """
    canvas = fig.canvas
    if not isinstance(canvas, FigureCanvasAgg):  # a Figure made without pyplot has no canvas yet
        canvas = FigureCanvasAgg(fig)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    for k in frames.tolist():
        canvas.restore_region(background)
        update(k)
        for artist in moving:
            ax.draw_artist(artist)
        rgba = np.asarray(canvas.buffer_rgba())
        images.append(to_palette(rgba[..., :3]))
    return images


def gif_title(name: str, figure: object = None) -> str:
    """The GIF's title: ``Fig. 2 (scenario fig2)`` for a paper scenario, else the name."""
    return f"{figure} (scenario {name})" if figure else name


def animate_run(
    result: RunResult, path: Path, options: AnimationOptions | None = None
) -> AnimationSummary:
    """:func:`animate` for a run's :class:`RunResult`, its folder locked meanwhile."""
    with locked(Path(path).parent):
        return animate(
            result.trajectory.signals,
            path,
            ring=result.ring,
            title=gif_title(result.scenario.name, result.scenario.config.scenario.figure),
            options=options,
        )


#: Renderers of :func:`animate_run_dir` and the GIF each writes by default.
RENDERERS = {"matplotlib": "animation.gif", "mujoco": "animation-mujoco.gif"}


def animate_run_dir(
    run_dir: Path,
    path: Path | None = None,
    options: AnimationOptions | None = None,
    *,
    renderer: str = "matplotlib",
) -> AnimationSummary:
    """Animate a folder written by ``ringnav run``: its ``timeseries.csv`` (or
    ``timeseries.parquet``) and ``scenario.json``.

    Writes ``run_dir/animation.gif`` (``animation-mujoco.gif`` with
    ``renderer="mujoco"``, see :mod:`ringnav.viz.mujoco_replay`) unless ``path`` is given.
    The GIF's folder is locked from before the run is read until the GIF is written, so
    a ``ringnav run`` into ``run_dir`` meanwhile is refused (or refuses this).
    """
    require_choice("renderer", renderer, tuple(RENDERERS))
    run_dir = Path(run_dir)
    find_timeseries(run_dir)  # a folder without a time series is refused before anything else
    target = run_dir / RENDERERS[renderer] if path is None else Path(path)
    with locked(target.parent, "run_dir" if path is None else "--out"):
        return _animate_dir(run_dir, target, options, renderer)


def _animate_dir(
    run_dir: Path, target: Path, options: AnimationOptions | None, renderer: str
) -> AnimationSummary:
    ring: Ring | None = None
    title = run_dir.name
    meta = run_dir / "scenario.json"
    if meta.is_file():
        try:
            values = json.loads(meta.read_text("utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise ConfigError("run_dir", f"{meta} cannot be read as JSON: {exc}") from None
        if not isinstance(values, dict):
            raise ConfigError("run_dir", f"{meta} is not a JSON object")
        if all(f"reference.{k}" in values for k in ("cx", "cy", "rho")):
            with prefixed("reference"):
                ring = Ring(
                    cx=values["reference.cx"],
                    cy=values["reference.cy"],
                    rho=values["reference.rho"],
                    direction=values.get("reference.direction", "cw"),
                )
        title = gif_title(str(values.get("scenario.name", title)), values.get("scenario.figure"))
    draw = animate
    if renderer == "mujoco":
        from ringnav.viz.mujoco_replay import animate_mujoco as draw
    signals = read_run_timeseries(run_dir, require=("t", "x", "y", "theta"))
    return draw(signals, target, ring=ring, title=title, options=options)
