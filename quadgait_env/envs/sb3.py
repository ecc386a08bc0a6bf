"""A Stable-Baselines3 ``VecEnv`` over the native batch (same-step reset, with
``terminal_observation`` in ``infos``), so that
``PPO("MlpPolicy", quadgait_env.envs.sb3.make_vec_env(num_envs=8))`` trains with no other glue
(``env_id="QuadCPG-v0"`` for the closed-loop env).

Stable-Baselines3 is an optional dependency: this module imports it lazily.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from quadgait_env.envs.native import check_actions
from quadgait_env.envs.native_vector import NativeVectorEnv, sub_env_seeds
from quadgait_env.envs.quadcpg_vector import QuadCPGVectorEnv
from quadgait_env.envs.vector import QuadTrotVectorEnv

try:
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError as exc:  # pragma: no cover - exercised only without SB3
    raise ImportError(
        "quadgait_env.envs.sb3 needs stable-baselines3: pip install 'quadgait-env[rl]'"
    ) from exc


#: The native batch of each env id.
VECTOR_ENVS: dict[str, type[NativeVectorEnv]] = {
    "QuadTrot-v0": QuadTrotVectorEnv,
    "QuadCPG-v0": QuadCPGVectorEnv,
}


class NativeSB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over a native batch: ``num_envs`` sub-envs of ``env_id``
    (``"QuadTrot-v0"`` or ``"QuadCPG-v0"``, :data:`VECTOR_ENVS`) stepped in Rust.

    SB3 resets a finished sub-env within the same ``step`` and returns the new episode's first
    observation; the last observation of the finished episode is in
    ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` tells a
    truncation from a termination. The episode summary (``fitness`` …) is in ``infos[i]``
    too, and ``infos[i]["episode"]`` as SB3's ``Monitor`` writes it (``r`` the return =
    −fitness for ``QuadTrot-v0``, the summed rewards for ``QuadCPG-v0``; ``l`` the length in
    decisions, ``t`` wall-clock seconds since the env was made),
    which SB3's ``ep_rew_mean`` / ``ep_len_mean`` logging reads; ``env_is_wrapped(Monitor)``
    is True, so ``evaluate_policy`` and ``EvalCallback`` use these episode records without
    warning. Per-step infos carry the keys of the single env (weighted ``reward_*`` terms
    summing to the reward, ``x_position``, ``x_velocity``, ``step_size``, ``diverged``).
    Actions must be real and finite (NaN/inf raise ``ValueError``, as in the env); finite
    actions outside [−1, 1] are clipped by the core. Keywords are those of
    :class:`quadgait_env.QuadTrotEnv` (or :class:`quadgait_env.envs.quadcpg.QuadCPGEnv`) plus
    ``num_threads``.

    ``critic_observation=True`` (``QuadCPG-v0`` with ``privileged_obs=True``) appends the
    privileged vector to every observation, for an asymmetric actor–critic
    (:class:`quadgait_env.rl.asymmetric.AsymmetricPolicy`): columns ``[:actor_dim]`` are the
    env's observation (what the robot senses), the rest its privileged vector.
    """

    def __init__(
        self,
        num_envs: int = 8,
        num_threads: int = 0,
        env_id: str = "QuadTrot-v0",
        critic_observation: bool = False,
        **kwargs: Any,
    ) -> None:
        if env_id not in VECTOR_ENVS:
            raise ValueError(
                f"env_id = {env_id!r} is invalid: expected one of {tuple(VECTOR_ENVS)}"
            )
        self.env_id = env_id
        self.batch = VECTOR_ENVS[env_id](num_envs=num_envs, num_threads=num_threads, **kwargs)
        space = self.batch.single_observation_space
        #: Columns of the env's own observation (the actor's).
        self.actor_dim = int(space.shape[0])
        self.critic_observation = bool(critic_observation)
        if self.critic_observation:
            extra = getattr(self.batch, "single_privileged_space", None)
            if extra is None or extra.shape[0] == 0:
                raise ValueError(
                    "critic_observation = True is invalid here: expected env_id='QuadCPG-v0' "
                    "with privileged_obs=True"
                )
            import gymnasium as gym

            space = gym.spaces.Box(
                np.concatenate([space.low, extra.low]),
                np.concatenate([space.high, extra.high]),
                dtype=space.dtype,
            )
        super().__init__(num_envs, space, self.batch.single_action_space)
        self._actions: np.ndarray | None = None
        self._started = False
        self._lengths = np.zeros(num_envs, dtype=np.int64)
        self._returns = np.zeros(num_envs, dtype=np.float64)
        self._t_start = time.perf_counter()

    def reset(self) -> np.ndarray:
        seed = self._seeds[0] if self._seeds and self._seeds[0] is not None else None
        seeds = None if (seed is None and self._started) else sub_env_seeds(seed, self.num_envs)
        self._started = True
        obs = self._with_critic(self.batch._core.reset(seeds))
        self._lengths[:] = 0
        self._returns[:] = 0.0
        self._reset_seeds()
        self._reset_options()
        return obs

    def _with_critic(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` with the sub-envs' privileged vectors appended, under
        ``critic_observation``."""
        if not self.critic_observation:
            return obs
        return np.concatenate([obs, self.batch._core.privileged()], axis=1).astype(obs.dtype)

    def step_async(self, actions: np.ndarray) -> None:
        shape = (self.num_envs, *self.action_space.shape)
        raw = np.asarray(actions)
        if raw.shape == (self.num_envs * self.action_space.shape[0],):
            raw = raw.reshape(shape)
        self._actions = check_actions(raw, shape, "actions")

    def step_wait(self):
        core = self.batch._core
        obs, rewards, terminated, truncated, terms, _ = core.step(self._actions)
        obs = self._with_critic(obs)
        dones = terminated | truncated
        self._lengths += 1
        self._returns += rewards
        columns = self.batch.step_infos(terms)
        infos: list[dict[str, Any]] = [
            {key: col[i].item() for key, col in columns.items()} for i in range(self.num_envs)
        ]
        if dones.any():
            for i in np.flatnonzero(dones):
                summary = core.summary(int(i))
                infos[i].update({k: summary[k] for k in self.batch._summary_keys})
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                infos[i]["episode"] = {
                    "r": self.batch.episode_return(summary, float(self._returns[i])),
                    "l": int(self._lengths[i]),
                    "t": time.perf_counter() - self._t_start,
                }
                self._lengths[i] = 0
                self._returns[i] = 0.0
            obs, _ = core.reset_finished()
            obs = self._with_critic(obs)
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.batch.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.batch, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError(f"NativeSB3VecEnv sub-envs have no settable attribute {attr_name}")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        raise AttributeError(f"NativeSB3VecEnv sub-envs have no method {method_name}")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        # The adapter records episodes as SB3's Monitor does (infos[i]["episode"]).
        is_monitor = isinstance(wrapper_class, type) and issubclass(wrapper_class, Monitor)
        return [is_monitor for _ in self._get_indices(indices)]

    def _get_indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)


#: The adapter's earlier name, from when it served ``QuadTrot-v0`` only.
QuadTrotSB3VecEnv = NativeSB3VecEnv


def make_vec_env(
    num_envs: int = 8, num_threads: int = 0, env_id: str = "QuadTrot-v0", **kwargs: Any
) -> NativeSB3VecEnv:
    """The SB3 vector env of ``env_id`` (``"QuadTrot-v0"``, keywords of
    :class:`quadgait_env.QuadTrotEnv`, or ``"QuadCPG-v0"``, keywords of
    :class:`quadgait_env.envs.quadcpg.QuadCPGEnv`; ``critic_observation``: see
    :class:`NativeSB3VecEnv`)."""
    return NativeSB3VecEnv(num_envs=num_envs, num_threads=num_threads, env_id=env_id, **kwargs)
