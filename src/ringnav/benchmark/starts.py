"""The fixed set of entry starts of the benchmark."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ringnav.core.angles import wrap
from ringnav.core.errors import ConfigError
from ringnav.references.base import FloatArray
from ringnav.references.ring import Ring, require_ring

#: Headings of a start, relative to the ring: toward the centre, along the ring
#: (the traffic direction, clockwise), and away from the centre.
HEADINGS: tuple[str, ...] = ("toward", "along", "away")


@dataclass(frozen=True, slots=True, kw_only=True)
class StartSet:
    """Robot start poses around a ring: directions x distances x headings.

    Parameters
    ----------
    ring : Ring
        The ring the starts surround (its centre and radius; "along" is the
        clockwise tangent whatever its direction).
    n_directions : int
        Polar angles ``2 pi k / n`` (k = 0..n-1) of the starts around the centre.
    distances : tuple of float
        Distances from the centre in units of ``rho`` (each > 1: outside the ring).
    headings : tuple of str
        Subset of :data:`HEADINGS`.
    offset : float
        Added to every polar angle, rad.
    """

    ring: Ring
    n_directions: int = 8
    distances: tuple[float, ...] = (1.2, 2.0, 4.0)
    headings: tuple[str, ...] = HEADINGS
    offset: float = 0.0

    def __post_init__(self) -> None:
        require_ring("benchmark.ring", self.ring)
        if self.n_directions < 1:
            raise ConfigError("benchmark.n_directions", f"must be >= 1, got {self.n_directions}")
        if not self.distances or any(not d > 1.0 for d in self.distances):
            raise ConfigError(
                "benchmark.distances", f"must be non-empty, each > 1 (rho), got {self.distances}"
            )
        for h in self.headings:
            if h not in HEADINGS:
                raise ConfigError("benchmark.headings", f"must be among {HEADINGS}, got {h!r}")

    def table(self) -> list[dict[str, float | str | int]]:
        """One row per start: ``index, direction_deg, distance, heading, x0, y0, theta0``."""
        rows: list[dict[str, float | str | int]] = []
        for k in range(self.n_directions):
            polar = self.offset + 2.0 * np.pi * k / self.n_directions
            for dist in self.distances:
                for heading in self.headings:
                    r = dist * self.ring.rho
                    x0 = self.ring.cx + r * np.cos(polar)
                    y0 = self.ring.cy + r * np.sin(polar)
                    theta0 = {
                        "toward": polar + np.pi,
                        "along": polar - np.pi / 2,  # clockwise tangent
                        "away": polar,
                    }[heading]
                    rows.append(
                        {
                            "start": len(rows),
                            "polar_deg": round(float(np.degrees(polar)), 3),
                            "distance": float(dist),
                            "heading": heading,
                            "x0": float(x0),
                            "y0": float(y0),
                            "theta0": float(wrap(theta0)),
                        }
                    )
        return rows

    def poses(self) -> FloatArray:
        """The start poses ``(N, 3)``."""
        rows = self.table()
        return np.array([[r["x0"], r["y0"], r["theta0"]] for r in rows], dtype=np.float64)
