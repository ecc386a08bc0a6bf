"""The single ``QuadTrot-v0`` environment: Gymnasium API conformance, pickling, determinism,
the reward / fitness identities of its docstring, input validation and rendering."""

import math
import pickle
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import quadgait_env  # noqa: F401  (registers QuadTrot-v0)
from quadgait_env import QuadTrotEnv, spec

#: Short episodes (10 decisions of 50 ms) keep the suite fast.
SHORT = {"decision_interval": 0.05, "episode_duration": 0.5}
#: A trunk sagging 15 mm below the stance counts as a fall: with random step heights about
#: half of these episodes fall, at varied steps, and half run their full duration.
SAGGY = {**SHORT, "fall_height": 0.485}
EPS = np.finfo(np.float64).eps


def run_episode(env, seed, actions=None, rng_seed=0):
    """Resets with ``seed`` and steps to the end of the episode with random actions (or the
    given constant action); returns the observations, rewards and infos of every step."""
    rng = np.random.default_rng(rng_seed)
    obs, _ = env.reset(seed=seed)
    out = {"obs": [obs], "rewards": [], "infos": []}
    while True:
        a = actions if actions is not None else rng.uniform(-1, 1, env.action_space.shape)
        obs, reward, terminated, truncated, info = env.step(a)
        out["obs"].append(obs)
        out["rewards"].append(reward)
        out["infos"].append(info)
        if terminated or truncated:
            out["terminated"] = terminated
            return out


def assert_same_episode(a, b):
    assert len(a["obs"]) == len(b["obs"])
    for x, y in zip(a["obs"], b["obs"], strict=True):
        np.testing.assert_array_equal(x, y)
    assert a["rewards"] == b["rewards"]
    assert a["infos"] == b["infos"]


# --- API conformance ------------------------------------------------------------------------


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_gymnasium_env_checker_passes_without_warnings(render_mode):
    env = gym.make("QuadTrot-v0", render_mode=render_mode, **SHORT)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=render_mode is None)
    assert [str(w.message) for w in caught] == []


def test_observations_lie_in_the_bounded_observation_space():
    env = QuadTrotEnv(**SAGGY, target_velocity=(0.0, 1.0))
    space = env.observation_space
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    for seed in range(4):
        ep = run_episode(env, seed)
        for obs in ep["obs"]:
            assert obs.dtype == np.float64 and space.contains(obs)


def test_docstring_has_the_gymnasium_sections_in_order():
    headings = re.findall(r"^\s*## (.+?)\s*$", QuadTrotEnv.__doc__, flags=re.MULTILINE)
    assert headings == [
        "Description",
        "Action Space",
        "Observation Space",
        "Rewards",
        "Starting State",
        "Episode End",
        "Arguments",
        "Version History",
    ]


def test_registered_with_the_documented_spaces_and_dt():
    env = gym.make("QuadTrot-v0", action_params=("phase_offsets", "duty_factor"))
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    assert env.observation_space.shape == (61,)
    assert sum(env.unwrapped.observation_structure.values()) == 61
    assert env.unwrapped.dt == 0.25


# --- pickling and determinism ----------------------------------------------------------------


def test_pickle_round_trip_keeps_the_configuration_and_the_trajectories():
    kwargs = {**SAGGY, "target_velocity": (0.1, 0.4), "fitness": "weighted", "gait": "pace"}
    env = gym.make("QuadTrot-v0", **kwargs)
    run_episode(env, seed=5)  # mid-life state is not pickled: the copy is reset with a seed
    copy = pickle.loads(pickle.dumps(env))
    assert copy.unwrapped.config == env.unwrapped.config
    assert copy.unwrapped.config == QuadTrotEnv(**kwargs).config
    for seed in (0, 1):
        assert_same_episode(run_episode(env, seed), run_episode(copy, seed))


def test_seeded_resets_are_deterministic_and_unseeded_ones_continue_the_generator():
    kwargs = {**SHORT, "target_velocity": (0.0, 1.0)}
    a, b = QuadTrotEnv(**kwargs), QuadTrotEnv(**kwargs)
    first = run_episode(a, seed=3)
    assert_same_episode(first, run_episode(b, seed=3))
    # reset() without a seed continues each env's generator identically...
    second_a, second_b = run_episode(a, seed=None), run_episode(b, seed=None)
    assert_same_episode(second_a, second_b)
    # ... to a new episode (another command and joint noise), and seeding again restarts.
    assert second_a["obs"][0][0] != first["obs"][0][0]
    assert_same_episode(first, run_episode(a, seed=3))
    other = run_episode(a, seed=4)
    assert not np.array_equal(other["obs"][0], first["obs"][0])


# --- rewards and fitness -----------------------------------------------------------------------


WEIGHTS = {"balance": (1.0, 0.0), "energy": (0.0, 1.0), "weighted": (0.3, 0.02)}


@pytest.mark.parametrize("fitness", ["balance", "energy", "weighted"])
def test_reward_terms_sum_to_the_reward_and_the_return_to_minus_the_fitness(fitness):
    w_b, w_e = WEIGHTS[fitness]
    env = QuadTrotEnv(**SAGGY, fitness=fitness, balance_weight=0.3, energy_weight=0.02)
    duration = SAGGY["episode_duration"]
    ended = {"fell": 0, "complete": 0}
    for seed in range(6):
        ep = run_episode(env, seed, rng_seed=seed)
        infos = ep["infos"]
        for reward, info in zip(ep["rewards"], infos, strict=True):
            # The terms are weighted (Ant-v5's convention) and the core sums exactly these
            # three in this order: the reward is their sum, bit for bit.
            assert reward == info["reward_balance"] + info["reward_energy"] + info["reward_fall"]
            if w_b == 0.0:
                assert info["reward_balance"] == 0.0
            if w_e == 0.0:
                assert info["reward_energy"] == 0.0
        last = infos[-1]
        fit = last["fitness"]
        # The terms telescope: Σ r = −f exactly in real arithmetic. In floats each reward
        # carries ≤ 3 roundings of eps/2 (the difference of the stored shares, the weighting,
        # the sum of the terms), f ≤ 3 and fsum's correctly rounded total 1, so
        # |Σ r + f| ≤ 2 eps (Σ|terms| + |f|); the bound below leaves a factor 2 of slack.
        magnitude = sum(
            abs(i["reward_balance"]) + abs(i["reward_energy"]) + abs(i["reward_fall"])
            for i in infos
        )
        assert abs(math.fsum(ep["rewards"]) + fit) <= 4 * EPS * (magnitude + abs(fit))
        assert [i["reward_fall"] for i in infos[:-1]] == [0.0] * (len(infos) - 1)
        ceiling = spec.DEFAULTS["fitness_ceiling"]
        selected = {"balance": "fitness_balance", "energy": "fitness_energy"}.get(
            fitness, "fitness_weighted"
        )
        if last["fell"]:
            ended["fell"] += 1
            # A fall at t scores C + penalty (1 − t/T), above every complete episode (≤ C);
            # to the roundings of t/T (T summed from dt differs from the keyword by ulps).
            assert ep["terminated"] and last["simulated_time"] < duration
            expected = ceiling + 100.0 * (1.0 - last["simulated_time"] / duration)
            assert fit == pytest.approx(expected, rel=4 * EPS) and fit > ceiling
        else:
            ended["complete"] += 1
            assert not ep["terminated"] and last["reward_fall"] == 0.0 and fit <= ceiling
            # A complete episode's fitness is the thesis fitness itself, bit for bit.
            assert fit == last[selected]
        assert (
            last["fitness_weighted"]
            == 0.3 * last["fitness_balance"] + 0.02 * last["fitness_energy"]
        )
        # f_E (eq. 6.1) = P̄ / max(V̄, 0.005 m/s): the same IEEE division, bit for bit.
        assert last["fitness_energy"] == last["mean_power"] / max(last["mean_velocity"], 0.005)
    assert ended["fell"] and ended["complete"], ended


def test_a_complete_episode_above_the_ceiling_scores_the_ceiling():
    # min(f, C): the excess goes into the last step's reward_fall, so the return is still -C;
    # the balance and energy terms and the info fitnesses are untouched.
    base = QuadTrotEnv(**SHORT, fitness="energy")
    free = run_episode(base, 0)
    f = free["infos"][-1]["fitness"]
    capped = run_episode(QuadTrotEnv(**SHORT, fitness="energy", fitness_ceiling=f / 2), 0)
    last = capped["infos"][-1]
    assert not free["terminated"] and f > 1.0 and last["fitness"] == f / 2
    assert last["fitness_energy"] == free["infos"][-1]["fitness_energy"] == f
    assert last["reward_fall"] == f - f / 2
    for a, b in zip(free["infos"], capped["infos"], strict=True):
        assert a["reward_energy"] == b["reward_energy"]
    n = len(capped["rewards"])
    assert math.fsum(capped["rewards"]) == pytest.approx(-f / 2, rel=8 * EPS * n)


def test_without_the_walking_aid_the_balance_fitness_is_zero():
    with pytest.warns(UserWarning, match="virtual_aid=False"):
        env = QuadTrotEnv(**SHORT, virtual_aid=False)
    ep = run_episode(env, seed=0)
    assert ep["infos"][-1]["fitness_balance"] == 0.0
    assert ep["rewards"] == [0.0] * len(ep["rewards"])


# --- invalid input --------------------------------------------------------------------------


def test_wrong_action_shape_raises_value_error():
    env = QuadTrotEnv(**SHORT)
    env.reset(seed=0)
    for action in ([0.0], np.zeros(3), np.zeros((1, 2)), 0.5, [[0.0, 0.0]]):
        with pytest.raises(ValueError, match="shape"):
            env.step(action)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_actions_raise_before_anything_is_simulated(bad):
    env, twin = QuadTrotEnv(**SHORT), QuadTrotEnv(**SHORT)
    env.reset(seed=1)
    twin.reset(seed=1)
    env.step([0.3, -0.2])
    twin.step([0.3, -0.2])
    q, v = env._core.qv()
    time = env._core.time
    with pytest.raises(ValueError, match="finite"):
        env.step([bad, 0.0])
    q_after, v_after = env._core.qv()
    np.testing.assert_array_equal(q_after, q)
    np.testing.assert_array_equal(v_after, v)
    assert env._core.time == time
    # ... and the episode goes on exactly as if the bad call had not happened.
    a = env.step([0.1, 0.1])
    b = twin.step([0.1, 0.1])
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1:] == b[1:]


FLOAT_KEYWORDS = [
    "target_velocity",
    "balance_weight",
    "energy_weight",
    "decision_interval",
    "episode_duration",
    "reset_noise",
    "fall_tilt",
    "fall_height",
    "fall_penalty",
    "fitness_ceiling",
    "dt",
    "contact_stiffness",
    "contact_damping",
    "friction",
    "slip_stiffness",
]
BAD_KWARGS = [
    ({"target_velocity": 1.5}, "target_velocity"),
    ({"target_velocity": -0.1}, "target_velocity"),
    ({"target_velocity": (0.1, 0.2, 0.3)}, "target_velocity"),
    ({"target_velocity": (0.1,)}, "target_velocity"),
    ({"target_velocity": (0.5, 0.2)}, "target_velocity[1]"),
    ({"target_velocity": (0.2, 1.2)}, "target_velocity[1]"),
    ({"target_velocity": (math.nan, 0.2)}, "target_velocity[0]"),
    ({"target_velocity": "fast"}, "target_velocity"),
    ({"fitness": "speed"}, "fitness"),
    ({"fitness": "Balance"}, "fitness"),
    ({"gait": "gallop"}, "gait"),
    ({"action_params": ("step_height", "jump")}, "action_params"),
    ({"action_params": ("step_height", "step_height")}, "action_params"),
    ({"action_params": ()}, "action_params"),
    ({"action_params": "stride"}, "action_params"),
    ({"decision_interval": 0.0105}, "decision_interval"),
    ({"decision_interval": 0.0}, "decision_interval"),
    ({"episode_duration": 1.1}, "episode_duration"),
    ({"balance_weight": -1.0}, "balance_weight"),
    ({"energy_weight": -0.1}, "energy_weight"),
    ({"fall_penalty": -1.0}, "fall_penalty"),
    ({"fitness_ceiling": 0.5}, "fitness_ceiling"),
    ({"virtual_aid": "yes"}, "virtual_aid"),
    ({"render_mode": "rgb"}, "render_mode"),
    ({"render_mode": "ansi"}, "render_mode"),
    ({"render_size": (0, 480)}, "render_size[0]"),
    ({"render_size": (480, math.nan)}, "render_size[1]"),
    *[({name: math.nan}, name) for name in FLOAT_KEYWORDS],
    *[({name: math.inf}, name) for name in FLOAT_KEYWORDS],
]


@pytest.mark.parametrize(("kwargs", "keyword"), BAD_KWARGS, ids=lambda x: repr(x)[:40])
def test_bad_keywords_raise_value_error_naming_the_keyword(kwargs, keyword):
    with pytest.raises(ValueError, match=re.escape(keyword)):
        QuadTrotEnv(**kwargs)


def test_unknown_keywords_raise_type_error():
    with pytest.raises(TypeError, match="step_length"):
        gym.make("QuadTrot-v0", step_length=0.1)


# --- rendering ----------------------------------------------------------------------------


def test_rgb_array_frames_are_480_by_480_uint8_and_show_the_motion():
    env = gym.make("QuadTrot-v0", render_mode="rgb_array", **SHORT)
    env.reset(seed=0)
    standing = env.render()
    assert standing.shape == (480, 480, 3) and standing.dtype == np.uint8
    assert standing.std() > 10  # a picture, not a blank frame
    for _ in range(6):
        env.step(np.array([1.0, 0.0]))
    walking = env.render()
    assert walking.shape == (480, 480, 3)
    assert np.mean(np.any(walking != standing, axis=2)) > 0.01
    small = gym.make("QuadTrot-v0", render_mode="rgb_array", render_size=(320, 200))
    small.reset(seed=0)
    assert small.render().shape == (200, 320, 3)


def test_render_without_a_render_mode_warns_and_returns_none():
    env = QuadTrotEnv(**SHORT)
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_record_video_writes_an_episode(tmp_path):
    pytest.importorskip("moviepy", reason="RecordVideo needs moviepy (pip install moviepy)")
    env = gym.make("QuadTrot-v0", render_mode="rgb_array", render_size=(160, 160), **SHORT)
    folder = tmp_path / "videos"
    env = gym.wrappers.RecordVideo(env, str(folder), episode_trigger=lambda i: i == 0)
    run_episode(env, seed=0)
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert len(videos) == 1
    import imageio.v2 as imageio  # a moviepy dependency

    reader = imageio.get_reader(videos[0])
    assert reader.get_meta_data()["size"] == (160, 160)
    # One frame per decision at render_fps = 1 / decision_interval: the video lasts as long as
    # the episode (real time). moviepy's writer drops the final frame of a clip, so 10 of the
    # 11 rendered frames (reset + one per decision) are in the file, spanning 0.5 s.
    meta = reader.get_meta_data()
    assert meta["fps"] == pytest.approx(1.0 / SHORT["decision_interval"])
    assert reader.count_frames() in (10, 11)
    assert meta["duration"] == pytest.approx(SHORT["episode_duration"], abs=1.0 / meta["fps"])


def test_render_fps_matches_the_decision_rate():
    for interval in (0.25, 0.05, 0.1, 0.3):
        env = gym.make("QuadTrot-v0", decision_interval=interval, episode_duration=3 * interval)
        assert env.metadata["render_fps"] == pytest.approx(1.0 / interval, rel=1e-12)
    assert QuadTrotEnv().metadata["render_fps"] == 4  # 1 / 0.25 s, an integer for the encoders
