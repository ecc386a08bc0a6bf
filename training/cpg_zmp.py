"""The hybrid CPG–ZMP reference (the thesis's future work b) against the pure CPG.

``python -m training.cpg_zmp --out DIR [--quick]``

Both reference modes are tuned at the thesis's nine speeds, for energy fitness with the aid
on and off and for balance fitness with the aid on (f_B is built from the aid's torques, so it
is zero without it), twice at equal budget per mode:

* **ga** — the thesis GA (Table 5.1: population 20, 20 generations, 5-bit step height and
  frequency genes, eq. 5.2's first generation, six-step windows); the hybrid's own parameters
  stay at their defaults (full correction, z_c = 0.5 m, 1 s preview);
* **cmaes** — CMA-ES (``quadgait_env.cmaes``) on 400 episodes of 7.5 s over eq. 5.2's
  feasible box, with the hybrid's gain and LIPM height as two more ``action_params``
  (``zmp_gain`` in [0, 2], ``lipm_height`` in [0.3, 0.8] m): the pure CPG tunes (h_s, f), the
  hybrid (h_s, f, zmp_gain, lipm_height), through ``evaluate`` like any other parameter.

Each tuned gait is then walked 20 s without the aid (``simulate``: RMS roll and pitch after
5 s, the ZMP's support margin, f_E, falls) and scored on the robustness conditions (flat, 1 and
2 cm RMS bumps, a 0.1 rad slope, 300 N pushes; aid off, seeded).

Outputs: ``cpg_zmp.csv`` (one row per tuned cell), ``cpg_zmp.md`` (criteria first, then the
tables and verdicts), ``cpg_zmp_trajectories.png`` (ZMP and trunk-centre paths over the
support polygons of the §4.2 trot and crawl, pure and hybrid) and ``cells/*.json`` (a rerun
with the same settings reuses them: an interrupted run resumes).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from quadgait_env.evaluation import evaluate_groups
from quadgait_env.experiment import ExperimentOptions
from quadgait_env.ga import GAConfig
from quadgait_env.results import HelpFormatter, check_out_dir, write_atomic
from quadgait_env.tuning import tune
from training.findings import share_verdict

VELOCITIES = (0.0125, 0.025, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
QUICK_VELOCITIES = (0.05, 0.6)
REFERENCES = ("cpg", "cpg_zmp")
#: (fitness, aid) pairs tuned.
TASKS = (("energy", True), ("energy", False), ("balance", True))
#: Robustness conditions: QuadTrot-v0 keywords, aid off.
CONDITIONS = {
    "flat": {},
    "rough_1cm": {"terrain": "rough", "terrain_rms": 0.01},
    "rough_2cm": {"terrain": "rough", "terrain_rms": 0.02},
    "slope": {"terrain": "slope", "terrain_angle": 0.1},
    "push": {"push_force": 300.0, "push_duration": 0.1, "push_interval": (2.0, 4.0)},
}
#: A verdict holds when the hybrid is better at ≥ this fraction of the speeds.
HOLDS = 7 / 9


METHODS = ("ga", "cmaes")
#: The hybrid's own tuned parameters (``QuadTrot-v0`` action parameters).
HYBRID_PARAMS = ("zmp_gain", "lipm_height")


def cell_name(v: float, fitness: str, aid: bool, reference: str, method: str = "ga") -> str:
    tag = f"v{v:g}_{fitness}_aid{'on' if aid else 'off'}_{reference}".replace(".", "p")
    return tag if method == "ga" else f"{tag}_{method}"


def action_names(reference: str, method: str) -> tuple[str, ...]:
    """The tuned parameters: step height and frequency, plus the hybrid's own under CMA-ES."""
    extra = HYBRID_PARAMS if (reference == "cpg_zmp" and method == "cmaes") else ()
    return ("step_height", "step_frequency", *extra)


def tune_cmaes_cell(
    v: float, fitness: str, aid: bool, reference: str, budget: int, num_threads: int = 0
) -> dict:
    """CMA-ES over eq. 5.2's feasible box (and the hybrid's parameters) on ``budget`` episodes
    of seed 0 (common random numbers, as the GA's)."""
    from quadgait_env import cmaes, evaluate
    from quadgait_env.spec import feasible_action_box, to_params

    names = action_names(reference, "cmaes")
    low, high = feasible_action_box(v, names)
    kw = dict(
        target_velocity=v,
        fitness=fitness,
        virtual_aid=aid,
        action_params=list(names),
        reference=reference,
    )
    t0 = time.perf_counter()

    def batch(actions: np.ndarray) -> np.ndarray:
        f, _ = evaluate(
            actions, normalized=True, seed=0, seeds="common", num_threads=num_threads, **kw
        )
        return f

    es = cmaes.run(batch, len(names), budget_episodes=budget, seed=0, low=low, high=high)
    action, best = es.best()
    params = to_params(np.asarray(action)[None], names)[0]
    _, (info,) = evaluate(
        np.asarray(action)[None], normalized=True, seed=0, num_threads=num_threads, **kw
    )
    tuned = dict(zip(names, (float(x) for x in params), strict=True))
    return {
        "velocity": v,
        "fitness": fitness,
        "aid": aid,
        "reference": reference,
        "method": "cmaes",
        "step_height": tuned["step_height"],
        "step_frequency": tuned["step_frequency"],
        "step_size": v / tuned["step_frequency"],
        "zmp_gain": tuned.get("zmp_gain"),
        "lipm_height": tuned.get("lipm_height"),
        "fitness_value": float(best),
        "fitness_balance": float(info["fitness_balance"]),
        "fitness_energy": float(info["fitness_energy"]),
        "episodes_simulated": es.evaluations,
        "wall_seconds": time.perf_counter() - t0,
    }


def tune_cell(v: float, fitness: str, aid: bool, reference: str, generations: int) -> dict:
    t0 = time.perf_counter()
    result = tune(
        v,
        fitness,
        config=GAConfig(generations=generations),
        options=ExperimentOptions(virtual_aid=aid),
        reference=reference,
    )
    return {
        "velocity": v,
        "fitness": fitness,
        "aid": aid,
        "reference": reference,
        "method": "ga",
        "step_height": result.step_height,
        "step_frequency": result.step_frequency,
        "step_size": result.step_size,
        "zmp_gain": None,
        "lipm_height": None,
        "fitness_value": float(result.ga.best_fitness),
        "fitness_balance": float(result.best_info["fitness_balance"]),
        "fitness_energy": float(result.best_info["fitness_energy"]),
        "episodes_simulated": result.episodes_simulated,
        "wall_seconds": time.perf_counter() - t0,
    }


def hybrid_keywords(cell: dict) -> dict[str, float]:
    """The tuned hybrid parameters of ``cell`` as keywords (none: the defaults)."""
    return {k: cell[k] for k in HYBRID_PARAMS if cell.get(k) is not None}


def walk(cell: dict, duration: float = 20.0) -> dict:
    """The tuned gait 20 s without the aid: tilt, ZMP margin, f_E, fall."""
    from quadgait_env import simulate

    r = simulate(
        "trot",
        step_height=cell["step_height"],
        step_frequency=cell["step_frequency"],
        step_size=min(cell["step_size"], 0.5),
        duration=duration,
        hold_until_locked=False,
        reset_noise=0.01,
        reference=cell["reference"],
        **hybrid_keywords(cell),
    )
    k = r.time >= 5.0
    margin = r.support_margin[k]
    margin = margin[np.isfinite(margin)]
    distance = r.final_base_position[0] - r.base_position[0, 0]
    return {
        "fell": bool(r.fell),
        "rms_roll": float(np.sqrt(np.mean(r.roll_pitch_yaw[k, 0] ** 2))) if k.any() else None,
        "rms_pitch": float(np.sqrt(np.mean(r.roll_pitch_yaw[k, 1] ** 2))) if k.any() else None,
        "min_margin": float(margin.min()) if margin.size else None,
        "mean_margin": float(margin.mean()) if margin.size else None,
        "inside": float(np.mean(margin > 0.0)) if margin.size else None,
        "f_E_walk": float(r.energy / max(distance, 0.005 * r.simulated_time)),
        "speed": float(distance / r.simulated_time),
    }


def robustness(cells: list[dict], seeds: int, duration: float = 20.0) -> dict[str, dict[str, Any]]:
    """Falls and median speed of every tuned energy gait (aid on when tuned) per condition,
    aid off, ``seeds`` seeded 20 s episodes each (one native batch)."""
    picked = [c for c in cells if c["fitness"] == "energy" and c["aid"]]
    groups, keys = [], []
    for c in picked:
        method = c.get("method", "ga")
        names = action_names(c["reference"], method)
        row = [c[n] for n in names]
        for name, kw in CONDITIONS.items():
            groups.append(
                dict(
                    params=np.tile([row], (seeds, 1)),
                    target_velocity=c["velocity"],
                    virtual_aid=False,
                    fitness="energy",
                    episode_duration=duration,
                    seed=0,
                    reference=c["reference"],
                    action_params=list(names),
                    **kw,
                )
            )
            keys.append((cell_name(c["velocity"], "energy", True, c["reference"], method), name))
    out: dict[str, dict[str, Any]] = {}
    for (cell, name), (_, infos) in zip(keys, evaluate_groups(groups), strict=True):
        out.setdefault(cell, {})[name] = {
            "falls": int(sum(i["fell"] for i in infos)),
            "episodes": len(infos),
            "median_speed": float(np.median([i["mean_velocity"] for i in infos])),
        }
    return out


def trajectories(path: Path) -> None:
    """ZMP and trunk-centre paths over the support polygons, §4.2 trot and crawl."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from quadgait_env import simulate

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex="col")
    for col, gait in enumerate(("trot", "walk")):
        for row, reference in enumerate(REFERENCES):
            r = simulate(gait, duration=8.0, reference=reference)
            k = (r.time >= 6.0) & (r.time <= 8.0)
            ax = axes[row, col]
            toes = r.toe_world[k]
            loaded = r.foot_force[k, :, 2] > 1.0
            for i in range(0, int(k.sum()), 10):
                pts = toes[i][loaded[i]][:, :2]
                if len(pts) >= 2:
                    order = np.argsort(np.arctan2(*(pts - pts.mean(0)).T[::-1]))
                    ring = np.vstack([pts[order], pts[order][:1]])
                    ax.plot(ring[:, 0], ring[:, 1], color="0.85", lw=0.6)
            ax.plot(r.zmp[k, 0], r.zmp[k, 1], label="ZMP (measured)", lw=1.2)
            ax.plot(r.base_position[k, 0], r.base_position[k, 1], label="trunk centre", lw=1.2)
            margin = r.support_margin[k]
            ax.set_title(
                f"{'crawl' if gait == 'walk' else gait}, {reference}: min margin "
                f"{np.nanmin(margin) * 100:.1f} cm",
                fontsize=9,
            )
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_ylabel("y (m)")
            if row == 1:
                ax.set_xlabel("x (m)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("ZMP and trunk centre over the support polygons (toe points, grey), 6–8 s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(x: Any, fmt: str) -> str:
    return "–" if x is None else format(x, fmt)


def _method_section(cells: list[dict], robust: dict, velocities, method: str) -> list[str]:
    """The tuned-gait table and the verdicts of one tuning method."""
    mine = [c for c in cells if c.get("method", "ga") == method]
    by = {(c["velocity"], c["fitness"], c["aid"], c["reference"]): c for c in mine}
    title = {
        "ga": "Thesis GA (h_s, f; hybrid parameters at their defaults)",
        "cmaes": "CMA-ES (h_s, f; the hybrid also tunes zmp_gain and lipm_height)",
    }[method]
    lines = [
        f"## {title}",
        "",
        "| v (m/s) | task | reference | f (Hz) | h_s (m) | zmp_gain | z_c (m) | fitness "
        "| RMS roll / pitch (rad) | min / mean margin (m) | f_E walked (J/m) | fell |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in mine:
        w = c["walk"]
        lines.append(
            f"| {c['velocity']:g} | {c['fitness']}, aid {'on' if c['aid'] else 'off'} "
            f"| {c['reference']} | {c['step_frequency']:.3f} | {c['step_height']:.4f} "
            f"| {_fmt(c.get('zmp_gain'), '.2f')} | {_fmt(c.get('lipm_height'), '.3f')} "
            f"| {c['fitness_value']:.4g} "
            f"| {_fmt(w['rms_roll'], '.4f')} / {_fmt(w['rms_pitch'], '.4f')} "
            f"| {_fmt(w['min_margin'], '.3f')} / {_fmt(w['mean_margin'], '.3f')} "
            f"| {w['f_E_walk']:.0f} | {'yes' if w['fell'] else 'no'} |"
        )

    def better(fitness: str, aid: bool, score) -> tuple[int, int]:
        n = wins = 0
        for v in velocities:
            a, b = by.get((v, fitness, aid, "cpg")), by.get((v, fitness, aid, "cpg_zmp"))
            if a is None or b is None:
                continue
            sa, sb = score(a), score(b)
            if sa is None or sb is None:
                continue
            n += 1
            wins += sb < sa
        return wins, n

    def tilt(c: dict) -> float | None:
        w = c["walk"]
        return None if w["rms_roll"] is None else max(w["rms_roll"], w["rms_pitch"])

    checks = [
        (
            "(1) ZMP further inside",
            better("energy", True, lambda c: -(c["walk"]["min_margin"] or -1e9)),
        ),
        (
            "(2) lower f_B (balance, aid on)",
            better("balance", True, lambda c: c["fitness_balance"]),
        ),
        ("(3) lower f_E (energy, aid on)", better("energy", True, lambda c: c["fitness_energy"])),
        ("(3) lower f_E (energy, aid off)", better("energy", False, lambda c: c["fitness_energy"])),
        ("(4) lower RMS roll and pitch", better("energy", True, tilt)),
    ]
    lines += ["", f"Verdicts ({method}):", ""]
    for name, (wins, n) in checks:
        lines.append(
            f"- {name}: hybrid better at {wins} of {n} speeds — "
            f"**{share_verdict(wins, n, HOLDS)}**."
        )
    falls = {ref: 0 for ref in REFERENCES}
    episodes = {ref: 0 for ref in REFERENCES}
    suffix = "" if method == "ga" else f"_{method}"
    for cell, conds in robust.items():
        if not cell.endswith(suffix) or (method == "ga" and cell.endswith("_cmaes")):
            continue
        ref = "cpg_zmp" if "cpg_zmp" in cell else "cpg"
        for r in conds.values():
            falls[ref] += r["falls"]
            episodes[ref] += r["episodes"]
    lines.append(
        f"- (5) falls over the robustness conditions: pure {falls['cpg']}/{episodes['cpg']}, "
        f"hybrid {falls['cpg_zmp']}/{episodes['cpg_zmp']} — "
        f"**{'holds' if falls['cpg_zmp'] <= falls['cpg'] else 'does not hold'}**."
    )
    return lines + [""]


def report(cells: list[dict], robust: dict, velocities: tuple[float, ...], budget: int) -> str:
    lines = [
        "# Hybrid CPG–ZMP reference against the pure CPG",
        "",
        "Generated by `python -m training.cpg_zmp`.",
        "",
        "## Criteria (stated before the numbers)",
        "",
        "- Equal budget per method: the thesis GA (same population, generations, genes and "
        "seed) tunes step height and frequency of both reference modes, the hybrid's own "
        f"parameters at their defaults; CMA-ES ({budget} episodes of 7.5 s, seed 0, eq. 5.2's "
        "feasible box) tunes (h_s, f) for the pure CPG and (h_s, f, zmp_gain, lipm_height) "
        "for the hybrid.",
        "- Each tuned gait walks 20 s without the aid (`simulate`); from 5 s on: RMS roll and "
        "pitch, the ZMP's support margin (signed distance to the support polygon, m; a "
        "two-point hull counts as outside), f_E = energy / distance (J/m).",
        f"- A comparison *holds* when the hybrid is better at ≥ {HOLDS:.0%} of the speeds "
        "(7 of 9), *partly* at ≥ half of that, else *does not hold*.",
        "- (1) ZMP inside: the hybrid's minimum support margin is higher (energy, aid on);",
        "  (2) f_B: the balance-tuned hybrid's f_B is lower; (3) f_E: the energy-tuned "
        "hybrid's f_E is lower (aid on and off); (4) tilt: the energy-tuned hybrid's RMS roll "
        "and pitch are both lower; (5) falls: over the robustness conditions the hybrid falls "
        "no more often.",
        "- No reading of the physics makes untuned gaits fall as the thesis says "
        "(`docs/falls.md`), so there is no falling preset to tune under.",
        "",
    ]
    for method in METHODS:
        lines += _method_section(cells, robust, velocities, method)
    lines += ["## Robustness (energy-tuned gaits, aid off)", ""]
    lines.append("| cell | " + " | ".join(CONDITIONS) + " |")
    lines.append("|---|" + "---|" * len(CONDITIONS))
    for cell, conds in sorted(robust.items()):
        lines.append(
            f"| {cell} | "
            + " | ".join(
                f"{conds[n]['falls']}/{conds[n]['episodes']}, {conds[n]['median_speed']:.2f}"
                for n in CONDITIONS
            )
            + " |"
        )
    return "\n".join(lines) + "\n"


def write_csv(cells: list[dict], path: Path) -> None:
    rows = [{**{k: v for k, v in c.items() if k != "walk"}, **c["walk"]} for c in cells]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    write_atomic(path, buf.getvalue())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Tunes the pure CPG and the hybrid CPG-ZMP reference with the thesis GA "
        "at equal budget and compares tilt, ZMP margin, f_B, f_E and falls.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--out", required=True, help="Output folder; created if missing, resumable."
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="2 speeds, 3 generations, 8 CMA-ES episodes, 2 seeds, 10 s walks (seconds).",
    )
    parser.add_argument("--no-progress", action="store_true", help="Hide the progress bar.")
    args = parser.parse_args(argv)
    try:
        out = check_out_dir(args.out)
    except ValueError as exc:
        parser.error(str(exc))
    velocities = QUICK_VELOCITIES if args.quick else VELOCITIES
    generations, seeds, budget = (3, 2, 8) if args.quick else (20, 10, 400)
    #: Walks and robustness episodes, s (the tilt and margin are read from 5 s on).
    duration = 10.0 if args.quick else 20.0
    meta = {
        "velocities": list(velocities),
        "generations": generations,
        "seeds": seeds,
        "cmaes_budget": budget,
        "duration": duration,
    }
    meta_path = out / "run.json"
    if meta_path.exists() and json.loads(meta_path.read_text()) != meta:
        parser.error(f"{out} holds a run with other settings ({meta_path}); use another --out")
    write_atomic(meta_path, json.dumps(meta))
    (out / "cells").mkdir(exist_ok=True)
    from tqdm import tqdm

    t0 = time.perf_counter()
    todo = [
        (v, f, a, r, m) for m in METHODS for v in velocities for f, a in TASKS for r in REFERENCES
    ]
    cells = []
    for v, fitness, aid, reference, method in tqdm(todo, desc="cells", disable=args.no_progress):
        path = out / "cells" / f"{cell_name(v, fitness, aid, reference, method)}.json"
        if path.exists():
            cell = json.loads(path.read_text())
        else:
            if method == "ga":
                cell = tune_cell(v, fitness, aid, reference, generations)
            else:
                cell = tune_cmaes_cell(v, fitness, aid, reference, budget)
            cell["walk"] = walk(cell, duration)
            write_atomic(path, json.dumps(cell))
        cells.append(cell)
    robust_path = out / "robustness.json"
    if robust_path.exists():
        robust = json.loads(robust_path.read_text())
    else:
        robust = robustness(cells, seeds, duration)
        write_atomic(robust_path, json.dumps(robust))
    write_csv(cells, out / "cpg_zmp.csv")
    write_atomic(out / "cpg_zmp.md", report(cells, robust, velocities, budget))
    trajectories(out / "cpg_zmp_trajectories.png")
    print((out / "cpg_zmp.md").read_text())
    print(f"{time.perf_counter() - t0:.1f} s; outputs in {out}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
