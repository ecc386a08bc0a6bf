"""Binary genetic algorithm for tuning the CPG trot-gait parameters.

This is the GA of the thesis, Chapter 5 (used unchanged in Chapters 6 and 7
with other fitness functions):

* **Chromosome** (§2.3, §5.2): a binary string made of one gene per tuned
  parameter, each gene ``bits`` bits long (thesis: two 5-bit genes, step
  height ``h_s`` in [0.03, 0.1] m and step frequency ``omega_s`` in
  [0.8, 2.5] s^-1, eq. 5.2; see :data:`THESIS_GENES`).  A gene holding the
  integer ``k`` (plain binary, most significant bit first) decodes to
  ``low + (high - low) * k / (2**bits - 1)``, so both range ends are
  reachable (:func:`decode`).
* **Selection** (§5.5, Table 5.1): the population (20) is ranked by fitness,
  which is *minimised* (§5.4.2).  The best 45 % (9) form the crossover
  parent pool, the best 10 % (2) are elites copied unchanged into the next
  generation, and 10 % (2) of the next generation are mutants.  The run
  lasts 20 generations ("number of maximum iterations").
* **Crossover** (§5.5.1): single-point crossover over the whole chromosome
  string; the cut lies strictly inside the string and the two tails are
  swapped, giving two children (:func:`single_point_crossover`).
* **Mutation** (§5.5.2): one randomly chosen gene is replaced by a different,
  uniformly drawn value of that gene, so exactly one gene changes and it
  really changes (:func:`mutate_one_gene`).
* **Constraints** (§2.3, §5.2): an optional ``feasible(params) -> bool``
  callable receives an individual's decoded physical values; offspring that
  violate it are discarded and regenerated.  The first generation is drawn
  uniformly over all chromosomes, subject to the same test.  In quadgait the
  constraint is the step size ``l_s = v / omega_s`` in [0.01, 0.25] m of
  eqs. 5.1/5.2 (:func:`step_size_constraint`).

The thesis leaves some details open; the choices made here are (all are
fields of :class:`GAConfig`):

* **Generation count** - ``generations`` counts *evaluated* generations,
  including the random initial one, so the default budget is 20 x 20 = 400
  fitness evaluations.
* **Counts from fractions** - ``round_half_up(fraction * population)``.
* **Next-generation layout** - elites (best first), then mutants, then
  crossover children until the population is full; with
  ``mutation_source="children"`` it is elites, then crossover children of
  which ``n_mutants`` randomly chosen distinct ones are mutated in place.
* **Pairing** (``pairing``) - ``"random"``: every pair is two distinct
  members of the parent pool drawn uniformly, independently per pair;
  ``"adjacent"``: by rank, 1st with 2nd, 3rd with 4th, ..., wrapping around
  the pool (with 9 parents the 5th pair is 9th with 1st).  When an odd
  number of children is needed, the last pair's second child is dropped.
* **Mutant source** (``mutation_source``) - ``"parents"``: distinct members
  of the crossover parent pool (the thesis: "mutation operators are used on
  randomly selected parents from the candidate pool", §5.5); ``"population"``:
  distinct members of the whole current generation (the other reading of
  "candidate pool"); ``"children"``: freshly made crossover children ("after
  the crossover process, mutation is applied to randomly chosen
  individuals", §5.5.2).  If more mutants are wanted than there are sources,
  sources are drawn with replacement.
* **Infeasible offspring** - each slot of a generation gets
  ``max_retries + 1`` candidates.  If all are infeasible the slot falls back
  to a copy of a feasible individual: the better-ranked parent of the last
  tried pair (crossover), the un-mutated source (mutation), or a randomly
  chosen already accepted individual (initial sampling; if there is none yet
  a ``RuntimeError`` is raised because no feasible individual is known).
  Discarded candidates and fallbacks are counted per generation in
  :class:`GenerationRecord` (``rejected``, ``fallbacks``).  Consequently every
  individual of every generation satisfies ``feasible``.
* **Fitness values** must be finite; NaN or infinity raises ``ValueError``
  (an evaluator should map a failed simulation to a large finite penalty).

Notes on the thesis tables: the step frequencies reported in Tables 5.2,
6.1 and 7.1 are not points of a 5-bit grid that is linear in frequency
(0.8 + 1.7 k / 31 s^-1) nor of one linear in period; most are reciprocals of
periods on a 0.05 s grid (1/1.15 = 0.8696, 1/1.1 = 0.9091, 1/0.95 = 1.0526,
...), and the step heights mostly lie on a 0.01 m grid.  This module
implements the encoding the text describes (§5.2), linear in the parameter.
With the Table 5.1 settings the population collapses quickly (about 70
distinct chromosomes among the 400 evaluations of a typical run), so an
evaluator with a deterministic simulation may cache repeated parameters.

All randomness comes from one ``numpy.random.default_rng(seed)`` generator,
so a seed fixes the whole run bit for bit, and :meth:`BinaryGA.state_dict`
captures the generator state so that an interrupted run can be resumed
exactly.
"""

from __future__ import annotations

import contextlib
import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "THESIS_GENES",
    "BinaryGA",
    "GAConfig",
    "GAResult",
    "GenerationRecord",
    "decode",
    "decode_integers",
    "encode_integers",
    "mutate_one_gene",
    "run",
    "single_point_crossover",
    "step_size_constraint",
]

#: Tuned parameters of the thesis (§5.1, eq. 5.2): step height in m and step
#: frequency in s^-1 (Hz), as ``(name, low, high)``.
THESIS_GENES: tuple[tuple[str, float, float], ...] = (
    ("step_height", 0.03, 0.1),
    ("step_frequency", 0.8, 2.5),
)

_PAIRINGS = ("random", "adjacent")
_MUTATION_SOURCES = ("parents", "population", "children")
_STATE_FORMAT = "quadgait.ga/1"


def _check_int(name: str, value: Any, low: int, high: int | None = None) -> None:
    """Raise ``ValueError`` unless ``value`` is an integer in [low, high]."""
    allowed = f"[{low}, {'inf' if high is None else high}]"
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Integral)
        or value < low
        or (high is not None and value > high)
    ):
        raise ValueError(f"{name} must be an integer in {allowed}; got {value!r}")


def _check_fraction(name: str, value: Any, *, allow_zero: bool) -> None:
    """Raise ``ValueError`` unless ``value`` is a real number in [0, 1] or (0, 1]."""
    allowed = "[0, 1]" if allow_zero else "(0, 1]"
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or value > 1
        or value < 0
        or (value == 0 and not allow_zero)
    ):
        raise ValueError(f"{name} must be a number in {allowed}; got {value!r}")


def _count(fraction: float, population: int) -> int:
    """Return ``fraction * population`` rounded half up to an integer count."""
    return math.floor(fraction * population + 0.5)


@dataclass(frozen=True)
class GAConfig:
    """GA settings; the defaults are the thesis values of Table 5.1 and §5.2.

    Parameters
    ----------
    population : int
        Individuals per generation (>= 2). Table 5.1: 20.
    generations : int
        Evaluated generations including the random initial one (>= 1).
        Table 5.1 "number of maximum iterations": 20.
    bits : int
        Bits per gene, in [1, 32]. §5.2: 5.
    crossover_fraction : float
        Share of the population, best first, forming the crossover parent
        pool, in (0, 1]; must give at least 2 parents. Table 5.1: 0.45 (9).
    mutation_fraction : float
        Share of the population that is a mutant in the next generation, in
        [0, 1]. Table 5.1: 0.10 (2).
    elite_fraction : float
        Share of the population, best first, copied unchanged into the next
        generation, in [0, 1]. Table 5.1: 0.10 (2; "two of elite", §5.5).
    pairing : str
        How crossover parents are paired: ``"random"`` (default) or
        ``"adjacent"``; see the module docstring.
    mutation_source : str
        Which individuals are mutated: ``"parents"`` (default, §5.5),
        ``"population"`` or ``"children"`` (§5.5.2); see the module docstring.
    max_retries : int
        Regenerations allowed per slot after an infeasible candidate (>= 0)
        before the documented fallback is used.

    Raises
    ------
    ValueError
        If a field is out of range; the message names the field, its value
        and the allowed range.

    Notes
    -----
    Counts are ``round_half_up(fraction * population)`` and
    ``n_elite + n_mutants`` may not exceed ``population``.
    """

    population: int = 20
    generations: int = 20
    bits: int = 5
    crossover_fraction: float = 0.45
    mutation_fraction: float = 0.10
    elite_fraction: float = 0.10
    pairing: str = "random"
    mutation_source: str = "parents"
    max_retries: int = 1000

    def __post_init__(self) -> None:
        """Validate every field (see the class docstring)."""
        _check_int("population", self.population, 2)
        _check_int("generations", self.generations, 1)
        _check_int("bits", self.bits, 1, 32)
        _check_int("max_retries", self.max_retries, 0)
        _check_fraction("crossover_fraction", self.crossover_fraction, allow_zero=False)
        _check_fraction("mutation_fraction", self.mutation_fraction, allow_zero=True)
        _check_fraction("elite_fraction", self.elite_fraction, allow_zero=True)
        if self.pairing not in _PAIRINGS:
            raise ValueError(f"pairing must be one of {_PAIRINGS}; got {self.pairing!r}")
        if self.mutation_source not in _MUTATION_SOURCES:
            raise ValueError(
                f"mutation_source must be one of {_MUTATION_SOURCES}; got {self.mutation_source!r}"
            )
        if self.n_parents < 2:
            raise ValueError(
                f"crossover_fraction={self.crossover_fraction!r} gives "
                f"{self.n_parents} crossover parents for population={self.population}; "
                f"at least 2 are needed, i.e. crossover_fraction >= "
                f"{1.5 / self.population:.4g}"
            )
        if self.n_elite + self.n_mutants > self.population:
            raise ValueError(
                f"elite_fraction={self.elite_fraction!r} and "
                f"mutation_fraction={self.mutation_fraction!r} give "
                f"{self.n_elite} + {self.n_mutants} individuals, more than "
                f"population={self.population}; their sum must be <= 1"
            )

    @property
    def n_parents(self) -> int:
        """Size of the crossover parent pool (Table 5.1: 9)."""
        return _count(self.crossover_fraction, self.population)

    @property
    def n_elite(self) -> int:
        """Number of elites carried over unchanged (Table 5.1: 2)."""
        return _count(self.elite_fraction, self.population)

    @property
    def n_mutants(self) -> int:
        """Number of mutants per generation (Table 5.1: 2)."""
        return _count(self.mutation_fraction, self.population)

    @property
    def n_children(self) -> int:
        """Number of crossover children per generation (Table 5.1: 16)."""
        reserved = self.n_elite
        if self.mutation_source != "children":
            reserved += self.n_mutants
        return self.population - reserved


def encode_integers(integers: ArrayLike, bits: int) -> np.ndarray:
    """Write gene integers as plain binary, most significant bit first (§5.2).

    Parameters
    ----------
    integers : array_like of int, shape (..., n_genes)
        Gene values ``k`` in [0, 2**bits - 1].
    bits : int
        Bits per gene.

    Returns
    -------
    numpy.ndarray of uint8, shape (..., n_genes * bits)
        The chromosome strings, genes in order.
    """
    k = np.asarray(integers, dtype=np.int64)
    if np.any(k < 0) or np.any(k > 2**bits - 1):
        raise ValueError(f"integers must lie in [0, {2**bits - 1}] for bits={bits}")
    shifts = np.arange(bits - 1, -1, -1, dtype=np.int64)
    gene_bits = (k[..., None] >> shifts) & 1
    return gene_bits.reshape(*k.shape[:-1], k.shape[-1] * bits).astype(np.uint8)


def decode_integers(chromosomes: ArrayLike, bits: int) -> np.ndarray:
    """Read the gene integers of chromosomes (plain binary, MSB first, §5.2).

    Parameters
    ----------
    chromosomes : array_like of {0, 1}, shape (..., n_genes * bits)
        Chromosome strings.
    bits : int
        Bits per gene.

    Returns
    -------
    numpy.ndarray of int64, shape (..., n_genes)
        Gene values ``k`` in [0, 2**bits - 1].
    """
    c = np.asarray(chromosomes, dtype=np.int64)
    if c.shape[-1] % bits:
        raise ValueError(f"chromosomes length {c.shape[-1]} is not a multiple of bits={bits}")
    weights = np.left_shift(1, np.arange(bits - 1, -1, -1, dtype=np.int64))
    return c.reshape(*c.shape[:-1], c.shape[-1] // bits, bits) @ weights


def decode(
    chromosomes: ArrayLike, genes: Sequence[tuple[str, float, float]], bits: int
) -> np.ndarray:
    """Decode chromosomes into physical parameter values (§5.2).

    Gene ``i`` holding integer ``k`` decodes linearly to
    ``low_i + (high_i - low_i) * k / (2**bits - 1)``; the all-zeros gene gives
    exactly ``low_i`` and the all-ones gene exactly ``high_i``.

    Parameters
    ----------
    chromosomes : array_like of {0, 1}, shape (..., len(genes) * bits)
        Chromosome strings.
    genes : sequence of (str, float, float)
        ``(name, low, high)`` per gene, in the parameters' own units
        (thesis: m for step height, s^-1 for step frequency).
    bits : int
        Bits per gene.

    Returns
    -------
    numpy.ndarray of float64, shape (..., len(genes))
        Decoded values in gene order, in the genes' units.
    """
    k = decode_integers(chromosomes, bits)
    if k.shape[-1] != len(genes):
        raise ValueError(f"chromosomes hold {k.shape[-1]} genes, genes lists {len(genes)}")
    low = np.array([g[1] for g in genes], dtype=np.float64)
    high = np.array([g[2] for g in genes], dtype=np.float64)
    t = k / (2**bits - 1)
    return (1.0 - t) * low + t * high


def single_point_crossover(
    parent_a: np.ndarray, parent_b: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Single-point crossover of two chromosome strings (§5.5.1, Fig. 5.3).

    The cut position ``c`` is uniform in [1, L - 1], so head and tail are
    never empty; the children are ``a[:c] + b[c:]`` and ``b[:c] + a[c:]``.

    Parameters
    ----------
    parent_a, parent_b : numpy.ndarray of uint8, shape (L,)
        Parent chromosomes, ``L >= 2``.
    rng : numpy.random.Generator
        Source of the cut position.

    Returns
    -------
    tuple of numpy.ndarray
        The two children, each of shape (L,).
    """
    if parent_a.shape != parent_b.shape or parent_a.ndim != 1 or parent_a.size < 2:
        raise ValueError("parents must be 1-D chromosomes of equal length >= 2")
    cut = int(rng.integers(1, parent_a.size))
    child_a = np.concatenate([parent_a[:cut], parent_b[cut:]])
    child_b = np.concatenate([parent_b[:cut], parent_a[cut:]])
    return child_a, child_b


def mutate_one_gene(chromosome: np.ndarray, bits: int, rng: np.random.Generator) -> np.ndarray:
    """Alter one randomly chosen gene of a chromosome (§5.5.2, Fig. 5.4).

    The gene is chosen uniformly; its new value is uniform over the
    ``2**bits - 1`` values different from the current one, so exactly one
    gene changes and the others stay bit-identical.

    Parameters
    ----------
    chromosome : numpy.ndarray of uint8, shape (n_genes * bits,)
        The chromosome to mutate; it is not modified.
    bits : int
        Bits per gene.
    rng : numpy.random.Generator
        Source of the gene index and the new value.

    Returns
    -------
    numpy.ndarray of uint8, shape (n_genes * bits,)
        The mutant.
    """
    k = decode_integers(chromosome, bits)
    gene = int(rng.integers(k.size))
    new_value = int(rng.integers(2**bits - 1))
    if new_value >= k[gene]:
        new_value += 1
    k[gene] = new_value
    return encode_integers(k, bits)


def step_size_constraint(
    velocity: float,
    frequency_index: int = 1,
    low: float = 0.01,
    high: float = 0.25,
) -> Callable[[np.ndarray], bool]:
    """Feasibility test for the step size of eqs. 5.1/5.2.

    The step size follows from the commanded average velocity as
    ``l_s = v / omega_s`` (eq. 5.1, ``v_average = B * omega``); the
    individual is feasible if ``low <= l_s <= high`` (eq. 5.2: 0.01 m and
    0.25 m).

    Parameters
    ----------
    velocity : float
        Commanded average velocity ``v`` in m/s, > 0.
    frequency_index : int
        Index of the step-frequency gene (s^-1) in the decoded parameters;
        1 for :data:`THESIS_GENES`.
    low, high : float
        Step-size bounds in m.

    Returns
    -------
    callable
        ``feasible(params) -> bool`` for :class:`BinaryGA`.
    """
    if not (math.isfinite(velocity) and velocity > 0):
        raise ValueError(f"velocity must be a finite number > 0 m/s; got {velocity!r}")
    if not (math.isfinite(low) and math.isfinite(high) and 0 <= low < high):
        raise ValueError(f"need finite 0 <= low < high; got low={low!r}, high={high!r}")

    def feasible(params: np.ndarray) -> bool:
        step = velocity / params[frequency_index]
        return bool(low <= step <= high)

    return feasible


class GenerationRecord:
    """One evaluated generation, as kept in :attr:`BinaryGA.history`.

    Everything needed to plot mean fitness per generation (thesis
    Figs. 5.6, 6.1, 7.1).  Arrays are read-only.

    Parameters
    ----------
    generation : int
        Zero-based generation index (0 is the random initial population).
    genes : array_like, shape (population, n_genes)
        Decoded physical values in gene order (units of the gene spec).
    chromosomes : array_like of uint8, shape (population, n_genes * bits)
        The chromosome strings.
    fitness : array_like, shape (population,)
        Fitness values (minimised).
    rejected : int
        Infeasible candidates discarded while building this generation.
    fallbacks : int
        Slots filled by the fallback copy while building this generation.
    """

    __slots__ = (
        "chromosomes",
        "fallbacks",
        "fitness",
        "generation",
        "genes",
        "rejected",
    )

    def __init__(
        self,
        generation: int,
        genes: ArrayLike,
        chromosomes: ArrayLike,
        fitness: ArrayLike,
        rejected: int,
        fallbacks: int,
    ) -> None:
        self.generation = int(generation)
        self.genes = np.array(genes, dtype=np.float64)
        self.chromosomes = np.array(chromosomes, dtype=np.uint8)
        self.fitness = np.array(fitness, dtype=np.float64)
        self.rejected = int(rejected)
        self.fallbacks = int(fallbacks)
        for array in (self.genes, self.chromosomes, self.fitness):
            array.setflags(write=False)

    @property
    def best_index(self) -> int:
        """Row of the fittest individual (lowest fitness, first on ties)."""
        return int(np.argmin(self.fitness))

    @property
    def best_fitness(self) -> float:
        """Lowest fitness of the generation."""
        return float(self.fitness[self.best_index])

    @property
    def best_genes(self) -> np.ndarray:
        """Decoded values of the fittest individual, shape (n_genes,)."""
        return self.genes[self.best_index].copy()

    @property
    def mean_fitness(self) -> float:
        """Mean fitness over the individuals (the thesis convergence measure)."""
        return float(self.fitness.mean())

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-serialisable dict (lists of Python numbers)."""
        return {
            "generation": self.generation,
            "genes": self.genes.tolist(),
            "chromosomes": self.chromosomes.tolist(),
            "fitness": self.fitness.tolist(),
            "rejected": self.rejected,
            "fallbacks": self.fallbacks,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GenerationRecord:
        """Rebuild a record from :meth:`to_dict` output."""
        return cls(**data)


@dataclass(frozen=True)
class GAResult:
    """Outcome of :func:`run`.

    Attributes
    ----------
    best_params : numpy.ndarray, shape (n_genes,)
        Decoded values of the fittest individual seen, in gene order.
    best_fitness : float
        Its fitness (lowest seen).
    history : list of GenerationRecord
        All evaluated generations.
    gene_names : tuple of str
        Gene names in order.
    """

    best_params: np.ndarray
    best_fitness: float
    history: list[GenerationRecord]
    gene_names: tuple[str, ...]

    @property
    def mean_fitness(self) -> np.ndarray:
        """Mean fitness per generation, shape (generations,) (Figs. 5.6/6.1/7.1)."""
        return np.array([r.mean_fitness for r in self.history])

    @property
    def best_fitness_per_generation(self) -> np.ndarray:
        """Lowest fitness per generation, shape (generations,)."""
        return np.array([r.best_fitness for r in self.history])


def _validate_genes(
    genes: Sequence[tuple[str, float, float]],
) -> tuple[tuple[str, float, float], ...]:
    """Check a gene spec and return it as a tuple of ``(str, float, float)``."""
    if isinstance(genes, (str, bytes)) or not isinstance(genes, Sequence) or not genes:
        raise ValueError(f"genes must be a non-empty sequence of (name, low, high); got {genes!r}")
    spec = []
    for gene in genes:
        if not isinstance(gene, Sequence) or isinstance(gene, str) or len(gene) != 3:
            raise ValueError(f"genes entries must be (name, low, high); got {gene!r}")
        name, low, high = gene
        if not isinstance(name, str) or not name:
            raise ValueError(f"genes names must be non-empty strings; got {name!r}")
        try:
            low, high = float(low), float(high)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"genes entry {name!r} needs numeric bounds") from exc
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ValueError(
                f"genes entry {name!r} needs finite low < high; got low={low!r}, high={high!r}"
            )
        spec.append((name, low, high))
    names = [g[0] for g in spec]
    if len(set(names)) != len(names):
        raise ValueError(f"genes names must be unique; got {names}")
    return tuple(spec)


def _validate_fitness(fitness: ArrayLike, population: int) -> np.ndarray:
    """Return ``fitness`` as float64 of shape (population,) with finite values."""
    try:
        values = np.array(fitness, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"fitness must be an array of numbers; got {fitness!r}") from exc
    if values.shape != (population,):
        raise ValueError(f"fitness must have shape ({population},); got shape {values.shape}")
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise ValueError(f"fitness must be finite; non-finite values at indices {bad.tolist()}")
    return values


class BinaryGA:
    """Ask/tell binary GA of thesis §5.2-5.5 with Table 5.1 defaults.

    Typical use::

        ga = BinaryGA(THESIS_GENES, seed=1, feasible=step_size_constraint(0.3))
        while not ga.done():
            ga.tell(evaluate_batch(ga.ask()))
        params, fitness = ga.best()

    Parameters
    ----------
    genes : sequence of (str, float, float)
        ``(name, low, high)`` per gene, in the parameters' units; e.g.
        :data:`THESIS_GENES`.
    config : GAConfig
        GA settings (Table 5.1 defaults).
    seed : int or None
        Seed of ``numpy.random.default_rng``; the same seed gives the same
        run bit for bit. ``None`` draws fresh OS entropy.
    feasible : callable, optional
        ``feasible(params) -> bool`` with ``params`` the decoded values of one
        individual, shape (n_genes,). Infeasible candidates are discarded and
        regenerated (§2.3); see the module docstring for the fallback.

    Raises
    ------
    ValueError
        If ``genes`` is malformed, or the chromosome has fewer than 2 bits
        (single-point crossover needs an inner cut).
    RuntimeError
        If no feasible initial individual is found within
        ``config.max_retries + 1`` uniform draws.
    """

    def __init__(
        self,
        genes: Sequence[tuple[str, float, float]],
        config: GAConfig = GAConfig(),
        seed: int | None = 0,
        feasible: Callable[[np.ndarray], bool] | None = None,
    ) -> None:
        self._setup(genes, config, feasible)
        self._rng = np.random.default_rng(seed)
        self._generation = 0
        self._history: list[GenerationRecord] = []
        self._population = self._initial_population()

    def _setup(
        self,
        genes: Sequence[tuple[str, float, float]],
        config: GAConfig,
        feasible: Callable[[np.ndarray], bool] | None,
    ) -> None:
        """Store the validated gene spec, config and constraint."""
        if not isinstance(config, GAConfig):
            raise TypeError(f"config must be a GAConfig; got {type(config).__name__}")
        self._genes = _validate_genes(genes)
        self._config = config
        self._feasible = feasible
        self._length = len(self._genes) * config.bits
        if self._length < 2:
            raise ValueError(
                f"genes and bits give a {self._length}-bit chromosome; single-point "
                "crossover needs at least 2 bits"
            )
        self._rejected = 0
        self._fallbacks = 0

    @property
    def config(self) -> GAConfig:
        """The GA settings."""
        return self._config

    @property
    def genes(self) -> tuple[tuple[str, float, float], ...]:
        """The gene spec ``(name, low, high)`` in chromosome order."""
        return self._genes

    @property
    def gene_names(self) -> tuple[str, ...]:
        """Gene names in chromosome order (the columns of :meth:`ask`)."""
        return tuple(g[0] for g in self._genes)

    @property
    def generation(self) -> int:
        """Zero-based index of the generation :meth:`ask` returns (= tells so far)."""
        return self._generation

    @property
    def history(self) -> list[GenerationRecord]:
        """Evaluated generations in order, one :class:`GenerationRecord` each."""
        return list(self._history)

    def done(self) -> bool:
        """Return whether all ``config.generations`` generations have been told."""
        return self._generation >= self._config.generations

    def ask(self) -> np.ndarray:
        """Return the current generation's decoded parameters.

        Returns
        -------
        numpy.ndarray of float64, shape (population, n_genes)
            Physical values in gene order (units of the gene spec). Repeated
            calls without :meth:`tell` return the same generation.
        """
        self._require_running("ask")
        return decode(self._population, self._genes, self._config.bits)

    def ask_bits(self) -> np.ndarray:
        """Return the current generation's chromosomes.

        Returns
        -------
        numpy.ndarray of uint8, shape (population, n_genes * bits)
            Chromosome strings, MSB first within each gene.
        """
        self._require_running("ask_bits")
        return self._population.copy()

    def tell(self, fitness: ArrayLike) -> None:
        """Report the current generation's fitness and breed the next one.

        Parameters
        ----------
        fitness : array_like, shape (population,)
            Finite fitness of each row of :meth:`ask`; lower is fitter
            (§5.4.2).

        Raises
        ------
        ValueError
            If ``fitness`` has the wrong shape or non-finite entries.
        RuntimeError
            If the run is already done.
        """
        self._require_running("tell")
        values = _validate_fitness(fitness, self._config.population)
        self._history.append(
            GenerationRecord(
                generation=self._generation,
                genes=self.ask(),
                chromosomes=self._population,
                fitness=values,
                rejected=self._rejected,
                fallbacks=self._fallbacks,
            )
        )
        self._generation += 1
        if not self.done():
            self._rejected = 0
            self._fallbacks = 0
            self._population = self._next_generation(values)

    def best(self) -> tuple[np.ndarray, float]:
        """Return the fittest individual evaluated so far.

        Returns
        -------
        params : numpy.ndarray, shape (n_genes,)
            Its decoded values in gene order.
        fitness : float
            Its fitness (lowest seen; earliest on ties).

        Raises
        ------
        RuntimeError
            If no generation has been told yet.
        """
        if not self._history:
            raise RuntimeError("best() needs at least one tell()")
        record = min(self._history, key=lambda r: r.best_fitness)
        return record.best_genes, record.best_fitness

    def state_dict(self) -> dict[str, Any]:
        """Return the complete run state as a JSON-serialisable dict.

        It holds the gene spec, config, RNG state
        (``rng.bit_generator.state``), current chromosomes, counters and the
        history; :meth:`from_state_dict` resumes the run exactly.  The
        ``feasible`` callable is not stored and must be passed again.
        """
        return {
            "format": _STATE_FORMAT,
            "genes": [list(g) for g in self._genes],
            "config": asdict(self._config),
            "rng_state": self._rng.bit_generator.state,
            "generation": self._generation,
            "chromosomes": self._population.tolist(),
            "rejected": self._rejected,
            "fallbacks": self._fallbacks,
            "history": [r.to_dict() for r in self._history],
        }

    @classmethod
    def from_state_dict(
        cls,
        state: dict[str, Any],
        feasible: Callable[[np.ndarray], bool] | None = None,
    ) -> BinaryGA:
        """Resume a run saved with :meth:`state_dict`.

        Parameters
        ----------
        state : dict
            Output of :meth:`state_dict`, possibly after a JSON round trip.
        feasible : callable, optional
            The constraint the run was started with.

        Returns
        -------
        BinaryGA
            A GA that continues exactly where the saved one stopped.
        """
        if state.get("format") != _STATE_FORMAT:
            raise ValueError(f"state format must be {_STATE_FORMAT!r}; got {state.get('format')!r}")
        ga = cls.__new__(cls)
        ga._setup([tuple(g) for g in state["genes"]], GAConfig(**state["config"]), feasible)
        ga._rng = np.random.default_rng(0)
        ga._rng.bit_generator.state = state["rng_state"]
        ga._generation = int(state["generation"])
        ga._history = [GenerationRecord.from_dict(r) for r in state["history"]]
        ga._population = np.array(state["chromosomes"], dtype=np.uint8)
        ga._rejected = int(state["rejected"])
        ga._fallbacks = int(state["fallbacks"])
        expected = (ga._config.population, ga._length)
        if ga._population.shape != expected or np.any(ga._population > 1):
            raise ValueError(f"state chromosomes must be 0/1 with shape {expected}")
        if len(ga._history) != ga._generation or ga._generation > ga._config.generations:
            raise ValueError("state generation does not match its history")
        return ga

    def _require_running(self, method: str) -> None:
        """Raise ``RuntimeError`` if the run is done."""
        if self.done():
            raise RuntimeError(
                f"{method}() called after all {self._config.generations} generations"
            )

    def _is_feasible(self, chromosome: np.ndarray) -> bool:
        """Apply the constraint to one chromosome's decoded values."""
        if self._feasible is None:
            return True
        return bool(self._feasible(decode(chromosome, self._genes, self._config.bits)))

    def _initial_population(self) -> np.ndarray:
        """Sample the first generation uniformly over feasible chromosomes."""
        population = np.empty((self._config.population, self._length), dtype=np.uint8)
        for slot in range(self._config.population):
            for _ in range(self._config.max_retries + 1):
                candidate = self._rng.integers(0, 2, size=self._length, dtype=np.uint8)
                if self._is_feasible(candidate):
                    population[slot] = candidate
                    break
                self._rejected += 1
            else:
                if slot == 0:
                    raise RuntimeError(
                        f"no feasible chromosome in {self._config.max_retries + 1} "
                        "uniform draws for the initial population"
                    )
                population[slot] = population[self._rng.integers(slot)]
                self._fallbacks += 1
        return population

    def _pair(self, index: int, pool_size: int) -> tuple[int, int]:
        """Ranks of the parents of crossover pair ``index`` (``pairing`` option)."""
        if self._config.pairing == "random":
            a, b = self._rng.choice(pool_size, size=2, replace=False)
            return int(a), int(b)
        return (2 * index) % pool_size, (2 * index + 1) % pool_size

    def _crossover_children(self, pool: np.ndarray, count: int) -> np.ndarray:
        """Make ``count`` feasible crossover children of the ranked parent pool."""
        children = np.empty((count, self._length), dtype=np.uint8)
        filled = 0
        failures = 0
        pair_index = 0
        while filled < count:
            a, b = self._pair(pair_index, len(pool))
            pair_index += 1
            for child in single_point_crossover(pool[a], pool[b], self._rng):
                if filled == count:
                    break
                if self._is_feasible(child):
                    children[filled] = child
                    filled += 1
                    failures = 0
                    continue
                self._rejected += 1
                failures += 1
                if failures > self._config.max_retries:
                    children[filled] = pool[min(a, b)]
                    filled += 1
                    failures = 0
                    self._fallbacks += 1
        return children

    def _mutant(self, source: np.ndarray) -> np.ndarray:
        """Return a feasible one-gene mutant of ``source`` (fallback: ``source``)."""
        for _ in range(self._config.max_retries + 1):
            candidate = mutate_one_gene(source, self._config.bits, self._rng)
            if self._is_feasible(candidate):
                return candidate
            self._rejected += 1
        self._fallbacks += 1
        return source.copy()

    def _next_generation(self, fitness: np.ndarray) -> np.ndarray:
        """Build the next generation from the ranked current one (§5.5.3, Fig. 5.5)."""
        cfg = self._config
        ranked = self._population[np.argsort(fitness, kind="stable")]
        pool = ranked[: cfg.n_parents]
        elites = ranked[: cfg.n_elite]
        children = self._crossover_children(pool, cfg.n_children)
        if cfg.mutation_source == "children":
            for i in self._rng.choice(len(children), size=cfg.n_mutants, replace=False):
                children[i] = self._mutant(children[i])
            return np.concatenate([elites, children])
        sources = pool if cfg.mutation_source == "parents" else ranked
        picks = self._rng.choice(
            len(sources), size=cfg.n_mutants, replace=cfg.n_mutants > len(sources)
        )
        mutants = np.empty((cfg.n_mutants, self._length), dtype=np.uint8)
        for row, i in enumerate(picks):
            mutants[row] = self._mutant(sources[i])
        return np.concatenate([elites, mutants, children])


def run(
    evaluate_batch: Callable[[np.ndarray], ArrayLike],
    genes: Sequence[tuple[str, float, float]],
    config: GAConfig = GAConfig(),
    seed: int | None = 0,
    feasible: Callable[[np.ndarray], bool] | None = None,
    progress: bool = False,
) -> GAResult:
    """Run the GA to completion, evaluating each generation in one batch call.

    Parameters
    ----------
    evaluate_batch : callable
        ``evaluate_batch(params) -> fitness`` with ``params`` of shape
        (population, n_genes) (decoded values, gene order) and ``fitness`` of
        shape (population,), finite, minimised. In quadgait this is the
        parallel Rust batch evaluator.
    genes : sequence of (str, float, float)
        ``(name, low, high)`` per gene; e.g. :data:`THESIS_GENES`.
    config : GAConfig
        GA settings (Table 5.1 defaults: 20 generations of 20).
    seed : int or None
        Seed of ``numpy.random.default_rng``.
    feasible : callable, optional
        Constraint on decoded values; see :class:`BinaryGA`.
    progress : bool
        Show a ``tqdm`` progress bar over generations.

    Returns
    -------
    GAResult
        Best parameters and fitness seen, and the per-generation history.
    """
    ga = BinaryGA(genes, config, seed, feasible)
    if progress:
        from tqdm import tqdm

        bar_context = tqdm(total=config.generations, desc="GA", unit="gen")
    else:
        bar_context = contextlib.nullcontext()
    with bar_context as bar:
        while not ga.done():
            ga.tell(evaluate_batch(ga.ask()))
            if bar is not None:
                bar.update()
                bar.set_postfix(best=ga.best()[1])
    params, fitness = ga.best()
    return GAResult(
        best_params=params,
        best_fitness=fitness,
        history=ga.history,
        gene_names=ga.gene_names,
    )
