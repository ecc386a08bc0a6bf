"""The Python render paths draw the model's terrain (the Rust renderer's own tests check the
images in detail: rust/src/render/terrain_tests.rs)."""

import gymnasium as gym
import numpy as np
import pytest

import quadgait_env  # noqa: F401  (registers the environments)


@pytest.mark.parametrize("env_id", ["QuadTrot-v0", "QuadCPG-v0"])
def test_rgb_array_shows_the_terrain(env_id):
    frames = {}
    for name, kw in {
        "flat": {},
        "rough": {"terrain": "rough", "terrain_rms": 0.02},
        "slope": {"terrain": "slope", "terrain_angle": 0.1, "terrain_start": -1.0},
    }.items():
        env = gym.make(env_id, render_mode="rgb_array", render_size=(64, 48), **kw)
        env.reset(seed=0)
        frames[name] = env.render()
        again = env.render()
        env.close()
        assert frames[name].shape == (48, 64, 3) and frames[name].dtype == np.uint8
        np.testing.assert_array_equal(frames[name], again)

    # Relief shading (rust/src/render/terrain.rs) brightens ground facing its light by up to
    # ~10-30 %, beyond anything on the plane (whose brightest ground is a light checker cell):
    # a drawn terrain has ground pixels in the lower half brighter than every plane pixel there.
    def brightness(frame):
        return frame[24:].astype(int).sum(axis=2)

    brightest = brightness(frames["flat"]).max()
    for name in ("rough", "slope"):
        brighter = (brightness(frames[name]) > brightest + 9).mean()
        assert brighter > 0.05, (name, brighter)
