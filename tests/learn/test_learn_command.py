"""``ringnav learn`` end to end: a tiny training run, its files, its seed, its refusals.

stable-baselines3 on CPU torch with one thread is bit-reproducible here: two runs with
the same seed write byte-identical ``policy.npz`` files.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.learn import Policy, task_for

TINY = ["--steps", "256", "--envs", "2", "--eval-seeds", "4", "--quiet"]


def _learn(out: Path, *extra: str) -> int:
    return main(["learn", "fig3-coarse", "--out", str(out), *TINY, *extra])


def test_a_tiny_run_writes_its_files_and_the_same_seed_the_same_policy(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    assert _learn(tmp_path / "a") == 0
    assert _learn(tmp_path / "b") == 0
    assert _learn(tmp_path / "c", "--seed", "1") == 0
    a, b, c = ((tmp_path / d / "policy.npz").read_bytes() for d in "abc")
    assert a == b
    assert a != c
    policy = Policy.load(tmp_path / "a" / "policy.npz")
    assert policy.task == "fig3-coarse"
    with open(tmp_path / "a" / "train.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["timesteps", "episodes", "mean_return_last_100"]
    assert int(rows[-1][0]) >= 256
    report = json.loads((tmp_path / "a" / "eval.json").read_text())
    assert report["guarantee"] == {
        "guarantee_ks": 2.5,
        "guarantee_D": 2.25,
        "guarantee_holds": True,
    }
    assert report["learned"]["episodes"] == report["law"]["episodes"] == 4
    assert report["held_out_seeds"] == [1_000_000, 1_000_003]
    assert (tmp_path / "a" / "eval.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "a" / "eval.json").read_text() == (tmp_path / "b" / "eval.json").read_text()


def test_the_export_is_the_mean_of_the_ppo_policy() -> None:
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from ringnav.learn.train import POLICY_KWARGS, _make_env, export

    task = task_for("fig3-coarse")
    torch.manual_seed(0)
    model = PPO("MlpPolicy", DummyVecEnv([lambda: _make_env(task)]), policy_kwargs=POLICY_KWARGS)
    with torch.no_grad():  # a mean that reaches the clip, not the near-zero initial one
        model.policy.action_net.weight.normal_(0.0, 1.0)
    policy = export(model, task)
    obs = np.random.default_rng(0).normal(size=(64, 10)).astype(np.float32)
    expected, _ = model.predict(obs * np.float32(task.obs_scale), deterministic=True)
    assert np.abs(expected).max() == 1.0
    assert np.allclose(policy(obs), expected, rtol=0, atol=1e-5)


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (["learn", "nope", "--out", "x"], "ringnav: error: TASK: unknown task 'nope'; known:"),
        (["learn", "fig3-coarse", "--out", "x", "--steps", "0"], "ringnav: error: --steps: 0 is"),
        (["learn", "fig3-coarse", "--out", "x", "--envs", "65"], "ringnav: error: --envs: 65 is"),
        (["learn", "fig3-coarse", "--out", "x", "--seed", "-1"], "ringnav: error: --seed: -1 is"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    args: list[str], line: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(line)
    assert err.count("\n") == 1


def test_a_missing_extra_exits_3_with_the_pip_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    assert main(["learn", "fig3-coarse", "--out", str(tmp_path / "o")]) == 3
    err = capsys.readouterr().err
    assert "pip install 'ringnav[learn]'" in err
    assert err.count("\n") == 1
    assert not (tmp_path / "o").exists()
