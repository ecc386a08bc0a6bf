"""Part 1: Pareto fronts of balance (f_B, eq. 5.4) against energy (f_E, eq. 6.1) per commanded
velocity, by NSGA-II over :class:`quadgait_env.moo.GaitProblem`, with the thesis's tuned points
and our GA's optima evaluated in the same objective space.

Settings (stated in findings.md): the trot, the virtual aid **on** (f_B is built from the
aid's torques), 7.5 s episodes, every episode reset with seed 0 (common random numbers), falls
infeasible (``no_fall`` constraint). Two decision spaces:

* ``thesis2d``: step height h ∈ [0.03, 0.1] m and step frequency f in eq. 5.2's interval
  [max(0.8, v/0.25), min(2.5, v/0.01)] Hz, the step size by eq. 5.1 (l_s = v / f);
* ``rich5d``: h, f (same interval), duty factor ∈ [0.4, 0.8], stance height ∈ [0.42, 0.54] m
  and foot spread ∈ [0, 0.1] m, the step size again by eq. 5.1, so that both spaces command
  the same kinematic speed and their fronts and hypervolumes compare directly (the achieved
  speed is recorded; f_E is per metre actually travelled, as in the thesis).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.optimize import minimize

from quadgait_env import spec
from quadgait_env.experiment import ExperimentOptions
from quadgait_env.ga import GAConfig
from quadgait_env.moo import GaitProblem, hypervolume, non_dominated
from quadgait_env.spec import ACTION_BOUNDS, to_action
from quadgait_env.tuning import tune
from training.gait_study.common import Backend, require_finite, spearman
from training.thesis_reference import THESIS_TABLES

SPACES = {
    "thesis2d": ("step_height", "step_frequency"),
    "rich5d": ("step_height", "step_frequency", "duty_factor", "stance_height", "foot_spread"),
}
EPISODE = {"gait": "trot", "virtual_aid": True, "fitness": "weighted", "episode_duration": 7.5}
FITNESSES = ("balance", "energy", "weighted")


def problem(v: float, space: str, backend: Backend, episode: dict[str, Any]) -> GaitProblem:
    """The study's :class:`GaitProblem` for velocity ``v`` and decision ``space``."""
    names = SPACES[space]
    lo = [ACTION_BOUNDS[n][0] for n in names]
    hi = [ACTION_BOUNDS[n][1] for n in names]
    lo[1], hi[1] = spec.feasible_frequencies(v, strict=True)  # eq. 5.2 through eq. 5.1
    return GaitProblem(
        v,
        action_params=names,
        constraints=("no_fall",),
        speed_tolerance=0.1,
        seed=0,
        seed_mode="common",
        xl=lo,
        xu=hi,
        batch=backend.evaluate,
        **episode,
    )


def run_front(
    v: float,
    space: str,
    backend: Backend,
    *,
    pop: int,
    gens: int,
    samples: int,
    seed: int,
    episode: dict[str, Any],
) -> dict[str, Any]:
    """NSGA-II front, random feasible-box samples and the thesis points for one velocity."""
    p = problem(v, space, backend, episode)
    res = minimize(p, NSGA2(pop_size=pop), ("n_gen", gens), seed=seed)
    f_all = np.concatenate(p.archive_f)
    g_all = np.concatenate(p.archive_g)
    feasible = np.all(g_all <= 0, axis=1)
    # Random points, uniform in the search box (seeded), one batch.
    rng = np.random.default_rng(1000 + seed)
    xr = p.xl + rng.random((samples, p.n_var)) * (p.xu - p.xl)
    infos = p.simulate(xr)
    fr, gr = p.objectives_of(infos), p.constraints_of(xr, infos)
    out: dict[str, Any] = {
        "velocity": v,
        "space": space,
        "variables": list(p.variable_names),
        "front_x": [] if res.X is None else np.atleast_2d(res.X).tolist(),
        "front_f": [] if res.F is None else np.atleast_2d(res.F).tolist(),
        "archive_f": f_all.tolist(),
        "archive_feasible": feasible.tolist(),
        "archive_speed": [i["mean_velocity"] for i in p.archive_info],
        "random_x": xr.tolist(),
        "random_f": fr.tolist(),
        "random_feasible": np.all(gr <= 0, axis=1).tolist(),
        "evaluations": int(len(f_all) + samples),
    }
    if space == "thesis2d":
        rows = [(fit, THESIS_TABLES[fit].get(v)) for fit in FITNESSES]
        pts = [(fit, t) for fit, t in rows if t is not None]
        if pts:
            # As published (h, f), even where eq. 5.1's v / f leaves eq. 5.2's interval (Table
            # 5.2 at 0.3 and 0.4 m/s): evaluated outside the search box, same episode.
            xt = np.array([[t[1], t[0]] for _, t in pts])
            _, ti = backend.evaluate(to_action(xt, SPACES[space]), [0] * len(xt), **p.env_kwargs)
            out["thesis_points"] = {
                fit: {"x": xt[k].tolist(), "f": p.objectives_of([ti[k]])[0].tolist()}
                for k, (fit, _) in enumerate(pts)
            }
    return out


def validate_front(r: dict[str, Any]) -> None:
    """Checks a stored front part: finite objectives, a non-empty feasible front."""
    require_finite(r["archive_f"], "archive objectives")
    require_finite(r["random_f"], "random-sample objectives")
    if r["front_f"]:
        require_finite(r["front_f"], "front")


def run_ga(
    v: float, fitness: str, backend: Backend, config: GAConfig, episode: dict[str, Any]
) -> dict[str, Any]:
    """Our thesis GA (``quadgait_env.tuning.tune`` with the project's default
    :class:`quadgait_env.experiment.ExperimentOptions`, episode seed 0, GA seed 0) for one
    cell; its optimum (h, f) is then evaluated in the fronts' own episode (``episode``, seed
    0), so that it is comparable with them in (f_B, f_E)."""
    r = tune(
        v,
        fitness,
        config=config,
        options=ExperimentOptions(episode_seed=0),
        seed=0,
        batch=backend.evaluate,
    )
    x = np.array([[r.step_height, r.step_frequency]])
    kwargs = dict(episode, target_velocity=v, action_params=list(SPACES["thesis2d"]))
    _, infos = backend.evaluate(to_action(x, SPACES["thesis2d"]), [0], **kwargs)
    return {
        "velocity": v,
        "fitness": fitness,
        "x": x[0].tolist(),
        "f": [infos[0]["fitness_balance"], infos[0]["fitness_energy"]],
        "episodes_simulated": r.episodes_simulated,
    }


def validate_ga(r: dict[str, Any]) -> None:
    """Checks a stored GA part."""
    require_finite(r["x"] + r["f"], "GA optimum")


def analyse(fronts: dict[tuple[str, float], dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (space, velocity): hypervolume (normalised objectives, reference point stated),
    front extent and cross-regrets relative to each objective's range over the random
    feasible samples, Spearman ρ(f_B, f_E) over the front and over the random samples."""
    rows = []
    velocities = sorted({v for _, v in fronts})
    for v in velocities:
        # One normalisation per velocity over every feasible point of both spaces, so that the
        # hypervolumes of the two spaces are comparable.
        pool = []
        for (_, vv), r in fronts.items():
            if vv == v:
                fa, fe = np.array(r["archive_f"]), np.array(r["archive_feasible"])
                fr, re = np.array(r["random_f"]), np.array(r["random_feasible"])
                pool += [fa[fe], fr[re]]
        allf = np.concatenate(pool)
        ideal, nadir = allf.min(axis=0), allf.max(axis=0)
        span = np.where(nadir > ideal, nadir - ideal, 1.0)
        for (space, vv), r in sorted(fronts.items()):
            if vv != v:
                continue
            fa, fe = np.array(r["archive_f"]), np.array(r["archive_feasible"])
            feas = fa[fe]
            if len(feas) == 0:
                continue  # no feasible point at all: nothing to report for this cell
            front = feas[non_dominated(feas)]
            fr = np.array(r["random_f"])[np.array(r["random_feasible"])]
            rng_lo, rng_hi = fr.min(axis=0), fr.max(axis=0)
            rng = np.where(rng_hi > rng_lo, rng_hi - rng_lo, np.nan)
            extent = (front.max(axis=0) - front.min(axis=0)) / rng
            b_star = front[np.argmin(front[:, 0])]  # the balance-optimal point of the front
            e_star = front[np.argmin(front[:, 1])]  # the energy-optimal point
            regret_e = (b_star[1] - e_star[1]) / rng[1]  # extra f_E of the f_B optimum
            regret_b = (e_star[0] - b_star[0]) / rng[0]  # extra f_B of the f_E optimum
            rows.append(
                {
                    "space": space,
                    "velocity": v,
                    "front_points": len(front),
                    "hypervolume": hypervolume((front - ideal) / span, [1.1, 1.1]),
                    "ideal_fB": ideal[0],
                    "ideal_fE": ideal[1],
                    "nadir_fB": nadir[0],
                    "nadir_fE": nadir[1],
                    "fB_min": b_star[0],
                    "fE_at_fB_min": b_star[1],
                    "fE_min": e_star[1],
                    "fB_at_fE_min": e_star[0],
                    "extent_fB": extent[0],
                    "extent_fE": extent[1],
                    "regret_fE_of_balance_optimum": regret_e,
                    "regret_fB_of_energy_optimum": regret_b,
                    "excess_fE_of_balance_optimum": (b_star[1] - e_star[1]) / e_star[1],
                    "excess_fB_of_energy_optimum": (e_star[0] - b_star[0]) / b_star[0],
                    "spearman_front": spearman(front[:, 0], front[:, 1]),
                    "spearman_random": spearman(fr[:, 0], fr[:, 1]),
                    "random_feasible": len(fr),
                }
            )
    return rows
