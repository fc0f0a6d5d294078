"""The packed layout of a batch: one row of numbers per member.

Both kernels (numpy and numba) read a member's parameters from a row of a
float matrix ``P`` of shape ``(N, N_PARAMS)``; the column of each parameter is
a named index below. Choices are stored as small integer codes.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Set
from typing import Any

import numpy as np

from ringnav.controllers.law import SIGN_BRANCHES
from ringnav.controllers.law import SIGN_CODES as SIGN_CODES
from ringnav.controllers.law import SIGN_EXPLICIT as SIGN_EXPLICIT
from ringnav.controllers.law import SIGN_IMPLICIT as SIGN_IMPLICIT
from ringnav.controllers.law import SIGN_SATURATION as SIGN_SATURATION
from ringnav.metrics.stream import STREAMED_METRICS
from ringnav.references.registry import (
    BATCH_CIRCLE,
    BATCH_GOVERNED,
    BATCH_LANES,
    BATCH_VDP,
    KERNEL_FIELDS,
    MAX_KERNEL_FIELDS,
    KernelKind,
    batch_codes,
    kernel_kinds,
)

#: The implicit law with the drift observer (``OBS`` > 0): a code of the kernels only,
#: so that members with an observer share blocks and carry its state.
SIGN_OBSERVER = 3
#: The sign codes a registered mode may carry: those the law's kernel branch
#: implements (``controllers.law.SIGN_BRANCHES``). A mode registered in
#: ``SIGN_CODES`` with another code is refused when the batch is packed.
KERNEL_SIGN_CODES = SIGN_BRANCHES
#: Every code in the ``SIGN_MODE`` column that a kernel branch implements.
KERNEL_SIGN_MODES = SIGN_BRANCHES | {SIGN_OBSERVER}

# Reference generator.
REF_KIND, MU, EPS, RHO, CX, CY, DSIGN = 0, 1, 2, 3, 4, 5, 6
# Controller (26)-(27) and its sign mode.
K1, K2, K3, KS, SIGN_MODE, PHI = 7, 8, 9, 10, 11, 12
# Disturbance: kind, (amplitude, frequency, phase) per channel, random hold.
DIST_KIND, A1, A2, W1, W2, P1, P2, HOLD = 13, 14, 15, 16, 17, 18, 19, 20
# Speed governor of the VdP reference: bounds on v_r and |omega_r| (0: off).
VMAX, WMAX = 21, 22
# Gain of the drift observer of the implicit law (controller.observer_gain).
OBS = 23
# Lane changes (maneuver.lanes): duration of each change (s), the start times and
# the radii of at most MAX_LANES changes; a shorter schedule is padded with its
# last lane (start 0, the same radius: a change that adds nothing).
MAX_LANES = 4
LANE_DUR = 24
LANE_T = 25  # LANE_T + i: start of change i, s
LANE_R = LANE_T + MAX_LANES  # LANE_R + i: radius after change i, m
# Input limits of the robot (ClosedLoop.limits): bounds on |v|, |omega| and the wheel
# speed (0: off), half the wheel separation and the wheel radius.
LIM_V = LANE_R + MAX_LANES
LIM_W, LIM_WHEEL, LIM_HALF, LIM_RADIUS = LIM_V + 1, LIM_V + 2, LIM_V + 3, LIM_V + 4
# The ring exit (maneuver.exit_*): 1 when the member exits (else 0), the polar angle of
# the exit (rad), the earliest exit time (s) and the clothoid's length (m).
EXIT_ON = LIM_V + 5
EXIT_ANGLE, EXIT_AFTER, EXIT_RAMP = EXIT_ON + 1, EXIT_ON + 2, EXIT_ON + 3
N_PARAMS = EXIT_ON + 4

#: The built-in codes (:mod:`ringnav.references.registry`): the VdP reference and the
#: circle. The circle's formulas are its registry entry's (``KernelKind``), as those of
#: every kind registered with batch support; the VdP reference's are the kernels' own.
REF_VDP, REF_CIRCLE = BATCH_VDP, BATCH_CIRCLE
#: The VdP reference with the speed governor on (``VMAX`` or ``WMAX`` > 0): its own
#: code, so that the kernels group governed members and test it once per block.
REF_GOVERNED = BATCH_GOVERNED
#: The VdP reference with lane changes (``maneuver.lanes``): its own code, so that the
#: kernels evaluate the lane schedule only for these members.
REF_LANES = BATCH_LANES
#: The codes of the VdP reference's branches (the packer sets the last two from its keys).
VDP_CODES = frozenset({REF_VDP, REF_GOVERNED, REF_LANES})
#: The column of each ``[reference]`` number a kind's kernel formulas may read
#: (``KernelKind.fields``): the values ``a`` they are called with.
FIELD_COLUMNS: dict[str, int] = {"mu": MU, "eps": EPS}
assert set(FIELD_COLUMNS) == set(KERNEL_FIELDS)


def kind_columns(kind: KernelKind) -> tuple[int, ...]:
    """The columns of ``kind``'s fields, in order (``a`` of its formulas, before the zeros)."""
    return tuple(FIELD_COLUMNS[f] for f in kind.fields)


def kind_args_of(kind: KernelKind, p: Any) -> tuple[Any, ...]:
    """``a`` of ``kind``'s formulas for the packed rows ``p`` (one row, or ``(N, N_PARAMS)``)."""
    cols = kind_columns(kind)
    zero = 0.0 * p[..., REF_KIND]
    return tuple(p[..., cols[i]] if i < len(cols) else zero for i in range(MAX_KERNEL_FIELDS))


class _KernelCodes(Set[int]):
    """The reference codes a kernel branch implements, read live from the registry: the
    VdP reference's and every registered kind's with formulas (``KernelKind``). A kind
    registered later is in; one with a ``batch_code`` and no formulas is not."""

    def __init__(self, variants: frozenset[int]) -> None:
        self._variants = variants

    def _codes(self) -> frozenset[int]:
        return self._variants | {REF_VDP} | set(kernel_kinds())

    def __contains__(self, code: object) -> bool:
        return code in self._codes()

    def __iter__(self) -> Iterator[int]:
        return iter(sorted(self._codes()))

    def __len__(self) -> int:
        return len(self._codes())

    def __repr__(self) -> str:
        return f"KernelCodes({sorted(self._codes())})"


class _KindCodes(Mapping[str, int]):
    """``{name: code}`` of the registered kinds a kernel branch implements, read live."""

    def _codes(self) -> dict[str, int]:
        return {k: c for k, c in batch_codes().items() if c in KERNEL_REF_CODES}

    def __getitem__(self, name: str) -> int:
        return self._codes()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._codes())

    def __len__(self) -> int:
        return len(self._codes())


#: The reference codes a registered kind may carry: those a kernel branch implements.
#: A kind registered with another ``batch_code`` is refused when the batch is packed:
#: no kernel runs it as something else.
KERNEL_REF_CODES: Set[int] = _KernelCodes(frozenset())
#: Every code in the ``REF_KIND`` column that a kernel branch implements.
KERNEL_CODES: Set[int] = _KernelCodes(frozenset({REF_GOVERNED, REF_LANES}))
#: ``{name: code}`` of the kinds the kernels simulate.
REF_CODES: Mapping[str, int] = _KindCodes()


def phase_members(kinds: Any) -> Any:
    """Where the ``REF_KIND`` codes ``kinds`` are of a kind whose state is a phase."""
    phase = [c for c, k in kernel_kinds().items() if k.phase]
    return np.isin(kinds, phase)


DIST_NONE, DIST_SINUSOID, DIST_RANDOM = 0, 1, 2
DIST_CODES = {"none": DIST_NONE, "sinusoid": DIST_SINUSOID, "random": DIST_RANDOM}

#: Metrics the kernels stream, in the column order of their output matrix ``M``.
#: The names and meanings are those of :func:`ringnav.metrics.compute_metrics`;
#: ``circulation`` is coded -1 (cw), +1 (ccw), 0 (none) and ``diverged_at`` is
#: the sample time at which a run was stopped (NaN when it completed).
#: ``ultimate_abs_e1`` and ``ultimate_abs_sin_e3`` are the largest ``|e1|`` and
#: ``|sin e3|`` over the second half of the run (samples ``k >= n // 2``): the
#: measured ultimate bound to compare with the residual set of (34).
METRICS: tuple[str, ...] = STREAMED_METRICS
(
    M_PEAK_V,
    M_PEAK_OMEGA,
    M_PEAK_E1,
    M_PEAK_E2,
    M_PEAK_E3,
    M_PEAK_POS,
    M_IAE_POS,
    M_IAE_E3,
    M_FINAL_E1,
    M_FINAL_E2,
    M_FINAL_E3,
    M_FINAL_RERR,
    M_TIME_TO_RING,
    M_CIRCULATION,
    M_DIVERGED_AT,
    M_ULT_E1,
    M_ULT_S3,
) = range(len(METRICS))
N_METRICS = len(METRICS)

#: Final state columns: robot (x, y, theta wrapped) and reference state (2 values;
#: the circle uses the first, its phase).
N_FINAL = 5
