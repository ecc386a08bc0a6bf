"""CSVs, figures and ``findings.md`` of the gait study (criteria stated before numbers)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from training.gait_study import energetics as en  # noqa: E402
from training.gait_study import transition as tr  # noqa: E402
from training.gait_study.common import write_atomic, write_csv  # noqa: E402

#: §8 claim criterion: at a velocity, balanced and energy-efficient locomotion are "similar"
#: when each objective's optimum costs at most this fraction of the other objective's range
#: over random feasible gaits.
REGRET_LIMIT = 0.10
#: ... and f_B, f_E are positively rank-correlated over random feasible gaits (ρ ≥ this).
RHO_LIMIT = 0.5
MARKERS = {"balance": "^", "energy": "s", "weighted": "D"}
TABLES = {"balance": "5.2", "energy": "6.1", "weighted": "7.1"}


def _f(x: Any, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return f"{x:.{digits}g}"


def write_all(out: Path, r: dict[str, Any]) -> None:
    """Every output file of the study."""
    _csvs(out, r)
    _fig_pareto(out / "fig_pareto_fronts.png", r)
    _fig_cot(out / "fig_cot_vs_speed.png", r)
    _fig_transition(out / "fig_transition.png", r)
    write_atomic(out / "findings.md", findings(r))


def _csvs(out: Path, r: dict[str, Any]) -> None:
    rows = r["pareto_rows"]
    header = list(rows[0])
    write_csv(out / "pareto.csv", header, [[row[k] for k in header] for row in rows])
    pts = []
    for (space, v), fr in sorted(r["fronts"].items()):
        for x, f in zip(fr["front_x"], fr["front_f"], strict=True):
            pts.append([space, v, "front", f[0], f[1], " ".join(f"{xi:.6g}" for xi in x)])
        for fit, tp in fr.get("thesis_points", {}).items():
            pts.append(
                [
                    space,
                    v,
                    f"thesis_{fit}",
                    tp["f"][0],
                    tp["f"][1],
                    " ".join(f"{xi:.6g}" for xi in tp["x"]),
                ]
            )
    for g in r["ga"]:
        pts.append(
            [
                "thesis2d",
                g["velocity"],
                f"ga_{g['fitness']}",
                g["f"][0],
                g["f"][1],
                " ".join(f"{xi:.6g}" for xi in g["x"]),
            ]
        )
    write_csv(out / "pareto_points.csv", ["space", "velocity", "kind", "f_B", "f_E", "x"], pts)
    t = r["energetics"]["table"]
    write_csv(
        out / "energetics.csv",
        [
            "gait",
            "velocity",
            "seeds",
            "seeds_feasible",
            "cot_median",
            "cot_min",
            "cot_max",
            *en.PARAMS,
        ],
        [
            [
                x["gait"],
                x["velocity"],
                x["seeds"],
                x["seeds_feasible"],
                x["cot_median"],
                x["cot_min"],
                x["cot_max"],
                *(x["params"] or [math.nan] * len(en.PARAMS)),
            ]
            for x in t
        ],
    )
    rows = []
    for name, fin in r["finals"].items():
        z = fin["variables"]
        for seed, m in zip(r["settings"]["final_episode_seeds"], fin["runs"], strict=True):
            rows.append(
                [
                    name,
                    seed,
                    z["switch_speed"],
                    z["switch_time"],
                    z["switch_duration"],
                    z["shape"],
                    z["switch_phase"],
                    z["cadence_walk"],
                    z["cadence_trot"],
                    m["energy_per_metre"],
                    m["tilt"],
                    m["window_tilt"],
                    m["peak_tilt"],
                    m["distance_error"],
                    m["final_speed"],
                    m["fell"],
                    m["feasible"],
                    m["switch_start"],
                ]
            )
    write_csv(
        out / "transition.csv",
        [
            "run",
            "episode_seed",
            "switch_speed",
            "switch_time",
            "switch_duration",
            "shape",
            "switch_phase",
            "cadence_walk",
            "cadence_trot",
            "energy_per_metre",
            "rms_tilt",
            "window_rms_tilt",
            "peak_tilt",
            "distance_error",
            "final_hold_speed",
            "fell",
            "feasible",
            "switch_start",
        ],
        rows,
    )


def _fig_pareto(path: Path, r: dict[str, Any]) -> None:
    vs = sorted({v for _, v in r["fronts"]})
    cols = min(3, len(vs))
    rows = math.ceil(len(vs) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    for ax, v in zip(axes.flat, vs, strict=False):
        for space, color in (("thesis2d", "tab:blue"), ("rich5d", "tab:orange")):
            fr = r["fronts"][(space, v)]
            rf = np.array(fr["random_f"])[np.array(fr["random_feasible"], dtype=bool)]
            if len(rf):
                ax.scatter(rf[:, 0], rf[:, 1], s=6, color=color, alpha=0.25, lw=0)
            f = np.array(sorted(fr["front_f"]))
            ax.plot(f[:, 0], f[:, 1], "o-", ms=3, color=color, label=f"front {space}")
            for fit, tp in fr.get("thesis_points", {}).items():
                ax.scatter(
                    *tp["f"],
                    marker=MARKERS[fit],
                    s=45,
                    color="k",
                    zorder=5,
                    label=f"thesis Table {TABLES[fit]}",
                )
        for g in r["ga"]:
            if g["velocity"] == v:
                ax.scatter(
                    *g["f"],
                    marker=MARKERS[g["fitness"]],
                    s=70,
                    facecolor="none",
                    edgecolor="tab:red",
                    zorder=6,
                    label=f"our GA, {g['fitness']}",
                )
        ax.set_title(f"v = {v:g} m/s")
        ax.set_xlabel("f_B (eq. 5.4), N·m")
        ax.set_ylabel("f_E (eq. 6.1), J/m")
    for ax in list(axes.flat)[len(vs) :]:
        ax.set_axis_off()
    handles, labels = axes.flat[0].get_legend_handles_labels()
    seen = dict(zip(labels, handles, strict=True))
    fig.legend(seen.values(), seen.keys(), loc="lower center", ncol=4, fontsize=8)
    fig.suptitle("Balance vs energy: NSGA-II fronts (trot, aid on; dots: random feasible gaits)")
    fig.tight_layout(rect=(0, 0.07, 1, 0.97))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_cot(path: Path, r: dict[str, Any]) -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    t = r["energetics"]["table"]
    for k, gait in enumerate(en.GAITS):
        rows = [x for x in t if x["gait"] == gait and x["seeds_feasible"] > 0]
        if not rows:
            continue
        v = np.array([x["velocity"] for x in rows]) * (1 + 0.012 * (k - 1.5))
        med = np.array([x["cot_median"] for x in rows])
        err = [med - [x["cot_min"] for x in rows], [x["cot_max"] for x in rows] - med]
        ax.errorbar(v, med, yerr=err, marker="o", ms=4, capsize=2, label=en.GAIT_LABELS[gait])
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("commanded speed, m/s (achieved within 10 %)")
    ax.set_ylabel("cost of transport P / (m g v)")
    ax.set_title("Best CMA-ES gait per CPG pattern (aid off; median, min–max)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_transition(path: Path, r: dict[str, Any]) -> None:
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    labels = {
        "abrupt_4s": "abrupt at 4 s (thesis)",
        "abrupt_crossover": "abrupt at crossover",
        "evolved": "evolved",
        "evolved_switch_only": "evolved switch, cadence 1",
    }
    first = True
    for name, fin in r["finals"].items():
        trace = fin["trace"]
        t = np.array(trace["time"])
        if first:
            a1.plot(t, trace["commanded"], "k--", lw=1, label="commanded")
            first = False
        # Mean over 0.5 s (about one trot cycle) so that the curves can be told apart.
        k = max(1, int(round(0.5 / (t[1] - t[0])))) if len(t) > 1 else 1
        vx = np.convolve(trace["velocity_x"], np.ones(k) / k, mode="same")
        (line,) = a1.plot(t, vx, lw=1.0, label=labels[name])
        tilt = np.hypot(trace["roll"], trace["pitch"])
        a2.plot(t, tilt, lw=0.8, color=line.get_color())
        ts = fin["runs"][0]["switch_start"]
        if ts is not None:
            for ax in (a1, a2):
                ax.axvline(ts, color=line.get_color(), lw=0.6, ls=":")
    a1.set_ylabel("x velocity (0.5 s mean), m/s")
    a2.set_ylabel("|(roll, pitch)|, rad")
    a2.set_xlabel("time, s")
    a1.legend(fontsize=8)
    a1.set_title("Crawl → trot along a speed ramp (aid off; dotted: switch start)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def findings(r: dict[str, Any]) -> str:
    """The findings, each criterion stated before its number."""
    s = r["settings"]
    lines = ["# Gait study findings", ""]
    ep = r["episode"]
    lines += [
        "## 1. Are balanced and energy-efficient locomotion similar (thesis §8)?",
        "",
        f"Settings: trot, virtual aid **on** (f_B, eq. 5.4, is built from the aid's torques), "
        f"{ep['episode_duration']} s episodes, every episode reset with seed 0, falls "
        "infeasible. NSGA-II "
        f"(population {s['pareto']['pop']}, {s['pareto']['gens']} generations, seed "
        f"{s['pareto']['seed']}) per velocity in two spaces: `thesis2d` (h, f; l_s = v/f, "
        "eq. 5.1, within eq. 5.2) and `rich5d` (h, f, duty factor, stance height, foot "
        f"spread; l_s by eq. 5.1 as well); {s['pareto']['samples']} uniform random points per "
        "space give each objective's range over feasible gaits.",
        "",
        f"**Criterion (stated before the numbers)**: at a velocity the claim holds when both "
        f"cross-regrets are ≤ {REGRET_LIMIT:.0%} of the other objective's random-feasible "
        f"range — the f_B-optimal front point's extra f_E over the f_E optimum, and the "
        f"f_E-optimal point's extra f_B over the f_B optimum — **and** Spearman ρ(f_B, f_E) "
        f"over the random feasible gaits is ≥ {RHO_LIMIT}. It holds overall if it holds at ≥ "
        "7 of 9 velocities (or all, in `--quick`). (ρ over a 2-objective front is −1 by "
        "construction — a front is monotone — and is reported only as a check.) Hypervolume: "
        "objectives normalised per velocity to [0, 1] by the ideal and nadir of every feasible "
        "point of both spaces, reference point (1.1, 1.1); maximum 1.21. The last column "
        "(context, not part of the criterion) gives the same cross-costs relative to the "
        "optimum itself: the regrets' denominators (random ranges) are wider in the richer "
        "space, which has more bad gaits.",
        "",
        "| space | v m/s | front pts | HV | f_B range of front / random | f_E range of front / "
        "random | regret f_E of f_B-opt | regret f_B of f_E-opt | ρ random | ρ front | "
        "verdict | f_E excess of f_B-opt / f_E-opt excess of f_B |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    holds: dict[str, int] = {}
    n_v: dict[str, int] = {}
    for row in r["pareto_rows"]:
        ok = (
            row["regret_fE_of_balance_optimum"] <= REGRET_LIMIT
            and row["regret_fB_of_energy_optimum"] <= REGRET_LIMIT
            and row["spearman_random"] >= RHO_LIMIT
        )
        holds[row["space"]] = holds.get(row["space"], 0) + int(ok)
        n_v[row["space"]] = n_v.get(row["space"], 0) + 1
        lines.append(
            f"| {row['space']} | {row['velocity']:g} | {row['front_points']} | "
            f"{row['hypervolume']:.3f} | {row['extent_fB']:.0%} | {row['extent_fE']:.0%} | "
            f"{row['regret_fE_of_balance_optimum']:.0%} | "
            f"{row['regret_fB_of_energy_optimum']:.0%} | {_f(row['spearman_random'], 2)} | "
            f"{_f(row['spearman_front'], 2)} | {'similar' if ok else 'not similar'} | "
            f"{row['excess_fE_of_balance_optimum']:+.0%} / "
            f"{row['excess_fB_of_energy_optimum']:+.0%} |"
        )
    lines.append("")
    for space in holds:
        need = 7 if n_v[space] == 9 else n_v[space]
        verdict = (
            "holds"
            if holds[space] >= need
            else ("partly holds" if holds[space] > 0 else "does not hold")
        )
        lines.append(
            f"- **{space}: the claim {verdict}** — similar at {holds[space]} of "
            f"{n_v[space]} velocities (criterion ≥ {need})."
        )
    lines += [
        "",
        "Thesis table points and our GA optima in (f_B, f_E) (same episodes):",
        "",
        "| v | point | f_B N·m | f_E J/m |",
        "|---|---|---|---|",
    ]
    for (space, v), fr in sorted(r["fronts"].items()):
        if space != "thesis2d":
            continue
        for fit, tp in fr.get("thesis_points", {}).items():
            lines.append(
                f"| {v:g} | thesis Table {TABLES[fit]} | {tp['f'][0]:.1f} | {tp['f'][1]:.0f} |"
            )
        for g in r["ga"]:
            if g["velocity"] == v:
                lines.append(
                    f"| {v:g} | our GA, {g['fitness']} | {g['f'][0]:.1f} | {g['f'][1]:.0f} |"
                )
    lines += _energetics_section(r)
    lines += _transition_section(r)
    t = r["timing"]
    lines += [
        "",
        "## Budget",
        "",
        f"{r['episodes']} constant-parameter episodes and {r['scenarios']} ramp runs "
        f"simulated in this invocation ({r['parts']['reused']} parts reused, "
        f"{r['parts']['computed']} computed); wall s: "
        + ", ".join(f"{k} {v:.0f}" for k, v in t.items())
        + ".",
    ]
    return "\n".join(lines) + "\n"


def _energetics_section(r: dict[str, Any]) -> list[str]:
    s = r["settings"]
    e = r["energetics"]
    lines = [
        "",
        "## 2. Which gait is cheapest at which speed?",
        "",
        f"Settings: virtual aid **off**, {s['episode']['episode_duration']} s episodes (seed "
        f"0), CMA-ES (population {s['energetics']['popsize']}, {s['energetics']['gens']} "
        f"generations, seeds {s['energetics_seeds']}) over step height, frequency, step size, "
        "duty factor and stance height. **Feasible** (criterion): no fall or divergence and "
        "achieved mean speed within 10 % of the command. A gait **sustains** a speed if a "
        "majority of seeds found a feasible point; the cheapest gait at a speed is the lowest "
        "median CoT among the gaits that sustain it.",
        "",
        "| v m/s | " + " | ".join(en.GAIT_LABELS[g] for g in en.GAITS) + " | cheapest |",
        "|---|" + "---|" * (len(en.GAITS) + 1),
    ]
    for v in s["energetics_speeds"]:
        cells = []
        for g in en.GAITS:
            x = next(x for x in e["table"] if x["gait"] == g and x["velocity"] == v)
            cells.append(
                f"{_f(x['cot_median'])} [{_f(x['cot_min'])}, {_f(x['cot_max'])}] "
                f"({x['seeds_feasible']}/{x['seeds']})"
                if x["seeds_feasible"]
                else f"– (0/{x['seeds']})"
            )
        ch = e["cheapest"][str(v)]
        lines.append(f"| {v:g} | " + " | ".join(cells) + f" | {en.GAIT_LABELS.get(ch, '–')} |")
    ch = e["changes"]
    lines += [
        "",
        "Cheapest gait changes: "
        + (
            "; ".join(
                f"{en.GAIT_LABELS[c['from']]} → {en.GAIT_LABELS[c['to']]} between "
                f"{c['from_speed']:g} and {c['to_speed']:g} m/s"
                for c in ch
            )
            if ch
            else "none on this grid"
        )
        + ".",
        f"Fastest speed sustained by any gait: {_f(e['fastest_sustained'])} m/s (of the grid "
        f"up to {max(s['energetics_speeds']):g}).",
        f"Crawl → trot crossover (median CoT curves, linear between grid speeds): "
        f"{_f(r['crossover_speed'])} m/s.",
    ]
    return lines


def _transition_section(r: dict[str, Any]) -> list[str]:
    ramp = r["ramp"]
    fin = r["finals"]
    lines = [
        "",
        "## 3. Does an evolved crawl → trot transition beat the abrupt one?",
        "",
        f"Ramp: {ramp.v0:g} m/s for {ramp.hold0:g} s, linear to {ramp.v1:g} m/s over "
        f"{ramp.ramp:g} s, held {ramp.hold1:g} s; aid off; per-gait parameters from part 2's "
        "optima. Compared: the thesis's abrupt switch at t = 4 s; an abrupt switch at the "
        f"crossover speed ({_f(r['crossover_speed_used'])} m/s, clipped into the ramp); the "
        f"best of {len(r['evolved_runs'])} CMA-ES runs over switch speed, duration, shape, "
        "phase and per-gait cadence, feasible only without a fall, with the run's distance "
        "within 10 % of ∫ v dt and the final hold's mean speed within 10 % of "
        f"{ramp.v1:g} m/s. Each is re-run on episode seeds "
        f"{r['settings']['final_episode_seeds']}.",
        "",
        "**Criterion (stated before the numbers)**: the evolved transition *beats* a baseline "
        "when, on the mean over the episode seeds, it is at least as good in energy per metre "
        "**and** in RMS trunk tilt, better in at least one by ≥ 2 %, with no fall on any seed; "
        "*trades off* when better in one and worse in the other. **Switch-effect "
        "criterion**: the evolved switch itself (`evolved_switch_only`: its switch variables, "
        "both cadence scales reset to 1) helps when, with no fall, its RMS tilt in the window "
        f"[t_switch − {tr.WINDOW[0]:g} s, t_switch + d + {tr.WINDOW[1]:g} s] is ≥ 10 % below "
        "each abrupt baseline's (in its own window). J = ½ (e / e_ref + θ / θ_ref) is the "
        "evolved objective (ref: `abrupt_4s`, seed 0).",
        "",
        "| run | switch at v (m/s) | duration s | shape | phase rad | cadence crawl / trot | "
        "falls | energy J/m | RMS tilt rad | window RMS tilt rad | peak tilt rad | distance "
        "error | final-hold speed m/s | J |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    ref = r["reference"]
    means = {}
    for name, f in fin.items():
        z = f["variables"]
        runs = f["runs"]
        e = float(np.mean([m["energy_per_metre"] for m in runs]))
        t = float(np.mean([m["tilt"] for m in runs]))
        falls = sum(m["fell"] for m in runs)
        w = float(np.mean([m["window_tilt"] for m in runs]))
        means[name] = (e, t, falls, w)
        j = np.mean([tr.objective(m, ref) for m in runs])
        lines.append(
            f"| {name} | {z['switch_speed']:.3f} | {z['switch_duration']:.2f} | {z['shape']} | "
            f"{_f(z['switch_phase'])} | {z['cadence_walk']:.3f} / {z['cadence_trot']:.3f} | "
            f"{falls}/{len(runs)} | {e:.0f} | {t:.4f} | {w:.4f} | "
            f"{np.mean([m['peak_tilt'] for m in runs]):.3f} | "
            f"{np.mean([m['distance_error'] for m in runs]):.1%} | "
            f"{np.mean([m['final_speed'] for m in runs]):.3f} | {j:.3f} |"
        )
    lines.append("")
    ev = means["evolved"]
    so = means.get("evolved_switch_only")
    for name in [n for n in means if n.startswith("abrupt")]:
        b = means[name]
        de, dt = (ev[0] - b[0]) / b[0], (ev[1] - b[1]) / b[1]
        if ev[2] == 0 and de <= 0 and dt <= 0 and min(de, dt) <= -0.02:
            verdict = "beats"
        elif ev[2] == 0 and (de < 0) != (dt < 0):
            verdict = "trades off against"
        else:
            verdict = "does not beat"
        lines.append(
            f"- The evolved transition **{verdict}** `{name}`: energy per metre "
            f"{de:+.1%}, RMS tilt {dt:+.1%} (falls: evolved {ev[2]}, {name} {b[2]})."
        )
        if so is not None:
            dw = (so[3] - b[3]) / b[3]
            helps = so[2] == 0 and dw <= -0.10
            lines.append(
                f"- The evolved switch alone (cadence 1) **{'helps' if helps else 'does not help'}"
                f"** against `{name}` in the transition window: window RMS tilt {dw:+.1%}, "
                f"energy per metre {(so[0] - b[0]) / b[0]:+.1%}, whole-run RMS tilt "
                f"{(so[1] - b[1]) / b[1]:+.1%}."
            )
    return lines
