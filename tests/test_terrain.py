"""Terrain, friction cone and pushes through the Python ``Simulator``.

The physics validation (slope hold/slide, flat field = plane, plane bits) is in
``rust/tests/terrain.rs``; these tests check the binding: keywords, validation, pickling and
that the Python-level behaviour matches the physics.
"""

import copy
import math
import pickle

import numpy as np
import pytest

from quadgait_env._core import Simulator


def test_default_and_flat_terrain_are_the_thesis_plane():
    a, b = Simulator(), Simulator(terrain="flat")
    a.step(300)
    b.step(300)
    assert a.q.tobytes() == b.q.tobytes()
    assert a.terrain["kind"] == "flat" and a.ground_height(3.0, -2.0) == 0.0
    assert not a.friction_cone


def test_rough_terrain_is_seeded_and_the_robot_starts_above_it():
    spec = {"kind": "rough", "rms": 0.03, "correlation": 0.3, "seed": 4}
    a, b = Simulator(terrain=spec), Simulator(terrain=spec)
    c = Simulator(terrain={**spec, "seed": 5})
    assert a.ground_height(1.3, 0.2) == b.ground_height(1.3, 0.2)
    assert a.ground_height(1.3, 0.2) != c.ground_height(1.3, 0.2)
    # place_on_ground: no contact point starts below the ground.
    gaps = [z - a.ground_height(x, y) for x, y, z in a.contact_positions]
    assert min(gaps) >= -1e-12
    a.step(1000)
    assert np.all(np.isfinite(a.q))
    assert a.terrain == Simulator(terrain=a.terrain).terrain


def test_slope_height_and_pickled_copy_continues_bit_identically():
    sim = Simulator(terrain={"kind": "slope", "angle": 0.2, "start": 1.0}, friction_cone=True)
    assert sim.ground_height(0.5, 0.0) == 0.0
    assert sim.ground_height(3.0, 1.0) == pytest.approx(2.0 * math.tan(0.2), abs=1e-12)
    sim.push_force = [80.0, 20.0, 0.0]
    sim.step(200)
    for twin in (pickle.loads(pickle.dumps(sim)), copy.deepcopy(sim)):
        assert twin.friction_cone and twin.terrain == sim.terrain
        assert twin.push_force.tolist() == [80.0, 20.0, 0.0]
        twin.step(300)
        ref = copy.deepcopy(sim)
        ref.step(300)
        assert twin.q.tobytes() == ref.q.tobytes()


def test_push_moves_the_robot_the_way_it_pushes():
    pushed, still = Simulator(), Simulator()
    pushed.push_force = [300.0, 0.0, 0.0]
    pushed.step(300)
    still.step(300)
    assert pushed.base_position[0] > still.base_position[0] + 1e-4


@pytest.mark.parametrize(
    ("terrain", "needle"),
    [
        ({"kind": "rough", "rms": 1.0}, "terrain_rms"),
        ({"kind": "rough", "correlation": 0.01}, "terrain_correlation"),
        ({"kind": "slope", "angle": 1.2}, "terrain_angle"),
        ({"kind": "steps", "run": 0.0}, "terrain_step_run"),
        ({"kind": "rough", "seed": -1}, "seed"),
        ({"kind": "hills"}, "kind"),
        ({"kind": "slope", "rms": 0.1}, "rms"),
        ({"kind": "flat", "spacing": 1e-4}, "spacing"),
        ({"rms": 0.1}, "kind"),
        (3, "terrain"),
    ],
)
def test_bad_terrain_is_refused_naming_the_parameter(terrain, needle):
    with pytest.raises(ValueError, match=needle):
        Simulator(terrain=terrain)


def test_bad_push_is_refused_and_leaves_the_force_unchanged():
    sim = Simulator()
    for bad in ([1.0, 2.0], [math.nan, 0.0, 0.0], [2e5, 0.0, 0.0]):
        with pytest.raises(ValueError, match="push_force"):
            sim.push_force = bad
    assert sim.push_force.tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match=r"\(x, y\)"):
        sim.ground_height(math.nan, 0.0)


# --- QuadTrot-v0 keywords -----------------------------------------------------------------

import hashlib  # noqa: E402

import gymnasium as gym  # noqa: E402

import quadgait_env  # noqa: E402, F401

#: sha256 of `_episode_hash()`, recorded with the same function once the step's elementary
#: functions became the polynomials of `physics::transcendental`. The terrain and perturbation
#: keywords left it unchanged at their defaults (with libm it was 54eb2a45…, from 7615e11,
#: before those keywords existed); a new hash means the stored results must be regenerated.
MAIN_HASH = "f03d0748f0f0b0632e517eea4a96aafe4f104106f7ea7a409453b1e679c12ee7"

NEW_DEFAULTS = {
    "terrain": "flat",
    "terrain_rms": 0.02,
    "terrain_correlation": 0.3,
    "terrain_seed": 0,
    "terrain_angle": 0.1,
    "terrain_step_height": 0.05,
    "terrain_step_run": 0.4,
    "terrain_start": 1.0,
    "friction_cone": False,
    "push_force": 0.0,
    "push_duration": 0.1,
    "push_interval": 2.0,
    "randomize_trunk_mass": 1.0,
    "randomize_friction": 1.0,
    "randomize_servo_gain": 1.0,
    "randomize_contact_stiffness": 1.0,
    "observation_noise": 0.0,
}


def _episode_hash(**extra):
    h = hashlib.sha256()
    for kw in ({}, {"target_velocity": (0.1, 0.5), "fitness": "weighted"}):
        env = gym.make("QuadTrot-v0", **kw, **extra)
        obs, info = env.reset(seed=3)
        h.update(np.asarray(obs, dtype=np.float64).tobytes())
        for k in range(12):
            a = np.array([np.sin(k), np.cos(0.7 * k)]) * 0.9
            obs, r, term, trunc, info = env.step(a)
            h.update(np.asarray(obs, dtype=np.float64).tobytes())
            h.update(np.float64(r).tobytes())
            for key in sorted(info):
                if key.startswith("reward_"):
                    h.update(np.float64(info[key]).tobytes())
            if term or trunc:
                obs, info = env.reset()
                h.update(np.asarray(obs, dtype=np.float64).tobytes())
    return h.hexdigest()


def test_new_keywords_at_their_defaults_leave_quadtrot_bit_identical_to_main():
    assert set(NEW_DEFAULTS) <= set(quadgait_env.spec.KEYWORDS)
    for name, value in NEW_DEFAULTS.items():
        assert quadgait_env.spec.DEFAULTS[name] == value, name
    assert _episode_hash() == MAIN_HASH
    assert _episode_hash(**NEW_DEFAULTS) == MAIN_HASH


PERTURBED = {
    "terrain": "rough",
    "terrain_rms": 0.02,
    "terrain_seed": 2,
    "friction_cone": True,
    "push_force": 150.0,
    "push_interval": (0.2, 0.5),
    "randomize_trunk_mass": (0.9, 1.1),
    "randomize_friction": (0.6, 1.0),  # above 1.0 needs a larger friction_epsilon
    "randomize_servo_gain": (0.9, 1.1),
    "randomize_contact_stiffness": (0.8, 1.2),
    "observation_noise": 0.01,
}


def _rollout(env, seed, steps=4):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(np.zeros(env.action_space.shape))
        assert env.observation_space.contains(obs)
        assert sum(v for k, v in info.items() if k.startswith("reward_")) == r
        out.append(obs)
        if term or trunc:
            break
    return np.array(out)


def test_perturbed_episodes_run_are_seeded_and_differ_from_the_plain_one():
    kw = {"decision_interval": 0.1, "episode_duration": 1.0}
    a = _rollout(gym.make("QuadTrot-v0", **kw, **PERTURBED), seed=5)
    b = _rollout(gym.make("QuadTrot-v0", **kw, **PERTURBED), seed=5)
    c = _rollout(gym.make("QuadTrot-v0", **kw, **PERTURBED), seed=6)
    plain = _rollout(gym.make("QuadTrot-v0", **kw), seed=5)
    assert a.tobytes() == b.tobytes()
    assert a.tobytes() != c.tobytes()
    assert a.shape == plain.shape and not np.array_equal(a, plain)
    assert np.all(np.isfinite(a))


@pytest.mark.parametrize(
    ("keyword", "value", "needle"),
    [
        ("terrain", "hills", "terrain"),
        ("terrain_rms", 0.5, "terrain_rms"),
        ("terrain_seed", 1.5, "terrain_seed"),
        ("push_force", -1.0, "push_force"),
        ("push_interval", (3.0, 1.0), "push_interval"),
        ("randomize_contact_stiffness", (1.0, 50.0), "randomize_"),
        ("randomize_trunk_mass", (0.05, 1.0), "randomize_trunk_mass"),
        ("randomize_friction", (1.0, 3.0), "randomize_friction"),
        ("observation_noise", 2.0, "observation_noise"),
    ],
)
def test_bad_perturbation_keywords_are_refused_with_the_bound(keyword, value, needle):
    with pytest.raises(ValueError, match=needle):
        gym.make("QuadTrot-v0", **{keyword: value})


def test_fall_height_counts_above_the_ground_under_the_trunk():
    # Descending steps from x = -5 m: the ground under the robot is 0.65 m below z = 0, so
    # a trunk at 0.5 m above it is at z < 0.25 m, which must not count as a fall.
    env = gym.make("QuadTrot-v0", terrain="steps", terrain_step_height=-0.05, terrain_start=-5.0)
    obs, _ = env.reset(seed=0)
    assert obs[10] < 0.0  # trunk centre height, world z
    _, _, terminated, _, info = env.step(np.zeros(env.action_space.shape))
    assert not terminated, info


def test_native_batch_with_perturbations_matches_the_sync_vector_env():
    kw = {"decision_interval": 0.1, "episode_duration": 0.5, **PERTURBED}
    native = gym.make_vec("QuadTrot-v0", num_envs=2, **kw)
    sync = gym.make_vec("QuadTrot-v0", num_envs=2, vectorization_mode="sync", **kw)
    np.testing.assert_array_equal(native.reset(seed=4)[0], sync.reset(seed=4)[0])
    rng = np.random.default_rng(0)
    for _ in range(6):
        a = rng.uniform(-1.0, 1.0, size=(2, 2))
        x, y = native.step(a), sync.step(a)
        for u, v in zip(x[:4], y[:4], strict=True):
            np.testing.assert_array_equal(u, v)
