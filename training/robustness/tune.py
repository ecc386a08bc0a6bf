"""CMA-ES on the QuadCPG-v0 return: (c) the constant gait (f, B, h_s) re-tuned on one
condition, and (d) the reflex controller's base gait and gains tuned with randomisation over
all conditions — evolution with feedback.

Both use ``cma`` through :class:`quadgait_env.cmaes.CMAES` (seeded, bounded, ask/tell, box
[-1, 1] in normalised parameter units: :data:`quadgait_env.reflex.PARAMETERS` mapped
linearly). Fitness of a candidate (minimised) = minus its mean QuadCPG-v0 return over the
generation's episodes; every candidate of a generation sees the same episodes (common
random numbers: same reset seeds, same terrains), each generation new ones. A whole
population's episodes run as one native batch per condition and terrain.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from quadgait_env import reflex
from quadgait_env.cmaes import CMAES
from training.robustness.conditions import (
    GAIT_RANGE,
    RANDOMISATION,
    REFLEX_RESIDUAL_TOE,
    TASK,
    Condition,
    episode_groups,
)
from training.robustness.rollout import ConstantPolicy, make_env, run

#: Seeds of tuning episodes: generation g, episode j of an env group gets
#: ``TUNE_SEED + 1000 g + 100 group + j`` (evaluation uses :data:`EVAL_SEED` and up).
TUNE_SEED = 1_000_000
EVAL_SEED = 5_000_000


@dataclass(frozen=True)
class Budget:
    """A CMA-ES run's size: generations, episodes per candidate per condition, their
    duration (s), the initial step size (normalised units) and the seed."""

    generations: int
    episodes: int
    duration: float
    sigma0: float = 0.3
    seed: int = 0


def gait_params(unit: np.ndarray) -> dict[str, float]:
    """(f Hz, B m, h_s m) of a normalised 3-vector in the base-gait box of
    :data:`quadgait_env.reflex.PARAMETERS`."""
    full = np.concatenate([unit, -np.ones(len(reflex.GAIN_NAMES))])
    p = reflex.from_unit(full)
    return {k: p[k] for k in ("frequency", "step_length", "step_height")}


def gait_unit(gait: dict[str, float]) -> np.ndarray:
    """The normalised 3-vector of a gait (inverse of :func:`gait_params`)."""
    return reflex.to_unit(reflex.open_loop(**gait))[:3]


def constant_actions(gaits: Sequence[dict[str, float]], env_kwargs: dict[str, Any]) -> np.ndarray:
    """Normalised constant actions (len(gaits), 12) of open-loop gaits, through the env's
    ``open_loop_action`` (every leg alike, residual 0)."""
    from quadgait_env.envs.quadcpg import open_loop_action

    ranges = {k: env_kwargs[k] for k in (*GAIT_RANGE, "residual_toe") if k in env_kwargs}
    return np.array(
        [
            open_loop_action(g["frequency"], g["step_length"], g["step_height"], **ranges)
            for g in gaits
        ],
        dtype=np.float64,
    )


class PopulationRunner:
    """Runs a population's episodes on a set of conditions: one native batch per (condition,
    terrain) with ``popsize x episodes`` sub-envs, kept across generations."""

    def __init__(
        self,
        conditions: Sequence[Condition],
        popsize: int,
        budget: Budget,
        extra_kwargs: dict[str, Any],
        num_threads: int = 0,
    ) -> None:
        self.popsize = popsize
        self.groups: list[tuple[Any, dict[str, Any], int]] = []
        for cond in conditions:
            for kw, size in episode_groups(cond, budget.episodes, tuning=True):
                env_kw = {**TASK, **kw, **extra_kwargs, "episode_duration": budget.duration}
                env = make_env(popsize * size, num_threads, **env_kw)
                self.groups.append((env, env_kw, size))
        self.episodes = 0

    def returns(
        self, policy_for: Callable[[Any, dict[str, Any], int], Any], generation: int
    ) -> np.ndarray:
        """Mean return of each candidate (popsize,); ``policy_for(env, env_kwargs, size)``
        gives the batch policy of the population (rows candidate-major)."""
        total = np.zeros(self.popsize)
        count = 0
        for g, (env, env_kw, size) in enumerate(self.groups):
            seeds = [TUNE_SEED + 1000 * generation + 100 * g + j for j in range(size)]
            episodes = run(env, policy_for(env, env_kw, size), seeds * self.popsize)
            total += episodes.values["episode_return"].reshape(self.popsize, size).sum(axis=1)
            count += size
            self.episodes += self.popsize * size
        return total / count

    def close(self) -> None:
        for env, _, _ in self.groups:
            env.close()


def _optimise(
    dim: int,
    x0: np.ndarray,
    budget: Budget,
    runner_for: Callable[[int], PopulationRunner],
    policy_for: Callable[[np.ndarray], Callable[[Any, dict[str, Any], int], Any]],
    progress: Any = None,
) -> dict[str, Any]:
    es = CMAES(dim, seed=budget.seed, sigma0=budget.sigma0, x0=np.clip(x0, -1, 1).tolist())
    runner = runner_for(es.population_size)
    start = time.perf_counter()
    curve = []
    try:
        for g in range(budget.generations):
            x = es.ask()
            fitness = -runner.returns(policy_for(x), g)
            es.tell(fitness)
            curve.append({"best": float(-fitness.min()), "median": float(-np.median(fitness))})
            if progress is not None:
                progress.update(1)
                progress.set_postfix_str(f"return {curve[-1]['best']:.1f}")
    finally:
        runner.close()
    # The returned point: the CMA-ES mean of the last generation (re-evaluated by the
    # benchmark); the best single sample is noisier, being selected on the same episodes.
    mean = np.clip(np.asarray(es._es.mean, dtype=np.float64), -1.0, 1.0)
    best_x, best_f = es.best()
    return {
        "unit": mean.tolist(),
        "best_sample_unit": best_x.tolist(),
        "best_sample_return": -best_f,
        "curve": curve,
        "episodes": runner.episodes,
        "popsize": es.population_size,
        "budget": asdict(budget),
        "wall_seconds": time.perf_counter() - start,
    }


def tune_constant(
    condition: Condition,
    x0_gait: dict[str, float],
    budget: Budget,
    num_threads: int = 0,
    progress: Any = None,
) -> dict[str, Any]:
    """(c): CMA-ES over the constant gait (f, B, h_s) on ``condition``, from ``x0_gait``."""

    def policy_for(x: np.ndarray):
        gaits = [gait_params(u) for u in x]

        def make(env: Any, env_kw: dict[str, Any], size: int) -> ConstantPolicy:
            return ConstantPolicy(np.repeat(constant_actions(gaits, env_kw), size, axis=0))

        return make

    result = _optimise(
        3,
        gait_unit(x0_gait),
        budget,
        lambda popsize: PopulationRunner([condition], popsize, budget, GAIT_RANGE, num_threads),
        policy_for,
        progress,
    )
    result["gait"] = gait_params(np.asarray(result["unit"]))
    return result


def reflex_kwargs() -> dict[str, Any]:
    """Env keywords of the reflex controller: the gait range and the residual toe offset."""
    return {**GAIT_RANGE, "residual_toe": REFLEX_RESIDUAL_TOE}


def reflex_policy(env: Any, params: Any, num_envs: int) -> reflex.ReflexPolicy:
    """The reflex policy for ``env`` (its action ranges and observation layout)."""
    config = env.config
    amap = reflex.ActionMap.from_config(config)
    return reflex.ReflexPolicy(params, amap, config["observation_layout"], num_envs)


def tune_reflex(
    conditions: Sequence[Condition],
    x0_gait: dict[str, float],
    budget: Budget,
    num_threads: int = 0,
    progress: Any = None,
) -> dict[str, Any]:
    """(d): CMA-ES over the reflex controller's 13 parameters (base gait from ``x0_gait``,
    gains from a quarter of their range), every candidate scored on all ``conditions`` with
    the model randomisation :data:`~training.robustness.conditions.RANDOMISATION`."""
    x0 = reflex.to_unit(reflex.open_loop(**x0_gait))
    x0[3:] = -0.5

    def policy_for(x: np.ndarray):
        params = [reflex.from_unit(u) for u in x]

        def make(env: Any, env_kw: dict[str, Any], size: int) -> reflex.ReflexPolicy:
            rows = [p for p in params for _ in range(size)]
            return reflex_policy(env, rows, len(rows))

        return make

    extra = {**reflex_kwargs(), **RANDOMISATION}
    result = _optimise(
        len(reflex.PARAMETERS),
        x0,
        budget,
        lambda popsize: PopulationRunner(conditions, popsize, budget, extra, num_threads),
        policy_for,
        progress,
    )
    result["params"] = reflex.from_unit(np.asarray(result["unit"]))
    return result
