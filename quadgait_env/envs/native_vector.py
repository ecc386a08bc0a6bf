"""What the native vector batches share: :class:`NativeVectorEnv`, the Gymnasium
``VectorEnv`` base of ``QuadTrotVectorEnv`` (:mod:`.vector`) and ``QuadCPGVectorEnv``
(:mod:`.quadcpg_vector`), which knows neither by name — argument checks, seeding, stepping
and the ``infos`` arrays — with the sub-env seeds and the per-step info columns."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from quadgait_env import spec
from quadgait_env.envs.native import check_actions, core_seed, single_thread


def step_infos(terms: np.ndarray, keys: tuple[str, ...] = spec.STEP_INFO_KEYS) -> dict[str, Any]:
    """The per-step info arrays from the core's ``terms`` (n, len(keys) + 1): the ``keys``
    columns (``quadgait_env.spec.STEP_INFO_KEYS`` by default), then ``diverged``; a ``fell``
    column becomes booleans."""
    infos: dict[str, np.ndarray] = {key: terms[:, j].copy() for j, key in enumerate(keys)}
    if "fell" in infos:
        infos["fell"] = infos["fell"] > 0.5
    infos["diverged"] = terms[:, len(keys)] > 0.5
    return infos


def sub_env_seeds(seed: int | None, num_envs: int) -> list[int]:
    """Core seeds of the sub-envs for ``reset(seed=seed)``: sub-env ``i`` gets exactly what a
    single env gets from ``reset(seed=seed + i)`` (Gymnasium's vector convention); with
    ``seed=None``, fresh OS entropy."""
    if seed is None:
        return [core_seed(seeding.np_random(None)[0]) for _ in range(num_envs)]
    return [core_seed(seeding.np_random(seed + i)[0]) for i in range(num_envs)]


class NativeVectorEnv(VectorEnv):
    """The shared part of the native batches: argument checks (``num_envs`` in [1, 4096],
    ``num_threads`` in [0, 256] with 0 = one per core, ``autoreset_mode`` only
    ``AutoresetMode.NEXT_STEP``, no ``render_mode``, ``max_episode_steps`` not below the
    episode's own length), seeding (sub-env ``i`` reset with ``seed + i`` gives the bits of a
    single env reset with ``seed + i``), stepping and the ``infos`` arrays. A subclass sets
    ``_env_id``, ``_step_info_keys``, ``_summary_keys`` and builds ``self._core``,
    ``self._config`` and the single spaces in :meth:`_build`."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
    _env_id = ""
    _step_info_keys: tuple[str, ...] = ()
    _summary_keys: tuple[str, ...] = ()

    def __init__(
        self,
        num_envs: int = 8,
        num_threads: int = 0,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        **kwargs: Any,
    ) -> None:
        mode = autoreset_mode
        if isinstance(mode, str):
            key = mode.lower().replace("_", "")
            mode = {m.value.lower(): m for m in AutoresetMode}.get(key, mode)
        if mode is not AutoresetMode.NEXT_STEP:
            raise ValueError(
                f"autoreset_mode = {autoreset_mode!r} is invalid: the native {self._env_id} "
                "batch supports only AutoresetMode.NEXT_STEP (use vectorization_mode='sync' "
                "for another mode)"
            )
        spec.checked_int("num_envs", num_envs, 1, 4096)
        spec.checked_int("num_threads", num_threads, 0, 256)
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, (bool, np.bool_))
            or not isinstance(max_episode_steps, (int, np.integer))
            or max_episode_steps < 1
        ):
            raise ValueError(
                f"max_episode_steps = {max_episode_steps!r} is invalid: expected None or an "
                "integer >= 1 (steps of an episode)"
            )
        render_mode = kwargs.pop("render_mode", None)
        if render_mode is not None:
            raise ValueError(
                f"render_mode = {render_mode!r} is invalid: the native batch does not render "
                f"(render a single {self._env_id}, or use vectorization_mode='sync')"
            )
        self._kwargs = dict(kwargs)
        self.num_envs = int(num_envs)
        self.num_threads = int(num_threads)
        steps = self._build(kwargs)
        if max_episode_steps is not None and max_episode_steps < steps:
            raise ValueError(
                f"max_episode_steps = {max_episode_steps!r} is invalid: the native batch ends "
                f"episodes after {steps} steps (episode_duration); pass "
                f"max_episode_steps={steps} (or None), or a shorter episode_duration"
            )
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.render_mode = None
        self._seeded = False

    def _build(self, kwargs: dict[str, Any]) -> int:
        """Sets ``_config``, ``_core``, ``single_action_space`` and
        ``single_observation_space``; returns the steps of a complete episode."""
        raise NotImplementedError

    def _reset_info(self, obs: np.ndarray) -> dict[str, Any]:
        raise NotImplementedError

    @property
    def config(self) -> dict[str, Any]:
        """The validated configuration (physical units)."""
        return dict(self._config)

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        if options:
            raise ValueError(
                f"options = {options!r} is invalid: the native {self._env_id} batch takes no "
                "reset options (a single env's reset takes them)"
            )
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(f"seed has {len(seed)} entries: expected {self.num_envs}")
            seeds = [core_seed(seeding.np_random(int(s))[0]) for s in seed]
        elif seed is not None or not self._seeded:
            seeds = sub_env_seeds(seed, self.num_envs)
        else:
            seeds = None
        self._seeded = True
        with single_thread(f"this {self._env_id} batch"):
            obs = self._core.reset(seeds)
        return obs, self._with_privileged(self._reset_info(obs))

    def step(self, actions):
        a = check_actions(actions, self.action_space.shape, "actions")
        with single_thread(f"this {self._env_id} batch"):
            obs, rewards, terminated, truncated, terms, _ = self._core.step(a)
        infos = self._with_privileged(self._infos(terms, terminated | truncated))
        return obs, rewards, terminated, truncated, infos

    def _with_privileged(self, infos: dict[str, Any]) -> dict[str, Any]:
        """``infos`` with ``privileged``, the (num_envs, privileged_dim) privileged vectors
        of the sub-envs' current states, when the env makes them."""
        privileged = self._core.privileged()
        if privileged.shape[1]:
            infos["privileged"] = privileged
        return infos

    def step_infos(self, terms: np.ndarray) -> dict[str, Any]:
        """The per-step info arrays of the core's ``terms``."""
        return step_infos(terms, self._step_info_keys)

    def _infos(self, terms: np.ndarray, ended: np.ndarray) -> dict[str, Any]:
        infos: dict[str, Any] = dict(self.step_infos(terms))
        if ended.any():
            rows = [self._core.summary(i) if ended[i] else None for i in range(self.num_envs)]
            for key in self._summary_keys:
                dtype = bool if key == "fell" else np.float64
                values = np.zeros(self.num_envs, dtype=dtype)
                for i, row in enumerate(rows):
                    if row is not None:
                        values[i] = row[key]
                infos[key] = values
                infos[f"_{key}"] = ended.copy()
        return infos

    def close_extras(self, **kwargs: Any) -> None:
        self._core = None
