"""A learned residual on the paper's law (``pip install ringnav[learn]``).

:class:`Policy` runs a trained policy with numpy alone; :func:`evaluate` scores a
policy (or the law alone) over held-out seeds on the vector env; :func:`train`
(:mod:`ringnav.learn.train`, needs stable-baselines3 and torch) is ``ringnav learn``.
docs/LEARNING.md ("A learned residual") reports the shipped policy's result.
"""

from __future__ import annotations

from ringnav.learn.evaluate import Evaluation, evaluate, held_out_seeds
from ringnav.learn.policy import Policy
from ringnav.learn.tasks import TASKS, Task, task_for

__all__ = ["TASKS", "Evaluation", "Policy", "Task", "evaluate", "held_out_seeds", "task_for"]
