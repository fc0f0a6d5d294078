"""The result record of a closed-loop run."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ringnav.core.errors import require_extra
from ringnav.references.base import FloatArray

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

#: The signals every run records, in the column order of ``timeseries.csv``.
SIGNALS: tuple[str, ...] = (
    "t",
    "x",
    "y",
    "theta",
    "x_r",
    "y_r",
    "theta_r",
    "v_r",
    "omega_r",
    "e1",
    "e2",
    "e3",
    "v",
    "omega",
    "d1",
    "d2",
    "V",
)

STATUS_OK = "ok"
STATUS_DIVERGED = "diverged"


@dataclass(frozen=True, slots=True, kw_only=True)
class Event:
    """A discrete event of a run (e.g. a switching-surface crossing)."""

    t: float
    kind: str


@dataclass(frozen=True, kw_only=True)
class Trajectory:
    """A closed-loop run: one sample per control period, time on the last axis.

    ``signals`` maps every name of :data:`SIGNALS` to an array of shape
    ``batch_shape + (n_samples,)``; ``t`` has shape ``(n_samples,)``. ``theta`` and
    ``theta_r`` are continuous (unwrapped); ``e3`` is wrapped to (-pi, pi].
    ``v`` and ``omega`` are the inputs held from this sample to the next.

    Attributes
    ----------
    signals : mapping of name to array
    status : str or array of str
        ``"ok"`` or ``"diverged"`` (per batch member).
    message : str
        Human-readable detail of the status.
    params : mapping
        The flattened scenario (``section.key -> value``) that made the run,
        seeds included, so that it can be replayed.
    events : tuple of Event
        Discrete events (engines that detect them fill this in).
    metrics : mapping or None
        The run's metrics (as :func:`ringnav.metrics.compute_metrics` names them),
        streamed over every control sample, when the signals are decimated
        (``sim.record_every`` > 1) and so cannot give them; None otherwise.
    """

    signals: Mapping[str, FloatArray]
    status: Any = STATUS_OK
    message: str = ""
    params: Mapping[str, Any] = field(default_factory=dict)
    events: tuple[Event, ...] = ()
    metrics: Mapping[str, Any] | None = None

    def __getattr__(self, name: str) -> FloatArray:
        # Signals read as attributes: ``traj.e1``, ``traj.omega``.
        signals = object.__getattribute__(self, "signals")
        if name in signals:
            return signals[name]
        raise AttributeError(name)

    @property
    def t(self) -> FloatArray:
        """Sample times, s."""
        return self.signals["t"]

    @property
    def dt(self) -> float:
        """Control period, s."""
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else 0.0

    @property
    def ok(self) -> bool:
        """True when every member finished without diverging."""
        return bool(np.all(np.asarray(self.status) == STATUS_OK))

    def member(self, index: int | tuple[int, ...]) -> Trajectory:
        """One member of a batch as a single-run :class:`Trajectory`."""
        sig = {k: (v if k == "t" else v[index]) for k, v in self.signals.items()}
        status = np.asarray(self.status)
        return Trajectory(
            signals=sig,
            status=str(status[index]) if status.ndim else str(status),
            message=self.message,
            params=self.params,
            events=self.events,
        )

    def columns(self) -> dict[str, FloatArray]:
        """The signals as 1-D columns (single run only), in :data:`SIGNALS` order."""
        cols = {name: np.asarray(self.signals[name]) for name in SIGNALS}
        if any(c.ndim != 1 for c in cols.values()):
            raise ValueError("columns() needs a single run; use member(i) on a batch")
        return cols

    def to_dataframe(self) -> pd.DataFrame:
        """The signals as a pandas DataFrame (pandas, in the ``sweep`` extra, loads on demand)."""
        pandas = require_extra("pandas", "sweep", field="to_dataframe")
        frame: pd.DataFrame = pandas.DataFrame(self.columns())
        return frame
