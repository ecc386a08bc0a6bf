"""PPO on Ray RLlib (new API stack) for ``QuadCPG-v0``: the same native batch, the same
keywords and the same PPO settings as the Stable-Baselines3 backend (:mod:`.quadcpg`), on
env runners that may live on other machines of a Ray cluster.

Each of the ``num_workers`` env runners steps one native batch
(:class:`~quadgait_env.envs.quadcpg_vector.QuadCPGVectorEnv`, ``gym_env_vectorize_mode=
"vector_entry_point"``: its sub-envs are stepped in Rust, no Python loop over them) of
``num_envs / num_workers`` sub-envs; with ``num_workers=0`` the driver steps all ``num_envs``
itself. RLlib resets env runner ``w`` (1, 2, …; 0 is the driver) with seed ``seed + w``;
:class:`RunnerSeeds` turns that into ``reset(seed=(seed + w) * n + i)`` for its sub-env ``i``
of ``n``, so no two runners draw the same episodes and each sub-env has exactly the bits of a
single ``QuadCPG-v0`` reset with that seed.

PPO settings are :data:`quadgait_env.rl.quadcpg.PPO_DEFAULTS` mapped onto RLlib's
(:func:`ppo_config`): a train batch of ``n_steps x num_envs`` control steps, minibatches of
``batch_size``, ``n_epochs`` epochs, SB3's clipped objective without a KL term or value
clipping, gradient norm 0.5, a tanh MLP of ``net_arch`` (separate value network, as SB3's
``MlpPolicy``). Observations are normalised by RLlib's ``MeanStdFilter`` (running mean and
standard deviation, as VecNormalize); rewards are not normalised, and ``log_std_init`` has no
RLlib counterpart (RLlib's module outputs the log standard deviation). ``lr_decay`` decays
linearly over a ``timesteps`` budget (RLlib's schedules count env steps).

A run folder holds ``config.json``, ``curve.csv`` (per training iteration: wall seconds, env
steps, episodes, the mean episode return, env steps per second), TensorBoard logs in
``tensorboard/``, checkpoints in ``checkpoints/`` (RLlib's ``save_to_path`` into a temporary
folder renamed into place; ``resume=True`` continues from the newest), and at the end the
trained algorithm in ``rllib_policy/``.

Needs the ``rllib`` extra (``pip install "quadgait-env[rllib]"``).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

_NEEDS_RLLIB = (
    "the rllib backend needs the 'rllib' extra (Ray RLlib and its dependencies): "
    "pip install 'quadgait-env[rllib]'"
)
try:
    import ray
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.connectors.env_to_module.mean_std_filter import MeanStdFilter
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(_NEEDS_RLLIB) from exc

from quadgait_env.results import check_out_dir, write_atomic, write_checkpoint_folder  # noqa: E402
from quadgait_env.rl.cli import TORCH_THREADS  # noqa: E402

ENV_ID = "QuadCPG-v0"

#: The name :func:`make_batch` is registered under in Ray's registry (RLlib's env runners
#: look it up there, on any machine of the cluster).
RLLIB_ENV = "quadgait-QuadCPG-v0-native"

#: PPO settings the SB3 backend has and this one cannot honour.
UNSUPPORTED = ("use_sde", "sde_sample_freq", "ortho_init", "target_kl")

#: Steps of each env runner recorded in ``first_steps.json``.
TRACE_STEPS = 3

CURVE_COLUMNS = (
    *"iteration wall_seconds timesteps episodes episode_return_mean".split(),
    *"env_steps_per_second load1".split(),
)


class RunnerSeeds(gym.vector.VectorWrapper):
    """The native batch of one env runner: ``reset(seed=s)`` resets sub-env ``i`` of ``n``
    with ``s * n + i`` (RLlib passes ``s = seed + w`` to runner ``w``), so runners draw
    disjoint seeds; ``reset(seed=None)`` continues each sub-env's own stream. ``trace``
    holds the first seeded reset's seeds and observations and the first
    :data:`TRACE_STEPS` steps' actions, observations and rewards as RLlib saw them (the run
    writes them to ``first_steps.json``, so anyone can replay them on a native batch)."""

    def __init__(self, env: gym.vector.VectorEnv) -> None:
        super().__init__(env)
        self.trace: dict[str, Any] = {}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is None:
            return self.env.reset(seed=None, options=options)
        n = self.env.num_envs
        seeds = [int(seed) * n + i for i in range(n)]
        obs, info = self.env.reset(seed=seeds, options=options)
        if not self.trace:
            self.trace = {"seeds": seeds, "reset_obs": obs.tolist(), "steps": []}
        return obs, info

    def step(self, actions):
        obs, rewards, terminated, truncated, info = self.env.step(actions)
        steps = self.trace.get("steps")
        if steps is not None and len(steps) < TRACE_STEPS:
            a = np.asarray(actions, dtype=np.float64).tolist()
            steps.append({"actions": a, "obs": obs.tolist(), "rewards": rewards.tolist()})
        return obs, rewards, terminated, truncated, info


def _trace(runner: Any) -> dict[str, Any]:
    env = runner.env
    while not isinstance(env, RunnerSeeds):
        env = env.env
    return {"worker_index": int(runner.worker_index), **env.trace}


def make_batch(env_config: dict[str, Any]) -> gym.vector.VectorEnv:
    """RLlib's env creator (run in each env runner): the ``QuadCPG-v0`` native batch of
    ``env_config["num_envs"]`` sub-envs on ``num_threads`` Rust threads, keywords
    ``env_config["env_kwargs"]``, in :class:`RunnerSeeds`. Sets the runner's torch threads
    to ``torch_threads``."""
    import torch

    from quadgait_env.envs.quadcpg_vector import QuadCPGVectorEnv

    torch.set_num_threads(int(env_config.get("torch_threads", TORCH_THREADS)))
    batch = QuadCPGVectorEnv(
        num_envs=int(env_config["num_envs"]),
        num_threads=int(env_config.get("num_threads", 0)),
        **env_config.get("env_kwargs", {}),
    )
    return RunnerSeeds(batch)


def _mean_std_filter(*_args: Any, **_kwargs: Any) -> MeanStdFilter:
    return MeanStdFilter()


def ppo_config(
    *,
    seed: int,
    num_envs: int,
    num_workers: int,
    ppo: dict[str, Any],
    env_kwargs: dict[str, Any],
    num_threads: int = 0,
    torch_threads: int = TORCH_THREADS,
    timesteps: int | None = None,
) -> PPOConfig:
    """The RLlib ``PPOConfig`` of a run (see the module docstring); ValueError for a
    ``num_envs`` that the runners cannot share evenly or an unsupported PPO setting."""
    if num_workers < 0 or isinstance(num_workers, bool) or not isinstance(num_workers, int):
        raise ValueError(f"num_workers = {num_workers!r} is invalid: expected an integer >= 0")
    runners = max(num_workers, 1)
    if num_envs % runners:
        raise ValueError(
            f"num_envs = {num_envs!r} is invalid with num_workers = {num_workers}: expected a "
            "multiple of the env runners (each steps one native batch of the same size)"
        )
    unsupported = sorted(k for k in UNSUPPORTED if ppo.get(k))
    if unsupported:
        raise ValueError(f"ppo_kwargs = {unsupported!r} is invalid with the rllib backend")
    lr = float(ppo["learning_rate"])
    if ppo.get("lr_decay"):
        if timesteps is None:
            raise ValueError(
                "lr_decay = True is invalid with the rllib backend and a --minutes budget "
                "(RLlib's schedules count env steps): pass --timesteps, or --ppo lr_decay=False"
            )
        lr = [[0, lr], [int(timesteps), 0.0]]
    from ray.tune.registry import register_env

    register_env(RLLIB_ENV, make_batch)
    env_config = {
        "num_envs": num_envs // runners,
        "num_threads": num_threads,
        "torch_threads": torch_threads,
        "env_kwargs": dict(env_kwargs),
    }
    return (
        PPOConfig()
        .environment(
            env=RLLIB_ENV, env_config=env_config, normalize_actions=False, clip_actions=True
        )
        .env_runners(
            num_env_runners=num_workers,
            num_envs_per_env_runner=num_envs // runners,
            gym_env_vectorize_mode="vector_entry_point",
            rollout_fragment_length=int(ppo["n_steps"]),
            env_to_module_connector=_mean_std_filter,
        )
        .learners(num_learners=0)
        .training(
            train_batch_size_per_learner=int(ppo["n_steps"]) * num_envs,
            minibatch_size=int(ppo["batch_size"]),
            num_epochs=int(ppo["n_epochs"]),
            lr=lr,
            gamma=float(ppo["gamma"]),
            lambda_=float(ppo["gae_lambda"]),
            clip_param=float(ppo["clip_range"]),
            entropy_coeff=float(ppo["ent_coef"]),
            vf_loss_coeff=float(ppo.get("vf_coef", 0.5)),
            grad_clip=float(ppo.get("max_grad_norm", 0.5)),
            grad_clip_by="global_norm",
            use_kl_loss=False,
            vf_clip_param=math.inf,
        )
        .rl_module(
            model_config=DefaultModelConfig(
                fcnet_hiddens=list(ppo["net_arch"]),
                fcnet_activation="tanh",
                vf_share_layers=False,
            )
        )
        .debugging(seed=seed)
        .reporting(metrics_num_episodes_for_smoothing=100)
    )


def _metric(result: dict[str, Any], *path: str, default: float = math.nan) -> float:
    node: Any = result
    for key in path:
        if not isinstance(node, dict) or key not in node:
            return default
        node = node[key]
    return float(node)


def train(
    out: str | os.PathLike[str],
    config: dict[str, Any],
    *,
    timesteps: int | None,
    minutes: float | None,
    num_workers: int,
    ray_address: str | None = None,
    resume: bool = False,
    checkpoint_minutes: float = 2.0,
    num_threads: int = 0,
    torch_threads: int = TORCH_THREADS,
) -> dict[str, Any]:
    """Trains PPO on RLlib into ``out`` with the run settings ``config`` (those of
    :func:`quadgait_env.rl.quadcpg._run_config`, validated there); the budget is
    ``timesteps`` env steps (rounded up to whole train batches) or ``minutes`` of wall time,
    both counting what a resumed run had done. Connects to the Ray cluster at
    ``ray_address`` (None: a local Ray on this machine, started here). Returns
    ``timesteps``, ``episodes``, ``wall_seconds``, ``env_steps_per_second`` (the mean over
    the run's iterations), ``out``."""
    import torch
    from torch.utils.tensorboard import SummaryWriter
    from tqdm import tqdm

    out = check_out_dir(out, "out")
    state: dict[str, Any] = {}
    checkpoints = out / "checkpoints"
    if resume:
        latest = checkpoints / "latest.json"
        if not latest.exists():
            raise ValueError(f"resume = True is invalid: {str(out)!r} has no checkpoint")
        ckpt = checkpoints / json.loads(latest.read_text())["checkpoint"]
        state = json.loads((ckpt / "state.json").read_text())
    algo_config = ppo_config(
        seed=config["seed"],
        num_envs=config["num_envs"],
        num_workers=num_workers,
        ppo=config["ppo"],
        env_kwargs=config["env_kwargs"],
        num_threads=num_threads,
        torch_threads=torch_threads,
        timesteps=timesteps,
    )
    if not resume:
        write_atomic(out / "config.json", json.dumps({**config, "backend": "rllib"}, indent=1))
    started_ray = not ray.is_initialized()
    if started_ray:
        ray.init(address=ray_address, include_dashboard=False, log_to_driver=False)
    torch_before = torch.get_num_threads()
    torch.set_num_threads(torch_threads)
    writer = SummaryWriter(str(out / "tensorboard"))
    try:
        algo = algo_config.build_algo()
        if resume:
            algo.restore_from_path(str((ckpt / "algorithm").resolve()))
        rows: list[dict[str, Any]] = state.get("curve", [])
        offset = float(state.get("wall_seconds", 0.0))
        steps = int(state.get("timesteps", 0))
        episodes = int(state.get("episodes", 0))
        iteration = int(state.get("iteration", 0))
        budget = timesteps if timesteps is not None else 60.0 * minutes
        bar = tqdm(total=budget, unit="steps" if timesteps is not None else "s")
        bar.update(steps if timesteps is not None else int(offset))
        t0 = time.perf_counter()
        last_checkpoint = offset
        rates = []
        while True:
            now = offset + time.perf_counter() - t0
            if (steps >= timesteps) if timesteps is not None else (now >= budget):
                break
            tick = time.perf_counter()
            result = algo.train()
            seconds = time.perf_counter() - tick
            iteration += 1
            new_steps = int(_metric(result, "env_runners", "num_env_steps_sampled_lifetime"))
            rate = (new_steps - steps) / seconds
            rates.append(rate)
            episodes = int(_metric(result, "env_runners", "num_episodes_lifetime", default=0))
            ret = _metric(result, "env_runners", "episode_return_mean")
            now = offset + time.perf_counter() - t0
            row = {"iteration": iteration, "wall_seconds": round(now, 2)}
            row.update({"timesteps": new_steps, "episodes": episodes})
            row["episode_return_mean"] = "" if math.isnan(ret) else ret
            row.update({"env_steps_per_second": round(rate, 1)})
            row["load1"] = round(os.getloadavg()[0], 2)
            rows.append(row)
            write_atomic(out / "curve.csv", _rows_csv(rows))
            writer.add_scalar("rollout/env_steps_per_second", rate, new_steps)
            if not math.isnan(ret):
                writer.add_scalar("rollout/ep_rew_mean", ret, new_steps)
            if timesteps is not None:
                bar.update(new_steps - steps)
            else:
                bar.n = int(min(now, budget))
            steps = new_steps
            bar.set_postfix({"steps/s": f"{rate:.0f}", "return": f"{ret:.2f}"}, refresh=True)
            if now - last_checkpoint >= 60.0 * checkpoint_minutes:
                last_checkpoint = now
                _checkpoint(
                    checkpoints,
                    algo,
                    {
                        "timesteps": steps,
                        "episodes": episodes,
                        "iteration": iteration,
                        "wall_seconds": now,
                        "curve": rows,
                    },
                )
        bar.close()
        now = offset + time.perf_counter() - t0
        final = {"timesteps": steps, "episodes": episodes, "iteration": iteration}
        _checkpoint(checkpoints, algo, {**final, "wall_seconds": now, "curve": rows})
        tmp = out / ".tmp-rllib_policy"
        shutil.rmtree(tmp, ignore_errors=True)
        algo.save_to_path(str(tmp.resolve()))
        shutil.rmtree(out / "rllib_policy", ignore_errors=True)
        os.replace(tmp, out / "rllib_policy")
        traces = algo.env_runner_group.foreach_env_runner(_trace, local_env_runner=False)
        if not traces:  # no remote runners: the driver's own stepped the batch
            traces = [_trace(algo.env_runner)]
        write_atomic(out / "first_steps.json", json.dumps(traces))
        algo.stop()
    finally:
        writer.close()
        torch.set_num_threads(torch_before)
        if started_ray:
            ray.shutdown()
    return {
        "timesteps": steps,
        "episodes": episodes,
        "wall_seconds": now,
        "env_steps_per_second": float(np.mean(rates)) if rates else math.nan,
        "out": str(out),
    }


def _rows_csv(rows: list[dict[str, Any]]) -> str:
    from quadgait_env.rl.common import rows_csv

    return rows_csv(rows, CURVE_COLUMNS)


def _checkpoint(root: Path, algo: Any, state: dict[str, Any], keep: int = 2) -> None:
    """``root/<timesteps>/`` holding ``algorithm/`` (RLlib's ``save_to_path``) and
    ``state.json``, written into a temporary folder renamed into place; ``latest.json``
    points at it; the newest ``keep`` are kept."""
    write_checkpoint_folder(
        root,
        f"{int(state['timesteps']):012d}",
        lambda folder: algo.save_to_path(str((folder / "algorithm").resolve())),
        state,
        keep,
    )
