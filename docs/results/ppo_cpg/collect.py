"""Collects the learning curves of PPO runs on QuadCPG-v0 (``python -m quadgait_env.ppo --env
QuadCPG-v0 --out DIR …``) into one CSV and a figure.

    python docs/results/ppo_cpg/collect.py --csv docs/results/ppo_cpg/sweep.csv \
        --figure docs/figures/ppo_cpg_curves.png NAME=RUN_DIR [NAME=RUN_DIR …]

Each run's ``curve.csv`` rows get a ``setting`` column (NAME) and the run's PPO settings
(``config.json``); the figure shows, against wall time, the training return (SB3's
``ep_rew_mean``) and the velocity-tracking error: the training episodes' mean |v̄ − v_cmd|
(stochastic policy, dashed) and the periodic deterministic evaluation's median (solid), with
the criterion's 0.05 m/s line, and a dot for the final 20-episode evaluation.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from quadgait_env.results import write_atomic  # noqa: E402

SETTINGS = (
    *"num_envs n_steps batch_size n_epochs learning_rate gamma net_arch log_std_init".split(),
    "use_sde",
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--csv", required=True)
    parser.add_argument("--figure", required=True)
    parser.add_argument("--title", default="PPO on QuadCPG-v0, flat ground, 2 shared cores")
    parser.add_argument("runs", nargs="+", metavar="NAME=RUN_DIR")
    args = parser.parse_args(argv)
    rows, curves = [], {}
    for item in args.runs:
        name, _, folder = item.partition("=")
        config = json.loads((Path(folder) / "config.json").read_text())
        setting = {**config["ppo"], "num_envs": config["num_envs"]}
        with open(Path(folder) / "curve.csv", newline="") as f:
            curve = list(csv.DictReader(f))
        final = Path(folder) / "evaluation.json"
        curves[name] = (curve, json.loads(final.read_text()) if final.exists() else None)
        for r in curve:
            values = {k: json.dumps(setting.get(k, False)) for k in SETTINGS}
            rows.append({"setting": name, **values, **r})
    buf = io.StringIO()
    w = csv.DictWriter(buf, list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_atomic(args.csv, buf.getvalue())

    fig, (ax_r, ax_e) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for k, (name, (curve, final)) in enumerate(curves.items()):
        color = f"C{k}"

        def column(key, curve=curve):
            pts = [(float(r["wall_seconds"]) / 60, float(r[key])) for r in curve if r[key] != ""]
            return [p[0] for p in pts], [p[1] for p in pts]

        ax_r.plot(*column("ep_rew_mean"), color=color, label=name)
        ax_e.plot(*column("eval_median_abs_error"), color=color, label=f"{name} (eval median)")
        ax_e.plot(*column("train_abs_error"), color=color, ls="--", lw=0.8)
        if final is not None:  # the final 20-episode evaluation
            end = float(curve[-1]["wall_seconds"]) / 60
            ax_e.plot([end], [final["median_abs_error"]], "o", color=color, ms=6)
    ax_r.set(xlabel="wall time (min)", ylabel="training return (ep_rew_mean)")
    ax_e.axhline(0.05, color="k", lw=0.8, ls=":", label="criterion 0.05 m/s")
    ax_e.set(xlabel="wall time (min)", ylabel="|v̄ − v_cmd| (m/s)", yscale="log")
    ax_r.legend(fontsize=8)
    ax_e.legend(fontsize=7)
    legend = " (eval: 8 episodes; dots: final 20; dashed: training episodes, stochastic)"
    fig.suptitle(args.title + legend, fontsize=10)
    Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.figure, dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
