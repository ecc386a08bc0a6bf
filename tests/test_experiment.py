"""The experiment's open choices (quadgait_env.experiment): gene encodings decode onto their
grids, eq. 5.2 applies to the first generation only under ``intervals="initial"``, six-step
windows last 6/f, and the speed tolerance ranks feasible individuals first."""

import numpy as np
import pytest

from quadgait_env.experiment import SPEED_PENALTY, ExperimentOptions
from quadgait_env.ga import BinaryGA, GAConfig, decode, encode_integers
from quadgait_env.tuning import CachedEvaluator

K = np.arange(32)


def decoded(options: ExperimentOptions) -> np.ndarray:
    """Every code of the second gene (first gene at code 0), decoded."""
    chromosomes = encode_integers(np.column_stack([np.zeros(32, int), K]), 5)
    return decode(chromosomes, options.genes, 5)


@pytest.mark.parametrize(
    ("encoding", "low", "high"),
    [("frequency", 0.8, 2.5), ("period", 0.4, 1.25), ("step_size", 0.01, 0.25)],
)
def test_each_encoding_decodes_onto_its_5_bit_grid(encoding, low, high):
    options = ExperimentOptions(encoding=encoding)
    gene = decoded(options)[:, 1]
    # The grid low + (high - low) k / 31, with both ends exact (decode's convex form).
    t = K / 31
    np.testing.assert_array_equal(gene, (1 - t) * low + t * high)
    assert gene[0] == low and gene[-1] == high
    np.testing.assert_allclose(np.diff(gene), (high - low) / 31, rtol=1e-9)


def test_period_and_step_size_map_to_the_frequency_by_1_over_t_and_eq_5_1():
    v = 0.3
    period = ExperimentOptions(encoding="period")
    f = period.to_params(decoded(period), v)[:, 1]
    assert f[0] == 2.5 and f[-1] == 0.8  # 1/0.4 and 1/1.25, clipped onto the action bound
    np.testing.assert_allclose(f, 1 / (0.4 + 0.85 * K / 31), rtol=1e-15)
    size = ExperimentOptions(encoding="step_size")
    f = size.to_params(decoded(size), v)[:, 1]
    np.testing.assert_allclose(v / f, 0.01 + 0.24 * K / 31, rtol=1e-15)


def test_initial_intervals_let_offspring_leave_the_step_size_range():
    # At 0.6 m/s eq. 5.2's l_s <= 0.25 m allows only f >= 2.4 Hz. A fitness that rewards low
    # frequencies pulls offspring below it once the cap is lifted after generation 0.
    v = 0.6
    options = ExperimentOptions(intervals="initial")
    feasible, initial = options.feasibility(v)
    ga = BinaryGA(
        options.genes, GAConfig(generations=6), seed=3, feasible=feasible, initial_feasible=initial
    )
    sizes = []
    while not ga.done():
        params = ga.ask()
        sizes.append(v / params[:, 1])
        ga.tell(params[:, 1])
    assert np.all((sizes[0] >= 0.01) & (sizes[0] <= 0.25))
    assert np.max(np.concatenate(sizes[1:])) > 0.25
    # Under "always" every generation stays inside.
    always = ExperimentOptions(intervals="always")
    feasible, initial = always.feasibility(v)
    ga = BinaryGA(
        always.genes, GAConfig(generations=6), seed=3, feasible=feasible, initial_feasible=initial
    )
    while not ga.done():
        params = ga.ask()
        assert np.all(v / params[:, 1] <= 0.25 + 1e-12)
        ga.tell(params[:, 1])


def test_six_step_windows_last_six_periods():
    v = 0.3
    options = ExperimentOptions(window="six_steps")
    evaluator = CachedEvaluator(v, "energy", options=options)
    genes = np.array([[0.05, 2.5], [0.05, 1.25], [0.05, 1.7]])
    evaluator(genes)
    for h, f in genes:
        t = evaluator.info(np.array([h, f]))["simulated_time"]
        # One decision of round(6 / (f dt)) physics steps of dt = 1 ms; summing 1e-3 that
        # many times accumulates at most ~n ulp of rounding, far below dt / 2.
        assert abs(t - 6 / f) <= 0.5e-3 + 1e-9
    fixed = CachedEvaluator(v, "energy", options=ExperimentOptions(window="fixed"))
    fixed(genes)
    assert all(abs(fixed.info(g)["simulated_time"] - 7.5) < 1e-9 for g in genes)


def test_speed_tolerance_ranks_every_feasible_individual_first():
    options = ExperimentOptions(speed_tol=0.1)
    v = 0.2
    assert options.penalised(900.0, 0.21, v) == 900.0
    slow = options.penalised(1.0, 0.15, v)
    slower = options.penalised(1.0, 0.1, v)
    assert SPEED_PENALTY < slow < slower
    assert ExperimentOptions().penalised(1.0, 0.1, v) == 1.0  # off by default


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("encoding", "hz"),
        ("intervals", "never"),
        ("window", "ten"),
        ("fixed_window", 7.3),
        ("speed_tol", 0.0),
        ("speed_tol", float("nan")),
        ("episode_seed", -1),
    ],
)
def test_bad_option_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        ExperimentOptions(**{field: value})


def test_options_round_trip_and_presets():
    o = ExperimentOptions(encoding="period", speed_tol=0.1)
    assert ExperimentOptions.from_dict(o.to_dict()) == o
    assert ExperimentOptions.thesis_text() == ExperimentOptions()
    assert ExperimentOptions.legacy().intervals == "always"
    with pytest.raises(ValueError, match="unknown"):
        ExperimentOptions.from_dict({"encoding": "period", "bits": 6})


def test_physics_options_reach_the_env_and_change_the_episode():
    options = ExperimentOptions(cpg_coupling=2.0, window="fixed", fixed_window=1.0)
    assert options.episode_kwargs(1.6)["cpg_coupling"] == 2.0
    genes = np.array([[0.05, 1.6]])
    base = CachedEvaluator(0.3, "energy", options=options.with_(cpg_coupling=None))(genes)
    coupled = CachedEvaluator(0.3, "energy", options=options)(genes)
    assert base[0] != coupled[0]
    # The env validates the value and names the keyword.
    with pytest.raises(ValueError, match="servo_gain_scale"):
        CachedEvaluator(0.3, "energy", options=options.with_(servo_gain_scale=1e3))(genes)
