"""The thesis's GA tuning of a ``QuadTrot-v0`` gait (§5.1–5.5, Chapters 6–7): for a
commanded velocity, find the step height and step frequency (step size by eq. 5.1) that
minimise a fitness, each generation evaluated as one parallel batch of episodes in Rust.

Command line: ``python -m quadgait_env.tuning --velocity 0.3 --fitness balance``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quadgait_env.envs.quadtrot import ACTION_BOUNDS, ACTION_DIMS, to_action
from quadgait_env.evaluation import evaluate
from quadgait_env.ga import THESIS_GENES, GAConfig, GAResult, run, step_size_constraint

#: Names of the thesis's tuned parameters (the env's default ``action_params``).
THESIS_GENES_NAMES = tuple(name for name, _, _ in THESIS_GENES)
#: The step-size range of eq. 5.2, m.
STEP_SIZE_RANGE = (0.01, 0.25)


def feasible_action_box(
    velocity: float | np.ndarray, action_params: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """The normalised action box that keeps eq. 5.2's step size in range.

    When the step size is not an action it follows from eq. 5.1, ``l_s = v / f``, and the
    thesis's constraint ``0.01 <= l_s <= 0.25`` m (the GA's :func:`step_size_constraint`)
    becomes ``v / 0.25 <= f <= v / 0.01`` Hz: the step-frequency interval shrinks with the
    velocity. Otherwise the box is the full [-1, 1].

    Parameters
    ----------
    velocity : float or array (n,)
        Commanded velocity, m/s (> 0).
    action_params : sequence of str
        The env's ``action_params``.

    Returns
    -------
    low, high : arrays (k,) or (n, k)
        Bounds in normalised action units.
    """
    v = np.asarray(velocity, dtype=np.float64)
    if np.any(~np.isfinite(v)) or np.any(v <= 0):
        raise ValueError(f"velocity = {velocity!r} is invalid: expected numbers > 0 m/s")
    names = tuple(action_params)
    k = sum(ACTION_DIMS[n] for n in names)
    low = np.full((*v.shape, k), -1.0)
    high = np.full((*v.shape, k), 1.0)
    if "step_size" not in names and "step_frequency" in names:
        j = sum(ACTION_DIMS[n] for n in names[: names.index("step_frequency")])
        f_lo, f_hi = ACTION_BOUNDS["step_frequency"]
        lo = np.clip(v / STEP_SIZE_RANGE[1], f_lo, f_hi)
        hi = np.clip(v / STEP_SIZE_RANGE[0], f_lo, f_hi)
        if np.any(lo >= hi):
            raise ValueError(f"velocity = {velocity!r} leaves no feasible step frequency")
        low[..., j] = 2.0 * (lo - f_lo) / (f_hi - f_lo) - 1.0
        high[..., j] = 2.0 * (hi - f_lo) / (f_hi - f_lo) - 1.0
    return low, high


@dataclass
class CachedEvaluator:
    """Evaluates GA generations through :func:`quadgait_env.evaluate`, one batch per call.

    Every individual is simulated with the same episode seed (common random numbers: the same
    reset noise for all), so the fitness is a deterministic function of the parameters and a
    chromosome seen before is looked up instead of simulated again — the thesis's GA keeps
    re-evaluating its elites and collapses onto few distinct chromosomes.

    ``batch`` (a :class:`quadgait_env.parallel.PopulationEvaluator`) runs the new episodes,
    e.g. on Ray workers; by default they run in-process through :func:`evaluate`, with the
    same bits.
    """

    velocity: float
    fitness: str
    seed: int = 0
    num_threads: int = 0
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    use_cache: bool = True
    cache: dict[tuple[float, ...], tuple[float, dict[str, Any]]] = field(default_factory=dict)
    episodes_requested: int = 0
    episodes_simulated: int = 0
    simulated_seconds: float = 0.0
    simulation_wall: float = 0.0
    batch: Callable[..., tuple[np.ndarray, list[dict[str, Any]]]] | None = None

    def __call__(self, params: np.ndarray) -> np.ndarray:
        rows = [tuple(float(x) for x in row) for row in np.asarray(params)]
        self.episodes_requested += len(rows)
        if self.use_cache:
            todo = list(dict.fromkeys(r for r in rows if r not in self.cache))
        else:
            todo = rows
        if todo:
            start = time.perf_counter()
            kwargs = dict(target_velocity=self.velocity, fitness=self.fitness, **self.env_kwargs)
            if self.batch is None:
                fit, infos = evaluate(
                    np.array(todo),
                    seed=[self.seed] * len(todo),
                    num_threads=self.num_threads,
                    **kwargs,
                )
            else:
                names = self.env_kwargs.get("action_params", THESIS_GENES_NAMES)
                fit, infos = self.batch(
                    to_action(np.array(todo), names), [self.seed] * len(todo), **kwargs
                )
            self.simulation_wall += time.perf_counter() - start
            for row, f, info in zip(todo, fit, infos, strict=True):
                if row in self.cache and self.cache[row][0] != float(f):
                    raise RuntimeError(f"non-deterministic fitness for {row}")
                self.cache[row] = (float(f), info)
                self.simulated_seconds += info["simulated_time"]
            self.episodes_simulated += len(todo)
        return np.array([self.cache[r][0] for r in rows])

    def info(self, params: np.ndarray) -> dict[str, Any]:
        """The episode summary of an evaluated parameter row."""
        return self.cache[tuple(float(x) for x in params)][1]


@dataclass
class TuningResult:
    """Outcome of :func:`tune`: the GA result plus the budget it used."""

    velocity: float
    fitness: str
    ga: GAResult
    best_info: dict[str, Any]
    episodes_requested: int
    episodes_simulated: int
    simulated_seconds: float
    wall_seconds: float
    simulation_wall_seconds: float

    @property
    def step_height(self) -> float:
        """Tuned step height, m."""
        return float(self.ga.best_params[0])

    @property
    def step_frequency(self) -> float:
        """Tuned step frequency, Hz."""
        return float(self.ga.best_params[1])

    @property
    def step_size(self) -> float:
        """Step size from eq. 5.1, m."""
        return self.velocity / self.step_frequency

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable record (the history is kept in full)."""
        return {
            "velocity": self.velocity,
            "fitness": self.fitness,
            "step_height": self.step_height,
            "step_frequency": self.step_frequency,
            "step_size": self.step_size,
            "best_fitness": float(self.ga.best_fitness),
            "best_info": self.best_info,
            "mean_fitness": [float(x) for x in self.ga.mean_fitness],
            "best_fitness_per_generation": [float(x) for x in self.ga.best_fitness_per_generation],
            "history": [
                {"genes": r.genes.tolist(), "fitness": r.fitness.tolist()} for r in self.ga.history
            ],
            "episodes_requested": self.episodes_requested,
            "episodes_simulated": self.episodes_simulated,
            "simulated_seconds": self.simulated_seconds,
            "wall_seconds": self.wall_seconds,
            "simulation_wall_seconds": self.simulation_wall_seconds,
        }


def tune(
    velocity: float,
    fitness: str = "balance",
    *,
    config: GAConfig | None = None,
    seed: int = 0,
    episode_seed: int = 0,
    num_threads: int = 0,
    progress: bool = False,
    batch: Callable[..., tuple[np.ndarray, list[dict[str, Any]]]] | None = None,
    use_cache: bool = True,
    **env_kwargs: Any,
) -> TuningResult:
    """Runs the thesis GA (Table 5.1 by default) for one commanded velocity and fitness.

    The chromosome is step height (m) and step frequency (Hz), 5 bits each (§5.2); the step
    size follows from eq. 5.1, ``l_s = v / f``, and offspring whose step size leaves
    [0.01, 0.25] m (eq. 5.2) are discarded (§2.3). Each individual is one ``QuadTrot-v0``
    episode with its parameters held constant and the virtual aid on (unless
    ``virtual_aid=False`` is passed), lasting 7.5 s: six steps at the slowest frequency
    (§5.4.2). ``batch`` (e.g. a Ray :class:`quadgait_env.parallel.PopulationEvaluator`)
    runs the episodes of each generation; the result does not depend on it. With
    ``use_cache=False`` every requested episode is simulated (a repeated chromosome must then
    reproduce its fitness bit for bit, else ``RuntimeError``).
    """
    if not (math.isfinite(velocity) and 0 < velocity <= 1.0):
        raise ValueError(f"velocity = {velocity!r} is invalid: expected a number in (0, 1] m/s")
    for key in ("action_params", "target_velocity", "fitness"):
        if key in env_kwargs:
            raise ValueError(
                f"{key} cannot be passed to tune(): the GA's genes are (step_height, "
                "step_frequency) and velocity/fitness are its own arguments"
            )
    config = config or GAConfig()
    evaluator = CachedEvaluator(
        velocity,
        fitness,
        episode_seed,
        num_threads,
        dict(env_kwargs),
        use_cache=use_cache,
        batch=batch,
    )
    start = time.perf_counter()
    result = run(
        evaluator,
        THESIS_GENES,
        config,
        seed=seed,
        feasible=step_size_constraint(velocity, 1, *STEP_SIZE_RANGE),
        progress=progress,
    )
    wall = time.perf_counter() - start
    return TuningResult(
        velocity=velocity,
        fitness=fitness,
        ga=result,
        best_info=evaluator.info(result.best_params),
        episodes_requested=evaluator.episodes_requested,
        episodes_simulated=evaluator.episodes_simulated,
        simulated_seconds=evaluator.simulated_seconds,
        wall_seconds=wall,
        simulation_wall_seconds=evaluator.simulation_wall,
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Tune a trot with the thesis GA (§5.2-5.5).")
    parser.add_argument("--velocity", type=float, required=True, help="commanded velocity, m/s")
    parser.add_argument("--fitness", choices=("balance", "energy", "weighted"), default="balance")
    parser.add_argument("--generations", type=int, default=20)
    parser.add_argument("--population", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0, help="GA seed")
    parser.add_argument("--no-aid", action="store_true", help="evaluate without the walking aid")
    parser.add_argument("--json", help="write the full result to this file")
    args = parser.parse_args(argv)
    try:
        config = GAConfig(population=args.population, generations=args.generations)
        result = tune(
            args.velocity,
            args.fitness,
            config=config,
            seed=args.seed,
            progress=True,
            virtual_aid=not args.no_aid,
        )
    except ValueError as exc:
        parser.error(str(exc))
    print(
        f"v = {args.velocity} m/s, {args.fitness}: step frequency {result.step_frequency:.4f} Hz, "
        f"step height {result.step_height:.4f} m, step size {result.step_size:.4f} m, "
        f"fitness {result.ga.best_fitness:.4g} "
        f"({result.episodes_simulated} of {result.episodes_requested} episodes simulated, "
        f"{result.wall_seconds:.1f} s)"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result.to_dict(), f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
