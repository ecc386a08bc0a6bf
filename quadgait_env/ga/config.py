"""Settings of the thesis GA (Table 5.1, §5.5) and their validation."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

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
