"""The shipped residual policy, the policy file format and the held-out evaluation.

Runs with numpy and gymnasium only (no torch): the shipped policy is numpy arrays.
"""

from __future__ import annotations

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.learn import TASKS, Policy, evaluate, held_out_seeds, task_for
from ringnav.learn.policy import FORMAT, POLICIES

TASK = "fig3-coarse"


def test_every_task_ships_a_policy_in_the_export_format() -> None:
    for name, task in TASKS.items():
        path = POLICIES / f"{name}.npz"
        assert path.stat().st_size < 100_000
        policy = Policy.load(path)
        assert policy.task == name
        assert np.array_equal(policy.obs_scale, np.asarray(task.obs_scale))
        with np.load(path) as z:
            assert str(z["format"]) == FORMAT
            assert sorted(z.files) == sorted(
                ["format", "task", "obs_scale"]
                + [f"{p}{i}" for i in range(len(policy.weights)) for p in "wb"]
            )


def test_the_shipped_policy_runs_an_episode_with_bounded_actions() -> None:
    pytest.importorskip("gymnasium")
    from ringnav.envs import RingEntryEnv
    from ringnav.learn.tasks import env_kwargs

    policy = Policy.shipped(TASK)
    env = RingEntryEnv(**env_kwargs(task_for(TASK)), overrides={"sim.t_final": 1.0})
    obs, info = env.reset(seed=held_out_seeds(1)[0])
    assert info["guarantee_holds"] is True
    assert info["guarantee_D"] < info["guarantee_ks"]
    moved = 0.0
    for _ in range(50):
        a = policy(obs)
        assert a.shape == (2,)
        assert np.isfinite(a).all()
        assert np.abs(a).max() <= 1.0
        moved = max(moved, float(np.abs(a).max()))
        obs, _, term, trunc, _ = env.step(a)
        assert not term
    assert trunc
    assert moved > 0.01  # a trained residual, not the law alone


def test_a_policy_round_trips_and_its_file_is_the_same_bytes(tmp_path) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(0)
    p = Policy(
        task="t",
        obs_scale=np.ones(3),
        weights=(rng.normal(size=(3, 4)), rng.normal(size=(4, 2))),
        biases=(rng.normal(size=4), rng.normal(size=2)),
    )
    p.save(tmp_path / "a.npz")
    p.save(tmp_path / "b.npz")
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    q = Policy.load(tmp_path / "a.npz")
    x = rng.normal(size=(5, 3))
    assert np.array_equal(p(x), q(x))
    manual = np.clip(np.tanh(x @ p.weights[0] + p.biases[0]) @ p.weights[1] + p.biases[1], -1, 1)
    assert np.allclose(p(x), manual, rtol=0, atol=1e-15)


def test_a_file_of_another_format_is_refused(tmp_path) -> None:  # type: ignore[no-untyped-def]
    np.savez(tmp_path / "old.npz", format=np.array("ringnav-policy-0"), task=np.array("t"))
    with pytest.raises(ConfigError, match=r"^policy: .*format 'ringnav-policy-0'"):
        Policy.load(tmp_path / "old.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ConfigError, match=r"^policy: .*not a policy file"):
        Policy.load(tmp_path / "junk.npz")
    with pytest.raises(ConfigError, match=r"^policy\.w0: shape"):
        Policy(task="t", obs_scale=np.ones(3), weights=(np.ones((2, 2)),), biases=(np.ones(2),))


def test_an_unknown_task_is_refused_naming_the_known_ones() -> None:
    with pytest.raises(ConfigError, match=r"^TASK: unknown task 'nope'; known: fig3-coarse"):
        task_for("nope")
    with pytest.raises(ConfigError, match=r"^task: no shipped policy for 'nope'"):
        Policy.shipped("nope")


def test_a_zero_residual_is_the_law_alone_and_the_policy_changes_the_run() -> None:
    pytest.importorskip("gymnasium")
    task = task_for(TASK)
    seeds = held_out_seeds(4)
    law = evaluate(None, task, seeds)
    zero = evaluate(lambda obs: np.zeros((obs.shape[0], 2)), task, seeds)
    assert zero == law
    assert law.episodes == 4
    assert law.divergences == 0
    assert 0 < law.tracking_rms_mean < 0.1
    learned = evaluate(Policy.shipped(TASK), task, seeds)
    assert learned.divergences == 0
    assert learned.tracking_rms_mean != law.tracking_rms_mean
    with pytest.raises(ConfigError, match=r"^--eval-seeds: must be an integer >= 1, got 0"):
        held_out_seeds(0)


def test_the_shipped_policy_beats_the_law_on_the_held_out_seeds_as_documented() -> None:
    """docs/LEARNING.md's table: 256 held-out seeds, tracking error at least 15 % lower."""
    pytest.importorskip("gymnasium")
    task = task_for(TASK)
    seeds = held_out_seeds(256)
    learned = evaluate(Policy.shipped(TASK), task, seeds)
    law = evaluate(None, task, seeds)
    assert learned.divergences == law.divergences == 0
    assert learned.tracking_rms_mean < 0.85 * law.tracking_rms_mean
    assert round(law.tracking_rms_mean, 5) == 0.03416
    assert round(learned.tracking_rms_mean, 5) == 0.02199
    assert learned.ring_error_mean < law.ring_error_mean
    assert learned.peak_abs_omega_entered <= law.peak_abs_omega_entered
