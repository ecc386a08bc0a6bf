"""PPO on the native vector env (``quadgait_env.ppo``): trains, saves, reloads, predicts the
same; its actions stay in the GA's feasible set."""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from quadgait_env import ppo  # noqa: E402
from quadgait_env.spec import feasible_action_box  # noqa: E402


def test_trains_saves_and_reloads_identically(tmp_path):
    result = ppo.train(0.3, budget_seconds=480, seed=0, num_envs=4, fitness="energy")
    assert result.steps == 1920 and result.simulated_seconds == pytest.approx(480.0)
    assert result.episodes == 1920 // 30
    assert [t["steps"] for t in result.trace] == list(range(0, 1921, 240))  # every rollout
    assert np.isfinite(result.fitness[0.3]) and result.fitness[0.3] > 0
    result.save(tmp_path / "policy_0.3")
    model, normalizer = ppo.load(tmp_path / "policy_0.3", target_velocity=0.3, fitness="energy")
    obs = np.random.default_rng(0).normal(size=(16, 61))
    obs[:, 0] = 0.3
    a, _ = result.model.predict(result.normalizer.normalize_obs(obs), deterministic=True)
    b, _ = model.predict(normalizer.normalize_obs(obs), deterministic=True)
    np.testing.assert_array_equal(a, b)
    f, _ = ppo.policy_fitness(model, normalizer, 0.3, fitness="energy")
    assert f[0] == result.fitness[0.3]  # the same deterministic episode, bit for bit


def test_actions_are_mapped_into_the_feasible_box():
    v = np.array([0.05, 0.3, 0.6])
    a = np.array([[-1.0, -1.0], [1.0, 1.0], [5.0, -5.0]])
    mapped = ppo.map_actions(a, v, ("step_height", "step_frequency"))
    lo, hi = feasible_action_box(v, ("step_height", "step_frequency"))
    np.testing.assert_array_equal(mapped[0], lo[0])
    np.testing.assert_array_equal(mapped[1], hi[1])
    np.testing.assert_array_equal(mapped[2], [hi[2, 0], lo[2, 1]])
    # 0.6 m/s: l_s = v / f <= 0.25 m forces f >= 2.4 Hz.
    assert lo[2, 1] == pytest.approx(2 * (2.4 - 0.8) / 1.7 - 1)


def test_budget_below_one_rollout_is_refused():
    with pytest.raises(ValueError, match="budget_seconds"):
        ppo.train(0.3, budget_seconds=10.0)
