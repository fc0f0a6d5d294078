"""``ringnav learn``: train a PPO residual policy with stable-baselines3 on CPU torch.

:func:`train` is seeded and reproducible: ``torch.manual_seed``, stable-baselines3's
seed (Python's, numpy's and torch's generators, and environment ``i`` reset with
``seed + i``) and one torch thread. It writes, into the output folder:

- ``policy.npz``: the policy's mean as numpy arrays (:class:`ringnav.learn.Policy`);
- ``train.csv``: one row per rollout (timesteps, finished episodes, mean return);
- ``eval.json``: :func:`ringnav.learn.evaluate` of the policy and of the law alone on
  held-out seeds, and what of the law's guarantee holds (reset's ``info``);
- ``eval.png``: the training curve and both evaluations, seed by seed.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.core.errors import ConfigError, require_extra
from ringnav.learn.evaluate import Scores, episodes, held_out_seeds, require_int_at_least
from ringnav.learn.policy import Policy
from ringnav.learn.tasks import Task, env_kwargs

#: PPO's settings (stable-baselines3's names); n_steps is per environment.
PPO_SETTINGS: dict[str, Any] = {
    "n_steps": 256,
    "batch_size": 256,
    "n_epochs": 10,
    "learning_rate": 3e-4,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "clip_range": 0.2,
    "ent_coef": 0.0,
}
#: The actor and critic: two tanh layers of 64 each; the Gaussian starts narrow.
POLICY_KWARGS: dict[str, Any] = {"net_arch": {"pi": [64, 64], "vf": [64, 64]}, "log_std_init": -1.0}


@dataclass(frozen=True, slots=True, kw_only=True)
class TrainConfig:
    """What :func:`train` does.

    Attributes
    ----------
    steps : int
        Environment steps in all (>= 1; rounded up to whole rollouts).
    seed : int
        The seed of everything random (0 .. 1e9).
    envs : int
        Environments stepped side by side (1 .. 64).
    eval_seeds : int
        Held-out episodes of the evaluation (>= 1).
    """

    steps: int = 300_000
    seed: int = 0
    envs: int = 8
    eval_seeds: int = 256

    def __post_init__(self) -> None:
        require_int_at_least("--steps", self.steps, 1)
        require_int_at_least("--seed", self.seed, 0)
        if self.seed > 10**9:
            raise ConfigError("--seed", f"must be in 0 .. 1e9, got {self.seed}")
        require_int_at_least("--envs", self.envs, 1)
        if self.envs > 64:
            raise ConfigError("--envs", f"must be in 1 .. 64, got {self.envs}")
        held_out_seeds(self.eval_seeds)


Progress = Callable[[int, int], None]


def _make_env(task: Task) -> Any:
    """One ``RingEntryEnv`` of ``task`` whose observations are scaled by ``obs_scale``."""
    import gymnasium as gym

    from ringnav.envs.ring import RingEntryEnv

    scale = np.asarray(task.obs_scale, dtype=np.float32)

    class Scaled(gym.ObservationWrapper):
        def __init__(self, env: Any) -> None:
            super().__init__(env)
            self.observation_space = gym.spaces.Box(-1e6, 1e6, scale.shape, np.float32)

        def observation(self, observation: Any) -> Any:
            return (observation * scale).astype(np.float32)

    return Scaled(RingEntryEnv(**env_kwargs(task)))


def export(model: Any, task: Task) -> Policy:
    """The mean of a stable-baselines3 PPO ``MlpPolicy`` as a numpy :class:`Policy`."""
    import torch

    layers = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    layers.append(model.policy.action_net)
    return Policy(
        task=task.name,
        obs_scale=np.asarray(task.obs_scale, dtype=np.float64),
        weights=tuple(m.weight.detach().numpy().T.astype(np.float32) for m in layers),
        biases=tuple(m.bias.detach().numpy().astype(np.float32) for m in layers),
    )


def train(
    task: Task, out: Path, config: TrainConfig, *, progress: Progress | None = None
) -> dict[str, Any]:
    """Train a residual policy on ``task``; write the folder ``out``; return ``eval.json``."""
    require_extra("stable_baselines3", "learn", feature="ringnav learn")
    torch = require_extra("torch", "learn", feature="ringnav learn")
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    torch.set_num_threads(1)
    torch.manual_seed(config.seed)
    env = VecMonitor(DummyVecEnv([lambda: _make_env(task)] * config.envs))
    model = PPO(
        "MlpPolicy",
        env,
        seed=config.seed,
        device="cpu",
        policy_kwargs=POLICY_KWARGS,
        verbose=0,
        **PPO_SETTINGS,
    )
    rows: list[tuple[int, int, float]] = []

    class Log(BaseCallback):
        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            buf = self.model.ep_info_buffer
            mean = float(np.mean([e["r"] for e in buf])) if buf else float("nan")
            rows.append((int(self.num_timesteps), int(self.model._episode_num), mean))
            if progress is not None:
                progress(min(int(self.num_timesteps), config.steps), config.steps)

    model.learn(total_timesteps=config.steps, callback=Log(), progress_bar=False)
    policy = export(model, task)
    out.mkdir(parents=True, exist_ok=True)
    policy.save(out / "policy.npz")
    with open(out / "train.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["timesteps", "episodes", "mean_return_last_100"])
        w.writerows(rows)
    report = evaluation_report(policy, task, config)
    (out / "eval.json").write_text(json.dumps(report["json"], indent=2) + "\n")
    figure(report["law"], report["learned"], rows, out / "eval.png", task)
    result: dict[str, Any] = report["json"]
    return result


def evaluation_report(policy: Policy, task: Task, config: TrainConfig) -> dict[str, Any]:
    """The held-out evaluation of ``policy`` and the law alone, and the guarantee."""
    from ringnav.envs.ring import RingEntryEnv

    seeds = held_out_seeds(config.eval_seeds)
    learned, law = episodes(policy, task, seeds), episodes(None, task, seeds)
    _, info = RingEntryEnv(**env_kwargs(task)).reset(seed=seeds[0])
    a, b = learned.summary(), law.summary()
    body = {
        "task": task.name,
        "train": {"steps": config.steps, "seed": config.seed, "envs": config.envs},
        "held_out_seeds": [seeds[0], seeds[-1]],
        "guarantee": {k: info[k] for k in ("guarantee_ks", "guarantee_D", "guarantee_holds")},
        "learned": a.to_dict(),
        "law": b.to_dict(),
        "tracking_rms_change": a.tracking_rms_mean / b.tracking_rms_mean - 1.0,
        "ring_error_change": a.ring_error_mean / b.ring_error_mean - 1.0,
    }
    return {"json": body, "learned": learned, "law": law}


def figure(
    law: Scores, learned: Scores, rows: list[tuple[int, int, float]], path: Path, task: Task
) -> None:
    """``eval.png``: the training curve, and return and tracking error seed by seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    done = [(t, r) for t, _, r in rows if np.isfinite(r)]
    if done:
        ax[0].plot(*zip(*done, strict=True))
    else:
        ax[0].text(0.5, 0.5, "no episode finished yet", ha="center", transform=ax[0].transAxes)
    ax[0].set(xlabel="environment steps", ylabel="mean return (last 100)", title="training")
    for i, (name, attr) in enumerate((("return", "returns"), ("tracking RMS, m", "tracking_rms"))):
        vals = [getattr(law, attr), getattr(learned, attr)]
        ax[i + 1].boxplot(vals, tick_labels=["law alone", "law + residual"])
        ax[i + 1].set(ylabel=name, title=f"{name} ({vals[0].shape[0]} held-out seeds)")
    fig.suptitle(f"ringnav learn {task.name}")
    fig.savefig(path, dpi=100)
    plt.close(fig)


__all__ = ["POLICY_KWARGS", "PPO_SETTINGS", "TrainConfig", "export", "train"]
