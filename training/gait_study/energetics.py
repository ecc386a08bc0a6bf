"""Part 2: the energetics of gait choice — for each gait of the CPG network (crawl, trot, pace,
bound) and each commanded speed, the lowest cost of transport CMA-ES finds, over several seeds.

Settings (stated in findings.md): the virtual aid **off**, 7.5 s constant-parameter episodes
reset with seed 0, decision space step height, step frequency, step size (eq. 5.2's
[0.01, 0.25] m), duty factor and stance height within the env's action bounds. A point is
**feasible** when the episode neither falls nor diverges and the achieved mean speed v̄ is
within 10 % of the command (|v̄ − v| / v ≤ 0.1). CMA-ES minimises the CoT of feasible points
and ``PENALTY + violation`` otherwise (violation = relative speed error beyond 10 %, plus 1
for a fall), so every feasible point beats every infeasible one; the cell's result is the
lowest CoT of all feasible points evaluated. CoT = P̄ / (m g v̄), m = 100 kg. The search
starts at :func:`initial_mean`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from quadgait_env.cmaes import CMAES
from quadgait_env.spec import to_action, to_params
from training.gait_study.common import Backend

GAITS = ("walk", "trot", "pace", "bound")
GAIT_LABELS = {"walk": "crawl (walk)", "trot": "trot", "pace": "pace", "bound": "bound"}
PARAMS = ("step_height", "step_frequency", "step_size", "duty_factor", "stance_height")
SPEED_TOLERANCE = 0.1
#: Fitness of an infeasible point before its violation is added (CoT is ~0.3-3 here).
PENALTY = 100.0


def score(infos: list[dict[str, Any]], v: float) -> tuple[np.ndarray, np.ndarray]:
    """CMA-ES fitness and feasibility of episode summaries at commanded speed ``v``."""
    fit, ok = [], []
    for info in infos:
        err = abs(info["mean_velocity"] - v) / v
        fell = bool(info["fell"] or info["diverged"])
        feasible = (not fell) and err <= SPEED_TOLERANCE
        ok.append(feasible)
        if feasible:
            fit.append(float(info["cost_of_transport"]))
        else:
            fit.append(PENALTY + max(0.0, err - SPEED_TOLERANCE) + (1.0 if fell else 0.0))
    return np.array(fit), np.array(ok)


#: Achieved speed over the kinematic l_s · f of the closed loop, ~1.2 (1.17 at the §4.2 trot,
#: up to ~1.4 at high frequency: the trunk coasts at touchdown). Only the initial guess uses it.
COAST = 1.2


def initial_mean(gait: str, v: float) -> np.ndarray:
    """CMA-ES's initial mean (normalised actions): 0.05 m step height, 0.5 m stance, the
    gait's §4.2 duty factor (crawl 0.75, else 0.5), and a frequency and step size whose
    kinematic speed times :data:`COAST` is ``v`` (1.6 Hz unless the step size would exceed
    0.22 m), so that the search starts near the speed constraint."""
    f = float(np.clip(max(1.6, v / (COAST * 0.22)), 0.8, 2.5))
    ls = float(np.clip(v / (COAST * f), 0.01, 0.25))
    duty = 0.75 if gait == "walk" else 0.5
    return to_action(np.array([0.05, f, ls, duty, 0.5]), PARAMS)


def run_cell(
    gait: str,
    v: float,
    seed: int,
    backend: Backend,
    *,
    popsize: int,
    gens: int,
    episode: dict[str, Any],
) -> dict[str, Any]:
    """One CMA-ES run (``seed``) for ``gait`` at commanded speed ``v``."""
    kwargs = dict(
        target_velocity=v,
        gait=gait,
        action_params=list(PARAMS),
        virtual_aid=False,
        fitness="energy",
        **episode,
    )
    es = CMAES(len(PARAMS), seed=seed, popsize=popsize, x0=initial_mean(gait, v))
    best: dict[str, Any] | None = None
    feasible_count = 0
    for _ in range(gens):
        a = es.ask()
        _, infos = backend.evaluate(a, [0] * len(a), **kwargs)
        fit, ok = score(infos, v)
        es.tell(fit)
        feasible_count += int(ok.sum())
        for k in np.flatnonzero(ok):
            if best is None or fit[k] < best["cost_of_transport"]:
                best = {
                    "cost_of_transport": float(fit[k]),
                    "params": to_params(a[k], PARAMS).tolist(),
                    "mean_velocity": float(infos[k]["mean_velocity"]),
                    "fitness_energy": float(infos[k]["fitness_energy"]),
                }
    return {
        "gait": gait,
        "velocity": v,
        "seed": seed,
        "evaluations": es.evaluations,
        "feasible_evaluations": feasible_count,
        "best": best,
    }


def validate_cell(r: dict[str, Any]) -> None:
    """Checks a stored energetics cell (a best point, if any, is finite and feasible)."""
    b = r["best"]
    if b is not None:
        v = r["velocity"]
        if not (np.isfinite(b["cost_of_transport"]) and b["cost_of_transport"] > 0):
            raise ValueError("best CoT not finite and positive")
        if abs(b["mean_velocity"] - v) / v > SPEED_TOLERANCE + 1e-12:
            raise ValueError("best point outside the speed tolerance")
        if len(b["params"]) != len(PARAMS):
            raise ValueError("best params of the wrong size")


def summarise(cells: list[dict[str, Any]], speeds: list[float]) -> dict[str, Any]:
    """Per (gait, speed): median/min/max best CoT over seeds and the number of seeds that
    found a feasible gait; the cheapest gait per speed (median, among gaits feasible in a
    majority of seeds) and the speeds where it changes; the fastest sustained speed."""
    table: list[dict[str, Any]] = []
    for gait in GAITS:
        for v in speeds:
            runs = [c for c in cells if c["gait"] == gait and c["velocity"] == v]
            cots = [c["best"]["cost_of_transport"] for c in runs if c["best"] is not None]
            best_run = min(
                (c for c in runs if c["best"] is not None),
                key=lambda c: c["best"]["cost_of_transport"],
                default=None,
            )
            table.append(
                {
                    "gait": gait,
                    "velocity": v,
                    "seeds": len(runs),
                    "seeds_feasible": len(cots),
                    "cot_median": float(np.median(cots)) if cots else float("nan"),
                    "cot_min": float(np.min(cots)) if cots else float("nan"),
                    "cot_max": float(np.max(cots)) if cots else float("nan"),
                    "params": best_run["best"]["params"] if best_run else None,
                }
            )
    cheapest = []
    for v in speeds:
        rows = [r for r in table if r["velocity"] == v and sustained(r)]
        cheapest.append(min(rows, key=lambda r: r["cot_median"])["gait"] if rows else None)
    changes = [
        {
            "from_speed": speeds[i - 1],
            "to_speed": speeds[i],
            "from": cheapest[i - 1],
            "to": cheapest[i],
        }
        for i in range(1, len(speeds))
        if cheapest[i] != cheapest[i - 1] and cheapest[i] and cheapest[i - 1]
    ]
    sustained_speeds = [v for v, g in zip(speeds, cheapest, strict=True) if g is not None]
    return {
        "table": table,
        "cheapest": dict(zip([str(v) for v in speeds], cheapest, strict=True)),
        "changes": changes,
        "fastest_sustained": max(sustained_speeds) if sustained_speeds else None,
    }


def sustained(row: dict[str, Any]) -> bool:
    """Whether a majority of a cell's seeds found a feasible gait."""
    return row["seeds_feasible"] * 2 > row["seeds"]


def crossover(table: list[dict[str, Any]], a: str, b: str) -> float | None:
    """The lowest speed at which gait ``b`` becomes the cheaper of ``a`` and ``b``: where the
    difference of their median CoT changes sign, linearly interpolated between the grid speeds
    at which both are sustained; the grid speed itself where ``b`` is sustained and ``a`` is
    not (or at the first speed); ``None`` if ``b`` never is cheaper."""
    rows = {(r["gait"], r["velocity"]): r["cot_median"] for r in table if sustained(r)}
    speeds = sorted({r["velocity"] for r in table})
    prev = None
    for v in speeds:
        ca, cb = rows.get((a, v)), rows.get((b, v))
        if cb is None:
            prev = None
            continue
        if ca is None:
            return v
        d = cb - ca
        if d < 0:
            if prev is None:
                return v
            v0, d0 = prev
            return v0 + (v - v0) * d0 / (d0 - d)
        prev = (v, d)
    return None
