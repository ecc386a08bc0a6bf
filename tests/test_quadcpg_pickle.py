"""``QuadCPG-v0`` pickles like ``QuadTrot-v0``: mid-episode, the episode travels as its record
(the generator at its reset and the actions since), which the core replays bit for bit, so a
loaded copy continues the episode, and the generator, exactly as the original does."""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

import quadgait_env  # noqa: F401  (registers the envs)

#: Every draw of an episode in play: ranged commands, joint noise, a randomised model on rough
#: ground, pushes and observation noise (so that a replay drawing anything in another order
#: than the original would diverge at once).
PERTURBED = {
    "command_velocity": (0.2, 0.4),
    "command_yaw_rate": (-0.2, 0.2),
    "terrain": "rough",
    "randomize_trunk_mass": (0.9, 1.1),
    "push_force": 80.0,
    "push_interval": 0.3,
    "observation_noise": 0.01,
}


def assert_same_step(out, twin):
    assert np.array_equal(out[0], twin[0])
    assert out[1:4] == twin[1:4]
    assert out[4].keys() == twin[4].keys()
    for key, value in out[4].items():
        assert np.array_equal(value, twin[4][key]), key


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_a_copy_mid_episode_continues_it_bit_for_bit(how):
    env = gym.make("QuadCPG-v0", **PERTURBED)
    env.reset(seed=11)
    rng = np.random.default_rng(2)
    shape = env.action_space.shape
    for _ in range(7):
        env.step(rng.uniform(-1, 1, shape))
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert twin.unwrapped.config == env.unwrapped.config
    assert twin.unwrapped.render_size == env.unwrapped.render_size
    for _ in range(8):
        a = rng.uniform(-1, 1, shape)
        out, out_twin = env.step(a), twin.step(a)
        assert_same_step(out, out_twin)
        if out[2] or out[3]:
            break
    assert np.array_equal(env.unwrapped._core.qv()[0], twin.unwrapped._core.qv()[0])
    assert env.unwrapped._core.summary() == twin.unwrapped._core.summary()
    # The generator continues identically too: an unseeded reset draws the same episode.
    first, first_twin = env.reset(), twin.reset()
    assert np.array_equal(first[0], first_twin[0]) and first[1] == first_twin[1]


def test_an_ended_episode_and_a_fresh_env_round_trip():
    env = gym.make("QuadCPG-v0", episode_duration=0.1)
    fresh = pickle.loads(pickle.dumps(env.unwrapped))
    assert np.array_equal(fresh.reset(seed=4)[0], env.reset(seed=4)[0])
    while not env.step(np.zeros(env.action_space.shape))[3]:
        pass
    ended = pickle.loads(pickle.dumps(env.unwrapped))
    assert ended._core.done and ended._core.summary() == env.unwrapped._core.summary()


def test_a_malformed_record_is_refused_by_name():
    core = gym.make("QuadCPG-v0").unwrapped._core
    seed, stream, word_pos, _ = core.episode_record()
    with pytest.raises(ValueError, match="seed must be 32 bytes"):
        core.replay(seed[:5], stream, word_pos, [])
    with pytest.raises(ValueError, match="record.actions"):
        core.replay(seed, stream, word_pos, [0.0])
    with pytest.raises(ValueError, match="actions"):
        core.replay(seed, stream, word_pos, [float("nan")] * len(core.qv()[1]))
