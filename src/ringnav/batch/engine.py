"""Run a batch: choose a kernel, return per-member metrics, final states and status."""

from __future__ import annotations

import importlib.util
import logging
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ringnav.batch import layout as L
from ringnav.batch.pack import BatchInputs
from ringnav.core.errors import ConfigError, require_extra
from ringnav.references.base import FloatArray

logger = logging.getLogger(__name__)

Backend = Literal["auto", "numba", "numpy", "python"]
BACKENDS: tuple[Backend, ...] = ("auto", "numba", "numpy", "python")

STATUS_OK, STATUS_DIVERGED, STATUS_INVALID = "ok", "diverged", "invalid"
_CIRCULATION = {-1.0: "cw", 0.0: "none", 1.0: "ccw"}


def has_numba() -> bool:
    """True when the compiled path is available (``ringnav[fast]``)."""
    return importlib.util.find_spec("numba") is not None


@dataclass(frozen=True, kw_only=True)
class BatchResult:
    """Per-member outcome of a batch.

    Attributes
    ----------
    metrics : array (N, len(METRICS))
        Streamed metrics, columns in :data:`ringnav.batch.layout.METRICS` order.
    final : array (N, 5)
        Final robot pose (x, y, theta wrapped) and reference state.
    status : array of str (N,)
        ``"ok"``, ``"diverged"`` or ``"invalid"``.
    errors : tuple of str
        Why a member is invalid (``""`` otherwise).
    backend : str
        The kernel that ran.
    """

    metrics: FloatArray
    final: FloatArray
    status: NDArray[np.str_]
    errors: tuple[str, ...]
    backend: str

    def column(self, name: str) -> FloatArray:
        """One metric for every member."""
        return self.metrics[:, L.METRICS.index(name)]

    def member_metrics(self, i: int) -> dict[str, Any]:
        """Member ``i``'s metrics as :func:`ringnav.metrics.compute_metrics` names them."""
        row = self.metrics[i]
        out: dict[str, Any] = {
            name: float(row[j]) for j, name in enumerate(L.METRICS) if name != "circulation"
        }
        out["circulation"] = _CIRCULATION.get(float(row[L.M_CIRCULATION]), "none")
        out["status"] = str(self.status[i])
        return out

    def table(self) -> dict[str, NDArray[Any]]:
        """Columns for a tidy table: every metric, circulation as text, status."""
        cols: dict[str, NDArray[Any]] = {
            name: self.metrics[:, j] for j, name in enumerate(L.METRICS) if name != "circulation"
        }
        circ = self.metrics[:, L.M_CIRCULATION]
        cols["circulation"] = np.where(circ > 0, "ccw", np.where(circ < 0, "cw", "none"))
        cols["status"] = self.status
        return cols


def simulate_batch(
    inputs: BatchInputs, *, backend: Backend = "auto", threads: int | None = None
) -> BatchResult:
    """Simulate every member of a packed batch.

    Parameters
    ----------
    inputs : BatchInputs
        From :func:`ringnav.batch.pack`.
    backend : {"auto", "numba", "numpy", "python"}
        ``numba``: the compiled parallel kernel (needs ``ringnav[fast]``);
        ``numpy``: vectorized over members; ``python``: the interpreted scalar
        loop (slow; for checking). ``auto`` picks numba when installed.
    threads : int, optional
        Threads of the compiled kernel (default: all cores).
    """
    if backend not in BACKENDS:
        allowed = ", ".join(repr(b) for b in BACKENDS)
        raise ConfigError("backend", f"must be one of {allowed}, got {backend!r}")
    if backend == "auto":
        backend = "numba" if has_numba() else "numpy"
        logger.debug("backend auto: %s (numba %s)", backend, "found" if has_numba() else "missing")
    logger.info(
        "batch: %d runs of %d samples on the %s backend",
        inputs.size,
        inputs.config.n_steps,
        backend,
    )
    cfg = inputs.config
    # The packer refuses these; a hand-made BatchInputs must not reach a kernel,
    # which would run an unimplemented code as another branch.
    for key, col, implemented in (
        ("reference.kind", L.REF_KIND, L.KERNEL_CODES),
        ("controller.sign", L.SIGN_MODE, L.KERNEL_SIGN_MODES),
        ("disturbance.kind", L.DIST_KIND, set(L.DIST_CODES.values())),
    ):
        unknown = sorted({int(k) for k in inputs.params[inputs.valid, col]} - set(implemented))
        if unknown:
            raise ConfigError(
                key,
                f"batch code(s) {unknown} are implemented by no kernel branch "
                f"(codes {sorted(implemented)})",
            )
    if backend == "numpy":
        from ringnav.batch.kernel_numpy import run_numpy

        M, F = run_numpy(inputs)
    else:
        M = np.full((inputs.size, L.N_METRICS), np.nan)
        F = np.zeros((inputs.size, L.N_FINAL))
        args = (
            inputs.params,
            inputs.q0,
            inputs.s0,
            inputs.table,
            inputs.table_start,
            inputs.table_len,
            inputs.valid,
            cfg.n_steps,
            cfg.dt,
            cfg.substeps,
            cfg.divergence_radius,
            M,
            F,
        )
        if backend == "numba":
            require_extra("numba", "fast", field="backend")
            from ringnav.batch import kernel_numba

            kernel_numba.run_compiled(*args, threads=threads)
        else:
            from ringnav.batch.scalar import run_members_python

            with np.errstate(all="ignore"):
                run_members_python(*args)
    status = np.where(
        ~inputs.valid,
        STATUS_INVALID,
        np.where(np.isnan(M[:, L.M_DIVERGED_AT]), STATUS_OK, STATUS_DIVERGED),
    )
    return BatchResult(metrics=M, final=F, status=status, errors=inputs.errors, backend=backend)
