"""Tests of the thesis binary GA (quadgait_env.ga; thesis §5.2-5.5, Table 5.1)."""

import json

import numpy as np
import pytest

from quadgait_env.ga import (
    THESIS_GENES,
    BinaryGA,
    GAConfig,
    decode,
    decode_integers,
    encode_integers,
    mutate_one_gene,
    run,
    single_point_crossover,
    step_size_constraint,
)

BITS = 5
LOW = np.array([g[1] for g in THESIS_GENES])
HIGH = np.array([g[2] for g in THESIS_GENES])
TARGET_K = np.array([11, 23])
TARGET = decode(encode_integers(TARGET_K, BITS), THESIS_GENES, BITS)
GRID_STEP_SQ = (1 / (2**BITS - 1)) ** 2  # bowl value of one grid step in one gene


def bowl(params):
    """Quadratic bowl in normalised units, minimum 0 exactly at grid point TARGET_K."""
    return (((params - TARGET) / (HIGH - LOW)) ** 2).sum(axis=1)


def history_dicts(history):
    return [record.to_dict() for record in history]


def drive(ga, fitness_fn, generations):
    for _ in range(generations):
        ga.tell(fitness_fn(ga.ask()))


def test_decode_range_ends_and_monotone():
    zeros = np.zeros(2 * BITS, dtype=np.uint8)
    ones = np.ones(2 * BITS, dtype=np.uint8)
    np.testing.assert_array_equal(decode(zeros, THESIS_GENES, BITS), LOW)
    np.testing.assert_array_equal(decode(ones, THESIS_GENES, BITS), HIGH)
    k = np.arange(2**BITS)
    values = decode(encode_integers(np.stack([k, k[::-1]], axis=1), BITS), THESIS_GENES, BITS)
    assert np.all(np.diff(values[:, 0]) > 0)
    assert np.all(np.diff(values[:, 1]) < 0)
    np.testing.assert_allclose(values[:, 0], LOW[0] + (HIGH[0] - LOW[0]) * k / 31)


def test_encoding_is_plain_binary_msb_first():
    bits = encode_integers(np.array([1, 16]), BITS)
    np.testing.assert_array_equal(bits, [0, 0, 0, 0, 1, 1, 0, 0, 0, 0])
    np.testing.assert_array_equal(decode_integers(bits, BITS), [1, 16])


def test_crossover_preserves_parent_bits():
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = rng.integers(0, 2, 10, dtype=np.uint8)
        b = rng.integers(0, 2, 10, dtype=np.uint8)
        c1, c2 = single_point_crossover(a, b, rng)
        assert np.all((c1 == a) | (c1 == b))
        assert np.all((c2 == a) | (c2 == b))
        np.testing.assert_array_equal(np.sort([c1, c2], axis=0), np.sort([a, b], axis=0))


def test_crossover_is_single_inner_cut():
    a = np.zeros(10, dtype=np.uint8)
    b = np.ones(10, dtype=np.uint8)
    rng = np.random.default_rng(0)
    cuts = set()
    for _ in range(500):
        c1, c2 = single_point_crossover(a, b, rng)
        cut = int(np.argmax(c1))
        np.testing.assert_array_equal(c1, np.r_[a[:cut], b[cut:]])
        np.testing.assert_array_equal(c2, np.r_[b[:cut], a[cut:]])
        cuts.add(cut)
    assert cuts == set(range(1, 10))


def test_mutation_changes_exactly_one_gene():
    rng = np.random.default_rng(5)
    for _ in range(500):
        chromosome = rng.integers(0, 2, 3 * BITS, dtype=np.uint8)
        mutant = mutate_one_gene(chromosome, BITS, rng)
        changed = np.any(chromosome.reshape(3, BITS) != mutant.reshape(3, BITS), axis=1)
        assert changed.sum() == 1


def test_elites_survive_unchanged():
    ga = BinaryGA(THESIS_GENES, seed=11)
    rng = np.random.default_rng(0)
    for _ in range(6):
        fitness = rng.random(20)
        best_two = ga.ask_bits()[np.argsort(fitness)[:2]]
        ga.tell(fitness)
        np.testing.assert_array_equal(ga.ask_bits()[:2], best_two)


def test_same_seed_same_run_different_seed_differs():
    first = run(bowl, THESIS_GENES, seed=7)
    again = run(bowl, THESIS_GENES, seed=7)
    other = run(bowl, THESIS_GENES, seed=8)
    assert history_dicts(first.history) == history_dicts(again.history)
    assert history_dicts(first.history) != history_dicts(other.history)


def test_finds_grid_optimum_of_quadratic_bowl():
    """Default 20 x 20 budget on a 1024-point grid.

    Measured over seeds 0..199: exact optimum in 54 %, within one grid step
    in both genes in 94.5 %; seeds 0..9 give 4 and 9 of 10.  The thesis
    scheme converges fast (about 72 distinct chromosomes among 400
    evaluations), so "exact in >= 8 of 10" would not be an honest criterion.
    """
    exact = near = 0
    for seed in range(10):
        result = run(bowl, THESIS_GENES, seed=seed)
        exact += result.best_fitness == 0.0
        near += result.best_fitness <= 2 * GRID_STEP_SQ + 1e-12
        mean = result.mean_fitness
        assert mean[-5:].mean() < 0.2 * mean[0]
        assert np.all(np.diff(result.best_fitness_per_generation) <= 0)
    assert exact >= 3
    assert near >= 8


def test_feasible_constraint_holds_in_every_generation():
    feasible = step_size_constraint(0.4)  # needs f >= 1.6 s^-1
    result = run(bowl, THESIS_GENES, seed=2, feasible=feasible)
    for record in result.history:
        assert all(feasible(params) for params in record.genes)
        assert np.all(0.4 / record.genes[:, 1] <= 0.25)
    assert sum(r.rejected for r in result.history) > 0


def test_fallback_keeps_every_generation_feasible():
    only = decode(encode_integers(np.array([3, 7]), BITS), THESIS_GENES, BITS)
    config = GAConfig(max_retries=2000)
    ga = BinaryGA(THESIS_GENES, config, seed=0, feasible=lambda p: bool(np.all(p == only)))
    drive(ga, bowl, 3)
    for record in ga.history:
        assert np.all(record.genes == only)
    assert ga.history[0].fallbacks > 0  # initial slots copied from the one found
    # Clones of one chromosome cross into clones; every mutant is infeasible.
    assert ga.history[1].fallbacks == 2
    assert ga.history[1].rejected == 2 * 2001


def test_crossover_fallback_copies_better_parent():
    a = np.zeros(2 * BITS, dtype=np.uint8)
    b = np.ones(2 * BITS, dtype=np.uint8)
    allowed = {(0, 0), (31, 31)}  # every inner cut of a x b is infeasible

    def feasible(params):
        k = np.rint((params - LOW) / (HIGH - LOW) * 31).astype(int)
        return tuple(k.tolist()) in allowed

    config = GAConfig(pairing="adjacent", max_retries=0)
    state = BinaryGA(THESIS_GENES, config, seed=0).state_dict()
    state["chromosomes"] = np.array([a, b] * 10).tolist()
    ga = BinaryGA.from_state_dict(state, feasible=feasible)
    ga.tell(np.arange(20.0))  # ranks alternate a, b, a, b, ...
    # Pairs by rank: (0,1) (2,3) (4,5) (6,7) are a x b, (8,0) is a x a,
    # (1,2) (3,4) (5,6) are b x a: 14 fallback children plus 2 failed mutants.
    assert all(feasible(p) for p in ga.ask())
    ga.tell(np.zeros(20))
    assert ga.history[1].fallbacks == 16
    assert ga.history[1].rejected == 16
    children = ga.history[1].chromosomes[4:]
    expected = [a] * 8 + [a, a] + [b] * 6  # better-ranked parent of each pair
    np.testing.assert_array_equal(children, expected)


def test_no_feasible_initial_individual_raises():
    with pytest.raises(RuntimeError, match="feasible"):
        BinaryGA(THESIS_GENES, GAConfig(max_retries=10), feasible=lambda p: False)


def test_step_size_constraint_matches_eq_5_1():
    feasible = step_size_constraint(0.6)
    assert feasible(np.array([0.05, 2.5]))  # l_s = 0.24 m
    assert not feasible(np.array([0.05, 2.0]))  # l_s = 0.30 m
    assert not step_size_constraint(0.0125)(np.array([0.05, 2.5]))  # 0.005 m


@pytest.mark.parametrize("pairing", ["random", "adjacent"])
@pytest.mark.parametrize("source", ["parents", "population", "children"])
def test_generation_layout_for_every_option(pairing, source):
    config = GAConfig(pairing=pairing, mutation_source=source)
    ga = BinaryGA(THESIS_GENES, config, seed=4)
    drive(ga, bowl, 5)
    assert ga.ask_bits().shape == (20, 10)
    assert ga.ask().shape == (20, 2)
    assert ga.history[-1].fallbacks == 0


def test_progress_bar_does_not_change_the_run():
    config = GAConfig(generations=3)
    quiet = run(bowl, THESIS_GENES, config, seed=3)
    shown = run(bowl, THESIS_GENES, config, seed=3, progress=True)
    assert history_dicts(quiet.history) == history_dicts(shown.history)
    assert shown.gene_names == ("step_height", "step_frequency")


def test_ask_is_idempotent_and_done_after_budget():
    ga = BinaryGA(THESIS_GENES, GAConfig(generations=2), seed=1)
    np.testing.assert_array_equal(ga.ask(), ga.ask())
    np.testing.assert_array_equal(ga.ask_bits(), ga.ask_bits())
    drive(ga, bowl, 2)
    assert ga.done()
    assert ga.generation == 2
    with pytest.raises(RuntimeError):
        ga.ask()


def test_state_dict_round_trip_resumes_identically():
    feasible = step_size_constraint(0.2)
    straight = BinaryGA(THESIS_GENES, seed=9, feasible=feasible)
    drive(straight, bowl, 20)

    first = BinaryGA(THESIS_GENES, seed=9, feasible=feasible)
    drive(first, bowl, 7)
    state = json.loads(json.dumps(first.state_dict()))
    resumed = BinaryGA.from_state_dict(state, feasible=feasible)
    assert resumed.generation == 7
    drive(resumed, bowl, 13)
    assert history_dicts(resumed.history) == history_dicts(straight.history)
    assert resumed.best()[1] == straight.best()[1]


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("population", 1),
        ("population", 2.5),
        ("generations", 0),
        ("bits", 0),
        ("bits", 40),
        ("crossover_fraction", 0.0),
        ("crossover_fraction", 0.05),
        ("mutation_fraction", -0.1),
        ("elite_fraction", 1.5),
        ("elite_fraction", float("nan")),
        ("pairing", "roulette"),
        ("mutation_source", "elites"),
        ("max_retries", -1),
        ("max_retries", True),
    ],
)
def test_bad_config_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        GAConfig(**{field: value})


def test_too_many_elites_and_mutants():
    with pytest.raises(ValueError, match="elite_fraction"):
        GAConfig(elite_fraction=0.6, mutation_fraction=0.5)


@pytest.mark.parametrize(
    "fitness",
    [
        np.zeros(19),
        np.zeros((20, 1)),
        np.r_[np.zeros(19), np.nan],
        np.r_[np.inf, np.zeros(19)],
    ],
)
def test_bad_fitness_names_the_parameter(fitness):
    ga = BinaryGA(THESIS_GENES, seed=0)
    with pytest.raises(ValueError, match="fitness"):
        ga.tell(fitness)
    assert ga.generation == 0


def test_bad_genes_name_the_parameter():
    with pytest.raises(ValueError, match="genes"):
        BinaryGA([("h", 0.1, 0.03)])
    with pytest.raises(ValueError, match="genes"):
        BinaryGA([("h", 0.0, 1.0), ("h", 0.0, 1.0)])
