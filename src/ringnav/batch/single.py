"""One run on the compiled path: the closed loop of :func:`ringnav.dispatch.simulate` as one
member of the batch kernel, with its time series recorded.

:func:`ringnav.dispatch.simulate` calls :func:`simulate_single` first; it returns ``None``
for anything the kernel does not model (another reference, law or disturbance, more
than ``MAX_LANES`` lane changes, a batch of starts, a ring exit started off the
ring), and the numpy engine runs it instead. With the ``fast`` extra the kernel is
compiled by numba (:mod:`ringnav.batch.kernel_numba`); without it, the same code runs
in the interpreter, still several times faster than the numpy engine on one run
(``benchmarks/RESULTS-batch.md``).
"""

from __future__ import annotations

import importlib.util
import logging
from collections.abc import Mapping
from typing import Any

import numpy as np

from ringnav.batch import layout as L
from ringnav.batch.closed_loop import Table
from ringnav.batch.scalar import RECORD, interpreted_record
from ringnav.batch.stepper import Run
from ringnav.controllers.law import SIGN_CODES, SlidingModeController
from ringnav.controllers.observer import ImplicitWithObserver
from ringnav.controllers.sliding_mode import lyapunov_value
from ringnav.metrics import METRIC_KEYS
from ringnav.plants.disturbances import NoDisturbance, PiecewiseConstantRandom, Sinusoidal
from ringnav.references.base import FloatArray
from ringnav.references.circle import Circle
from ringnav.references.exit import RingExit
from ringnav.references.governor import GovernedVanDerPol
from ringnav.references.lanes import LaneChangingVanDerPol
from ringnav.references.vdp import VanDerPol
from ringnav.sim.loop import ClosedLoop, SimConfig
from ringnav.sim.trajectory import SIGNALS, STATUS_DIVERGED, STATUS_OK, Trajectory

logger = logging.getLogger(__name__)


def packed(loop: ClosedLoop) -> tuple[FloatArray, FloatArray] | None:
    """The kernel's parameter row and disturbance table of ``loop``, or None if it has
    anything the kernel does not model."""
    ctrl = loop.controller
    if loop.q0.ndim != 1 or type(ctrl) not in (SlidingModeController, ImplicitWithObserver):
        return None
    p = np.zeros(L.N_PARAMS)
    ref = _pack_reference(p, loop.reference)
    if ref is None or not _pack_law(p, ctrl):
        return None
    if loop.limits is not None:
        lim = loop.limits
        p[L.LIM_V], p[L.LIM_W] = lim.max_v, lim.max_omega
        p[L.LIM_WHEEL] = lim.max_wheel_speed or 0.0
        p[L.LIM_HALF], p[L.LIM_RADIUS] = 0.5 * lim.wheel_separation, lim.wheel_radius
    ring = ref.ring
    p[L.RHO], p[L.CX], p[L.CY], p[L.DSIGN] = ring.rho, ring.cx, ring.cy, ring.sign
    table = _pack_disturbance(p, loop.disturbance)
    return None if table is None else (p, table)


def _pack_reference(p: FloatArray, ref: Any) -> Any:
    """The reference (and a ring exit around it) into ``p``; the reference whose ring
    the row takes, or None for a kind the kernel does not model."""
    if type(ref) is RingExit:
        p[L.EXIT_ON], p[L.EXIT_ANGLE] = 1.0, ref.angle
        p[L.EXIT_AFTER], p[L.EXIT_RAMP] = ref.after, ref.ramp
        ref = ref.ring
    if type(ref) is GovernedVanDerPol and type(ref.oscillator) is VanDerPol:
        p[L.VMAX], p[L.WMAX] = ref.v_max or 0.0, ref.omega_max or 0.0
        ref = ref.oscillator
        p[L.REF_KIND] = L.REF_GOVERNED if p[L.VMAX] > 0 or p[L.WMAX] > 0 else L.REF_VDP
        p[L.MU], p[L.EPS] = ref.mu, ref.eps
        return ref
    if (
        type(ref) is LaneChangingVanDerPol
        and type(ref.base) is VanDerPol
        and len(ref.schedule) <= L.MAX_LANES
    ):
        _pack_lanes(p, ref)
        return ref.base
    if type(ref) is VanDerPol:
        p[L.REF_KIND], p[L.MU], p[L.EPS] = L.REF_VDP, ref.mu, ref.eps
        return ref
    if type(ref) is Circle:
        p[L.REF_KIND], p[L.MU] = L.REF_CIRCLE, ref.rate
        return ref
    return None


def _pack_law(p: FloatArray, ctrl: Any) -> bool:
    """The law's gains and sign mode into ``p``; False for a mode without a kernel branch."""
    g = ctrl.gains
    p[L.K1], p[L.K2], p[L.K3], p[L.KS] = g.k1, g.k2, g.k3, g.ks
    if isinstance(ctrl, ImplicitWithObserver):
        p[L.SIGN_MODE], p[L.OBS] = L.SIGN_OBSERVER, ctrl.observer_gain
        return True
    if SIGN_CODES.get(ctrl.sign) not in L.KERNEL_SIGN_CODES:
        return False  # a registered mode without a kernel branch: the numpy engine's
    p[L.SIGN_MODE] = SIGN_CODES[ctrl.sign]
    p[L.PHI] = ctrl.phi if ctrl.phi is not None else 0.0
    return True


def _pack_disturbance(p: FloatArray, dist: Any) -> FloatArray | None:
    """The disturbance into ``p``; its random table ((1, 2) zeros for the others), or None
    for a kind the kernel does not model."""
    if type(dist) is Sinusoidal:
        p[L.DIST_KIND] = L.DIST_SINUSOID
        p[L.A1], p[L.A2] = dist.amplitude
        p[L.W1], p[L.W2] = dist.frequency
        p[L.P1], p[L.P2] = dist.phase
    elif type(dist) is PiecewiseConstantRandom:
        p[L.DIST_KIND], p[L.HOLD] = L.DIST_RANDOM, dist.hold
        return np.asarray(dist._table, dtype=np.float64)
    elif type(dist) is not NoDisturbance:
        return None
    return np.zeros((1, 2))


def _pack_lanes(p: FloatArray, ref: LaneChangingVanDerPol) -> None:
    """The lane schedule into ``p``, padded with the last lane (as :mod:`ringnav.batch.pack`)."""
    p[L.REF_KIND], p[L.MU], p[L.EPS] = L.REF_LANES, ref.base.mu, ref.base.eps
    p[L.LANE_DUR] = ref.duration
    last = ref.ring.rho
    for j in range(L.MAX_LANES):
        t_start, rho = (
            (ref.schedule[j][0], ref.schedule[j][1].rho) if j < len(ref.schedule) else (0.0, last)
        )
        p[L.LANE_T + j], p[L.LANE_R + j] = t_start, rho


def has_numba() -> bool:
    """True when the compiled kernel is available (``ringnav[fast]``)."""
    return importlib.util.find_spec("numba") is not None


def simulate_single(
    loop: ClosedLoop,
    config: SimConfig,
    *,
    params: Mapping[str, Any] | None = None,
    compiled: bool | None = None,
) -> Trajectory | None:
    """The sampled-data run of ``loop`` on the kernel, or None if the kernel cannot run it.

    ``compiled``: True for numba (an error without it), False for the interpreted
    kernel, None (default) for numba when installed.
    """
    if config.method != "sampled":
        return None
    pack = packed(loop)
    if pack is None:
        return None
    p, table = pack
    n, dt, sub = config.n_steps, config.dt, config.substeps
    s0 = np.zeros(2)
    start = loop.reference.normalize(loop.s0.copy())
    if isinstance(loop.reference, RingExit) and np.any(start[2:8] != 0.0):
        return None  # the kernel starts a ring exit on the ring, at the clock's zero
    s0[: min(2, start.shape[-1])] = start[:2]  # a ring exit: its position (x, y)
    every = config.record_every
    rec = np.full((n // every + 1, len(RECORD)), np.nan)
    M = np.full((1, L.N_METRICS), np.nan)
    run = Run(int(n), float(dt), int(sub), float(config.divergence_radius))
    args = (p, loop.q0, s0, Table(table, 0, table.shape[0]), run, every, rec, M[0])
    if compiled is None:
        compiled = has_numba()
    logger.debug("single-run kernel: %s", "compiled (numba)" if compiled else "interpreted")
    if compiled:
        from ringnav.batch import kernel_numba

        died_at = float(kernel_numba.record(*args))
    else:
        with np.errstate(all="ignore"):
            died_at = float(interpreted_record(*args))
    metrics = None if every == 1 else _streamed_metrics(M)
    signals = {name: rec[:, j] for j, name in enumerate(RECORD)}
    signals["t"] = (np.arange(rec.shape[0]) * every) * dt
    signals["V"] = np.asarray(lyapunov_value(signals["e1"], signals["e2"], signals["e3"], p[L.K2]))
    ordered = {name: signals[name] for name in SIGNALS}
    if np.isnan(died_at):
        return Trajectory(
            signals=ordered,
            status=STATUS_OK,
            message="completed",
            params=dict(params or {}),
            metrics=metrics,
        )
    message = (
        f"1 run(s) diverged (non-finite state, beyond {config.divergence_radius:g} m, "
        "or heading out of sin/cos range); "
        f"first at t = {died_at:g} s"
    )
    return Trajectory(
        signals=ordered,
        status=STATUS_DIVERGED,
        message=message,
        params=dict(params or {}),
        metrics=metrics,
    )


def _streamed_metrics(M: FloatArray) -> dict[str, Any]:
    """The metrics of the run, streamed over every control sample by the single-run
    kernel (:func:`~ringnav.batch.scalar.run_record`, the steps of the member kernel:
    the same numbers as :func:`ringnav.metrics.compute_metrics` of the full series,
    to 1e-12), from its row ``M`` ``(1, N_METRICS)``."""
    from ringnav.batch.engine import BatchResult

    F = np.zeros((1, L.N_FINAL))
    died = np.isnan(M[:, L.M_DIVERGED_AT])
    status = np.where(died, STATUS_OK, STATUS_DIVERGED)
    result = BatchResult(metrics=M, final=F, status=status, errors=("",), backend="single")
    row = result.member_metrics(0)
    return {key: row[key] for key in METRIC_KEYS}
