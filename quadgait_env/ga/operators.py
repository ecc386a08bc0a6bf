"""Variation operators and the eq. 5.1/5.2 constraint of the thesis GA (§5.5.1, §5.5.2)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from quadgait_env import spec
from quadgait_env.ga.encoding import decode_integers, encode_integers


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
    low: float = spec.STEP_SIZE_RANGE[0],
    high: float = spec.STEP_SIZE_RANGE[1],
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
        step = spec.step_size(velocity, params[frequency_index])
        return bool(low <= step <= high)

    return feasible
