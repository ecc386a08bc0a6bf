"""Threads and engines of the RL entry points on this machine, in one run:

* ``--evaluate`` of the committed policy (docs/results/ppo_cpg/flat_decay, 20 episodes of
  20 s) with torch's default threads or one, and the native batch on all cores or one;
* PPO training throughput on ``QuadCPG-v0`` (control steps per wall second, PPO updates
  included): Stable-Baselines3 with 1 and 2 torch threads, and Ray RLlib with 2 env runners
  (each one native batch of half the sub-envs), same env, same PPO settings, same budget.

    python benchmarks/bench_rl.py [--timesteps 12288] [--out docs/results/bench_rl.json]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import torch

from quadgait_env.results import write_atomic
from quadgait_env.rl import quadcpg

ROOT = Path(__file__).resolve().parents[1]
POLICY = ROOT / "docs" / "results" / "ppo_cpg" / "flat_decay"


def evaluate_seconds(torch_threads: int | None, num_threads: int) -> dict:
    policy = quadcpg.load_policy(POLICY)
    default = torch.get_num_threads()
    t0 = time.perf_counter()
    ev = quadcpg.evaluate(policy, num_threads=num_threads, torch_threads=torch_threads)
    seconds = time.perf_counter() - t0
    return {
        "torch_threads": torch_threads or default,
        "rust_threads": num_threads or os.cpu_count(),
        "seconds": round(seconds, 2),
        "median_abs_error": ev["median_abs_error"],
        "load1": round(os.getloadavg()[0], 2),
    }


def sb3_rate(timesteps: int, torch_threads: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        quadcpg.train(
            Path(tmp) / "run",
            timesteps=timesteps,
            eval_episodes=0,
            final_episodes=0,
            checkpoint_minutes=1e6,
            torch_threads=torch_threads,
        )
        seconds = time.perf_counter() - t0
    return {
        "engine": "sb3",
        "torch_threads": torch_threads,
        "timesteps": timesteps,
        "seconds": round(seconds, 2),
        "steps_per_second": round(timesteps / seconds, 1),
        "load1": round(os.getloadavg()[0], 2),
    }


def rllib_rate(timesteps: int, workers: int) -> dict:
    from quadgait_env.rl import rllib

    config = quadcpg._run_config(0, quadcpg.NUM_ENVS, False, {}, {})
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        result = rllib.train(
            Path(tmp) / "run",
            config,
            timesteps=timesteps,
            minutes=None,
            num_workers=workers,
            checkpoint_minutes=1e6,
            num_threads=1,
        )
        seconds = time.perf_counter() - t0
        with open(Path(tmp) / "run" / "curve.csv") as f:
            rows = f.read().splitlines()[1:]
    iteration_rates = [float(r.split(",")[5]) for r in rows]
    return {
        "engine": f"rllib, {workers} env runners",
        "timesteps": result["timesteps"],
        "seconds_with_start_up": round(seconds, 2),
        "steps_per_second": round(sum(iteration_rates) / len(iteration_rates), 1),
        "iteration_steps_per_second": iteration_rates,
        "load1": round(os.getloadavg()[0], 2),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--timesteps", type=int, default=12288, help="Training steps per engine.")
    parser.add_argument("--out", default=str(ROOT / "docs" / "results" / "bench_rl.json"))
    parser.add_argument("--skip-evaluate", action="store_true", help="Only the training rates.")
    args = parser.parse_args(argv)
    record: dict = {"torch_default_threads": torch.get_num_threads(), "evaluate": [], "train": []}
    if not args.skip_evaluate:
        for torch_threads, rust in ((None, 0), (1, 0), (1, 1), (None, 1)):
            record["evaluate"].append(evaluate_seconds(torch_threads, rust))
            print(record["evaluate"][-1], flush=True)
    for step in (
        lambda: sb3_rate(args.timesteps, 1),
        lambda: sb3_rate(args.timesteps, 2),
        lambda: rllib_rate(args.timesteps, 2),
    ):
        record["train"].append(step())
        print(record["train"][-1], flush=True)
    write_atomic(args.out, json.dumps(record, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
