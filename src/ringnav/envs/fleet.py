"""A PettingZoo environment of a fleet on the ring: N robots, one agent each, the filter on.

:class:`RingFleetParallelEnv` steps a bundled or user fleet scenario (``scenario.kind =
'fleet'``, the fleet engine's) one sample at a time with the fleet's own step
(:func:`~ringnav.fleet.simulate.fleet_decide`, :func:`~ringnav.fleet.simulate.fleet_advance`):
nothing else steps the model, and with a zero action it follows
:func:`~ringnav.fleet.simulate.simulate_fleet` from the same start bit for bit.

Action. Each agent ``robot_i`` gives ``a`` in [-1, 1]^2 per sample. ``"residual"`` (the
default): ``a`` times ``residual`` is added to the law's (v, omega) of robot i (after
its input limits); ``"full"``: ``a`` times the input limits replaces it. Either way the
sum is limited to the robots' input limits and then passes through the fleet's CBF
safety filter (:mod:`ringnav.fleet.safety`) like the law's own inputs, so the filter
stays on. What then holds, for any actions: every applied input is within the input
box, and at each sample every robot's applied input keeps its half of every pairwise
barrier condition ``dh_ij/dt >= -gamma h_ij`` (``h_ij`` the projection points' distance
minus ``D``) whenever the box allows it; when it does not, the input is the box's least
violating one and the sample counts in ``infos[agent]["infeasible"]``. As for the law
alone, the condition is imposed at the samples on inputs held over the period (the
continuous-time invariance of ``h_ij >= 0`` is the filter's, not the sampled loop's).
What no longer holds with a nonzero action is the law's own convergence (the Lyapunov
decrease of (32)): the tracking and the spacing are the policy's to keep.

Observation (:data:`OBSERVATION`, then :data:`NEIGHBOUR` for each of the ``neighbours``
nearest robots, nearest first, by centre distance; rows beyond ``N - 1`` are zeros with
``present = 0``). Clipped to ``[-OBS_BOUND, OBS_BOUND]``, NaN as 0.

Reward of agent i per step ``dt`` (:class:`FleetWeights`), at the sample reached:
``-dt (position (e1^2 + e2^2) + heading (1 - cos e3) + effort |(u - u_law) / scale|^2
+ spacing gap_error^2) - collision [collided] - diverged [diverged]``, with ``u`` the
applied (filtered) input. Robot i has collided when its distance to another robot is
below ``D``: the filter's safe distance between projection points with the filter on,
``2 fleet.radius`` between centres with it off.

Episode. A robot that diverges (non-finite or beyond ``sim.divergence_radius``) or,
with ``collision_ends``, collides ends the episode of every agent (all terminated: the
fleet is one system); otherwise every agent is truncated at ``sim.t_final``.
docs/LEARNING.md, "Fleets (PettingZoo)", has the numbers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ringnav.core.errors import ConfigError, require_choice, require_extra
from ringnav.drivers.fleet_run import check_fleet_budget
from ringnav.envs.kernel import OBS_BOUND
from ringnav.envs.ring import check_action_settings, check_weights
from ringnav.fleet import Fleet
from ringnav.fleet.coordinate import Coordinated
from ringnav.fleet.metrics import gap_error
from ringnav.fleet.model import healthy
from ringnav.fleet.phase import ring_phase
from ringnav.fleet.simulate import FleetState, fleet_advance, fleet_decide, fleet_init
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.build_fleet import FleetSetup, build_fleet
from ringnav.scenarios.engines import FLEET, check_engine
from ringnav.scenarios.loader import Scenario, load_scenario
from ringnav.sim.loop import SimConfig

require_extra("pettingzoo", "envs", feature="ringnav.envs.RingFleetParallelEnv")
from gymnasium import spaces  # noqa: E402
from gymnasium.utils import seeding  # noqa: E402
from pettingzoo import ParallelEnv  # noqa: E402

#: An agent's own part of its observation, in order (robot frame for the errors).
OBSERVATION: tuple[tuple[str, str, str], ...] = (
    ("e1", "m", "along-track error (22): the reference ahead of the robot"),
    ("e2", "m", "cross-track error (22): the reference to the robot's left"),
    ("sin_e3", "1", "sine of the heading error e3 (22)"),
    ("cos_e3", "1", "cosine of the heading error e3 (22)"),
    ("v_r", "m/s", "the re-timed reference speed (lambda_i times (19))"),
    ("omega_r", "rad/s", "the re-timed reference turn rate (lambda_i times (21))"),
    ("v_law", "m/s", "the law's speed at this sample, after the input limits"),
    ("omega_law", "rad/s", "the law's turn rate at this sample, after the input limits"),
    ("gap_error", "rad", "ring-phase gap to the slot ahead minus its target (> 0: too far behind)"),
)
#: Each neighbour's part, in the agent's body frame (x along its heading, y to its left);
#: velocities are those of the inputs held over the last period (zero at reset).
NEIGHBOUR: tuple[tuple[str, str, str], ...] = (
    ("dx", "m", "its position relative to the robot, along the robot's heading"),
    ("dy", "m", "its position relative to the robot, to the robot's left"),
    ("dvx", "m/s", "its velocity relative to the robot's, along the robot's heading"),
    ("dvy", "m/s", "its velocity relative to the robot's, to the robot's left"),
    ("present", "1", "1 for a robot, 0 for padding (fewer than `neighbours` others)"),
)
STARTS = ("scenario", "random")


class FleetWeights(NamedTuple):
    """The fleet reward's weights (module docstring): per second of tracking error,
    effort and squared gap error; per collision and per divergence."""

    position: float
    heading: float
    effort: float
    spacing: float
    collision: float
    diverged: float


DEFAULT_FLEET_WEIGHTS = FleetWeights(
    position=1.0, heading=0.5, effort=0.05, spacing=1.0, collision=10.0, diverged=10.0
)


@dataclass(frozen=True, kw_only=True)
class FleetEnvConfig:
    """What a fleet environment runs (the keyword arguments of :class:`RingFleetParallelEnv`).

    Attributes
    ----------
    scenario : str
        A bundled fleet scenario's name or a TOML file (``scenario.kind = 'fleet'``, ideal plant).
    overrides : mapping
        ``section.key`` values on top of it (as ``--set``), e.g. ``{"fleet.n": 20}``.
    action : {"residual", "full"}
        As :class:`~ringnav.envs.ring.EnvConfig`'s (module docstring).
    residual : (float, float)
        Largest residual on v (m/s) and omega (rad/s).
    input_limits : (float, float) or None
        The full action's scale (m/s, rad/s); default ``fleet.v_limit``, ``fleet.omega_limit``.
    neighbours : int
        How many nearest robots each agent observes (>= 0; padded beyond ``N - 1``).
    start : {"scenario", "random"}
        ``"scenario"``: every episode starts at the scenario's starts; ``"random"``:
        ``reset(seed=...)`` draws ``fleet.start_seed`` and the starts in the scenario's
        random start region (a scenario with explicit ``fleet.starts`` is refused).
    collision_ends : bool
        Whether a collision ends the episode (a divergence always does).
    weights : FleetWeights
        The reward's weights.
    """

    scenario: str = "fleet-merge"
    overrides: Mapping[str, Any] = field(default_factory=dict)
    action: Literal["residual", "full"] = "residual"
    residual: tuple[float, float] = (0.5, 2.0)
    input_limits: tuple[float, float] | None = None
    neighbours: int = 4
    start: Literal["scenario", "random"] = "scenario"
    collision_ends: bool = True
    weights: FleetWeights = DEFAULT_FLEET_WEIGHTS

    def __post_init__(self) -> None:
        check_action_settings(self)
        require_choice("start", self.start, STARTS)
        k = self.neighbours
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise ConfigError("neighbours", f"must be an integer >= 0, got {k!r}")
        if not isinstance(self.collision_ends, bool):
            raise ConfigError(
                "collision_ends", f"must be true or false, got {self.collision_ends!r}"
            )
        if not isinstance(self.weights, FleetWeights):
            raise ConfigError("weights", f"must be a FleetWeights, got {self.weights!r}")
        check_weights(self.weights)


def _scenario(config: FleetEnvConfig) -> Scenario:
    sc = load_scenario(config.scenario).with_overrides(dict(config.overrides))
    check_engine(sc, FLEET)
    check_fleet_budget(sc)
    if config.start == "random" and sc.config.fleet.starts:
        raise ConfigError(
            "start", f"= 'random' needs a random start region, but scenario "
            f"{config.scenario!r} sets fleet.starts; use start = 'scenario'",
        )  # fmt: skip
    return sc


def _scale(config: FleetEnvConfig, fleet: Fleet) -> NDArray[np.float64]:
    if config.action == "residual":
        return np.array(config.residual, dtype=np.float64)
    if config.input_limits is not None:
        return np.array(config.input_limits, dtype=np.float64)
    if fleet.v_limit > 0 and fleet.omega_limit > 0:
        return np.array((fleet.v_limit, fleet.omega_limit))
    raise ConfigError(
        "input_limits",
        'action = "full" needs the input limits: the scenario sets no fleet.v_limit and '
        "fleet.omega_limit, so give input_limits = (v_max, omega_max)",
    )


class RingFleetParallelEnv(ParallelEnv):
    """The robots of a fleet scenario as agents ``robot_0`` .. ``robot_{N-1}`` (module docstring).

    Keyword arguments are the fields of :class:`FleetEnvConfig`. ``infos[agent]`` holds
    ``t`` (s), ``filtered`` and ``infeasible`` (the filter's flags this step) and
    ``collided``.
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "ringnav_fleet_v0", "render_modes": []}

    def __init__(self, **kwargs: Any) -> None:
        self.config = FleetEnvConfig(**kwargs)
        self._scenario = _scenario(self.config)
        setup = build_fleet(self._scenario)
        self._sim: SimConfig = build_sim(self._scenario)
        self._setup(setup)
        n = setup.q0.shape[0]
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._scale = _scale(self.config, self.fleet)
        width = len(OBSERVATION) + len(NEIGHBOUR) * self.config.neighbours
        obs = spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(width,), dtype=np.float32)
        act = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        # One space object per agent, the same on every call (parallel_api_test checks it).
        self._obs_spaces = {
            a: obs if i == 0 else _copy(obs) for i, a in enumerate(self.possible_agents)
        }
        self._act_spaces = {
            a: act if i == 0 else _copy(act) for i, a in enumerate(self.possible_agents)
        }
        self._rng = seeding.np_random(None)[0]

    def _setup(self, setup: FleetSetup) -> None:
        self.fleet = setup.fleet
        # The law without the filter: the env applies the filter after the action.
        self._unfiltered = dataclasses.replace(setup.fleet, safety=None)
        self.q0, self.s0 = setup.q0, setup.s0

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_spaces[agent]

    @property
    def state_now(self) -> FleetState:
        """The fleet's state at the current sample."""
        return self._state

    @property
    def decision(self) -> Coordinated:
        """The fleet's decision at the current sample, before the actions and the filter
        (its ``u_nom`` is the law's output the agents observe; its ``u`` is not filtered)."""
        return self._c

    @property
    def applied(self) -> NDArray[np.float64]:
        """The inputs ``(N, 2)`` applied over the last period (zeros at reset)."""
        return self._u

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[np.float32]], dict[str, dict[str, Any]]]:
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                raise ConfigError("seed", f"must be an integer >= 0 or None, got {seed!r}")
            self._rng = seeding.np_random(seed)[0]
        if self.config.start == "random":
            start_seed = int(self._rng.integers(0, 2**31 - 1))
            self._setup(
                build_fleet(self._scenario.with_overrides({"fleet.start_seed": start_seed}))
            )
        self._state, self._slots = fleet_init(self.fleet, self.q0, self.s0)
        self._u = np.zeros_like(self.q0[:, :2])
        self._decide()
        self.agents = list(self.possible_agents)
        obs = self._observe(self._gap_errors())
        zero = np.zeros(len(self.agents), dtype=bool)
        return obs, self._infos(zero, zero, zero)

    def _decide(self) -> None:
        self._c: Coordinated = fleet_decide(
            self._unfiltered, self._state, self._slots, self._sim.dt
        )

    def step(self, actions: Mapping[str, Any]) -> tuple[dict[str, Any], ...]:
        if not self.agents:
            raise ConfigError("actions", "the episode has ended; call reset() first")
        a = self._actions(actions)
        c, q = self._c, self._state.q
        u_nom = c.u_nom + a * self._scale if self.config.action == "residual" else a * self._scale
        u_nom = self.fleet.limit(u_nom)
        n = q.shape[0]
        if self.fleet.safety is not None:
            u, changed, infeasible = self.fleet.safety.apply(q, u_nom)
        else:
            u, changed, infeasible = u_nom, np.zeros(n, bool), np.zeros(n, bool)
        applied = dataclasses.replace(c, u=u, changed=changed, infeasible=infeasible)
        with np.errstate(all="ignore"):
            self._state = fleet_advance(self.fleet, self._state, self._slots, applied, self._sim)
            self._decide()
            self._u = u
            return self._outcome(c.u_nom, changed, infeasible)

    def _actions(self, actions: Mapping[str, Any]) -> NDArray[np.float64]:
        missing = [ag for ag in self.agents if ag not in actions]
        if missing:
            raise ConfigError("actions", f"needs one action per agent; missing {missing[:3]}")
        try:
            a = np.array([actions[ag] for ag in self.possible_agents], dtype=np.float64)
        except (TypeError, ValueError):
            a = np.full((1, 1), np.nan)  # ragged or not numbers: found below
        if a.shape != (len(self.possible_agents), 2) or not np.all(np.isfinite(a)):
            ag = next(ag for ag in self.possible_agents if not _is_pair(actions[ag]))
            raise ConfigError(
                f"actions.{ag}", f"must be 2 finite numbers in [-1, 1], got {actions[ag]!r}"
            )
        return np.clip(a, -1.0, 1.0)

    def _outcome(
        self, u_law: NDArray[np.float64], changed: NDArray[np.bool_], infeasible: NDArray[np.bool_]
    ) -> tuple[dict[str, Any], ...]:
        st, c, w = self._state, self._c, self.config.weights
        ok = np.asarray(healthy(st.q.T, st.s.T, c.u_nom.T, self._sim.divergence_radius))
        collided = self._collided()
        e, gap = c.e, self._gap_errors()
        du = (self._u - u_law) / self._scale
        cost = w.position * (e[:, 0] ** 2 + e[:, 1] ** 2) + w.heading * (1.0 - np.cos(e[:, 2]))
        cost = cost + w.effort * np.sum(du * du, axis=1) + w.spacing * gap * gap
        reward = -self._sim.dt * cost - w.collision * collided - w.diverged * ~ok
        reward = np.where(np.isfinite(reward), reward, -w.diverged)
        over = (not bool(np.all(ok))) or (self.config.collision_ends and bool(np.any(collided)))
        truncated = (not over) and st.k >= self._sim.n_steps
        obs = self._observe(gap)
        agents = self.possible_agents
        rewards = {ag: float(reward[i]) for i, ag in enumerate(agents)}
        terms = dict.fromkeys(agents, over)
        truncs = dict.fromkeys(agents, truncated)
        infos = self._infos(changed, infeasible, collided)
        if over or truncated:
            self.agents = []
        return obs, rewards, terms, truncs, infos

    def _collided(self) -> NDArray[np.bool_]:
        q, safety = self._state.q, self.fleet.safety
        if safety is None:
            p, bound = q[:, :2], 2.0 * self.fleet.radius
        else:
            p, bound = safety.points(q), safety.safe_distance
        d = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])
        np.fill_diagonal(d, np.inf)
        return np.asarray(np.any(d < bound, axis=1))

    def _gap_errors(self) -> NDArray[np.float64]:
        order, q = self._slots.order, self._state.q
        n = order.shape[0]
        if n < 2:
            return np.zeros(1)
        psi = np.asarray(ring_phase(self.fleet.ring, q[:, 0], q[:, 1]))[order]
        err = np.asarray(gap_error(np.roll(psi, 1), psi, self.fleet.target_gaps(n)))
        out = np.empty(n)
        out[order] = err
        return out

    def _observe(self, gap: NDArray[np.float64]) -> dict[str, NDArray[np.float32]]:
        q, c, k = self._state.q, self._c, self.config.neighbours
        n = q.shape[0]
        own = np.stack(
            (c.e[:, 0], c.e[:, 1], np.sin(c.e[:, 2]), np.cos(c.e[:, 2]), c.sig.v_r,
             c.sig.omega_r, c.u_nom[:, 0], c.u_nom[:, 1], gap),
            axis=-1,
        )  # fmt: skip
        nb = np.zeros((n, k, len(NEIGHBOUR)))
        m = min(k, n - 1)
        if m > 0:
            cs, sn = np.cos(q[:, 2]), np.sin(q[:, 2])
            vel = self._u[:, :1] * np.stack((cs, sn), axis=-1)
            dp = q[None, :, :2] - q[:, None, :2]  # [i, j]: j relative to i
            dv = vel[None, :, :] - vel[:, None, :]
            d = np.hypot(dp[..., 0], dp[..., 1])
            np.fill_diagonal(d, np.inf)
            near = np.argsort(d, axis=1, kind="stable")[:, :m]
            rows = np.arange(n)[:, None]
            for col, rel in ((0, dp[rows, near]), (2, dv[rows, near])):
                nb[:, :m, col] = cs[:, None] * rel[..., 0] + sn[:, None] * rel[..., 1]
                nb[:, :m, col + 1] = -sn[:, None] * rel[..., 0] + cs[:, None] * rel[..., 1]
            nb[:, :m, 4] = 1.0
        full = np.concatenate((own, nb.reshape(n, -1)), axis=1)
        full = np.clip(np.nan_to_num(full, nan=0.0), -OBS_BOUND, OBS_BOUND).astype(np.float32)
        return {ag: full[i] for i, ag in enumerate(self.possible_agents)}

    def _infos(
        self, changed: NDArray[np.bool_], infeasible: NDArray[np.bool_], collided: NDArray[np.bool_]
    ) -> dict[str, dict[str, Any]]:
        t = self._state.k * self._sim.dt
        return {
            ag: {"t": t, "filtered": bool(changed[i]), "infeasible": bool(infeasible[i]),
                 "collided": bool(collided[i])}
            for i, ag in enumerate(self.possible_agents)
        }  # fmt: skip


def _is_pair(x: Any) -> bool:
    try:
        v = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        return False
    return v.shape == (2,) and bool(np.all(np.isfinite(v)))


def _copy(space: spaces.Box) -> spaces.Box:
    return spaces.Box(space.low, space.high, shape=space.shape, dtype=space.dtype)


__all__ = [
    "DEFAULT_FLEET_WEIGHTS",
    "NEIGHBOUR",
    "OBSERVATION",
    "FleetEnvConfig",
    "FleetWeights",
    "RingFleetParallelEnv",
]
