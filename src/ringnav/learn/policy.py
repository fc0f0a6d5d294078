"""A trained residual policy as numpy arrays: run it with numpy alone, no torch.

``ringnav learn`` exports the mean of PPO's Gaussian policy (stable-baselines3's
``MlpPolicy``: tanh layers, then the action layer) to ``policy.npz``:

========================  ==========================================================
``format``                :data:`FORMAT` (a file of another version is refused)
``task``                  the task's name
``obs_scale``             (10,) the policy sees ``obs * obs_scale``
``w0, b0, w1, b1, ...``   the layers, ``x @ w + b``; tanh between them, none after
========================  ==========================================================
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ringnav.core.errors import ConfigError

#: The version of the ``policy.npz`` layout above.
FORMAT = "ringnav-policy-1"
#: Where the shipped policies are (package data): ``policies/TASK.npz``.
POLICIES = Path(__file__).with_name("policies")
_EPOCH = (1980, 1, 1, 0, 0, 0)


@dataclass(frozen=True, slots=True, kw_only=True)
class Policy:
    """A deterministic MLP policy: ``policy(obs) -> action`` in [-1, 1]^2.

    Attributes
    ----------
    task : str
        The task it was trained on.
    obs_scale : ndarray
        (n_obs,) factors on the observation.
    weights : tuple of ndarray
        ``(n_in, n_out)`` matrices, one per layer.
    biases : tuple of ndarray
        ``(n_out,)`` vectors, one per layer.
    """

    task: str
    obs_scale: NDArray[np.float64]
    weights: tuple[NDArray[np.float64], ...]
    biases: tuple[NDArray[np.float64], ...]

    def __post_init__(self) -> None:
        if not self.weights or len(self.weights) != len(self.biases):
            raise ConfigError("policy", "needs as many bias vectors as weight matrices, >= 1")
        n_in = self.obs_scale.shape[0]
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            if w.ndim != 2 or w.shape[0] != n_in or b.shape != (w.shape[1],):
                raise ConfigError(f"policy.w{i}", f"shape {w.shape} does not follow {n_in} inputs")
            n_in = w.shape[1]
        if n_in != 2:
            raise ConfigError("policy", f"must end with 2 actions, ends with {n_in}")

    def __call__(self, obs: ArrayLike) -> NDArray[np.float64]:
        """The action (the Gaussian's mean, clipped to [-1, 1]) for ``obs`` (..., n_obs)."""
        x = np.asarray(obs, dtype=np.float64) * self.obs_scale
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = x @ w + b
            if i < last:
                x = np.tanh(x)
        return np.clip(x, -1.0, 1.0)

    def save(self, path: str | Path) -> None:
        """Write the policy to ``path`` (``.npz``, the layout of this module)."""
        arrays: dict[str, NDArray[Any]] = {
            "format": np.array(FORMAT),
            "task": np.array(self.task),
            "obs_scale": self.obs_scale,
        }
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            arrays[f"w{i}"], arrays[f"b{i}"] = w, b
        # np.savez stamps each member with the time: write the same bytes for the same policy.
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
            for name, value in arrays.items():
                buf = io.BytesIO()
                np.save(buf, value, allow_pickle=False)
                z.writestr(
                    zipfile.ZipInfo(f"{name}.npy", date_time=_EPOCH),
                    buf.getvalue(),
                    zipfile.ZIP_DEFLATED,
                )

    @classmethod
    def load(cls, path: str | Path) -> Policy:
        """Read a ``policy.npz`` that ``ringnav learn`` wrote (ConfigError if it is not one)."""
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError) as exc:
            if isinstance(exc, FileNotFoundError):
                raise
            raise ConfigError("policy", f"{path}: not a policy file ({exc})") from None
        fmt = str(data.get("format", "(none)"))
        if fmt != FORMAT:
            raise ConfigError("policy", f"{path}: format {fmt!r}, this ringnav reads {FORMAT!r}")
        n = sum(1 for k in data if k.startswith("w"))
        return cls(
            task=str(data["task"]),
            obs_scale=data["obs_scale"].astype(np.float64),
            weights=tuple(data[f"w{i}"].astype(np.float64) for i in range(n)),
            biases=tuple(data[f"b{i}"].astype(np.float64) for i in range(n)),
        )

    @classmethod
    def shipped(cls, task: str) -> Policy:
        """The policy shipped in the package for ``task`` (docs/LEARNING.md)."""
        path = POLICIES / f"{task}.npz"
        if not path.is_file():
            known = ", ".join(sorted(p.stem for p in POLICIES.glob("*.npz"))) or "none"
            raise ConfigError("task", f"no shipped policy for {task!r}; shipped: {known}")
        return cls.load(path)


__all__ = ["FORMAT", "POLICIES", "Policy"]
