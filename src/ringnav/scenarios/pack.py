"""Pack a batch of scenarios into the arrays the kernels read (:class:`BatchInputs`).

A batch is a base :class:`~ringnav.scenarios.Scenario` plus columns: for each
varied ``section.key`` an array with one value per member. Every member is
checked as the single-run builders check it; a member that would raise
:class:`~ringnav.core.errors.ConfigError` there (a VdP reference started at the ring
centre, a non-positive gain, ...) is marked invalid with that message instead
of stopping the batch.

The packing reads scenarios, so it sits in the configuration layer, above the
batch engine (docs/ARCHITECTURE.md); the record it fills is the engine's own
(:mod:`ringnav.batch.pack`). It is also the sweep-column packer: a column is a
flat ``section.key`` with one value per member, which is why it reads the flat
view of the scenario.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ringnav.batch import layout as L
from ringnav.batch.pack import BatchInputs
from ringnav.controllers.law import kernel_sign_code
from ringnav.core.angles import wrap
from ringnav.core.errors import ConfigError, prefixed
from ringnav.plants.disturbances import PiecewiseConstantRandom
from ringnav.references.base import FloatArray
from ringnav.references.exit import RingExit
from ringnav.references.lanes import LaneChangingVanDerPol
from ringnav.references.registry import EXIT_KEYS, LANE_KEYS, batch_codes, reference_kind
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol
from ringnav.scenarios.engines import BATCH, DESCRIPTIVE, check_batch, check_engine
from ringnav.scenarios.loader import Scenario
from ringnav.scenarios.schema import SCHEMA, key_for
from ringnav.sim.loop import SimConfig

#: Keys a batch may vary per member: those the batch engine models (``engines.BATCH``),
#: in schema order, but ``sim.*`` and ``plant.kind`` (shared by the whole batch) and
#: ``disturbance.function`` (the kernels run the built-in kinds only).
MEMBER_KEYS: tuple[str, ...] = tuple(
    key
    for key in (f"{section}.{name}" for section, names in SCHEMA.items() for name in names)
    if BATCH.models(key)
    and key.partition(".")[0] not in (*DESCRIPTIVE, "sim", "plant")
    and key != "disturbance.function"
)
#: A schedule per member (a tuple of ``(t_start, rho)`` pairs), not a number.
_SCHEDULES = ("maneuver.lanes",)
_CHOICES = {
    "reference.kind": L.REF_CODES,  # the codes come from the registry (see _code)
    "controller.sign": L.SIGN_CODES,
    "disturbance.kind": L.DIST_CODES,
    "reference.direction": {"cw": 1, "ccw": -1},
}


def _code(name: str, value: Any) -> int:
    """The kernels' code of a choice; a clear error for one they do not simulate."""
    if name == "reference.kind":
        reference_kind(value)  # unknown kinds: the registry's error
        codes = batch_codes()
    else:
        codes = _CHOICES[name]
    if value not in codes:
        known = ", ".join(repr(k) for k in codes)
        raise ConfigError(
            name,
            f"{value!r} is not simulated by the batch engine (it runs {known}); "
            "run such scenarios with `ringnav run`",
        )
    code = int(codes[value])
    if name == "reference.kind" and code not in L.KERNEL_REF_CODES:
        implemented = ", ".join(f"{c} ({k})" for k, c in L.REF_CODES.items())
        raise ConfigError(
            name,
            f"{value!r} is registered with batch_code {code}, which no batch kernel "
            f"takes from a registered kind (they take {implemented}); add its branch to "
            "the kernels, or register it with batch_code=None and run it with `ringnav run`",
        )
    if name == "controller.sign":
        kernel_sign_code(value)  # refused when no kernel branch implements it
    return code


def _schedules(base: Scenario, columns: Mapping[str, Any], name: str, n: int) -> NDArray[Any]:
    """One schedule (tuple of pairs) per member, as an object array of shape ``(n,)``."""
    out = np.empty(n, dtype=object)
    if name not in columns:
        for i in range(n):
            out[i] = base.get(name)
        return out
    raw = list(columns[name])
    if len(raw) != n:
        raise ConfigError(name, f"needs one value per member ({n}), got {len(raw)}")
    key = key_for(name)
    for i, v in enumerate(raw):
        out[i] = key.parse(name, v)
    return out


def _column(base: Scenario, columns: Mapping[str, Any], name: str, n: int) -> NDArray[Any]:
    if name in _SCHEDULES:
        return _schedules(base, columns, name, n)
    if name not in columns:
        value = base.get(name)
        if name in _CHOICES or name == "reference.phase":
            return np.full(n, value, dtype=object)
        return np.full(n, np.nan if value is None else value, dtype=np.float64)
    raw = np.asarray(columns[name])
    if raw.shape != (n,):
        raise ConfigError(name, f"needs one value per member ({n}), got shape {raw.shape}")
    key = key_for(name)
    if name in _CHOICES or name == "reference.phase":
        return np.array([key.parse(name, v) for v in raw.tolist()], dtype=object)
    if raw.dtype.kind in "fiu":
        out = raw.astype(np.float64)
        bad = ~np.isfinite(out)
        if np.any(bad):
            raise ConfigError(name, f"must be finite, got {out[bad][0]!r}")
        return out
    parsed = [np.nan if v is None else key.parse(name, v) for v in raw.tolist()]
    return np.array(parsed, dtype=np.float64)


#: Choice keys and the parameter column of their kernel code.
_CODE_COLUMNS: tuple[tuple[str, int], ...] = (
    ("reference.kind", L.REF_KIND),
    ("controller.sign", L.SIGN_MODE),
    ("disturbance.kind", L.DIST_KIND),
    ("reference.direction", L.DSIGN),
)
#: Number keys and their parameter column.
_NUMBER_COLUMNS: tuple[tuple[str, int], ...] = (
    ("reference.mu", L.MU),
    ("reference.eps", L.EPS),
    ("reference.rho", L.RHO),
    ("reference.cx", L.CX),
    ("reference.cy", L.CY),
    ("controller.k1", L.K1),
    ("controller.k2", L.K2),
    ("controller.k3", L.K3),
    ("controller.ks", L.KS),
    ("controller.phi", L.PHI),
    ("disturbance.d1_amplitude", L.A1),
    ("disturbance.d2_amplitude", L.A2),
    ("disturbance.d1_frequency", L.W1),
    ("disturbance.d2_frequency", L.W2),
    ("disturbance.d1_phase", L.P1),
    ("disturbance.d2_phase", L.P2),
    ("disturbance.hold", L.HOLD),
    ("reference.v_max", L.VMAX),
    ("reference.omega_max", L.WMAX),
    ("controller.observer_gain", L.OBS),
)


def _checked_columns(base: Scenario, columns: Mapping[str, ArrayLike] | None) -> dict[str, Any]:
    """The columns, refused unless each is a key the batch engine varies per member."""
    cols = dict(columns or {})
    for name in cols:
        key_for(name)
    # Whether the values matter for some member is checked once for a whole sweep
    # (SweepSpec.check), not chunk by chunk.
    choices = {
        k: set(np.asarray(v).tolist()) if k in BATCH.values else None for k, v in cols.items()
    }
    check_batch(base, choices, relevance=False)
    for name in cols:
        if name not in MEMBER_KEYS:
            raise ConfigError(
                name, f"cannot vary per member; the batch may vary {', '.join(MEMBER_KEYS)}"
            )
    return cols


def _params(c: Mapping[str, Any], n: int) -> FloatArray:
    """The kernels' parameter rows ``(n, N_PARAMS)`` of the member columns ``c``."""
    params = np.zeros((n, L.N_PARAMS))
    for name, col in _CODE_COLUMNS:
        params[:, col] = [_code(name, v) for v in c[name].tolist()]
    for name, col in _NUMBER_COLUMNS:
        params[:, col] = c[name]
    # The implicit law with a drift observer runs as its own kernel law.
    observed = (params[:, L.SIGN_MODE] == L.SIGN_IMPLICIT) & (c["controller.observer_gain"] > 0)
    params[observed, L.SIGN_MODE] = L.SIGN_OBSERVER
    # A VdP reference with a bound set runs governed (its own kernel code).
    governed = (params[:, L.REF_KIND] == L.REF_VDP) & (
        (c["reference.v_max"] > 0) | (c["reference.omega_max"] > 0)
    )
    params[governed, L.REF_KIND] = L.REF_GOVERNED
    _pack_lanes(c, params)
    _pack_exit(c, params)
    return params


def pack(
    base: Scenario, columns: Mapping[str, ArrayLike] | None = None, n: int | None = None
) -> BatchInputs:
    """The batch ``base`` with ``columns[key][i]`` replacing ``key`` for member ``i``.

    Parameters
    ----------
    base : Scenario
        A ``closed-loop`` scenario giving every value not varied.
    columns : mapping of ``section.key`` to array (N,), optional
        Per-member values (keys of :data:`MEMBER_KEYS`).
    n : int, optional
        Number of members (needed only when ``columns`` is empty).

    Raises
    ------
    ConfigError
        For a key that cannot vary per member, a user-function disturbance (the
        batch engine evaluates only the built-in kinds), or a malformed column.
    """
    cols = _checked_columns(base, columns)
    if n is None:
        n = len(next(iter(cols.values()))) if cols else 1
    c = {name: _column(base, cols, name, n) for name in MEMBER_KEYS}
    sim = base.config.sim
    with prefixed("sim"):
        config = SimConfig(t_final=sim.t_final, dt=sim.dt, max_step=sim.max_step)
    errors = _validate(c, n)
    params = _params(c, n)
    q0 = np.stack((c["robot.x0"], c["robot.y0"], c["robot.theta0"]), axis=-1)
    s0 = _reference_start(c, params, q0)
    table, start, length = _tables(c, params, config.t_final, errors)
    valid = np.array([not e for e in errors], dtype=bool)
    # Refused members get harmless numbers; they are never simulated.
    params[~valid] = 0.0
    q0[~valid] = 0.0
    s0[~valid] = 0.0
    return BatchInputs(
        params=params,
        q0=q0,
        s0=s0,
        table=table,
        table_start=start,
        table_len=length,
        valid=valid,
        errors=tuple(errors),
        config=config,
    )


def pack_scenarios(scenarios: Sequence[Scenario]) -> BatchInputs:
    """A batch of whole scenarios that share their ``sim`` section."""
    if not scenarios:
        raise ConfigError("batch", "needs at least one scenario")
    for sc in scenarios:
        check_engine(sc, BATCH)
    base = scenarios[0]
    for sc in scenarios[1:]:
        for k in ("sim.t_final", "sim.dt", "sim.max_step"):
            if sc[k] != base[k]:
                raise ConfigError(k, "must be the same for every member of a batch")
    cols: dict[str, Any] = {}
    for k in MEMBER_KEYS:
        values = [sc.get(k) for sc in scenarios]
        if k in _SCHEDULES:
            cols[k] = values
        else:
            cols[k] = np.array(values, dtype=object)
    return pack(base, cols, len(scenarios))


def _pack_lanes(c: Mapping[str, NDArray[Any]], params: FloatArray) -> None:
    """The lane schedule of each VdP member with lane changes, padded to ``MAX_LANES``."""
    for i, lanes in enumerate(c["maneuver.lanes"].tolist()):
        if not lanes or params[i, L.REF_KIND] != L.REF_VDP or len(lanes) > L.MAX_LANES:
            continue  # refused members (circle, governor, too many lanes) stay as they are
        params[i, L.REF_KIND] = L.REF_LANES
        params[i, L.LANE_DUR] = c["maneuver.lane_change_time"][i]
        last = lanes[-1][1]
        for j in range(L.MAX_LANES):
            t_start, rho = lanes[j] if j < len(lanes) else (0.0, last)
            params[i, L.LANE_T + j] = t_start
            params[i, L.LANE_R + j] = rho


def _pack_exit(c: Mapping[str, NDArray[Any]], params: FloatArray) -> None:
    """The ring exit of each VdP member that has one (``maneuver.exit_angle`` set)."""
    angle = c["maneuver.exit_angle"]
    on = np.isfinite(angle) & np.isin(params[:, L.REF_KIND], (L.REF_VDP, L.REF_LANES))
    params[on, L.EXIT_ON] = 1.0
    params[on, L.EXIT_ANGLE] = angle[on]
    params[on, L.EXIT_AFTER] = c["maneuver.exit_after"][on]
    params[on, L.EXIT_RAMP] = c["maneuver.exit_ramp"][on]


def _note(errors: list[str], where: NDArray[np.bool_], message: Callable[[int], str]) -> None:
    """Give each member in ``where`` the error ``message(i)``, unless it has one already."""
    for i in np.flatnonzero(where):
        errors[i] = errors[i] or message(int(i))


def _fixed(message: str) -> Callable[[int], str]:
    """The same message for every member."""
    return lambda i: message


def _out_of_range(name: str, rule: str, v: NDArray[Any]) -> Callable[[int], str]:
    """``name: must be > 0, got -1.0`` for member ``i``."""
    return lambda i: f"{name}: must be {rule}, got {v[i]!r}"


def _validate(c: Mapping[str, NDArray[Any]], n: int) -> list[str]:
    """Each member's first refusal (``""`` for none), in the order the builders check."""
    errors = [""] * n
    vdp = c["reference.kind"] == "vdp"
    _range_errors(c, n, errors)
    for name in ("reference.x0", "reference.y0"):
        _note(errors, vdp & np.isnan(c[name]), _fixed(f"{name}: is required but not set"))
    with np.errstate(invalid="ignore"):
        at_centre = (
            np.hypot(c["reference.x0"] - c["reference.cx"], c["reference.y0"] - c["reference.cy"])
            <= 1e-9 * c["reference.rho"]
        )
    _note(
        errors,
        vdp & at_centre,
        lambda i: (
            "reference.x0: the reference starts at the ring centre, the oscillator's "
            "unstable equilibrium, and would never move"
        ),
    )
    gain, sign = c["controller.observer_gain"], c["controller.sign"]
    _note(
        errors,
        (gain > 0) & (sign != "implicit"),
        lambda i: (
            "controller.observer_gain: the drift observer needs controller.sign = "
            f"'implicit' (got {sign[i]!r}); set it to 0 to turn it off"
        ),
    )
    _note(
        errors,
        ~(gain < 2.0),
        lambda i: (
            f"controller.observer_gain: must be in (0, 2) for a stable observer, got {gain[i]!r}"
        ),
    )
    bounded = (c["reference.v_max"] > 0) | (c["reference.omega_max"] > 0)
    _note(
        errors,
        ~vdp & bounded,
        lambda i: "reference.v_max: the speed governor applies to kind = 'vdp' only; set it to 0",
    )
    lanes = c["maneuver.lanes"].tolist()
    changes = np.array([bool(x) for x in lanes], dtype=bool)
    _note(errors, changes, lambda i: _lane_error(c, i, lanes[i]))
    _note(errors, np.isfinite(c["maneuver.exit_angle"]), lambda i: _exit_error(c, i))
    seeds = c["disturbance.seed"]
    whole = (seeds >= 0) & (seeds == np.floor(seeds))
    _note(
        errors,
        (c["disturbance.kind"] == "random") & ~whole,
        lambda i: f"disturbance.seed: must be an integer >= 0, got {seeds[i]!r}",
    )
    return errors


def _range_errors(c: Mapping[str, NDArray[Any]], n: int, errors: list[str]) -> None:
    """The ranges the models check (``> 0``, ``>= 0``), where they apply."""
    everywhere = np.ones(n, bool)
    vdp = c["reference.kind"] == "vdp"
    kind = c["disturbance.kind"]
    checks: list[tuple[str, NDArray[np.bool_], str]] = [
        ("reference.rho", everywhere, "> 0"),
        ("reference.mu", everywhere, "> 0"),
        ("reference.eps", vdp, "> 0"),
        ("controller.k1", everywhere, "> 0"),
        ("controller.k2", everywhere, "> 0"),
        ("controller.k3", everywhere, "> 0"),
        ("controller.ks", everywhere, "> 0"),
        ("controller.phi", c["controller.sign"] == "saturation", "> 0"),
        ("disturbance.hold", kind == "random", "> 0"),
        ("reference.v_max", everywhere, ">= 0"),
        ("reference.omega_max", everywhere, ">= 0"),
        ("controller.observer_gain", everywhere, ">= 0"),
    ]
    for ch in ("d1", "d2"):
        checks.append((f"disturbance.{ch}_amplitude", kind != "none", ">= 0"))
        checks.append((f"disturbance.{ch}_frequency", kind == "sinusoid", ">= 0"))
    for name, where, rule in checks:
        v = c[name]
        with np.errstate(invalid="ignore"):
            ok = (v > 0) if rule == "> 0" else (v >= 0)
        _note(errors, where & ~ok, _out_of_range(name, rule, v))


def _lane_error(c: Mapping[str, NDArray[Any]], i: int, lanes: Any) -> str:
    """Why member ``i`` cannot change lanes on the batch engine, or ``""``."""
    if c["reference.kind"][i] != "vdp":
        return "maneuver.lanes: lane changes need reference.kind = 'vdp', not 'circle'"
    if c["reference.v_max"][i] > 0 or c["reference.omega_max"][i] > 0:
        return "maneuver.lanes: lane changes are not available with the speed governor yet"
    if len(lanes) > L.MAX_LANES:
        return (
            f"maneuver.lanes: the batch engine models at most {L.MAX_LANES} lane changes, "
            f"got {len(lanes)}; run such scenarios with `ringnav run`"
        )
    try:  # the checks of the reference model (start times, radii, duration)
        ring = Ring(cx=float(c["reference.cx"][i]), cy=float(c["reference.cy"][i]), rho=1.0)
        with prefixed("maneuver", LANE_KEYS):
            LaneChangingVanDerPol.from_radii(
                base=VanDerPol(mu=1.0, eps=1.0, ring=ring),
                schedule=lanes,
                duration=float(c["maneuver.lane_change_time"][i]),
            )
    except ConfigError as exc:
        return str(exc)
    return ""


def _exit_error(c: Mapping[str, NDArray[Any]], i: int) -> str:
    """Why member ``i`` cannot take the ring exit, or ``""``."""
    if c["reference.kind"][i] != "vdp":
        return "maneuver.exit_angle: exits need reference.kind = 'vdp', not 'circle'"
    if c["reference.v_max"][i] > 0 or c["reference.omega_max"][i] > 0:
        return "maneuver.exit_angle: exits are not available with the speed governor yet"
    try:  # the checks of the reference model (angle, earliest time, ramp)
        with prefixed("maneuver", EXIT_KEYS):
            RingExit(
                ring=VanDerPol(mu=1.0, eps=1.0, ring=Ring(cx=0.0, cy=0.0, rho=1.0)),
                angle=float(c["maneuver.exit_angle"][i]),
                after=float(c["maneuver.exit_after"][i]),
                ramp=float(c["maneuver.exit_ramp"][i]),
            )
    except ConfigError as exc:
        return str(exc)
    return ""


def _reference_start(
    c: Mapping[str, NDArray[Any]], params: FloatArray, q0: FloatArray
) -> FloatArray:
    n = q0.shape[0]
    s0 = np.zeros((n, 2))
    vdp = ~L.phase_members(params[:, L.REF_KIND])  # a phase starts as the circle's
    s0[vdp, 0] = c["reference.x0"][vdp]
    s0[vdp, 1] = c["reference.y0"][vdp]
    for i in np.flatnonzero(~vdp):
        phase = c["reference.phase"][i]
        if phase == "nearest":
            # Circle.nearest_phase, member by member.
            dx, dy = q0[i, 0] - params[i, L.CX], q0[i, 1] - params[i, L.CY]
            phase = 0.0 if np.hypot(dx, dy) == 0.0 else float(np.arctan2(dy, dx))
        s0[i, 0] = float(wrap(float(phase)))
    return s0


def _tables(
    c: Mapping[str, NDArray[Any]], params: FloatArray, horizon: float, errors: list[str]
) -> tuple[FloatArray, NDArray[np.int64], NDArray[np.int64]]:
    n = params.shape[0]
    start = np.zeros(n, dtype=np.int64)
    length = np.ones(n, dtype=np.int64)
    parts = [np.zeros((1, 2))]
    offset = 1
    rand = (params[:, L.DIST_KIND] == L.DIST_RANDOM) & np.array([not e for e in errors])
    for i in np.flatnonzero(rand):
        d = PiecewiseConstantRandom(
            bound=(float(params[i, L.A1]), float(params[i, L.A2])),
            hold=float(params[i, L.HOLD]),
            seed=int(c["disturbance.seed"][i]),
            horizon=horizon,
        )
        tab = np.asarray(d._table)
        parts.append(tab)
        start[i], length[i] = offset, tab.shape[0]
        offset += tab.shape[0]
    return np.concatenate(parts), start, length
