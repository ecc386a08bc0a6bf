"""Statistics, tables, verdicts and the figure of a robustness run.

Metrics of a cell (one method on one condition, n seeded episodes):

* **fall rate** — the fraction of episodes that end in a fall (the env's fall rule: trunk
  tilt or height past ``fall_tilt`` / ``fall_height``) before the episode's end, with its 95 %
  Wilson interval;
* **velocity error** — per episode the env's ``episode_velocity_error``, the mean over
  control steps of |x_velocity − v_cmd| (m/s); median and IQR over all n episodes (a fallen
  episode's mean runs to its fall). For this robot it is dominated by the surge within each
  stride (about ±0.15 m/s even at the right mean speed), so also:
* **speed error** — ``episode_speed_error`` = |mean velocity − v_cmd| (m/s), median and IQR:
  whether the gait holds the commanded speed on average (a stalled gait scores ~0.3);
* **CoT** — per episode ``episode_cost_of_transport`` = E / (m g d) (actuator energy over
  weight times forward distance, dimensionless); median and IQR over the episodes that did
  not fall (a fall cuts d short);
* also the achieved mean velocity (m/s) and the return, medians.

Comparison of two cells on one condition (the criterion of every verdict, :data:`CRITERION`,
stated in the report before its numbers): falls first (Fisher's exact test), then the two
tracking measures (Mann–Whitney U and a minimum effect, :data:`MIN_EFFECT`); both are used
because they can disagree — a shorter, smoother stride lowers the per-step error while losing
mean speed — and a disagreement is reported as *mixed* rather than resolved by picking one.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: Display order and labels of the methods.
METHOD_LABELS: dict[str, str] = {
    "thesis_ga": "(a) thesis GA gait",
    "cmaes_flat": "(b) CMA-ES open loop, flat",
    "cmaes_retuned": "(c) CMA-ES re-tuned per condition",
    "reflex_open": "(d0) reflex base gait, gains 0",
    "reflex": "(d) CPG + reflexes (CMA-ES, randomised)",
    "ppo": "(e) PPO closed loop",
}
OPEN_LOOP = ("thesis_ga", "cmaes_flat", "cmaes_retuned")
FEEDBACK = ("reflex", "ppo")
ALPHA = 0.05
#: Smallest difference of median tracking error that counts, m/s: 1/30 of the 0.3 m/s
#: command. Nearly deterministic cells (flat ground: IQR ~1e-4 m/s) make differences of a few
#: mm/s "significant" that no one would call better tracking.
MIN_EFFECT = 0.01
CRITERION = (
    "the cell with fewer falls is better if Fisher's exact test on the fall counts gives "
    f"p < {ALPHA} (two-sided); otherwise the speed error and the velocity error are each "
    f"compared: one is lower if the Mann–Whitney U test gives p < {ALPHA} (two-sided) and "
    f"the medians differ by at least {MIN_EFFECT} m/s (1/30 of the command); a cell is better "
    "if at least one is lower and neither higher, worse in the mirror case, *mixed* if one is "
    "lower and the other higher, and *as good* if neither differs"
)


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion k / n."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def quartiles(x: np.ndarray) -> tuple[float, float, float]:
    """(q1, median, q3) of the finite values of x (NaN if none)."""
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return (math.nan, math.nan, math.nan)
    q1, q2, q3 = np.percentile(x, [25, 50, 75])
    return (float(q1), float(q2), float(q3))


def summarise(episodes: dict[str, Sequence]) -> dict[str, Any]:
    """The metrics of one cell from its per-episode lists."""
    fell = np.asarray(episodes["fell"], dtype=bool)
    n, k = len(fell), int(fell.sum())
    lo, hi = wilson(k, n)
    err = quartiles(np.asarray(episodes["episode_velocity_error"]))
    speed = quartiles(np.asarray(episodes["episode_speed_error"]))
    cot = quartiles(np.asarray(episodes["episode_cost_of_transport"])[~fell])
    vel = quartiles(np.asarray(episodes["episode_mean_velocity"]))
    ret = quartiles(np.asarray(episodes["episode_return"]))
    return {
        "episodes": n,
        "falls": k,
        "fall_rate": k / n if n else math.nan,
        "fall_rate_ci_low": lo,
        "fall_rate_ci_high": hi,
        "velocity_error_q1": err[0],
        "velocity_error_median": err[1],
        "velocity_error_q3": err[2],
        "speed_error_q1": speed[0],
        "speed_error_median": speed[1],
        "speed_error_q3": speed[2],
        "cot_q1": cot[0],
        "cot_median": cot[1],
        "cot_q3": cot[2],
        "mean_velocity_median": vel[1],
        "return_median": ret[1],
    }


def _tracking(a: dict[str, Sequence], b: dict[str, Sequence], key: str, name: str):
    """(sign, evidence) of a's ``key`` against b's: sign −1 if a's is lower with a two-sided
    Mann–Whitney p < ALPHA, +1 if higher, 0 otherwise."""
    from scipy.stats import mannwhitneyu

    xa, xb = np.asarray(a[key], float), np.asarray(b[key], float)
    p = float(mannwhitneyu(xa, xb, alternative="two-sided")[1])
    ma, mb = float(np.median(xa)), float(np.median(xb))
    rel = f"{100.0 * (ma - mb) / mb:+.0f} %, " if mb > 0 else ""
    evidence = f"{name} {ma:.3f} vs {mb:.3f} m/s ({rel}Mann–Whitney p = {p:.2g})"
    if p >= ALPHA or abs(ma - mb) < MIN_EFFECT:
        return 0, evidence
    return (-1 if ma < mb else 1), evidence


def compare(a: dict[str, Sequence], b: dict[str, Sequence]) -> tuple[str, str]:
    """(verdict, evidence) of cell ``a`` against cell ``b`` under :data:`CRITERION`:
    verdict "better", "worse", "mixed" or "as good"."""
    from scipy.stats import fisher_exact

    fa, fb = np.asarray(a["fell"], bool), np.asarray(b["fell"], bool)
    table = [[int(fa.sum()), int((~fa).sum())], [int(fb.sum()), int((~fb).sum())]]
    p_fall = float(fisher_exact(table)[1])
    falls = f"falls {table[0][0]}/{len(fa)} vs {table[1][0]}/{len(fb)} (Fisher p = {p_fall:.2g})"
    speed, speed_text = _tracking(a, b, "episode_speed_error", "speed error")
    velocity, velocity_text = _tracking(a, b, "episode_velocity_error", "velocity error")
    evidence = f"{falls}; {speed_text}; {velocity_text}"
    if p_fall < ALPHA:
        return ("better" if fa.mean() < fb.mean() else "worse", evidence)
    signs = {speed, velocity}
    if signs == {0}:
        return ("as good", evidence)
    if -1 in signs and 1 in signs:
        return ("mixed", evidence)
    return ("better" if -1 in signs else "worse", evidence)


CSV_FIELDS = (
    "condition",
    "method",
    "episodes",
    "falls",
    "fall_rate",
    "fall_rate_ci_low",
    "fall_rate_ci_high",
    "velocity_error_median",
    "velocity_error_q1",
    "velocity_error_q3",
    "speed_error_median",
    "speed_error_q1",
    "speed_error_q3",
    "cot_median",
    "cot_q1",
    "cot_q3",
    "mean_velocity_median",
    "return_median",
)


def to_csv(rows: Sequence[dict[str, Any]]) -> str:
    """The summary table as CSV (one row per condition and method)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()


def _fmt(x: float, digits: int = 3) -> str:
    return "–" if not math.isfinite(x) else f"{x:.{digits}g}"


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    """The Markdown table of the summary rows."""
    out = [
        "| condition | method | falls | fall rate [95 % CI] | velocity error m/s, median "
        "[IQR] | speed error m/s, median [IQR] | CoT, median [IQR] | v̄ m/s | return |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['condition']} | {METHOD_LABELS.get(r['method'], r['method'])} | "
            f"{r['falls']}/{r['episodes']} | {_fmt(r['fall_rate'], 2)} "
            f"[{_fmt(r['fall_rate_ci_low'], 2)}, {_fmt(r['fall_rate_ci_high'], 2)}] | "
            f"{_fmt(r['velocity_error_median'])} [{_fmt(r['velocity_error_q1'])}, "
            f"{_fmt(r['velocity_error_q3'])}] | {_fmt(r['speed_error_median'])} "
            f"[{_fmt(r['speed_error_q1'])}, {_fmt(r['speed_error_q3'])}] | "
            f"{_fmt(r['cot_median'])} "
            f"[{_fmt(r['cot_q1'])}, {_fmt(r['cot_q3'])}] | "
            f"{_fmt(r['mean_velocity_median'])} | {_fmt(r['return_median'], 4)} |"
        )
    return "\n".join(out)


#: Short names of the methods in the verdict table.
SHORT = {
    "thesis_ga": "a",
    "cmaes_flat": "b",
    "cmaes_retuned": "c",
    "reflex_open": "d0",
    "reflex": "d",
    "ppo": "e",
}
#: The comparisons of the verdict table: every feedback method against every open-loop one,
#: then re-tuning against the flat optimum and the reflexes against their own base gait.
PAIRS: tuple[tuple[str, str], ...] = (
    *((f, o) for f in FEEDBACK for o in OPEN_LOOP),
    ("ppo", "reflex"),
    ("cmaes_retuned", "cmaes_flat"),
    ("reflex", "reflex_open"),
)
#: The learned controller's criterion against the reflexes, fixed before its runs: by the
#: verdict rule above, (e) at least as good as (d) on every condition ("better" or "as good")
#: and "better" on at least this many.
PPO_BETTER_AT_LEAST = 2


def _pairs(cells: dict[str, dict[str, dict]], conditions: Sequence[str]):
    present = {m for c in conditions for m in cells.get(c, {})}
    return [(a, b) for a, b in PAIRS if a in present and b in present]


def verdict_table(cells: dict[str, dict[str, dict]], conditions: Sequence[str]) -> list[str]:
    """Markdown table: one row per condition, one column per comparison of :data:`PAIRS`
    ("d vs c" = the verdict of (d) against (c))."""
    pairs = _pairs(cells, conditions)
    head = " | ".join(f"{SHORT[a]} vs {SHORT[b]}" for a, b in pairs)
    lines = [f"| condition | {head} |", "|---|" + "---|" * len(pairs)]
    for cond in conditions:
        c = cells.get(cond, {})
        row = [compare(c[a], c[b])[0] if a in c and b in c else "–" for a, b in pairs]
        lines.append(f"| {cond} | " + " | ".join(row) + " |")
    return lines


def tally(cells: dict[str, dict[str, dict]], conditions: Sequence[str]) -> list[str]:
    """Markdown bullets per feedback method: the conditions where it is better than every
    open-loop method, where some open-loop method is better than it, and the rest."""
    lines = []
    for f in FEEDBACK:
        beats, beaten, rest = [], [], []
        for cond in conditions:
            c = cells.get(cond, {})
            if f not in c:
                continue
            results = [compare(c[f], c[o])[0] for o in OPEN_LOOP if o in c]
            if all(r == "better" for r in results):
                beats.append(cond)
            elif "worse" in results:
                beaten.append(cond)
            else:
                rest.append(cond)
        if beats or beaten or rest:
            lines.append(
                f"- {METHOD_LABELS[f]}: better than every open-loop method on {len(beats)} "
                f"conditions ({', '.join(beats) or '–'}); worse than at least one on "
                f"{len(beaten)} ({', '.join(beaten) or '–'}); otherwise (as good or mixed "
                f"against some) on {len(rest)} ({', '.join(rest) or '–'})."
            )
    return lines


def ppo_criterion(cells: dict[str, dict[str, dict]], conditions: Sequence[str]) -> list[str]:
    """Markdown bullet: (e) against (d) on every condition, and whether the learned
    controller's criterion (:data:`PPO_BETTER_AT_LEAST`) is met."""
    verdicts = {
        cond: compare(cells[cond]["ppo"], cells[cond]["reflex"])[0]
        for cond in conditions
        if "ppo" in cells.get(cond, {}) and "reflex" in cells.get(cond, {})
    }
    if not verdicts:
        return []
    by: dict[str, list[str]] = {}
    for cond, v in verdicts.items():
        by.setdefault(v, []).append(cond)
    met = set(verdicts.values()) <= {"better", "as good"} and len(by.get("better", [])) >= (
        PPO_BETTER_AT_LEAST
    )
    parts = "; ".join(f"{v} on {', '.join(c)}" for v, c in sorted(by.items()))
    return [
        f"- The learned controller's criterion (stated before its runs): (e) at least as good "
        f"as (d) on every condition and better on at least {PPO_BETTER_AT_LEAST}. (e) vs (d): "
        f"{parts} — **{'met' if met else 'not met'}**."
    ]


def _best_open_loop(c: dict[str, dict], key: str) -> tuple[float, str]:
    """The lowest median of ``key`` among the open-loop cells (falls: the count), and which."""
    values = {}
    for m in OPEN_LOOP:
        if m in c:
            x = np.asarray(c[m][key], float)
            values[m] = float(x.sum()) if key == "fell" else float(np.median(x))
    m = min(values, key=values.get)
    return values[m], SHORT[m]


def reading(cells: dict[str, dict[str, dict]], conditions: Sequence[str]) -> list[str]:
    """Markdown bullets, per feedback method and condition: its falls and median tracking
    errors beside the best open-loop value of each (any of (a), (b), (c)), and its verdicts
    against (a), (b), (c); then where an open-loop method is as good or better."""
    lines = []
    for f in FEEDBACK:
        for cond in conditions:
            c = cells.get(cond, {})
            if f not in c:
                continue
            n = len(c[f]["fell"])
            falls, who = _best_open_loop(c, "fell")
            parts = [f"falls {int(np.sum(c[f]['fell']))}/{n} vs {int(falls)}/{n} ({who})"]
            for key, name in (
                ("episode_speed_error", "speed error"),
                ("episode_velocity_error", "velocity error"),
            ):
                best, who = _best_open_loop(c, key)
                mine = float(np.median(c[f][key]))
                rel = f", {100 * (mine - best) / best:+.0f} %" if best > 0 else ""
                parts.append(f"{name} {mine:.3f} vs {best:.3f} m/s ({who}{rel})")
            words = ", ".join(
                f"vs ({SHORT[o]}) {compare(c[f], c[o])[0]}" for o in OPEN_LOOP if o in c
            )
            lines.append(
                f"- {cond}, {METHOD_LABELS[f]} against the best open-loop value of each "
                f"measure: {'; '.join(parts)}. Verdicts: {words}."
            )
        if not any(f in cells.get(cond, {}) for cond in conditions):
            continue
        for outcome, label in (
            (("better", "as good"), "as good as or better than"),
            (("mixed",), "mixed against"),
        ):
            per = []
            for o in OPEN_LOOP:
                where = [
                    cond
                    for cond in conditions
                    if f in cells.get(cond, {})
                    and o in cells[cond]
                    and compare(cells[cond][o], cells[cond][f])[0] in outcome
                ]
                per.append(f"({SHORT[o]}) on {', '.join(where) or 'none'}")
            lines.append(f"- Open loop {label} {METHOD_LABELS[f]}: {'; '.join(per)}.")
    return lines


def verdicts(cells: dict[str, dict[str, dict]], conditions: Sequence[str]) -> list[str]:
    """Markdown bullets: every comparison of :data:`PAIRS` on every condition, with the
    criterion's outcome and its numbers."""
    lines = []
    for cond in conditions:
        c = cells.get(cond, {})
        for a, b in _pairs(cells, conditions):
            if a in c and b in c:
                verdict, evidence = compare(c[a], c[b])
                lines.append(
                    f"- {cond}: {METHOD_LABELS[a]} vs {METHOD_LABELS[b]}: **{verdict}** — "
                    f"{evidence}."
                )
    return lines


def figure(rows: Sequence[dict[str, Any]], conditions: Sequence[str], path: Any) -> None:
    """Four panels over the conditions — fall rate (95 % CI), velocity error, speed error and
    CoT (median, IQR) — one bar per method; saved as PNG at ``path`` (atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = [m for m in METHOD_LABELS if any(r["method"] == m for r in rows)]
    by = {(r["condition"], r["method"]): r for r in rows}
    panels = (
        ("fall_rate", "fall_rate_ci_low", "fall_rate_ci_high", "fall rate (95 % CI)"),
        (
            "velocity_error_median",
            "velocity_error_q1",
            "velocity_error_q3",
            "velocity error, mean |v − v_cmd| per step, m/s",
        ),
        ("speed_error_median", "speed_error_q1", "speed_error_q3", "speed error |v̄ − v_cmd|, m/s"),
        ("cot_median", "cot_q1", "cot_q3", "cost of transport (no falls; log)"),
    )
    fig, grid = plt.subplots(2, 2, figsize=(14, 8))
    axes = grid.ravel()
    width = 0.8 / max(1, len(methods))
    x = np.arange(len(conditions))
    for ax, (mid, lo, hi, label) in zip(axes, panels, strict=True):
        for j, m in enumerate(methods):
            vals = [by.get((c, m), {}).get(mid, math.nan) for c in conditions]
            low = [by.get((c, m), {}).get(lo, math.nan) for c in conditions]
            high = [by.get((c, m), {}).get(hi, math.nan) for c in conditions]
            v = np.array(vals, float)
            err = np.array([np.array(v) - np.array(low), np.array(high) - np.array(v)])
            ax.bar(x + (j - (len(methods) - 1) / 2) * width, v, width, label=METHOD_LABELS[m])
            ax.errorbar(
                x + (j - (len(methods) - 1) / 2) * width,
                v,
                yerr=np.nan_to_num(np.abs(err)),
                fmt="none",
                ecolor="k",
                elinewidth=0.8,
                capsize=2,
            )
        ax.set_xticks(x, conditions, rotation=20)
        ax.set_ylabel(label)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylim(0, 1.05)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[3].set_yscale("log")
    fig.suptitle("QuadCPG-v0 at 0.3 m/s, aid off: open loop vs feedback (medians, IQR)")
    fig.tight_layout()
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    os.replace(tmp, target)  # atomic: an interrupted run leaves the old figure or the new
