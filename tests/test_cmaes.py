"""CMA-ES wrapper (``quadgait_env.cmaes``): bounds, seeding, budget, validation."""

import numpy as np
import pytest

pytest.importorskip("cma")

from quadgait_env import cmaes  # noqa: E402


def sphere(x):
    """Minimum outside the box (at 2), so the optimiser presses against the bounds."""
    return np.sum((np.asarray(x) - 2.0) ** 2, axis=1)


def test_every_asked_point_is_within_bounds():
    low, high = np.array([-1.0, -0.2, 0.1]), np.array([1.0, 0.3, 0.2])
    es = cmaes.CMAES(3, seed=4, low=low, high=high, sigma0=1.0)
    for _ in range(30):
        x = es.ask()
        assert x.shape == (es.population_size, 3)
        assert np.all(x >= low) and np.all(x <= high)
        es.tell(sphere(x))
    best, f = es.best()
    assert np.all(best >= low) and np.all(best <= high)
    np.testing.assert_allclose(best, high, atol=0.05)  # the box corner nearest to 2


def history(seed):
    es = cmaes.run(sphere, 2, budget_episodes=60, seed=seed)
    return np.concatenate([r.actions for r in es.history])


def test_same_seed_same_history_different_seed_different():
    a, b, c = history(3), history(3), history(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_run_does_not_depend_on_numpy_global_generator():
    """Other code drawing from NumPy's global generator between generations changes nothing."""
    es = cmaes.run(
        sphere,
        2,
        budget_episodes=60,
        seed=3,
        callback=lambda _: np.random.standard_normal(7),  # noqa: NPY002 - the point of the test
    )
    np.testing.assert_array_equal(np.concatenate([r.actions for r in es.history]), history(3))


def test_budget_is_respected():
    es = cmaes.run(sphere, 2, budget_episodes=40, seed=0)
    assert es.population_size == 6
    assert es.evaluations == 36 and len(es.history) == 6


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"dim": 1}, "dim"),
        ({"dim": 2, "seed": -1}, "seed"),
        ({"dim": 2, "low": 0.5, "high": 0.2}, "low"),
        ({"dim": 2, "low": -2.0}, "low"),
        ({"dim": 2, "sigma0": 0.0}, "sigma0"),
        ({"dim": 2, "popsize": 1}, "popsize"),
    ],
)
def test_invalid_arguments_name_the_parameter(kwargs, word):
    with pytest.raises(ValueError, match=word):
        cmaes.CMAES(**kwargs)


def test_tell_validates_fitness():
    es = cmaes.CMAES(2, seed=0)
    x = es.ask()
    with pytest.raises(ValueError, match="fitness"):
        es.tell(np.full(len(x), np.nan))
