"""Throughput of the ``QuadTrot-v0`` Gymnasium environment, with peers measured in the same run.

``python benchmarks/bench_env.py [--repeats 5] [--sim-seconds 100] [--out FILE.json]``

Figures (medians over repeats; random actions, pre-drawn, episodes reset as they end). The
runs compared in a figure alternate within each repeat, so that a load that changes during
the run (a shared machine) weighs on them alike:

a. single env, simulated seconds per wall second (steps × ``env.dt``) through ``gym.make``:
   ``QuadTrot-v0`` at its default 0.25 s decision interval and at 0.05 s (Ant's step), beside
   Gymnasium's MuJoCo ``Ant-v5`` (dt 0.05 s);
b. N = 16 sub-envs: the native batch (``gym.make_vec``) beside
   ``gymnasium.vector.SyncVectorEnv`` of the same env, sub-env steps per second;
c. the native batch on 1 and 2 threads (``num_threads``);
d. the Python-side cost of a step, as a share of the physics (Rust) time of a default
   decision: at 1 physics step per decision, ``env.step`` through ``gym.make``'s wrappers
   and the bare ``QuadTrotEnv.step`` less the native ``_core`` step; the physics time of one
   1 ms step is the slope of the native step time between 100 and 1000 physics steps per
   decision, and the binding's per-call cost the native time at 1 physics step less that.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from typing import TypeVar

import gymnasium as gym
import numpy as np

import quadgait_env  # noqa: F401  (registers QuadTrot-v0)
from quadgait_env import QuadTrotEnv, QuadTrotVectorEnv

N_VEC = 16
T = TypeVar("T")


def alternating(runs: dict[str, Callable[[], T]], repeats: int) -> dict[str, list[T]]:
    """``repeats`` results of each run (after one warm-up run each), the runs alternating
    within each repeat, so that a load that changes during the run weighs on them alike."""
    times: dict[str, list[T]] = {name: [] for name in runs}
    for run in runs.values():
        run()
    for _ in range(repeats):
        for name, run in runs.items():
            times[name].append(run())
    return times


def medians(runs: dict[str, Callable[[], float]], repeats: int) -> dict[str, float]:
    """Median of ``repeats`` timings of each run (:func:`alternating`)."""
    return {name: statistics.median(t) for name, t in alternating(runs, repeats).items()}


def single_env_seconds(env: gym.Env, steps: int) -> Callable[[], float]:
    """Wall time of ``steps`` random steps (resetting at episode ends)."""
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, *env.action_space.shape))
    actions = actions.astype(env.action_space.dtype)

    def run() -> float:
        env.reset(seed=0)
        t = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        return time.perf_counter() - t

    return run


def vector_env_seconds(
    env: gym.vector.VectorEnv, steps: int, busy: list[float]
) -> Callable[[], float]:
    """Wall time of ``steps`` random batch steps (the vector env autoresets); appends the
    process's CPU time over the wall time (the cores it kept busy) to ``busy``."""
    shape = env.action_space.shape
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, *shape)).astype(np.float32)

    def run() -> float:
        env.reset(seed=0)
        t, cpu = time.perf_counter(), time.process_time()
        for a in actions:
            env.step(a)
        wall = time.perf_counter() - t
        busy.append((time.process_time() - cpu) / wall)
        return wall

    return run


def vector_medians(
    envs: dict[str, gym.vector.VectorEnv], steps: int, repeats: int
) -> tuple[dict[str, float], dict[str, float]]:
    """Median wall time (s) of ``steps`` random batch steps of each vector env, and median
    CPU cores it kept busy (:func:`vector_env_seconds`); closes the envs."""
    busy: dict[str, list[float]] = {name: [] for name in envs}
    wall = medians(
        {name: vector_env_seconds(env, steps, busy[name]) for name, env in envs.items()}, repeats
    )
    for env in envs.values():
        env.close()
    return wall, {name: statistics.median(b) for name, b in busy.items()}


def bench_single(repeats: int, sim_seconds: float) -> dict[str, float]:
    envs = {
        "QuadTrot-v0 (dt 0.25 s)": gym.make("QuadTrot-v0"),
        "QuadTrot-v0 (dt 0.05 s)": gym.make("QuadTrot-v0", decision_interval=0.05),
        "Ant-v5 (dt 0.05 s)": gym.make("Ant-v5"),
    }
    steps = {name: int(round(sim_seconds / env.unwrapped.dt)) for name, env in envs.items()}
    runs = {name: single_env_seconds(env, steps[name]) for name, env in envs.items()}
    wall = medians(runs, repeats)
    for env in envs.values():
        env.close()
    return {name: steps[name] * envs[name].unwrapped.dt / wall[name] for name in envs}


def bench_vector(repeats: int, sim_seconds: float) -> dict[str, dict[str, float]]:
    """Sub-env steps per second of N = 16 sub-envs (default 0.25 s decisions), and the CPU
    cores each run kept busy."""
    steps = max(1, int(round(sim_seconds / (0.25 * N_VEC))))
    envs = {
        "native make_vec (one thread per core)": gym.make_vec("QuadTrot-v0", num_envs=N_VEC),
        "native, num_threads=1": QuadTrotVectorEnv(num_envs=N_VEC, num_threads=1),
        "native, num_threads=2": QuadTrotVectorEnv(num_envs=N_VEC, num_threads=2),
        "SyncVectorEnv": gym.make_vec("QuadTrot-v0", num_envs=N_VEC, vectorization_mode="sync"),
    }
    wall, busy = vector_medians(envs, steps, repeats)
    return {
        "sub_env_steps_per_second": {name: steps * N_VEC / wall[name] for name in envs},
        "cpu_cores_busy": busy,
    }


def bench_overhead(repeats: int, sim_seconds: float) -> dict[str, float]:
    """Per-decision times, µs: the Python-side cost measured at 1 physics step per decision
    (where it dominates), against the physics of a default decision (250 physics steps)."""
    calls = 20_000
    long = {"episode_duration": 600.0}

    def core_step_seconds(steps: int, **kwargs: float) -> Callable[[], float]:
        """Wall time of ``steps`` native ``step`` calls (random actions)."""
        env = QuadTrotEnv(**kwargs)
        actions = np.random.default_rng(0).uniform(-1, 1, (steps, 2))
        core = env._core

        def run() -> float:
            core.reset(0)
            t = time.perf_counter()
            for a in actions:
                _, _, terminated, truncated, _ = core.step(a)
                if terminated or truncated:
                    core.reset(None)
            return time.perf_counter() - t

        return run

    default_steps = int(round(sim_seconds / 0.25))
    t = medians(
        {
            "core k=1": core_step_seconds(calls, decision_interval=1e-3, **long),
            "bare k=1": single_env_seconds(QuadTrotEnv(decision_interval=1e-3, **long), calls),
            "wrapped k=1": single_env_seconds(
                gym.make("QuadTrot-v0", decision_interval=1e-3, **long), calls
            ),
            "core k=100": core_step_seconds(default_steps, decision_interval=0.1, **long),
            "core k=1000": core_step_seconds(default_steps, decision_interval=1.0, **long),
            "core default": core_step_seconds(default_steps),
        },
        repeats,
    )
    per_call = {name: t[name] / calls for name in ("core k=1", "bare k=1", "wrapped k=1")}
    physics_step = (t["core k=1000"] - t["core k=100"]) / (900 * default_steps)
    binding = per_call["core k=1"] - physics_step
    physics = t["core default"] / default_steps - binding
    bare = per_call["bare k=1"] - per_call["core k=1"]
    wrapped = per_call["wrapped k=1"] - per_call["core k=1"]
    return {
        "physics per 1 ms step": physics_step * 1e6,
        "physics per default decision (250 steps)": physics * 1e6,
        "native _core.step call overhead": binding * 1e6,
        "QuadTrotEnv.step Python code": bare * 1e6,
        "gym.make wrappers + QuadTrotEnv.step": wrapped * 1e6,
        "QuadTrotEnv.step Python share (%)": 100 * bare / physics,
        "gym.make step Python share (%)": 100 * wrapped / physics,
        "gym.make step share incl. binding (%)": 100 * (wrapped + binding) / physics,
    }


def machine() -> dict[str, object]:
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        model = next(
            line.split(":", 1)[1].strip()
            for line in lscpu.splitlines()
            if line.startswith("Model name")
        )
    except (OSError, subprocess.CalledProcessError, StopIteration):
        model = platform.processor()
    try:
        commit = subprocess.run(
            ["git", "describe", "--always", "--dirty"], capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return {
        "commit": commit,
        "cpu": model,
        "nproc": os.cpu_count(),
        "python": platform.python_version(),
        "gymnasium": gym.__version__,
        "mujoco": _version("mujoco"),
        "load_average_start": os.getloadavg(),
    }


def _version(package: str) -> str:
    """The installed version of ``package``, or ``"not installed"``."""
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def parser_of(doc: str) -> argparse.ArgumentParser:
    """The options every benchmark script takes (``--repeats``, ``--sim-seconds``, ``--out``),
    described by the first line of ``doc``."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per figure")
    parser.add_argument(
        "--sim-seconds", type=float, default=100.0, help="simulated seconds per timed run"
    )
    parser.add_argument("--out", help="write the results as JSON to this file")
    return parser


def parse(parser: argparse.ArgumentParser) -> tuple[argparse.Namespace, dict[str, object]]:
    """The checked arguments, and the results' header: the command line and the machine."""
    args = parser.parse_args()
    if args.repeats < 1 or not args.sim_seconds > 0:
        parser.error("--repeats must be >= 1 and --sim-seconds > 0")
    return args, {
        "command": " ".join([os.path.basename(sys.executable), *sys.argv]),
        "machine": machine(),
    }


def report(
    results: dict[str, object],
    sections: list[tuple[str, dict[str, float]]],
    out: str | None,
    fmt: str,
) -> None:
    """Prints each ``(title, figures)`` section (names left-aligned, values formatted by
    ``fmt``, e.g. ``"<44 12.2f"``: the name's and the value's format specs) and writes
    ``results`` as JSON to ``out`` (if given)."""
    name_spec, value_spec = fmt.split()
    for title, figures in sections:
        print(f"\n{title}")
        for name, value in figures.items():
            print(f"  {name:{name_spec}} {value:{value_spec}}")
    if out:
        with open(out, "w") as f:
            json.dump(results, f, indent=1)


def main() -> int:
    args, results = parse(parser_of(__doc__))
    single = bench_single(args.repeats, args.sim_seconds)
    vector = bench_vector(args.repeats, args.sim_seconds)
    overhead = bench_overhead(args.repeats, args.sim_seconds)
    results["machine"]["load_average_end"] = os.getloadavg()
    ant = single["Ant-v5 (dt 0.05 s)"]
    rate = vector["sub_env_steps_per_second"]
    sync = rate["SyncVectorEnv"]
    one, two = rate["native, num_threads=1"], rate["native, num_threads=2"]
    results.update(
        {
            "single_env_sim_seconds_per_wall_second": single,
            "vector_N16_sub_env_steps_per_second": rate,
            "vector_N16_cpu_cores_busy": vector["cpu_cores_busy"],
            "python_overhead_us": overhead,
            "ratios": {
                "QuadTrot (0.25 s) / Ant-v5": single["QuadTrot-v0 (dt 0.25 s)"] / ant,
                "QuadTrot (0.05 s) / Ant-v5": single["QuadTrot-v0 (dt 0.05 s)"] / ant,
                "native make_vec / SyncVectorEnv": (
                    rate["native make_vec (one thread per core)"] / sync
                ),
                "2 threads / 1 thread": two / one,
            },
        }
    )
    print(f"machine: {results['machine']}")
    sections = (
        "single_env_sim_seconds_per_wall_second",
        "vector_N16_sub_env_steps_per_second",
        "vector_N16_cpu_cores_busy",
        "python_overhead_us",
        "ratios",
    )
    report(results, [(k, results[k]) for k in sections], args.out, "<44 12.2f")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
