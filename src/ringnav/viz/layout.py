"""Legends that cover no data, checked in display coordinates.

:func:`legend_hits` lists the data artists a legend covers (lines and markers by
their segments, filled areas by their outline); :func:`settle_legends` moves
each axes legend to the first corner where it covers nothing, else adds headroom
above the data, else puts it outside the axes. Artists whose ``gid`` is
:data:`BACKGROUND` (shaded time spans, a vector field) may be covered.
:func:`unreadable` lists what a reader would stumble on in a figure (the tests
run it on every kind of PNG figure the package writes).
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.path import Path as MplPath
from matplotlib.transforms import Bbox

#: ``gid`` of artists a legend may cover (shaded spans behind the data).
BACKGROUND = "background"

#: Corners tried, in order, before a legend goes outside its axes.
CORNERS: tuple[Any, ...] = (
    "upper right",
    "upper left",
    "lower right",
    "lower left",
    "center right",
    "center left",
    "upper center",
    "lower center",
)


def shade_stops(ax: Axes, t: np.ndarray, stopped: np.ndarray) -> None:
    """Shade the samples where ``stopped`` (the watchdog stopped the robot) in grey, as
    background (:data:`BACKGROUND`: a legend may cover it)."""
    ax.fill_between(
        t, 0, 1, where=stopped, transform=ax.get_xaxis_transform(), color="0.8", alpha=0.6,
        label="watchdog stop", gid=BACKGROUND,
    )  # fmt: skip


def _segments_hit(xy: np.ndarray, box: Bbox) -> bool:
    """Whether the polyline ``xy`` (display coordinates, (n, 2)) enters ``box``."""
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if xy.size == 0:
        return False
    if xy.shape[0] == 1:
        xy = np.vstack((xy, xy))
    p0, d = xy[:-1], np.diff(xy, axis=0)
    t0 = np.zeros(len(d))
    t1 = np.ones(len(d))
    ok = np.ones(len(d), dtype=bool)
    # Liang-Barsky clipping of every segment against the box at once
    for p, q in (
        (-d[:, 0], p0[:, 0] - box.x0),
        (d[:, 0], box.x1 - p0[:, 0]),
        (-d[:, 1], p0[:, 1] - box.y0),
        (d[:, 1], box.y1 - p0[:, 1]),
    ):
        with np.errstate(divide="ignore", invalid="ignore"):
            r = q / p
        ok &= ~((p == 0) & (q < 0))
        t0 = np.where(p < 0, np.maximum(t0, r), t0)
        t1 = np.where(p > 0, np.minimum(t1, r), t1)
    return bool(np.any(ok & (t0 <= t1)))


def _outline_hit(path: MplPath, box: Bbox) -> bool:
    inside = path.contains_points(box.corners())
    return bool(np.any(inside)) or _segments_hit(np.asarray(path.vertices, dtype=float), box)


def _data_artists(ax: Axes) -> list[Artist]:
    found: list[Artist] = []
    for a in (*ax.lines, *ax.collections, *ax.patches):
        if a.get_visible() and a.get_gid() != BACKGROUND:
            found.append(a)
    return found


def _hits(artist: Artist, box: Bbox) -> bool:
    if isinstance(artist, Line2D):
        data = np.asarray(artist.get_xydata(), dtype=float)
        xy = artist.get_transform().transform(data)
        return _segments_hit(xy, box)
    if isinstance(artist, PolyCollection):
        tr = artist.get_transform()
        return any(_outline_hit(tr.transform_path(p), box) for p in artist.get_paths())
    if isinstance(artist, Patch):
        return _outline_hit(artist.get_transform().transform_path(artist.get_path()), box)
    return False


def legend_hits(legend: Legend, axes: list[Axes], renderer: Any) -> list[Artist]:
    """The data artists of ``axes`` that ``legend``'s box covers (needs a drawn figure)."""
    box = legend.get_window_extent(renderer)
    hit: list[Artist] = []
    for ax in axes:
        if not ax.get_window_extent(renderer).overlaps(box):
            continue
        hit += [a for a in _data_artists(ax) if _hits(a, box)]
    return hit


def drawn(fig: Figure) -> RendererAgg:
    """Lay ``fig`` out (without drawing) and return a renderer for extents."""
    canvas = fig.canvas
    if not isinstance(canvas, FigureCanvasAgg):  # a Figure made without pyplot
        canvas = FigureCanvasAgg(fig)
    renderer = canvas.get_renderer()
    engine = fig.get_layout_engine()
    if engine is not None:
        engine.execute(fig)
    for ax in fig.axes:
        ax.apply_aspect()
    return renderer


def figure_legend_hits(fig: Figure) -> dict[str, list[Artist]]:
    """Every legend of ``fig`` (axes and figure legends) that covers data, with what it covers."""
    renderer = drawn(fig)
    legends = [(ax.get_legend(), list(fig.axes)) for ax in fig.axes] + [
        (leg, list(fig.axes)) for leg in fig.legends
    ]
    found: dict[str, list[Artist]] = {}
    for leg, axes in legends:
        if leg is None:
            continue
        hit = legend_hits(leg, axes, renderer)
        if hit:
            labels = ", ".join(t.get_text() for t in leg.get_texts())
            found[labels] = hit
    return found


def _free_corner(leg: Legend, ax: Axes, renderer: RendererAgg) -> bool:
    """Put ``leg`` in the first corner of :data:`CORNERS` where it covers nothing."""
    if not legend_hits(leg, [ax], renderer):
        return True
    for loc in CORNERS:
        leg.set_loc(loc)
        if not legend_hits(leg, [ax], renderer):
            return True
    return False


def _headroom(leg: Legend, ax: Axes, renderer: RendererAgg) -> bool:
    """Raise the top of a linear y-axis so ``leg`` fits above the data, upper right."""
    if ax.get_yscale() != "linear" or ax.get_aspect() != "auto":
        return False
    frac = leg.get_window_extent(renderer).height / max(ax.bbox.height, 1.0) + 0.04
    if frac > 0.4:
        return False
    y0, y1 = ax.get_ylim()
    ax.set_ylim(y0, y0 + (y1 - y0) / (1.0 - frac))
    leg.set_loc("upper right")
    return not legend_hits(leg, [ax], renderer)


def _place(leg: Legend, ax: Axes, renderer: RendererAgg) -> bool:
    """A free corner, else headroom above the data; False when the legend must go outside."""
    if _free_corner(leg, ax, renderer):
        return True
    if _headroom(leg, ax, renderer):
        return True
    ax.autoscale(axis="y")
    return False


def _inside(leg: Legend, ax: Axes) -> bool:
    return leg.get_bbox_to_anchor() is ax.bbox


def settle_legends(fig: Figure, rounds: int = 3) -> None:
    """Place each axes legend where it covers no data: a free corner, else headroom
    added above the data (linear y only), else outside the axes.

    Call once the figure is complete, before saving. With the constrained layout
    a legend moved outside makes room for itself, the check is repeated on the
    new layout, and the final layout is then kept (saving does not redo it).
    Without a layout engine (fixed margins, cheaper) the right margin is widened
    to fit a legend moved outside.
    """
    if fig.get_layout_engine() is None:
        _settle_fixed(fig)
        return
    for _ in range(rounds):
        renderer = drawn(fig)
        moved = False
        for ax in fig.axes:
            moved = _move_outside(ax, renderer) is not None or moved
        if not moved:
            break
    fig.set_layout_engine("none")


def _move_outside(ax: Axes, renderer: RendererAgg) -> Legend | None:
    """Move the axes' legend outside, to its right, when it covers data inside and no
    free place is found (:func:`_place`); returns the legend moved, else None."""
    leg = ax.get_legend()
    if leg is None or not _inside(leg, ax) or _place(leg, ax, renderer):
        return None
    leg.set_loc("upper left")
    leg.set_bbox_to_anchor((1.02, 1.0), transform=ax.transAxes)
    return leg


def _settle_fixed(fig: Figure) -> None:
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    renderer = canvas.get_renderer()
    for ax in fig.axes:
        ax.apply_aspect()
    need = 0.0
    for ax in fig.axes:
        leg = _move_outside(ax, renderer)
        if leg is not None:
            need = max(need, leg.get_window_extent(renderer).width + 0.03 * fig.bbox.width)
    if need:
        fig.subplots_adjust(right=fig.subplotpars.right - need / fig.bbox.width)


#: A label names its quantity and, in brackets, its unit: "e3 [rad]", never just "[rad]".
LABEL = re.compile(r"\S.*\[[^\]]+\]")


def _has_data(ax: Axes) -> bool:
    return bool(ax.lines or ax.collections or ax.images or ax.patches)


def _x_labelled(ax: Axes) -> bool:
    if LABEL.match(ax.get_xlabel()):
        return True
    siblings = ax.get_shared_x_axes().get_siblings(ax)
    return any(LABEL.match(other.get_xlabel()) for other in siblings if other is not ax)


def unreadable(fig: Figure) -> list[str]:
    """What a reader would stumble on: axes without a quantity-and-unit label on x and y
    ("e3 [rad]", not "[rad]"; a stacked axis may take x from the axis it shares), colorbars
    without one, and legends that cover data (:func:`figure_legend_hits`). Empty when fine.
    """
    found = []
    for i, ax in enumerate(fig.axes):
        if hasattr(ax, "_colorbar"):  # a colorbar: its label is on the long axis
            cb = ax._colorbar
            label = cb.ax.get_ylabel() if cb.orientation == "vertical" else cb.ax.get_xlabel()
            if not LABEL.match(label):
                found.append(f"colorbar {i}: label {label!r}")
            continue
        if not _has_data(ax):
            continue
        if not LABEL.match(ax.get_ylabel()):
            found.append(f"axes {i} ({ax.get_title()!r}): y label {ax.get_ylabel()!r}")
        if not _x_labelled(ax):
            found.append(f"axes {i} ({ax.get_title()!r}): x label {ax.get_xlabel()!r}")
    for labels, hit in figure_legend_hits(fig).items():
        found.append(f"legend [{labels}] covers {len(hit)} data artists")
    return found
