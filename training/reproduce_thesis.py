"""Regenerates the thesis's GA results: Tables 5.2, 6.1 and 7.1, Figures 5.6–7.2, and the
no-aid validation the thesis promises (§1), from real runs of the simulator.

``python -m training.reproduce_thesis --out DIR [--quick]``

For each fitness (balance 5.4, energy 6.1, weighted 7.1) and each of the nine commanded
velocities, the thesis GA (Table 5.1) tunes step height and step frequency (step size by
eq. 5.1). Every finished (fitness, velocity) cell is written atomically to
``DIR/cells/``; an interrupted run resumes from the last finished cell. Then:

* ``DIR/table_5_2.csv``, ``table_6_1.csv``, ``table_7_1.csv`` (+ ``.md``): ours beside the
  thesis's;
* ``DIR/fig_*.png``: mean fitness per generation (Figs. 5.6, 6.1, 7.1 a–c) and trunk
  roll/pitch/yaw of the tuned gaits at 0.3 and 0.6 m/s (Figs. 5.7, 6.2, 7.2);
* ``DIR/no_aid_validation.csv``: every tuned set re-simulated without the aid;
* ``DIR/findings.md``: which of the thesis's observations hold here, from the data.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from quadgait_env.ga import GAConfig

VELOCITIES = (0.0125, 0.025, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
QUICK_VELOCITIES = (0.05, 0.3, 0.6)
FITNESSES = ("balance", "energy", "weighted")
TABLE_NAMES = {"balance": "table_5_2", "energy": "table_6_1", "weighted": "table_7_1"}
FIGURE_NUMBERS = {"balance": ("5.6", "5.7"), "energy": ("6.1", "6.2"), "weighted": ("7.1", "7.2")}
#: The thesis's published tables (velocity m/s: step frequency 1/s, step height m, step
#: size m), Tables 5.2, 6.1 and 7.1 — the reference our results are printed beside.
THESIS_TABLES: dict[str, dict[float, tuple[float, float, float]]] = {
    "balance": {
        0.0125: (0.8, 0.03, 0.0156),
        0.025: (1.1299, 0.0424, 0.0222),
        0.05: (0.8, 0.06, 0.0626),
        0.1: (1.1111, 0.04, 0.09),
        0.2: (0.8696, 0.08, 0.23),
        0.3: (1.1111, 0.09, 0.27),
        0.4: (1.0526, 0.07, 0.38),
        0.5: (2.451, 0.0941, 0.204),
        0.6: (2.5, 0.05, 0.24),
    },
    "energy": {
        0.0125: (0.8696, 0.03, 0.0144),
        0.025: (0.8, 0.03, 0.0312),
        0.05: (0.9091, 0.03, 0.055),
        0.1: (0.9542, 0.0324, 0.1048),
        0.2: (0.9524, 0.03, 0.21),
        0.3: (2.5, 0.03, 0.12),
        0.4: (2.5, 0.04, 0.16),
        0.5: (2.5, 0.06, 0.2),
        0.6: (2.5, 0.03, 0.24),
    },
    "weighted": {
        0.0125: (0.8, 0.03, 0.0156),
        0.025: (0.9091, 0.03, 0.0276),
        0.05: (0.9091, 0.03, 0.055),
        0.1: (0.8696, 0.03, 0.0114),
        0.2: (1.1111, 0.03, 0.18),
        0.3: (2.5, 0.04, 0.12),
        0.4: (2.5, 0.04, 0.16),
        0.5: (2.5, 0.04, 0.2),
        0.6: (2.5, 0.04, 0.24),
    },
}
FITNESS_UNITS = {"balance": "N·m", "energy": "J/m", "weighted": "N·m + J/m"}
SPEED_GROUPS = {
    "slow": (0.0125, 0.025, 0.05),
    "medium": (0.1, 0.2, 0.3),
    "high": (0.4, 0.5, 0.6),
}


def write_atomic(path: Path, text: str) -> None:
    """Writes ``text`` to ``path`` atomically (temporary file in the same folder + rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def cell_path(out: Path, fitness: str, velocity: float) -> Path:
    return out / "cells" / f"{fitness}_{velocity:g}.json"


def run_cells(
    out: Path, velocities, config: GAConfig, seed: int, progress: bool, use_cache: bool = True
) -> dict:
    """Runs (or loads, when already finished) every (fitness, velocity) GA cell."""
    from tqdm import tqdm

    from quadgait_env.tuning import tune

    cells: dict[tuple[str, float], dict[str, Any]] = {}
    todo = [(f, v) for f in FITNESSES for v in velocities]
    bar = tqdm(todo, desc="GA cells", unit="cell", disable=not progress)
    for fitness, velocity in bar:
        path = cell_path(out, fitness, velocity)
        bar.set_postfix(cell=f"{fitness} {velocity:g} m/s")
        if path.exists():
            cells[(fitness, velocity)] = json.loads(path.read_text())
            continue
        result = tune(velocity, fitness, config=config, seed=seed, use_cache=use_cache)
        record = result.to_dict()
        write_atomic(path, json.dumps(record))
        cells[(fitness, velocity)] = record
    return cells


def write_tables(out: Path, cells: dict, velocities) -> None:
    for fitness in FITNESSES:
        name = TABLE_NAMES[fitness]
        rows = []
        for v in velocities:
            c = cells[(fitness, v)]
            tf, th, ts = THESIS_TABLES[fitness][v]
            rows.append(
                [
                    v,
                    c["step_frequency"],
                    c["step_height"],
                    c["step_size"],
                    c["best_fitness"],
                    tf,
                    th,
                    ts,
                ]
            )
        header = [
            "velocity",
            "step_frequency",
            "step_height",
            "step_size",
            "fitness",
            "thesis_step_frequency",
            "thesis_step_height",
            "thesis_step_size",
        ]
        lines = [",".join(header)] + [",".join(f"{x:.12g}" for x in r) for r in rows]
        write_atomic(out / f"{name}.csv", "\n".join(lines) + "\n")
        md = [
            "| v (m/s) | f (1/s) | h_s (m) | l_s (m) | fitness "
            "| thesis f | thesis h_s | thesis l_s |",
            "|---|---|---|---|---|---|---|---|",
        ]
        md += ["| " + " | ".join(f"{x:.4g}" for x in r) + " |" for r in rows]
        write_atomic(out / f"{name}.md", "\n".join(md) + "\n")


def rollout_angles(fitness: str, velocity: float, params: tuple[float, float], aid: bool):
    """Trunk roll/pitch/yaw every 10 ms over one episode with constant tuned parameters (the
    same episode the GA scored: decisions every 10 ms with the same action change nothing)."""
    from quadgait_env.envs.quadtrot import QuadTrotEnv, to_action

    env = QuadTrotEnv(
        target_velocity=velocity,
        fitness=fitness,
        virtual_aid=aid,
        decision_interval=0.01,
        episode_duration=7.5,
    )
    obs, _ = env.reset(seed=0)
    action = to_action(np.array(params), env.action_params)
    t, angles = [0.0], [obs[1:4]]
    done = False
    while not done:
        obs, _, term, trunc, _ = env.step(action)
        t.append(t[-1] + env.dt)
        angles.append(obs[1:4])
        done = term or trunc
    return np.array(t), np.degrees(np.array(angles))


def write_figures(out: Path, cells: dict, velocities) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for fitness in FITNESSES:
        conv, angles = FIGURE_NUMBERS[fitness]
        groups = {k: [v for v in vs if v in velocities] for k, vs in SPEED_GROUPS.items()}
        groups = {k: vs for k, vs in groups.items() if vs}
        fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups), 3.4), squeeze=False)
        for ax, (label, vs) in zip(axes[0], groups.items(), strict=True):
            for v in vs:
                mean = cells[(fitness, v)]["mean_fitness"]
                ax.plot(range(1, len(mean) + 1), mean, marker="o", ms=3, label=f"{v:g} m/s")
            ax.set_title(f"Fig. {conv}: {label} velocities")
            ax.set_xlabel("generation")
            ax.set_ylabel(f"mean {fitness} fitness ({FITNESS_UNITS[fitness]})")
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"fig_{conv.replace('.', '_')}_{fitness}_mean_fitness.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path.name)

        shown = [v for v in (0.3, 0.6) if v in velocities]
        if not shown:
            continue
        fig, axes = plt.subplots(1, len(shown), figsize=(5.5 * len(shown), 3.4), squeeze=False)
        for ax, v in zip(axes[0], shown, strict=True):
            c = cells[(fitness, v)]
            t, rpy = rollout_angles(fitness, v, (c["step_height"], c["step_frequency"]), True)
            for k, name in enumerate(("roll", "pitch", "yaw")):
                ax.plot(t, rpy[:, k], label=name)
            ax.set_title(
                f"Fig. {angles}: {v:g} m/s, f = {c['step_frequency']:.3g} Hz, "
                f"h = {c['step_height']:.3g} m"
            )
            ax.set_xlabel("time (s)")
            ax.set_ylabel("trunk angle (deg)")
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"fig_{angles.replace('.', '_')}_{fitness}_trunk_angles.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path.name)
    return written


def no_aid_validation(out: Path, cells: dict, velocities) -> list[dict[str, Any]]:
    """Re-simulates every tuned parameter set without the virtual aid (thesis §1)."""
    from quadgait_env.evaluation import evaluate

    rows = []
    for fitness in FITNESSES:
        for v in velocities:
            c = cells[(fitness, v)]
            _, infos = evaluate(
                np.array([[c["step_height"], c["step_frequency"]]]),
                seed=[0],
                target_velocity=v,
                # Scored by energy: without the aid f_B is 0; the dynamics do not depend on it.
                fitness="energy",
                virtual_aid=False,
            )
            info = infos[0]
            rows.append(
                {
                    "fitness": fitness,
                    "velocity": v,
                    "step_frequency": c["step_frequency"],
                    "step_height": c["step_height"],
                    "walks_without_falling": not info["fell"],
                    "fall_time": info["simulated_time"] if info["fell"] else "",
                    "mean_velocity": info["mean_velocity"],
                    "velocity_ratio": info["mean_velocity"] / v,
                    "cost_of_transport": info["cost_of_transport"],
                    "mean_velocity_with_aid": c["best_info"]["mean_velocity"],
                }
            )
    path = out / "no_aid_validation.csv"
    with tempfile.NamedTemporaryFile("w", dir=out, delete=False, newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    os.replace(f.name, path)
    return rows


def findings(cells: dict, velocities, validation: list[dict[str, Any]]) -> str:
    """The thesis's observations, checked against the data (nothing here is fixed text about
    the outcome: every verdict is computed)."""
    lines = ["# Findings: which of the thesis's observations hold in quadgait", ""]

    def verdict(ok: bool) -> str:
        return "**holds**" if ok else "**does not hold**"

    # 1. Mean fitness converges (Figs. 5.6, 6.1, 7.1).
    converged = []
    for (fitness, v), c in cells.items():
        mean = np.array(c["mean_fitness"])
        tail = mean[-min(5, len(mean)) :]
        settled = (tail.max() - tail.min()) <= 0.05 * abs(tail.mean()) + 1e-12
        converged.append((fitness, v, mean[-1] < mean[0], settled))
    n_dec = sum(d for *_, d, _ in converged)
    n_set = sum(s for *_, s in converged)
    total = len(converged)
    lines += [
        f"1. *Mean fitness converges* — {verdict(n_dec == total and n_set >= 0.8 * total)}: the "
        f"population's mean fitness fell from the first to the last generation in {n_dec} of "
        f"{total} cells and varied by at most 5 % over the last generations in {n_set} of "
        f"{total}.",
    ]
    # 2. Energy fitness drives the step height to its lower bound (§6.2).
    heights = [cells[("energy", v)]["step_height"] for v in velocities]
    at_low = sum(abs(h - 0.03) < 1e-9 for h in heights)
    lines += [
        f"2. *Energy fitness drives step height to its lower bound, 0.03 m* (§6.2) — "
        f"{verdict(at_low >= 0.7 * len(heights))}: energy-tuned step heights "
        f"{', '.join(f'{h:.3f}' for h in heights)} m; {at_low} of {len(heights)} at 0.03 m.",
    ]
    # 3. At high speeds energy and weighted fitness choose the top frequency.
    high = [v for v in velocities if v >= 0.3]
    if high:
        tops = {f: [cells[(f, v)]["step_frequency"] for v in high] for f in ("energy", "weighted")}
        n_top = sum(abs(x - 2.5) < 1e-9 for xs in tops.values() for x in xs)
        n_all = sum(len(xs) for xs in tops.values())
        lines += [
            f"3. *At high speeds (≥ 0.3 m/s) energy and weighted fitness choose the top "
            f"frequency, 2.5 Hz* (Tables 6.1, 7.1) — {verdict(n_top >= 0.7 * n_all)}: "
            + "; ".join(
                f"{f}: " + ", ".join(f"{x:.3g}" for x in xs) + " Hz" for f, xs in tops.items()
            )
            + f" ({n_top} of {n_all} at 2.5 Hz). Above 0.5 m/s eq. 5.2's 0.25 m step-size cap "
            f"itself forces f ≥ v / 0.25.",
        ]
    # 4. Balance prefers longer, slower steps than energy (§6.2).
    fb = np.array([cells[("balance", v)]["step_frequency"] for v in velocities])
    fe = np.array([cells[("energy", v)]["step_frequency"] for v in velocities])
    slower = int(np.sum(fb < fe - 1e-9))
    same = int(np.sum(np.abs(fb - fe) <= 1e-9))
    lines += [
        f"4. *Balance fitness prefers longer, slower steps than energy fitness* (§6.2) — "
        f"{verdict(slower > len(velocities) / 2)}: the balance-tuned frequency is lower than "
        f"the energy-tuned one at {slower} of {len(velocities)} velocities (equal at {same}); "
        f"mean {fb.mean():.2f} Hz vs {fe.mean():.2f} Hz, so mean step size "
        f"{np.mean(np.array(velocities) / fb):.3f} m vs "
        f"{np.mean(np.array(velocities) / fe):.3f} m.",
    ]
    walks = sum(r["walks_without_falling"] for r in validation)
    lines += [
        f"5. *Tuned parameters walk without the aid* (§1, the thesis's promised validation): "
        f"{walks} of {len(validation)} tuned sets walk the whole episode with the aid removed; "
        f"see `no_aid_validation.csv` for their speeds and costs of transport.",
        "",
        "Where an observation fails, the likely reason is that this simulator is not the "
        "thesis's: its contact model uses a fixed K_z instead of the adaptive one of ref. "
        "[65], its servo gains and stance are quadgait's documented defaults, its step size "
        "is the stride (so eq. 5.1 holds kinematically), and eq. 5.2's step-size range is "
        "enforced (the thesis's own Table 5.2 exceeds it at 0.3 and 0.4 m/s).",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="output folder (created; resumable)")
    parser.add_argument("--quick", action="store_true", help="3 velocities, 5 generations")
    parser.add_argument("--generations", type=int, help="GA generations (default 20; quick 5)")
    parser.add_argument("--seed", type=int, default=0, help="GA seed")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument(
        "--no-cache",
        action="store_true",
        help="simulate every requested episode (repeated chromosomes too): for timing",
    )
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    velocities = QUICK_VELOCITIES if args.quick else VELOCITIES
    generations = args.generations or (5 if args.quick else 20)
    try:
        config = GAConfig(generations=generations)
    except ValueError as exc:
        parser.error(str(exc))
    meta_path = out / "run.json"
    meta = {
        "velocities": list(velocities),
        "generations": generations,
        "seed": args.seed,
        "cache": not args.no_cache,
    }
    if meta_path.exists() and json.loads(meta_path.read_text()) != meta:
        parser.error(f"{out} holds a run with other settings ({meta_path}); use another --out")
    write_atomic(meta_path, json.dumps(meta))

    start = time.perf_counter()
    cells = run_cells(out, velocities, config, args.seed, not args.no_progress, not args.no_cache)
    ga_wall = time.perf_counter() - start
    write_tables(out, cells, velocities)
    figures = write_figures(out, cells, velocities)
    validation = no_aid_validation(out, cells, velocities)
    write_atomic(out / "findings.md", findings(cells, velocities, validation))
    requested = sum(c["episodes_requested"] for c in cells.values())
    simulated = sum(c["episodes_simulated"] for c in cells.values())
    sim_wall = sum(c["simulation_wall_seconds"] for c in cells.values())
    cell_wall = sum(c["wall_seconds"] for c in cells.values())
    summary = {
        "episodes_requested": requested,
        "episodes_simulated": simulated,
        "simulated_seconds": sum(c["simulated_seconds"] for c in cells.values()),
        "ga_wall_seconds_this_run": ga_wall,
        "ga_wall_seconds_all_cells": cell_wall,
        "simulation_share": sim_wall / cell_wall if cell_wall > 0 else None,
        "figures": figures,
    }
    write_atomic(out / "summary.json", json.dumps(summary, indent=1))
    print((out / "findings.md").read_text())
    print(
        f"{requested} episodes requested, {simulated} simulated (repeated chromosomes are looked "
        f"up); GA wall time {cell_wall:.1f} s over all cells, "
        f"{100 * summary['simulation_share']:.0f} % of it in simulation. Outputs in {out}/"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
