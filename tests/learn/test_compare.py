"""The comparison with the benchmark's baselines: same starts, same task, one score.

Short episodes (2 s) from four held-out seeds: the checks are on how the rows are
made, not on the measured numbers (docs/LEARNING.md reports those).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.learn import Policy, held_out_seeds, task_for
from ringnav.learn.compare import LAW, LEARNED, baseline_rows, compare, env_rows, start_poses
from ringnav.learn.tasks import Task

pytest.importorskip("gymnasium")

SEEDS = held_out_seeds(4)


def _short() -> Task:
    task = task_for("fig3-coarse")
    return replace(task, env={**task.env, "overrides": {"sim.t_final": 2.0}})


def test_the_starts_are_those_the_vector_env_draws_for_the_seeds() -> None:
    from ringnav.envs.ring import RingEntryVectorEnv
    from ringnav.learn.tasks import env_kwargs

    task = _short()
    vec = RingEntryVectorEnv(num_envs=len(SEEDS), **env_kwargs(task))
    vec.reset(seed=SEEDS)
    q0 = start_poses(task, SEEDS)
    assert q0.shape == (4, 3)
    assert np.array_equal(q0, vec._ep.q0)
    assert not np.array_equal(q0[0], q0[1])


def test_the_benchmarks_law_without_limits_scores_as_the_envs_law_alone() -> None:
    # smc-vdp with the explicit sign on the batch engine is the env's law (fig3's
    # sign, the VdP reference started at the robot, the same period and substeps):
    # the two engines must give the same scores from the same starts.
    task = _short()
    law = env_rows(task, SEEDS, None)
    q0 = start_poses(task, SEEDS)
    (vdp,) = baseline_rows(task, q0, ["smc-vdp"], limited=False, sign="explicit")
    assert law.method == LAW
    assert vdp.method == "smc-vdp"
    for name in ("ring_rms_mean", "ring_final_mean", "peak_abs_omega_entered"):
        assert getattr(vdp, name) == pytest.approx(getattr(law, name), rel=1e-6, abs=1e-9)
    assert law.divergences == vdp.divergences == 0


def test_compare_rows_the_law_the_residual_and_every_baseline_in_order() -> None:
    from ringnav.benchmark import METHODS

    task = _short()
    rows = compare(Policy.shipped("fig3-coarse"), task, SEEDS)
    assert [r.method for r in rows] == [LAW, LEARNED, *(m.name for m in METHODS)]
    for r in rows:
        assert r.episodes == 4
        assert np.isfinite([r.ring_rms_mean, r.ring_final_mean, r.peak_abs_omega_entered]).all()
        assert r.ring_rms_mean > 0
    limited = {r.method: r for r in rows}
    assert limited["smc-vdp"].peak_abs_omega_entered <= 6.0 + 1e-9  # the benchmark's limit
    assert rows[0] != rows[1]  # the residual changes the run
    # the benchmark's own sign (implicit) for its smc methods, the explicit one kept
    assert limited["smc-vdp-gov"].ring_rms_mean != limited["smc-vdp-gov-explicit"].ring_rms_mean
    assert set(rows[0].to_dict()) >= {"ring_rms_mean", "divergences"}


def test_compare_refuses_no_seeds_and_an_unknown_method() -> None:
    task = _short()
    with pytest.raises(ConfigError, match="seeds"):
        compare(None, task, [])
    with pytest.raises(ConfigError, match=r"benchmark\.methods"):
        compare(None, task, SEEDS, ["no-such-method"])


def test_the_command_prints_the_table_and_writes_compare_json(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    import json

    from ringnav.benchmark import METHODS
    from ringnav.cli import main

    out = tmp_path / "cmp"
    assert main(["learn", "fig3-coarse", "--compare", "--eval-seeds", "2", "--out", str(out)]) == 0
    rows = json.loads((out / "compare.json").read_text())
    assert [r["method"] for r in rows] == [LAW, LEARNED, *(m.name for m in METHODS)]
    assert all(r["episodes"] == 2 for r in rows)
    printed = capsys.readouterr().out
    assert "| law+residual |" in printed
    assert "| pure-pursuit |" in printed


def test_training_without_out_is_refused_in_one_line(capsys) -> None:  # type: ignore[no-untyped-def]
    from ringnav.cli import main

    assert main(["learn", "fig3-coarse"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ringnav: error: --out: ")
    assert len(err.strip().splitlines()) == 1
