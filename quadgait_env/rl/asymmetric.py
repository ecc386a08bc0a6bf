"""An asymmetric actor–critic for Stable-Baselines3's PPO: the critic reads the whole
observation — what the robot senses followed by the privileged vector of ``QuadCPG-v0``
(``privileged_obs=True``: base velocity, height above the terrain, foot forces, the terrain
scan, the randomised parameters) — while the actor reads only the sensed columns
``[:actor_dim]``.

The actor's features are the observation with every privileged column multiplied by 0 (one
mask, no parameters), so no weight of the actor touches them: its action distribution is the
same whatever the privileged values, and a deployed policy can be given zeros there (tested).
The observation space is that of :class:`quadgait_env.envs.sb3.NativeSB3VecEnv` with
``critic_observation=True``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor


class SensedColumns(BaseFeaturesExtractor):
    """The flattened observation with the columns from ``actor_dim`` on set to 0."""

    def __init__(self, observation_space: gym.spaces.Box, actor_dim: int) -> None:
        dim = int(observation_space.shape[0])
        if not 0 < actor_dim <= dim:
            raise ValueError(f"actor_dim = {actor_dim!r} is invalid: expected 1 to {dim}")
        super().__init__(observation_space, features_dim=dim)
        mask = th.zeros(dim)
        mask[:actor_dim] = 1.0
        self.register_buffer("mask", mask)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return th.flatten(observations, start_dim=1) * self.mask


class AsymmetricPolicy(ActorCriticPolicy):
    """PPO's ``MlpPolicy`` with separate feature extractors: the critic's the whole
    observation (:class:`FlattenExtractor`), the actor's only its first ``actor_dim``
    columns (:class:`SensedColumns`). Pass ``policy_kwargs={"actor_dim": k}``."""

    def __init__(self, *args: Any, actor_dim: int, **kwargs: Any) -> None:
        kwargs["share_features_extractor"] = False
        kwargs["features_extractor_class"] = FlattenExtractor
        self.actor_dim = int(actor_dim)
        super().__init__(*args, **kwargs)
        self.pi_features_extractor = SensedColumns(self.observation_space, self.actor_dim)
        self.features_extractor = self.pi_features_extractor

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["actor_dim"] = self.actor_dim
        data.pop("share_features_extractor", None)
        data.pop("features_extractor_class", None)
        return data
