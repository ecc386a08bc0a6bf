"""Stable-Baselines3 on ``QuadTrot-v0``: its env checker, the same-step-reset ``VecEnv``
adapter (checked against single envs) and a short PPO run with save / load."""

import warnings

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="pip install 'quadgait-env[rl]'")

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402

from quadgait_env import QuadTrotEnv  # noqa: E402
from quadgait_env.envs.sb3 import make_vec_env  # noqa: E402

#: Short episodes in which about half the sub-envs fall, at varied steps (see test_vector).
SAGGY = {
    "decision_interval": 0.05,
    "episode_duration": 0.5,
    "fall_height": 0.485,
    "target_velocity": (0.0, 0.6),
}


def test_sb3_env_checker_passes_without_warnings():
    env = gym.make("QuadTrot-v0", **SAGGY)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_same_step_reset_matches_single_envs():
    n, seed = 4, 30
    vec = make_vec_env(num_envs=n, num_threads=2, **SAGGY)
    envs = [QuadTrotEnv(**SAGGY) for _ in range(n)]
    vec.seed(seed)
    obs = vec.reset()
    for i, env in enumerate(envs):
        np.testing.assert_array_equal(obs[i], env.reset(seed=seed + i)[0])
    rng = np.random.default_rng(0)
    lengths, returns = np.zeros(n, dtype=int), np.zeros(n)
    ends = {"truncated": 0, "terminated": 0}
    for _ in range(25):
        actions = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs, rewards, dones, infos = vec.step(actions)
        assert rewards.dtype == np.float32
        for i, env in enumerate(envs):
            s_obs, s_reward, s_term, s_trunc, s_info = env.step(actions[i])
            lengths[i] += 1
            returns[i] += s_reward
            assert rewards[i] == np.float32(s_reward)
            assert dones[i] == (s_term or s_trunc)
            assert infos[i]["reward_fall"] == s_info["reward_fall"]
            if not dones[i]:
                np.testing.assert_array_equal(obs[i], s_obs)
                assert "terminal_observation" not in infos[i]
                continue
            # The finished episode's last observation, then the next episode's first one.
            np.testing.assert_array_equal(infos[i]["terminal_observation"], s_obs)
            np.testing.assert_array_equal(obs[i], env.reset()[0])
            assert infos[i]["TimeLimit.truncated"] == (s_trunc and not s_term)
            ends["truncated" if s_trunc else "terminated"] += 1
            assert infos[i]["fitness"] == s_info["fitness"]
            episode = infos[i]["episode"]
            assert episode["l"] == lengths[i]
            assert episode["r"] == pytest.approx(returns[i], rel=1e-12)
            lengths[i], returns[i] = 0, 0.0
    assert ends["truncated"] and ends["terminated"], ends


def test_ppo_trains_saves_loads_and_predicts(tmp_path):
    vec = make_vec_env(num_envs=8, decision_interval=0.05, episode_duration=0.5)
    model = PPO("MlpPolicy", vec, n_steps=32, batch_size=64, n_epochs=2, seed=0, device="cpu")
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(total_timesteps=2048)
    assert model.num_timesteps == 2048
    # Episodes were logged (SB3 reads infos["episode"]: return and length): 204 episodes of
    # 10 decisions fill SB3's window of the last 100.
    assert len(model.ep_info_buffer) == 100
    assert {e["l"] for e in model.ep_info_buffer} == {10}
    changed = [
        not (a == b.detach()).all() for a, b in zip(before, model.policy.parameters(), strict=True)
    ]
    assert any(changed)
    path = tmp_path / "ppo_quadtrot.zip"
    model.save(path)
    loaded = PPO.load(path, env=vec, device="cpu")
    obs = vec.reset()
    action, _ = model.predict(obs, deterministic=True)
    loaded_action, _ = loaded.predict(obs, deterministic=True)
    assert action.shape == (8, 2) and np.all(np.abs(action) <= 1)
    np.testing.assert_array_equal(action, loaded_action)
    obs, rewards, dones, _ = vec.step(loaded_action)
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
