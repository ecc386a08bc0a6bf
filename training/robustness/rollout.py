"""Seeded episodes of a batch policy in the native ``QuadCPG-v0`` vector env (Rust, rayon,
GIL released): every episode of a batch runs in parallel, one ``step`` call per control step.

A *policy* is a callable ``obs (n, obs_dim) -> actions (n, k)`` with an optional
``reset(mask)`` (called with the envs whose observation starts a new episode).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The per-episode numbers a run returns (the env's episode summary, plus the return).
EPISODE_KEYS = (
    "episode_return",
    "fell",
    "episode_velocity_error",
    "episode_speed_error",
    "episode_cost_of_transport",
    "episode_mean_velocity",
    "episode_energy",
    "episode_time",
)


def make_env(num_envs: int, num_threads: int = 0, **kwargs: Any):
    """The native batch ``gym.make_vec("QuadCPG-v0", vectorization_mode="vector_entry_point")``."""
    import gymnasium as gym

    import quadgait_env  # noqa: F401  (registers the envs)

    return gym.make_vec(
        "QuadCPG-v0",
        num_envs=int(num_envs),
        vectorization_mode="vector_entry_point",
        num_threads=num_threads,
        **kwargs,
    )


class ConstantPolicy:
    """Open loop: row i of ``actions`` (n, k), normalised, every control step."""

    def __init__(self, actions: np.ndarray) -> None:
        self.actions = np.ascontiguousarray(np.atleast_2d(actions), dtype=np.float64)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if obs.shape[0] != self.actions.shape[0]:
            raise ValueError(f"{obs.shape[0]} observations for {self.actions.shape[0]} actions")
        return self.actions


@dataclass
class Episodes:
    """Per-episode results of one batch, arrays (n,): see :data:`EPISODE_KEYS`."""

    values: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(self.values["fell"])

    @staticmethod
    def concat(parts: Sequence[Episodes]) -> Episodes:
        return Episodes({k: np.concatenate([p.values[k] for p in parts]) for k in EPISODE_KEYS})

    def to_lists(self) -> dict[str, list]:
        return {k: v.tolist() for k, v in self.values.items()}


def run(env: Any, policy: Any, seeds: Sequence[int]) -> Episodes:
    """One episode per sub-env of ``env``, sub-env i reset with ``seeds[i]``; stops when every
    sub-env has finished its first episode (falls autoreset and their next episode is
    discarded). The return is the sum of the rewards of the first episode."""
    n = env.num_envs
    if len(seeds) != n:
        raise ValueError(f"{len(seeds)} seeds for {n} envs")
    obs, _ = env.reset(seed=[int(s) for s in seeds])
    if hasattr(policy, "reset"):
        policy.reset(None)
    done = np.zeros(n, dtype=bool)
    out = {k: np.full(n, np.nan) for k in EPISODE_KEYS}
    out["episode_return"] = np.zeros(n)
    out["fell"] = np.zeros(n, dtype=bool)
    while not done.all():
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        out["episode_return"] += np.where(done, 0.0, reward)
        ended = (terminated | truncated) & ~done
        if ended.any():
            for key in EPISODE_KEYS[2:]:
                out[key][ended] = np.asarray(info[key])[ended]
            out["fell"][ended] = np.asarray(info.get("fell", terminated), dtype=bool)[ended]
            done |= ended
            if hasattr(policy, "reset"):
                policy.reset(ended)
    return Episodes(out)
