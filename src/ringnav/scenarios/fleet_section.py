"""``[fleet]``: several robots on one ring (``scenario.kind = 'fleet'``).

Each robot tracks its own Van der Pol reference (``[reference]``) with the law
of ``[controller]``; ``[fleet]`` gives the robots' starts, the spacing target
and its phase coordination, the robots' size and the safety filter. The checks
that need the ring (robots that do not fit, a margin that makes the target
spacing infeasible, overlapping starts) are made when the fleet is built
(:mod:`ringnav.scenarios.build_fleet`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Literal, get_args

from ringnav.core.errors import ConfigError, require_finite
from ringnav.fleet.model import Spacing
from ringnav.fleet.phase import COUPLINGS, Coupling
from ringnav.scenarios.fields import not_negative, setting

Pose = tuple[float, float, float]
#: Where seeded random starts are drawn (``fleet.start_annulus``, ``fleet.start_box``).
StartRegion = Literal["annulus", "box"]

#: Tolerance on ``sum(fleet.gaps) == 2 pi``, rad.
GAP_SUM_TOLERANCE = 1e-6
#: What the random starts of each region need, for the message that asks for it.
_REGION_NEEDS = {
    "start_annulus": "an annulus need [r_min, r_max], m, e.g. [1.0, 6.0]",
    "start_box": "a box need [x_min, x_max, y_min, y_max], m",
}


@dataclass(frozen=True, slots=True, kw_only=True)
class FleetSection:
    """``[fleet]``: N robots on the ring of ``[reference]``, each with its own reference.

    Lengths in m, angles in rad, rates in 1/s. See docs/FLEET.md for the law.
    """

    SECTION: ClassVar[str] = "fleet"

    n: int = setting("int", doc="number of robots (>= 1)")
    starts: tuple[Pose, ...] = setting(
        "poses", (), "explicit starts [[x, y, theta], ...], m, m, rad (empty: seeded random)"
    )
    start_region: StartRegion = setting(
        "choice", "annulus", "seeded random starts: in an annulus or a box", get_args(StartRegion)
    )
    start_annulus: tuple[float, ...] = setting(
        "numbers", (), "random starts: [r_min, r_max] about the ring centre, m"
    )
    start_box: tuple[float, ...] = setting(
        "numbers", (), "random starts: [x_min, x_max, y_min, y_max], m"
    )
    start_seed: int = setting("int", 0, "seed of the random starts (>= 0)")
    spacing: Spacing = setting(
        "choice", "splay", "target: evenly spaced, or the explicit fleet.gaps", get_args(Spacing)
    )
    gaps: tuple[float, ...] = setting(
        "numbers", (), "spacing = 'gaps': robot i+1 follows robot i by gaps[i], rad (sum 2 pi)"
    )
    coupling: Coupling = setting(
        "choice", "neighbours", "who each robot hears: ring neighbours or all", COUPLINGS
    )
    gain: float = setting("number", 0.5, "phase-consensus gain K, 1/s (>= 0; 0: no spacing)")
    max_scale: float = setting(
        "number", 0.3, "bound c of the time scaling: lambda in [1 - c, 1 + c] (0 <= c < 1)"
    )
    join_band: float = setting(
        "number", 0.05, "a robot is heard once its reference is within join_band rho of the ring"
    )
    join_phase: float = setting(
        "number", 0.1, "... and, once another is heard, within join_phase rad of its slot (> 0)"
    )
    join_time: float = setting("number", 5.0, "seconds a joining robot's weight ramps to 1 (>= 0)")
    hold_gap: float = setting(
        "number", 0.0, "admission: entering references wait hold_gap m off the ring until their "
        "slot comes by, m (>= 0; 0: none)",
    )  # fmt: skip
    radius: float = setting("number", 0.15, "robot footprint radius, m (> 0)")
    margin: float = setting("number", 0.05, "safety margin added to each footprint, m (>= 0)")
    safety: bool = setting("bool", True, "the CBF safety filter on (v, omega)")
    barrier_rate: float = setting("number", 3.0, "CBF class-K rate gamma, 1/s (> 0)")
    lookahead: float = setting(
        "number", 0.05, "CBF projection point ahead of the axle, m (0 < l <= margin)"
    )
    v_limit: float = setting("number", 0.0, "robot input limit |v|, m/s (0: none)")
    omega_limit: float = setting("number", 0.0, "robot input limit |omega|, rad/s (0: none)")
    seeds: tuple[int, ...] = setting(
        "ints", (), "per-robot disturbance seeds (empty: disturbance.seed + i)"
    )
    disturbance_scale: tuple[float, ...] = setting(
        "numbers", (), "per-robot factor on the [disturbance] amplitudes (empty: all 1)"
    )

    def __post_init__(self) -> None:
        if self.n < 1:
            raise ConfigError("n", f"must be >= 1 (a fleet has at least one robot), got {self.n}")
        self._per_robot()
        if self.starts:
            self._no_random_starts()
        else:
            self._start_regions()
        self._gaps()
        self._ranges()

    def _per_robot(self) -> None:
        """The per-robot lists: one entry per robot (or none), seeds and scales >= 0."""
        n = self.n
        if self.starts and len(self.starts) != n:
            raise ConfigError("starts", f"needs one pose per robot ({n}), got {len(self.starts)}")
        for name in ("seeds", "disturbance_scale"):
            values = getattr(self, name)
            if values and len(values) != n:
                raise ConfigError(name, f"needs one value per robot ({n}), got {len(values)}")
        if any(s < 0 for s in self.seeds):
            raise ConfigError("seeds", f"must be >= 0, got {list(self.seeds)}")
        if any(a < 0 for a in self.disturbance_scale):
            raise ConfigError("disturbance_scale", f"must be >= 0, got {self.disturbance_scale}")

    def _no_random_starts(self) -> None:
        """With explicit starts, the keys of the random starts keep their defaults."""
        for name, default in (("start_region", "annulus"), ("start_annulus", ()),
                              ("start_box", ()), ("start_seed", 0)):  # fmt: skip
            if getattr(self, name) != default:
                raise ConfigError(
                    name, f"= {getattr(self, name)!r} has no effect with explicit "
                    "fleet.starts; remove one of them",
                )  # fmt: skip

    def _start_regions(self) -> None:
        """The random starts' annulus ``[r_min, r_max]`` and box ``[x_min, x_max, y_min,
        y_max]``, when given, are well formed."""
        if self.start_annulus:
            if len(self.start_annulus) != 2:
                raise ConfigError("start_annulus", f"needs [r_min, r_max], m, got "
                                  f"{list(self.start_annulus)}")  # fmt: skip
            lo, hi = self.start_annulus
            if not 0.0 < lo < hi:
                raise ConfigError("start_annulus", f"needs 0 < r_min < r_max, got [{lo}, {hi}]")
        if self.start_box:
            if len(self.start_box) != 4:
                raise ConfigError("start_box", "needs [x_min, x_max, y_min, y_max], m, got "
                                  f"{list(self.start_box)}")  # fmt: skip
            x0, x1, y0, y1 = self.start_box
            if not (x0 < x1 and y0 < y1):
                raise ConfigError("start_box", f"needs x_min < x_max and y_min < y_max, got "
                                  f"{list(self.start_box)}")  # fmt: skip

    def _gaps(self) -> None:
        """``spacing = 'gaps'`` has one positive gap per robot, summing to a full turn; other
        spacings have none."""
        if self.spacing != "gaps":
            if self.gaps:
                raise ConfigError(
                    "gaps", "applies to spacing = 'gaps' only; remove it or set spacing"
                )
            return
        if len(self.gaps) != self.n:
            raise ConfigError(
                "gaps", f"spacing = 'gaps' needs one gap per robot ({self.n}), got "
                f"{len(self.gaps)}",
            )  # fmt: skip
        if min(self.gaps) <= 0.0:
            raise ConfigError("gaps", f"every gap must be > 0 rad, got {list(self.gaps)}")
        total = math.fsum(self.gaps)
        if abs(total - 2.0 * math.pi) > GAP_SUM_TOLERANCE:
            raise ConfigError(
                "gaps", f"must sum to a full turn, 2 pi = {2.0 * math.pi:.6f} rad, got "
                f"{total:.6f} rad",
            )  # fmt: skip

    def _ranges(self) -> None:
        """The numbers' ranges, and the lookahead within the margin when the filter is on."""
        for name in ("gain", "margin", "v_limit", "omega_limit", "join_time", "hold_gap"):
            not_negative(name, getattr(self, name))
        for name in ("radius", "barrier_rate", "lookahead", "join_band", "join_phase"):
            require_finite(name, getattr(self, name))
            if not getattr(self, name) > 0.0:
                raise ConfigError(name, f"must be > 0, got {getattr(self, name)!r}")
        if not 0.0 <= self.max_scale < 1.0:
            raise ConfigError(
                "max_scale", f"must be in [0, 1) (lambda stays > 0), got {self.max_scale!r}"
            )
        if self.safety and self.lookahead > self.margin:
            raise ConfigError(
                "lookahead", f"must be <= fleet.margin = {self.margin} m so that the barrier on "
                f"the projection points keeps the footprints apart, got {self.lookahead}",
            )  # fmt: skip
        if self.start_seed < 0:
            raise ConfigError("start_seed", f"must be >= 0, got {self.start_seed}")

    def random_region(self) -> tuple[str, tuple[float, ...]]:
        """``(field, bounds)`` of the seeded random starts; refused when not given."""
        name = "start_annulus" if self.start_region == "annulus" else "start_box"
        bounds: tuple[float, ...] = getattr(self, name)
        if not bounds:
            raise ConfigError(
                f"fleet.{name}", f"random starts in {_REGION_NEEDS[name]} (or give fleet.starts)"
            )
        return f"fleet.{name}", bounds

    @property
    def safe_distance(self) -> float:
        """The centre distance the filter keeps, ``2 (radius + margin)``, m."""
        return 2.0 * (self.radius + self.margin)
