"""CMA-ES over the normalised ``QuadTrot-v0`` action box, with the reference implementation
(the ``cma`` package): ask/tell, bounds handled by ``cma``'s ``BoundTransform``, every
population evaluated as one batch of constant-action episodes (:func:`quadgait_env.evaluate`
or a Ray-distributed equivalent, :mod:`quadgait_env.parallel`).

``cma`` is an optional dependency (``pip install 'quadgait-env[rl]'``); it is imported when a
:class:`CMAES` is made.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: ``evaluate_batch(actions) -> fitness``: actions (n, k) in [-1, 1], fitness (n,) minimised.
BatchFn = Callable[[np.ndarray], np.ndarray]


def _bounds(dim: int, low: Any, high: Any) -> tuple[np.ndarray, np.ndarray]:
    lo = np.broadcast_to(np.asarray(low, dtype=np.float64), (dim,)).copy()
    hi = np.broadcast_to(np.asarray(high, dtype=np.float64), (dim,)).copy()
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ValueError(f"low = {low!r}, high = {high!r} are invalid: expected finite numbers")
    if np.any(lo < -1.0) or np.any(hi > 1.0) or np.any(lo >= hi):
        raise ValueError(
            f"low = {low!r}, high = {high!r} are invalid: expected -1 <= low < high <= 1 "
            "(normalised action units)"
        )
    return lo, hi


@dataclass
class CMAESRecord:
    """One CMA-ES generation.

    Attributes
    ----------
    actions : array (popsize, k)
        The asked points, normalised action units in [-1, 1].
    fitness : array (popsize,)
        Their episode fitness (minimised; units of the env's fitness).
    """

    actions: np.ndarray
    fitness: np.ndarray


@dataclass
class CMAES:
    """Seeded, bounded CMA-ES (``cma.CMAEvolutionStrategy``) with ask/tell.

    Parameters
    ----------
    dim : int
        Number of action dimensions ``k`` (>= 2, a ``cma`` requirement).
    seed : int
        Run seed (>= 0). ``cma``'s ``seed`` option gets ``seed + 1`` (``cma`` reads 0 as "seed
        from the clock"); the Gaussian samples come from a private
        ``numpy.random.default_rng(seed)`` (``cma``'s ``randn`` option), so a run does not
        depend on, or disturb, other users of NumPy's global generator. Same seed, same run.
    low, high : float or array (k,)
        Search box in normalised action units, ``-1 <= low < high <= 1`` (the env's action
        box by default). Every asked point lies inside it.
    sigma0 : float
        Initial step size, normalised action units (> 0); 0.3 of the box width by default.
    x0 : array (k,), optional
        Initial mean (default: the box centre).
    popsize : int, optional
        Population size (default: ``cma``'s ``4 + floor(3 ln k)``).
    """

    dim: int
    seed: int = 0
    low: Any = -1.0
    high: Any = 1.0
    sigma0: float | None = None
    x0: Sequence[float] | None = None
    popsize: int | None = None
    history: list[CMAESRecord] = field(default_factory=list, init=False)

    def __post_init__(self) -> None:
        import cma

        if isinstance(self.dim, bool) or not isinstance(self.dim, numbers.Integral) or self.dim < 2:
            raise ValueError(f"dim = {self.dim!r} is invalid: expected an integer >= 2")
        if (
            isinstance(self.seed, bool)
            or not isinstance(self.seed, numbers.Integral)
            or self.seed < 0
        ):
            raise ValueError(f"seed = {self.seed!r} is invalid: expected an integer >= 0")
        self._lo, self._hi = _bounds(self.dim, self.low, self.high)
        width = float(np.min(self._hi - self._lo))
        sigma = 0.3 * width if self.sigma0 is None else self.sigma0
        if not (isinstance(sigma, numbers.Real) and math.isfinite(sigma) and sigma > 0):
            raise ValueError(f"sigma0 = {self.sigma0!r} is invalid: expected a number > 0")
        x0 = 0.5 * (self._lo + self._hi) if self.x0 is None else np.asarray(self.x0, float)
        if x0.shape != (self.dim,) or np.any(x0 < self._lo) or np.any(x0 > self._hi):
            raise ValueError(f"x0 = {self.x0!r} is invalid: expected {self.dim} values in the box")
        rng = np.random.default_rng(int(self.seed))
        options: dict[str, Any] = {
            "bounds": [self._lo.tolist(), self._hi.tolist()],
            "seed": int(self.seed) + 1,
            "randn": lambda lam, n: rng.standard_normal((lam, n)),
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
        }
        if self.popsize is not None:
            if isinstance(self.popsize, bool) or not isinstance(self.popsize, numbers.Integral):
                raise ValueError(f"popsize = {self.popsize!r} is invalid: expected an integer")
            if self.popsize < 2:
                raise ValueError(f"popsize = {self.popsize!r} is invalid: expected >= 2")
            options["popsize"] = int(self.popsize)
        self._es = cma.CMAEvolutionStrategy(x0.tolist(), float(sigma), options)
        self._asked: np.ndarray | None = None

    @property
    def population_size(self) -> int:
        """Points per generation (``cma``'s lambda)."""
        return int(self._es.popsize)

    @property
    def evaluations(self) -> int:
        """Fitness evaluations told so far (= episodes)."""
        return sum(len(r.fitness) for r in self.history)

    def ask(self) -> np.ndarray:
        """The next population, array (popsize, k) in normalised action units, within bounds."""
        if self._asked is not None:
            raise RuntimeError("ask() called twice without tell()")
        x = np.array(self._es.ask(), dtype=np.float64)
        # BoundTransform maps into the box; clip the last ulp of rounding.
        self._asked = np.clip(x, self._lo, self._hi)
        return self._asked.copy()

    def tell(self, fitness: Any) -> None:
        """Reports the fitness (array (popsize,), finite, minimised) of the asked population."""
        if self._asked is None:
            raise RuntimeError("tell() called before ask()")
        f = np.asarray(fitness, dtype=np.float64)
        if f.shape != (len(self._asked),) or not np.all(np.isfinite(f)):
            raise ValueError(
                f"fitness must be {len(self._asked)} finite numbers, got shape {f.shape}"
            )
        self._es.tell(list(self._asked), f.tolist())
        self.history.append(CMAESRecord(self._asked, f))
        self._asked = None

    def best(self) -> tuple[np.ndarray, float]:
        """The best evaluated point (normalised actions) and its fitness."""
        if not self.history:
            raise RuntimeError("best() called before any tell()")
        records = [
            (float(r.fitness.min()), r.actions[int(r.fitness.argmin())]) for r in self.history
        ]
        i = int(np.argmin([f for f, _ in records]))
        return records[i][1].copy(), records[i][0]


def run(
    evaluate_batch: BatchFn,
    dim: int,
    *,
    budget_episodes: int = 400,
    seed: int = 0,
    low: Any = -1.0,
    high: Any = 1.0,
    popsize: int | None = None,
    callback: Callable[[CMAES], None] | None = None,
) -> CMAES:
    """Runs CMA-ES until the next population would exceed ``budget_episodes``.

    Parameters
    ----------
    evaluate_batch : callable
        ``evaluate_batch(actions) -> fitness`` for a whole population (one batch call).
    dim : int
        Action dimensions.
    budget_episodes : int
        Maximum number of episodes (fitness evaluations); 400 (= 3000 simulated s of 7.5 s
        episodes, the thesis GA's 20 x 20) by default.
    seed, low, high, popsize
        See :class:`CMAES`.
    callback : callable, optional
        Called with the optimiser after every generation.

    Returns
    -------
    CMAES
        The finished optimiser (``best()``, ``history``).
    """
    es = CMAES(dim, seed=seed, low=low, high=high, popsize=popsize)
    if isinstance(budget_episodes, bool) or not isinstance(budget_episodes, numbers.Integral):
        raise ValueError(f"budget_episodes = {budget_episodes!r} is invalid: expected an integer")
    if budget_episodes < es.population_size:
        raise ValueError(
            f"budget_episodes = {budget_episodes} is invalid: expected >= the population size "
            f"{es.population_size}"
        )
    while es.evaluations + es.population_size <= budget_episodes:
        es.tell(evaluate_batch(es.ask()))
        if callback is not None:
            callback(es)
    return es
