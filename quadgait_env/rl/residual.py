"""Residual reinforcement learning on the CPG with reflexes (Silver et al. 2018, "Residual
policy learning"; Johannink et al. 2019): the ``QuadCPG-v0`` action is the reflex
controller's (:class:`quadgait_env.reflex.ReflexPolicy`) plus ``scale`` times the learned
policy's, clipped to [−1, 1]:

    a = clip(reflex(o) + scale · π(o), −1, 1).

The learned part starts at exactly 0 (:func:`zero_action_head`), so training starts from the
reflex controller itself and the policy only has to learn where feedback beyond it pays. The
reflex's base stride follows the commanded speed (``command_speed``, eq. 5.1), so the one gait
tuned at 0.3 m/s serves the whole command range.

:class:`ResidualVecEnv` wraps an SB3 ``VecEnv`` of ``QuadCPG-v0`` (the native batch, or a
:class:`quadgait_env.rl.common.MixedVecEnv` of them) so that PPO sees the residual as its
action; :class:`ResidualPolicy` is the deployed controller (reflex + trained residual) that
:func:`quadgait_env.rl.quadcpg.load_policy` returns for such a run.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from quadgait_env import reflex

try:
    from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
except ImportError as exc:  # pragma: no cover - exercised only without SB3
    raise ImportError(
        "quadgait_env.rl.residual needs stable-baselines3: pip install 'quadgait-env[rl]'"
    ) from exc

#: The reflex controller's interface keywords (``training.robustness``'s): the frequency range
#: that holds eq. 5.2's [0.8, 2.5] Hz and the residual toe bound, m.
REFLEX_KEYWORDS: dict[str, Any] = {
    "base_frequency": 1.65,
    "frequency_offset": 0.85,
    "residual_toe": 0.05,
}


def check_residual(settings: Mapping[str, Any]) -> dict[str, Any]:
    """The residual settings ``{"params": reflex parameters, "scale": s, "command_speed": v}``
    checked: parameters by :func:`quadgait_env.reflex.check_parameters`, ``scale`` in (0, 2],
    ``command_speed`` in (0, 1] m/s."""
    params = reflex.check_parameters(dict(settings["params"]))
    scale = settings.get("scale", 0.5)
    if not (isinstance(scale, (int, float)) and 0.0 < scale <= 2.0):
        raise ValueError(f"residual scale = {scale!r} is invalid: expected a number in (0, 2]")
    speed = settings.get("command_speed", 0.3)
    if not (isinstance(speed, (int, float)) and 0.0 < speed <= 1.0):
        raise ValueError(f"residual command_speed = {speed!r} is invalid: expected (0, 1] m/s")
    return {"params": params, "scale": float(scale), "command_speed": float(speed)}


def base_policy(config: Mapping[str, Any], settings: Mapping[str, Any], num_envs: int):
    """The reflex controller of ``settings`` for ``num_envs`` envs of ``config`` (an env's
    ``config``: its action ranges and observation layout)."""
    s = check_residual(settings)
    return reflex.ReflexPolicy(
        s["params"],
        reflex.ActionMap.from_config(config),
        config["observation_layout"],
        num_envs,
        command_speed=s["command_speed"],
    )


class ResidualVecEnv(VecEnvWrapper):
    """``venv`` with the residual as its action: ``clip(reflex(o) + scale · a, −1, 1)``, the
    reflex reading the sensed columns of the last observation (the first ``actor_dim``; the
    rest, if any, is a critic's privileged vector), its stumble traces reset for every
    sub-env whose episode ended."""

    def __init__(self, venv: VecEnv, settings: Mapping[str, Any], actor_dim: int) -> None:
        super().__init__(venv)
        self.settings = check_residual(settings)
        config = venv.get_attr("config")[0]
        self.base = base_policy(config, self.settings, venv.num_envs)
        self.actor_dim = int(actor_dim)
        self._obs: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        self.base.reset(None)
        self._obs = obs
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        if self._obs is None:
            raise RuntimeError("step_async before reset")
        base = self.base(np.asarray(self._obs[:, : self.actor_dim], dtype=np.float64))
        residual = np.asarray(actions, dtype=np.float64).reshape(base.shape)
        self.venv.step_async(np.clip(base + self.settings["scale"] * residual, -1.0, 1.0))

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        self.base.reset(dones)
        self._obs = obs
        return obs, rewards, dones, infos


class ResidualPolicy:
    """The deployed controller: ``reflex(o) + scale · learned(o)``, clipped; ``learned`` maps
    raw observations (n, actor_dim) onto residuals in [−1, 1]. Stateful like the reflex
    controller: call :meth:`reset` with the envs whose observation starts a new episode."""

    def __init__(self, learned: Any, config: Mapping[str, Any], settings: Mapping[str, Any]):
        self.learned = learned
        self.config = config
        self.settings = check_residual(settings)
        self.base: reflex.ReflexPolicy | None = None

    def reset(self, mask: Any = None) -> None:
        if self.base is not None:
            self.base.reset(mask)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        o = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        if self.base is None or self.base.num_envs != o.shape[0]:
            self.base = base_policy(self.config, self.settings, o.shape[0])
        a = np.clip(self.base(o) + self.settings["scale"] * self.learned(o), -1.0, 1.0)
        return a[0] if np.asarray(obs).ndim == 1 else a


def zero_action_head(model: Any) -> None:
    """Sets the weights and bias of PPO's action mean to 0: the untrained residual is exactly
    0, so the controller starts as the reflex controller."""
    import torch as th

    with th.no_grad():
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()
