"""A GIF of a run seen from above: the ring, the reference point, the robot and their trails.

Frames are subsampled from the run (``fps`` frames per second of GIF, at most
``max_frames``), the figure is small and only a handful of artists change per
frame, so a 20 s run animates in a few seconds. Written with matplotlib's
:class:`~matplotlib.animation.PillowWriter` (Pillow comes with matplotlib).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from PIL import Image

from ringnav.errors import ConfigError, require_choice, require_positive
from ringnav.references.base import FloatArray
from ringnav.viz.figures import draw_ring

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.runner import RunResult

Ring = tuple[float, float, float]
#: Most trail points drawn per line (the trails are decimated to this).
TRAIL_POINTS = 2000


@dataclass(frozen=True, slots=True, kw_only=True)
class AnimationOptions:
    """How a run is animated.

    Attributes
    ----------
    fps : float
        Frames per second of the GIF (GIF timing has 10 ms steps: 20 fps plays exactly).
    max_frames : int
        Cap on the number of frames (>= 2); a longer run plays faster than real time.
    duration : float or None
        Length of the GIF, s; ``None`` plays the run in real time (up to ``max_frames``).
    trail : float or None
        Seconds of past trajectory drawn behind the robot and the reference; ``None``
        draws the whole past.
    body_length, body_width : float
        Robot chassis drawn, m (default: the paper's robot, 0.23 x 0.12 m).
    min_body_fraction : float
        The body is scaled up (and the legend says by how much) until its length is at
        least this fraction of the plotted area's span, so it stays visible on a large ring.
    size : float
        Figure width and height, inches.
    dpi : int
        Pixels per inch: the GIF is ``size * dpi`` pixels square.
    """

    fps: float = 20.0
    max_frames: int = 200
    duration: float | None = None
    trail: float | None = None
    body_length: float = 0.23
    body_width: float = 0.12
    min_body_fraction: float = 0.05
    size: float = 4.0
    dpi: int = 80

    def __post_init__(self) -> None:
        require_positive("fps", self.fps)
        if isinstance(self.max_frames, bool) or not isinstance(self.max_frames, int):
            raise ConfigError("max_frames", f"must be an integer >= 2, got {self.max_frames!r}")
        if self.max_frames < 2:
            raise ConfigError("max_frames", f"must be >= 2, got {self.max_frames}")
        if self.duration is not None:
            require_positive("duration", self.duration)
        if self.trail is not None:
            require_positive("trail", self.trail)
        for name in ("body_length", "body_width", "size"):
            require_positive(name, getattr(self, name))
        if not 0 <= self.min_body_fraction < 0.5:
            raise ConfigError(
                "min_body_fraction", f"must be in [0, 0.5), got {self.min_body_fraction!r}"
            )
        if isinstance(self.dpi, bool) or not isinstance(self.dpi, int) or self.dpi < 10:
            raise ConfigError("dpi", f"must be an integer >= 10, got {self.dpi!r}")


@dataclass(frozen=True, kw_only=True)
class AnimationSummary:
    """What :func:`animate` wrote."""

    path: Path
    frames: int
    fps: float
    body_scale: float


def frame_indices(t: FloatArray, options: AnimationOptions) -> np.ndarray:
    """Sample index shown in each frame: evenly spread over the run, first and last included."""
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or t.size == 0:
        raise ConfigError("animation", f"needs a single run with samples, got t of shape {t.shape}")
    span = float(t[-1] - t[0])
    length = options.duration if options.duration is not None else span
    n = int(min(options.max_frames, t.size, max(2, round(options.fps * length))))
    return np.unique(np.rint(np.linspace(0, t.size - 1, n)).astype(int))


def body_outline(length: float, width: float) -> FloatArray:
    """Body-frame corners (x forward) of a chassis with a pointed nose, shape (5, 2)."""
    hl, hw = 0.5 * length, 0.5 * width
    return np.array([[-hl, -hw], [0.5 * hl, -hw], [hl, 0.0], [0.5 * hl, hw], [-hl, hw]])


def placed(outline: FloatArray, x: float, y: float, theta: float) -> FloatArray:
    """The outline rotated by ``theta`` and moved to ``(x, y)``."""
    c, s = np.cos(theta), np.sin(theta)
    return outline @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def view_limits(
    signals: Mapping[str, FloatArray], ring: Ring | None
) -> tuple[float, float, float, float]:
    """Square ``(x0, x1, y0, y1)`` around the robot, the reference and the ring, 12 % margin."""
    xs = [np.asarray(signals[n]) for n in ("x", "x_r", "x_hat") if n in signals]
    ys = [np.asarray(signals[n]) for n in ("y", "y_r", "y_hat") if n in signals]
    if ring is not None:
        cx, cy, rho = ring
        xs.append(np.array([cx - rho, cx + rho]))
        ys.append(np.array([cy - rho, cy + rho]))
    if not xs:
        raise ConfigError("animation", "the run has neither robot (x, y) nor reference (x_r, y_r)")
    x_all, y_all = np.concatenate(xs), np.concatenate(ys)
    x_all, y_all = x_all[np.isfinite(x_all)], y_all[np.isfinite(y_all)]
    x0, x1, y0, y1 = x_all.min(), x_all.max(), y_all.min(), y_all.max()
    span = max(x1 - x0, y1 - y0, 1e-3)
    mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    half = 0.5 * span * 1.12
    return mx - half, mx + half, my - half, my + half


def body_scale(span: float, options: AnimationOptions) -> float:
    """Factor (>= 1) by which the body is drawn larger so it spans ``min_body_fraction``."""
    return max(1.0, options.min_body_fraction * span / options.body_length)


def to_palette(rgb: np.ndarray, colors: int = 64) -> Image.Image:
    """An RGB frame as a palette image for the GIF (no dithering: flat colours stay flat)."""
    return Image.fromarray(np.ascontiguousarray(rgb)).quantize(
        colors=colors, dither=Image.Dither.NONE
    )


def save_gif(images: list[Image.Image], path: Path, fps: float) -> None:
    """Write frames as a looping GIF at ``fps`` (GIF timing has 10 ms steps)."""
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=round(1000.0 / fps),
        loop=0,
        disposal=1,
    )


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
    sig = {k: np.asarray(v, dtype=np.float64) for k, v in signals.items()}
    if "t" not in sig:
        raise ConfigError("animation", "the run has no time signal 't'")
    t = sig["t"]
    frames = frame_indices(t, opts)
    fine = np.unique(np.rint(np.linspace(0, t.size - 1, min(t.size, TRAIL_POINTS))).astype(int))
    lo_x, hi_x, lo_y, hi_y = view_limits(sig, ring)
    span = hi_x - lo_x
    scale = body_scale(span, opts)
    outline = body_outline(opts.body_length * scale, opts.body_width * scale)
    has_robot = all(n in sig for n in ("x", "y", "theta"))
    has_ref = all(n in sig for n in ("x_r", "y_r"))
    has_est = all(n in sig for n in ("x_hat", "y_hat"))

    fig, ax = plt.subplots(figsize=(opts.size, opts.size), dpi=opts.dpi, layout="constrained")
    ax.set_xlim(lo_x, hi_x)
    ax.set_ylim(lo_y, hi_y)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    if ring is not None:
        draw_ring(ax, ring, lw=1.0)
    moving: dict[str, Any] = {}
    if has_ref:
        style = {"color": "tab:red", "lw": 2.2, "alpha": 0.45}
        (moving["ref"],) = ax.plot([], [], label="reference", **style)  # type: ignore[arg-type]
    if has_est:
        (moving["est"],) = ax.plot([], [], color="0.5", lw=1.0, ls=":", label="estimate")
    if has_robot:
        (moving["robot"],) = ax.plot([], [], color="k", lw=1.0)
        label = "robot" if scale == 1.0 else f"robot (drawn x{scale:.1f})"
        moving["body"] = Polygon(outline, closed=True, fc="tab:orange", ec="k", lw=0.8, label=label)
        ax.add_patch(moving["body"])
    if has_ref:  # drawn over the body: the point the robot chases
        (moving["ref_dot"],) = ax.plot([], [], "o", color="tab:red", ms=4)
    moving["clock"] = ax.text(0.03, 0.96, "", transform=ax.transAxes, va="top", fontsize=8)
    ax.legend(fontsize=7, loc="lower right")
    for artist in moving.values():
        artist.set_animated(True)

    def past(k: int) -> np.ndarray:
        start = -np.inf if opts.trail is None else t[k] - opts.trail
        chosen = fine[(fine <= k) & (t[fine] >= start)]
        return np.append(chosen, k)

    def update(k: int) -> None:
        p = past(k)
        if has_ref:
            moving["ref"].set_data(sig["x_r"][p], sig["y_r"][p])
            moving["ref_dot"].set_data([sig["x_r"][k]], [sig["y_r"][k]])
        if has_est:
            moving["est"].set_data(sig["x_hat"][p], sig["y_hat"][p])
        if has_robot:
            moving["robot"].set_data(sig["x"][p], sig["y"][p])
            moving["body"].set_xy(placed(outline, sig["x"][k], sig["y"][k], sig["theta"][k]))
        moving["clock"].set_text(f"t = {t[k]:5.2f} s")

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        images = _render(fig, ax, list(moving.values()), update, frames)
    finally:
        plt.close(fig)
    save_gif(images, path, opts.fps)
    return AnimationSummary(path=path, frames=len(images), fps=opts.fps, body_scale=scale)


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
    if not isinstance(canvas, FigureCanvasAgg):  # pragma: no cover - Agg is forced above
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


def animate_run(
    result: RunResult, path: Path, options: AnimationOptions | None = None
) -> AnimationSummary:
    """:func:`animate` for a :class:`~ringnav.runner.RunResult`."""
    return animate(
        result.trajectory.signals,
        path,
        ring=result.ring,
        title=result.scenario.name,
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
    """Animate a folder written by ``ringnav run`` (its ``timeseries.csv`` and ``scenario.json``).

    Writes ``run_dir/animation.gif`` (``animation-mujoco.gif`` with
    ``renderer="mujoco"``, see :mod:`ringnav.viz.mujoco_replay`) unless ``path`` is given.
    """
    require_choice("renderer", renderer, tuple(RENDERERS))
    from ringnav.runner import read_timeseries

    run_dir = Path(run_dir)
    csv = run_dir / "timeseries.csv"
    if not csv.is_file():
        raise ConfigError(
            "run_dir", f"{run_dir} has no timeseries.csv (write one with ringnav run)"
        )
    ring: Ring | None = None
    title = run_dir.name
    meta = run_dir / "scenario.json"
    if meta.is_file():
        values = json.loads(meta.read_text("utf-8"))
        if all(f"reference.{k}" in values for k in ("cx", "cy", "rho")):
            ring = (values["reference.cx"], values["reference.cy"], values["reference.rho"])
        title = str(values.get("scenario.name", title))
    target = run_dir / RENDERERS[renderer] if path is None else Path(path)
    draw = animate
    if renderer == "mujoco":
        from ringnav.viz.mujoco_replay import animate_mujoco as draw
    return draw(read_timeseries(csv), target, ring=ring, title=title, options=options)
