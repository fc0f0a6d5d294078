"""Overlaid trajectories of every benchmark method for a few starts."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ringnav.io.outdir import save_figure
from ringnav.viz.figures import draw_ring
from ringnav.viz.layout import settle_legends

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.benchmark.run import BenchmarkResult


def plot_starts(result: BenchmarkResult, polar_deg: float = 135.0) -> list[int]:
    """Indices of the starts to plot: at the polar angle nearest ``polar_deg``, one per
    distance with the first heading, plus the farthest with the last heading."""
    rows = result.start_rows
    polars = np.array([float(r["polar_deg"]) for r in rows])
    gap = np.abs((polars - polar_deg + 180.0) % 360.0 - 180.0)
    best = polars[int(np.argmin(gap))]
    headings = result.starts.headings
    farthest = max(result.starts.distances)
    wanted = [(d, headings[0]) for d in result.starts.distances]
    if headings[-1] != headings[0]:
        wanted.append((farthest, headings[-1]))
    chosen: list[int] = []
    for d, h in wanted:
        for r in rows:
            if r["polar_deg"] == best and r["distance"] == d and r["heading"] == h:
                chosen.append(int(r["start"]))
    return chosen


def save_overlays(result: BenchmarkResult, out: Path) -> list[Path]:
    """One PNG per chosen start: the plane, and the distance from the ring over time."""
    out.mkdir(parents=True, exist_ok=True)
    ring = result.setup.ring
    rho = ring.rho
    rows = result.start_rows
    paths = []
    for i in plot_starts(result):
        row = rows[i]
        fig = Figure(figsize=(13, 5.2), layout="constrained")
        axes = fig.subplots(1, 2)
        draw_ring(axes[0], ring, color="0.3")
        for name, res in result.results.items():
            x, y = res.x[i], res.y[i]
            (line,) = axes[0].plot(x, y, lw=1.2, label=name)
            dist = np.abs(ring.radius_error(x, y))
            axes[1].semilogy(res.t, np.maximum(dist, 1e-5), lw=1.2, color=line.get_color())
        axes[0].plot(row["x0"], row["y0"], "ko", ms=5)
        axes[0].arrow(
            float(row["x0"]),
            float(row["y0"]),
            0.6 * np.cos(float(row["theta0"])),
            0.6 * np.sin(float(row["theta0"])),
            width=0.04,
            color="k",
        )
        axes[0].set_aspect("equal", adjustable="datalim")
        axes[0].set_xlabel("x [m]")
        axes[0].set_ylabel("y [m]")
        axes[0].legend(fontsize=8, loc="best")
        axes[0].grid(True, alpha=0.3)
        axes[0].set_title("(a) paths from the start (arrow: initial heading)")
        axes[1].axhline(0.01 * rho, color="k", ls=":", lw=1, label=f"1 % of rho ({0.01 * rho:g} m)")
        axes[1].set_xlabel("t [s]")
        axes[1].set_ylabel("distance from the ring [m]")
        axes[1].set_title("(b) distance from the ring, every method")
        axes[1].grid(True, alpha=0.3)
        axes[1].legend(fontsize=8)
        fig.suptitle(
            f"Entry benchmark, start {i}: {row['distance']:g} rho from the centre at polar angle "
            f"{row['polar_deg']:g} deg, heading {row['heading']}"
        )
        settle_legends(fig)
        path = out / f"start{i:02d}.png"
        save_figure(fig, path, dpi=100)
        paths.append(path)
    return paths
