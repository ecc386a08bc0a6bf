"""The robustness run: tuning stages, evaluation cells, tables and figure (see the package
docs, :mod:`training.robustness`)."""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadgait_env import reflex
from quadgait_env.results import write_atomic
from training.robustness import report, store
from training.robustness.conditions import (
    BY_NAME,
    CMAES_FLAT,
    CONDITIONS,
    GAIT_RANGE,
    RANDOMISATION,
    TASK,
    THESIS_GA,
    Condition,
    episode_groups,
)
from training.robustness.rollout import EPISODE_KEYS, ConstantPolicy, Episodes, make_env, run
from training.robustness.tune import (
    EVAL_SEED,
    Budget,
    constant_actions,
    reflex_kwargs,
    reflex_policy,
    tune_constant,
    tune_reflex,
)

#: Keywords of a PPO run's configuration that describe its training randomisation, not the
#: policy's interface; dropped for the evaluation (the condition sets its own).
_TRAINING_ONLY = (
    "terrain",
    "terrain_rms",
    "terrain_correlation",
    "terrain_seed",
    "terrain_angle",
    "terrain_step_height",
    "terrain_step_run",
    "terrain_start",
    "push_force",
    "push_duration",
    "push_interval",
    "randomize_trunk_mass",
    "randomize_friction",
    "randomize_servo_gain",
    "randomize_contact_stiffness",
    "observation_noise",
)


@dataclass(frozen=True)
class Settings:
    """What a run does: evaluation episodes per cell and their duration (s), the CMA-ES
    budgets of (c) and (d), episodes per cell of the reflex ablation (0: none; the first
    seeds of the (d) cell's), the conditions, the PPO run folder (or None) and threads."""

    episodes: int
    duration: float
    retune: Budget
    reflex: Budget
    ablation_episodes: int = 20
    conditions: tuple[str, ...] = tuple(c.name for c in CONDITIONS)
    ppo: str | None = None
    num_threads: int = 0
    extra: dict[str, Any] = field(default_factory=dict)


QUICK = Settings(
    episodes=4,
    duration=4.0,
    retune=Budget(generations=2, episodes=2, duration=3.0),
    reflex=Budget(generations=3, episodes=1, duration=3.0),
    ablation_episodes=2,
)
FULL = Settings(
    episodes=40,
    duration=20.0,
    retune=Budget(generations=12, episodes=4, duration=10.0),
    reflex=Budget(generations=24, episodes=3, duration=10.0),
)


def _tuples(kw: dict[str, Any]) -> dict[str, Any]:
    return {k: tuple(v) if isinstance(v, list) else v for k, v in kw.items()}


def load_ppo(folder: str) -> tuple[Any, dict[str, Any], dict[str, Any]]:
    """(policy, interface keywords, description) of a PPO run folder holding ``policy.zip``,
    ``vecnormalize.pkl`` and ``config.json`` (with ``env_kwargs``), the layout of
    ``quadgait_env.rl.quadcpg`` runs, loaded by its ``load_policy`` (which rebuilds a
    residual or asymmetric run's controller)."""
    from quadgait_env.rl.quadcpg import load_policy

    root = Path(folder)
    policy = load_policy(root)
    kw = _tuples(dict(policy.config.get("env_kwargs", {})))
    kw = {k: v for k, v in kw.items() if k not in _TRAINING_ONLY}
    describe = {"folder": str(root), "env_kwargs": kw}
    return policy, kw, describe


def _cell_problem(n: int):
    def problem(record: dict[str, Any]) -> str | None:
        ep = record.get("episodes")
        if not isinstance(ep, dict) or set(ep) != set(EPISODE_KEYS):
            return "episodes missing or incomplete"
        for key, values in ep.items():
            if not isinstance(values, list) or len(values) != n:
                return f"{key} does not hold {n} values"
        for key in ("episode_return", "episode_velocity_error", "episode_speed_error"):
            if not all(store.finite(v) for v in ep[key]):
                return f"{key} holds a non-finite value"
        if not all(isinstance(f, bool) for f in ep["fell"]):
            return "fell holds a non-boolean"
        return None

    return problem


def _tune_problem(generations: int, key: str):
    def problem(record: dict[str, Any]) -> str | None:
        curve = record.get("curve")
        if not (isinstance(curve, list) and len(curve) == generations):
            return f"curve does not hold one entry for each of {generations} generations"
        unit = record.get("unit")
        if not (isinstance(unit, list) and all(store.finite(u) and -1 <= u <= 1 for u in unit)):
            return "unit is not a vector in [-1, 1]"
        params = record.get(key)
        if not isinstance(params, dict):
            return f"{key} is missing"
        try:
            reflex.check_parameters({**reflex.open_loop(**CMAES_FLAT), **params})
        except ValueError as exc:
            return str(exc)
        return None

    return problem


def eval_seeds(cond: Condition, episodes: int) -> list[list[int]]:
    """Reset seeds of an ``episodes``-episode evaluation of ``cond``, one list per env group
    (:func:`~training.robustness.conditions.episode_groups`): group g, episode j gets
    ``EVAL_SEED + 100 g + j``, so a smaller evaluation's episodes are a subset of a larger's."""
    groups = episode_groups(cond, episodes, tuning=False)
    return [[EVAL_SEED + 100 * g + j for j in range(size)] for g, (_, size) in enumerate(groups)]


def matching(cond: Condition, cell: dict[str, list], n_cell: int, n: int) -> dict[str, list]:
    """The episodes of an ``n_cell``-episode cell of ``cond`` whose seeds an ``n``-episode
    evaluation uses (n <= n_cell), in that evaluation's order."""
    flat = [s for group in eval_seeds(cond, n_cell) for s in group]
    index = [flat.index(s) for group in eval_seeds(cond, n) for s in group]
    return {k: [v[i] for i in index] for k, v in cell.items()}


class Run:
    """One robustness run into ``out`` (resumable: every stage is a validated JSON file)."""

    def __init__(self, out: Path, settings: Settings, progress: bool = True) -> None:
        from tqdm import tqdm

        self.out = out
        self.s = settings
        self.conditions: list[Condition] = [BY_NAME[c] for c in settings.conditions]
        total = (
            len(self.conditions) * settings.retune.generations
            + settings.reflex.generations
            + len(self.conditions) * (5 + (settings.ppo is not None))
            + len(self.conditions) * len(reflex.REFLEXES) * (settings.ablation_episodes > 0)
        )
        self.bar = tqdm(total=total, desc="robustness", unit="stage", disable=not progress)
        #: Wall seconds the stages of the results took when computed (loaded ones included).
        self.compute_seconds = 0.0

    def retuned(self, cond: Condition) -> dict[str, Any]:
        settings = {
            "stage": "cmaes_retuned",
            "condition": cond.name,
            "kwargs": cond.kwargs,
            "terrains": cond.tune_terrains,
            "task": TASK,
            "gait_range": GAIT_RANGE,
            "budget": asdict(self.s.retune),
            "x0": CMAES_FLAT,
        }
        path = self.out / "tuned" / f"cmaes_{cond.name}.json"
        self.bar.set_postfix_str(f"re-tune {cond.name}")
        record, computed = store.cached(
            path,
            settings,
            _tune_problem(self.s.retune.generations, "gait"),
            lambda: tune_constant(cond, CMAES_FLAT, self.s.retune, self.s.num_threads, self.bar),
        )
        if not computed:
            self.bar.update(self.s.retune.generations)
        return record

    def reflex(self) -> dict[str, Any]:
        settings = {
            "stage": "reflex",
            "conditions": [[c.name, c.kwargs, c.tune_terrains] for c in self.conditions],
            "task": TASK,
            "randomisation": RANDOMISATION,
            "reflex_kwargs": reflex_kwargs(),
            "parameters": [asdict(p) for p in reflex.PARAMETERS],
            "budget": asdict(self.s.reflex),
            "x0": CMAES_FLAT,
        }
        self.bar.set_postfix_str("reflex gains")
        record, computed = store.cached(
            self.out / "tuned" / "reflex.json",
            settings,
            _tune_problem(self.s.reflex.generations, "params"),
            lambda: tune_reflex(
                self.conditions, CMAES_FLAT, self.s.reflex, self.s.num_threads, self.bar
            ),
        )
        if not computed:
            self.bar.update(self.s.reflex.generations)
        return record

    def evaluate(
        self, cond: Condition, method: str, spec: dict[str, Any], policy_for, episodes: int
    ) -> dict:
        settings = {
            "stage": "evaluate",
            "method": method,
            "condition": cond.name,
            "kwargs": cond.kwargs,
            "terrains": cond.eval_terrains,
            "task": TASK,
            "episodes": episodes,
            "duration": self.s.duration,
            "seed": EVAL_SEED,
            "policy": spec,
        }

        def compute() -> dict[str, Any]:
            start = time.perf_counter()
            parts = []
            groups = episode_groups(cond, episodes, tuning=False)
            for (kw, size), seeds in zip(groups, eval_seeds(cond, episodes), strict=True):
                env_kw = {**spec["env_kwargs"], **TASK, **kw, "episode_duration": self.s.duration}
                env = make_env(size, self.s.num_threads, **env_kw)
                try:
                    parts.append(run(env, policy_for(env, env_kw, size), seeds))
                finally:
                    env.close()
            return {
                "episodes": Episodes.concat(parts).to_lists(),
                "wall_seconds": time.perf_counter() - start,
            }

        self.bar.set_postfix_str(f"{method} on {cond.name}")
        record, _ = store.cached(
            self.out / "cells" / f"{cond.name}__{method}.json",
            settings,
            _cell_problem(episodes),
            compute,
        )
        self.bar.update(1)
        return record

    def methods(self, retuned: dict[str, dict], tuned_reflex: dict[str, Any], ppo):
        """``{method: per-condition (spec, policy_for)}``."""

        def constant(gait: dict[str, float]):
            def make(env, env_kw, size):
                return ConstantPolicy(np.repeat(constant_actions([gait], env_kw), size, axis=0))

            return {"gait": gait, "env_kwargs": GAIT_RANGE}, make

        def with_reflex(params: dict[str, float]):
            def make(env, env_kw, size):
                return reflex_policy(env, params, size)

            return {"params": params, "env_kwargs": reflex_kwargs()}, make

        base = {k: tuned_reflex["params"][k] for k in ("frequency", "step_length", "step_height")}
        out = {
            "thesis_ga": lambda c: constant(THESIS_GA),
            "cmaes_flat": lambda c: constant(CMAES_FLAT),
            "cmaes_retuned": lambda c: constant(retuned[c.name]["gait"]),
            "reflex_open": lambda c: with_reflex(reflex.open_loop(**base)),
            "reflex": lambda c: with_reflex(tuned_reflex["params"]),
        }
        if ppo is not None:
            policy, kw, describe = ppo
            out["ppo"] = lambda c: ({**describe, "env_kwargs": kw}, lambda env, ekw, n: policy)
        return out

    def ablations(self, tuned_reflex: dict[str, Any]):
        """``{"reflex_without_<name>": (spec, policy_for)}``: (d) with one reflex's gains 0."""
        out = {}
        for name, gains in reflex.REFLEXES.items():
            params = {**tuned_reflex["params"], **dict.fromkeys(gains, 0.0)}

            def make(env, env_kw, size, params=params):
                return reflex_policy(env, params, size)

            spec = {"params": params, "env_kwargs": reflex_kwargs()}
            out[f"reflex_without_{name}"] = (spec, make)
        return out

    def execute(self, command: str) -> dict[str, Any]:
        start = time.perf_counter()
        retuned = {c.name: self.retuned(c) for c in self.conditions}
        tuned_reflex = self.reflex()
        ppo = load_ppo(self.s.ppo) if self.s.ppo else None
        methods = self.methods(retuned, tuned_reflex, ppo)
        cells: dict[str, dict[str, dict]] = {}
        rows = []
        for cond in self.conditions:
            cells[cond.name] = {}
            for method, make in methods.items():
                spec, policy_for = make(cond)
                record = self.evaluate(cond, method, spec, policy_for, self.s.episodes)
                cells[cond.name][method] = record["episodes"]
                summary = report.summarise(record["episodes"])
                rows.append({"condition": cond.name, "method": method, **summary})
                self.compute_seconds += record["wall_seconds"]
        ablation: dict[str, dict[str, dict]] = {}
        if self.s.ablation_episodes > 0:
            for cond in self.conditions:
                ablation[cond.name] = {}
                for method, (spec, policy_for) in self.ablations(tuned_reflex).items():
                    record = self.evaluate(cond, method, spec, policy_for, self.s.ablation_episodes)
                    ablation[cond.name][method] = record["episodes"]
                    self.compute_seconds += record["wall_seconds"]
        self.bar.close()
        wall = time.perf_counter() - start
        write_atomic(self.out / "robustness.csv", report.to_csv(rows))
        report.figure(rows, [c.name for c in self.conditions], self.out / "robustness.png")
        self.compute_seconds += sum(r["wall_seconds"] for r in retuned.values())
        self.compute_seconds += tuned_reflex["wall_seconds"]
        md = self.markdown(command, rows, cells, retuned, tuned_reflex, ppo, wall)
        if ablation:
            md += "\n".join(ablation_lines(self.s, cells, ablation)) + "\n"
        write_atomic(self.out / "robustness.md", md)
        return {"rows": rows, "cells": cells, "wall_seconds": wall}

    def markdown(self, command, rows, cells, retuned, tuned_reflex, ppo, wall) -> str:
        s = self.s
        names = [c.name for c in self.conditions]
        lines = [
            "# Robustness: open loop vs feedback on QuadCPG-v0",
            "",
            f"Command: `{command}`. Task: trot at a commanded {TASK['command_velocity']} m/s "
            f"(yaw 0), aid off; {s.episodes} seeded episodes of {s.duration:g} s per cell, the "
            "same seeds (and terrains) for every method of a condition. Wall time of this "
            f"invocation {wall:.0f} s; the stages of these results took {self.compute_seconds:.0f}"
            " s of wall time when they were computed (stages loaded on resume included).",
            "",
            "Conditions: "
            + "; ".join(f"**{c.name}** — {c.doc}" for c in self.conditions)
            + ". Rough-terrain cells spread their episodes over the terrain seeds listed in "
            "`training/robustness/conditions.py` (disjoint from the tuning terrains).",
            "",
            "Methods: **(a)** the thesis GA gait at 0.3 m/s (Table 6.1, energy fitness: "
            f"f = {THESIS_GA['frequency']:g} Hz, h_s = {THESIS_GA['step_height']:g} m, "
            f"B = v/f = {THESIS_GA['step_length']:.4g} m) and **(b)** the benchmark's CMA-ES "
            "optimum on flat ground (docs/results/benchmark, thesis2d, energy: "
            f"f = {CMAES_FLAT['frequency']:.4g} Hz, h_s = {CMAES_FLAT['step_height']:.4g} m, "
            f"B = {CMAES_FLAT['step_length']:.4g} m), both tuned in QuadTrot-v0 with the "
            "walking aid on and run here as constant actions with it off; **(c)** CMA-ES on the "
            "QuadCPG-v0 return, constant (f, B, h_s) re-tuned on each condition from (b); "
            "**(d)** the CPG with reflexes (`quadgait_env/reflex.py`), base gait and ten gains "
            "tuned by CMA-ES on all conditions at once with model randomisation, and **(d0)** "
            "its base gait with every gain 0; **(e)** the PPO policy of the run folder named "
            "below (its config.json: conditions, residual, asymmetric critic).",
            "",
            "Metrics: **fall rate** = fraction of episodes ending in a fall, with its 95 % "
            "Wilson interval; **velocity error** = per episode the mean over control steps of "
            "|x_velocity − v_cmd| (`episode_velocity_error`), median [IQR] over all episodes "
            "(a fallen episode's mean runs to the fall; it includes the surge within each "
            "stride); **speed error** = |mean velocity − v_cmd| (`episode_speed_error`), "
            "median [IQR]; **CoT** = E / (m g d) "
            "(`episode_cost_of_transport`), median [IQR] over the episodes that did not fall; "
            "v̄ = median achieved mean velocity; return = median QuadCPG-v0 return.",
            "",
            report.markdown_table(rows),
            "",
            "## Verdicts",
            "",
            f"Criterion (for every line below, stated before its numbers): {report.CRITERION}. "
            "Table: the verdict of the first method against the second (methods by letter as "
            "above).",
            "",
            *report.verdict_table(cells, names),
            "",
            *report.tally(cells, names),
            *report.ppo_criterion(cells, names),
            "",
            "Reading (numbers: medians; 'best open-loop value' = the lowest of (a), (b), (c) on "
            "that measure alone, so each comparison is against the strongest open-loop number; "
            "the verdicts are the criterion's):",
            "",
            *report.reading(cells, names),
            "",
            "Every comparison with its numbers:",
            "",
            *report.verdicts(cells, names),
            "",
            "## Tuned parameters",
            "",
            f"(c) CMA-ES re-tuned per condition ({s.retune.generations} generations, "
            f"{s.retune.episodes} episodes of {s.retune.duration:g} s per candidate, from (b)):",
            "",
            "| condition | f Hz | B m | h_s m | best return of a sample | episodes |",
            "|---|---|---|---|---|---|",
        ]
        for name, r in retuned.items():
            g = r["gait"]
            lines.append(
                f"| {name} | {g['frequency']:.3f} | {g['step_length']:.4f} | "
                f"{g['step_height']:.4f} | {r['best_sample_return']:.1f} | {r['episodes']} |"
            )
        b = s.reflex
        lines += [
            "",
            f"(d) reflex controller ({b.generations} generations, {b.episodes} episodes of "
            f"{b.duration:g} s per candidate and condition, model randomisation "
            f"{json.dumps(RANDOMISATION)}; {tuned_reflex['episodes']} episodes):",
            "",
            "| parameter | value | range | unit | meaning |",
            "|---|---|---|---|---|",
        ]
        for p in reflex.PARAMETERS:
            v = tuned_reflex["params"][p.name]
            lines.append(f"| {p.name} | {v:.4g} | [{p.low:g}, {p.high:g}] | {p.unit} | {p.doc} |")
        lines += ["", "## PPO", ""]
        if ppo is None:
            lines.append(
                "(e) not run: no PPO policy was given (`--ppo`), so the table has no PPO rows."
            )
        else:
            lines.append(
                f"(e) policy `{ppo[2]['folder']}`, interface keywords "
                f"`{json.dumps(ppo[1])}` (training-randomisation keywords dropped)."
            )
        curve = tuned_reflex["curve"]
        lines += [
            "",
            "Reflex tuning curve (best / median return per generation): "
            + ", ".join(f"{c['best']:.2f}/{c['median']:.2f}" for c in curve)
            + ".",
            "",
        ]
        return "\n".join(lines)


def ablation_lines(settings: Settings, cells, ablation) -> list[str]:
    """The reflex-ablation section of the report: per condition and ablated reflex, falls,
    tracking errors and the verdict of (d) against it."""
    lines = [
        "## Reflex ablation",
        "",
        f"(d) with one reflex switched off (its gains 0), {settings.ablation_episodes} episodes "
        "per cell. Verdict: (d) on the same episodes (seeds and terrains, a subset of its cell) "
        "against the ablated controller under the criterion above — *better* means the reflex "
        "helps there.",
        "",
        "| condition | without | falls | speed error m/s | velocity error m/s | (d) vs it |",
        "|---|---|---|---|---|---|",
    ]
    for cond, variants in ablation.items():
        full = matching(
            BY_NAME[cond], cells[cond]["reflex"], settings.episodes, settings.ablation_episodes
        )
        r = report.summarise(full)
        lines.append(
            f"| {cond} | nothing: (d) itself | {r['falls']}/{r['episodes']} | "
            f"{r['speed_error_median']:.3f} | {r['velocity_error_median']:.3f} | – |"
        )
        for method, episodes in variants.items():
            r = report.summarise(episodes)
            verdict = report.compare(full, episodes)[0]
            lines.append(
                f"| {cond} | {method.removeprefix('reflex_without_')} | {r['falls']}/"
                f"{r['episodes']} | {r['speed_error_median']:.3f} | "
                f"{r['velocity_error_median']:.3f} | {verdict} |"
            )
    return [*lines, ""]


def finish(out: Path, figure: str | None) -> None:
    """Copies the figure to ``figure`` (if given), atomically."""
    if figure:
        target = Path(figure)
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(f".{target.name}.tmp")
        shutil.copyfile(out / "robustness.png", tmp)
        os.replace(tmp, target)
