"""What ``ringnav run`` does with each engine of the table: check, run, write, export.

``ringnav run`` looks up its scenario's engine in the engine table
(:func:`~ringnav.scenarios.engines.engine_for`) and drives it with that engine's
:class:`Driver` (:func:`driver_for`): one robot (the closed-loop engines and the
portrait, :func:`ringnav.drivers.runner.run`) or a fleet (the fleet engine and the
fleet replica, :func:`ringnav.drivers.fleet_run.run_fleet`). The drivers are keyed by
the engines' entries here, as their batch runs are
(:mod:`ringnav.scenarios.batch_runs`): a driver writes files and figures, which the
scenario layer below does not.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ringnav.core.errors import ConfigError
from ringnav.scenarios.engines import FLEET, FLEET_REPLICA, Engine
from ringnav.scenarios.loader import Scenario


def _shown(metrics: Mapping[str, Any], keys: tuple[str, ...]) -> str:
    """``key=value`` of each of ``keys`` that is a finite number (NaN, a time never
    reached, is left out)."""
    shown = [(k, metrics.get(k)) for k in keys]
    return ", ".join(
        f"{k}={v:.4g}"
        for k, v in shown
        if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class Driver:
    """How ``ringnav run`` drives one engine's runs.

    Parameters
    ----------
    what : str
        What the engine runs and writes, for messages
        (``"fleet runs write CSV only (fleet.csv, robot_<i>.csv)"``).
    formats : tuple of str or None
        The ``--format`` values its outputs take (None: every one).
    check_budget : callable
        ``check_budget(scenario)``: refuses a run above the size limits, before it runs.
    run : callable
        ``run(scenario, progress=...) -> result``.
    write_outputs : callable
        ``write_outputs(result, out, figures=..., formats=...) -> paths``.
    write_bag : callable
        ``write_bag(result, path, options) -> BagSummary`` (``ringnav[ros]``).
    animate : callable
        ``animate(result, path) -> AnimationSummary`` (``--animate``).
    summary : tuple of str
        The metrics the one-line summary shows.
    """

    what: str
    formats: tuple[str, ...] | None
    check_budget: Callable[[Scenario], Any]
    run: Callable[..., Any]
    write_outputs: Callable[..., Any]
    write_bag: Callable[..., Any]
    animate: Callable[..., Any]
    summary: tuple[str, ...]

    def check_formats(self, formats: tuple[str, ...]) -> None:
        """Refuse ``--format`` values this driver's outputs do not take (before running)."""
        if self.formats is not None and formats != self.formats:
            raise ConfigError("--format", f"= {','.join(formats)!r}: {self.what}")

    def status_line(self, result: Any) -> tuple[str, str]:
        """The run's status and its summary metrics, ``key=value, ...``."""
        return str(result.trajectory.status), _shown(result.metrics, self.summary)


def _check_budget(sc: Scenario) -> Any:
    from ringnav.drivers.runner import check_budget

    return check_budget(sc)


def _run(sc: Scenario, **kw: Any) -> Any:
    from ringnav.drivers.runner import run

    return run(sc, **kw)


def _write_outputs(result: Any, out: Path, **kw: Any) -> Any:
    from ringnav.drivers.runner import write_outputs

    return write_outputs(result, out, **kw)


def _write_bag(result: Any, path: Path, options: Any) -> Any:
    from ringnav.io.bag import write_run_bag

    return write_run_bag(result, path, options)


def _animate(result: Any, path: Path) -> Any:
    from ringnav.viz.animate import animate_run

    return animate_run(result, path)


def _check_fleet_budget(sc: Scenario) -> Any:
    from ringnav.drivers.fleet_run import check_fleet_budget

    return check_fleet_budget(sc)


def _run_fleet(sc: Scenario, **kw: Any) -> Any:
    from ringnav.drivers.fleet_run import run_fleet

    return run_fleet(sc, **kw)


def _write_fleet_outputs(result: Any, out: Path, *, figures: bool = True, **_: Any) -> Any:
    from ringnav.drivers.fleet_run import write_fleet_outputs

    return write_fleet_outputs(result, out, figures=figures)


def _write_fleet_bag(result: Any, path: Path, options: Any) -> Any:
    from ringnav.drivers.fleet_run import write_fleet_run_bag

    return write_fleet_run_bag(result, path, options)


def _animate_fleet(result: Any, path: Path) -> Any:
    from ringnav.viz.fleet_animate import animate_fleet

    return animate_fleet(result, path)


#: One robot: every engine of the table that ``ringnav run`` runs, but the fleets.
SINGLE = Driver(
    what="single runs write every format",
    formats=None,
    check_budget=_check_budget,
    run=_run,
    write_outputs=_write_outputs,
    write_bag=_write_bag,
    animate=_animate,
    summary=(
        "peak_abs_v",
        "peak_abs_omega",
        "peak_pos_error",
        "time_to_ring",
        "final_radius_error",
    ),
)
#: Several robots on one ring: ``fleet.csv``, ``robot_<i>.csv`` (docs/FLEET.md).
FLEET_DRIVER = Driver(
    what="fleet runs write CSV only (fleet.csv, robot_<i>.csv)",
    formats=("csv",),
    check_budget=_check_fleet_budget,
    run=_run_fleet,
    write_outputs=_write_fleet_outputs,
    write_bag=_write_fleet_bag,
    animate=_animate_fleet,
    summary=(
        "time_to_spacing",
        "final_max_gap_error_deg",
        "min_distance",
        "collisions",
        "filter_activity",
    ),
)
#: Each engine entry's driver; an engine not here drives one robot (:data:`SINGLE`).
DRIVERS: dict[str, Driver] = {FLEET.name: FLEET_DRIVER, FLEET_REPLICA.name: FLEET_DRIVER}


def driver_for(engine: Engine) -> Driver:
    """How ``ringnav run`` drives ``engine``'s runs."""
    return DRIVERS.get(engine.name, SINGLE)
