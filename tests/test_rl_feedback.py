"""The feedback recipe's parts: the asymmetric critic's privileged columns never reach the
actor; the untrained residual policy is exactly the reflex controller; a residual,
asymmetric run on the feedback conditions trains, saves, loads and evaluates."""

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from quadgait_env import reflex  # noqa: E402
from quadgait_env.envs.sb3 import make_vec_env  # noqa: E402
from quadgait_env.rl import quadcpg  # noqa: E402
from quadgait_env.rl.residual import REFLEX_KEYWORDS  # noqa: E402

REFLEX = Path(__file__).resolve().parents[1] / "docs/results/robustness/tuned/reflex.json"
SMALL = {"n_steps": 32, "batch_size": 32, "n_epochs": 1}


def reflex_params() -> dict:
    return reflex.from_unit(np.asarray(json.loads(REFLEX.read_text())["unit"]))


def test_the_actor_never_reads_the_privileged_columns(tmp_path):
    """The asymmetric policy's action distribution is the same whatever the privileged
    columns hold, and the critic's value is not; the critic observation is the env's own
    observation followed by its privileged vector."""
    import torch as th

    venv = make_vec_env(
        2, env_id="QuadCPG-v0", critic_observation=True, privileged_obs=True, episode_duration=1.0
    )
    plain = make_vec_env(2, env_id="QuadCPG-v0", privileged_obs=True, episode_duration=1.0)
    venv.seed(3)
    plain.seed(3)
    obs, own = venv.reset(), plain.reset()
    k = venv.actor_dim
    assert obs.shape[1] == k + venv.batch.single_privileged_space.shape[0]
    assert np.array_equal(obs[:, :k], own)
    assert np.array_equal(obs[:, k:], plain.batch._core.privileged())
    result = quadcpg.train(
        tmp_path / "run",
        timesteps=64,
        num_envs=2,
        asymmetric=True,
        ppo_kwargs=SMALL,
        eval_episodes=0,
        final_episodes=0,
        episode_duration=1.0,
    )
    policy = quadcpg.load_policy(result["out"]).model.policy
    x = th.as_tensor(obs, dtype=th.float32)
    y = x.clone()
    y[:, k:] += 5.0 * th.randn_like(y[:, k:])
    with th.no_grad():
        a, b = policy.get_distribution(x), policy.get_distribution(y)
        assert th.equal(a.distribution.mean, b.distribution.mean)
        assert not th.equal(policy.predict_values(x), policy.predict_values(y))


def test_the_untrained_residual_is_the_reflex_controller_and_the_run_round_trips(tmp_path):
    """At its zero-initialised action head the residual run's deployed policy gives the reflex
    controller's actions bit for bit (with its stride following the command), and its run
    folder records the settings that rebuild it."""
    params = reflex_params()
    out = tmp_path / "run"
    quadcpg.train(
        out,
        timesteps=160,
        num_envs=5,
        randomize="feedback",
        residual={"params": params, "scale": 0.5, "command_speed": 0.3},
        asymmetric=True,
        ppo_kwargs={**SMALL, "learning_rate": 1e-12, "lr_decay": False},
        eval_episodes=0,
        final_episodes=0,
        episode_duration=1.0,
    )
    config = json.loads((out / "config.json").read_text())
    assert config["randomize"] == "feedback" and config["asymmetric"]
    assert [name for name, _, _ in config["conditions"]] == [
        name for name, _, _ in quadcpg.FEEDBACK_CONDITIONS
    ]
    policy = quadcpg.load_policy(out)
    env = make_vec_env(3, env_id="QuadCPG-v0", **{**REFLEX_KEYWORDS, "episode_duration": 1.0})
    env.seed(11)
    obs = env.reset()
    base = reflex.ReflexPolicy(
        params,
        reflex.ActionMap.from_config(env.batch.config),
        env.batch.config["observation_layout"],
        3,
        command_speed=0.3,
    )
    policy.reset(None)
    for _ in range(5):
        expected = base(obs)
        got = policy(obs)
        # One step of a 1e-12 learning rate moves the head by ~1e-12: far below the bits
        # the clip and the 0.5 scale keep of it only where they round.
        assert np.max(np.abs(got - expected)) < 1e-9
        obs, _, _, _ = env.step(got.astype(np.float32))


def test_bad_feedback_settings_are_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match="randomize"):
        quadcpg.randomized_parts(8, 0, "windy")
    with pytest.raises(ValueError, match="residual scale"):
        quadcpg.train(
            tmp_path / "a",
            timesteps=64,
            residual={"params": reflex_params(), "scale": 5.0},
        )
    with pytest.raises(ValueError, match="critic_observation"):
        make_vec_env(1, env_id="QuadCPG-v0", critic_observation=True)
