"""Reference kinds by name: what ``reference.kind`` may be, and how each is built.

One entry per kind: a builder from the scenario's values to a
:class:`~ringnav.references.base.Reference`, the reference's start state, and
the code of the kind in the batch kernels (``None``: the batch engine does not
simulate it and refuses it with a clear error). This is the one list of kinds:
the choices of the scenario key ``reference.kind`` are :data:`REFERENCE_NAMES`
(a live view of :data:`REFERENCE_KINDS`), and
:func:`ringnav.scenarios.build.build_reference`,
:func:`~ringnav.scenarios.build.reference_start` and :func:`ringnav.scenarios.pack.pack`
look kinds up here; an unknown name is a :class:`~ringnav.core.errors.ConfigError`
naming the known ones. See ``docs/EXTENDING.md`` for adding a kind.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, overload

from ringnav.core.errors import ConfigError, prefixed
from ringnav.references.base import Direction, FloatArray, Reference
from ringnav.references.circle import Circle, circle_kernel_rate, circle_kernel_signals
from ringnav.references.exit import RingExit
from ringnav.references.governor import GovernedVanDerPol
from ringnav.references.lanes import LaneChangingVanDerPol
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol

#: Codes of the kinds the batch kernels simulate (``batch.layout.REF_KIND``).
BATCH_VDP, BATCH_CIRCLE = 0, 1
#: The codes the batch packer gives the VdP reference with the speed governor and with
#: lane changes (``batch.layout.REF_GOVERNED``, ``REF_LANES``): no kind may take them.
BATCH_GOVERNED, BATCH_LANES = 2, 3
#: The ``[reference]`` numbers a kind's kernel formulas may read (:class:`KernelKind`'s
#: ``fields``); each has a column in the batch layout (``batch.layout.FIELD_COLUMNS``).
KERNEL_FIELDS: tuple[str, ...] = ("mu", "eps")
#: Most fields a kind's kernel formulas read.
MAX_KERNEL_FIELDS = 4


class ReferenceValues(Protocol):
    """The ``[reference]`` values a kind reads (``ScenarioConfig.reference``)."""

    @property
    def mu(self) -> float: ...
    @property
    def eps(self) -> float: ...
    @property
    def rho(self) -> float: ...
    @property
    def cx(self) -> float: ...
    @property
    def cy(self) -> float: ...
    @property
    def direction(self) -> Direction: ...
    @property
    def x0(self) -> float | None: ...
    @property
    def y0(self) -> float | None: ...
    @property
    def phase(self) -> float | str: ...
    @property
    def v_max(self) -> float: ...
    @property
    def omega_max(self) -> float: ...


class ManeuverValues(Protocol):
    """The ``[maneuver]`` values a kind reads (``ScenarioConfig.maneuver``)."""

    @property
    def lanes(self) -> tuple[tuple[float, float], ...]: ...
    @property
    def lane_change_time(self) -> float: ...
    @property
    def exit_angle(self) -> float | None: ...
    @property
    def exit_after(self) -> float: ...
    @property
    def exit_ramp(self) -> float: ...


class Values(Protocol):
    """The typed scenario a kind is built from (a :class:`~ringnav.scenarios.ScenarioConfig`):
    its sections by name, each field by its name (``values.reference.rho``)."""

    @property
    def reference(self) -> ReferenceValues: ...
    @property
    def maneuver(self) -> ManeuverValues: ...


#: ``start(values, reference, (x, y) of the robot) -> the reference's start state``.
Start = Callable[[Values, Any, tuple[float, float]], FloatArray]


@dataclass(frozen=True, slots=True, kw_only=True)
class KernelKind:
    """How the batch kernels simulate a kind: its formulas on the kernels' state.

    The kernels carry a reference state of two numbers ``(sa, sb)`` and call, with
    plain floats (or arrays, in the numpy kernel)::

        signals(sa, sb, cx, cy, rho, s, a) -> (x_r, y_r, theta_r, v_r, omega_r)
        rate(sa, sb, cx, cy, rho, s, a) -> (d sa / dt, d sb / dt)

    ``(cx, cy, rho)`` is the ring, ``s`` +1 (cw) or -1 (ccw) and ``a`` a tuple of
    :data:`MAX_KERNEL_FIELDS` floats: the values of ``fields`` (names of the
    ``[reference]`` section from :data:`KERNEL_FIELDS`), in order, then zeros. Plain
    arithmetic through :mod:`ringnav.core.elementary`, as the model formulas are: numba
    compiles them into the kernels and the interpreter runs them as they are.

    Parameters
    ----------
    signals, rate : callable
        The reference's outputs and the time derivative of its state.
    fields : tuple of str
        The ``[reference]`` values the formulas read, in the order of ``a``.
    phase : bool
        True when the state is a phase ``sa`` (``sb`` unused): the kernels wrap it
        to (-pi, pi] after each control period and start it as the circle's
        (``reference.phase``, or the robot's polar angle); False for a position
        ``(sa, sb)`` started at ``(reference.x0, reference.y0)``.
    """

    signals: Callable[..., tuple[Any, Any, Any, Any, Any]]
    rate: Callable[..., tuple[Any, Any]]
    fields: tuple[str, ...] = ()
    phase: bool = True

    def __post_init__(self) -> None:
        unknown = [f for f in self.fields if f not in KERNEL_FIELDS]
        if unknown or len(self.fields) > MAX_KERNEL_FIELDS:
            raise ConfigError(
                "reference.kind",
                f"kernel fields {self.fields!r}: at most {MAX_KERNEL_FIELDS} of "
                f"{KERNEL_FIELDS!r} (the [reference] numbers with a batch column)",
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class ReferenceKind:
    """How to build one kind of reference.

    Parameters
    ----------
    build : callable
        ``build(values) -> Reference``; ``values`` is the typed scenario
        (``scenario.config``): ``values.reference.rho`` is ``reference.rho``.
    start : callable
        ``start(values, reference, robot_xy) -> state``: the start state of the
        reference ``build`` returned, for a robot starting at ``robot_xy``.
    batch_code : int or None
        The kind's code in the batch kernels, or None if they do not simulate it.
    kernel : KernelKind or None
        The formulas the batch kernels run for ``batch_code``. The VdP reference's
        are the kernels' own (with its governor, lane changes and exit); a kind with
        a ``batch_code`` and no ``kernel`` is refused when a batch is packed.
    """

    build: Callable[[Values], Reference]
    start: Start
    batch_code: int | None = None
    kernel: KernelKind | None = None


#: The ``[maneuver]`` keys of the lane-change model's fields and of the ring exit's.
LANE_KEYS = {"schedule": "lanes", "duration": "lane_change_time"}
EXIT_KEYS = {"angle": "exit_angle", "after": "exit_after", "ramp": "exit_ramp"}
#: The circle's rate is ``reference.mu``.
CIRCLE_KEYS = {"rate": "mu"}


def _ring(values: Values) -> dict[str, Any]:
    with prefixed("reference"):
        ring = Ring(
            rho=values.reference.rho,
            cx=values.reference.cx,
            cy=values.reference.cy,
            direction=values.reference.direction,
        )
    return {"ring": ring}


def _maneuvers(values: Values) -> tuple[Any, Any]:
    """``(lanes, exit_angle)`` of ``[maneuver]``."""
    return values.maneuver.lanes, values.maneuver.exit_angle


def _vdp(values: Values) -> Reference:
    """The VdP reference, governed, or changing lanes and/or exiting (``[maneuver]``)."""
    ring = _ring(values)
    with prefixed("reference"):
        vdp = VanDerPol(mu=values.reference.mu, eps=values.reference.eps, **ring)
    v_max, omega_max = values.reference.v_max, values.reference.omega_max
    lanes, exit_angle = _maneuvers(values)
    if v_max or omega_max:
        if lanes or exit_angle is not None:
            raise ConfigError(
                "maneuver", "lane changes and exits are not available with the speed governor yet"
            )
        with prefixed("reference"):
            return GovernedVanDerPol(
                oscillator=vdp, v_max=v_max or None, omega_max=omega_max or None
            )
    circulate: VanDerPol | LaneChangingVanDerPol = vdp
    if lanes:
        with prefixed("maneuver", LANE_KEYS):
            circulate = LaneChangingVanDerPol.from_radii(
                base=vdp, schedule=lanes, duration=values.maneuver.lane_change_time
            )
    if exit_angle is None:
        return circulate
    with prefixed("maneuver", EXIT_KEYS):
        return RingExit(
            ring=circulate,
            angle=exit_angle,
            after=values.maneuver.exit_after,
            ramp=values.maneuver.exit_ramp,
        )


def _vdp_start(values: Values, ref: Any, robot_xy: tuple[float, float]) -> FloatArray:
    """The VdP state at ``(reference.x0, reference.y0)``, inside a maneuver's state."""
    x0, y0 = values.reference.x0, values.reference.y0
    if x0 is None or y0 is None:
        raise ConfigError("reference.x0", "is required but not set (the VdP reference's start)")
    with prefixed("reference"):
        if isinstance(ref, RingExit):
            ring = ref.ring.base if isinstance(ref.ring, LaneChangingVanDerPol) else ref.ring
            return ref.initial_state(ring.initial_state(x0, y0))
        if isinstance(ref, LaneChangingVanDerPol):
            return ref.base.initial_state(x0, y0)
        return ref.initial_state(x0, y0)


def _circle(values: Values) -> Reference:
    lanes, exit_angle = _maneuvers(values)
    if lanes or exit_angle is not None:
        raise ConfigError(
            "maneuver", "lane changes and exits need reference.kind = 'vdp', not 'circle'"
        )
    ring = _ring(values)
    with prefixed("reference", CIRCLE_KEYS):
        return Circle(rate=values.reference.mu, **ring)


def _circle_start(values: Values, ref: Any, robot_xy: tuple[float, float]) -> FloatArray:
    """The circle's phase: ``reference.phase``, or the robot's polar angle (``nearest``)."""
    phase = values.reference.phase
    if phase == "nearest":
        phase = ref.nearest_phase(*robot_xy)
    with prefixed("reference"):
        return ref.initial_state(float(phase))


REFERENCE_KINDS: dict[str, ReferenceKind] = {
    "vdp": ReferenceKind(build=_vdp, start=_vdp_start, batch_code=BATCH_VDP),
    "circle": ReferenceKind(
        build=_circle,
        start=_circle_start,
        batch_code=BATCH_CIRCLE,
        kernel=KernelKind(signals=circle_kernel_signals, rate=circle_kernel_rate, fields=("mu",)),
    ),
}


class KindNames(Sequence[str]):
    """The names of the registered kinds, in order, read live from :data:`REFERENCE_KINDS`
    (the choices of ``reference.kind``: a kind registered later is a valid choice)."""

    def __init__(self, kinds: dict[str, ReferenceKind]) -> None:
        self._kinds = kinds

    @overload
    def __getitem__(self, i: int) -> str: ...
    @overload
    def __getitem__(self, i: slice) -> Sequence[str]: ...
    def __getitem__(self, i: int | slice) -> str | Sequence[str]:
        return tuple(self._kinds)[i]

    def __len__(self) -> int:
        return len(self._kinds)

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._kinds))

    def __contains__(self, name: object) -> bool:
        # a TOML list or table is not a kind (and is not hashable): False, not a TypeError
        return isinstance(name, str) and name in self._kinds

    def __repr__(self) -> str:
        return repr(tuple(self._kinds))


#: The choices of ``reference.kind``.
REFERENCE_NAMES = KindNames(REFERENCE_KINDS)


def register_reference(name: str, kind: ReferenceKind) -> None:
    """Add (or replace) the reference kind ``name``: also a choice of ``reference.kind``.

    A ``batch_code`` another kind holds, or one of the VdP reference's variants
    (:data:`BATCH_GOVERNED`, :data:`BATCH_LANES`), is a :class:`ConfigError`.
    """
    code = kind.batch_code
    if code is not None:
        taken = {e.batch_code: k for k, e in REFERENCE_KINDS.items() if k != name}
        taken |= {BATCH_GOVERNED: "vdp (governed)", BATCH_LANES: "vdp (lane changes)"}
        if code in taken:
            raise ConfigError(
                "reference.kind",
                f"{name!r}: batch_code {code} is taken by {taken[code]!r}; pick another",
            )
    REFERENCE_KINDS[name] = kind


def reference_kind(name: str) -> ReferenceKind:
    """The entry of ``name``; a :class:`ConfigError` naming the known kinds if there is none."""
    try:
        return REFERENCE_KINDS[name]
    except KeyError:
        known = ", ".join(repr(k) for k in REFERENCE_KINDS)
        raise ConfigError(
            "reference.kind", f"unknown kind {name!r}; registered kinds: {known}"
        ) from None


def batch_codes() -> Mapping[str, int]:
    """``{name: code}`` of the kinds the batch kernels simulate."""
    return {k: e.batch_code for k, e in REFERENCE_KINDS.items() if e.batch_code is not None}


def kernel_kinds() -> dict[int, KernelKind]:
    """``{code: formulas}`` of the kinds whose kernel formulas are registered (all but
    the VdP reference, whose branches are the kernels' own)."""
    return {
        e.batch_code: e.kernel
        for e in REFERENCE_KINDS.values()
        if e.batch_code is not None and e.kernel is not None
    }
