"""The rough-ground options of ``QuadCPG-v0``: the height scan reads the terrain at the
documented points, the privileged vector never reaches the policy's observation, the
curriculum level moves by its rule, and ``reset(options=...)`` sets the command with the bits
of a fixed-command env and refuses what it does not take."""

import pickle

import gymnasium as gym
import numpy as np
import pytest

import quadgait_env as qg

#: The trot of §4.2 walks (about 0.37 m/s); a stride and lift of 0 stands still.
WALK = np.array([0.4] * 4 + [0.0] * 8)
STAND = np.array([0.0] * 4 + [-1.0] * 8)


def yaw_of(q):
    x, y, z, w = q[3:7]
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def expected_scan(q, nx, ny, spacing, ground):
    """Trunk height minus terrain height at the grid's points, computed from the trunk pose."""
    yaw = yaw_of(q)
    u = (np.arange(nx) - (nx - 1) / 2) * spacing
    w = (np.arange(ny) - (ny - 1) / 2) * spacing
    uu, ww = np.meshgrid(u, w)  # row j (across), column i (along): index j * nx + i
    px = q[0] + np.cos(yaw) * uu - np.sin(yaw) * ww
    py = q[1] + np.sin(yaw) * uu + np.cos(yaw) * ww
    return np.array([q[2] - ground(x, y) for x, y in zip(px.ravel(), py.ravel(), strict=True)])


@pytest.mark.parametrize(
    "terrain",
    [
        {"kind": "slope", "angle": 0.15, "start": 0.3},
        {"kind": "steps", "height": 0.04, "run": 0.3, "start": 0.2},
    ],
)
def test_the_height_scan_is_the_terrain_at_the_documented_points(terrain):
    kind = terrain["kind"]
    keywords = {"terrain": kind, "terrain_start": terrain["start"]}
    if kind == "slope":
        keywords["terrain_angle"] = terrain["angle"]
    else:
        keywords |= {"terrain_step_height": terrain["height"], "terrain_step_run": terrain["run"]}
    nx, ny, spacing = 5, 3, 0.3
    env = gym.make(
        "QuadCPG-v0",
        height_scan=True,
        height_scan_nx=nx,
        height_scan_ny=ny,
        height_scan_spacing=spacing,
        **keywords,
    )
    layout = env.unwrapped.observation_layout
    assert layout[-1] == ("height_scan", nx * ny)
    assert env.observation_space.shape == (67 + nx * ny,)
    ground = qg.Simulator(terrain=terrain).ground_height
    obs, _ = env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(30):
        q = env.unwrapped._core.qv()[0]
        scan = obs[-nx * ny :]
        np.testing.assert_allclose(scan, expected_scan(q, nx, ny, spacing, ground), atol=1e-9)
        obs = env.step(WALK + rng.uniform(-0.3, 0.3, 12))[0]
    # The ground under the scan is not level: the test sees the terrain, not a constant.
    assert np.ptp(scan) > 0.02


def test_the_privileged_vector_never_reaches_the_observation():
    keywords = {"randomize_trunk_mass": (0.8, 0.9), "command_velocity": (0.2, 0.4)}
    plain = gym.make("QuadCPG-v0", **keywords)
    critic = gym.make("QuadCPG-v0", privileged_obs=True, **keywords)
    heavy = gym.make(
        "QuadCPG-v0", privileged_obs=True, **(keywords | {"randomize_trunk_mass": (1.1, 1.2)})
    )
    u = critic.unwrapped
    names = [name for name, _ in u.observation_layout]
    assert names == [name for name, _ in plain.unwrapped.observation_layout]
    assert critic.observation_space.shape == (sum(n for _, n in u.observation_layout),) == (67,)
    assert [name for name, _ in u.privileged_layout] == [
        "base_linear_velocity",
        "trunk_height",
        "foot_vertical_force",
        "height_scan",
        "model_parameters",
    ]
    assert u.privileged_space.shape == (3 + 1 + 4 + 77 + 4,)
    (o0, _), (o1, i1), (o2, i2) = (e.reset(seed=5) for e in (plain, critic, heavy))
    assert "privileged" not in plain.reset(seed=5)[1]
    # A heavier trunk: the privileged vector says so at once, the first observation (before
    # the mass has acted) is the same bits, and the privileged option leaves the bits alone.
    assert o0.tobytes() == o1.tobytes() == o2.tobytes()
    mass1, mass2 = i1["privileged"][-4], i2["privileged"][-4]
    assert 40 <= mass1 <= 45 and 55 <= mass2 <= 60
    assert u.privileged_space.contains(i1["privileged"])
    # Standing on four feet: the vertical forces carry the robot's weight (50 kg of legs and
    # the randomised trunk; the penalty contact settles within 20 %).
    weight = (50 + mass1) * 9.81
    assert abs(i1["privileged"][4:8].sum() - weight) < 0.2 * weight
    rng = np.random.default_rng(1)
    for _ in range(10):
        a = rng.uniform(-1, 1, 12)
        (p0, *_), (p1, _, _, _, info) = plain.step(a), critic.step(a)
        assert p0.tobytes() == p1.tobytes() and p1.shape == (67,)
        assert u.privileged_space.contains(info["privileged"])


def test_the_batch_gives_the_single_envs_privileged_vectors_bit_for_bit():
    keywords = {"privileged_obs": True, "terrain": "rough", "randomize_friction": (0.6, 1.0)}
    vec = gym.make_vec(
        "QuadCPG-v0", num_envs=3, vectorization_mode="vector_entry_point", **keywords
    )
    singles = [gym.make("QuadCPG-v0", **keywords) for _ in range(3)]
    obs, infos = vec.reset(seed=7)
    assert infos["privileged"].shape == (3, vec.single_privileged_space.shape[0])
    for i, env in enumerate(singles):
        o, info = env.reset(seed=7 + i)
        assert o.tobytes() == obs[i].tobytes()
        assert info["privileged"].tobytes() == infos["privileged"][i].tobytes()
    rng = np.random.default_rng(2)
    for _ in range(5):
        a = rng.uniform(-1, 1, (3, 12))
        obs, *_, infos = vec.step(a)
        for i, env in enumerate(singles):
            o, *_, info = env.step(a[i])
            assert o.tobytes() == obs[i].tobytes()
            assert info["privileged"].tobytes() == infos["privileged"][i].tobytes()
    with pytest.raises(ValueError, match="takes no reset options"):
        vec.reset(options={"command_velocity": 0.3})


def run(env, action, seed=None, options=None):
    """One episode of a constant action; returns the level it ran at."""
    env.reset(seed=seed, options=options)
    level = env.unwrapped.terrain_level
    while True:
        *_, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            return level


def test_the_terrain_level_rises_after_a_walk_and_falls_after_a_stand():
    levels = 4
    keywords = {
        "terrain": "rough",
        "terrain_rms": 0.01,
        "terrain_curriculum": True,
        "curriculum_levels": levels,
        "command_velocity": 0.2,
        "command_yaw_rate": 0.0,
        "episode_duration": 4.0,
    }
    env = gym.make("QuadCPG-v0", max_episode_steps=200, **keywords)
    # Commanded 0.8 m per episode: the trot walks more than 0.64 m, standing less than 0.4 m.
    assert run(env, WALK, seed=0) == 0
    assert run(env, WALK) == 1
    env.reset()
    assert env.unwrapped.terrain_level == 2
    # The robot starts on its level's band of ground (4 m wide, along y).
    y = env.unwrapped._core.qv()[0][1]
    assert abs(y - (2 - (levels - 1) / 2) * 4.0) < 0.05
    while not env.step(STAND)[3]:
        pass
    assert run(env, STAND) == 1
    assert run(env, STAND) == 0
    assert run(env, WALK, options={"terrain_level": 3}) == 3
    assert run(env, WALK) == 3  # clamped at the top
    # A seeded reset starts the curriculum afresh: the same seed, the same bits.
    first = env.reset(seed=0)[0]
    assert env.unwrapped.terrain_level == 0
    assert first.tobytes() == gym.make("QuadCPG-v0", **keywords).reset(seed=0)[0].tobytes()


def test_the_level_is_replayed_from_the_record():
    env = gym.make(
        "QuadCPG-v0",
        terrain="steps",
        terrain_curriculum=True,
        command_curriculum=True,
        curriculum_levels=3,
    )
    env.reset(seed=3, options={"terrain_level": 2, "command_yaw_rate": 0.1})
    assert 0.1 <= env.unwrapped.config["command_velocity"][0]
    for _ in range(5):
        env.step(WALK)
    twin = pickle.loads(pickle.dumps(env))
    assert twin.unwrapped.terrain_level == 2
    for _ in range(5):
        a, b = env.step(WALK), twin.step(WALK)
        assert a[0].tobytes() == b[0].tobytes() and a[1] == b[1]
    # At level 0 the command curriculum draws from command_curriculum_start.
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        assert 0.2 <= obs[0] <= 0.3


@pytest.mark.parametrize(
    "env_id, option, value, fixed",
    [
        ("QuadCPG-v0", "command_velocity", 0.33, {"command_velocity": 0.33}),
        ("QuadCPG-v0", "command_yaw_rate", -0.1, {"command_yaw_rate": -0.1}),
        ("QuadTrot-v0", "target_velocity", 0.25, {"target_velocity": 0.25}),
    ],
)
def test_a_reset_option_gives_the_bits_of_a_fixed_command_env(env_id, option, value, fixed):
    ranged = {"QuadTrot-v0": {"target_velocity": (0.1, 0.4)}}.get(env_id, {})
    a = gym.make(env_id, observation_noise=0.01, **ranged)
    b = gym.make(env_id, observation_noise=0.01, **(ranged | fixed))
    oa, ia = a.reset(seed=4, options={option: value})
    ob, ib = b.reset(seed=4)
    assert oa.tobytes() == ob.tobytes() and ia == ib
    rng = np.random.default_rng(3)
    for _ in range(4):
        act = rng.uniform(-1, 1, a.action_space.shape)
        sa, sb = a.step(act), b.step(act)
        assert sa[0].tobytes() == sb[0].tobytes() and sa[1:4] == sb[1:4]
    # The option lasts one episode; a pickled copy keeps it.
    twin = pickle.loads(pickle.dumps(a))
    act = rng.uniform(-1, 1, a.action_space.shape)
    assert a.step(act)[0].tobytes() == twin.step(act)[0].tobytes()


def test_reset_options_are_refused_by_name_with_their_range():
    env = gym.make("QuadCPG-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="command_velocity, command_yaw_rate, terrain_level"):
        env.reset(options={"terrain": "slope"})
    with pytest.raises(ValueError, match=r"command_velocity.*\[0, 1\] m/s"):
        env.reset(options={"command_velocity": 1.5})
    with pytest.raises(ValueError, match="terrain_curriculum"):
        env.reset(options={"terrain_level": 1})
    with pytest.raises(ValueError, match="real number"):
        env.reset(options={"command_yaw_rate": True})
    with pytest.raises(ValueError, match="expected None or a dict"):
        env.reset(options=[("command_velocity", 0.3)])
    curriculum = gym.make("QuadCPG-v0", command_curriculum=True, curriculum_levels=5)
    with pytest.raises(ValueError, match=r"integer in \[0, 4\]"):
        curriculum.reset(options={"terrain_level": 1.5})
    with pytest.raises(ValueError, match=r"terrain_level.*\[0, 4\]"):
        curriculum.reset(options={"terrain_level": 5})
    assert curriculum.unwrapped.reset_options["terrain_level"] == (0.0, 4.0, "-")
    trot = gym.make("QuadTrot-v0")
    with pytest.raises(ValueError, match="target_velocity"):
        trot.reset(options={"command_velocity": 0.3})
    with pytest.raises(ValueError, match="terrain_curriculum"):
        gym.make("QuadCPG-v0", terrain_curriculum=True)
    with pytest.raises(ValueError, match="height_scan_nx"):
        gym.make("QuadCPG-v0", height_scan_nx=2.5)
