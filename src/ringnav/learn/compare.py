"""The law alone, the law plus a learned residual and the benchmark's baselines, on one task.

:func:`compare` runs every method from the same held-out start poses as
:func:`ringnav.learn.evaluate` (drawn by the env's seeded draw,
:meth:`ringnav.envs.ring.Episodes.draw_start`), under the task's disturbance and
control period, and scores each on what they all do: follow the ring. The
baselines of ``ringnav benchmark`` (:data:`ringnav.benchmark.METHODS`) track the
ring or a circle on it, not the env's Van der Pol reference, so the scores are
the ring error ``|p - c| - rho`` (its RMS over the episode's second half and its
value at the end), the peak ``|omega|`` commanded over the second half and the
divergences. docs/LEARNING.md ("Against the baselines") reports them.

The law and the residual run on the vector env (the kernel, with the scenario's
own limits: ``fig3`` sets none); the baselines run on the batch engine
(:func:`ringnav.dispatch.simulate`) with the same period and RK4 substeps, built
by the benchmark's own methods with its robot limits (``limited``, the default)
or with none, and its sign discretization (the implicit sign; the method
``smc-vdp-gov-explicit`` keeps the explicit one, the env's law) unless ``sign``
says another.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ringnav.core.errors import ConfigError
from ringnav.learn.evaluate import OMEGA_LAW, RING_ERROR, PolicyFn
from ringnav.learn.tasks import Task, env_kwargs

#: The names of the two rows that run on the env.
LAW, LEARNED = "law", "law+residual"


@dataclass(frozen=True, slots=True, kw_only=True)
class RingScore:
    """One method over every held-out start (means and standard deviations over the starts).

    Attributes
    ----------
    method : str
        ``"law"``, ``"law+residual"`` or a benchmark method's name.
    episodes : int
        Number of starts.
    ring_rms_mean, ring_rms_std : float
        RMS of ``|p - c| - rho`` over the episode's second half (t >= t_final / 2), m.
    ring_final_mean, ring_final_std : float
        ``| |p - c| - rho |`` at the episode's last sample, m.
    peak_abs_omega_entered : float
        Largest ``|omega|`` commanded over the second halves of all episodes, rad/s.
    divergences : int
        Episodes that diverged.
    """

    method: str
    episodes: int
    ring_rms_mean: float
    ring_rms_std: float
    ring_final_mean: float
    ring_final_std: float
    peak_abs_omega_entered: float
    divergences: int

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict."""
        return asdict(self)


def _score(
    method: str,
    ring_err: NDArray[np.float64],
    omega: NDArray[np.float64],
    diverged: NDArray[np.bool_],
) -> RingScore:
    """Scores from the signed ring errors ``(N, samples)`` of the second half (NaN after a
    divergence), its commanded ``omega`` ``(N, commands)`` and the divergences ``(N,)``."""
    ok = np.isfinite(ring_err)
    count = np.maximum(ok.sum(axis=1), 1)
    rms = np.sqrt(np.where(ok, ring_err * ring_err, 0.0).sum(axis=1) / count)
    last = np.array(
        [abs(r[f][-1]) if f.any() else np.nan for r, f in zip(ring_err, ok, strict=True)]
    )
    healthy = ~diverged
    pick = rms[healthy] if healthy.any() else rms
    final = last[healthy] if healthy.any() else last
    return RingScore(
        method=method,
        episodes=int(ring_err.shape[0]),
        ring_rms_mean=float(pick.mean()),
        ring_rms_std=float(pick.std()),
        ring_final_mean=float(final.mean()),
        ring_final_std=float(final.std()),
        peak_abs_omega_entered=float(np.nanmax(np.abs(omega))),
        divergences=int(diverged.sum()),
    )


def _sim(task: Task) -> Any:
    """The ``[sim]`` section the env runs ``task`` with (its defaults and overrides)."""
    from ringnav.envs.ring import EnvConfig, Episodes

    return Episodes(EnvConfig(**env_kwargs(task)), 1).scenario.config.sim


def start_poses(task: Task, seeds: Sequence[int]) -> NDArray[np.float64]:
    """The start poses ``(N, 3)`` that the env's ``reset(seed=seeds)`` draws for ``task``."""
    from gymnasium.utils import seeding

    from ringnav.envs.ring import EnvConfig, Episodes

    ep = Episodes(EnvConfig(**env_kwargs(task)), len(seeds))
    for i, s in enumerate(seeds):
        ep.draw_start(i, seeding.np_random(int(s))[0])
    return ep.q0.copy()


def env_rows(task: Task, seeds: Sequence[int], policy: PolicyFn | None) -> RingScore:
    """``policy`` (None: the law alone) on the vector env, scored as :class:`RingScore`."""
    from ringnav.envs.ring import RingEntryVectorEnv

    n = len(seeds)
    sim = _sim(task)
    steps = round(sim.t_final / sim.dt)
    half = steps // 2
    vec = RingEntryVectorEnv(num_envs=n, **env_kwargs(task))
    w_scale = float(vec.config.residual[1])
    obs, _ = vec.reset(seed=[int(s) for s in seeds])
    ring = np.full((n, steps - half + 1), np.nan)
    omega = np.full((n, steps - half), np.nan)
    alive = np.ones(n, dtype=np.bool_)
    diverged = np.zeros(n, dtype=np.bool_)
    zero = np.zeros((n, 2))
    for k in range(steps):
        a = zero if policy is None else np.clip(np.asarray(policy(obs), dtype=np.float64), -1, 1)
        if k >= half:
            w = obs[:, OMEGA_LAW] + a[:, 1] * w_scale
            omega[:, k - half] = np.where(alive, w, np.nan)
        obs, _, term, trunc, _ = vec.step(a)
        diverged |= alive & term
        alive &= ~term
        if k >= half - 1:  # the sample at t = (k + 1) dt >= t_final / 2
            ring[:, k + 1 - half] = np.where(alive, obs[:, RING_ERROR], np.nan)
        alive &= ~trunc
    return _score(LEARNED if policy is not None else LAW, ring, omega, diverged)


def baseline_rows(
    task: Task,
    q0: NDArray[np.float64],
    methods: Sequence[str] | None = None,
    *,
    limited: bool = True,
    sign: str | None = None,
) -> list[RingScore]:
    """The benchmark's ``methods`` (default all) from the starts ``q0``, on ``task``'s
    scenario, disturbance, period and substeps; ``limited``: with the benchmark's robot
    limits (else none); ``sign``: the law's sign mode (default the benchmark's)."""
    from ringnav.benchmark import METHODS, method_named
    from ringnav.dispatch import simulate
    from ringnav.sim.loop import SimConfig

    setup, config, sim = baseline_inputs(task, sign)
    chosen = METHODS if methods is None else tuple(method_named(m) for m in methods)
    rows = []
    for m in chosen:
        loop = replace(m.build(setup, q0), disturbance=config.disturbance_model())
        if not limited:
            loop = replace(loop, limits=None)
        traj = simulate(loop, SimConfig(t_final=sim.t_final, dt=sim.dt, max_step=sim.max_step))
        late = slice((np.asarray(traj.t).size - 1) // 2, None)  # t >= t_final / 2, as the env
        err = np.asarray(setup.ring.radius_error(traj.x, traj.y), dtype=np.float64)
        diverged = (np.asarray(traj.status) != "ok") | ~np.isfinite(err[:, -1])
        ring_err = np.where(np.isfinite(err), err, np.nan)[:, late]
        omega = np.asarray(traj.omega, dtype=np.float64)[:, late][:, :-1]
        rows.append(_score(m.name, ring_err, omega, diverged))
    return rows


def baseline_inputs(task: Task, sign: str | None = None) -> tuple[Any, Any, Any]:
    """The benchmark's set-up, run settings and ``task``'s sim section.

    The set-up is :func:`ringnav.benchmark.scenario.benchmark_inputs` of the task's
    scenario at its period and length (the ring, the oscillator, the law's gains,
    the disturbance) with the benchmark's own governor (the governed methods need
    one; ``fig3`` has none) and sign mode (``sign``: another, e.g. the scenario's).
    """
    from ringnav.benchmark import BenchmarkSetup
    from ringnav.benchmark.scenario import benchmark_inputs
    from ringnav.envs.ring import EnvConfig
    from ringnav.scenarios.loader import load_scenario

    config = EnvConfig(**env_kwargs(task))
    sim = _sim(task)
    base = BenchmarkSetup()
    own = {k: v for k, v in config.overrides.items() if k != "sim.max_step"}
    sc = load_scenario(config.scenario).with_overrides(
        {
            **own,
            "sim.dt": sim.dt,
            "sim.t_final": sim.t_final,
            "reference.v_max": base.governor_v_max,
            "reference.omega_max": base.governor_omega_max,
            "controller.sign": sign or base.smc_sign,
        }
    )
    setup, bconfig = benchmark_inputs(sc)
    return setup, bconfig, sim


def compare(
    policy: PolicyFn | None,
    task: Task,
    seeds: Sequence[int],
    methods: Sequence[str] | None = None,
    *,
    limited: bool = True,
    sign: str | None = None,
) -> list[RingScore]:
    """The law alone, the law + ``policy`` (skipped when None) and the benchmark's
    ``methods`` (default all) from the held-out starts of ``seeds``, each a :class:`RingScore`.

    Parameters
    ----------
    policy : callable or None
        Observations (N, n_obs) -> actions (N, 2), e.g. a :class:`ringnav.learn.Policy`.
    task : Task
        The task (:data:`ringnav.learn.tasks.TASKS`): its scenario, period and length.
    seeds : sequence of int
        One start per seed, drawn as ``reset(seed=...)`` draws it.
    methods : sequence of str or None
        Names of :data:`ringnav.benchmark.METHODS`.
    limited : bool
        Run the baselines under the benchmark's robot limits (True) or none.
    sign : str or None
        The baselines' sign mode of the law (``controller.sign``); None: the benchmark's.
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ConfigError("seeds", "needs at least one seed")
    rows = [env_rows(task, seeds, None)]
    if policy is not None:
        rows.append(env_rows(task, seeds, policy))
    return rows + baseline_rows(task, start_poses(task, seeds), methods, limited=limited, sign=sign)


def table(rows: Sequence[RingScore]) -> str:
    """``rows`` as the Markdown table of docs/LEARNING.md ("Against the baselines")."""
    lines = [
        "| method | ring error RMS, second half, m | ring error at the end, m "
        "| peak \\|omega\\|, second half, rad/s | divergences |",
        "|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r.method} | {r.ring_rms_mean:.5f} ± {r.ring_rms_std:.5f} "
            f"| {r.ring_final_mean:.5f} ± {r.ring_final_std:.5f} "
            f"| {r.peak_abs_omega_entered:.3f} | {r.divergences} |"
        )
    return "\n".join(lines)


__all__ = [
    "LAW",
    "LEARNED",
    "RingScore",
    "baseline_rows",
    "compare",
    "env_rows",
    "start_poses",
    "table",
]
