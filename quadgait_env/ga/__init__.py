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
  uniformly over all chromosomes, subject to ``initial_feasible`` (default: the
  same test).  The thesis sets eq. 5.2's intervals "for the first generation"
  (§5.2); :meth:`quadgait_env.experiment.ExperimentOptions.feasibility` gives
  both tests for either reading (the step size ``l_s = v / omega_s`` in
  [0.01, 0.25] m of eqs. 5.1/5.2 is :func:`step_size_constraint`).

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
...), and the step heights mostly lie on a 0.01 m grid.  Genes here decode
linearly in their own parameter; which parameter a gene is (frequency, period
or step size) is :attr:`quadgait_env.experiment.ExperimentOptions.encoding`.

Package layout: :mod:`~quadgait_env.ga.config` (Table 5.1 settings),
:mod:`~quadgait_env.ga.encoding` (chromosomes), :mod:`~quadgait_env.ga.operators`
(crossover, mutation, the step-size test), :mod:`~quadgait_env.ga.loop` (the
ask/tell GA and :func:`run`).
With the Table 5.1 settings the population collapses quickly (about 70
distinct chromosomes among the 400 evaluations of a typical run), so an
evaluator with a deterministic simulation may cache repeated parameters.

All randomness comes from one ``numpy.random.default_rng(seed)`` generator,
so a seed fixes the whole run bit for bit, and :meth:`BinaryGA.state_dict`
captures the generator state so that an interrupted run can be resumed
exactly.
"""

from __future__ import annotations

from quadgait_env.ga.config import GAConfig
from quadgait_env.ga.encoding import THESIS_GENES, decode, decode_integers, encode_integers
from quadgait_env.ga.loop import BinaryGA, GAResult, GenerationRecord, run
from quadgait_env.ga.operators import mutate_one_gene, single_point_crossover, step_size_constraint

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
