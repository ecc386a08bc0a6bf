"""The gait study (training.gait_study): a tiny end-to-end run with resume, the ramp
scenario's schedule, and the same bits on the local and the Ray backend."""

import copy
import json

import numpy as np
import pytest

pytest.importorskip("pymoo")

from quadgait_env import _core  # noqa: E402
from quadgait_env.spec import ACTION_BOUNDS  # noqa: E402
from training.gait_study import transition as tr  # noqa: E402
from training.gait_study.__main__ import SETTINGS, run_study  # noqa: E402
from training.gait_study.common import Backend, ramp_summary  # noqa: E402
from training.gait_study.pareto import SPACES  # noqa: E402

# --quick's pieces, smaller still: one velocity, short episodes, tiny populations. The
# energetics budget (6 x 2 at 0.4 m/s) is one at which --quick finds feasible crawls and trots.
TINY = copy.deepcopy(SETTINGS["quick"])
TINY.update(
    pareto_velocities=[0.3],
    pareto={"pop": 4, "gens": 2, "samples": 4, "seed": 1},
    ga={"population": 4, "generations": 2},
    episode={"episode_duration": 7.5},
    energetics_speeds=[0.4],
    energetics={"popsize": 6, "gens": 2},
    energetics_seeds=[0],
    ramp={"v0": 0.05, "v1": 0.4, "hold0": 1.5, "ramp": 2.5, "hold1": 0.5},
    transition={"popsize": 4, "gens": 1},
    transition_seeds=[0],
    final_episode_seeds=[0],
)


def test_tiny_study_writes_every_output_and_resumes(tmp_path):
    r = run_study(tmp_path, TINY, Backend(), progress=False)
    for name in (
        "pareto.csv",
        "pareto_points.csv",
        "energetics.csv",
        "transition.csv",
        "fig_pareto_fronts.png",
        "fig_cot_vs_speed.png",
        "fig_transition.png",
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    text = (tmp_path / "findings.md").read_text()
    for section in ("## 1.", "## 2.", "## 3."):
        body = text.split(section)[1]
        # Each section states its criterion before its first table.
        assert body.index("**Criterion") < body.index("| ") or section == "## 2."
    assert "**Feasible** (criterion)" in text.split("## 2.")[1].split("|")[0]
    # The front is non-dominated and every point is within the thesis2d search box.
    front = r["fronts"][("thesis2d", 0.3)]
    f = np.asarray(front["front_f"])
    assert len(f) > 0
    # Brute force, independent of pymoo's sorting: no point weakly dominates another strictly.
    for i in range(len(f)):
        others = np.delete(f, i, axis=0)
        assert not np.any(np.all(others <= f[i], axis=1) & np.any(others < f[i], axis=1))
    x = np.asarray(front["front_x"])
    bounds = [ACTION_BOUNDS[n] for n in SPACES["thesis2d"]]
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    assert np.all((x >= lo) & (x <= hi))
    csv = (tmp_path / "transition.csv").read_bytes()
    # Resume: every part reused, same outputs.
    again = run_study(tmp_path, TINY, Backend(), progress=False)
    assert again["parts"]["computed"] == 0 and again["episodes"] == 0
    assert (tmp_path / "transition.csv").read_bytes() == csv
    # A part whose settings differ (or is damaged) is recomputed, with a note.
    part = tmp_path / "parts" / "transition_evolved.json"
    stored = json.loads(part.read_text())
    stored["key"]["seeds"] = [99]
    part.write_text(json.dumps(stored))
    (tmp_path / "parts" / "transition_abrupt_4s.json").write_text("{trunc")
    third = run_study(tmp_path, TINY, Backend(), progress=False)
    assert third["parts"]["computed"] == 2
    assert any(
        "transition_evolved.json" in n and "settings differ" in n for n in third["parts"]["notes"]
    )
    assert (tmp_path / "transition.csv").read_bytes() == csv


def _ramp() -> tr.Ramp:
    walk = [[0.03, 0.9, 0.1, 0.75, 0.5], [0.04, 1.2, 0.3, 0.7, 0.5]]
    trot = [[0.05, 1.6, 0.2, 0.5, 0.5], [0.06, 2.0, 0.25, 0.5, 0.48]]
    return tr.Ramp(
        0.1, 0.5, 1.0, 4.0, 1.0, {"walk": ([0.1, 0.5], walk), "trot": ([0.1, 0.5], trot)}
    )


def test_ramp_scenario_blends_the_schedules_across_the_switch():
    ramp = _ramp()
    z = {
        "switch_speed": 0.3,
        "switch_time": ramp.time_at(0.3),
        "switch_duration": 1.0,
        "shape": "linear",
        "switch_phase": None,
        "cadence_walk": 1.0,
        "cadence_trot": 1.25,
    }
    assert z["switch_time"] == pytest.approx(3.0)
    sc = ramp.scenario(z, 0, 0.1)
    changes = dict(sc["changes"])
    # Before the switch: the crawl schedule at the commanded speed (0.2 m/s at t = 2 s).
    before = changes[2.0]
    assert before["step_frequency"] == pytest.approx(np.interp(0.2, [0.1, 0.5], [0.9, 1.2]))
    # Halfway through the 1 s linear switch (t = 3.5 s, v = 0.35): the mean of both, the
    # trot's cadence scaled by 1.25 (frequency x 1.25, step size / 1.25).
    mid = changes[3.5]
    f_walk = np.interp(0.35, [0.1, 0.5], [0.9, 1.2])
    f_trot = 1.25 * np.interp(0.35, [0.1, 0.5], [1.6, 2.0])
    assert mid["step_frequency"] == pytest.approx(0.5 * (f_walk + f_trot))
    after = changes[5.0]
    assert after["step_size"] == pytest.approx(np.interp(0.5, [0.1, 0.5], [0.2, 0.25]) / 1.25)
    assert sc["switch_duration"] == 1.0 and sc["switch_to"] == "trot"
    assert ramp.commanded_distance() == pytest.approx(0.1 * 1 + 0.3 * 4 + 0.5 * 1)
    r = _core.simulate_batch([sc])[0]
    assert r.switch_start == pytest.approx(3.0) and not r.fell


def test_ray_backend_gives_the_local_bits():
    pytest.importorskip("ray")
    ramp = tr.Ramp(0.1, 0.5, 0.5, 1.5, 0.5, _ramp().schedules)  # 2.5 s
    zs = [ramp.abrupt(1.0), dict(ramp.abrupt(1.5), switch_duration=0.5, shape="smooth")]
    scenarios = [ramp.scenario(z, s, 0.1) for z, s in zip(zs, (0, 1), strict=True)]
    actions = np.array([[-0.5, 0.2], [0.3, 0.9], [0.0, 0.0]])
    kw = {"target_velocity": 0.3, "episode_duration": 1.0}
    local = Backend()
    remote = Backend("ray")
    try:
        a, ia = local.evaluate(actions, [0, 1, 2], **kw)
        b, ib = remote.evaluate(actions, [0, 1, 2], **kw)
        assert np.array_equal(a, b) and ia == ib
        assert local.simulate(scenarios) == remote.simulate(scenarios)
        single = [ramp_summary(_core.simulate(**sc)) for sc in scenarios]
        assert local.simulate(scenarios) == single
    finally:
        import ray

        ray.shutdown()
