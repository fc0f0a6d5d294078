"""The learning tasks of ``ringnav learn``: where the paper's law leaves room.

A task is an environment (:class:`ringnav.envs.ring.EnvConfig`'s fields), the fixed
scale of the observations the policy sees and the length of its held-out episodes.
docs/LEARNING.md ("A learned residual") says why each task leaves room and what of
the law's guarantee holds under its residual bound.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ringnav.core.errors import ConfigError


@dataclass(frozen=True, slots=True, kw_only=True)
class Task:
    """One learning task.

    Attributes
    ----------
    name : str
        The task's name (``ringnav learn NAME``).
    description : str
        One line: what the law alone does badly here.
    env : mapping
        Keyword arguments of ``ringnav/RingEntry-v0`` (the fields of ``EnvConfig``).
    obs_scale : tuple of float
        The policy sees ``obs * obs_scale`` (one factor per observation; 0 drops one).
    """

    name: str
    description: str
    env: Mapping[str, Any] = field(default_factory=dict)
    obs_scale: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("task.name", "must be a non-empty string")
        if any(not (s >= 0) for s in self.obs_scale):
            raise ConfigError("task.obs_scale", f"must be >= 0, got {self.obs_scale!r}")


#: e1, e2 (m), sin e3, cos e3, v_r (m/s), omega_r, (rad/s), v_law, omega_law, ring error (m);
#: the progress (rad, unbounded over an episode) is dropped.
_SCALE = (2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.3, 0.3, 1.0, 0.0)

TASKS: dict[str, Task] = {
    "fig3-coarse": Task(
        name="fig3-coarse",
        description=(
            "Fig. 3's disturbance at a 0.02 s control period, where the explicit sign "
            "law chatters by about ks * dt around the reference"
        ),
        env={
            "scenario": "fig3",
            # D = max(0.25 + 2.0, 0.15 + 1.0) = 2.25 < ks = 2.5: (33)-(34) still hold.
            "residual": (2.0, 1.0),
            "weights": {
                "position": 50.0,
                "heading": 5.0,
                "effort": 0.05,
                "progress": 0.2,
                "diverged": 10.0,
            },
        },
        obs_scale=_SCALE,
    ),
}


def task_for(name: str) -> Task:
    """The task named ``name``; a ConfigError naming the known ones otherwise."""
    try:
        return TASKS[name]
    except KeyError:
        known = ", ".join(sorted(TASKS))
        raise ConfigError("TASK", f"unknown task {name!r}; known: {known}") from None


def env_kwargs(task: Task) -> dict[str, Any]:
    """``task``'s environment keyword arguments, with its weights as ``Weights``."""
    from ringnav.envs import kernel as K

    kwargs = dict(task.env)
    if isinstance(kwargs.get("weights"), Mapping):
        kwargs["weights"] = K.Weights(**kwargs["weights"])
    return kwargs


__all__ = ["TASKS", "Task", "env_kwargs", "task_for"]
