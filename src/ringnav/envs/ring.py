"""Gymnasium environments of ring entry: one robot, one scenario, the paper's law underneath.

:class:`RingEntryEnv` (``ringnav/RingEntry-v0``) and :class:`RingEntryVectorEnv` (its
``vector_entry_point``) run the same steps (:mod:`ringnav.envs.kernel`): the single
env is the vector env's arithmetic on one row, so a member of the vector env and a
single env given the same seed and actions follow the same trajectory, bit for bit.
docs/LEARNING.md documents the spaces, the reward and the episode's end.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from ringnav.batch import layout as L
from ringnav.batch.closed_loop import Table
from ringnav.batch.stepper import ACT_OVERRIDE, ACT_RESIDUAL, NO_ACTION, Run, prepare, sample
from ringnav.core.elementary import SCALAR, rebind
from ringnav.core.errors import ConfigError, require_choice, require_extra
from ringnav.envs import kernel as K
from ringnav.scenarios.loader import Scenario, load_scenario
from ringnav.scenarios.pack import pack

gym = require_extra("gymnasium", "envs", feature="ringnav.envs")
from gymnasium import spaces  # noqa: E402
from gymnasium.utils import seeding  # noqa: E402
from gymnasium.vector import AutoresetMode, VectorEnv  # noqa: E402

ACTIONS = ("residual", "full")
STARTS = ("random", "scenario")
#: The environments' defaults: a control period and an episode that suit learning
#: (the paper's 1 ms period makes 20 000 steps an episode).
DEFAULT_OVERRIDES: Mapping[str, Any] = {"sim.dt": 0.02, "sim.max_step": 0.005, "sim.t_final": 20.0}

#: The reward's default weights (docs/LEARNING.md).
DEFAULT_WEIGHTS = K.Weights(position=1.0, heading=0.5, effort=0.05, progress=0.2, diverged=10.0)


@dataclass(frozen=True, kw_only=True)
class EnvConfig:
    """What an environment runs (the keyword arguments of ``gym.make``).

    Attributes
    ----------
    scenario : str
        A bundled scenario's name or a TOML file (single robot, on the batch engine).
    overrides : mapping
        ``section.key`` values on top of it (as ``--set``), after :data:`DEFAULT_OVERRIDES`.
    action : {"residual", "full"}
        ``"residual"``: the action, in [-1, 1]^2, times ``residual`` is added to the
        law's (v, omega); ``"full"``: times the input limits, it replaces them.
    residual : (float, float)
        Largest residual on v (m/s) and omega (rad/s).
    input_limits : (float, float) or None
        The full action's scale (m/s, rad/s); default the scenario's input limits.
    start : {"random", "scenario"}
        ``"random"``: ``reset(seed=...)`` draws the robot's pose (position uniform over
        the annulus ``start_radius`` times the ring's radius around its centre, heading
        uniform) and the reference starts where the robot is (the circle: at its
        nearest phase); ``"scenario"``: every episode starts as the scenario does.
    start_radius : (float, float)
        Inner and outer radius of the start annulus, in ring radii (inner > 0: the
        Van der Pol reference never leaves the centre, its equilibrium).
    weights : Weights
        The reward's weights (docs/LEARNING.md).
    """

    scenario: str = "fig2"
    overrides: Mapping[str, Any] = field(default_factory=dict)
    action: Literal["residual", "full"] = "residual"
    residual: tuple[float, float] = (0.5, 2.0)
    input_limits: tuple[float, float] | None = None
    start: Literal["random", "scenario"] = "random"
    start_radius: tuple[float, float] = (0.25, 2.5)
    weights: K.Weights = DEFAULT_WEIGHTS

    def __post_init__(self) -> None:
        require_choice("start", self.start, STARTS)
        check_action_settings(self)
        _pair("start_radius", self.start_radius, lambda v: v >= 0, ">= 0")
        r0, r1 = self.start_radius
        if not 0 < r0 <= r1:
            raise ConfigError("start_radius", f"must be 0 < inner <= outer, got {r0!r}, {r1!r}")
        check_weights(self.weights)


def check_action_settings(config: Any) -> None:
    """The checks an environment's config shares: ``action`` one of :data:`ACTIONS`, the
    ``residual`` bound and the optional ``input_limits`` two finite numbers > 0."""
    require_choice("action", config.action, ACTIONS)
    _pair("residual", config.residual, lambda v: v > 0, "> 0")
    if config.input_limits is not None:
        _pair("input_limits", config.input_limits, lambda v: v > 0, "> 0")


def check_weights(weights: Any) -> None:
    """Each reward weight of the named tuple ``weights`` finite and >= 0."""
    for name, value in weights._asdict().items():
        if not (math.isfinite(value) and value >= 0):
            raise ConfigError(f"weights.{name}", f"must be finite and >= 0, got {value!r}")


def _pair(name: str, value: Any, ok: Any, rule: str) -> None:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be two numbers, got {value!r}") from None
    if not all(math.isfinite(v) and ok(v) for v in (a, b)):
        raise ConfigError(name, f"must be two finite numbers {rule}, got {value!r}")


class Episodes:
    """``n`` environments of one :class:`EnvConfig`: the packed rows, the buffers and
    the steps (compiled when numba is installed, else interpreted)."""

    def __init__(self, config: EnvConfig, n: int, *, compiled: bool | None = None) -> None:
        self.config = config
        self.scenario = _scenario(config)
        inputs = pack(self.scenario, n=n)
        if not bool(inputs.valid.all()):
            raise ConfigError("scenario", inputs.errors[0])
        self.inputs = inputs
        sim = inputs.config
        run = Run(int(sim.n_steps), float(sim.dt), int(sim.substeps), float(sim.divergence_radius))
        self.batch = K.Batch(inputs.params, inputs.table, inputs.table_start, inputs.table_len, run)
        row = inputs.params[0]
        ring = _prepare(row, Table(inputs.table, 0, 1), run).ring  # the metrics' ring
        self.centre = (float(ring.cx), float(ring.cy))
        self.rho = float(ring.rho)
        #: Which rows' references start as a phase on the ring (the circle's), not at a point.
        self.phased = L.phase_members(inputs.params[:, L.REF_KIND])
        self.kind = ACT_RESIDUAL if config.action == "residual" else ACT_OVERRIDE
        self.scale = _scale(config, row)
        self.buffers = K.Buffers(
            np.zeros((n, K.WIDTH)),
            np.zeros((n, K.N_OBS)),
            np.zeros(n, dtype=np.int64),
            np.zeros(n),
            np.zeros(n, dtype=np.bool_),
            np.zeros(n, dtype=np.bool_),
        )
        self.q0 = inputs.q0.copy()
        self.s0 = inputs.s0.copy()
        self._reset, self._step = _steps(compiled)

    def guarantee(self) -> dict[str, Any]:
        """What of the law's guarantee survives the residual (docs/LEARNING.md): the
        residual enters (1)-(3) as a matched disturbance, so (33)-(34) hold with
        ``D = max(A1 + dv, A2 + domega)`` while ``ks > D`` and the input limits do not act."""
        row = self.inputs.params[0]
        quiet = row[L.DIST_KIND] == L.DIST_NONE
        a1, a2 = (0.0, 0.0) if quiet else (abs(float(row[L.A1])), abs(float(row[L.A2])))
        if self.config.action == "full":
            return {"ks": float(row[L.KS]), "D": math.inf, "holds": False}
        bound = max(a1 + self.scale[0], a2 + self.scale[1])
        return {"ks": float(row[L.KS]), "D": bound, "holds": bool(row[L.KS] > bound)}

    @property
    def n(self) -> int:
        """Number of environments."""
        return int(self.q0.shape[0])

    def draw_start(self, i: int, rng: np.random.Generator) -> None:
        """Draw row ``i``'s start (``start = "random"``) from ``rng``."""
        if self.config.start != "random":
            return
        row = self.inputs.params[i]
        r0, r1 = self.config.start_radius
        u = rng.random(3)
        r = self.rho * math.sqrt(r0 * r0 + u[0] * (r1 * r1 - r0 * r0))
        phi = math.pi * (2.0 * u[1] - 1.0)
        x, y = self.centre[0] + r * math.cos(phi), self.centre[1] + r * math.sin(phi)
        self.q0[i] = (x, y, math.pi * (2.0 * u[2] - 1.0))
        if row[L.EXIT_ON] > 0.5:
            return  # a ring exit starts its reference on the ring, as the scenario says
        self.s0[i] = (phi, 0.0) if self.phased[i] else (x, y)

    def reset(self, idx: NDArray[np.int64]) -> None:
        """Start the episodes of rows ``idx`` from their drawn starts."""
        self._reset(self.batch, self.q0, self.s0, idx, self.buffers)

    def step(self, actions: NDArray[np.float64], active: NDArray[np.bool_]) -> None:
        """One step of the ``active`` rows with ``actions`` (N, 2) in [-1, 1]."""
        a = K.Actions(actions, self.kind, self.scale, self.config.weights, active)
        self._step(self.batch, a, self.buffers)

    def pose(self, i: int) -> tuple[float, float, float]:
        """Row ``i``'s robot pose ``(x, y, theta)``."""
        st = K.row_state(self.buffers.S[i])
        return float(st.x), float(st.y), float(st.th)

    def reference(self, i: int) -> tuple[float, float]:
        """Row ``i``'s reference position at its current sample."""
        b = self.batch
        mb = _prepare(b.P[i], Table(b.tab, b.tstart[i], b.tlen[i]), b.run)
        st = K.row_state(self.buffers.S[i])
        smp, _, _ = _sample(mb, st, int(self.buffers.K[i]) * self.batch.run.dt, NO_ACTION)
        return float(smp.xr), float(smp.yr)


def _scenario(config: EnvConfig) -> Scenario:
    sc = load_scenario(config.scenario)
    return sc.with_overrides({**DEFAULT_OVERRIDES, **dict(config.overrides)})


def _scale(config: EnvConfig, row: NDArray[np.float64]) -> tuple[float, float]:
    if config.action == "residual":
        return float(config.residual[0]), float(config.residual[1])
    if config.input_limits is not None:
        return float(config.input_limits[0]), float(config.input_limits[1])
    v, w = float(row[L.LIM_V]), float(row[L.LIM_W])
    if v > 0 and w > 0:
        return v, w
    raise ConfigError(
        "input_limits",
        'action = "full" needs the input limits: the scenario sets none, so give '
        "input_limits = (v_max, omega_max)",
    )


def _steps(compiled: bool | None) -> tuple[Any, Any]:
    if compiled is None:
        from ringnav.batch.single import has_numba

        compiled = has_numba()
    if compiled:
        from ringnav.envs import kernel_numba

        return kernel_numba.reset_envs, kernel_numba.step_envs
    return K.interpreted_reset, K.interpreted_step


_prepare = rebind(prepare, SCALAR)
_sample = rebind(sample, SCALAR)


def _actions(actions: Any, n: int) -> NDArray[np.float64]:
    """``actions`` as ``(n, 2)`` floats clipped to [-1, 1]; a ConfigError naming the first
    bad one if they are not ``n`` pairs of finite numbers."""
    try:
        a = np.asarray(actions, dtype=np.float64).reshape(n, 2)
    except (TypeError, ValueError):
        shape = np.shape(actions)
        raise ConfigError("action", f"must be {n} pair(s) of numbers, got shape {shape}") from None
    bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
    if bad.size:
        i = int(bad[0])
        where = "action" if n == 1 else f"action[{i}]"
        raise ConfigError(where, f"must be finite, got {a[i].tolist()!r}")
    return np.clip(a, -1.0, 1.0)


def _observation_space(n: int | None = None) -> spaces.Box:
    shape = (K.N_OBS,) if n is None else (n, K.N_OBS)
    return spaces.Box(-K.OBS_BOUND, K.OBS_BOUND, shape=shape, dtype=np.float32)


def _action_space(n: int | None = None) -> spaces.Box:
    shape = (2,) if n is None else (n, 2)
    return spaces.Box(-1.0, 1.0, shape=shape, dtype=np.float32)


class RingEntryEnv(gym.Env):  # type: ignore[name-defined]
    """One robot entering and circulating on the ring of a scenario (``ringnav/RingEntry-v0``).

    Keyword arguments are the fields of :class:`EnvConfig`, plus ``render_mode``
    (``"rgb_array"``: the GIF's drawing of the episode so far) and ``compiled``.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self, *, render_mode: str | None = None, compiled: bool | None = None, **kwargs: Any
    ) -> None:
        if render_mode is not None:
            require_choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self.render_mode = render_mode
        self.config = EnvConfig(**kwargs)
        self._ep = Episodes(self.config, 1, compiled=compiled)
        self.observation_space = _observation_space()
        self.action_space = _action_space()
        self._all = np.zeros(1, dtype=np.int64)
        self._on = np.ones(1, dtype=np.bool_)
        self._trail: list[tuple[float, ...]] = []
        self._guarantee = {f"guarantee_{k}": v for k, v in self._ep.guarantee().items()}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        self._ep.draw_start(0, self.np_random)
        self._ep.reset(self._all)
        self._trail = [self._frame()] if self.render_mode is not None else []
        return self._ep.buffers.O[0].astype(np.float32), {"t": 0.0, **self._guarantee}

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        a = _actions(action, 1)
        self._ep.step(a, self._on)
        b = self._ep.buffers
        if self.render_mode is not None:
            self._trail.append(self._frame())
        info = {"t": float(b.K[0]) * self._ep.batch.run.dt}
        return b.O[0].astype(np.float32), float(b.R[0]), bool(b.T[0]), bool(b.U[0]), info

    def _frame(self) -> tuple[float, ...]:
        t = float(self._ep.buffers.K[0]) * self._ep.batch.run.dt
        return (t, *self._ep.pose(0), *self._ep.reference(0))

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode != "rgb_array":
            return None
        from ringnav.references.ring import Ring
        from ringnav.viz.animate import render_frame
        from ringnav.viz.frames import AnimationOptions

        cols = np.array(self._trail).T
        names = ("t", "x", "y", "theta", "x_r", "y_r")
        ring = Ring(cx=self._ep.centre[0], cy=self._ep.centre[1], rho=self._ep.rho)
        opts = AnimationOptions(size=4.0, dpi=80)
        return render_frame(dict(zip(names, cols, strict=True)), ring=ring, options=opts)


class RingEntryVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`RingEntryEnv` stepped in one call of the compiled
    kernel. Autoreset is gymnasium's ``NEXT_STEP`` mode: the step after an episode ends
    resets that environment (reward 0, not terminated, not truncated; its action is
    ignored). ``reset(seed=s)`` seeds environment ``i`` with ``s + i``, as
    ``SyncVectorEnv`` does."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012 (VectorEnv's own)

    def __init__(self, num_envs: int = 1, *, compiled: bool | None = None, **kwargs: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ConfigError("num_envs", f"must be an integer >= 1, got {num_envs!r}")
        self.num_envs = num_envs
        self.config = EnvConfig(**kwargs)
        self._ep = Episodes(self.config, num_envs, compiled=compiled)
        self.single_observation_space = _observation_space()
        self.single_action_space = _action_space()
        self.observation_space = _observation_space(num_envs)
        self.action_space = _action_space(num_envs)
        self._rngs = [seeding.np_random(None)[0] for _ in range(num_envs)]
        self._done = np.zeros(num_envs, dtype=np.bool_)

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ConfigError("seed", f"needs {n} seeds (one per env), got {len(seeds)}")
        if seed is not None:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        for i in range(n):
            self._ep.draw_start(i, self._rngs[i])
        self._ep.reset(np.arange(n, dtype=np.int64))
        self._done[:] = False
        return self._ep.buffers.O.astype(np.float32), {}

    def step(self, actions: Any) -> tuple[Any, ...]:
        a = _actions(actions, self.num_envs)
        again = np.flatnonzero(self._done)
        for i in again.tolist():
            self._ep.draw_start(i, self._rngs[i])
        if again.size:
            self._ep.reset(again)
        self._ep.step(a, ~self._done)
        b = self._ep.buffers
        self._done = b.T | b.U
        return b.O.astype(np.float32), b.R.copy(), b.T.copy(), b.U.copy(), {}


__all__ = [
    "DEFAULT_OVERRIDES",
    "EnvConfig",
    "Episodes",
    "RingEntryEnv",
    "RingEntryVectorEnv",
    "check_action_settings",
    "check_weights",
]
