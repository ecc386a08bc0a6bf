"""The CPG-with-reflexes policy (quadgait_env.reflex): shapes, refusals, the documented sign
of every reflex, and the sign conventions it relies on checked in the real QuadCPG-v0."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import quadgait_env  # noqa: F401
from quadgait_env import reflex
from quadgait_env.envs.quadcpg import open_loop_action

KW = {"base_frequency": 1.65, "frequency_offset": 0.85, "residual_toe": 0.05}
GAIT = {"frequency": 2.5, "step_length": 0.12, "step_height": 0.04}
FL, FR, HL, HR = range(4)


def _env(**kw):
    return gym.make("QuadCPG-v0", command_velocity=0.3, command_yaw_rate=0.0, **{**KW, **kw})


@pytest.fixture(scope="module")
def amap():
    env = _env()
    yield reflex.ActionMap.from_config(env.unwrapped.config)
    env.close()


#: The observation layout with the residual on (previous_action has 24 entries).
OBSERVATION_LAYOUT = _env().unwrapped.observation_layout


def _slices():
    out, start = {}, 0
    for name, size in OBSERVATION_LAYOUT:
        out[name] = slice(start, start + size)
        start += size
    return out, start


def _obs(n=1, **blocks):
    """Observations (n, d): zeros, cpg phase θ = 3π/2 (stance), with the given blocks."""
    sl, d = _slices()
    o = np.zeros((n, d))
    o[:, sl["cpg_phase_sin"]] = -1.0
    o[:, sl["cpg_phase_cos"]] = 0.0
    for name, value in blocks.items():
        o[:, sl[name]] = value
    return o


def _policy(amap, n=1, **gains):
    params = {**reflex.open_loop(**GAIT), **gains}
    return reflex.ReflexPolicy(params, amap, OBSERVATION_LAYOUT, n)


def test_unit_map_round_trips_and_refuses_bad_parameters():
    x = np.linspace(-1, 1, len(reflex.PARAMETERS))
    assert np.allclose(reflex.to_unit(reflex.from_unit(x)), x)
    with pytest.raises(ValueError, match="roll_to_stance = -0.1 is invalid"):
        reflex.check_parameters({**reflex.open_loop(**GAIT), "roll_to_stance": -0.1})
    with pytest.raises(ValueError, match="frequency = nan"):
        reflex.check_parameters({**reflex.open_loop(**GAIT), "frequency": math.nan})
    with pytest.raises(ValueError, match="missing"):
        reflex.check_parameters({"frequency": 2.0})
    with pytest.raises(ValueError, match="finite"):
        reflex.from_unit(np.full(len(reflex.PARAMETERS), np.nan))


def test_shapes_bounds_and_refusals(amap):
    n = 5
    half = {p.name: 0.5 * p.high for p in reflex.PARAMETERS if p.name in reflex.GAIN_NAMES}
    pol = _policy(amap, n, **half)
    rng = np.random.default_rng(0)
    obs = _obs(n) + rng.normal(0, 0.3, _obs(n).shape)
    a = pol(obs)
    assert a.shape == (n, 24) and np.all(np.abs(a) <= 1.0)
    with pytest.raises(ValueError, match="shape"):
        pol(obs[:, :-1])
    with pytest.raises(ValueError, match="shape"):
        pol(obs[:2])
    bad = obs.copy()
    bad[3, 5] = np.nan
    stumble = pol.stumble.copy()
    with pytest.raises(ValueError, match="NaN"):
        pol(bad)
    assert np.array_equal(pol.stumble, stumble)  # a refused call changes no state
    with pytest.raises(ValueError, match="residual_toe"):
        reflex.ActionMap.from_config(_env(residual_toe=0.0).unwrapped.config)
    with pytest.raises(ValueError, match="frequency_offset"):
        reflex.ActionMap.from_config(_env(frequency_offset=0.0).unwrapped.config)


def test_zero_gains_reproduce_the_open_loop_action(amap):
    """With every gain 0 the policy is the env's open-loop gait (``open_loop_action``),
    residual 0, whatever the trunk does."""
    pol = _policy(amap, 3)
    obs = _obs(3, roll_pitch=[0.2, -0.1], base_angular_velocity=[1.0, -2.0, 0.5])
    want = open_loop_action(GAIT["frequency"], GAIT["step_length"], GAIT["step_height"], **KW)
    a = pol(obs)
    assert np.allclose(a[:, :12], np.asarray(want)[:12], atol=1e-12)
    assert np.allclose(a[:, 12:], 0.0)


def test_vestibular_reflex_extends_the_low_side(amap):
    k = 1.0
    m = _policy(amap, roll_to_stance=k, pitch_to_stance=k).modulation(_obs(roll_pitch=[0.05, 0.0]))
    z = m["toe"][0, :, 2]
    # roll > 0 lowers the right side: right legs extend (toe down), left legs retract, each by
    # k * hip_y * roll.
    assert np.allclose(z, [0.015, -0.015, 0.015, -0.015])
    m = _policy(amap, pitch_to_stance=k).modulation(_obs(roll_pitch=[0.0, 0.05]))
    # pitch > 0 lowers the nose: front legs extend by k * hip_x * pitch, hind legs retract.
    assert np.allclose(m["toe"][0, :, 2], [-0.03, -0.03, 0.03, 0.03])


def test_tilt_and_rate_raise_the_step_height(amap):
    pol = _policy(amap, 4, tilt_to_step_height=0.2, rate_to_step_height=0.02)
    obs = _obs(4)
    obs[1, _slices()[0]["roll_pitch"]] = [0.1, 0.0]
    obs[2, _slices()[0]["roll_pitch"]] = [0.0, -0.1]
    obs[3, _slices()[0]["base_angular_velocity"]] = [0.0, -0.5, 3.0]  # yaw rate is ignored
    h = pol.modulation(obs)["step_height"][:, 0]
    assert np.allclose(h, [0.04, 0.06, 0.06, 0.05])


def test_roll_steps_sideways_and_pitch_lengthens_the_stride(amap):
    pol = _policy(amap, roll_to_lateral=0.2, roll_rate_to_lateral=0.01)
    y = pol.modulation(_obs(roll_pitch=[0.1, 0.0], base_angular_velocity=[1.0, 0, 0]))["toe"]
    assert np.allclose(y[0, :, 1], -(0.2 * 0.1 + 0.01 * 1.0))  # falling right: step right
    pol = _policy(amap, pitch_to_step_length=0.4, pitch_rate_to_step_length=0.02)
    b = pol.modulation(_obs(roll_pitch=[0.0, 0.05], base_angular_velocity=[0, 1.0, 0]))
    assert np.allclose(b["step_length"], 0.12 + 0.4 * 0.05 + 0.02 * 1.0)


def _phase_obs(theta, contact):
    return _obs(cpg_phase_sin=np.sin(theta), cpg_phase_cos=np.cos(theta), foot_contact=contact)


def test_stumble_correction_lifts_only_a_leg_touching_down_in_mid_swing(amap):
    pol = _policy(amap, stumble_step_height=0.03, stumble_lift=0.02)
    mid_swing, stance = 0.5 * math.pi, 1.5 * math.pi
    theta = np.array([mid_swing, mid_swing, stance, stance])
    # FL touches down in mid-swing (a stumble); FR swings free; HL, HR stand (normal).
    m = pol.modulation(_phase_obs(theta, [1, 0, 1, 1]))
    assert np.allclose(m["step_height"][0], [0.07, 0.04, 0.04, 0.04])
    assert np.allclose(m["toe"][0, :, 2], [0.02, 0, 0, 0])
    # The trace decays with STUMBLE_TIME; the lift acts only in swing.
    decay = math.exp(-1.0 / (amap.control_frequency * reflex.STUMBLE_TIME))
    m = pol.modulation(_phase_obs(np.full(4, stance), [1, 1, 1, 1]))
    assert math.isclose(m["step_height"][0, FL], 0.04 + 0.03 * decay)
    assert np.allclose(m["toe"][0, :, 2], 0.0)
    # Lift-off lag (contact at swing progress < 0.2) is no stumble.
    fresh = _policy(amap, stumble_step_height=0.03)
    m = fresh.modulation(_phase_obs(np.full(4, 0.1 * math.pi), [1, 1, 1, 1]))
    assert np.allclose(m["step_height"], 0.04)
    pol.reset()
    assert np.all(pol.stumble == 0.0)


def _hold(env, action, seconds):
    obs = None
    for _ in range(int(seconds * env.unwrapped.config["control_frequency"])):
        obs, *_ = env.step(action)
    return obs


def test_toe_offset_signs_in_the_simulator():
    """The frames the vestibular reflex assumes, in QuadCPG-v0 itself: standing (stride and
    step height 0), raising the left toes by r and lowering the right ones tilts the trunk to
    the left (roll < 0) by atan(2 r / 0.6); raising the front toes lowers the nose (pitch > 0)
    by atan(2 r / 1.2). Tolerance 10 %: the feet's penalty-contact sink (~0.6 mm under a
    quarter of the weight) and the servos' static deflection change with the shifted load by
    under 1 mm between legs, i.e. under 0.0017 rad over the 1.2 m lever, 5 % of the 0.033 rad
    pitch (3 % of the roll), doubled for margin."""
    r = 0.02
    sl, _ = _slices()
    for axis, lean, lever, index in ((1, [1, -1, 1, -1], 0.6, 0), (2, [1, 1, -1, -1], 1.2, 1)):
        env = _env(virtual_aid=False, reset_noise=0.0)
        env.reset(seed=0)
        stand = np.asarray(open_loop_action(1.65, 0.0, 0.0, **KW), dtype=np.float64)
        _hold(env, stand, 1.0)
        a = stand.copy()
        a[12 + 2 :: 3] = np.array(lean) * r / KW["residual_toe"]
        obs = _hold(env, a, 1.0)
        angle = obs[sl["roll_pitch"]][index]
        want = math.atan(2 * r / lever) * (-1 if axis == 1 else 1)
        assert abs(angle - want) < 0.1 * abs(want), (axis, angle, want)
        env.close()


def test_swing_phase_reading_matches_the_feet_in_the_simulator(amap):
    """The policy's swing test (θ mod 2π < 2π(1 − β)) read from the real observation: walking
    the base gait on flat ground, feet in mid-swing are mostly in the air and feet in
    mid-stance on the ground, so the stumble detector stays quiet on flat ground."""
    env = _env(virtual_aid=False)
    obs, _ = env.reset(seed=1)
    pol = _policy(amap)
    sl, _ = _slices()
    swing_contact, stance_contact = [], []
    for t in range(150):
        obs, _, term, trunc, _ = env.step(pol(obs[None])[0])
        if t < 50:
            continue  # past the start-up transient
        p = np.mod(np.arctan2(obs[sl["cpg_phase_sin"]], obs[sl["cpg_phase_cos"]]), 2 * np.pi)
        c = obs[sl["foot_contact"]]
        swing_contact += list(c[(p > 0.3 * np.pi) & (p < 0.7 * np.pi)])
        stance_contact += list(c[(p > 1.3 * np.pi) & (p < 1.7 * np.pi)])
        assert not (term or trunc)
    assert np.mean(swing_contact) < 0.2 and np.mean(stance_contact) > 0.8
    env.close()
