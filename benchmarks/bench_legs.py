"""One environment's legs in SIMD lanes against the scalar step, with peers, in one run.

``python benchmarks/bench_legs.py [--repeats 5] [--sim-seconds 20] [--out FILE.json]``

One worker process per layout — ``scalar`` (``QUADGAIT_SIMD=off``) and ``legs``
(``QUADGAIT_SIMD=auto``: an environment stepped alone puts its four legs in the AVX2 lanes) —
and the parent sends them the same runs in turn (repeat 1 of every run in both, then repeat
2, …), so that a load change weighs on both alike; every figure is a median over repeats.
Figures: a standing ``Simulator.step`` (steps per wall s) beside MuJoCo's ``mj_step`` on the
same URDF (``bench_core.mujoco_model``); one ``QuadTrot-v0`` and one ``QuadCPG-v0`` through
``gym.make`` (random actions; simulated s per wall s) beside ``Ant-v5``; and the Python-side
share of a ``QuadTrot-v0`` step (``bench_env.bench_overhead``, in the ``legs`` worker).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from collections.abc import Callable

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_worker import Worker, interleave  # noqa: E402

LAYOUTS = {"scalar": {"QUADGAIT_SIMD": "off"}, "legs": {"QUADGAIT_SIMD": "auto"}}
STAND = "Simulator.step standing"
MUJOCO = "MuJoCo mj_step, same URDF"
TROT = "QuadTrot-v0"
CPG = "QuadCPG-v0"
ANT = "Ant-v5"
STAND_STEPS = 20_000


def build_runs(sim_seconds: float) -> dict[str, tuple[Callable[[], float], float]]:
    """name -> (run returning its wall seconds, its amount: steps or simulated s)."""
    import gymnasium as gym
    import numpy as np
    from bench_core import mujoco_standing
    from bench_env import single_env_seconds
    from bench_quadcpg import timed_steps

    import quadgait_env

    sim = quadgait_env.Simulator()

    def stand() -> float:
        sim.reset()
        t = time.perf_counter()
        sim.step(STAND_STEPS)
        return time.perf_counter() - t

    runs = {STAND: (stand, STAND_STEPS), MUJOCO: (mujoco_standing(STAND_STEPS), STAND_STEPS)}
    for name in (TROT, ANT):
        env = gym.make(name)
        steps = int(round(sim_seconds / env.unwrapped.dt))
        runs[name] = (single_env_seconds(env, steps), steps * env.unwrapped.dt)
    cpg = gym.make(CPG)
    steps = int(round(sim_seconds / cpg.unwrapped.dt))
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, *cpg.action_space.shape))
    timed = timed_steps(cpg, actions.astype(cpg.action_space.dtype))
    runs[CPG] = (lambda: timed()[0], steps * cpg.unwrapped.dt)
    return runs


def worker(sim_seconds: float) -> int:
    """Serves timed runs: one run name a line on stdin, its wall and CPU seconds a line on
    stdout;
    ``overhead <repeats>`` answers ``bench_env.bench_overhead``."""
    import quadgait_env

    runs = build_runs(sim_seconds)
    hello = {
        "backend": quadgait_env.simd_backend(),
        "amounts": {n: a for n, (_, a) in runs.items()},
    }
    print(json.dumps(hello), flush=True)
    for line in sys.stdin:
        name = line.strip()
        if not name:
            break
        if name.startswith("overhead"):
            from bench_env import bench_overhead

            print(json.dumps(bench_overhead(int(name.split()[1]), sim_seconds)), flush=True)
        else:
            cpu = time.process_time()
            wall = runs[name][0]()
            print(json.dumps([wall, time.process_time() - cpu]), flush=True)
    return 0


def start_worker(variables: dict[str, str], sim_seconds: float) -> Worker:
    """A worker process under one layout's environment variables."""
    env = {**os.environ, **variables}
    env.pop("QUADGAIT_LAYOUT", None)
    return Worker([__file__, "--worker", str(sim_seconds)], env, "bench_legs")


def measure(repeats: int, sim_seconds: float) -> dict[str, object]:
    """Per layout, the median rate of every run (steps or simulated s per wall s, and per CPU
    s of the worker), the ratios of the targets, and the Python-side overhead of the legs
    layout."""
    workers = {name: start_worker(v, sim_seconds) for name, v in LAYOUTS.items()}
    try:
        names = list(workers["legs"].hello["amounts"])
        walls = interleave(workers, names, repeats)
        overhead = workers["legs"].ask(f"overhead {repeats}")
        rates, cpu_rates = (
            {
                lay: {
                    n: w.hello["amounts"][n] / statistics.median(t[k] for t in walls[lay][n])
                    for n in names
                }
                for lay, w in workers.items()
            }
            for k in (0, 1)
        )
        backends = {lay: w.hello["backend"] for lay, w in workers.items()}
    finally:
        for w in workers.values():
            w.close()

    def ratios(r: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
        return {
            lay: {
                "Simulator.step / MuJoCo": x[STAND] / x[MUJOCO],
                "QuadTrot-v0 / Ant-v5": x[TROT] / x[ANT],
                "QuadCPG-v0 / Ant-v5": x[CPG] / x[ANT],
            }
            for lay, x in r.items()
        } | {"legs / scalar": {n: r["legs"][n] / r["scalar"][n] for n in (STAND, TROT, CPG)}}

    return {
        "backends": backends,
        "per_wall_second": rates,
        "per_cpu_second": cpu_rates,
        "ratios_wall": ratios(rates),
        "ratios_cpu": ratios(cpu_rates),
        "overhead_legs": overhead,
        "repeats": repeats,
        "sim_seconds": sim_seconds,
        "load": os.getloadavg(),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", type=float, help=argparse.SUPPRESS)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--sim-seconds", type=float, default=20.0)
    parser.add_argument("--out", help="write the results as JSON here")
    args = parser.parse_args(argv)
    if args.worker is not None:
        return worker(args.worker)
    if args.repeats < 1 or args.sim_seconds <= 0:
        parser.error("--repeats must be >= 1 and --sim-seconds > 0")
    results = measure(args.repeats, args.sim_seconds)
    text = json.dumps(results, indent=2)
    print(text)
    if args.out:
        with open(args.out + ".tmp", "w") as f:
            f.write(text + "\n")
        os.replace(args.out + ".tmp", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
