"""Terrain, friction cone and pushes through the Python ``Simulator`` (issue 11, item 1-2).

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
