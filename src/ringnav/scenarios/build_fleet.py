"""Turn a ``scenario.kind = 'fleet'`` scenario into a :class:`~ringnav.fleet.Fleet` and its starts.

The checks that need the ring are made here, before anything runs: robots
that do not fit on the ring (``fleet.n`` and ``reference.rho``), a safety
margin that makes the target spacing infeasible (``fleet.margin``), and
starts closer than the safe distance (``fleet.starts``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ringnav.core.errors import ConfigError, prefixed
from ringnav.fleet import Fleet, SafetyFilter
from ringnav.plants.disturbances import (
    Disturbance,
    PiecewiseConstantRandom,
    Sinusoidal,
)
from ringnav.references.base import FloatArray
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol
from ringnav.scenarios.build import build_controller, build_ring
from ringnav.scenarios.config import RandomDisturbance, SinusoidDisturbance
from ringnav.scenarios.fields import values_of
from ringnav.scenarios.fleet_section import FleetSection
from ringnav.scenarios.loader import Scenario

#: Random starts are drawn until they keep the safe distance; give up after this many draws.
MAX_DRAWS = 10_000
#: The fields of :class:`~ringnav.fleet.Fleet` that ``[fleet]`` sets, by the same name.
FLEET_FIELDS = (
    *("coupling", "gain", "max_scale", "radius", "v_limit", "omega_limit"),
    *("join_band", "join_phase", "join_time", "hold_gap"),
)


@dataclass(frozen=True, slots=True, kw_only=True)
class FleetSetup:
    """A fleet and where it starts: poses ``q0`` ``(N, 3)``, oscillator states ``s0`` ``(N, 2)``."""

    fleet: Fleet
    q0: FloatArray
    s0: FloatArray


def check_fits(cfg: FleetSection, ring: Ring) -> None:
    """Refuse more robots than fit, and a margin that makes the target spacing infeasible."""
    d = cfg.safe_distance
    circumference = 2.0 * math.pi * ring.rho
    if cfg.n * d > circumference:
        fits = int(circumference // d)
        raise ConfigError(
            "fleet.n", f"{cfg.n} robots {d:.3g} m apart (2 (fleet.radius {cfg.radius} m + "
            f"fleet.margin {cfg.margin} m)) need {cfg.n * d:.3g} m of ring, more than its "
            f"circumference 2 pi reference.rho = {circumference:.3g} m; at most {fits} fit "
            "(fewer robots, a smaller fleet.margin or a larger reference.rho)",
        )  # fmt: skip
    gaps = cfg.gaps if cfg.spacing == "gaps" else (2.0 * math.pi / cfg.n,) * cfg.n
    if cfg.n < 2:
        return
    smallest = min(gaps)
    chord = 2.0 * ring.rho * math.sin(min(smallest, math.pi) / 2.0)
    if chord < d:
        raise ConfigError(
            "fleet.margin", f"= {cfg.margin} m makes the target spacing infeasible: the "
            f"smallest target gap {smallest:.4g} rad is a chord of {chord:.3g} m on the ring, "
            f"less than 2 (fleet.radius + fleet.margin) = {d:.3g} m",
        )  # fmt: skip


def fleet_starts(cfg: FleetSection, ring: Ring) -> FloatArray:
    """The robots' start poses ``(N, 3)``: explicit, or seeded random in the annulus or box."""
    d = cfg.safe_distance
    if cfg.starts:
        q0 = np.array(cfg.starts, dtype=np.float64)
        dist = np.hypot(*(q0[:, None, :2] - q0[None, :, :2]).transpose(2, 0, 1))
        np.fill_diagonal(dist, np.inf)
        i, j = np.unravel_index(int(np.argmin(dist)), dist.shape)
        if dist[i, j] < d:
            raise ConfigError(
                "fleet.starts", f"robots {min(i, j)} and {max(i, j)} start {dist[i, j]:.3g} m "
                f"apart, closer than 2 (fleet.radius + fleet.margin) = {d:.3g} m",
            )  # fmt: skip
        return q0
    field, bounds = cfg.random_region()
    rng = np.random.default_rng(cfg.start_seed)
    poses: list[tuple[float, float, float]] = []
    for _ in range(MAX_DRAWS):
        if cfg.start_region == "annulus":
            lo, hi = bounds
            r = math.sqrt(rng.uniform(lo * lo, hi * hi))  # uniform in area
            a = rng.uniform(-math.pi, math.pi)
            x, y = ring.cx + r * math.cos(a), ring.cy + r * math.sin(a)
        else:
            x0, x1, y0, y1 = bounds
            x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        theta = rng.uniform(-math.pi, math.pi)
        if math.hypot(x - ring.cx, y - ring.cy) < 1e-6 * ring.rho:
            continue  # the oscillator's equilibrium
        if all(math.hypot(x - p[0], y - p[1]) >= d for p in poses):
            poses.append((x, y, theta))
            if len(poses) == cfg.n:
                return np.array(poses)
    raise ConfigError(
        field, f"could not place {cfg.n} robots {d:.3g} m apart in it after {MAX_DRAWS} "
        "draws; make it larger or the fleet smaller",
    )  # fmt: skip


def _disturbances(sc: Scenario, cfg: FleetSection) -> tuple[Disturbance, ...]:
    with prefixed("disturbance", {"horizon": "sim.t_final"}):
        return _each_disturbance(sc, cfg)


def _each_disturbance(sc: Scenario, cfg: FleetSection) -> tuple[Disturbance, ...]:
    kind = sc.config.disturbance.select()
    if kind is None:
        return ()
    scale = cfg.disturbance_scale or (1.0,) * cfg.n
    out: list[Disturbance] = []
    for i in range(cfg.n):
        a = scale[i]
        if isinstance(kind, SinusoidDisturbance):
            amp = (a * kind.amplitude[0], a * kind.amplitude[1])
            out.append(Sinusoidal(amplitude=amp, frequency=kind.frequency, phase=kind.phase))
        elif isinstance(kind, RandomDisturbance):
            seed = cfg.seeds[i] if cfg.seeds else kind.seed + i
            bound = (a * kind.bound[0], a * kind.bound[1])
            out.append(PiecewiseConstantRandom(
                bound=bound, hold=kind.hold, seed=seed, horizon=sc.config.sim.t_final
            ))  # fmt: skip
        else:
            raise ConfigError(
                "disturbance.kind", "the fleet engine models 'none', 'sinusoid' and 'random'"
            )
    return tuple(out)


def build_fleet(sc: Scenario) -> FleetSetup:
    """The fleet of ``[fleet]``, ``[reference]`` and ``[controller]``, and its starts.

    Each robot's reference starts at the robot's own position.
    """
    cfg = sc.config.fleet
    ring = build_ring(sc)
    kind = sc.config.reference
    if kind.kind != "vdp":
        raise ConfigError("reference.kind", "a fleet tracks VdP references; set it to 'vdp'")
    check_fits(cfg, ring)
    q0 = fleet_starts(cfg, ring)
    with prefixed("reference"):
        vdp = VanDerPol(mu=kind.mu, eps=kind.eps, ring=ring)
    try:
        s0 = np.stack([vdp.initial_state(float(x), float(y)) for x, y in q0[:, :2]])
    except ConfigError as exc:
        raise ConfigError("fleet.starts", exc.detail) from None
    with prefixed("fleet", {"rate": "barrier_rate", "v_max": "reference.v_max",
                            "omega_max": "reference.omega_max"}):  # fmt: skip
        return FleetSetup(fleet=_fleet(sc, cfg, vdp), q0=q0, s0=s0)


def _fleet(sc: Scenario, cfg: FleetSection, vdp: VanDerPol) -> Fleet:
    kind = sc.config.reference
    safety = None
    if cfg.safety:
        safety = SafetyFilter(
            safe_distance=cfg.safe_distance, lookahead=cfg.lookahead, rate=cfg.barrier_rate,
            v_limit=cfg.v_limit, omega_limit=cfg.omega_limit,
        )  # fmt: skip
    return Fleet(
        oscillator=vdp,
        controller=build_controller(sc),
        v_max=kind.v_max,
        omega_max=kind.omega_max,
        gaps=cfg.gaps if cfg.spacing == "gaps" else None,
        safety=safety,
        disturbances=_disturbances(sc, cfg),
        **values_of(cfg, FLEET_FIELDS),
    )


__all__ = ["FleetSetup", "build_fleet", "check_fits", "fleet_starts"]
