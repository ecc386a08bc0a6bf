"""The native batch (``gym.make_vec("QuadTrot-v0")``) and the batch fitness evaluation:
bit-for-bit agreement with single environments, NEXT_STEP autoreset, robustness."""

import re

import gymnasium as gym
import numpy as np
import pytest

import quadgait_env  # noqa: F401  (registers QuadTrot-v0)
from quadgait_env import QuadTrotEnv, QuadTrotVectorEnv, evaluate
from quadgait_env.envs.quadtrot import to_action
from quadgait_env.envs.vector import SUMMARY_KEYS

#: Short episodes in which about half the sub-envs fall (the trunk sagging 15 mm below the
#: stance counts as a fall), at varied steps: the sub-envs' episodes end out of step.
SAGGY = {
    "decision_interval": 0.05,
    "episode_duration": 0.5,
    "fall_height": 0.485,
    "target_velocity": (0.0, 0.6),
}


def next_step_reference(kwargs, seeds, actions):
    """What N single envs give under Gymnasium's NEXT_STEP autoreset: the step after an
    episode's end is ``reset()`` (continuing the generator), reward 0, not done."""
    envs = [QuadTrotEnv(**kwargs) for _ in seeds]
    first = np.array([env.reset(seed=s)[0] for env, s in zip(envs, seeds, strict=True)])
    ended = [False] * len(envs)
    steps = []
    for a in actions:
        rows = []
        for i, env in enumerate(envs):
            if ended[i]:
                rows.append((env.reset()[0], 0.0, False, False, None))
                ended[i] = False
            else:
                obs, reward, terminated, truncated, info = env.step(a[i])
                ended[i] = terminated or truncated
                rows.append((obs, reward, terminated, truncated, info))
        steps.append(rows)
    return first, steps


def random_actions(shape, steps, seed=0, scale=1.0):
    return np.random.default_rng(seed).uniform(-scale, scale, (steps, *shape))


def test_make_vec_returns_the_native_batch_with_the_keywords():
    vec = gym.make_vec("QuadTrot-v0", num_envs=3, **SAGGY)
    assert isinstance(vec, QuadTrotVectorEnv)
    assert vec.num_envs == 3
    assert vec.config["decision_steps"] == 50
    assert vec.action_space.shape == (3, 2) and vec.action_space.dtype == np.float32
    assert vec.observation_space.shape == (3, 61)
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP


@pytest.mark.parametrize("num_threads", [1, 2])
def test_batch_equals_single_envs_bit_for_bit_across_autoresets(num_threads):
    n, seed, steps = 4, 20, 24
    vec = QuadTrotVectorEnv(num_envs=n, num_threads=num_threads, **SAGGY)
    actions = random_actions((n, 2), steps)
    first, reference = next_step_reference(SAGGY, [seed + i for i in range(n)], actions)
    obs, infos = vec.reset(seed=seed)
    np.testing.assert_array_equal(obs, first)
    np.testing.assert_array_equal(infos["target_velocity"], first[:, 0])
    ends = np.zeros(n, dtype=int)
    autoresets = 0
    for a, rows in zip(actions, reference, strict=True):
        obs, rewards, terminated, truncated, infos = vec.step(a)
        for i, (r_obs, r_reward, r_term, r_trunc, r_info) in enumerate(rows):
            np.testing.assert_array_equal(obs[i], r_obs)
            assert (rewards[i], terminated[i], truncated[i]) == (r_reward, r_term, r_trunc)
            if r_info is None:
                autoresets += 1
                continue
            for key in ("reward_balance", "reward_energy", "reward_fall", "diverged"):
                assert infos[key][i] == r_info[key], key
            assert infos.get("_fitness", np.zeros(n, bool))[i] == (r_term or r_trunc)
            if r_term or r_trunc:
                ends[i] += 1
                for key in SUMMARY_KEYS:
                    assert infos[key][i] == r_info[key], key
    # The test covers what it claims: several episodes per sub-env, ending at different steps.
    assert autoresets >= 2 * n and ends.min() >= 2
    end_steps = {
        tuple(k for k, rows in enumerate(reference) if rows[i][2] or rows[i][3]) for i in range(n)
    }
    assert len(end_steps) == n


def test_next_step_autoreset_ignores_the_action_and_returns_the_reset_observation():
    n, seed = 3, 5
    kwargs = {**SAGGY, "fall_height": 0.25}  # every episode runs its 10 decisions
    a_vec = QuadTrotVectorEnv(num_envs=n, **kwargs)
    b_vec = QuadTrotVectorEnv(num_envs=n, **kwargs)
    single = QuadTrotEnv(**kwargs)
    single.reset(seed=seed + 1)
    a_vec.reset(seed=seed)
    b_vec.reset(seed=seed)
    actions = random_actions((n, 2), 10)
    for k, a in enumerate(actions):
        obs, rewards, terminated, truncated, infos = a_vec.step(a)
        b_vec.step(a)
        single.step(a[1])
        assert not terminated.any() and truncated.all() == (k == 9)
    assert infos["_fitness"].all()
    # The autoreset step: actions ignored (different ones give the same bits), reward 0,
    # neither terminated nor truncated, the first observation of the next episode.
    obs_a, rewards_a, term_a, trunc_a, infos_a = a_vec.step(np.full((n, 2), -1.0))
    obs_b, rewards_b, term_b, trunc_b, _ = b_vec.step(np.full((n, 2), 1.0))
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rewards_a, np.zeros(n))
    assert not (term_a | trunc_a | term_b | trunc_b).any()
    assert "_fitness" not in infos_a
    np.testing.assert_array_equal(obs_a[1], single.reset()[0])
    # The new episode then runs as the single env's does.
    obs, rewards, *_ = a_vec.step(actions[0])
    s_obs, s_reward, *_ = single.step(actions[0][1])
    np.testing.assert_array_equal(obs[1], s_obs)
    assert rewards[1] == s_reward


def test_native_batch_matches_gymnasium_sync_vector_env():
    n, seed, steps = 3, 2, 15
    native = gym.make_vec("QuadTrot-v0", num_envs=n, **SAGGY)
    sync = gym.make_vec("QuadTrot-v0", num_envs=n, vectorization_mode="sync", **SAGGY)
    assert isinstance(sync, gym.vector.SyncVectorEnv)
    np.testing.assert_array_equal(native.reset(seed=seed)[0], sync.reset(seed=seed)[0])
    ended = 0
    for a in random_actions((n, 2), steps, seed=1):
        x, y = native.step(a), sync.step(a)
        for u, v in zip(x[:4], y[:4], strict=True):
            np.testing.assert_array_equal(u, v)
        ended += int((x[2] | x[3]).sum())
        np.testing.assert_array_equal(x[4]["reward_fall"], y[4]["reward_fall"])
    assert ended >= n


def test_evaluate_equals_single_constant_action_episodes():
    params = np.array([[0.05, 1.2], [0.09, 2.3], [0.03, 0.8], [0.07, 1.6]])
    seed = 7
    fitness, infos = evaluate(params, seed=seed, **SAGGY)
    fell = []
    for i, row in enumerate(params):
        env = QuadTrotEnv(**SAGGY)
        env.reset(seed=seed + i)
        action = to_action(row, env.action_params)
        ret = 0.0
        while True:
            _, reward, terminated, truncated, info = env.step(action)
            ret += reward
            if terminated or truncated:
                break
        assert fitness[i] == info["fitness"]
        assert infos[i] == {k: info[k] for k in infos[i]}
        assert ret == pytest.approx(-fitness[i], rel=1e-12)
        fell.append(info["fell"])
    assert any(fell) and not all(fell)
    # Explicit seeds, normalised parameters and threads give the same bits.
    again, _ = evaluate(
        to_action(params, ("step_height", "step_frequency")),
        seed=[seed + i for i in range(4)],
        normalized=True,
        num_threads=1,
        **SAGGY,
    )
    np.testing.assert_array_equal(again, fitness)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (np.array([[0.2, 1.0]]), "params[0, 0] = 0.2 is out of range"),
        (np.array([[0.05, np.nan]]), "NaN"),
        (np.zeros((2, 3)), "shape (n, 2)"),
    ],
)
def test_evaluate_rejects_bad_parameters(params, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        evaluate(params, seed=0, **SAGGY)


def test_ten_thousand_random_actions_never_give_nan_or_crash():
    """Uniform actions in [-3, 3] (clipped by the env) on every CPG parameter, with the aid
    off, 16 sub-envs and 0.2 s episodes (some falling: a trunk below 0.48 m counts as a
    fall): 10 000 actions, about 900 episodes and as many autoresets."""
    n, steps = 16, 625
    kwargs = {
        "decision_interval": 0.02,
        "episode_duration": 0.2,
        "target_velocity": (0.0, 1.0),
        "virtual_aid": False,
        "fitness": "energy",
        "fall_height": 0.48,
        "gait": "bound",
        "action_params": (
            "step_height",
            "step_frequency",
            "step_size",
            "stance_height",
            "duty_factor",
            "foot_spread",
            "phase_offsets",
        ),
    }
    vec = QuadTrotVectorEnv(num_envs=n, **kwargs)
    obs, _ = vec.reset(seed=0)
    space = vec.observation_space
    actions = random_actions((n, 9), steps, seed=3, scale=3.0)
    episodes = falls = resets = 0
    was_done = np.zeros(n, dtype=bool)
    for a in actions:
        obs, rewards, terminated, truncated, infos = vec.step(a)
        assert np.all(np.isfinite(obs)) and space.contains(obs)
        assert np.all(np.isfinite(rewards))
        resets += int(was_done.sum())
        was_done = terminated | truncated
        episodes += int(was_done.sum())
        falls += int(terminated.sum())
        assert not infos["diverged"].any()
    assert n * steps == 10_000
    assert episodes > 800 and falls > 100 and resets >= episodes - n, (episodes, falls, resets)


def test_batch_rejects_bad_actions_before_stepping():
    n = 2
    vec, twin = QuadTrotVectorEnv(num_envs=n, **SAGGY), QuadTrotVectorEnv(num_envs=n, **SAGGY)
    vec.reset(seed=1)
    twin.reset(seed=1)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((n, 3)))
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros(2 * n))
    bad = np.zeros((n, 2))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        vec.step(bad)
    a = vec.step(np.full((n, 2), 0.3))
    b = twin.step(np.full((n, 2), 0.3))
    for x, y in zip(a[:4], b[:4], strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize(
    ("kwargs", "keyword"),
    [
        ({"num_envs": 0}, "num_envs"),
        ({"num_envs": 2.5}, "num_envs"),
        ({"num_threads": -1}, "num_threads"),
        ({"render_mode": "rgb_array"}, "render_mode"),
        ({"fitness": "speed"}, "fitness"),
        ({"decision_interval": 0.0105}, "decision_interval"),
        ({"target_velocity": np.nan}, "target_velocity"),
    ],
)
def test_vector_bad_keywords_raise_value_error_naming_the_keyword(kwargs, keyword):
    with pytest.raises(ValueError, match=re.escape(keyword)):
        QuadTrotVectorEnv(**{"num_envs": 2, **kwargs})
