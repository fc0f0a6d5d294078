"""Entry from any start within 4 rho into a circulating fleet: the check of docs/FLEET.md.

The single-robot benchmark (:mod:`ringnav.benchmark`) enters the ring from starts up
to 4 rho from its centre. Here the last robot of a merge scenario (``fleet-merge``:
four robots circulating, one entering) starts from seeded points spread uniformly
over the disc of radius ``4 rho``, with seeded headings; each start is one fleet run.
Per start: collisions, the closest pair, and what the merge costs the circulating
robots (the largest deceleration and slow-down of their references, the largest
speed the filter took off them) against the documented bound :func:`merge_bound`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ringnav.core.errors import ConfigError
from ringnav.drivers.fleet_run import run_fleet
from ringnav.references.base import FloatArray
from ringnav.scenarios.loader import Scenario, load_scenario

#: The radius of the start disc, in units of rho (the single-robot benchmark's farthest start).
ENTRY_RADIUS = 4.0


@dataclass(frozen=True, kw_only=True)
class EntryCase:
    """One start of the entering robot and what its merge did.

    ``peak_deceleration`` (m/s^2), ``peak_slowdown`` (m/s) and ``peak_filter_speed_cut``
    (m/s) are over the circulating robots (every robot but the last) for the whole run:
    the largest ``-dv_r/dt``, ``mu rho - v_r`` and ``v_nom - v``. ``joined_at`` is when
    the entering robot was first heard (s; nan: not within the run).
    """

    start: tuple[float, float, float]
    collisions: int
    min_distance: float
    peak_deceleration: float
    peak_slowdown: float
    peak_filter_speed_cut: float
    joined_at: float
    time_to_spacing: float


def merge_bound(sc: Scenario) -> float:
    """The documented bound on a circulating reference's deceleration, m/s^2.

    ``2 K c mu rho`` while every neighbour is on the cycle, plus the join term
    ``(K / d) join_phase rho / join_time`` (``d = 2`` ring neighbours, ``N - 1`` all).
    """
    k, c = float(sc.config.fleet.gain), float(sc.config.fleet.max_scale)
    mu, rho = float(sc.config.reference.mu), float(sc.config.reference.rho)
    n = int(sc.config.fleet.n)
    d = 2 if sc.config.fleet.coupling == "neighbours" else max(1, n - 1)
    join_time = float(sc.config.fleet.join_time)
    join = (
        (k / d) * float(sc.config.fleet.join_phase) * rho / join_time if join_time > 0 else math.inf
    )
    return 2.0 * k * c * mu * rho + join


def entry_starts(
    n: int, seed: int, *, rho: float, centre: tuple[float, float], keep_clear: FloatArray,
    clearance: float,
) -> FloatArray:  # fmt: skip
    """``n`` seeded poses ``(x, y, theta)`` uniform over the disc of radius ``4 rho``.

    Points closer than ``clearance`` to any of ``keep_clear`` ``(M, 2)`` (the circulating
    robots' starts) are drawn again; headings are uniform in ``[-pi, pi)``.
    """
    if n < 1:
        raise ConfigError("starts", f"needs at least 1 start, got {n}")
    rng = np.random.default_rng(seed)
    out: list[tuple[float, float, float]] = []
    while len(out) < n:
        r = ENTRY_RADIUS * rho * math.sqrt(rng.uniform())
        a, theta = rng.uniform(-math.pi, math.pi, size=2)
        x, y = centre[0] + r * math.cos(a), centre[1] + r * math.sin(a)
        if np.all(np.hypot(keep_clear[:, 0] - x, keep_clear[:, 1] - y) >= clearance):
            out.append((x, y, float(theta)))
    return np.asarray(out)


def entry_check(
    n_starts: int, *, seed: int = 0, scenario: str = "fleet-merge", sets: Sequence[str] = (),
) -> tuple[float, list[EntryCase]]:  # fmt: skip
    """``(bound, cases)``: the merge scenario once per seeded start of its last robot."""
    base = load_scenario(scenario, list(sets))
    fleet, ref = base.config.fleet, base.config.reference
    circ = np.asarray(fleet.starts, dtype=np.float64)[:-1]
    if circ.size == 0:
        raise ConfigError("fleet.starts", "the entry check needs explicit starts (>= 2 robots)")
    clearance = 2.0 * (fleet.radius + fleet.margin)
    starts = entry_starts(
        n_starts, seed, rho=ref.rho, centre=(ref.cx, ref.cy),
        keep_clear=circ[:, :2], clearance=clearance,
    )  # fmt: skip
    mu_rho = ref.mu * ref.rho
    cases = []
    for start in starts:
        all_starts = [list(map(float, p)) for p in circ] + [list(map(float, start))]
        sc = load_scenario(scenario, [*sets, f"fleet.starts={all_starts}"])
        res = run_fleet(sc)
        traj, m = res.trajectory, res.metrics
        t, v_r = traj.t, traj.signals["v_r"][:-1]
        decel = -np.diff(v_r, axis=1) / np.diff(t) if t.size > 1 else np.zeros((1, 1))
        cut = traj.signals["v_nom"][:-1] - traj.signals["v"][:-1]
        heard = np.flatnonzero(traj.signals["heard"][-1] > 0.0)
        cases.append(
            EntryCase(
                start=(float(start[0]), float(start[1]), float(start[2])),
                collisions=int(m["collisions"]),
                min_distance=float(m["min_distance"]),
                peak_deceleration=max(0.0, float(np.nanmax(decel))),
                peak_slowdown=max(0.0, float(np.nanmax(mu_rho - v_r))),
                peak_filter_speed_cut=max(0.0, float(np.nanmax(cut))),
                joined_at=float(t[heard[0]]) if heard.size else math.nan,
                time_to_spacing=float(m["time_to_spacing"]),
            )
        )
    return merge_bound(base), cases
