"""What the PPO front ends of both envs share (:mod:`.quadtrot`, :mod:`.quadcpg`): the
check for the ``rl`` extra, torch's thread count, a concatenation of vector envs, atomic
checkpoints, ``KEY=VALUE`` keywords, the budget's learning-rate decay, CSV rows and loading a
saved policy. Needs ``stable-baselines3`` (``pip install "quadgait-env[rl]"``).
"""

from __future__ import annotations

import ast
import csv
import io
import os
import shutil
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

_NEEDS_RL = (
    "quadgait_env.rl needs the 'rl' extra (PyTorch and Stable-Baselines3): "
    "pip install 'quadgait-env[rl]'"
)
try:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize
except ImportError as exc:  # pragma: no cover - exercised only without the rl extra
    raise ImportError(_NEEDS_RL) from exc

from quadgait_env.envs.sb3 import make_vec_env  # noqa: E402 (after the rl-extra check)
from quadgait_env.results import write_checkpoint_folder  # noqa: E402

__all__ = [
    "PPO",
    "BaseCallback",
    "BudgetDecay",
    "MixedVecEnv",
    "VecEnv",
    "VecEnvWrapper",
    "VecNormalize",
    "json_keywords",
    "limited_torch_threads",
    "load",
    "parse_keyword",
    "rows_csv",
    "save_pair",
    "torch",
    "write_checkpoint",
]


@contextmanager
def limited_torch_threads(n: int | None) -> Iterator[None]:
    """Sets torch's thread count for the block and restores it afterwards (None: unchanged).

    One thread is what training uses by default: the small MLPs gain nothing from more, and
    extra threads compete with the Rust batch for the cores (on 2 busy cores training ran
    several times slower)."""
    threads = torch.get_num_threads()
    if n is not None:
        torch.set_num_threads(int(n))
    try:
        yield
    finally:
        torch.set_num_threads(threads)


class MixedVecEnv(VecEnv):
    """SB3 ``VecEnv`` concatenating vector envs (e.g. native batches of different keywords;
    :func:`quadgait_env.rl.quadcpg.make_training_env`).

    Sub-env ``i`` overall is sub-env ``i - offset_k`` of part ``k``; ``seed(s)`` seeds it with
    ``s + i``, so the bits depend on the seed alone. Parts are stepped one after the other
    (each runs its sub-envs in parallel in Rust).
    """

    def __init__(self, parts: list[VecEnv]) -> None:
        self.parts = list(parts)
        first = self.parts[0]
        for p in self.parts[1:]:
            if p.observation_space != first.observation_space or (
                p.action_space != first.action_space
            ):
                raise ValueError("parts = ... is invalid: their spaces differ")
        self.offsets = np.cumsum([0] + [p.num_envs for p in self.parts])
        super().__init__(int(self.offsets[-1]), first.observation_space, first.action_space)

    def reset(self) -> np.ndarray:
        for k, p in enumerate(self.parts):
            if self._seeds[0] is not None:
                p.seed(int(self._seeds[0]) + int(self.offsets[k]))
        obs = np.concatenate([p.reset() for p in self.parts])
        self._reset_seeds()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions).reshape(self.num_envs, -1)
        for k, p in enumerate(self.parts):
            p.step_async(actions[self.offsets[k] : self.offsets[k + 1]])

    def step_wait(self):
        out = [p.step_wait() for p in self.parts]
        obs = np.concatenate([o[0] for o in out])
        rewards = np.concatenate([o[1] for o in out])
        dones = np.concatenate([o[2] for o in out])
        return obs, rewards, dones, [info for o in out for info in o[3]]

    def close(self) -> None:
        for p in self.parts:
            p.close()

    def _split(self, indices) -> list[tuple[VecEnv, list[int]]]:
        if indices is None:
            indices = range(self.num_envs)
        elif isinstance(indices, int):
            indices = [indices]
        pairs = []
        for i in indices:
            k = int(np.searchsorted(self.offsets, i, side="right")) - 1
            pairs.append((self.parts[k], [i - int(self.offsets[k])]))
        return pairs

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [p.get_attr(attr_name, j)[0] for p, j in self._split(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for p, j in self._split(indices):
            p.set_attr(attr_name, value, j)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        return [
            p.env_method(method_name, *method_args, indices=j, **method_kwargs)[0]
            for p, j in self._split(indices)
        ]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [p.env_is_wrapped(wrapper_class, j)[0] for p, j in self._split(indices)]


def save_pair(folder: Path, model: PPO, normalizer: VecNormalize) -> None:
    """Writes ``policy.zip`` and ``vecnormalize.pkl`` into ``folder``, each through a temporary
    file renamed over it."""
    tmp = folder / ".tmp-save"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    model.save(tmp / "policy.zip")
    normalizer.save(str(tmp / "vecnormalize.pkl"))
    for name in ("policy.zip", "vecnormalize.pkl"):
        os.replace(tmp / name, folder / name)
    tmp.rmdir()


def write_checkpoint(
    root: Path, model: PPO, normalizer: VecNormalize, state: dict[str, Any], keep: int = 2
) -> None:
    """Writes ``root/<timesteps>/`` (:func:`save_pair` + ``state.json``) into a temporary folder
    renamed into place, so an interrupted run leaves whole checkpoints only; points
    ``root/latest.json`` at it and keeps the newest ``keep``."""
    write_checkpoint_folder(
        root,
        f"{int(model.num_timesteps):012d}",
        lambda folder: save_pair(folder, model, normalizer),
        state,
        keep,
    )


def json_keywords(kw: dict[str, Any]) -> dict[str, Any]:
    """Keywords read back from JSON: lists (ranges) as tuples."""
    return {k: tuple(v) if isinstance(v, list) else v for k, v in kw.items()}


def parse_keyword(text: str, what: str) -> tuple[str, Any]:
    """``KEY=VALUE`` -> (key, Python literal or the text itself)."""
    key, sep, value = text.partition("=")
    if not sep or not key.isidentifier():
        raise ValueError(f"{what} = {text!r} is invalid: expected KEY=VALUE")
    try:
        parsed = ast.literal_eval(value)
    except (ValueError, SyntaxError):
        parsed = value
    return key, parsed


class BudgetDecay:
    """Learning rate ``lr0 * fraction``, ``fraction`` the part of the budget (wall time or
    timesteps) still left, set by the run's callback at each rollout start (linear decay
    to 0 over the budget: ``quadgait_env.rl.quadcpg``'s ``lr_decay``)."""

    def __init__(self, lr0: float) -> None:
        self.lr0, self.fraction = float(lr0), 1.0

    def __call__(self, _progress_remaining: float) -> float:
        return self.lr0 * self.fraction


def rows_csv(rows: list[dict[str, Any]], columns: Sequence[str]) -> str:
    """CSV text of ``rows`` (missing values empty)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, list(columns), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def load(
    path: str | Path, *, normalizer_path: str | Path | None = None, **env_kwargs: Any
) -> tuple[PPO, VecNormalize]:
    """Loads a policy saved by :meth:`PPOResult.save`: ``path.zip`` and the normaliser
    ``normalizer_path`` (default ``path.vecnormalize.pkl``), frozen. ``env_kwargs`` (with
    ``env_id`` for another env than ``QuadTrot-v0``) rebuild the env the normaliser wraps; only
    its action/observation spaces matter."""
    venv = make_vec_env(1, **env_kwargs)
    normalizer_path = f"{path}.vecnormalize.pkl" if normalizer_path is None else normalizer_path
    normalizer = VecNormalize.load(str(normalizer_path), venv)
    normalizer.training = False
    normalizer.norm_reward = False
    return PPO.load(f"{path}.zip", device="cpu"), normalizer
