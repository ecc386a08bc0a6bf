"""PPO (Stable-Baselines3) on ``QuadCPG-v0``: a closed-loop policy that
modulates the thesis's Kuramoto CPG per leg at 50 Hz to track a commanded velocity.

The stack is ``QuadCPG SB3 VecEnv (native Rust batch) -> VecNormalize`` (observations and
rewards). With ``randomize=True`` the batch is a :class:`MixedVecEnv` of several native batches,
one per condition of :data:`RANDOMIZED_CONDITIONS` (flat, rough at two RMS heights, a slope,
pushes), each with the model randomisation of :data:`MODEL_RANDOMIZATION`: the policy the
robustness benchmark scores.

A run folder holds ``config.json`` (env, keywords, PPO settings, seed), TensorBoard logs in
``tensorboard/``, the learning curve ``curve.csv`` (training return and velocity error, and a
periodic deterministic evaluation, against wall time), checkpoints in ``checkpoints/`` (written
into a temporary folder and renamed, so an interrupted run leaves whole checkpoints only;
``resume=True`` continues from the newest: weights, optimiser, normaliser, timestep count,
wall clock and curve; the sub-env episodes restart from seeds derived from the timestep count,
so a resumed run is deterministic but not bit-identical to an uninterrupted one), and at the
end ``policy.zip`` + ``vecnormalize.pkl`` (:func:`load_policy`) and ``evaluation.json``
(:func:`evaluate` on flat ground against :data:`CRITERION`).

Command line: ``python -m quadgait_env.rl --env QuadCPG-v0 --out runs/cpg --minutes 30
[--randomize] [--resume] [KEY=VALUE …]`` (``KEY=VALUE`` are ``QuadCPG-v0`` keywords, e.g.
``command_velocity=0.3``; ``--ppo KEY=VALUE`` overrides :data:`PPO_DEFAULTS`);
``python -m quadgait_env.rl --env QuadCPG-v0 --evaluate RUN [--episodes 20] [--seed 10000]
[--json FILE] [KEY=VALUE …]`` evaluates a trained run (:func:`evaluate`); ``--backend rllib
[--ray-address ADDR] [--num-workers N]`` trains on Ray RLlib instead (:mod:`.rllib`). The
progress bar shows control steps per second and the latest periodic evaluation, which also
goes to TensorBoard (``eval/…``). Torch runs on ``--torch-threads`` threads (default
:data:`quadgait_env.rl.cli.TORCH_THREADS`). Every option: ``--env QuadCPG-v0 --help``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from quadgait_env import spec
from quadgait_env.envs.sb3 import make_vec_env
from quadgait_env.results import HelpFormatter, check_out_dir, write_atomic
from quadgait_env.rl.cli import TORCH_THREADS
from quadgait_env.rl.common import (
    PPO,
    BaseCallback,
    BudgetDecay,
    MixedVecEnv,
    VecEnv,
    VecNormalize,
    json_keywords,
    limited_torch_threads,
    load,
    parse_keyword,
    rows_csv,
    save_pair,
    write_checkpoint,
)

ENV_ID = "QuadCPG-v0"

#: Sub-envs of the native batch. 64 rather than 16: a rollout then holds 64 commands instead of
#: 16 (episodes are 20 s, one command each), and each Python step moves 4x the samples (2.6k
#: vs 1.0k control steps per wall second in the sweep, load 6-11).
NUM_ENVS = 64

#: PPO settings (SB3 keywords; ``net_arch``/``log_std_init`` go to ``policy_kwargs``;
#: ``lr_decay``: :class:`quadgait_env.rl.common.BudgetDecay`). The sweep's winner
#: (docs/results/ppo_cpg/sweep.md, sweep.csv: 6 settings x 7 wall minutes on 2 shared cores,
#: scored by :func:`evaluate`'s median |v_mean - v_cmd| over 20 seeded episodes): 0.067 m/s with no
#: falls, against 0.099 (lr 3e-4, 5 epochs, 16 envs x 256 steps), 0.110 (lr 1e-3 there),
#: 0.106 (64 envs, lr 3e-4, 5 epochs), 0.187 (log_std_init 0) and 0.352 (gSDE). Plus linear
#: lr decay over the budget, added after the sweep: the winner's 30-min run at constant lr
#: peaked at ~9 min and drifted back to 0.060 m/s (docs/results/ppo_cpg/flat), with decay it
#: ended at 0.030 m/s, 0.025 on held-out seeds (docs/results/ppo_cpg/flat_decay). Rollouts of
#: 64 x 64 = 4096 control steps (82 s simulated); gamma 0.99 at 50 Hz is a 2 s horizon.
PPO_DEFAULTS: dict[str, Any] = {
    "n_steps": 64,
    "batch_size": 1024,
    "n_epochs": 10,
    "learning_rate": 1e-3,
    "lr_decay": True,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "clip_range": 0.2,
    "ent_coef": 0.0,
    "net_arch": [128, 128],
    "log_std_init": -1.0,
}
_POLICY_KEYS = ("net_arch", "log_std_init", "ortho_init")
_PPO_KEYS = (
    *"n_steps batch_size n_epochs learning_rate gamma gae_lambda clip_range ent_coef".split(),
    *"vf_coef max_grad_norm target_kl use_sde sde_sample_freq lr_decay".split(),
    *_POLICY_KEYS,
)

#: Conditions of the randomised batch: (name, weight, QuadCPG-v0 keywords). Sub-envs are
#: shared out by weight (largest remainder, at least one each); rough grounds get the
#: terrain_seed 900_000 + 10 * seed + k (k the condition's index), so no rough sub-batch shares
#: the ground of another or of an evaluation (training.robustness uses seeds below 10_000).
RANDOMIZED_CONDITIONS: tuple[tuple[str, int, dict[str, Any]], ...] = (
    ("flat", 4, {}),
    ("rough_2cm", 3, {"terrain": "rough", "terrain_rms": 0.02}),
    ("rough_4cm", 3, {"terrain": "rough", "terrain_rms": 0.04}),
    ("slope", 3, {"terrain": "slope", "terrain_angle": 0.1}),
    ("push", 3, {"push_force": 300.0, "push_duration": 0.2, "push_interval": (1.0, 4.0)}),
)

#: Conditions of the feedback batch (``randomize="feedback"``), where feedback should pay:
#: the robustness benchmark's conditions (``training.robustness``: its 300 N and 1800 N pushes
#: of 0.1 s every 2-4 s, its 0.1 rad slope), flat ground, and rough ground up to 4 cm RMS under
#: the terrain curriculum (10 levels; an env climbs a level when it walks 0.8 of its commanded
#: distance without a fall, and goes down one below half of it).
FEEDBACK_CONDITIONS: tuple[tuple[str, int, dict[str, Any]], ...] = (
    ("flat", 3, {}),
    (
        "rough_curriculum",
        3,
        {"terrain": "rough", "terrain_rms": 0.04, "terrain_curriculum": True},
    ),
    ("slope", 2, {"terrain": "slope", "terrain_angle": 0.1}),
    ("push", 2, {"push_force": 300.0, "push_duration": 0.1, "push_interval": (2.0, 4.0)}),
    (
        "push_strong",
        3,
        {"push_force": 1800.0, "push_duration": 0.1, "push_interval": (2.0, 4.0)},
    ),
)
#: The named condition mixes ``randomize`` takes (``True`` is ``"randomized"``).
CONDITION_SETS: dict[str, tuple[tuple[str, int, dict[str, Any]], ...]] = {
    "randomized": RANDOMIZED_CONDITIONS,
    "feedback": FEEDBACK_CONDITIONS,
}

#: Model randomisation of every sub-env of the randomised batch (factors drawn per reset).
MODEL_RANDOMIZATION: dict[str, Any] = {
    "randomize_trunk_mass": (0.9, 1.1),
    "randomize_friction": (0.6, 1.0),  # above 1 needs a larger friction_epsilon
    "randomize_servo_gain": (0.8, 1.25),
    "randomize_contact_stiffness": (0.7, 1.4),
    "observation_noise": 0.01,
}

#: The verdict "walks at the commanded speed", stated before any run: over the seeded
#: episodes of :func:`evaluate` (20 x 20 s, commands from the default ranges), no fall and
#: median |v_mean - v_cmd| <= 0.05 m/s (v_mean = ``episode_mean_velocity``).
CRITERION = {"max_falls": 0, "max_median_abs_error": 0.05}


def condition_set(randomize: bool | str) -> tuple[tuple[str, int, dict[str, Any]], ...]:
    """The conditions of ``randomize``: True or a name of :data:`CONDITION_SETS`."""
    name = "randomized" if randomize is True else randomize
    if name not in CONDITION_SETS:
        raise ValueError(
            f"randomize = {randomize!r} is invalid: expected a bool or one of "
            f"{tuple(CONDITION_SETS)}"
        )
    return CONDITION_SETS[name]


def randomized_parts(
    num_envs: int, seed: int, randomize: bool | str = True
) -> list[tuple[str, int, dict[str, Any]]]:
    """The randomised batch's (condition, sub-envs, keywords) of the conditions of
    ``randomize`` (:func:`condition_set`), ``num_envs`` shared out by weight (at least one
    each); ValueError below one sub-env per condition."""
    conditions = condition_set(randomize)
    n = len(conditions)
    if num_envs < n:
        raise ValueError(
            f"num_envs = {num_envs!r} is invalid with randomize: expected >= {n}, one per condition"
        )
    weights = np.array([w for _, w, _ in conditions], dtype=float)
    share = 1 + (num_envs - n) * weights / weights.sum()
    counts = np.floor(share).astype(int)
    for k in np.argsort(-(share - counts), kind="stable")[: num_envs - counts.sum()]:
        counts[k] += 1
    parts = []
    for k, ((name, _, kw), count) in enumerate(zip(conditions, counts, strict=True)):
        kw = {**MODEL_RANDOMIZATION, **kw}
        if kw.get("terrain") == "rough":
            kw["terrain_seed"] = 900_000 + 10 * seed + k
        parts.append((name, int(count), kw))
    return parts


def make_training_env(
    num_envs: int,
    seed: int,
    randomize: bool,
    num_threads: int = 0,
    critic_observation: bool = False,
    **env_kwargs: Any,
) -> VecEnv:
    """The training batch: one native batch, or with ``randomize`` a :class:`MixedVecEnv` of
    :func:`randomized_parts` (``env_kwargs`` apply to every part and win over the
    condition's keywords); ``critic_observation`` appends the privileged vector to the
    observations (:class:`quadgait_env.envs.sb3.NativeSB3VecEnv`)."""
    crit = {"critic_observation": critic_observation}
    if not randomize:
        return make_vec_env(num_envs, num_threads, env_id=ENV_ID, **crit, **env_kwargs)
    return MixedVecEnv(
        [
            make_vec_env(count, num_threads, env_id=ENV_ID, **crit, **{**kw, **env_kwargs})
            for _, count, kw in randomized_parts(num_envs, seed, randomize)
        ]
    )


#: Rows per forward pass of :class:`Policy` (a batch is padded to whole blocks).
POLICY_BLOCK = 64


@dataclass
class Policy:
    """A trained deterministic policy: ``policy(obs)`` maps raw ``QuadCPG-v0`` observations,
    shape (d,) or (n, d), onto actions in [-1, 1]. ``env_kwargs`` are the keywords it was
    trained with (without the conditions of the randomised batch); ``config`` the run's.

    An asymmetric run's critic columns (``config["asymmetric"]``) are given zeros: its actor
    never reads them (:mod:`quadgait_env.rl.asymmetric`). A residual run's network output is
    the residual on the reflex controller (:mod:`quadgait_env.rl.residual`): the policy is
    then stateful, and :meth:`reset` must be called with the envs whose observation starts a
    new episode.
    """

    model: PPO
    normalizer: VecNormalize
    env_kwargs: dict[str, Any]
    config: dict[str, Any]

    def __post_init__(self) -> None:
        self._controller: Any = None
        if self.config.get("residual"):
            from quadgait_env.rl.residual import ResidualPolicy

            env_config = make_vec_env(1, 1, env_id=ENV_ID, **self.env_kwargs).batch.config
            self._controller = ResidualPolicy(self._network, env_config, self.config["residual"])

    def _network(self, obs: np.ndarray) -> np.ndarray:
        batch = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        width = self.normalizer.observation_space.shape[0]
        if batch.shape[1] < width:  # an asymmetric critic's columns: the actor ignores them
            batch = np.hstack([batch, np.zeros((batch.shape[0], width - batch.shape[1]))])
        # Rows go through the network in zero-padded blocks of POLICY_BLOCK: torch picks its
        # matmul kernel by the batch size, so unpadded a row's action (and the episode it
        # drives) would change in the last bits with the number of rows beside it.
        chunks = []
        for start in range(0, len(batch), POLICY_BLOCK):
            rows = batch[start : start + POLICY_BLOCK]
            block = np.zeros((POLICY_BLOCK, batch.shape[1]))
            block[: len(rows)] = rows
            actions, _ = self.model.predict(
                self.normalizer.normalize_obs(block), deterministic=True
            )
            chunks.append(np.asarray(actions, dtype=np.float64)[: len(rows)])
        return np.clip(np.concatenate(chunks), -1.0, 1.0)

    def reset(self, mask: Any = None) -> None:
        """Clears the residual controller's state for the envs in ``mask`` (all if None)."""
        if self._controller is not None:
            self._controller.reset(mask)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        if self._controller is not None:
            actions = self._controller(np.atleast_2d(obs))
        else:
            actions = self._network(obs)
        return actions[0] if obs.ndim == 1 else actions


def load_policy(folder: str | os.PathLike[str]) -> Policy:
    """Loads ``folder/policy.zip`` + ``folder/vecnormalize.pkl`` (+ ``config.json``) of a run,
    or of one of its checkpoints."""
    folder = Path(folder)
    config_path = folder / "config.json"
    if not config_path.exists():
        config_path = folder.parent.parent / "config.json"  # a checkpoint folder
    config = json.loads(config_path.read_text())
    kw = json_keywords(config["env_kwargs"])
    critic = {"critic_observation": True} if config.get("asymmetric") else {}
    model, normalizer = load(
        folder / "policy",
        normalizer_path=folder / "vecnormalize.pkl",
        env_id=ENV_ID,
        **critic,
        **kw,
    )
    return Policy(model, normalizer, dict(kw), config)


EPISODE_KEYS = (
    *"command_velocity command_yaw_rate episode_mean_velocity episode_velocity_error".split(),
    *"episode_yaw_rate_error episode_cost_of_transport episode_energy episode_time".split(),
    "fell",
)


def env_fingerprint(**env_kwargs: Any) -> str:
    """A short hash of the env's bits: SHA-256 (first 16 hex digits) of the observations and
    rewards of a fixed 2-sub-env, 50-step native-batch rollout (seed 0, actions from
    ``default_rng(0)``) with ``env_kwargs``. It changes whenever the physics, the CPG, the
    observation or the reward change what an evaluation sees, so an evaluation file that
    records it can tell it is stale (``tests/test_committed_evaluations.py``)."""
    venv = make_vec_env(2, 1, env_id=ENV_ID, **env_kwargs)
    venv.seed(0)
    digest = hashlib.sha256(np.ascontiguousarray(venv.reset(), dtype=np.float64).tobytes())
    rng = np.random.default_rng(0)
    for _ in range(50):
        actions = rng.uniform(-1.0, 1.0, (2, venv.action_space.shape[0])).astype(np.float32)
        obs, rewards, _, _ = venv.step(actions)
        digest.update(np.ascontiguousarray(obs, dtype=np.float64).tobytes())
        digest.update(np.ascontiguousarray(rewards, dtype=np.float64).tobytes())
    venv.close()
    return digest.hexdigest()[:16]


def provenance(**env_kwargs: Any) -> dict[str, str]:
    """What an evaluation ran on: :func:`env_fingerprint` of its keywords and the versions of
    the packages whose numbers it depends on."""
    from importlib import metadata

    versions = {
        name: metadata.version(name)
        for name in ("quadgait-env", "numpy", "torch", "stable-baselines3")
    }
    return {"env_fingerprint": env_fingerprint(**env_kwargs), **versions}


def evaluate(
    policy: Policy,
    *,
    episodes: int = 20,
    seed: int = 10_000,
    num_threads: int = 0,
    torch_threads: int | None = TORCH_THREADS,
    **env_kwargs,
) -> dict[str, Any]:
    """Scores the deterministic policy: ``episodes`` episodes, episode ``i`` from
    ``reset(seed=seed + i)`` (one native batch), keywords ``policy.env_kwargs`` updated by
    ``env_kwargs`` (e.g. ``terrain="rough"``), with ``num_threads`` Rust threads (0 = one per
    core) and ``torch_threads`` torch threads (None = torch's setting as it is). Episode ``i``
    does not depend on how many others run beside it, so a prefix of the episodes (or one
    episode, ``seed=seed + i``) re-checks an evaluation.

    Returns
    -------
    dict
        ``seed``, ``env_kwargs`` (the keywords used), ``evaluated_on`` (:func:`provenance`),
        ``episodes``: per-episode lists of :data:`EPISODE_KEYS` and ``abs_error`` =
        |episode_mean_velocity − command_velocity| (m/s); and the summary: ``falls``,
        ``fall_rate``, medians (``median_abs_error`` m/s, ``median_relative_error``,
        ``median_velocity_error`` m/s, ``median_yaw_rate_error`` rad/s,
        ``median_cost_of_transport``), ``abs_error_q25``/``q75``, and ``walks``
        (:data:`CRITERION`).
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes = {episodes!r} is invalid: expected an integer >= 1")
    kw = {**policy.env_kwargs, **env_kwargs}
    venv = make_vec_env(episodes, num_threads, env_id=ENV_ID, **kw)
    venv.seed(int(seed))
    obs = venv.reset()
    policy.reset(None)
    ends: list[dict[str, Any] | None] = [None] * episodes
    with limited_torch_threads(torch_threads):
        while any(e is None for e in ends):
            obs, _, dones, infos = venv.step(policy(obs).astype(np.float32))
            policy.reset(dones)
            for i in np.flatnonzero(dones):
                if ends[i] is None:
                    ends[i] = infos[i]
    venv.close()
    per = {k: [float(e[k]) if k != "fell" else bool(e[k]) for e in ends] for k in EPISODE_KEYS}
    v_cmd = np.array(per["command_velocity"])
    err = np.abs(np.array(per["episode_mean_velocity"]) - v_cmd)
    per["abs_error"] = err.tolist()
    falls = int(np.sum(per["fell"]))
    median = float(np.median(err))
    return {
        "seed": int(seed),
        "env_kwargs": json.loads(json.dumps(kw)),
        "evaluated_on": provenance(**kw),
        "episodes": per,
        "falls": falls,
        "fall_rate": falls / episodes,
        "median_abs_error": median,
        "abs_error_q25": float(np.quantile(err, 0.25)),
        "abs_error_q75": float(np.quantile(err, 0.75)),
        "median_relative_error": float(np.median(err / np.maximum(np.abs(v_cmd), 1e-9))),
        "median_velocity_error": float(np.median(per["episode_velocity_error"])),
        "median_yaw_rate_error": float(np.median(per["episode_yaw_rate_error"])),
        "median_cost_of_transport": float(np.median(per["episode_cost_of_transport"])),
        "walks": falls <= CRITERION["max_falls"] and median <= CRITERION["max_median_abs_error"],
    }


CURVE_COLUMNS = (
    *"wall_seconds timesteps episodes ep_rew_mean train_abs_error train_fall_rate".split(),
    *"eval_median_abs_error eval_fall_rate eval_median_cost_of_transport load1".split(),
)


class _Run(BaseCallback):
    """Budget, learning curve, periodic evaluation, checkpoints and the progress bar."""

    def __init__(self, out: Path, budget: dict[str, float], state: dict[str, Any], settings):
        super().__init__()
        self.out, self.budget, self.settings = out, budget, settings
        self.rows: list[dict[str, Any]] = state.get("curve", [])
        self.offset = float(state.get("wall_seconds", 0.0))
        self.episodes = int(state.get("episodes", 0))
        self.ends: list[tuple[float, bool]] = []
        self.stop = False
        # A resumed run starts where its checkpoint was written (and evaluated).
        self.last_eval = self.last_checkpoint = self.offset if state else -math.inf
        self.t0 = time.perf_counter()
        self.last_rate: tuple[float, int] | None = None
        self.postfix: dict[str, str] = {}
        unit = "steps" if "timesteps" in budget else "s"
        self.bar = tqdm(total=budget.get("timesteps") or budget["seconds"], unit=unit)
        self.bar.update(int(state.get("timesteps", 0)) if unit == "steps" else int(self.offset))

    def elapsed(self) -> float:
        return self.offset + time.perf_counter() - self.t0

    def record(self, final: bool = False) -> None:
        """Appends a curve row (evaluating the policy when due or ``final``), writes the
        curve, checkpoints when due or ``final``, and sets the wall-time stop."""
        now = self.elapsed()
        steps = int(self.model.num_timesteps)
        if final or not self.rows or self.rows[-1]["timesteps"] != steps:  # resumed: had it
            self._row(now, steps, final)
        if final or now - self.last_checkpoint >= self.settings["checkpoint_seconds"]:
            self.last_checkpoint = now
            self.checkpoint()
        if isinstance(self.model.learning_rate, BudgetDecay):
            b = self.budget
            used = now / b["seconds"] if "seconds" in b else steps / b["timesteps"]
            self.model.learning_rate.fraction = max(0.0, 1.0 - used)
        if "seconds" in self.budget:
            self.stop = now >= self.budget["seconds"]
            self.bar.n = int(min(now, self.budget["seconds"]))
        self._postfix(now, steps)
        if final:
            self.logger.dump(steps)

    def _postfix(self, now: float, steps: int) -> None:
        """The progress bar's control steps per wall second (since the previous record) and
        the latest periodic evaluation."""
        if self.last_rate is not None and now > self.last_rate[0]:
            rate = (steps - self.last_rate[1]) / (now - self.last_rate[0])
            self.postfix["steps/s"] = f"{rate:.0f}"
        self.last_rate = (now, steps)
        self.bar.set_postfix(self.postfix, refresh=True)

    def _row(self, now: float, steps: int, final: bool) -> None:
        row: dict[str, Any] = {"wall_seconds": round(now, 2), "timesteps": steps}
        row["episodes"] = self.episodes
        buffer = self.model.ep_info_buffer
        row["ep_rew_mean"] = float(np.mean([e["r"] for e in buffer])) if buffer else ""
        if self.ends:
            row["train_abs_error"] = float(np.mean([e for e, _ in self.ends]))
            row["train_fall_rate"] = float(np.mean([f for _, f in self.ends]))
        self.ends = []
        due = now - self.last_eval >= self.settings["eval_seconds"]
        if (due or final) and self.settings["eval_episodes"]:
            self.last_eval = now
            policy = Policy(
                self.model,
                self.model.get_env(),
                self.settings["env_kwargs"],
                self.settings["run_config"],
            )
            ev = evaluate(policy, episodes=self.settings["eval_episodes"], torch_threads=None)
            row["eval_median_abs_error"] = ev["median_abs_error"]
            row["eval_fall_rate"] = ev["fall_rate"]
            row["eval_median_cost_of_transport"] = ev["median_cost_of_transport"]
            self.postfix["eval err"] = f"{ev['median_abs_error']:.3f} m/s"
            self.postfix["falls"] = f"{ev['falls']}/{len(ev['episodes']['fell'])}"
            for key in ("median_abs_error", "fall_rate", "median_cost_of_transport"):
                self.logger.record(f"eval/{key}", ev[key])
        row["load1"] = round(os.getloadavg()[0], 2)
        self.rows.append(row)
        write_atomic(self.out / "curve.csv", rows_csv(self.rows, CURVE_COLUMNS))

    def _on_rollout_start(self) -> None:
        self.record()

    def _on_step(self) -> bool:
        for i in np.flatnonzero(self.locals["dones"]):
            info = self.locals["infos"][i]
            error = abs(info["episode_mean_velocity"] - info["command_velocity"])
            self.ends.append((error, bool(info["fell"])))
            self.episodes += 1
        if "timesteps" in self.budget:
            self.bar.update(self.training_env.num_envs)
        return not self.stop

    def checkpoint(self) -> None:
        """Writes ``checkpoints/<timesteps>/`` (:func:`quadgait_env.rl.common.write_checkpoint`)."""
        state = {"timesteps": int(self.model.num_timesteps), "episodes": self.episodes}
        state.update({"wall_seconds": self.elapsed(), "curve": self.rows})
        write_checkpoint(self.out / "checkpoints", self.model, self.model.get_env(), state)


def _run_config(
    seed, num_envs, randomize, ppo_kwargs, env_kwargs, residual=None, asymmetric=False
) -> dict[str, Any]:
    """The run settings saved in ``config.json``, validated. ``residual``: the residual
    settings (:func:`quadgait_env.rl.residual.check_residual`; their interface keywords join
    ``env_kwargs``); ``asymmetric``: the critic reads the privileged vector
    (``privileged_obs`` joins ``env_kwargs``)."""
    ppo_kwargs = {**PPO_DEFAULTS, **(ppo_kwargs or {})}
    unknown = sorted(set(ppo_kwargs) - set(_PPO_KEYS))
    if unknown:
        raise ValueError(f"ppo_kwargs = {unknown!r} is invalid: expected keys of {_PPO_KEYS}")
    checks = [("seed", seed, 0), ("num_envs", num_envs, 1)]
    checks += [(k, ppo_kwargs[k], 1) for k in ("n_steps", "batch_size", "n_epochs")]
    for name, value, low in checks:
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} = {value!r} is invalid: expected an integer >= {low}")
    for name, low, high in (("learning_rate", 0.0, 1.0), ("gamma", 0.0, 1.0)):
        value = ppo_kwargs[name]
        if not isinstance(value, (int, float)) or not (low < value <= high):
            raise ValueError(f"{name} = {value!r} is invalid: expected {low} < {name} <= {high}")
    env_kwargs = dict(env_kwargs)
    if residual is not None:
        from quadgait_env.rl.residual import REFLEX_KEYWORDS, check_residual

        residual = check_residual(residual)
        env_kwargs = {**REFLEX_KEYWORDS, **env_kwargs}
    if asymmetric:
        env_kwargs["privileged_obs"] = True
    return {
        "env_id": ENV_ID,
        "env_kwargs": env_kwargs,
        "randomize": randomize if isinstance(randomize, str) else bool(randomize),
        "conditions": randomized_parts(num_envs, seed, randomize) if randomize else None,
        "seed": seed,
        "num_envs": num_envs,
        "ppo": ppo_kwargs,
        "residual": residual,
        "asymmetric": bool(asymmetric),
    }


def _resumed_config(out: Path, seed, num_envs, randomize, ppo_kwargs, env_kwargs):
    """The saved config of the run in ``out``; ValueError if a given setting differs."""
    if not (out / "checkpoints" / "latest.json").exists():
        raise ValueError(f"resume = True is invalid: {str(out)!r} has no checkpoint")
    config = json.loads((out / "config.json").read_text())
    config["env_kwargs"] = json_keywords(config["env_kwargs"])
    given = {"seed": seed, "num_envs": num_envs, "randomize": randomize}
    given.update({"ppo": {**config["ppo"], **(ppo_kwargs or {})}})
    given.update({"env_kwargs": json_keywords({**config["env_kwargs"], **env_kwargs})})
    for k, v in given.items():
        if v is not None and json.dumps(v) != json.dumps(config[k]):
            raise ValueError(f"{k} = {v!r} is invalid: the run being resumed has {config[k]!r}")
    return config


def train(
    out: str | os.PathLike[str],
    *,
    timesteps: int | None = None,
    minutes: float | None = None,
    seed: int | None = None,
    num_envs: int | None = None,
    randomize: bool | None = None,
    resume: bool = False,
    ppo_kwargs: dict[str, Any] | None = None,
    checkpoint_minutes: float = 2.0,
    eval_minutes: float = 1.0,
    eval_episodes: int = 8,
    final_episodes: int = 20,
    num_threads: int = 0,
    torch_threads: int | None = TORCH_THREADS,
    residual: dict[str, Any] | None = None,
    asymmetric: bool = False,
    **env_kwargs: Any,
) -> dict[str, Any]:
    """Trains PPO on ``QuadCPG-v0`` into the run folder ``out`` (see the module docstring).

    Parameters
    ----------
    out : path
        The run folder; refused if it holds a run unless ``resume``.
    timesteps, minutes : int or float
        The budget, exactly one: total control steps (>= one rollout of n_steps x num_envs;
        rounded up to whole rollouts) or total wall minutes (0 < minutes <= 1440; the
        periodic evaluations and checkpoints count, training stops at the first rollout
        start past it). Both count what a resumed run had already done.
    seed, num_envs, randomize, ppo_kwargs, env_kwargs
        Run settings (defaults 0, :data:`NUM_ENVS`, False, :data:`PPO_DEFAULTS`, the
        ``QuadCPG-v0`` defaults). With ``resume`` they come from ``config.json``, and
        any given must equal the saved one.
    checkpoint_minutes, eval_minutes : float
        Wall minutes between checkpoints and between curve evaluations (``eval_episodes``
        flat episodes, 0 = none).
    final_episodes : int
        Episodes of the final :func:`evaluate` (0 = none).
    num_threads, torch_threads : int
        Rust worker threads (0 = all cores) and torch threads (:func:`limited_torch_threads`).
    residual : dict, optional
        Learn the residual on the CPG with reflexes (:mod:`quadgait_env.rl.residual`):
        ``{"params": reflex parameters, "scale": s, "command_speed": v}``; the network's
        action mean starts at exactly 0.
    asymmetric : bool
        The critic reads the privileged vector too, the actor only the sensed observation
        (:mod:`quadgait_env.rl.asymmetric`).

    Returns
    -------
    dict
        ``timesteps``, ``episodes``, ``wall_seconds``, ``evaluation`` (or None), ``out``.
    """
    if (timesteps is None) == (minutes is None):
        raise ValueError("timesteps / minutes: expected exactly one budget")
    out = check_out_dir(out, "out")
    if resume:
        config = _resumed_config(out, seed, num_envs, randomize, ppo_kwargs, env_kwargs)
        if config.get("backend", "sb3") != "sb3":
            raise ValueError(f"resume = True is invalid: {str(out)!r} holds an RLlib run")
    elif (out / "config.json").exists():
        raise ValueError(f"out = {str(out)!r} holds a run: pass resume=True or a new folder")
    else:
        seed = 0 if seed is None else seed
        num_envs = NUM_ENVS if num_envs is None else num_envs
        config = _run_config(
            seed, num_envs, randomize, ppo_kwargs, env_kwargs, residual, asymmetric
        )
    state: dict[str, Any] = {}
    if resume:
        name = json.loads((out / "checkpoints" / "latest.json").read_text())["checkpoint"]
        ckpt = out / "checkpoints" / name
        state = json.loads((ckpt / "state.json").read_text())
    ppo_kw = dict(config["ppo"])
    rollout = ppo_kw["n_steps"] * config["num_envs"]
    budget: dict[str, float] = {}
    done = int(state.get("timesteps", 0))
    if timesteps is not None:
        low = max(rollout, done + 1)
        if isinstance(timesteps, bool) or not isinstance(timesteps, int) or timesteps < low:
            raise ValueError(
                f"timesteps = {timesteps!r} is invalid: expected an integer >= {low} (one "
                f"rollout, n_steps x num_envs = {rollout}, past the {done} already done)"
            )
        budget["timesteps"] = timesteps
    else:
        low = state.get("wall_seconds", 0.0) / 60.0
        if not (isinstance(minutes, (int, float)) and low < minutes <= 1440):
            raise ValueError(
                f"minutes = {minutes!r} is invalid: expected {low:.3g} < minutes <= 1440 "
                "(past the wall time already done)"
            )
        budget["seconds"] = 60.0 * minutes
    asym = bool(config.get("asymmetric"))
    venv = make_training_env(
        config["num_envs"],
        config["seed"],
        config["randomize"],
        num_threads,
        critic_observation=asym,
        **config["env_kwargs"],
    )
    actor_dim = venv.get_attr("single_observation_space")[0].shape[0]
    if config.get("residual"):
        from quadgait_env.rl.residual import ResidualVecEnv, zero_action_head

        venv = ResidualVecEnv(venv, config["residual"], actor_dim)
    policy_kwargs = {k: ppo_kw.pop(k) for k in _POLICY_KEYS if k in ppo_kw}
    policy_class: Any = "MlpPolicy"
    if asym:
        from quadgait_env.rl.asymmetric import AsymmetricPolicy

        policy_class = AsymmetricPolicy
        policy_kwargs["actor_dim"] = int(actor_dim)
    if ppo_kw.pop("lr_decay", False):
        ppo_kw["learning_rate"] = BudgetDecay(ppo_kw["learning_rate"])
    if resume:
        normalizer = VecNormalize.load(str(ckpt / "vecnormalize.pkl"), venv)
        normalizer.training, normalizer.norm_reward = True, True
        model = PPO.load(ckpt / "policy.zip", env=normalizer, device="cpu")
        model.learning_rate = ppo_kw["learning_rate"]  # one object shared with the schedule
        model._setup_lr_schedule()
        model.set_random_seed(config["seed"] + model.num_timesteps)
    else:
        normalizer = VecNormalize(venv, gamma=ppo_kw["gamma"])
        model = PPO(
            policy_class,
            normalizer,
            seed=config["seed"],
            device="cpu",
            verbose=0,
            tensorboard_log=str(out / "tensorboard"),
            policy_kwargs=policy_kwargs,
            **ppo_kw,
        )
        if config.get("residual"):
            zero_action_head(model)
        write_atomic(out / "config.json", json.dumps(config, indent=1))
    settings = {
        "eval_seconds": 60.0 * eval_minutes,
        "eval_episodes": eval_episodes,
        "checkpoint_seconds": 60.0 * checkpoint_minutes,
        "env_kwargs": config["env_kwargs"],
        "run_config": config,
    }
    run = _Run(out, budget, state, settings)
    with limited_torch_threads(torch_threads):
        model.learn(
            total_timesteps=int(budget.get("timesteps", 10**12) - model.num_timesteps),
            callback=run,
            reset_num_timesteps=not resume,
        )
        run.record(final=True)
        run.bar.close()
        save_pair(out, model, normalizer)
        evaluation = None
        if final_episodes:
            evaluation = evaluate(load_policy(out), episodes=final_episodes)
            write_atomic(out / "evaluation.json", json.dumps(evaluation, indent=1))
    venv.close()
    return {
        "timesteps": int(model.num_timesteps),
        "episodes": run.episodes,
        "wall_seconds": run.elapsed(),
        "evaluation": evaluation,
        "out": str(out),
    }


def parser():
    """The ``QuadCPG-v0`` command line's parser (``python -m quadgait_env.rl --env QuadCPG-v0
    --help``)."""
    import argparse

    from quadgait_env.rl.cli import add_common_arguments

    parser = argparse.ArgumentParser(
        prog="python -m quadgait_env.rl --env QuadCPG-v0",
        description=(
            "Train PPO on QuadCPG-v0 through the native Rust batch (--out and a budget): on "
            "Stable-Baselines3 (--backend sb3: VecNormalize, TensorBoard with the periodic "
            "evaluations, checkpoints and --resume, a final evaluation on flat ground) or on "
            "Ray RLlib (--backend rllib: env runners on a local Ray or a cluster, "
            "--ray-address, --num-workers; checkpoints and --resume). Or score a trained SB3 "
            "run (--evaluate RUN, with --episodes, --seed, --json and KEY=VALUE). Prints "
            "JSON. Needs the 'rl' extra (pip install 'quadgait-env[rl]'), RLlib the 'rllib' "
            "extra."
        ),
        formatter_class=HelpFormatter,
    )
    add_common_arguments(parser, ENV_ID)
    parser.add_argument("--out", help="Training: the run folder.")
    budget = parser.add_mutually_exclusive_group()
    budget.add_argument("--timesteps", type=int, help="Training budget: total control steps.")
    budget.add_argument("--minutes", type=float, help="Training budget: total wall minutes.")
    parser.add_argument(
        "--seed",
        type=int,
        help="Seed of PPO and the envs (training, default 0), or of episode 0 (--evaluate, "
        "default 10000).",
    )
    parser.add_argument(
        "--num-envs",
        type=int,
        help=f"Sub-envs (default {NUM_ENVS}); with --backend rllib shared evenly by the env "
        "runners, one native batch each.",
    )
    parser.add_argument(
        "--randomize",
        nargs="?",
        const=True,
        default=None,
        choices=(True, *CONDITION_SETS),
        metavar="SET",
        help="Train on a mixed batch with model randomisation (--backend sb3 "
        f"only): RANDOMIZED_CONDITIONS, or the named set SET of {tuple(CONDITION_SETS)} "
        "('feedback': FEEDBACK_CONDITIONS).",
    )
    parser.add_argument(
        "--residual",
        metavar="REFLEX_JSON",
        help="Learn the residual on the CPG with reflexes whose tuned parameters are in "
        "REFLEX_JSON (its 'unit' list, as training.robustness writes tuned/reflex.json).",
    )
    parser.add_argument(
        "--residual-scale",
        type=float,
        default=0.5,
        help="--residual: action = clip(reflex + scale * network, -1, 1).",
    )
    parser.add_argument(
        "--residual-speed",
        type=float,
        default=0.3,
        help="--residual: the commanded speed (m/s) the reflex gait was tuned at; its stride "
        "follows the command (eq. 5.1).",
    )
    parser.add_argument(
        "--asymmetric",
        action="store_true",
        help="The critic also reads the privileged vector (privileged_obs), the actor not.",
    )
    parser.add_argument("--resume", action="store_true", help="Continue from the last checkpoint.")
    parser.add_argument(
        "--ppo", nargs="*", default=[], metavar="KEY=VALUE", help="Overrides of PPO_DEFAULTS."
    )
    for flag, kind, default, text in (
        ("--checkpoint-minutes", float, 2.0, "Wall minutes between checkpoints."),
        ("--eval-minutes", float, 1.0, "Wall minutes between curve evaluations (sb3)."),
        ("--eval-episodes", int, 8, "Flat episodes per curve evaluation (sb3; 0: none)."),
        ("--final-episodes", int, 20, "Flat episodes of the final evaluation (sb3; 0: none)."),
    ):
        parser.add_argument(flag, type=kind, default=default, help=text)
    parser.add_argument(
        "--num-threads", type=int, default=0, help="Rust threads per native batch (0: all cores)."
    )
    parser.add_argument(
        "--backend",
        choices=("sb3", "rllib"),
        default="sb3",
        help="Training engine: Stable-Baselines3 in this process, or Ray RLlib's PPO with the "
        "native batch as each env runner's vector env (quadgait_env.rl.rllib).",
    )
    parser.add_argument(
        "--ray-address",
        help="--backend rllib: the Ray cluster to join ('auto' or HEAD_IP:6379; default: "
        "start a local Ray on this machine).",
    )
    parser.add_argument(
        "--num-workers",
        type=int,
        default=2,
        help="--backend rllib: env runners (Ray actors, 0: the driver samples itself).",
    )
    parser.add_argument(
        "--evaluate", metavar="RUN", help="Score the trained run folder RUN instead of training."
    )
    parser.add_argument("--episodes", type=int, default=20, help="--evaluate: seeded episodes.")
    parser.add_argument("--json", help="--evaluate: also write the full result (per episode).")
    parser.add_argument(
        "keywords", nargs="*", metavar="KEY=VALUE", help="QuadCPG-v0 keywords, e.g. terrain=rough."
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """The command line (``python -m quadgait_env.rl --env QuadCPG-v0 --help``): trains a run,
    or with ``--evaluate RUN`` scores a trained one."""
    import sys

    argv = sys.argv[1:] if argv is None else list(argv)
    cli = parser()
    args = cli.parse_args(argv)
    try:
        env_kwargs = dict(parse_keyword(t, "keyword") for t in args.keywords)
        if args.evaluate is not None:
            seed = 10_000 if args.seed is None else args.seed
            ev = evaluate(
                load_policy(args.evaluate),
                episodes=args.episodes,
                seed=seed,
                num_threads=args.num_threads,
                torch_threads=args.torch_threads,
                **env_kwargs,
            )
            if args.json:
                record = {"keywords": env_kwargs, **ev}
                write_atomic(args.json, json.dumps(record, indent=1))
            print(json.dumps({k: v for k, v in ev.items() if k != "episodes"}))
            return 0
        if args.out is None or (args.timesteps is None and args.minutes is None):
            cli.error("training needs --out and one budget (--timesteps or --minutes)")
        ppo_kwargs = dict(parse_keyword(t, "--ppo") for t in args.ppo)
        if args.backend == "rllib":
            result = _train_rllib(args, ppo_kwargs, env_kwargs)
            print(json.dumps(result))
            return 0
        if args.ray_address is not None:
            cli.error("--ray-address is an option of --backend rllib")
        residual = None
        if args.residual is not None:
            from quadgait_env import reflex

            unit = json.loads(Path(args.residual).read_text())["unit"]
            residual = {
                "params": reflex.from_unit(np.asarray(unit)),
                "scale": args.residual_scale,
                "command_speed": args.residual_speed,
            }
        result = train(
            args.out,
            timesteps=args.timesteps,
            minutes=args.minutes,
            seed=args.seed,
            num_envs=args.num_envs,
            randomize=args.randomize,
            resume=args.resume,
            ppo_kwargs=ppo_kwargs,
            checkpoint_minutes=args.checkpoint_minutes,
            eval_minutes=args.eval_minutes,
            eval_episodes=args.eval_episodes,
            final_episodes=args.final_episodes,
            num_threads=args.num_threads,
            torch_threads=args.torch_threads,
            residual=residual,
            asymmetric=args.asymmetric,
            **env_kwargs,
        )
    except (ValueError, FileNotFoundError, KeyError) as exc:
        cli.error(str(exc))
    ev = result["evaluation"]
    summary = {k: v for k, v in (ev or {}).items() if k != "episodes"}
    print(json.dumps({**{k: v for k, v in result.items() if k != "evaluation"}, **summary}))
    return 0


def _train_rllib(args, ppo_kwargs: dict[str, Any], env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """``--backend rllib``: the run settings validated as for SB3, then
    :func:`quadgait_env.rl.rllib.train`."""
    if args.randomize:
        raise ValueError("--randomize is invalid with --backend rllib (SB3's mixed batch only)")
    if args.residual is not None or args.asymmetric:
        raise ValueError("--residual and --asymmetric are invalid with --backend rllib (SB3 only)")
    try:
        from quadgait_env.rl import rllib
    except ImportError as exc:
        raise SystemExit(str(exc)) from None
    out = check_out_dir(args.out, "out")
    spec.checked_int("num_threads", args.num_threads, 0, 256)
    if args.resume:
        config = _resumed_config(out, args.seed, args.num_envs, None, ppo_kwargs, env_kwargs)
        if config.get("backend") != "rllib":
            raise ValueError(f"--backend rllib is invalid: {str(out)!r} holds an SB3 run")
    elif (out / "config.json").exists():
        raise ValueError(f"out = {str(out)!r} holds a run: pass --resume or a new folder")
    else:
        seed = 0 if args.seed is None else args.seed
        num_envs = NUM_ENVS if args.num_envs is None else args.num_envs
        config = _run_config(seed, num_envs, False, ppo_kwargs, env_kwargs)
    done = 0
    if args.resume:
        latest = json.loads((out / "checkpoints" / "latest.json").read_text())["checkpoint"]
        done = int(latest)
    if args.timesteps is not None and args.timesteps <= done:
        raise ValueError(
            f"timesteps = {args.timesteps!r} is invalid: expected an integer > {done} (the "
            "steps already done)"
        )
    if args.minutes is not None and not 0 < args.minutes <= 1440:
        raise ValueError(f"minutes = {args.minutes!r} is invalid: expected 0 < minutes <= 1440")
    return rllib.train(
        out,
        config,
        timesteps=args.timesteps,
        minutes=args.minutes,
        num_workers=args.num_workers,
        ray_address=args.ray_address,
        resume=args.resume,
        checkpoint_minutes=args.checkpoint_minutes,
        num_threads=args.num_threads,
        torch_threads=args.torch_threads,
    )


if __name__ == "__main__":
    raise SystemExit(main())
