"""Fleet episodes in the compiled batch engine: one episode a member, its robots inside it.

:func:`pack_episode` turns a :class:`~ringnav.fleet.Fleet` and its starts into the
numbers of :func:`ringnav.fleet.kernel.run_episode`; :func:`simulate_episodes` runs
many of them (grouped by their number of robots) on the compiled kernel
(:mod:`ringnav.fleet.kernel_numba`, ``ringnav[fast]``) or, with
``backend="numpy"``, on the same source interpreted (slow; for checks).

What the kernel does not model is refused with one line naming the field: the
drift observer (``controller.observer_gain``), a disturbance other than none,
sinusoid or random (or robots with different kinds or holds), and input limits
of the law that differ from those of the filter.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ringnav.batch.layout import DIST_NONE, DIST_RANDOM, DIST_SINUSOID
from ringnav.batch.single import has_numba
from ringnav.controllers.law import SlidingModeController, kernel_sign_code
from ringnav.core.errors import ConfigError, require_extra
from ringnav.core.progress import Progress
from ringnav.fleet import kernel as K
from ringnav.fleet.model import Fleet
from ringnav.fleet.simulate import FLEET_SIGNALS, FleetTrajectory
from ringnav.plants.disturbances import PiecewiseConstantRandom, Sinusoidal
from ringnav.references.base import FloatArray
from ringnav.sim.loop import SimConfig
from ringnav.sim.trajectory import STATUS_OK

Backend = Literal["auto", "numba", "numpy"]

#: The metrics of an episode row, in column order (those of ``fleet_metrics``).
EPISODE_METRICS: tuple[str, ...] = K.KERNEL_METRICS


@dataclass(frozen=True, kw_only=True)
class Episode:
    """The kernel's inputs for one episode (see :func:`ringnav.fleet.kernel.run_episode`)."""

    params: np.record
    q0: FloatArray
    s0: FloatArray
    order: np.ndarray
    psi0: FloatArray
    delta: FloatArray
    target: FloatArray
    dpar: FloatArray
    table: FloatArray
    tstart: np.ndarray
    tlen: np.ndarray

    @property
    def n_robots(self) -> int:
        """N."""
        return int(self.q0.shape[0])

    def arrays(self) -> K.EpisodeArrays:
        """The kernel's arrays of this episode."""
        return K.EpisodeArrays(
            self.q0, self.s0, self.order, self.psi0, self.delta, self.target, self.dpar,
            self.table, self.tstart, self.tlen,
        )  # fmt: skip


def _disturbance_rows(fleet: Fleet, n: int) -> tuple[float, float, FloatArray, FloatArray, Any]:
    """``(kind, hold, dpar, table, (tstart, tlen))`` of the robots' disturbances."""
    dpar = np.zeros((n, 6))
    tstart = np.zeros(n, dtype=np.int64)
    tlen = np.ones(n, dtype=np.int64)
    ds = fleet.disturbances
    if not ds:
        return float(DIST_NONE), 1.0, dpar, np.zeros((1, 2)), (tstart, tlen)
    if len(ds) != n:
        raise ConfigError("fleet.seeds", f"needs one disturbance per robot ({n}), got {len(ds)}")
    if all(isinstance(d, Sinusoidal) for d in ds):
        for r, d in enumerate(ds):
            assert isinstance(d, Sinusoidal)
            dpar[r] = (*d.amplitude, *d.frequency, *d.phase)
        return float(DIST_SINUSOID), 1.0, dpar, np.zeros((1, 2)), (tstart, tlen)
    if all(isinstance(d, PiecewiseConstantRandom) for d in ds):
        holds = {d.hold for d in ds if isinstance(d, PiecewiseConstantRandom)}
        if len(holds) != 1:
            raise ConfigError(
                "disturbance.hold", "the compiled fleet kernel needs one hold for every robot"
            )
        parts = [np.zeros((1, 2))]
        offset = 1
        for r, d in enumerate(ds):
            assert isinstance(d, PiecewiseConstantRandom)
            tab = np.asarray(d._table)
            parts.append(tab)
            tstart[r], tlen[r] = offset, tab.shape[0]
            offset += tab.shape[0]
        return float(DIST_RANDOM), holds.pop(), dpar, np.concatenate(parts), (tstart, tlen)
    raise ConfigError(
        "disturbance.kind",
        "the compiled fleet kernel models 'none', 'sinusoid' or 'random', the same for every robot",
    )


#: The filter's numbers in the record of a fleet without one (unused; its ``lookahead`` and
#: ``rate`` 1.0).
_NO_FILTER = {"safe_distance": 0.0, "lookahead": 1.0, "rate": 1.0}


def pack_episode(fleet: Fleet, q0: FloatArray, s0: FloatArray) -> Episode:
    """The kernel's numbers for ``fleet`` started from poses ``q0`` and oscillator states ``s0``."""
    q0 = np.ascontiguousarray(q0, dtype=np.float64)
    s0 = np.ascontiguousarray(s0, dtype=np.float64)
    n = q0.shape[0]
    if q0.shape != (n, 3) or s0.shape != (n, 2):
        raise ConfigError(
            "fleet.starts", f"need (N, 3) poses and (N, 2) references, got {q0.shape}, {s0.shape}"
        )
    ctrl = fleet.controller
    if not isinstance(ctrl, SlidingModeController):
        raise ConfigError(
            "controller.observer_gain",
            f"the compiled fleet kernel models the law (26)-(27) without the drift observer "
            f"(got {type(ctrl).__name__}); set it to 0 or run the fleet with `ringnav run`",
        )
    safety = fleet.safety
    if safety is not None and (
        safety.v_limit != fleet.v_limit or safety.omega_limit != fleet.omega_limit
    ):
        raise ConfigError(
            "fleet.v_limit", "the compiled fleet kernel needs the filter's input box to be the "
            "law's input limits (fleet.v_limit, fleet.omega_limit)",
        )  # fmt: skip
    dkind, hold, dpar, table, (tstart, tlen) = _disturbance_rows(fleet, n)
    # Every field of the record is a field of the model's: the model functions' numbers
    # (FleetParams), the law's gains, the fleet's and the filter's fields (by name), and
    # the codes of the choices.
    params = K.EpisodeParams(
        **fleet.fleet_params()._asdict(),
        **{name: float(getattr(ctrl.gains, name)) for name in K.GAIN_FIELDS},
        **{name: float(getattr(fleet, name)) for name in K.FLEET_FIELDS},
        **{name: float(getattr(safety, name)) if safety is not None else _NO_FILTER[name]
           for name in K.FILTER_FIELDS},
        phi=ctrl.phi or 0.0,
        sign_mode=kernel_sign_code(ctrl.sign),  # refused when no kernel branch has it
        filter_on=0.0 if safety is None else 1.0, dist_kind=dkind, hold=hold,
    )  # fmt: skip
    p = K.param_record(params)
    order, psi0, delta = fleet.slots(s0)
    return Episode(
        params=p, q0=q0, s0=s0, order=np.asarray(order, dtype=np.int64),
        psi0=np.asarray(psi0, dtype=np.float64), delta=np.asarray(delta, dtype=np.float64),
        target=np.asarray(fleet.target_gaps(n), dtype=np.float64), dpar=dpar, table=table,
        tstart=tstart, tlen=tlen,
    )  # fmt: skip


def simulate_fleet_compiled(
    fleet: Fleet, q0: FloatArray, s0: FloatArray, config: SimConfig, *,
    params: Mapping[str, Any] | None = None, progress: Progress | None = None,
) -> FleetTrajectory | None:  # fmt: skip
    """:func:`ringnav.fleet.simulate_fleet` on the compiled kernel, or None when it cannot run it.

    The compiled path of ``ringnav run`` for fleets (as :func:`ringnav.batch.single.simulate_single`
    is for single runs): None without numba, for another ``sim.method`` or ``sim.record_every``,
    and for what :func:`pack_episode` refuses (the numpy loop runs those). The record has every
    signal of :data:`~ringnav.fleet.FLEET_SIGNALS`; ``V`` is the law's own Lyapunov function of
    the recorded errors, so the metrics are computed from it as from the numpy loop's.
    """
    if not has_numba() or config.method != "sampled" or config.record_every != 1:
        return None
    try:
        episode = pack_episode(fleet, q0, s0)
    except ConfigError:
        return None
    rec, _, status = record_episode(episode, config, backend="numba")
    n = config.n_steps
    signals = {
        name: np.ascontiguousarray(rec[:, :, j].T) for j, name in enumerate(K.RECORD_SIGNALS)
    }
    e = np.stack([signals[name] for name in ("e1", "e2", "e3")], axis=-1)
    signals["V"] = np.asarray(fleet.controller.lyapunov(e))
    message = "completed"
    if status != STATUS_OK:
        last = int(np.sum(np.isfinite(signals["heard"][0]))) - 1  # the diverged sample
        message = (
            f"diverged at t = {last * config.dt:g} s (non-finite state or beyond "
            f"{config.divergence_radius:g} m)"
        )
    if progress is not None:
        progress(n, n)
    safety = fleet.safety
    return FleetTrajectory(
        t=np.asarray(np.arange(n + 1) * config.dt, dtype=np.float64),
        signals={name: signals[name] for name in FLEET_SIGNALS},
        order=episode.order, target_gaps=episode.target, radius=fleet.radius,
        safe_distance=None if safety is None else safety.safe_distance, status=status,
        message=message, params=dict(params or {}),
    )  # fmt: skip


def _timing(config: SimConfig) -> K.Timing:
    if config.method != "sampled":
        raise ConfigError("sim.method", "the fleet is a sampled-data loop; set it to 'sampled'")
    return K.Timing(config.n_steps, config.dt, config.substeps, config.divergence_radius)


def resolve_backend(backend: Backend) -> str:
    """``numba`` or ``numpy`` (``auto``: numba when installed)."""
    if backend == "auto":
        try:
            import numba  # noqa: F401
        except ImportError:
            return "numpy"
        return "numba"
    if backend not in ("numba", "numpy"):
        raise ConfigError("--backend", f"must be auto, numba or numpy, got {backend!r}")
    if backend == "numba":
        require_extra("numba", "fast", field="backend")
    return backend


def simulate_episodes(
    episodes: Sequence[Episode],
    config: SimConfig,
    *,
    backend: Backend = "auto",
    threads: int | None = None,
) -> tuple[FloatArray, list[str]]:
    """The metrics ``(E, len(EPISODE_METRICS))`` and status (``ok``/``diverged``) of each episode.

    Episodes of the same N run in one call of the kernel (in parallel when
    compiled; ``threads=1`` stays on the calling thread, as in a Dask worker).
    """
    timing = _timing(config)
    kind = resolve_backend(backend)
    metrics = np.full((len(episodes), K.N_METRICS), np.nan)
    status = np.zeros(len(episodes), dtype=np.int64)
    sizes = np.array([e.n_robots for e in episodes], dtype=np.int64)
    for size in np.unique(sizes):
        idx = np.flatnonzero(sizes == size)
        group = [episodes[int(i)] for i in idx]
        params, arrays = _stack(group)
        m = np.full((idx.size, K.N_METRICS), np.nan)
        f = np.zeros((idx.size, int(size), 5))
        st = np.zeros(idx.size, dtype=np.int64)
        if kind == "numba":
            from ringnav.fleet.kernel_numba import run_compiled

            run_compiled(params, arrays, timing, m, f, st, threads=threads)
        else:
            interpreted: Any = K.run_episodes
            with np.errstate(all="ignore"):
                interpreted(params, arrays, timing, m, f, st)
        metrics[idx], status[idx] = m, st
    names = ["ok" if s == K.STATUS_OK_CODE else "diverged" for s in status]
    return metrics, names


def _stack(group: Sequence[Episode]) -> tuple[np.recarray, K.EpisodeArrays]:
    """The parameter records and the stacked arrays of episodes of one N, with their random
    tables concatenated."""
    tables, tstart = [], []
    offset = 0
    for e in group:
        tables.append(e.table)
        tstart.append(e.tstart + offset)
        offset += e.table.shape[0]
    params = np.array([e.params for e in group], dtype=K.PARAMS_DTYPE).view(np.recarray)
    return params, K.EpisodeArrays(
        np.stack([e.q0 for e in group]),
        np.stack([e.s0 for e in group]),
        np.stack([e.order for e in group]),
        np.stack([e.psi0 for e in group]),
        np.stack([e.delta for e in group]),
        np.stack([e.target for e in group]),
        np.stack([e.dpar for e in group]),
        np.concatenate(tables),
        np.stack(tstart).astype(np.int64),
        np.stack([e.tlen for e in group]),
    )


def record_episode(
    episode: Episode, config: SimConfig, *, backend: Backend = "auto"
) -> tuple[FloatArray, FloatArray, str]:
    """One episode's :data:`~ringnav.fleet.kernel.RECORD_SIGNALS` ``(n + 1, N, N_RECORD)``
    (samples after a divergence are NaN), its metrics and its status (the agreement tests')."""
    timing = _timing(config)
    nr = episode.n_robots
    rec = np.full((timing.n + 1, nr, K.N_RECORD), np.nan)
    m = np.full(K.N_METRICS, np.nan)
    f = np.zeros((nr, 5))
    args = (episode.params, episode.arrays(), timing, m, f, rec)
    if resolve_backend(backend) == "numba":
        from ringnav.fleet.kernel_numba import record

        code = record(*args)
    else:
        with np.errstate(all="ignore"):
            code = K.run_episode(*args)
    return rec, m, "ok" if code == K.STATUS_OK_CODE else "diverged"


__all__ = [
    "EPISODE_METRICS",
    "Episode",
    "pack_episode",
    "record_episode",
    "resolve_backend",
    "simulate_episodes",
    "simulate_fleet_compiled",
]
