"""The PettingZoo fleet environment: conformance, seeding, and the fleet's own step.

Conformance is PettingZoo's ``parallel_api_test`` and ``parallel_seed_test``; with a
zero action the environment follows :func:`ringnav.fleet.simulate_fleet` from the same
start bit for bit (it drives the fleet's one step, the filter included), and a residual
passes through the filter before it is applied.
"""

from __future__ import annotations

import dataclasses
import re
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

with warnings.catch_warnings():  # pettingzoo.test imports a classic env by its old API
    warnings.simplefilter("ignore", DeprecationWarning)
    from pettingzoo.test import parallel_api_test, parallel_seed_test

from ringnav.core.errors import ConfigError, MissingExtraError
from ringnav.envs import RingFleetParallelEnv
from ringnav.envs.fleet import NEIGHBOUR, OBSERVATION
from ringnav.fleet import simulate_fleet
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario

#: Short episodes (fleet-merge: 0.01 s samples): an episode ends within a test's budget.
SHORT = {"overrides": {"sim.t_final": 0.3}}
#: A random start region, for the seeded starts.
SPLAY = {"scenario": "fleet-splay", "start": "random", "overrides": {"sim.t_final": 0.2}}


def _rollout(env: RingFleetParallelEnv, seed: int, actions: np.ndarray) -> list[tuple]:  # type: ignore[type-arg]
    obs, _ = env.reset(seed=seed)
    rows: list[tuple] = [(np.stack(list(obs.values())),)]  # type: ignore[type-arg]
    for a in actions:
        if not env.agents:
            break
        obs, rew, term, trunc, _ = env.step({ag: a[i] for i, ag in enumerate(env.agents)})
        rows.append((np.stack(list(obs.values())), tuple(rew.values()), tuple(term.values()),
                     tuple(trunc.values())))  # fmt: skip
    return rows


def test_parallel_api_test_passes() -> None:
    parallel_api_test(RingFleetParallelEnv(**SHORT), num_cycles=40)


def test_parallel_seed_test_passes() -> None:
    parallel_seed_test(lambda: RingFleetParallelEnv(**SPLAY), num_cycles=30)


def test_spaces_are_the_same_objects_on_every_call() -> None:
    env = RingFleetParallelEnv(**SHORT, neighbours=3)
    for ag in env.possible_agents:
        assert env.observation_space(ag) is env.observation_space(ag)
        assert env.action_space(ag) is env.action_space(ag)
    assert env.observation_space("robot_0").shape == (len(OBSERVATION) + 3 * len(NEIGHBOUR),)


def test_the_same_seed_gives_the_same_trajectory() -> None:
    actions = np.random.default_rng(5).uniform(-1, 1, (30, 5, 2))
    a, b = RingFleetParallelEnv(**SPLAY), RingFleetParallelEnv(**SPLAY)
    ra, rb = _rollout(a, 7, actions), _rollout(b, 7, actions)
    assert len(ra) == len(rb) > 1
    for x, y in zip(ra, rb, strict=True):
        assert np.array_equal(x[0], y[0])
        assert x[1:] == y[1:]
    rc = _rollout(RingFleetParallelEnv(**SPLAY), 8, actions)
    assert not np.array_equal(rc[0][0], ra[0][0])  # another seed, other starts


def test_a_zero_residual_reproduces_simulate_fleet_bit_for_bit() -> None:
    sc = load_scenario("fleet-merge").with_overrides({"sim.t_final": 0.5})
    setup = build_fleet(sc)
    traj = simulate_fleet(setup.fleet, setup.q0, setup.s0, build_sim(sc))
    env = RingFleetParallelEnv(overrides={"sim.t_final": 0.5})
    env.reset(seed=0)
    sig, k = traj.signals, 0
    while True:
        q = env.state_now.q
        assert np.array_equal(q[:, 0], sig["x"][:, k])
        assert np.array_equal(q[:, 1], sig["y"][:, k])
        assert np.array_equal(env.decision.e[:, 0], sig["e1"][:, k])
        if not env.agents:
            break
        env.step({ag: np.zeros(2) for ag in env.agents})
        assert np.array_equal(env.applied[:, 0], sig["v"][:, k])
        assert np.array_equal(env.applied[:, 1], sig["omega"][:, k])
        k += 1
    assert k == traj.t.shape[0] - 1 == 50
    assert setup.fleet.safety is not None  # the filter was on throughout


def _head_on(safety: bool) -> tuple[float, bool]:
    """Two robots on the ring 0.8 m apart, facing each other, both pushed ahead as hard
    as the residual allows: the smallest projection-point distance, and if filtered."""
    starts = [[2.0, 0.4, "-pi/2"], [2.0, -0.4, "pi/2"]]
    env = RingFleetParallelEnv(
        residual=(1.5, 2.0), collision_ends=False,
        overrides={"fleet.n": 2, "fleet.starts": starts, "fleet.gaps": ["pi", "pi"],
                   "fleet.safety": safety, "sim.t_final": 1.0},
    )  # fmt: skip
    env.reset(seed=0)
    points = build_fleet(load_scenario("fleet-merge")).fleet.safety.points  # type: ignore[union-attr]
    nearest, filtered = np.inf, False
    while env.agents:
        _, _, _, _, infos = env.step({ag: np.array([1.0, 0.0]) for ag in env.agents})
        filtered |= any(i["filtered"] for i in infos.values())
        p = points(env.state_now.q)
        nearest = min(nearest, float(np.hypot(*(p[0] - p[1]))))
    return nearest, filtered


def test_the_filter_stays_on_under_the_residual() -> None:
    d = build_fleet(load_scenario("fleet-merge")).fleet.safety.safe_distance  # type: ignore[union-attr]
    nearest, filtered = _head_on(True)
    assert filtered
    assert nearest >= d
    unfiltered, was = _head_on(False)
    assert not was
    assert unfiltered < d  # the same actions without the filter break the distance


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"neighbours": -1}, "neighbours"),
        ({"residual": (0.0, 1.0)}, "residual"),
        ({"action": "torque"}, "action"),
        ({"start": "random"}, "start"),  # fleet-merge sets explicit starts
        ({"scenario": "fig2"}, "scenario.kind"),
        ({"overrides": {"fleet.n": 0}}, "fleet.n"),
    ],
)
def test_bad_settings_are_refused_naming_the_field(kwargs: dict, field: str) -> None:  # type: ignore[type-arg]
    with pytest.raises(ConfigError) as exc:
        RingFleetParallelEnv(**kwargs)
    assert str(exc.value).startswith(f"{field}:")


def test_a_bad_action_or_seed_is_refused_naming_it() -> None:
    env = RingFleetParallelEnv(**SHORT)
    with pytest.raises(ConfigError, match=r"^seed:"):
        env.reset(seed=-1)
    env.reset(seed=0)
    acts = {ag: np.zeros(2) for ag in env.agents}
    with pytest.raises(ConfigError, match=r"^actions\.robot_2:"):
        env.step({**acts, "robot_2": np.array([np.nan, 0.0])})
    with pytest.raises(ConfigError, match=r"^actions\.robot_0:"):
        env.step({**acts, "robot_0": np.zeros(3)})


def test_without_pettingzoo_the_fleet_env_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    import ringnav.envs

    monkeypatch.setitem(sys.modules, "pettingzoo", None)  # as if not installed
    monkeypatch.delitem(sys.modules, "ringnav.envs.fleet")
    with pytest.raises(MissingExtraError, match=r"ringnav\[envs\]"):
        _ = ringnav.envs.RingFleetParallelEnv
    assert ringnav.envs.RingEntryEnv is not None  # the Gymnasium env needs no pettingzoo


def observation_table() -> str:
    """The fleet observation's table as docs/LEARNING.md shows it."""
    rows = ["| # | name | unit | meaning |", "|---|---|---|---|"]
    rows += [f"| {i} | `{n}` | {u} | {m} |" for i, (n, u, m) in enumerate(OBSERVATION)]
    rows += [
        f"| {len(OBSERVATION)} + 5 j + {i} | `{n}` | {u} | neighbour j: {m} |"
        for i, (n, u, m) in enumerate(NEIGHBOUR)
    ]
    return "\n".join(rows)


def test_the_docs_fleet_observation_table_is_the_envs() -> None:
    text = (Path(__file__).resolve().parents[2] / "docs" / "LEARNING.md").read_text()
    block = re.search(
        r"<!-- fleet observation table:.*?-->\n(.*?)\n<!-- end fleet observation table -->",
        text,
        re.S,
    )
    assert block is not None, "docs/LEARNING.md lost its fleet observation table markers"
    assert block.group(1) == observation_table()


#: Two robots head on without the filter (they collide), pushed ahead by the residual:
#: every option of FleetEnvConfig matters in this rollout.
HEAD_ON = {
    "residual": (1.5, 2.0),
    "collision_ends": False,
    "overrides": {
        "fleet.n": 2,
        "fleet.starts": [[2.0, 0.4, "-pi/2"], [2.0, -0.4, "pi/2"]],
        "fleet.gaps": ["pi", "pi"],
        "fleet.safety": False,
        "sim.t_final": 0.6,
    },
}
#: A change of each option (from HEAD_ON or the default): honoured or refused.
FLEET_OPTION_CHANGES: dict[str, Any] = {
    "scenario": "fleet-splay",
    "overrides": {**HEAD_ON["overrides"], "reference.mu": 1.5},
    "action": "full",
    "residual": (0.5, 1.0),
    "input_limits": (1.0, 1.0),  # with action = "full" (below)
    "neighbours": 1,
    "start": "random",  # refused: the scenario sets explicit starts
    "collision_ends": True,
    "weights": RingFleetParallelEnv().config.weights._replace(collision=20.0),
}


def _fleet_options_rollout(options: dict[str, Any]) -> Any:
    try:
        env = RingFleetParallelEnv(**{**HEAD_ON, **options})
    except ConfigError as exc:
        return exc
    obs, _ = env.reset(seed=0)
    out = [np.concatenate(list(obs.values()))]
    while env.agents:
        obs, rew, *_ = env.step({ag: np.array([1.0, 0.0]) for ag in env.agents})
        out += [np.concatenate(list(obs.values())), np.array(list(rew.values()))]
    return np.concatenate(out)


def test_every_fleet_env_option_has_a_change() -> None:
    fields = {f.name for f in dataclasses.fields(RingFleetParallelEnv().config)}
    assert fields == set(FLEET_OPTION_CHANGES), "add the option to FLEET_OPTION_CHANGES"


@pytest.mark.parametrize("option", sorted(FLEET_OPTION_CHANGES))
def test_every_fleet_env_option_is_honoured_or_refused(option: str) -> None:
    base = {"action": "full", "input_limits": (2.0, 3.0)} if option == "input_limits" else {}
    before = _fleet_options_rollout(base)
    after = _fleet_options_rollout({**base, option: FLEET_OPTION_CHANGES[option]})
    assert not isinstance(before, ConfigError), before
    if isinstance(after, ConfigError):
        assert str(after).startswith(f"{after.field}: ")
        return
    assert before.shape != after.shape or not np.array_equal(before, after), option
