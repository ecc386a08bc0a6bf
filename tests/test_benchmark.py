"""Ray backend and the GA/CMA-ES/PPO benchmark (``training.benchmark``)."""

import csv
import json

import numpy as np
import pytest

from quadgait_env.parallel import PopulationEvaluator
from quadgait_env.spec import feasible_action_box
from training import benchmark as bm


def test_local_and_ray_backends_agree_bit_for_bit():
    ray = pytest.importorskip("ray")
    pytest.importorskip("cma")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = PopulationEvaluator("ray")
        local = PopulationEvaluator("local")
        assert remote.workers == 2
        x = np.random.default_rng(0).uniform(-1, 1, (5, 2))
        seeds = [0, 0, 3, 4, 0]
        fl, il = local(x, seeds, target_velocity=0.2, fitness="weighted")
        fr, ir = remote(x, seeds, target_velocity=0.2, fitness="weighted")
        np.testing.assert_array_equal(fl, fr)
        assert il == ir
        for method in ("ga", "cmaes"):
            run = getattr(bm, f"run_{method}")
            a = run("rich8d", "energy", 0.3, 1, 40, local, 7.5)
            b = run("rich8d", "energy", 0.3, 1, 40, remote, 7.5)
            assert a == b
    finally:
        ray.shutdown()


def test_feasible_box_is_the_ga_step_size_constraint():
    lo, hi = feasible_action_box(0.1, ("step_height", "step_frequency"))
    np.testing.assert_array_equal(lo, [-1, -1])  # f >= 0.1 / 0.25 = 0.4 Hz: no bound
    np.testing.assert_array_equal(hi, [1, 1])
    lo, hi = feasible_action_box(0.6, ("step_frequency", "step_size"))
    np.testing.assert_array_equal([lo, hi], [[-1, -1], [1, 1]])
    with pytest.raises(ValueError, match="velocity"):
        feasible_action_box(0.0, ("step_frequency",))


def test_ga_genes_cover_every_action_dimension():
    genes = bm.ga_genes("rich8d")
    assert len(genes) == 8 and genes[-1][0] == "phase_offsets_HR"
    assert genes[-1][1:] == pytest.approx((-np.pi, np.pi))


def test_quick_benchmark_runs_end_to_end_and_resumes(tmp_path):
    pytest.importorskip("cma")
    pytest.importorskip("stable_baselines3")
    args = ["--out", str(tmp_path), "--quick", "--no-progress"]
    assert bm.main(args) == 0
    rows = list(csv.DictReader((tmp_path / "benchmark.csv").read_text().splitlines()))
    assert {r["method"] for r in rows} == set(bm.METHODS)
    assert len(rows) == 2 * len(bm.METHODS)
    for r in rows:
        assert float(r["best_fitness"]) >= float(r["best_known"])
        assert float(r["budget_seconds"]) <= 40 * 7.5
        assert float(r["episodes_simulated"]) <= float(r["episodes_requested"])
    best = min(float(r["best_fitness"]) for r in rows)
    assert any(float(r["best_fitness"]) == best and r["seconds_to_5pct"] for r in rows)
    assert (tmp_path / "benchmark.md").read_text().startswith("# GA vs CMA-ES vs PPO")
    assert (tmp_path / "benchmark_energy.png").stat().st_size > 10_000
    assert len(list((tmp_path / "models").glob("*.zip"))) == 4

    runs = sorted((tmp_path / "runs").glob("*.json"))
    assert len(runs) == 8
    before = {p.name: json.loads(p.read_text()) for p in runs}
    mtimes = {p.name: p.stat().st_mtime_ns for p in runs[1:]}
    runs[0].unlink()
    assert bm.main(args) == 0
    for p in runs[1:]:
        assert p.stat().st_mtime_ns == mtimes[p.name]
    again = json.loads(runs[0].read_text())
    for key in ("best_fitness", "trace", "episodes_requested"):
        assert again.get(key) == before[runs[0].name].get(key)
    if "fitness_by_velocity" in again:
        assert again["fitness_by_velocity"] == before[runs[0].name]["fitness_by_velocity"]


def test_cached_evaluator_gives_the_same_bits_through_a_population_evaluator():
    from quadgait_env.tuning import CachedEvaluator

    params = np.array([[0.03, 2.5], [0.0658, 1.2], [0.1, 0.8]])
    direct = CachedEvaluator(0.2, "balance")(params)
    batched = CachedEvaluator(0.2, "balance", batch=PopulationEvaluator("local"))(params)
    np.testing.assert_array_equal(direct, batched)
