"""The pymoo adapter (quadgait_env.moo): same bits as evaluate, clear refusals, seeded runs."""

import numpy as np
import pytest

pytest.importorskip("pymoo")

from pymoo.algorithms.moo.nsga2 import NSGA2  # noqa: E402
from pymoo.optimize import minimize  # noqa: E402

from quadgait_env import evaluate  # noqa: E402
from quadgait_env.moo import GaitProblem, hypervolume, non_dominated  # noqa: E402
from quadgait_env.parallel import PopulationEvaluator  # noqa: E402

# Short episodes keep the tests fast; the adapter does not depend on the duration.
SHORT = {"episode_duration": 1.5, "virtual_aid": True}
X = np.array([[0.05, 1.2], [0.03, 2.5], [0.1, 0.8], [0.07, 1.9]])


def test_round_trip_gives_the_bits_of_evaluate():
    problem = GaitProblem(0.3, seed=4, constraints=("step_size", "speed", "no_fall"), **SHORT)
    out = problem.evaluate(X, return_as_dictionary=True)
    _, infos = evaluate(X, seed=[4] * len(X), target_velocity=0.3, **SHORT)
    expected = np.array([[i["fitness_balance"], i["fitness_energy"]] for i in infos])
    assert np.array_equal(out["F"], expected)
    # eq. 5.2 on eq. 5.1's step size v / f: 0.25 m at 1.2 Hz is 0.0 outside; 0.12 m inside.
    ls = 0.3 / X[:, 1]
    assert np.array_equal(out["G"][:, 0], np.maximum(ls - 0.25, 0.01 - ls))
    v_bar = np.array([i["mean_velocity"] for i in infos])
    assert np.array_equal(out["G"][:, 1], np.abs(v_bar - 0.3) / 0.3 - 0.1)
    assert problem.archive_info == infos


def test_per_row_seeds_and_a_population_evaluator_give_the_same_bits():
    per_row = GaitProblem(0.2, seed=3, seed_mode="per_row", **SHORT)
    f = per_row.evaluate(X, return_as_dictionary=True)["F"]
    _, infos = evaluate(X, seed=[3, 4, 5, 6], target_velocity=0.2, **SHORT)
    assert np.array_equal(f[:, 1], [i["fitness_energy"] for i in infos])
    batched = GaitProblem(0.2, seed=3, seed_mode="per_row", batch=PopulationEvaluator(), **SHORT)
    assert np.array_equal(batched.evaluate(X, return_as_dictionary=True)["F"], f)


@pytest.mark.parametrize(
    "bad, name",
    [([np.nan, 1.0], "step_height"), ([0.05, 2.6], "step_frequency"), ([0.0, 1.0], "step_height")],
)
def test_refuses_nan_and_out_of_range_decision_vectors(bad, name):
    problem = GaitProblem(0.3, **SHORT)
    with pytest.raises(ValueError, match=rf"\({name}\) = .* expected a finite number in \["):
        problem.evaluate(np.array([[0.05, 1.0], bad]))
    assert problem.archive_info == []  # nothing was simulated


def test_refuses_bad_arguments():
    with pytest.raises(ValueError, match="velocity"):
        GaitProblem(0.0)
    with pytest.raises(ValueError, match="objectives contains 'speed'"):
        GaitProblem(0.3, objectives=("speed",))
    with pytest.raises(ValueError, match="search box for step_frequency"):
        GaitProblem(0.3, xl=[0.03, 2.0], xu=[0.1, 1.0])
    with pytest.raises(ValueError, match="target_velocity is a GaitProblem argument"):
        GaitProblem(0.3, target_velocity=0.2)


def test_nsga2_runs_are_seeded_and_the_front_is_non_dominated():
    def run():
        problem = GaitProblem(
            0.3, seed=0, constraints=("step_size",), xl=[0.03, 1.2], xu=[0.1, 2.5], **SHORT
        )
        return minimize(problem, NSGA2(pop_size=6), ("n_gen", 2), seed=1)

    a, b = run(), run()
    assert np.array_equal(a.F, b.F) and np.array_equal(a.X, b.X)
    assert len(non_dominated(a.F)) == len(a.F)


def test_hypervolume_of_a_known_front():
    # (1, 2) and (2, 1) against (3, 3): two 2 x 1 boxes overlapping in a unit square.
    assert hypervolume(np.array([[1.0, 2.0], [2.0, 1.0]]), [3.0, 3.0]) == pytest.approx(3.0)
    # Points not better than the reference in every objective add nothing.
    assert hypervolume(np.array([[1.0, 2.0], [4.0, 0.5]]), [3.0, 3.0]) == pytest.approx(2.0)
    assert list(non_dominated(np.array([[1.0, 2.0], [2.0, 1.0], [2.0, 2.0]]))) == [0, 1]
