"""The ZMP and support margin of ``simulate``'s rollouts: inside a wide polygon while standing
on four box feet, near the diagonal line in a point-toe trot's two-foot support (a segment has
no inside, so the margin is minus the distance to it, at most 0); the same measurement in both
envs' step info and episode summaries; the hybrid reference and its tunable parameters."""

import numpy as np
import pytest

import quadgait_env as qg


def test_standing_zmp_is_inside_the_four_soles():
    r = qg.simulate("trot", duration=1.0, step_height=0.0, step_size=0.0)
    assert r.zmp.shape == (len(r), 3) and r.support_margin.shape == (len(r),)
    # The four soles stand at the trunk's corners, (±0.6, ±0.3) m: the CoM, at the trunk's
    # centre, stays about 0.3 m inside the polygon they span.
    late = r.time > 0.5
    assert np.all(r.support_margin[late] > 0.25)
    assert np.allclose(r.zmp[late, :2], r.base_position[late, :2], atol=0.02)


def test_point_toe_trot_two_foot_support_has_no_inside():
    r = qg.simulate("trot", duration=4.0, foot="point")
    two = (r.foot_force[:, :, 2] > 1.0).sum(axis=1) == 2
    assert two.sum() > 50
    m = r.support_margin[two]
    assert np.all(m <= 0.0)
    # The diagonal pair's ZMP stays within centimetres of the line between the toes.
    assert np.median(m) > -0.02
    four = (r.foot_force[:, :, 2] > 1.0).sum(axis=1) == 4
    assert np.all(r.support_margin[four] > 0.0)


def test_the_hybrid_at_zero_gain_is_the_pure_cpg_bit_for_bit():
    a = qg.simulate("trot", duration=2.0)
    b = qg.simulate("trot", duration=2.0, reference="cpg_zmp", zmp_gain=0.0)
    assert a.joint_reference.tobytes() == b.joint_reference.tobytes()
    assert a.base_position.tobytes() == b.base_position.tobytes()


def test_the_hybrid_keeps_the_crawls_zmp_further_inside_its_triangles():
    """The crawl stands on three legs most of the cycle: its ZMP must lie inside a support
    triangle, which the pure CPG (no lateral sway) leaves close to the edge; the hybrid's
    LIPM sways the trunk over each triangle's centroid."""

    def late_margin(**kw):
        r = qg.simulate("walk", duration=12.0, **kw)
        return np.nanmin(r.support_margin[r.time > 5.0])

    pure, hybrid = late_margin(), late_margin(reference="cpg_zmp")
    assert hybrid > pure + 0.02, (pure, hybrid)


def test_bad_hybrid_keywords_are_refused_by_name():
    import pytest

    for kw, name in (({"reference": "zmp"}, "reference"), ({"zmp_gain": 3.0}, "zmp_gain")):
        with pytest.raises(ValueError, match=name):
            qg.simulate(
                "trot",
                duration=0.1,
                reference=kw.get("reference", "cpg_zmp"),
                **{k: v for k, v in kw.items() if k != "reference"},
            )


def test_both_envs_and_evaluate_take_the_hybrid_reference():
    import gymnasium as gym

    base, _ = qg.evaluate([[0.05, 1.6]], target_velocity=0.3, fitness="energy")
    zero, _ = qg.evaluate(
        [[0.05, 1.6]], target_velocity=0.3, fitness="energy", reference="cpg_zmp", zmp_gain=0.0
    )
    hybrid, _ = qg.evaluate(
        [[0.05, 1.6]], target_velocity=0.3, fitness="energy", reference="cpg_zmp"
    )
    assert base.tobytes() == zero.tobytes() and hybrid[0] != base[0]
    for env_id in ("QuadTrot-v0", "QuadCPG-v0"):
        runs = []
        for kw in ({}, {"reference": "cpg_zmp", "zmp_gain": 0.0}, {"reference": "cpg_zmp"}):
            env = gym.make(env_id, **kw)
            obs, _ = env.reset(seed=1)
            for _ in range(3):
                obs, *_ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
            runs.append(obs)
        assert runs[0].tobytes() == runs[1].tobytes() and not np.array_equal(runs[0], runs[2])


def _walk(env_id: str, steps: int, **kw):
    import gymnasium as gym

    env = gym.make(env_id, **kw)
    env.reset(seed=3)
    infos = []
    for _ in range(steps):
        _, _, term, trunc, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        infos.append(info)
        if term or trunc:
            break
    return infos


def test_every_step_reports_the_zmp_on_the_ground_inside_the_stance():
    """Each step's ZMP lies on the plane ground (z = 0) within the feet's reach of the trunk
    (hips at ±0.6 m, ±0.3 m; toes at most ~0.4 m further out), and its margin is at most the
    distance to the nearest edge of that region, ~0.45 m."""
    for env_id in ("QuadTrot-v0", "QuadCPG-v0"):
        infos = _walk(env_id, 10)
        for info in infos:
            assert info["zmp_z"] == 0.0
            assert abs(info["zmp_x"] - info["x_position"]) < 1.0
            assert abs(info["zmp_y"] - info["y_position"]) < 0.7
            assert -1.0 < info["support_margin"] < 0.45


def test_the_episode_margins_summarise_the_10_ms_samples():
    """The summary's minimum is at most every step's end-of-step margin (each step ends on a
    10 ms sample: 0.25 s decisions, 20 ms control steps) and below its mean, which is inside
    the stance region's bound; ``evaluate`` reports them deterministically."""
    infos = _walk("QuadTrot-v0", 30, episode_duration=7.5)
    last = infos[-1]
    margins = [i["support_margin"] for i in infos]
    assert last["min_support_margin"] <= min(margins)
    assert last["min_support_margin"] < last["mean_support_margin"] < 0.45
    cpg = _walk("QuadCPG-v0", 50, episode_duration=1.0)[-1]
    assert cpg["episode_min_support_margin"] < cpg["episode_mean_support_margin"]
    _, rows = qg.evaluate([[0.05, 1.6]], target_velocity=0.3, fitness="energy")
    _, again = qg.evaluate([[0.05, 1.6]], target_velocity=0.3, fitness="energy")
    assert rows[0]["min_support_margin"] == again[0]["min_support_margin"]
    assert rows[0]["min_support_margin"] <= rows[0]["mean_support_margin"]


def test_the_hybrids_parameters_are_action_params_of_the_tuners():
    """``zmp_gain`` and ``lipm_height`` tune through ``evaluate`` like any CPG parameter: an
    action gain of 0 gives the pure CPG's bits whatever the LIPM height, the keyword default
    matches the action at the same values, and the pure CPG refuses them by name."""
    names = ["step_height", "step_frequency", "zmp_gain", "lipm_height"]
    kw = dict(target_velocity=0.3, fitness="energy", seeds="common")
    pure, _ = qg.evaluate([[0.05, 1.6]], **kw)
    zero, _ = qg.evaluate(
        [[0.05, 1.6, 0.0, 0.4], [0.05, 1.6, 0.0, 0.7]],
        reference="cpg_zmp",
        action_params=names,
        **kw,
    )
    assert zero[0] == pure[0] and zero[1] == pure[0]
    tuned, _ = qg.evaluate([[0.05, 1.6, 0.5, 0.45]], reference="cpg_zmp", action_params=names, **kw)
    keyword, _ = qg.evaluate(
        [[0.05, 1.6]], reference="cpg_zmp", zmp_gain=0.5, lipm_height=0.45, **kw
    )
    assert tuned[0] == keyword[0] != pure[0]
    with pytest.raises(ValueError, match="action_params.*cpg_zmp"):
        qg.evaluate([[0.05, 1.6, 0.5]], action_params=names[:3], **kw)
