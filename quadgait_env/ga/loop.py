"""The thesis GA's generation loop (§5.5.3, Fig. 5.5): an ask/tell :class:`BinaryGA`, its
history records and :func:`run`."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from quadgait_env.ga.config import GAConfig
from quadgait_env.ga.encoding import decode, validate_genes
from quadgait_env.ga.operators import mutate_one_gene, single_point_crossover

_STATE_FORMAT = "quadgait.ga/1"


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
    initial_feasible : callable, optional
        The test for the first generation only (default: ``feasible``). The thesis sets
        eq. 5.2's intervals "for the first generation" (§5.2): pass them here and a looser
        test (or none) as ``feasible`` to let offspring leave them.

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
        config: GAConfig | None = None,
        seed: int | None = 0,
        feasible: Callable[[np.ndarray], bool] | None = None,
        initial_feasible: Callable[[np.ndarray], bool] | None = None,
    ) -> None:
        self._setup(genes, GAConfig() if config is None else config, feasible)
        self._initial_feasible = feasible if initial_feasible is None else initial_feasible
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
        self._genes = validate_genes(genes)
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
        # The first generation is stored, so its own test is never needed again.
        ga._initial_feasible = feasible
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

    def _is_feasible(self, chromosome: np.ndarray, initial: bool = False) -> bool:
        """Apply the constraint (``initial``: the first generation's) to one chromosome."""
        test = self._initial_feasible if initial else self._feasible
        if test is None:
            return True
        return bool(test(decode(chromosome, self._genes, self._config.bits)))

    def _initial_population(self) -> np.ndarray:
        """Sample the first generation uniformly over feasible chromosomes."""
        population = np.empty((self._config.population, self._length), dtype=np.uint8)
        for slot in range(self._config.population):
            for _ in range(self._config.max_retries + 1):
                candidate = self._rng.integers(0, 2, size=self._length, dtype=np.uint8)
                if self._is_feasible(candidate, initial=True):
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
    config: GAConfig | None = None,
    seed: int | None = 0,
    feasible: Callable[[np.ndarray], bool] | None = None,
    progress: bool = False,
    initial_feasible: Callable[[np.ndarray], bool] | None = None,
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
    initial_feasible : callable, optional
        The first generation's constraint (default ``feasible``); see :class:`BinaryGA`.
    progress : bool
        Show a ``tqdm`` progress bar over generations.

    Returns
    -------
    GAResult
        Best parameters and fitness seen, and the per-generation history.
    """
    config = GAConfig() if config is None else config
    ga = BinaryGA(genes, config, seed, feasible, initial_feasible)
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
