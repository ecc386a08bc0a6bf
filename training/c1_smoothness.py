"""Why is the crawl smoother than the trot here (finding C1)? One factor at a time.

``python -m training.c1_smoothness --out DIR`` (no extra needed: matplotlib
comes with the base install).

The thesis (§4.2 end, §8) finds the trot at its §4.2 parameters (h = 0.05 m, B = 0.2 m,
f = 1.6 Hz) more balanced than the crawl at its own (0.025 m, 0.1 m, 0.96 Hz). Here the trot's
RMS roll and pitch are higher. This script measures which parameter difference carries that:
starting from each gait's §4.2 set it changes one factor at a time to the other gait's value
(step height, step size, step frequency, duty factor), widens the support polygon (foot
spread), raises and lowers the trunk (stance height), compares both gaits at equal commanded
speeds, and repeats the baseline over reset seeds (the noise floor). Every run is
:func:`quadgait_env.simulate`: the closed loop of Chapter 4, aid off, 20 s, RMS roll/pitch
from 5 s on.

Writes ``DIR/c1_factors.csv``, ``DIR/c1_factors.md`` and the Figs. 4.5–4.7, 4.9/4.10
counterparts for both gaits: ``DIR/fig4_05_toe_z_{gait}.png``, ``fig4_06_toe_x_{gait}.png``,
``fig4_07_toe_xz_{gait}.png``, ``fig4_09_10_roll_pitch_{gait}.png`` and
``fig4_roll_pitch_vs_step_size.png``.
"""

from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path
from typing import Any

import numpy as np

from quadgait_env.results import HelpFormatter, check_out_dir, write_atomic

STEADY_FROM = 5.0
SECTION_4_2 = {
    "crawl": {"step_height": 0.025, "step_size": 0.1, "step_frequency": 0.96, "duty_factor": 0.75},
    "trot": {"step_height": 0.05, "step_size": 0.2, "step_frequency": 1.6, "duty_factor": 0.5},
}


def measure(gait: str, **kwargs: Any) -> dict[str, Any]:
    """RMS roll/pitch (rad, t ≥ 5 s), mean forward speed (m/s), yaw drift, fall of one run."""
    from quadgait_env import simulate

    r = simulate(gait, **kwargs)
    k = r.time >= STEADY_FROM
    i = int(np.argmax(k))
    return {
        "gait": gait,
        "change": ", ".join(f"{key}={value:g}" for key, value in kwargs.items()) or "§4.2",
        "fell": bool(r.fell),
        "mean_speed": float(
            (r.base_position[-1, 0] - r.base_position[i, 0]) / (r.time[-1] - r.time[i])
        ),
        "rms_roll": float(np.sqrt(np.mean(r.roll_pitch_yaw[k, 0] ** 2))),
        "rms_pitch": float(np.sqrt(np.mean(r.roll_pitch_yaw[k, 1] ** 2))),
        "final_yaw": float(r.roll_pitch_yaw[-1, 2]),
    }


def factor_runs() -> list[tuple[str, dict[str, Any]]]:
    """(group, row) for every run of the study."""
    rows: list[tuple[str, dict[str, Any]]] = []
    for gait in ("crawl", "trot"):
        rows.append(("baseline", measure(gait)))
    for seed in (1, 2, 3):
        for gait in ("crawl", "trot"):
            rows.append(("reset seed", measure(gait, seed=seed)))
    # One factor at a time, each gait toward the other's §4.2 value.
    for gait, other in (("trot", "crawl"), ("crawl", "trot")):
        for name in ("step_height", "step_size", "step_frequency", "duty_factor"):
            rows.append(("one factor", measure(gait, **{name: SECTION_4_2[other][name]})))
        p = SECTION_4_2[other]
        rows.append(
            (
                "other gait's h, B, f",
                measure(
                    gait,
                    step_height=p["step_height"],
                    step_size=p["step_size"],
                    step_frequency=p["step_frequency"],
                ),
            )
        )
        for spread in (0.03, 0.06):
            rows.append(("support polygon", measure(gait, foot_spread=spread)))
        for height in (0.46, 0.54):
            rows.append(("stance height (CoM)", measure(gait, stance_height=height)))
    # Equal commanded speed B f, each gait at its own §4.2 frequency and step height.
    for v in (0.1, 0.2, 0.3):
        for gait in ("crawl", "trot"):
            f = SECTION_4_2[gait]["step_frequency"]
            rows.append(("equal B f", measure(gait, step_size=round(v / f, 4))))
    # Step-size sweep of both gaits (the factor that moves RMS most).
    for size in (0.05, 0.1, 0.15, 0.2, 0.25):
        for gait in ("crawl", "trot"):
            rows.append(("step-size sweep", measure(gait, step_size=size)))
    return rows


FIELDS = ("group", "gait", "change", "fell", "mean_speed", "rms_roll", "rms_pitch", "final_yaw")


def write_table(out: Path, rows: list[tuple[str, dict[str, Any]]]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=FIELDS, lineterminator="\n")
    writer.writeheader()
    for group, row in rows:
        writer.writerow({"group": group, **row})
    write_atomic(out / "c1_factors.csv", buffer.getvalue())
    lines = [
        "Closed loop (`quadgait_env.simulate`), aid off, 20 s; RMS roll/pitch from 5 s on; "
        "mean speed over the same window; each row changes only what its *change* column says "
        "from the gait's §4.2 set.",
        "",
        "| group | gait | change | fell | v̄ (m/s) | RMS roll (rad) | RMS pitch (rad) "
        "| final yaw (rad) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for group, r in rows:
        lines.append(
            f"| {group} | {r['gait']} | {r['change']} | {r['fell']} | {r['mean_speed']:+.3f} "
            f"| {r['rms_roll']:.4f} | {r['rms_pitch']:.4f} | {r['final_yaw']:+.3f} |"
        )
    text = "\n".join(lines) + "\n"
    write_atomic(out / "c1_factors.md", text)
    return text


def figures(out: Path, rows: list[tuple[str, dict[str, Any]]]) -> None:
    """Figs. 4.5–4.7 and 4.9/4.10 for both gaits, and RMS vs step size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from quadgait_env import simulate
    from training.chapter4 import LEG_COLOURS, LEGS
    from training.reproduce_thesis import save_figure

    for gait in ("crawl", "trot"):
        r = simulate(gait)
        p = SECTION_4_2[gait]
        tag = (
            f"{gait} (h = {p['step_height']} m, B = {p['step_size']} m, "
            f"f = {p['step_frequency']} Hz)"
        )
        k = (r.time >= 10.0) & (r.time < 12.5)
        for axis, number in ((2, "4.5"), (0, "4.6")):
            fig, axes = plt.subplots(4, 1, figsize=(9, 7), sharex=True)
            for leg, ax in enumerate(axes):
                c = LEG_COLOURS[leg]
                ax.plot(r.time[k], 100 * r.toe_target[k, leg, axis], color=c, label="target")
                ax.plot(r.time[k], 100 * r.toe_hip[k, leg, axis], ":", color=c, label="actual")
                ax.set_ylabel(f"{LEGS[leg]} {'xyz'[axis]} [cm]")
                ax.grid(alpha=0.3)
                ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
            axes[-1].set_xlabel("time [s]")
            axes[0].set_title(f"Fig. {number} counterpart — toe tip along {'xyz'[axis]}, {tag}")
            fig.tight_layout()
            save_figure(fig, out / f"fig4_0{number[-1]}_toe_{'xyz'[axis]}_{gait}.png")
            plt.close(fig)
        k2 = (r.time >= 10.0) & (r.time < 10.0 + 2.0 / p["step_frequency"])
        fig, ax = plt.subplots(figsize=(7, 5))
        ax.plot(100 * r.toe_target[k2, 0, 0], 100 * r.toe_target[k2, 0, 2], "k", label="target")
        for leg in range(4):
            ax.plot(
                100 * r.toe_hip[k2, leg, 0],
                100 * r.toe_hip[k2, leg, 2],
                ":",
                color=LEG_COLOURS[leg],
                label=f"{LEGS[leg]} actual",
            )
        ax.set_xlabel("x, hip frame [cm]")
        ax.set_ylabel("z, hip frame [cm]")
        ax.set_title(f"Fig. 4.7 counterpart — toe path, two cycles, {gait}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
        fig.tight_layout()
        save_figure(fig, out / f"fig4_07_toe_xz_{gait}.png")
        plt.close(fig)
        fig, ax = plt.subplots(figsize=(9, 4))
        ax.plot(r.time, np.degrees(r.roll_pitch_yaw[:, 0]), label="roll")
        ax.plot(r.time, np.degrees(r.roll_pitch_yaw[:, 1]), label="pitch")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("angle [deg]")
        ax.set_title(f"Figs. 4.9/4.10 counterpart — trunk roll and pitch, {tag}")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        save_figure(fig, out / f"fig4_09_10_roll_pitch_{gait}.png")
        plt.close(fig)
    sweep = [r for g, r in rows if g == "step-size sweep"]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for gait, marker in (("crawl", "o"), ("trot", "s")):
        sel = [r for r in sweep if r["gait"] == gait]
        sizes = [float(r["change"].split("=")[1]) for r in sel]
        ax.plot(sizes, [r["rms_roll"] for r in sel], marker + "-", label=f"{gait} roll")
        ax.plot(sizes, [r["rms_pitch"] for r in sel], marker + "--", label=f"{gait} pitch")
    ax.set_xlabel("step size B [m] (other parameters: the gait's §4.2 values)")
    ax.set_ylabel("RMS angle from 5 s on [rad]")
    ax.set_title("Trunk RMS roll and pitch vs step size, aid off, 20 s")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, out / "fig4_roll_pitch_vs_step_size.png")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Measures which parameter makes the trot rougher than the crawl (finding "
        "C1), one factor at a time, and draws the Figs. 4.5-4.10 counterparts for both gaits. "
        "Needs no extra (matplotlib comes with the base install). Every run "
        "uses the simulate() defaults except the factor it changes.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--out", required=True, help="Output folder; created if missing.")
    parser.add_argument("--no-figures", action="store_true", help="Write the table only.")
    args = parser.parse_args(argv)
    try:
        out = check_out_dir(args.out)
    except ValueError as exc:
        parser.error(str(exc))
    rows = factor_runs()
    print(write_table(out, rows))
    if not args.no_figures:
        figures(out, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
