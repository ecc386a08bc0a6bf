"""``quadgait_env.simulate``: the closed loop CPG → IK → servos → dynamics of thesis Chapter 4,
through the Python API (the physics acceptance tests proper are in ``rust/tests/walk.rs``)."""

import math
import re
import threading
import time

import numpy as np
import pytest

from quadgait_env import Rollout, simulate, simulate_batch

#: Start of the steady-state window, s (the §4.5 hold releases at ≈ 2 s, the amplitudes
#: settle 1.33 s later).
STEADY_FROM = 5.0


def mean_speed(r: Rollout, start: float = STEADY_FROM) -> float:
    k = int(np.searchsorted(r.time, start))
    return float((r.base_position[-1, 0] - r.base_position[k, 0]) / (r.time[-1] - r.time[k]))


@pytest.mark.parametrize(
    ("gait", "height", "size", "frequency"),
    [("crawl", 0.025, 0.1, 0.96), ("trot", 0.05, 0.2, 1.6)],
)
def test_thesis_gaits_walk_20_s_without_the_aid(gait, height, size, frequency):
    r = simulate(gait)
    p = r.params
    assert (p["step_height"], p["step_size"], p["step_frequency"]) == (height, size, frequency)
    assert not p["virtual_aid"] and not r.fell and not r.diverged and r.fall_time is None
    assert len(r) == 2000 and r.time[-1] == pytest.approx(19.99)
    np.testing.assert_array_equal(r.aid_torque, 0.0)
    # Eq. 5.1, v = B f, within 25 % (measured: crawl 1.18, trot 1.17; see rust/tests/walk.rs).
    assert mean_speed(r) / (size * frequency) == pytest.approx(1.0, abs=0.25)


def test_crawl_to_trot_switch_locks_within_two_cycles():
    r = simulate("crawl", duration=8.0, switch_to="trot", switch_time=4.0, hold_until_locked=False)
    assert not r.fell and r.params["switch_to"] == "trot"
    k = int(np.searchsorted(r.time, 4.0 + 2.0 / 0.96))
    # Errors relative to FL against the pattern in force (trot after the switch); the lock
    # tolerance of the CPG is 0.1 rad.
    assert np.abs(r.phase_error[k]).max() < 0.1
    assert np.abs(r.phase_error[int(np.searchsorted(r.time, 4.05))]).max() > 1.0


def test_record_layout_and_time_axis():
    r = simulate("trot", duration=2.0, record_interval=0.02)
    n = len(r)
    assert n == 100
    np.testing.assert_allclose(r.time, 0.02 * np.arange(n), atol=1e-9)
    shapes = {
        "base_position": (n, 3),
        "roll_pitch_yaw": (n, 3),
        "base_velocity": (n, 3),
        "toe_target": (n, 4, 3),
        "toe_hip": (n, 4, 3),
        "toe_world": (n, 4, 3),
        "joint_angle": (n, 16),
        "joint_reference": (n, 16),
        "joint_torque": (n, 16),
        "joint_power": (n, 16),
        "foot_force": (n, 4, 3),
        "body_contact_force": (n, 3),
        "aid_torque": (n, 3),
        "phase": (n, 4),
        "phase_error": (n, 4),
        "in_swing": (n, 4),
        "clamped": (n, 4),
    }
    for name, shape in shapes.items():
        value = getattr(r, name)
        assert value.shape == shape, name
        assert value.dtype == (bool if name in ("in_swing", "clamped") else np.float64), name
    # Standing during the §4.5 hold (the trot network locks at ≈ 1.5 s): the feet alone carry the
    # 100 kg robot, and only vertically on average.
    hold = (r.time > 0.5) & (r.time < 1.0)
    assert not r.in_swing[hold].any()
    assert r.foot_force[hold, :, 2].sum(axis=1).mean() == pytest.approx(981.0, rel=0.01)
    np.testing.assert_array_equal(r.body_contact_force, 0.0)
    assert "Rollout(" in repr(r)


def test_seed_makes_runs_reproducible():
    a = simulate("trot", duration=1.0, seed=3)
    b = simulate("trot", duration=1.0, seed=3)
    c = simulate("trot", duration=1.0, seed=4)
    np.testing.assert_array_equal(a.joint_angle, b.joint_angle)
    assert not np.array_equal(a.joint_angle[0], c.joint_angle[0])
    nominal = simulate("trot", duration=0.01, reset_noise=0.0).joint_angle[0]
    assert 0.0 < np.abs(a.joint_angle[0] - nominal).max() <= 0.005


def test_virtual_aid_acts_only_when_asked():
    on = simulate("trot", duration=3.0, virtual_aid=True)
    off = simulate("trot", duration=3.0)
    assert np.abs(on.aid_torque).max() > 0.0
    np.testing.assert_array_equal(off.aid_torque, 0.0)


def test_a_fall_stops_the_run_and_is_reported():
    # A 0.02 rad tilt limit is exceeded within the first trot steps (RMS roll ≈ 0.015 rad).
    r = simulate("trot", max_tilt=0.02)
    assert r.fell and r.fall_time is not None and 2.0 < r.fall_time < 20.0
    assert r.time[-1] <= r.fall_time < r.time[-1] + 0.01 + 1e-9


def test_changes_modulate_frequency_and_amplitude():
    r = simulate("trot", duration=10.0, changes=[(5.0, {"step_height": 0.08})])
    z = r.toe_target[:, 0, 2]
    early, late = z[(r.time > 3.0) & (r.time < 5.0)], z[r.time > 8.0]
    assert np.ptp(early) == pytest.approx(0.05, abs=1e-3)
    assert np.ptp(late) == pytest.approx(0.08, abs=1e-3)
    assert r.params["changes"][0][1]["step_height"] == 0.08


def test_the_gil_is_released_while_simulating():
    ticks = 0
    stop = threading.Event()

    def count():
        nonlocal ticks
        while not stop.is_set():
            ticks += 1
            time.sleep(0.001)

    thread = threading.Thread(target=count)
    thread.start()
    try:
        start = time.perf_counter()
        simulate("trot", duration=60.0)
        elapsed = time.perf_counter() - start
    finally:
        stop.set()
        thread.join()
    # A thread sleeping 1 ms per tick gets at least a few ticks per 10 ms unless it is
    # starved of the GIL for the whole run.
    assert ticks > 10 * elapsed, (ticks, elapsed)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"gait": "gallop"}, "gait"),
        ({"switch_to": "canter"}, "switch_to"),
        ({"step_height": math.nan}, "step_height"),
        ({"step_size": 0.6}, "step_size"),
        ({"step_frequency": 0.0}, "step_frequency"),
        ({"duty_factor": 0.95}, "duty_factor"),
        ({"stance_height": 0.7}, "stance_height"),
        ({"foot_spread": -0.1}, "foot_spread"),
        ({"coupling": math.inf}, "coupling"),
        ({"amplitude_gain": -1.0}, "amplitude_gain"),
        ({"duration": math.nan}, "duration"),
        ({"duration": 1000.0}, "duration"),
        ({"switch_to": "trot", "switch_time": 30.0}, "switch_time"),
        ({"switch_time": 3.0}, "switch_time"),
        ({"seed": -1}, "seed"),
        ({"reset_noise": 0.5}, "reset_noise"),
        ({"record_interval": 0.0015}, "record_interval"),
        ({"record_interval": 0.0}, "record_interval"),
        ({"dt": math.nan}, "dt"),
        ({"max_tilt": 0.0}, "max_tilt"),
        ({"min_height": math.nan}, "min_height"),
        ({"changes": [(1.0, {"step_height": math.nan})]}, "changes[0].step_height"),
        ({"changes": [(3.0, {}), (2.0, {})]}, "changes[1].time"),
        ({"changes": [(1.0, {"speed": 1.0})]}, "changes[0]"),
        ({"changes": [1.0]}, "changes[0]"),
    ],
)
def test_invalid_arguments_raise_value_error_naming_them(kwargs, name):
    # The message starts with the parameter's name (and not a longer name it prefixes).
    with pytest.raises(ValueError, match=rf"^{re.escape(name)}(?![\w.\[])"):
        simulate(**kwargs)


def test_servo_and_friction_keywords_at_their_defaults_change_nothing():
    a = simulate("trot", duration=3.0)
    b = simulate("trot", duration=3.0, servo_gain_scale=1.0, friction_epsilon=0.1)
    assert a.params == b.params
    assert a.params["servo_gain_scale"] == 1.0 and a.params["friction_epsilon"] == 0.1
    for name in ("base_position", "joint_angle", "joint_torque", "toe_hip", "foot_force"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    # The batch reads the same keys: a stiffer run there is the stiffer run alone.
    stiff = {"gait": "trot", "duration": 3.0, "servo_gain_scale": 1.8, "friction_epsilon": 0.2}
    (c,) = simulate_batch([stiff])
    d = simulate(**stiff)
    assert c.params == d.params and c.params["friction_epsilon"] == 0.2
    np.testing.assert_array_equal(c.joint_angle, d.joint_angle)
    assert not np.array_equal(c.joint_angle, a.joint_angle)


def test_servo_gain_scale_beyond_the_stability_bound_is_refused_with_the_bound():
    # The 1 ms bound is ≈ 1.91 (rust/src/physics/stability.rs); the message gives it.
    with pytest.raises(ValueError, match=r"^servo_gain_scale = 50 .*at most 1\.91\d*e0"):
        simulate("trot", duration=0.1, servo_gain_scale=50)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"servo_gain_scale": 0.0}, "servo_gain_scale"),
        ({"servo_gain_scale": math.nan}, "servo_gain_scale"),
        ({"friction_epsilon": math.inf}, "friction_epsilon"),
        # Below 0.1 m/s · (μ / 0.8) · (dt / 1 ms), the bound the environment applies.
        ({"friction_epsilon": 0.05}, "friction_epsilon"),
    ],
)
def test_servo_and_friction_keywords_out_of_range_are_refused(kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name} = "):
        simulate("trot", duration=0.1, **kwargs)
    with pytest.raises(ValueError, match=rf"^scenarios\[0\]: {name} = "):
        simulate_batch([{"gait": "trot", "duration": 0.1, **kwargs}])


def test_stiffer_servos_reduce_the_toe_tracking_error():
    # A PD servo's tracking error under a load torque τ is τ / kp (plus a lag ∝ kd / kp), so
    # kp × 1.8 (kd × √1.8) must track the CPG's toe targets closer on the §4.2 trot.
    def error(scale: float) -> float:
        r = simulate("trot", servo_gain_scale=scale)
        k = r.time >= STEADY_FROM
        assert not r.fell and r.params["servo_gain_scale"] == scale
        return float(np.mean(np.linalg.norm(r.toe_target[k] - r.toe_hip[k], axis=-1)))

    assert error(1.8) < error(1.0)
