"""Chromosome encoding of the thesis GA (§5.2): genes of ``bits`` bits, plain binary with the
most significant bit first, each decoding linearly onto its ``(low, high)`` interval."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from quadgait_env import spec

#: Tuned parameters of the thesis (§5.1, eq. 5.2): step height in m and step
#: frequency in s^-1 (Hz), as ``(name, low, high)``.
THESIS_GENES: tuple[tuple[str, float, float], ...] = (
    ("step_height", *spec.ACTION_BOUNDS["step_height"]),
    ("step_frequency", *spec.ACTION_BOUNDS["step_frequency"]),
)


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


def validate_genes(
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
