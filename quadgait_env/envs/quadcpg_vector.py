"""The native vector batch of ``QuadCPG-v0``: N sub-environments stepped in Rust across the
cores (rayon) with the GIL released, on the shared :class:`~.native_vector.NativeVectorEnv`."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from quadgait_env import _core, spec
from quadgait_env.envs.native_vector import NativeVectorEnv
from quadgait_env.envs.quadcpg import make_config, privileged_space


class QuadCPGVectorEnv(NativeVectorEnv):
    """``gym.make_vec("QuadCPG-v0", num_envs=N, vectorization_mode="vector_entry_point",
    **kwargs)``: the native batch.

    Keywords are those of :class:`quadgait_env.envs.quadcpg.QuadCPGEnv`, plus ``num_threads``
    (0 = one per core), ``autoreset_mode`` (only ``NEXT_STEP``) and ``max_episode_steps`` (not
    below ``episode_duration · control_frequency``). Autoreset NEXT_STEP: the step after a
    sub-env's episode ends resets it, ignores its action, returns reward 0 and the new
    episode's first observation. ``infos`` holds per-step arrays of the single env's keys
    (``reward_*`` weighted, summing to the reward exactly; ``fell`` and ``diverged`` as
    booleans) and, for sub-envs whose episode ended at this step, the ``episode_*`` summary
    with its ``_episode_*`` mask. With ``privileged_obs=True``, ``infos["privileged"]`` (after
    every reset and step) holds the (N, privileged_dim) privileged vectors of the sub-envs'
    current states (``single_privileged_space``, ``privileged_layout``), which the
    observations never contain. The batch takes no reset options. Sub-env ``i`` reset with
    ``seed + i`` gives the same bits as a single env reset with ``seed + i``, on one thread or
    many.
    """

    _env_id = "QuadCPG-v0"
    _step_info_keys = spec.QUADCPG_STEP_INFO_KEYS
    _summary_keys = spec.QUADCPG_SUMMARY_KEYS

    def _build(self, kwargs: dict[str, Any]) -> int:
        c = self._config = make_config(**kwargs)
        forwarded = spec.forward(kwargs, spec.QUADCPG_KEYWORDS, self._env_id)
        self._core = _core.QuadCpgBatchHandle(forwarded, self.num_envs, self.num_threads)
        self.single_action_space = spaces.Box(-1.0, 1.0, (c["action_dim"],), np.float32)
        self.single_observation_space = spaces.Box(
            np.array(c["observation_low"]), np.array(c["observation_high"]), dtype=np.float64
        )
        self.observation_layout = [(name, int(n)) for name, n in c["observation_layout"]]
        self.privileged_layout = [(name, int(n)) for name, n in c["privileged_layout"]]
        self.single_privileged_space = privileged_space(c)
        return c["episode_steps"]

    def _reset_info(self, obs: np.ndarray) -> dict[str, Any]:
        return {"command_velocity": obs[:, 0].copy(), "command_yaw_rate": obs[:, 1].copy()}

    def episode_return(self, summary: dict[str, Any], rewards: float) -> float:
        """The return of an ended episode: the sum of its rewards (float64)."""
        return rewards


QuadCPGVectorEnv.__signature__ = spec.signature(  # type: ignore[attr-defined]
    spec.QUADCPG_KEYWORDS, vector=True
)
