"""What both GIF renderers share: options, frame selection, the view, the robot's outline.

:mod:`ringnav.viz.animate` (matplotlib) and :mod:`ringnav.viz.mujoco_replay`
(MuJoCo's renderer) build on this module; neither imports the other at import time.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from ringnav.core.errors import ConfigError, require_fields
from ringnav.io.outdir import atomic_path
from ringnav.references.base import FloatArray
from ringnav.references.ring import Ring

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
        Pixels per inch: the GIF is ``size * dpi`` pixels square (default 640 x 640).
    """

    fps: float = 20.0
    max_frames: int = 200
    duration: float | None = None
    trail: float | None = None
    body_length: float = 0.23
    body_width: float = 0.12
    min_body_fraction: float = 0.05
    size: float = 6.4
    dpi: int = 100

    def __post_init__(self) -> None:
        require_fields(
            self,
            positive=("fps", "duration", "trail", "body_length", "body_width", "size"),
            optional=("duration", "trail"),
        )
        if isinstance(self.max_frames, bool) or not isinstance(self.max_frames, int):
            raise ConfigError("max_frames", f"must be an integer >= 2, got {self.max_frames!r}")
        if self.max_frames < 2:
            raise ConfigError("max_frames", f"must be >= 2, got {self.max_frames}")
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


def float_signals(signals: Mapping[str, object]) -> dict[str, FloatArray]:
    """The run's signals as float64 arrays (``Trajectory.signals`` or a CSV's columns)."""
    return {k: np.asarray(v, dtype=np.float64) for k, v in signals.items()}


def trail_samples(t: FloatArray, points: int) -> np.ndarray:
    """At most ``points`` sample indices evenly spread over the run: the trails' points."""
    return np.unique(np.rint(np.linspace(0, t.size - 1, min(t.size, points))).astype(int))


def trail_window(t: FloatArray, fine: np.ndarray, k: int, trail: float | None) -> np.ndarray:
    """The trail drawn at sample ``k``: the ``fine`` samples up to ``k`` and no more than
    ``trail`` s before it (``None``: the whole past), then ``k`` itself."""
    start = -np.inf if trail is None else t[k] - trail
    return np.append(fine[(fine <= k) & (t[fine] >= start)], k)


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
        cx, cy, rho = ring.cx, ring.cy, ring.rho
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
    """Write frames as a looping GIF at ``fps`` (GIF timing has 10 ms steps).

    Written through a temporary name and renamed, so an interrupted write leaves
    no partial GIF.
    """
    with atomic_path(Path(path)) as tmp:
        images[0].save(
            tmp,
            save_all=True,
            append_images=images[1:],
            duration=round(1000.0 / fps),
            loop=0,
            disposal=1,
        )
