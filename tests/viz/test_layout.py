"""Legends are checked against the data in display coordinates and moved off it."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ringnav.viz.layout import BACKGROUND, drawn, figure_legend_hits, legend_hits, settle_legends


def test_a_line_under_the_legend_is_found_and_the_legend_moves_off_it() -> None:
    fig = Figure(figsize=(5, 4), layout="constrained")
    ax = fig.subplots()
    ax.plot([0, 1], [0.95, 0.95], label="high line")  # runs under an upper legend
    ax.plot([0, 1], [0, 0.05], label="low line")
    ax.set_ylim(0, 1)
    leg = ax.legend(loc="upper right")
    renderer = drawn(fig)
    assert legend_hits(leg, [ax], renderer)  # a segment crossing the box, no vertex inside
    settle_legends(fig)
    assert figure_legend_hits(fig) == {}
    assert leg.get_bbox_to_anchor() is ax.bbox  # a free spot inside the axes was found


def test_a_band_filling_the_axes_gets_headroom_or_goes_outside() -> None:
    for layout in ("constrained", None):
        fig = Figure(figsize=(5, 4), layout=layout)
        ax = fig.subplots()
        t = np.linspace(0, 1, 50)
        ax.fill_between(t, -1, 1, alpha=0.3, label="band")
        ax.plot(t, np.zeros_like(t), label="mean")
        ax.set_ylim(-1, 1)
        ax.margins(0)
        ax.legend(loc="center")
        assert figure_legend_hits(fig)  # the legend sits inside the filled area
        settle_legends(fig)
        assert figure_legend_hits(fig) == {}


def test_background_spans_may_be_covered() -> None:
    fig = Figure(figsize=(5, 4))
    ax = fig.subplots()
    ax.axvspan(0, 1, color="0.8", gid=BACKGROUND)
    ax.plot([0, 1], [0, 0.1], label="data")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.legend(loc="upper right")
    assert figure_legend_hits(fig) == {}
