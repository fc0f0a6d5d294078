"""Figures of the batch studies (entry map, disturbance bound, gain sensitivity)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap, LogNorm, Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from ringnav.io.outdir import save_figure
from ringnav.references.ring import Ring
from ringnav.viz.layout import settle_legends

LABELS = {
    "peak_pos_error": "peak |e1| + |e2| [m]",
    "peak_abs_omega": "peak |omega| [rad/s]",
    "peak_abs_v": "peak |v| [m/s]",
    "time_to_ring": "time to ring [s]",
    "iae_pos_5s": "IAE of |e1| + |e2| over 5 s [m s]",
    "final_radius_error": "final radius error [m]",
    "ultimate_abs_e1": "ultimate |e1| [m]",
    "ultimate_abs_sin_e3": "ultimate |sin e3| [-]",
}

X0, Y0 = "start x0 [m]", "start y0 [m]"


def _ring(ax: Axes, ring: Ring) -> None:
    cx, cy, rho = ring.cx, ring.cy, ring.rho
    a = np.linspace(0, 2 * np.pi, 256)
    ax.plot(cx + rho * np.cos(a), cy + rho * np.sin(a), color="white", lw=1.0)
    ax.plot(cx + rho * np.cos(a), cy + rho * np.sin(a), color="black", lw=0.5, ls="--")
    ax.set_aspect("equal")


def _norm(values: Sequence[np.ndarray], name: str) -> Normalize:
    finite = np.concatenate([v[np.isfinite(v)] for v in values])
    if finite.size == 0:
        return Normalize(0, 1)
    if name == "time_to_ring":
        return Normalize(0.0, float(np.max(finite)) or 1.0)
    pos = finite[finite > 0]
    lo = float(np.min(pos)) if pos.size else 1e-3
    hi = float(np.max(finite))
    return LogNorm(lo, max(hi, lo * 1.01))


def entry_map_figures(data: Mapping[str, Any], out: Path) -> list[Path]:
    """One heatmap sheet per heading and a sheet of the failure regions."""
    x, y, ring = data["x"], data["y"], data["ring"]
    metrics, fails, masked = data["metrics"], data["fails"], data["masked"]
    refs = ("vdp", "circle")
    titles = {"vdp": "VdP reference (starts at the robot)", "circle": "circle (nearest, same dir.)"}
    written: list[Path] = []
    for heading in ("toward-centre", "along-ring"):
        fig = Figure(figsize=(9, 16), layout="constrained")
        axes = fig.subplots(4, 2)
        for row, name in enumerate(
            ("peak_pos_error", "peak_abs_omega", "peak_abs_v", "time_to_ring")
        ):
            norm = _norm([metrics[r][heading][name] for r in refs], name)
            for col, ref in enumerate(refs):
                ax = axes[row, col]
                z = np.ma.masked_invalid(metrics[ref][heading][name])
                mesh = ax.pcolormesh(x, y, z, norm=norm, cmap="viridis", shading="nearest")
                f = fails[ref][heading]
                if np.any(f):
                    ax.contourf(
                        x, y, f.astype(float), levels=[0.5, 1.5], colors="none", hatches=["xxx"]
                    )
                    ax.contour(x, y, f.astype(float), levels=[0.5], colors="red", linewidths=0.8)
                _ring(ax, ring)
                if row == 0:
                    ax.set_title(titles[ref], fontsize=9)
                ax.set_xlabel(X0, fontsize=8)
                ax.set_ylabel(Y0, fontsize=8)
            fig.colorbar(mesh, ax=axes[row, :], label=LABELS[name], shrink=0.9)
        fig.suptitle(
            f"Entry map, heading {heading} (t_final = {data['t_final']:g} s; hatched: fails to"
            " reach the ring)",
            fontsize=10,
        )
        path = out / f"entry_map_{heading}.png"
        save_figure(fig, path, dpi=110)
        written.append(path)
    fig = Figure(figsize=(9, 9), layout="constrained")
    axes = fig.subplots(2, 2)
    cmap = ListedColormap(["#e8f4e8", "#d62728", "#333333"])
    for i, ref in enumerate(refs):
        for j, heading in enumerate(("toward-centre", "along-ring")):
            ax = axes[i, j]
            code = np.where(masked, 2, np.where(fails[ref][heading], 1, 0))
            ax.pcolormesh(x, y, code, cmap=cmap, vmin=-0.5, vmax=2.5, shading="nearest")
            _ring(ax, ring)
            n_fail = int(np.sum(fails[ref][heading]))
            ax.set_title(f"{ref}, {heading}: {n_fail} failing starts", fontsize=9)
            ax.set_xlabel(X0, fontsize=8)
            ax.set_ylabel(Y0, fontsize=8)
    fig.suptitle("Where each reference fails to reach the ring (red; black: masked centre)")
    path = out / "entry_map_failures.png"
    save_figure(fig, path, dpi=110)
    written.append(path)
    return written


def disturbance_bound_figure(data: Mapping[str, Any], out: Path) -> Path:
    """Measured ultimate |e1| and |sin e3| against D with the bound of (34)."""
    D, ks = data["D"], data["ks"]
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, name, bound in (
        (axes[0], "ultimate_abs_e1", data["bound_e1"]),
        (axes[1], "ultimate_abs_sin_e3", data["bound_sin_e3"]),
    ):
        for kind, style in (("sinusoid", "o-"), ("random", ".")):
            vals = data["measured"][kind][name]
            dd = np.broadcast_to(D[:, None], vals.shape) if vals.ndim == 2 else D
            ax.plot(np.ravel(dd), np.ravel(vals), style, ms=4, label=f"measured, {kind}")
            bad = data["failed"][kind]
            if np.any(bad):
                ax.plot(
                    np.ravel(dd)[np.ravel(bad)],
                    np.zeros(int(np.sum(bad))),
                    "rx",
                    label=f"diverged / not bounded, {kind}",
                )
        ax.plot(D, bound, "k--", label="bound from (34)")
        if name == "ultimate_abs_e1":
            chatter = ks * data["dt"]
            ax.axhline(chatter, color="tab:green", lw=0.8, ls=":")
            ax.text(
                D[0],
                chatter,
                " ks * dt (sampled-sign chatter)",
                color="tab:green",
                va="bottom",
                fontsize=7,
            )
        ax.axvline(ks, color="grey", lw=1)
        ax.text(ks, ax.get_ylim()[1] * 0.95, " D = ks", color="grey", va="top")
        ax.set_yscale("symlog", linthresh=1e-4)
        ax.set_ylim(bottom=0.0)
        ax.set_xlabel("disturbance bound D [m/s on d1, rad/s on d2]")
        ax.set_ylabel(LABELS[name])
        ax.legend(fontsize=7)
    fig.suptitle("Ultimate bound against the residual set (34); second half of each run")
    settle_legends(fig)
    path = out / "disturbance_bound.png"
    save_figure(fig, path, dpi=110)
    return path


def gains_figure(data: Mapping[str, Any], out: Path) -> Path:
    """Each metric against a scale factor on each gain (the others at the paper's values)."""
    names = data["metric_names"]
    fig = Figure(figsize=(13, 7), layout="constrained")
    axes = fig.subplots(2, (len(names) + 1) // 2)
    for ax in np.ravel(axes)[len(names) :]:
        ax.remove()
    for ax, name in zip(np.ravel(axes), names, strict=False):
        for gain in ("k1", "k2", "k3", "ks"):
            ax.plot(data["factor"], data["metrics"][gain][name], "o-", ms=3, label=gain)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xticks([0.25, 0.5, 1.0, 2.0, 4.0], ["1/4", "1/2", "1", "2", "4"])
        ax.axvline(1.0, color="grey", lw=0.8)
        ax.set_xlabel("gain / paper value [-]")
        ax.set_ylabel(LABELS.get(name, name))
        ax.legend(fontsize=7)
    fig.suptitle(f"Sensitivity to the gains around the paper's values ({data['base']})")
    settle_legends(fig)
    path = out / "gains.png"
    save_figure(fig, path, dpi=110)
    return path
