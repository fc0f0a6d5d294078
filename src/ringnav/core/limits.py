"""Bounded work: estimate a run's or a sweep's size before anything is allocated.

Every estimate is done with Python integers (no int64 overflow) from the
scenario's numbers, and refused above a limit with one line naming the key,
the estimate and how to raise the limit. The limits are read from the
environment at each check, so they apply to the library and the CLI alike:

==========================  ==============  =====================================
variable                    default         what it bounds
==========================  ==============  =====================================
``RINGNAV_MAX_MEMORY``      ``2GiB``        recorded series of one run, and the
                                            random disturbance tables of a run or
                                            of a sweep chunk
``RINGNAV_MAX_STEPS``       ``1000000000``  RK4 steps of one run (calibration
                                            included): the work, not the memory;
                                            for N interacting robots steps x N^2
``RINGNAV_MAX_RUNS``        ``10000000``    runs of one sweep
==========================  ==============  =====================================

An engine of N interacting robots (the fleet; obstacles or an RL environment next)
calls :func:`check_agents`: its pair terms cost N^2 values of memory and N^2 work
per step, and its waits (:func:`check_wait`) are bounded like its steps.

A memory limit may carry a suffix (``512MiB``, ``8GiB``, ``1.5GB``); the others
are plain numbers (``1e10`` is accepted). See ``docs/RELIABILITY.md``.
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass

from ringnav.core.errors import ConfigError, require_nonnegative, require_positive

logger = logging.getLogger(__name__)

MEMORY = "RINGNAV_MAX_MEMORY"
STEPS = "RINGNAV_MAX_STEPS"
RUNS = "RINGNAV_MAX_RUNS"

DEFAULTS: dict[str, int] = {MEMORY: 2 * 1024**3, STEPS: 10**9, RUNS: 10**7}
_SUFFIXES = {
    "": 1,
    "B": 1,
    "K": 1024,
    "KB": 1000,
    "KIB": 1024,
    "M": 1024**2,
    "MB": 1000**2,
    "MIB": 1024**2,
    "G": 1024**3,
    "GB": 1000**3,
    "GIB": 1024**3,
    "T": 1024**4,
    "TB": 1000**4,
    "TIB": 1024**4,
}
#: Bytes per recorded value (float64).
VALUE_BYTES = 8


def limit(name: str) -> int:
    """The current value of the limit ``name`` (an environment variable), as an int."""
    raw = os.environ.get(name, "").strip()
    if not raw:
        return DEFAULTS[name]
    number, unit = raw, ""
    if name == MEMORY:
        stripped = raw.rstrip("BbIiKkMmGgTt")
        number, unit = stripped.strip(), raw[len(stripped) :].strip().upper()
    try:
        value = float(number)
    except ValueError:
        value = float("nan")
    if unit not in _SUFFIXES or not math.isfinite(value) or value < 1:
        allowed = "bytes >= 1, optionally with a suffix such as 512MiB or 8GiB"
        raise ConfigError(
            name, f"must be {allowed if name == MEMORY else 'a number >= 1'}, got {raw!r}"
        )
    return int(value * _SUFFIXES[unit])


def human_bytes(n: int) -> str:
    """``n`` bytes as a short string (KiB, MiB, GiB, ...)."""
    size = float(n)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if size < 1024 or unit == "PiB":
            return f"{size:.0f} {unit}" if unit == "B" else f"{size:.3g} {unit}"
        size /= 1024
    return f"{n} B"  # pragma: no cover


def _human_count(n: int) -> str:
    return str(n) if n < 10**7 else f"{float(n):.3g}"


def ceil_count(field: str, value: float) -> int:
    """``ceil(value)`` as a Python int, refusing a value too large to be a count."""
    if not math.isfinite(value):
        raise ConfigError(field, f"asks for {value!r} steps or samples, too many to count")
    return max(0, math.ceil(value))


def refuse_above(field: str, amount: int, name: str, what: str, hint: str) -> None:
    """Raise :class:`ConfigError` when ``amount`` exceeds the limit ``name``.

    ``what`` describes the estimate (``"records 1e8 samples x 17 signals = 12 GiB"``),
    ``hint`` the usual fix (``"shorten sim.t_final"``).
    """
    cap = limit(name)
    logger.debug("%s: %s against %s = %d", field, what, name, cap)
    if amount <= cap:
        return
    shown = human_bytes(cap) if name == MEMORY else _human_count(cap)
    raise ConfigError(
        field,
        f"{what}, above the limit of {shown}; {hint}, or raise the limit "
        f"with the environment variable {name} (see docs/RELIABILITY.md)",
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class RunEstimate:
    """The size of one simulation, estimated before it runs.

    Attributes
    ----------
    samples : int
        Control samples (control periods + 1).
    substeps : int
        RK4 steps per control period.
    calibration : int
        Control periods of the gyro calibration before the run.
    steps : int
        RK4 steps, calibration included.
    series_bytes : int
        Memory of the recorded series, bytes: ``recorded x signals x 8``.
    table_bytes : int
        Memory of the random disturbance table, bytes.
    recorded : int
        Recorded samples: every ``record_every``-th control sample from the first
        (``sim.record_every``), ``(samples - 1) // record_every + 1``.
    robots : int
        Robots simulated together (1 but for a fleet).
    work : int
        ``steps x robots^2``: the pair terms of N robots cost N^2 per step (``steps``
        for one robot).
    pair_bytes : int
        Memory of the pair terms, bytes: the ``(N, N, ...)`` working arrays of a step and
        any per-pair series kept after the run (0 for one robot).
    """

    samples: int
    substeps: int
    calibration: int
    steps: int
    series_bytes: int
    table_bytes: int
    recorded: int = 0
    robots: int = 1
    work: int = 0
    pair_bytes: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class PairTerms:
    """The robots simulated together in one run and the memory of their pair terms.

    Attributes
    ----------
    robots : int
        Robots simulated together (>= 1).
    pair_values : int
        float64 values per ordered pair in a step's working arrays (``N x N x pair_values``).
    pair_series : int
        Values kept per unordered pair and recorded sample after the run (e.g. the
        pair distances of the metrics).
    working_values : int
        Other float64 values of a step's working arrays.
    field : str
        The key that sets ``robots``, named when the pair terms are refused.
    """

    robots: int = 1
    pair_values: int = 0
    pair_series: int = 0
    working_values: int = 0
    field: str = "fleet.n"

    def __post_init__(self) -> None:
        if self.robots < 1:
            raise ConfigError(self.field, f"must be >= 1 robot, got {self.robots!r}")
        counts = (self.pair_values, self.pair_series, self.working_values)
        if min(counts) < 0:  # the engines' own constants, not a user's key
            raise ValueError(f"pair value counts must be >= 0, got {counts!r}")


#: One robot: no pair terms.
ONE_ROBOT = PairTerms()


def estimate_run(
    t_final: float,
    dt: float,
    max_step: float,
    signals: int,
    calibration_time: float = 0.0,
    hold: float | None = None,
    record_every: int = 1,
    pairs: PairTerms = ONE_ROBOT,
) -> RunEstimate:
    """Estimate a run of ``t_final`` s sampled every ``dt`` s (``signals`` recorded series).

    ``hold`` is the random disturbance's step, s (None: no random table; else one
    table per robot). The counts are Python ints, so no estimate overflows; a
    duration, period or step that is not a positive finite number is refused here
    (the estimate runs before the engines check their settings).

    ``pairs`` says how many robots are simulated together and what their pair
    terms hold (:class:`PairTerms`).
    """
    for name, value in (("sim.t_final", t_final), ("sim.dt", dt), ("sim.max_step", max_step)):
        require_positive(name, value)
    require_nonnegative("estimator.calibration_time", calibration_time)
    if hold is not None:
        require_positive("disturbance.hold", hold)
    periods = ceil_count("sim.t_final", t_final / dt - 1e-9)
    substeps = max(1, ceil_count("sim.max_step", dt / max_step - 1e-9))
    calibration = ceil_count("estimator.calibration_time", calibration_time / dt - 1e-9)
    samples = periods + 1
    recorded = periods // max(1, record_every) + 1
    table = 0 if hold is None else (ceil_count("disturbance.hold", t_final / hold) + 1) * 2
    steps = (periods + calibration) * substeps
    robots = pairs.robots
    kept = robots * (robots - 1) // 2 * recorded * pairs.pair_series
    working = robots * robots * pairs.pair_values + pairs.working_values
    return RunEstimate(
        samples=samples,
        substeps=substeps,
        calibration=calibration,
        steps=steps,
        series_bytes=recorded * signals * VALUE_BYTES,
        table_bytes=robots * table * VALUE_BYTES,
        recorded=recorded,
        robots=robots,
        work=steps * robots * robots,
        pair_bytes=(working + kept) * VALUE_BYTES,
    )


def check_run(
    *,
    t_final: float,
    dt: float,
    max_step: float,
    signals: int,
    calibration_time: float = 0.0,
    hold: float | None = None,
    record_every: int = 1,
    pairs: PairTerms = ONE_ROBOT,
) -> RunEstimate:
    """:func:`estimate_run`, refused above ``RINGNAV_MAX_MEMORY`` or ``RINGNAV_MAX_STEPS``.

    With more than one robot the pair terms' memory and the work ``steps x robots^2``
    are refused too, naming ``pairs.field`` (or ``sim.t_final`` when the kept pair
    series are most of it). Engines of N robots call :func:`check_agents`.
    """
    est = estimate_run(t_final, dt, max_step, signals, calibration_time, hold, record_every, pairs)
    robots = pairs.robots
    every = f" every {record_every}th" if record_every > 1 else ""
    refuse_above(
        "sim.t_final",
        est.series_bytes,
        MEMORY,
        f"{t_final!r} s at sim.dt = {dt!r} records{every} {_human_count(est.recorded)} samples x "
        f"{signals} signals = {human_bytes(est.series_bytes)}",
        "shorten sim.t_final, lengthen sim.dt or raise sim.record_every",
    )
    if hold is not None:
        each = f" for each of {robots} robots" if robots > 1 else ""
        check_table("disturbance.hold", est.table_bytes, f"{hold!r} s over {t_final!r} s{each}")
    if robots > 1:
        _check_pairs(est, pairs.field, pair_series=pairs.pair_series)
    periods = est.samples - 1
    if est.calibration > periods:
        field, hint = "estimator.calibration_time", "shorten estimator.calibration_time"
    elif est.substeps > 1 and est.substeps >= periods:
        field, hint = "sim.max_step", "use a larger sim.max_step"
    else:
        field, hint = "sim.t_final", "shorten sim.t_final"
    refuse_above(
        field,
        est.steps,
        STEPS,
        f"asks for {_human_count(est.steps)} RK4 steps (sim.t_final = {t_final!r}, "
        f"sim.dt = {dt!r}, sim.max_step = {max_step!r}"
        + (f", estimator.calibration_time = {calibration_time!r})" if calibration_time else ")"),
        hint,
    )
    if robots > 1:
        refuse_above(
            pairs.field,
            est.work,
            STEPS,
            f"= {robots} robots: {_human_count(est.steps)} RK4 steps x {robots}^2 robot pairs "
            f"= {_human_count(est.work)} pair-steps of work",
            f"use fewer robots or shorten sim.t_final (the limit counts each step "
            f"{robots}^2 times for the pair terms)",
        )
    return est


def _check_pairs(est: RunEstimate, field: str, *, pair_series: int) -> None:
    """Refuse pair terms (``(N, N, ...)`` arrays, kept pair series) above ``RINGNAV_MAX_MEMORY``."""
    n = est.robots
    kept = n * (n - 1) // 2 * est.recorded * pair_series * VALUE_BYTES
    if kept * 2 > est.pair_bytes:  # the kept series are most of it: the run's length
        field, hint = "sim.t_final", "shorten sim.t_final or use fewer robots"
    else:
        hint = "use fewer robots"
    refuse_above(
        field,
        est.pair_bytes,
        MEMORY,
        f"= {n} robots: their pair terms ({n} x {n} working arrays"
        + (f", {_human_count(n * (n - 1) // 2)} pair series of "
           f"{_human_count(est.recorded)} samples" if pair_series else "")
        + f") need {human_bytes(est.pair_bytes)}",
        hint,
    )  # fmt: skip


def check_agents(
    *,
    robots: int,
    signals_per_robot: int,
    t_final: float,
    dt: float,
    max_step: float,
    pair_values: int,
    pair_series: int = 0,
    working_values: int = 0,
    hold: float | None = None,
) -> RunEstimate:
    """The size check of an engine of ``robots`` interacting robots, before it allocates.

    The hook for every multi-robot engine (the fleet's numpy engine and compiled
    kernel, the fleet replica; the obstacle and RL-environment engines next): the
    recorded series (``robots x signals_per_robot``), one random table per robot, the
    pair terms' memory (``robots^2 x pair_values`` values of working arrays,
    ``working_values`` others, ``pair_series`` kept values per pair and recorded
    sample) and the work ``steps x robots^2``, each refused in one line naming the
    key (``fleet.n`` for the robot count) and the environment variable. Every sample
    is recorded.
    """
    return check_run(
        t_final=t_final,
        dt=dt,
        max_step=max_step,
        signals=robots * signals_per_robot,
        hold=hold,
        pairs=PairTerms(
            robots=robots,
            pair_values=pair_values,
            pair_series=pair_series,
            working_values=working_values,
        ),
    )


def check_wait(field: str, steps: int, what: str, hint: str) -> None:
    """Refuse a wait or an inner loop of a run (e.g. the fleet's arrival prediction at
    admission) of more than ``RINGNAV_MAX_STEPS`` steps: ``what`` says how it is counted."""
    refuse_above(field, steps, STEPS, f"{what} = {_human_count(steps)} RK4 steps", hint)


def check_memory(field: str, nbytes: int, what: str, hint: str) -> None:
    """Refuse ``nbytes`` of arrays (e.g. a sweep chunk's inputs) above ``RINGNAV_MAX_MEMORY``."""
    refuse_above(field, nbytes, MEMORY, f"{what} need {human_bytes(nbytes)}", hint)


def check_table(
    field: str, nbytes: int, what: str, hint: str = "use a longer disturbance.hold"
) -> None:
    """Refuse a random disturbance table of ``nbytes`` above ``RINGNAV_MAX_MEMORY``."""
    refuse_above(
        field,
        nbytes,
        MEMORY,
        f"{what} needs a random disturbance table of {human_bytes(nbytes)}",
        hint,
    )


def check_runs(field: str, runs: int) -> None:
    """Refuse a sweep of more than ``RINGNAV_MAX_RUNS`` runs."""
    refuse_above(
        field,
        runs,
        RUNS,
        f"the sweep has {_human_count(runs)} runs",
        "use fewer grid points or random draws",
    )
