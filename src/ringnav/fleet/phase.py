"""Phase coordination of the fleet's references: slots, target offsets and the consensus law.

Each robot's reference is the modified Van der Pol oscillator (14)-(15),
re-timed by a scalar ``lambda_i > 0`` as the speed governor re-times it
(:mod:`ringnav.references.governor`): ``ds_i/dt = lambda_i f(s_i)``. The path
is the oscillator's; only the speed along it changes. The ring phase
``psi_i`` is the polar angle of ``s_i`` counted in the direction of
circulation, kept continuous (unwrapped); on the cycle ``dpsi_i/dt = mu lambda_i``.

Slots. The robots are ordered once, at the start: slot 0 leads, slot ``k`` is
the ``k``-th behind it. For ``splay`` the order is the one of the starting
phases; for explicit ``gaps`` it is the robots' index (robot ``i + 1`` follows
robot ``i``). With the target gap ``g*_k`` ahead of slot ``k`` and the offsets
``delta_k = g*_1 + ... + g*_k`` (``delta_0 = 0``), the shifted phases
``theta~_k = psi_k + delta_k`` are all equal exactly when every gap is its
target, and the gap error ahead of slot ``k`` is ``theta~_{k-1} - theta~_k``
(cyclically, without a multiple of 2 pi, because the targets sum to one turn).

The law (docs/FLEET.md). ``u_k = (K / d) sum_{j in N(k)} (theta~_j - theta~_k)``,
rad/s, with ``N(k)`` the two ring neighbours (``d = 2``) or all the others
(``d = N - 1``); ``lambda_k = 1 + clip(u_k / mu, -c, c)``, then capped by the
governor's bounds. On the cycle and unsaturated this is the linear consensus
``dtheta~/dt = mu 1 - (K / d) L theta~`` on the graph Laplacian ``L``, so the
gap errors decay like ``exp(-rate t)`` with :func:`predicted_rate`.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from ringnav.core.angles import TWO_PI
from ringnav.core.elementary import atan2, clip
from ringnav.references.base import FloatArray
from ringnav.references.governor import governor_scale
from ringnav.references.ring import Ring

Coupling = Literal["neighbours", "all"]
COUPLINGS: tuple[Coupling, ...] = ("neighbours", "all")


def polar_phase(x: Any, y: Any, cx: Any, cy: Any, sign: Any) -> Any:
    """The polar angle about ``(cx, cy)`` counted in the direction of circulation ``sign``
    (+1 cw), rad; floats or arrays (the compiled fleet kernel calls it on floats)."""
    return -sign * atan2(y - cy, x - cx)


def ring_phase(ring: Ring, x: Any, y: Any) -> Any:
    """The polar angle about the ring centre, counted in the direction of circulation, rad."""
    return polar_phase(x, y, ring.cx, ring.cy, ring.sign)


def slot_order(psi0: FloatArray, by_index: bool) -> np.ndarray:
    """``order[k]``: the robot in slot ``k`` (slot 0 leads; ties keep the index order)."""
    n = psi0.shape[0]
    if by_index:
        return np.arange(n)
    ahead = np.mod(psi0 - psi0[0], TWO_PI)  # robot 0 leads; the others follow within one turn
    return np.argsort(-np.where(np.arange(n) == 0, TWO_PI, ahead), kind="stable")


def unwrap_start(psi0_slots: FloatArray) -> FloatArray:
    """Slot phases made continuous so that ``psi_0 >= psi_1 >= ... > psi_0 - 2 pi``."""
    behind = np.mod(psi0_slots[0] - psi0_slots, TWO_PI)
    return np.asarray(psi0_slots[0] - behind)


def offsets(target_gaps: FloatArray) -> FloatArray:
    """``delta_k = g*_1 + ... + g*_k`` (``delta_0 = 0``) of the slots' target gaps."""
    return np.concatenate(([0.0], np.cumsum(target_gaps[1:])))


def round_half_even(x: Any) -> Any:
    """``numpy.round`` of a float (ties to even)."""
    r = math.floor(x + 0.5)
    if r - x == 0.5 and r - 2.0 * math.floor(0.5 * r) != 0.0:
        r -= 1.0
    return r


def turn_nearest(w: Any, p: Any) -> Any:
    """``w + 2 pi k`` nearest ``p`` (:func:`ringnav.core.angles.nearest_turn` of floats)."""
    return w + TWO_PI * round_half_even((p - w) / TWO_PI)


def gap_errors(theta_tilde: FloatArray) -> FloatArray:
    """Gap error ahead of each slot, ``theta~_{k-1} - theta~_k`` (slot 0: ``theta~_{N-1}``), rad."""
    return np.asarray(np.roll(theta_tilde, 1, axis=-1) - theta_tilde)


def consensus(
    theta_tilde: FloatArray, coupling: Coupling, gain: float, heard: FloatArray | None = None
) -> FloatArray:
    """``u_k = (K / d) sum_{j in N(k)} w_j (theta~_j - theta~_k)``, rad/s, slot by slot.

    ``heard`` (default all 1) is how much each slot's robot is heard, in [0, 1]: a
    robot entering from afar is not heard until its reference is on the ring
    (:class:`~ringnav.fleet.model.Fleet`), while it hears the others and times
    itself into its slot. ``neighbours``: the nearest heard robot ahead and
    behind (``d = 2``; a partly heard robot blends with the next one);
    ``all``: every other robot (``d = N - 1``). A robot alone has no neighbour:
    ``u = 0``. ``theta~`` is taken relative to slot 0, so growing phases lose no
    precision. :func:`consensus_slots`, the compiled kernel's, on a copy.
    """
    theta = np.asarray(theta_tilde, dtype=np.float64)
    n = theta.shape[0]
    cs = np.empty((3, n))
    ci = np.empty((3, n), dtype=np.int64)
    cs[THETA] = theta
    cs[W] = 1.0 if heard is None else heard
    ci[SLOTS] = np.arange(n)
    heard_links(cs, ci, n)
    consensus_slots(cs, ci, n, coupling == "all", gain)
    return cs[U].copy()


def join_weight(t: Any, joined_at: Any, join_time: Any) -> Any:
    """How much a robot that joined at ``joined_at`` (NaN: not yet) is heard at ``t``: 0
    before it joins, ramping to 1 over ``join_time`` (the compiled kernel's and
    :func:`join_weights`')."""
    since = t - joined_at
    if join_time <= 0.0:
        return 1.0 if since >= 0.0 else 0.0
    if since != since:
        return 0.0
    return min(max(since / join_time, 0.0), 1.0)


def join_weights(t: float, joined_at: FloatArray, join_time: float) -> FloatArray:
    """:func:`join_weight` of every robot."""
    return np.array([join_weight(t, j, join_time) for j in joined_at], dtype=np.float64)


def time_scale(
    u: Any, mu: float, max_scale: float, v_r: Any, omega_r: Any, v_max: float, omega_max: float
) -> Any:
    """``lambda = min(1 + clip(u / mu, -c, c), v_max / v_r, omega_max / |omega_r|)``.

    ``v_r`` and ``omega_r`` are the oscillator's speed (19) and turn rate (21); a
    bound ``<= 0`` is off. The governor's formula is applied to the coordinated
    speed ``(1 + c_k) v_r``, so with ``u = 0`` this is exactly the governor's lambda.
    """
    one_plus = 1.0 + clip(u / mu, -max_scale, max_scale)
    return governor_scale(v_r * one_plus, omega_r * one_plus, v_max, omega_max) * one_plus


def laplacian_eigenvalues(n: int, coupling: Coupling) -> FloatArray:
    """Eigenvalues of the normalized Laplacian ``L / d`` of the coupling graph (``n >= 2``)."""
    m = np.arange(n)
    if coupling == "neighbours":
        return np.asarray(1.0 - np.cos(TWO_PI * m / n))
    return np.asarray(np.where(m == 0, 0.0, n / (n - 1.0)))


def predicted_rate(n: int, coupling: Coupling, gain: float) -> float:
    """Decay rate, 1/s, of the gap errors on the cycle, unsaturated: ``K lambda_2(L / d)``.

    Ring neighbours: ``K (1 - cos(2 pi / N))`` (``2 K`` for ``N = 2``, whose two
    neighbours are one robot); all-to-all:
    ``K N / (N - 1)``.
    """
    if n < 2:
        return float("inf")
    eig = np.sort(laplacian_eigenvalues(n, coupling))
    return float(gain * eig[1])


# The consensus, written once: plain functions on arrays of floats, called as they are by
# the numpy loop (:func:`consensus`) and compiled into the fleet kernel. Rows of the
# scratch: float ``cs`` (shifted phases, weights, consensus) and int ``ci`` (the heard
# links ahead and behind, the slot order). Scratch is passed as few arrays as possible:
# in the compiled kernel each costs two atomic reference counts a call.
THETA, W, U = 0, 1, 2
AHEAD, BEHIND, SLOTS = 0, 1, 2


def heard_links(cs: Any, ci: Any, n: int) -> None:
    """``ci[AHEAD, k]``: the nearest slot ahead of slot ``k`` (``k - 1``, ``k - 2``, ...,
    cyclically) that is heard at all (``cs[W, .] > 0``), ``ci[BEHIND, k]`` the nearest
    behind; -1 when none (slot ``k`` itself never counts).

    A robot nobody hears adds exactly nothing to the neighbour walk (its term is
    ``rest * 0 * rel``), so the walk may skip it: the sums are the same, with the robots
    still entering left out. Two passes a side: the last heard slot before ``k``, seeded
    with the last heard slot of all (the walk round the end of the ring)."""
    ahead = -1
    behind = -1
    for j in range(n):
        if cs[W, j] > 0.0:
            ahead = j  # the last heard slot: the one ahead of the first slots
            if behind < 0:
                behind = j  # the first heard slot: the one behind the last slots
    for k in range(n):
        ci[AHEAD, k] = ahead if ahead != k else -1
        if cs[W, k] > 0.0:
            ahead = k
    for k in range(n - 1, -1, -1):
        ci[BEHIND, k] = behind if behind != k else -1
        if cs[W, k] > 0.0:
            behind = k


def consensus_all(cs: Any, ci: Any, n: int, gain: Any) -> None:
    """:func:`consensus_slots` with the coupling ``all`` (``n > 1``): every robot hears
    every other with its weight, ``u_k = K / (n - 1) sum_j w_j (theta~_j - theta~_k)``
    (the sums taken once, relative to slot 0's phase)."""
    base = cs[THETA, 0]
    tot_w = 0.0
    tot_rel = 0.0
    for j in range(n):
        tot_w += cs[W, j]
        tot_rel += cs[W, j] * (cs[THETA, j] - base)
    for k in range(n):
        rel_k = cs[THETA, k] - base
        w_total = tot_w - cs[W, k]
        w_rel = tot_rel - cs[W, k] * rel_k
        cs[U, ci[SLOTS, k]] = (gain / (n - 1)) * (w_rel - w_total * rel_k)


def consensus_slots(cs: Any, ci: Any, n: int, all_to_all: Any, gain: Any) -> None:
    """``cs[U, order[k]] = u_k`` of every slot (the law of :func:`consensus` with the weights
    ``cs[W]``, slot order): ``cs[THETA]`` are the shifted phases ``theta~``, rad; ``u``
    rad/s; ``ci`` the links of :func:`heard_links` and the slot order ``ci[SLOTS]``.

    ``neighbours``: walking away from slot ``k`` on each side over the heard robots, each
    robot ``j`` adds ``rest * w_j * rel_j`` and leaves ``rest * (1 - w_j)`` for the next; a
    fully heard neighbour (``w = 1``) ends the walk; ``all``: every other robot."""
    if n == 1 or gain == 0.0:
        for k in range(n):
            cs[U, ci[SLOTS, k]] = 0.0
        return
    if all_to_all:
        consensus_all(cs, ci, n, gain)
        return
    base = cs[THETA, 0]
    # Each side's walk over the heard robots only (the links). Written out here, not as a
    # function called per slot: numba counts the references of every array handed to an
    # inlined function (two atomic operations a call), which cost more than the walk itself.
    for k in range(n):
        rel_k = cs[THETA, k] - base
        acc_a = 0.0
        w_a = 0.0
        acc_b = 0.0
        w_b = 0.0
        for side in range(2):
            acc = 0.0
            rest = 1.0
            prev = 0
            j = ci[side, k]
            while j >= 0 and rest != 0.0:
                off = k - j if side == AHEAD else j - k  # ... modulo n, without a division
                if off < 0:
                    off += n
                if off <= prev:  # back at (or past) slot k: every other robot was visited
                    break
                acc = acc + rest * cs[W, j] * (cs[THETA, j] - base)
                rest = rest * (1.0 - cs[W, j])
                prev = off
                j = ci[side, j]
            if side == AHEAD:
                acc_a = acc
                w_a = 1.0 - rest
            else:
                acc_b = acc
                w_b = 1.0 - rest
        cs[U, ci[SLOTS, k]] = (gain / 2.0) * (acc_a + acc_b - (w_a + w_b) * rel_k)
