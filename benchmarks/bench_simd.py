"""The SIMD speed ratios and their targets in one run, each figure measured under each SIMD backend.

``python benchmarks/bench_simd.py [--backends off,auto] [--repeats 5] [--quick]
[--out FILE.json]``

Every backend (a value of the environment variable ``QUADGAIT_SIMD``: ``off`` = the scalar
path, ``auto`` = the widest the CPU has; ``VALUE@DIR`` imports ``quadgait_env`` from the
source tree ``DIR`` instead, e.g. another commit built side by side) gets its own worker
process, started with that variable set; the parent sends the workers the same timed runs
in turn — repeat 1 of every run on every backend, then repeat 2, … — so that a load that
changes during the run weighs on the backends alike, and takes medians over the repeats
(after one warm-up run each). Ratios are formed from the medians of this run only. A native
module without the switch ignores the variable (then every backend measures the same code,
and ``simd_backend`` in the JSON says ``"n/a"``).

Figures (simulated seconds per wall second):

a. ``evaluate`` (the GA's and CMA-ES's batch) of populations of 20, 100 and 400 episodes
   (random normalised actions, one seed per row; episodes that fall end early, so the batch
   holds episodes of uneven length) on 1 and 2 threads, **per core** (divided by the thread
   count); target: ``auto`` ≥ 3× ``off``;
b. one ``QuadTrot-v0`` env through ``gym.make`` (0.25 s decisions, random actions) beside
   Gymnasium's MuJoCo ``Ant-v5``; target ≥ 3×;
c. N = 16 sub-envs: the native ``gym.make_vec("QuadTrot-v0")`` beside
   ``gymnasium.vector.SyncVectorEnv`` of 16, summed over the sub-envs; target ≥ 4×;
d. one ``QuadCPG-v0`` env (50 Hz, random actions) beside ``Ant-v5``; target ≥ 2.5×;
e. the bare physics step standing (servos holding, aid off): ``Simulator.step`` of the
   ``--sim-seconds`` at its 1 ms step in one call (scalar under ``off``, the four legs in
   lanes under ``auto`` on AVX2 or AVX-512), beside MuJoCo's ``mj_step`` on the same URDF
   (``bench_core.mujoco_model``, the same number of 1 ms steps); target ≥ 10×.

The run factories are those of ``bench_env.py`` (figures b, c) and ``bench_quadcpg.py`` (d).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_worker import Worker, interleave  # noqa: E402

#: Whether Gymnasium's MuJoCo envs can run (the ``bench`` extra); without it the Ant-v5
#: figures are left out and said to be.
HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None
#: The population sizes of figure a: a GA or CMA-ES population of 20-400 episodes.
POPULATIONS = (20, 100, 400)
THREADS = (1, 2)
N_VEC = 16
TROT = "QuadTrot-v0 (dt 0.25 s)"
CPG = "QuadCPG-v0 (50 Hz)"
ANT = "Ant-v5 (dt 0.05 s)"
SYNC = f"SyncVectorEnv N={N_VEC}"
STAND = "Simulator.step standing"
NATIVE = f"native make_vec N={N_VEC}"
MUJOCO = "MuJoCo mj_step standing, same URDF"
#: The targets: lower bounds on the ratios, ×.
TARGETS = {
    "evaluate": 3.0,
    "QuadTrot-v0 / Ant-v5": 3.0,
    "native make_vec / SyncVectorEnv": 4.0,
    "QuadCPG-v0 / Ant-v5": 2.5,
    "Simulator.step / MuJoCo": 10.0,
}


def evaluate_name(n: int, threads: int) -> str:
    return f"evaluate n={n} threads={threads}"


# --- the worker: runs timed runs under one backend ---------------------------------------


def build_runs(args: dict) -> dict[str, tuple[Callable[[], float], float, int]]:
    """The timed runs of a worker: name -> (run returning its wall seconds, simulated seconds
    per run, cores it may use). Built once (envs made, actions drawn) before any timing."""
    import gymnasium as gym
    import numpy as np
    from bench_env import single_env_seconds, vector_env_seconds
    from bench_quadcpg import timed_steps

    import quadgait_env  # (registers the environments)
    from quadgait_env import evaluate

    runs: dict[str, tuple[Callable[[], float], float, int]] = {}
    duration = args["episode_seconds"]
    for n in args["populations"]:
        x = np.random.default_rng(n).uniform(-1, 1, (n, 2))
        for threads in THREADS:
            # The simulated time of a population is its episodes' (falls end early); it is
            # the same on every repeat (deterministic), so the first run fixes it.
            sim = [0.0]

            def run(x=x, threads=threads, sim=sim) -> float:
                t = time.perf_counter()
                _, infos = evaluate(
                    x, seed=1, normalized=True, num_threads=threads, episode_duration=duration
                )
                wall = time.perf_counter() - t
                sim[0] = sum(i["simulated_time"] for i in infos)
                return wall

            run()
            runs[evaluate_name(n, threads)] = (run, sim[0], threads)
    sim_seconds = args["sim_seconds"]
    single = {TROT: gym.make("QuadTrot-v0")}
    if HAS_MUJOCO:
        single[ANT] = gym.make("Ant-v5")
    for name, env in single.items():
        steps = int(round(sim_seconds / env.unwrapped.dt))
        runs[name] = (single_env_seconds(env, steps), steps * env.unwrapped.dt, 1)
    cpg = gym.make("QuadCPG-v0")
    steps = int(round(sim_seconds / cpg.unwrapped.dt))
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, *cpg.action_space.shape))
    timed = timed_steps(cpg, actions.astype(cpg.action_space.dtype))
    runs[CPG] = (lambda: timed()[0], steps * cpg.unwrapped.dt, 1)
    simulator = quadgait_env.Simulator()
    stand_steps = max(1, int(round(sim_seconds / simulator.dt)))

    def stand() -> float:
        simulator.reset()
        t = time.perf_counter()
        simulator.step(stand_steps)
        return time.perf_counter() - t

    runs[STAND] = (stand, stand_steps * simulator.dt, 1)
    if HAS_MUJOCO:
        from bench_core import mujoco_standing

        runs[MUJOCO] = (mujoco_standing(stand_steps), stand_steps * simulator.dt, 1)
    vec_steps = max(1, int(round(sim_seconds / (0.25 * N_VEC))))
    for name, env in (
        (NATIVE, gym.make_vec("QuadTrot-v0", num_envs=N_VEC)),
        (SYNC, gym.make_vec("QuadTrot-v0", num_envs=N_VEC, vectorization_mode="sync")),
    ):
        runs[name] = (vector_env_seconds(env, vec_steps, []), vec_steps * N_VEC * 0.25, 2)
    return runs


def backend_name() -> str:
    """``quadgait_env.simd_backend()``, or ``"n/a"`` for a module without the switch."""
    import quadgait_env

    probe = getattr(quadgait_env, "simd_backend", None)
    return str(probe()) if callable(probe) else "n/a"


def worker(args: dict) -> int:
    """Serves timed runs: reads one run name a line on stdin, answers its wall seconds."""
    runs = build_runs(args)
    hello = {
        "backend": backend_name(),
        "runs": {
            name: {"sim_seconds": sim, "cores": cores} for name, (_, sim, cores) in runs.items()
        },
    }
    print(json.dumps(hello), flush=True)
    for line in sys.stdin:
        name = line.strip()
        if not name:
            break
        cpu = time.process_time()
        wall = runs[name][0]()
        print(json.dumps({"wall": wall, "cpu": time.process_time() - cpu}), flush=True)
    return 0


# --- the parent: interleaves the backends, forms medians and ratios ----------------------


def start_worker(backend: str, args: dict) -> Worker:
    """A worker process under one ``QUADGAIT_SIMD`` value (``VALUE@DIR``: importing
    ``quadgait_env`` from the source tree ``DIR``)."""
    value, _, tree = backend.partition("@")
    env = {**os.environ, "QUADGAIT_SIMD": value}
    if tree:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [tree, env.get("PYTHONPATH")]))
    return Worker([__file__, "--worker", json.dumps(args)], env, "bench_simd")


def measure(backends: list[str], args: dict, repeats: int) -> dict[str, dict]:
    """Per backend: the worker's report and the median rates (simulated s per wall s and per
    CPU s of the worker's threads) of every run."""
    workers = {b: start_worker(b, args) for b in backends}
    try:
        names = list(next(iter(workers.values())).hello["runs"])
        answers = interleave(workers, names, repeats)
        times = {
            b: {n: [(r["wall"], r["cpu"]) for r in runs] for n, runs in by_name.items()}
            for b, by_name in answers.items()
        }
    finally:
        for w in workers.values():
            w.close()
    out = {}
    for b, w in workers.items():
        info = w.hello["runs"]
        sim = {n: info[n]["sim_seconds"] for n in names}
        out[b] = {
            "simd_backend": w.hello["backend"],
            "sim_seconds_per_wall_second": {
                n: sim[n] / statistics.median(wall for wall, _ in t) for n, t in times[b].items()
            },
            "sim_seconds_per_cpu_second": {
                n: sim[n] / statistics.median(cpu for _, cpu in t) for n, t in times[b].items()
            },
            "wall_and_cpu_seconds": times[b],
            "sim_seconds_per_run": sim,
        }
    return out


def ratios(results: dict[str, dict], backends: list[str], populations) -> dict[str, dict]:
    """The issue's ratios: per backend, the peers; per backend after the first, vs the first."""
    out: dict[str, dict] = {}
    for b in backends:
        rate = results[b]["sim_seconds_per_wall_second"]
        per_core = {
            evaluate_name(n, t): rate[evaluate_name(n, t)] / t for n in populations for t in THREADS
        }
        results[b]["evaluate_sim_seconds_per_wall_second_per_core"] = per_core
        out[b] = {
            "native make_vec / SyncVectorEnv": rate[NATIVE] / rate[SYNC],
            "evaluate 2 threads / 1 thread (n=max)": rate[evaluate_name(populations[-1], 2)]
            / rate[evaluate_name(populations[-1], 1)],
        }
        if ANT in rate:
            out[b]["QuadTrot-v0 / Ant-v5"] = rate[TROT] / rate[ANT]
            out[b]["QuadCPG-v0 / Ant-v5"] = rate[CPG] / rate[ANT]
        if MUJOCO in rate:
            out[b]["Simulator.step / MuJoCo"] = rate[STAND] / rate[MUJOCO]
    base = backends[0]
    for b in backends[1:]:
        for label, key in (
            ("", "sim_seconds_per_wall_second"),
            (", CPU", "sim_seconds_per_cpu_second"),
        ):
            out[f"{b} / {base}{label}"] = {
                name: results[b][key][name] / results[base][key][name]
                for name in results[base][key]
            }
    return out


def verdicts(
    ratio: dict[str, dict], backends: list[str], names: dict[str, str] | None = None
) -> list[str]:
    """Each target stated before its measured number (the best backend's, last listed).
    ``names`` (backend -> ``simd_backend()``) flags backends that ran the same code."""
    best = backends[-1]
    lines = []
    names = names or {}
    if len(backends) > 1 and len({names.get(b, b) for b in backends}) == 1:
        lines.append(
            f"backends {', '.join(backends)} ran the same code (simd_backend: "
            f"{names[backends[0]]}): their ratios below are this run's noise floor"
        )
    for key in (
        "QuadTrot-v0 / Ant-v5",
        "native make_vec / SyncVectorEnv",
        "QuadCPG-v0 / Ant-v5",
        "Simulator.step / MuJoCo",
    ):
        if key not in ratio[best]:
            lines.append(f"{key}: not measured (MuJoCo missing: pip install -e '.[bench]')")
            continue
        value = ratio[best][key]
        ok = "met" if value >= TARGETS[key] else "not met"
        lines.append(f"{key} >= {TARGETS[key]:g}x ({best}): {value:.2f}x, {ok}")
    if len(backends) > 1:
        versus = ratio[f"{best} / {backends[0]}"]
        for name, value in versus.items():
            if name.startswith("evaluate"):
                ok = "met" if value >= TARGETS["evaluate"] else "not met"
                lines.append(
                    f"{name}: {best} / {backends[0]} >= {TARGETS['evaluate']:g}x: "
                    f"{value:.2f}x, {ok}"
                )
    return lines


def table(results: dict[str, dict], backends: list[str]) -> str:
    names = list(results[backends[0]]["sim_seconds_per_wall_second"])
    head = "| run | " + " | ".join(f"{b} ({results[b]['simd_backend']})" for b in backends)
    lines = [head + " |", "|---" * (len(backends) + 1) + "|"]
    for n in names:
        cells = []
        for b in backends:
            rate = results[b]["sim_seconds_per_wall_second"][n]
            per_core = results[b]["evaluate_sim_seconds_per_wall_second_per_core"].get(n)
            cells.append(f"{rate:.1f}" + ("" if per_core is None else f" ({per_core:.1f}/core)"))
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--backends",
        default="off,auto",
        help="QUADGAIT_SIMD values, comma-separated; ratios are against the first "
        "(default: off,auto)",
    )
    parser.add_argument("--repeats", type=int, help="timed runs per figure (default 5; 3 quick)")
    parser.add_argument(
        "--sim-seconds",
        type=float,
        help="simulated seconds per timed single/vector-env run (default 100; 10 quick)",
    )
    parser.add_argument(
        "--episode-seconds",
        type=float,
        help="episode_duration of the evaluate populations, s (default 3; 1 quick)",
    )
    parser.add_argument(
        "--populations",
        help="evaluate population sizes, comma-separated (default 20,100,400; 20,100 quick)",
    )
    parser.add_argument("--quick", action="store_true", help="small sizes, under a minute")
    parser.add_argument("--out", help="write the results as JSON to this file")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker is not None:
        return worker(json.loads(args.worker))
    quick = args.quick
    repeats = args.repeats if args.repeats is not None else (3 if quick else 5)
    sim_seconds = args.sim_seconds if args.sim_seconds is not None else (10.0 if quick else 100.0)
    episode = args.episode_seconds if args.episode_seconds is not None else (1.0 if quick else 3.0)
    sizes = args.populations or ("20,100" if quick else ",".join(map(str, POPULATIONS)))
    try:
        populations = [int(s) for s in sizes.split(",")]
    except ValueError:
        parser.error(f"--populations = {sizes!r} is invalid: expected integers, comma-separated")
    backends = [b for b in args.backends.split(",") if b]
    if repeats < 1:
        parser.error(f"--repeats = {repeats} is invalid: expected an integer >= 1")
    if not 0 < sim_seconds <= 10_000:
        parser.error(f"--sim-seconds = {sim_seconds} is invalid: expected a number in (0, 1e4]")
    if not 0.25 <= episode <= 600 or abs(round(episode / 0.25) * 0.25 - episode) > 1e-9:
        parser.error(
            f"--episode-seconds = {episode} is invalid: expected a multiple of 0.25 s in "
            "[0.25, 600]"
        )
    if not populations or any(not 1 <= n <= 100_000 for n in populations):
        parser.error(f"--populations = {sizes!r} is invalid: expected sizes in [1, 100000]")
    if not backends or any(
        not b.partition("@")[0].replace("_", "").isalnum()
        or ("@" in b and not (Path(b.partition("@")[2]) / "quadgait_env").is_dir())
        for b in backends
    ):
        parser.error(
            f"--backends = {args.backends!r} is invalid: expected QUADGAIT_SIMD values "
            "(off, auto, ...), each optionally @ a source tree holding quadgait_env, "
            "comma-separated"
        )
    from bench_env import machine

    worker_args = {
        "populations": populations,
        "episode_seconds": episode,
        "sim_seconds": sim_seconds,
    }
    results: dict[str, object] = {
        "command": " ".join([os.path.basename(sys.executable), *sys.argv]),
        "machine": machine(),
        "settings": {**worker_args, "repeats": repeats, "backends": backends},
    }
    start = time.perf_counter()
    measured = measure(backends, worker_args, repeats)
    ratio = ratios(measured, backends, populations)
    results["machine"]["load_average_end"] = os.getloadavg()
    results["wall_seconds"] = time.perf_counter() - start
    results["backends"] = measured
    results["ratios"] = ratio
    results["verdicts"] = verdicts(
        ratio, backends, {b: measured[b]["simd_backend"] for b in backends}
    )
    print(f"machine: {results['machine']}")
    print("\nsimulated seconds per wall second (median; evaluate also per core)\n")
    print(table(measured, backends))
    for group, values in ratio.items():
        print(f"\nratios, {group}")
        for name, value in values.items():
            print(f"  {name:<44} {value:8.2f}")
    print("\n" + "\n".join(results["verdicts"]))
    print(f"\n({results['wall_seconds']:.0f} s)")
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
