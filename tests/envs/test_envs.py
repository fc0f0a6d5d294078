"""The Gymnasium environments: conformance, seeding, the vector env against the single env.

Conformance is gymnasium's own ``check_env`` (warnings are errors in this suite), and the
vector env is checked member by member against the single env: the same seed and the
same actions give the same observations, rewards and ends, bit for bit, through
autoresets. The interpreted steps equal the compiled ones.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
pytest.importorskip("numba")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from ringnav.core.errors import ConfigError  # noqa: E402
from ringnav.envs import ENV_ID, EnvConfig, RingEntryEnv, RingEntryVectorEnv  # noqa: E402
from ringnav.envs.kernel import N_OBS, OBSERVATION  # noqa: E402

#: Short episodes: the end of an episode and the autoreset come within a test's budget.
SHORT = {"overrides": {"sim.t_final": 0.5}}


def _rollout(env, actions):  # type: ignore[no-untyped-def]
    rows = []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        rows.append((obs.copy(), r, term, trunc))
        if term or trunc:
            obs, _ = env.reset()
            rows.append((obs.copy(), 0.0, False, False))
    return rows


def test_make_and_make_vec_give_ringnavs_envs() -> None:
    env = gym.make(ENV_ID)
    assert isinstance(env.unwrapped, RingEntryEnv)
    vec = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(vec, RingEntryVectorEnv)
    assert vec.observation_space.shape == (3, N_OBS)
    assert len(OBSERVATION) == N_OBS


def test_check_env_passes_without_warnings() -> None:
    check_env(RingEntryEnv(**SHORT), skip_render_check=True)


def test_the_same_seed_gives_the_same_trajectory() -> None:
    actions = np.random.default_rng(3).uniform(-1, 1, (60, 2))
    a, b = RingEntryEnv(**SHORT), RingEntryEnv(**SHORT)
    a.reset(seed=11)
    b.reset(seed=11)
    ra, rb = _rollout(a, actions), _rollout(b, actions)
    assert all(np.array_equal(x[0], y[0]) and x[1:] == y[1:] for x, y in zip(ra, rb, strict=True))
    c = RingEntryEnv(**SHORT)
    c.reset(seed=12)
    assert not np.array_equal(_rollout(c, actions)[0][0], ra[0][0])


def test_an_episode_truncates_at_t_final_and_reset_starts_again() -> None:
    env = RingEntryEnv(**SHORT)  # 0.5 s at 0.02 s: 25 steps
    env.reset(seed=0)
    ends = [env.step(np.zeros(2))[2:4] for _ in range(25)]
    assert ends[-1] == (False, True)
    assert all(e == (False, False) for e in ends[:-1])
    obs, info = env.reset()
    assert info["t"] == 0.0
    assert obs.shape == (N_OBS,)


def test_vector_members_equal_single_envs_bit_for_bit_through_autoreset() -> None:
    n, steps = 4, 60  # more than two episodes of 25 steps
    vec = RingEntryVectorEnv(num_envs=n, **SHORT)
    obs_v, _ = vec.reset(seed=100)
    singles = [RingEntryEnv(**SHORT) for _ in range(n)]
    obs_s = [env.reset(seed=100 + i)[0] for i, env in enumerate(singles)]
    assert np.array_equal(obs_v, np.stack(obs_s))
    rng = np.random.default_rng(0)
    pending = [False] * n
    for _ in range(steps):
        actions = rng.uniform(-1, 1, (n, 2))
        obs_v, rew_v, term_v, trunc_v, _ = vec.step(actions)
        for i, env in enumerate(singles):
            if pending[i]:  # NEXT_STEP autoreset: this step is the reset
                o, r, te, tr = env.reset()[0], 0.0, False, False
            else:
                o, r, te, tr, _ = env.step(actions[i])
            pending[i] = te or tr
            assert np.array_equal(obs_v[i], o)
            assert (rew_v[i], term_v[i], trunc_v[i]) == (r, te, tr)


def test_interpreted_steps_equal_compiled_steps() -> None:
    actions = np.random.default_rng(5).uniform(-1, 1, (30, 2))
    a = RingEntryEnv(compiled=True, **SHORT)
    b = RingEntryEnv(compiled=False, **SHORT)
    a.reset(seed=7)
    b.reset(seed=7)
    for x, y in zip(_rollout(a, actions), _rollout(b, actions), strict=True):
        assert np.array_equal(x[0], y[0])
        assert x[1:] == y[1:]


def test_residual_zero_is_the_papers_law_and_full_action_replaces_it() -> None:
    env = RingEntryEnv(**SHORT)
    obs, _ = env.reset(seed=1)
    law = obs[6:8].copy()
    # the next sample's law output differs once the robot moved: compare the applied
    # input through the effort term instead (zero residual: no effort cost)
    _, r0, *_ = env.step(np.zeros(2))
    env.reset(seed=1)
    _, r1, *_ = env.step(np.ones(2))
    assert r1 < r0  # a residual costs effort (and here also tracking)
    assert np.all(np.isfinite(law))
    full = RingEntryEnv(action="full", input_limits=(1.0, 2.0), **SHORT)
    full.reset(seed=1)
    o, *_ = full.step(np.zeros(2))  # (v, omega) = 0: the robot stands still
    assert np.isfinite(o).all()


def test_render_is_the_gifs_drawing() -> None:
    env = RingEntryEnv(render_mode="rgb_array", **SHORT)
    env.reset(seed=2)
    for _ in range(5):
        env.step(np.zeros(2))
    image = env.render()
    assert image.dtype == np.uint8
    assert image.ndim == 3
    assert image.shape[2] == 3
    assert image.std() > 0  # something is drawn


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"action": "torque"}, "action"),
        ({"residual": (0.5, -1.0)}, "residual"),
        ({"start_radius": (0.0, 2.0)}, "start_radius"),
        ({"start": "anywhere"}, "start"),
        ({"action": "full"}, "input_limits"),  # fig2 sets no input limits
        ({"overrides": {"controller.k1": -1.0}}, "controller.k1"),
    ],
)
def test_bad_settings_are_refused_naming_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ConfigError) as err:
        RingEntryEnv(**kwargs)
    assert field in str(err.value)


def test_vector_env_refuses_a_bad_num_envs_and_wrong_seed_count() -> None:
    with pytest.raises(ConfigError, match="num_envs"):
        RingEntryVectorEnv(num_envs=0)
    vec = RingEntryVectorEnv(num_envs=2, **SHORT)
    with pytest.raises(ConfigError, match="seed"):
        vec.reset(seed=[1, 2, 3])


@pytest.mark.parametrize("scenario", ["fig4", "lane-change", "fig3"])
def test_other_reference_kinds_and_disturbances_step_and_start_on_their_reference(
    scenario: str,
) -> None:
    env = RingEntryEnv(scenario=scenario, **SHORT)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=4)
    x, y, _ = env._ep.pose(0)
    xr, yr = env._ep.reference(0)
    if scenario == "fig4":  # the circle starts at the robot's nearest phase, on the ring
        cx, cy = env._ep.centre
        assert np.hypot(xr - cx, yr - cy) == pytest.approx(env._ep.rho)
        assert np.arctan2(yr - cy, xr - cx) == pytest.approx(np.arctan2(y - cy, x - cx))
    else:  # the Van der Pol reference starts where the robot is
        assert (xr, yr) == (x, y)
    for _ in range(10):
        obs, r, term, _, _ = env.step(np.zeros(2))
        assert np.isfinite(obs).all()
        assert np.isfinite(r)
        assert not term


def test_reset_says_whether_the_laws_bound_survives_the_residual() -> None:
    _, info = RingEntryEnv(**SHORT).reset(seed=0)  # fig2: ks 2.5, no disturbance
    assert info["guarantee_D"] == pytest.approx(2.0)  # the omega residual, 2 rad/s
    assert info["guarantee_holds"] is True
    _, info = RingEntryEnv(residual=(0.5, 3.0), **SHORT).reset(seed=0)
    assert info["guarantee_holds"] is False
    _, info = RingEntryEnv(action="full", input_limits=(1, 1), **SHORT).reset(seed=0)
    assert info["guarantee_holds"] is False


def test_a_non_finite_or_misshapen_action_is_refused_naming_it() -> None:
    env = RingEntryEnv(**SHORT)
    env.reset(seed=0)
    with pytest.raises(ConfigError, match=r"^action: must be finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ConfigError, match=r"^action: must be 1 pair"):
        env.step(np.zeros(3))
    vec = RingEntryVectorEnv(num_envs=3, **SHORT)
    vec.reset(seed=0)
    acts = np.zeros((3, 2))
    acts[2, 1] = np.inf
    with pytest.raises(ConfigError, match=r"^action\[2\]: must be finite"):
        vec.step(acts)


def test_start_scenario_starts_every_episode_as_the_scenario_does() -> None:
    env = RingEntryEnv(start="scenario", **SHORT)  # fig2: the robot at (-3.1, 0.27, pi/4)
    first, _ = env.reset(seed=1)
    assert env._ep.pose(0) == pytest.approx((-3.1, 0.27, np.pi / 4))
    again, _ = env.reset(seed=2)
    assert np.array_equal(first, again)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"scenario": "exp6"}, "plant.kind"),  # the MuJoCo replica: not the batch engine's
        ({"overrides": {"sim.method": "filippov"}}, "sim.method"),
        ({"scenario": "fleet-merge"}, "scenario.kind"),  # RingFleetParallelEnv runs fleets
    ],
)
def test_what_the_batch_engine_cannot_model_is_refused_before_anything_runs(
    kwargs: dict, field: str
) -> None:
    with pytest.raises(ConfigError, match=rf"^{re.escape(field)}: "):
        RingEntryEnv(**kwargs)


#: A change of each option of EnvConfig (from its default) with the action that makes
#: it matter: every option is honoured (the rollout differs) or refused.
OPTION_CHANGES: dict[str, tuple[Any, np.ndarray]] = {
    "scenario": ("fig3", np.zeros(2)),
    "overrides": ({"controller.k1": 1.6}, np.zeros(2)),
    "action": ("full", np.full(2, 0.5)),
    "residual": ((0.25, 1.0), np.ones(2)),
    "input_limits": ((2.0, 3.0), np.ones(2)),  # with action = "full" (below)
    "start": ("scenario", np.zeros(2)),
    "start_radius": ((0.5, 1.0), np.zeros(2)),
    "weights": (RingEntryEnv().config.weights._replace(position=2.0), np.zeros(2)),
}


def _options_rollout(options: dict[str, Any], action: np.ndarray) -> Any:
    try:
        env = RingEntryEnv(**{**SHORT, **options})
    except ConfigError as exc:
        return exc
    obs, _ = env.reset(seed=3)
    out = [obs]
    for _ in range(10):
        obs, r, *_ = env.step(action)
        out += [obs, np.array([r])]
    return np.concatenate(out)


def test_every_env_option_has_a_change() -> None:
    fields = {f.name for f in dataclasses.fields(EnvConfig)}
    assert fields == set(OPTION_CHANGES), "add the option to OPTION_CHANGES"


@pytest.mark.parametrize("option", sorted(OPTION_CHANGES))
def test_every_env_option_is_honoured_or_refused(option: str) -> None:
    value, action = OPTION_CHANGES[option]
    base = {"action": "full", "input_limits": (1.0, 2.0)} if option == "input_limits" else {}
    before = _options_rollout(base, action)
    after = _options_rollout({**base, option: value}, action)
    assert not isinstance(before, ConfigError), before
    if isinstance(after, ConfigError):
        assert str(after).startswith(f"{after.field}: ")
        return
    assert before.shape != after.shape or not np.array_equal(before, after), option
