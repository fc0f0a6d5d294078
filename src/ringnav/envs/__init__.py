"""Reinforcement-learning environments on the ring (``pip install ringnav[envs]``).

Importing this package registers ``ringnav/RingEntry-v0`` with Gymnasium:
``gym.make("ringnav/RingEntry-v0", scenario="fig3")`` gives a
:class:`RingEntryEnv`, and ``gym.make_vec("ringnav/RingEntry-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` a :class:`RingEntryVectorEnv` on the
compiled kernel. ``gym.make("ringnav.envs:ringnav/RingEntry-v0")`` imports and makes it
in one call. docs/LEARNING.md describes the spaces, the reward and the episode.
"""

from __future__ import annotations

from ringnav.envs.ring import EnvConfig, RingEntryEnv, RingEntryVectorEnv, gym

ENV_ID = "ringnav/RingEntry-v0"

if ENV_ID not in gym.registry:
    gym.register(
        id=ENV_ID,
        entry_point="ringnav.envs.ring:RingEntryEnv",
        vector_entry_point="ringnav.envs.ring:RingEntryVectorEnv",
    )

__all__ = ["ENV_ID", "EnvConfig", "RingEntryEnv", "RingEntryVectorEnv", "RingFleetParallelEnv"]


def __getattr__(name: str) -> object:
    """The PettingZoo fleet env, imported on first use (gymnasium alone needs no pettingzoo)."""
    if name == "RingFleetParallelEnv":
        from ringnav.envs.fleet import RingFleetParallelEnv

        return RingFleetParallelEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
