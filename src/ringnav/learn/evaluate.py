"""Held-out evaluation of a residual policy against the paper's law alone, on the vector env.

:func:`evaluate` runs one episode per seed (``RingEntryVectorEnv`` reset with the
seeds, as many steps as an episode has) and scores each by the task's return, the
tracking error after entry and the ring error at its end.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ringnav.core.errors import ConfigError
from ringnav.learn.tasks import Task, env_kwargs

#: A policy: observations (N, n_obs) -> actions (N, 2) in [-1, 1].
PolicyFn = Callable[[NDArray[np.float32]], Any]
#: Seeds of held-out episodes: training never resets with these
#: (``ringnav learn`` seeds its environments with ``seed + i``, i < ``--envs``).
HELD_OUT = 1_000_000
E1, E2, OMEGA_LAW, RING_ERROR = 0, 1, 7, 8


@dataclass(frozen=True, slots=True, kw_only=True)
class Evaluation:
    """What a policy did over held-out episodes (means and standard deviations over seeds).

    Attributes
    ----------
    episodes : int
        Number of episodes (one per seed).
    return_mean, return_std : float
        The task's return (the env's reward summed over an episode).
    tracking_rms_mean, tracking_rms_std : float
        RMS of the position error ``|(e1, e2)|`` (22) over the episode's second half, m.
    ring_error_mean, ring_error_std : float
        ``|distance to the centre - rho|`` at the episode's last sample, m.
    peak_abs_omega : float
        Largest ``|omega|`` commanded over all episodes (the law's plus the residual), rad/s.
    peak_abs_omega_entered : float
        The same over the episodes' second halves (on the ring, after the entry), rad/s.
    divergences : int
        Episodes that diverged (terminated).
    """

    episodes: int
    return_mean: float
    return_std: float
    tracking_rms_mean: float
    tracking_rms_std: float
    ring_error_mean: float
    ring_error_std: float
    peak_abs_omega: float
    peak_abs_omega_entered: float
    divergences: int

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict."""
        return asdict(self)


def _steps(task: Task) -> int:
    """Steps of an episode of ``task``: ``t_final / dt`` (the env defaults, its overrides)."""
    from ringnav.envs.ring import DEFAULT_OVERRIDES

    o = {**DEFAULT_OVERRIDES, **dict(task.env.get("overrides", {}))}
    return round(float(o["sim.t_final"]) / float(o["sim.dt"]))


def require_int_at_least(name: str, value: Any, low: int) -> None:
    """A ConfigError naming ``name`` unless ``value`` is an integer (not a bool) >= ``low``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(name, f"must be an integer >= {low}, got {value!r}")


def held_out_seeds(n: int) -> list[int]:
    """``n`` seeds that training does not use: ``HELD_OUT + i``."""
    require_int_at_least("--eval-seeds", n, 1)
    return [HELD_OUT + i for i in range(n)]


@dataclass(frozen=True, slots=True, kw_only=True)
class Scores:
    """Per-episode scores of :func:`episodes`: one entry per seed, as in :class:`Evaluation`."""

    returns: NDArray[np.float64]
    tracking_rms: NDArray[np.float64]
    ring_error: NDArray[np.float64]
    peak_abs_omega: NDArray[np.float64]
    peak_abs_omega_entered: NDArray[np.float64]
    diverged: NDArray[np.bool_]

    def summary(self) -> Evaluation:
        """Means, standard deviations, the peak and the count of divergences."""
        return Evaluation(
            episodes=int(self.returns.shape[0]),
            return_mean=float(self.returns.mean()),
            return_std=float(self.returns.std()),
            tracking_rms_mean=float(self.tracking_rms.mean()),
            tracking_rms_std=float(self.tracking_rms.std()),
            ring_error_mean=float(self.ring_error.mean()),
            ring_error_std=float(self.ring_error.std()),
            peak_abs_omega=float(self.peak_abs_omega.max()),
            peak_abs_omega_entered=float(self.peak_abs_omega_entered.max()),
            divergences=int(self.diverged.sum()),
        )


def evaluate(policy: PolicyFn | None, task: Task, seeds: Sequence[int]) -> Evaluation:
    """Run ``policy`` (None: the law alone, a zero residual) for one episode per seed.

    Parameters
    ----------
    policy : callable or None
        Observations (N, n_obs) -> actions (N, 2), e.g. a :class:`ringnav.learn.Policy`.
    task : Task
        The environment to run (:data:`ringnav.learn.tasks.TASKS`).
    seeds : sequence of int
        One episode per seed (``reset(seed=...)`` of each member).
    """
    return episodes(policy, task, seeds).summary()


def episodes(policy: PolicyFn | None, task: Task, seeds: Sequence[int]) -> Scores:
    """The per-episode scores behind :func:`evaluate` (same arguments)."""
    from ringnav.envs.ring import RingEntryVectorEnv

    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ConfigError("seeds", "needs at least one seed")
    n = len(seeds)
    vec = RingEntryVectorEnv(num_envs=n, **env_kwargs(task))
    w_scale = float(vec.config.residual[1])
    obs, _ = vec.reset(seed=seeds)
    ret, sq, count, peak, late = (np.zeros(n) for _ in range(5))
    alive = np.ones(n, dtype=np.bool_)
    diverged = np.zeros(n, dtype=np.bool_)
    last = obs.astype(np.float64)
    zero = np.zeros((n, 2))
    half = _steps(task) // 2
    k = 0
    while alive.any():  # every episode ends: truncated after t_final / dt steps
        a = zero if policy is None else np.clip(np.asarray(policy(obs), dtype=np.float64), -1, 1)
        omega = np.abs(obs[:, OMEGA_LAW] + a[:, 1] * w_scale)
        peak = np.where(alive, np.maximum(peak, omega), peak)
        if k >= half:
            late = np.where(alive, np.maximum(late, omega), late)
        obs, r, term, trunc, _ = vec.step(a)
        healthy = alive & ~term
        ret += np.where(alive, r, 0.0)
        diverged |= alive & term
        if k >= half:
            e = np.hypot(obs[:, E1], obs[:, E2])
            sq += np.where(healthy, e * e, 0.0)
            count += healthy
        last = np.where(healthy[:, None], obs, last)
        alive &= ~(term | trunc)
        k += 1
    return Scores(
        returns=ret,
        tracking_rms=np.sqrt(sq / np.maximum(count, 1)),
        ring_error=np.abs(last[:, RING_ERROR]),
        peak_abs_omega=peak,
        peak_abs_omega_entered=late,
        diverged=diverged,
    )


__all__ = ["HELD_OUT", "Evaluation", "Scores", "episodes", "evaluate", "held_out_seeds"]
