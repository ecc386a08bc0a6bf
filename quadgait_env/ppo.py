"""PPO (Stable-Baselines3) on ``QuadTrot-v0`` through the native Rust batch
(:func:`quadgait_env.envs.sb3.make_vec_env`): a per-velocity policy, or one conditioned on the
commanded velocity (``target_velocity=(low, high)``; the velocity is observation 0).

The stack is ``QuadTrotSB3VecEnv -> FeasibleActions -> VecNormalize``: actions are mapped into
:func:`quadgait_env.spec.feasible_action_box` of each sub-env's commanded velocity (the same
feasible set the GA and CMA-ES search), and observations and rewards are normalised (the
fitness spans 1 to 1e5). The policy is scored as GA and CMA-ES are: the env's episode-end
fitness ``info["fitness"]`` of its deterministic policy from ``reset(seed=s)``.

Why not Ray rollout workers: one ``VecEnv`` step already runs all sub-envs in parallel in
Rust with the GIL released, so a machine's cores are used without process hops; Ray would add
a serialisation round trip per 0.25 s decision for ~61 floats per env. Ray pays off for
black-box methods, whose unit of work is a whole episode (:mod:`quadgait_env.parallel`).

Command line: ``python -m quadgait_env.ppo --velocity 0.3 --out runs/ppo`` (``--velocity 0.0125
0.6`` for the conditioned policy): SB3 progress bar, TensorBoard logs in ``runs/ppo/tensorboard``,
the policy in ``runs/ppo/policy.zip`` + ``policy.vecnormalize.pkl`` (:func:`load`).
``python -m quadgait_env.ppo --env QuadCPG-v0 --out DIR …`` dispatches to
:mod:`quadgait_env.ppo_cpg` (closed-loop CPG modulation at 50 Hz, issue 11 item 4).

Needs ``stable-baselines3`` (``pip install "quadgait-env[rl]"``).
"""

from __future__ import annotations

import ast
import csv
import io
import json
import numbers
import os
import shutil
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

_NEEDS_RL = (
    "quadgait_env.ppo needs the 'rl' extra (PyTorch and Stable-Baselines3): "
    "pip install 'quadgait-env[rl]'"
)
try:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize
except ImportError as exc:  # pragma: no cover - exercised only without the rl extra
    if __name__ == "__main__":
        raise SystemExit(f"{_NEEDS_RL} ({exc})") from None
    raise ImportError(_NEEDS_RL) from exc

from quadgait_env.envs.quadtrot import QuadTrotEnv, make_config  # noqa: E402 (after the rl-extra check)
from quadgait_env.envs.sb3 import make_vec_env  # noqa: E402 (after the rl-extra check)
from quadgait_env.results import HelpFormatter, write_atomic  # noqa: E402 (after the rl-extra check)
from quadgait_env.spec import FITNESSES, denormalize, feasible_action_box  # noqa: E402 (after the rl-extra check)

#: PPO settings (SB3 keywords) used unless overridden; rollouts of ``n_steps`` x ``num_envs``
#: decisions (8 x 60 = 480 = 16 episodes of 30 decisions). Chosen by a sweep of five settings
#: on one cell (thesis2d, energy, 0.3 m/s, seed 0, 3000 s): SB3's defaults (lr 3e-4,
#: gamma 0.99) barely moved from the initial policy in 12 000 decisions; lr 1e-3 with gamma 0.9
#: (the telescoping rewards make far-ahead credit noise) gave the best final fitness.
PPO_DEFAULTS: dict[str, Any] = {
    "n_steps": 60,
    "n_epochs": 10,
    "learning_rate": 1e-3,
    "gamma": 0.9,
    "gae_lambda": 0.95,
    "policy_kwargs": {"net_arch": [64, 64]},
}


@contextmanager
def limited_torch_threads(n: int | None) -> Iterator[None]:
    """Sets torch's thread count for the block and restores it afterwards (None: unchanged).

    One thread is what training uses by default: the small MLPs gain nothing from more, and
    extra threads compete with the Rust batch for the cores (on 2 busy cores training ran
    several times slower)."""
    threads = torch.get_num_threads()
    if n is not None:
        torch.set_num_threads(int(n))
    try:
        yield
    finally:
        torch.set_num_threads(threads)


def map_actions(actions: np.ndarray, velocity: np.ndarray, action_params: Sequence[str]):
    """Maps policy actions in [-1, 1] affinely onto the feasible box of each velocity.

    Parameters
    ----------
    actions : array (n, k)
        Policy outputs (clipped to [-1, 1]).
    velocity : array (n,)
        Commanded velocity of each row, m/s.
    action_params : sequence of str
        The env's ``action_params``.

    Returns
    -------
    array (n, k)
        Env actions, normalised units.
    """
    lo, hi = feasible_action_box(np.asarray(velocity, dtype=np.float64), action_params)
    return denormalize(actions, lo, hi)


class FeasibleActions(VecEnvWrapper):
    """Maps each sub-env's action onto the feasible box of its current commanded velocity
    (observation 0 of the raw observation)."""

    def __init__(self, venv, action_params: Sequence[str]) -> None:
        super().__init__(venv)
        self.action_params = tuple(action_params)
        self._velocity = np.zeros(venv.num_envs)

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        self._velocity = obs[:, 0].copy()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)
        self.venv.step_async(map_actions(a, self._velocity, self.action_params))

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        self._velocity = obs[:, 0].copy()
        return obs, rewards, dones, infos


class MixedVecEnv(VecEnv):
    """SB3 ``VecEnv`` concatenating vector envs (e.g. native batches of different keywords;
    :func:`quadgait_env.ppo_cpg.make_training_env`).

    Sub-env ``i`` overall is sub-env ``i - offset_k`` of part ``k``; ``seed(s)`` seeds it with
    ``s + i``, so the bits depend on the seed alone. Parts are stepped one after the other
    (each runs its sub-envs in parallel in Rust).
    """

    def __init__(self, parts: list[VecEnv]) -> None:
        self.parts = list(parts)
        first = self.parts[0]
        for p in self.parts[1:]:
            if p.observation_space != first.observation_space or (
                p.action_space != first.action_space
            ):
                raise ValueError("parts = ... is invalid: their spaces differ")
        self.offsets = np.cumsum([0] + [p.num_envs for p in self.parts])
        super().__init__(int(self.offsets[-1]), first.observation_space, first.action_space)

    def reset(self) -> np.ndarray:
        for k, p in enumerate(self.parts):
            if self._seeds[0] is not None:
                p.seed(int(self._seeds[0]) + int(self.offsets[k]))
        obs = np.concatenate([p.reset() for p in self.parts])
        self._reset_seeds()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions).reshape(self.num_envs, -1)
        for k, p in enumerate(self.parts):
            p.step_async(actions[self.offsets[k] : self.offsets[k + 1]])

    def step_wait(self):
        out = [p.step_wait() for p in self.parts]
        obs = np.concatenate([o[0] for o in out])
        rewards = np.concatenate([o[1] for o in out])
        dones = np.concatenate([o[2] for o in out])
        return obs, rewards, dones, [info for o in out for info in o[3]]

    def close(self) -> None:
        for p in self.parts:
            p.close()

    def _split(self, indices) -> list[tuple[VecEnv, list[int]]]:
        if indices is None:
            indices = range(self.num_envs)
        elif isinstance(indices, int):
            indices = [indices]
        pairs = []
        for i in indices:
            k = int(np.searchsorted(self.offsets, i, side="right")) - 1
            pairs.append((self.parts[k], [i - int(self.offsets[k])]))
        return pairs

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [p.get_attr(attr_name, j)[0] for p, j in self._split(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for p, j in self._split(indices):
            p.set_attr(attr_name, value, j)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        return [
            p.env_method(method_name, *method_args, indices=j, **method_kwargs)[0]
            for p, j in self._split(indices)
        ]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [p.env_is_wrapped(wrapper_class, j)[0] for p, j in self._split(indices)]


def save_pair(folder: Path, model: PPO, normalizer: VecNormalize) -> None:
    """Writes ``policy.zip`` and ``vecnormalize.pkl`` into ``folder``, each through a temporary
    file renamed over it."""
    tmp = folder / ".tmp-save"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    model.save(tmp / "policy.zip")
    normalizer.save(str(tmp / "vecnormalize.pkl"))
    for name in ("policy.zip", "vecnormalize.pkl"):
        os.replace(tmp / name, folder / name)
    tmp.rmdir()


def write_checkpoint(
    root: Path, model: PPO, normalizer: VecNormalize, state: dict[str, Any], keep: int = 2
) -> None:
    """Writes ``root/<timesteps>/`` (:func:`save_pair` + ``state.json``) into a temporary folder
    renamed into place, so an interrupted run leaves whole checkpoints only; points
    ``root/latest.json`` at it and keeps the newest ``keep``."""
    name = f"{int(model.num_timesteps):012d}"
    tmp = root / f".tmp-{name}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    save_pair(tmp, model, normalizer)
    write_atomic(tmp / "state.json", json.dumps(state))
    shutil.rmtree(root / name, ignore_errors=True)
    os.replace(tmp, root / name)
    write_atomic(root / "latest.json", json.dumps({"checkpoint": name}))
    for old in sorted(p for p in root.iterdir() if p.is_dir() and p.name.isdigit())[:-keep]:
        shutil.rmtree(old)


def json_keywords(kw: dict[str, Any]) -> dict[str, Any]:
    """Keywords read back from JSON: lists (ranges) as tuples."""
    return {k: tuple(v) if isinstance(v, list) else v for k, v in kw.items()}


def parse_keyword(text: str, what: str) -> tuple[str, Any]:
    """``KEY=VALUE`` -> (key, Python literal or the text itself)."""
    key, sep, value = text.partition("=")
    if not sep or not key.isidentifier():
        raise ValueError(f"{what} = {text!r} is invalid: expected KEY=VALUE")
    try:
        parsed = ast.literal_eval(value)
    except (ValueError, SyntaxError):
        parsed = value
    return key, parsed


class BudgetDecay:
    """Learning rate ``lr0 * fraction``, ``fraction`` the part of the budget (wall time or
    timesteps) still left, set by the run's callback at each rollout start (linear decay
    to 0 over the budget: ``quadgait_env.ppo_cpg``'s ``lr_decay``)."""

    def __init__(self, lr0: float) -> None:
        self.lr0, self.fraction = float(lr0), 1.0

    def __call__(self, _progress_remaining: float) -> float:
        return self.lr0 * self.fraction


def rows_csv(rows: list[dict[str, Any]], columns: Sequence[str]) -> str:
    """CSV text of ``rows`` (missing values empty)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, list(columns), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def policy_fitness(
    model: PPO,
    normalizer: VecNormalize,
    velocity: float,
    *,
    seeds: Sequence[int] = (0,),
    **env_kwargs: Any,
) -> tuple[np.ndarray, list[dict[str, Any]]]:
    """Episode fitness of the deterministic policy, one episode per seed.

    Parameters
    ----------
    model, normalizer
        The policy and its (frozen) observation normaliser.
    velocity : float
        Commanded velocity, m/s.
    seeds : sequence of int
        Episode seeds (``QuadTrotEnv.reset(seed=s)``); 0 is the seed GA and CMA-ES use.
    **env_kwargs
        Other ``QuadTrot-v0`` keywords (``fitness``, ``action_params`` …).

    Returns
    -------
    fitness : array (len(seeds),)
        ``info["fitness"]`` at each episode end.
    infos : list of dicts
        The episode summaries.
    """
    env = QuadTrotEnv(target_velocity=velocity, **env_kwargs)
    fitness, infos = [], []
    for s in seeds:
        obs, _ = env.reset(seed=int(s))
        done = False
        while not done:
            action, _ = model.predict(normalizer.normalize_obs(obs[None]), deterministic=True)
            action = map_actions(action, obs[None, 0], env.action_params)[0]
            obs, _, term, trunc, info = env.step(action)
            done = term or trunc
        fitness.append(info["fitness"])
        infos.append(info)
    return np.array(fitness), infos


class _Trace(BaseCallback):
    """Scores the deterministic policy at each rollout start and counts finished episodes."""

    def __init__(self, normalizer, velocities, env_kwargs, decision_interval) -> None:
        super().__init__()
        self.normalizer = normalizer
        self.velocities = tuple(velocities)
        self.env_kwargs = env_kwargs
        self.decision_interval = decision_interval
        self.episodes = 0
        self.trace: list[dict[str, Any]] = []

    def record(self) -> None:
        fitness = {
            v: float(policy_fitness(self.model, self.normalizer, v, **self.env_kwargs)[0][0])
            for v in self.velocities
        }
        self.trace.append(
            {
                "steps": int(self.num_timesteps),
                "simulated_seconds": self.num_timesteps * self.decision_interval,
                "episodes": self.episodes,
                "fitness": fitness,
            }
        )

    def _on_rollout_start(self) -> None:
        self.record()

    def _on_step(self) -> bool:
        self.episodes += int(np.sum(self.locals["dones"]))
        return True


@dataclass
class PPOResult:
    """A trained policy and its budget.

    Attributes
    ----------
    model, normalizer
        The policy and its observation/reward normaliser (frozen after training).
    fitness : dict
        Velocity (m/s) -> final deterministic-policy episode fitness (episode seed 0).
    steps : int
        Env steps (decisions) used in training.
    simulated_seconds : float
        Simulated time used in training, s (evaluation episodes are not counted).
    episodes : int
        Training episodes finished.
    trace : list of dict
        ``steps``, ``simulated_seconds``, ``episodes``, ``fitness`` (velocity -> fitness) at
        each rollout start and at the end.
    """

    model: PPO
    normalizer: VecNormalize
    fitness: dict[float, float]
    steps: int
    simulated_seconds: float
    episodes: int
    trace: list[dict[str, Any]] = field(default_factory=list)

    def save(self, path: str | Path) -> None:
        """Writes ``path.zip`` (the policy) and ``path.vecnormalize.pkl`` (the normaliser)."""
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        self.model.save(f"{path}.zip")
        self.normalizer.save(f"{path}.vecnormalize.pkl")


def load(
    path: str | Path, *, normalizer_path: str | Path | None = None, **env_kwargs: Any
) -> tuple[PPO, VecNormalize]:
    """Loads a policy saved by :meth:`PPOResult.save`: ``path.zip`` and the normaliser
    ``normalizer_path`` (default ``path.vecnormalize.pkl``), frozen. ``env_kwargs`` (with
    ``env_id`` for another env than ``QuadTrot-v0``) rebuild the env the normaliser wraps; only
    its action/observation spaces matter."""
    venv = make_vec_env(1, **env_kwargs)
    normalizer_path = f"{path}.vecnormalize.pkl" if normalizer_path is None else normalizer_path
    normalizer = VecNormalize.load(str(normalizer_path), venv)
    normalizer.training = False
    normalizer.norm_reward = False
    return PPO.load(f"{path}.zip", device="cpu"), normalizer


def train(
    target_velocity: float | tuple[float, float],
    *,
    budget_seconds: float = 3000.0,
    seed: int = 0,
    num_envs: int = 8,
    eval_velocities: Sequence[float] | None = None,
    tensorboard_log: str | None = None,
    progress_bar: bool = False,
    ppo_kwargs: dict[str, Any] | None = None,
    torch_threads: int | None = 1,
    **env_kwargs: Any,
) -> PPOResult:
    """Trains PPO on ``QuadTrot-v0`` within a simulated-time budget.

    Parameters
    ----------
    target_velocity : float or (low, high)
        Commanded velocity, m/s; a range trains a velocity-conditioned policy.
    budget_seconds : float
        Simulated seconds of training (> 0): ``budget_seconds / decision_interval``
        decisions, rounded down to whole rollouts of ``n_steps x num_envs``. 3000 s = the
        thesis GA's 400 episodes of 7.5 s.
    seed : int
        Seed of PPO (torch, NumPy) and of the sub-env episodes.
    num_envs : int
        Sub-envs of the native batch.
    eval_velocities : sequence of float, optional
        Velocities at which the policy is scored (default: ``target_velocity``, or for a range
        its two ends).
    tensorboard_log : str, optional
        TensorBoard log folder (SB3's ``tensorboard_log``).
    progress_bar : bool
        SB3's progress bar.
    ppo_kwargs : dict, optional
        Overrides of :data:`PPO_DEFAULTS`.
    torch_threads : int or None
        Torch threads while training (:func:`limited_torch_threads`; None = leave torch's setting).
    **env_kwargs
        Other ``QuadTrot-v0`` keywords (``fitness``, ``action_params`` …).

    Returns
    -------
    PPOResult
    """
    config = make_config(target_velocity=target_velocity, **env_kwargs)
    dt = config["decision_steps"] * config["dt"]
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ValueError(f"seed = {seed!r} is invalid: expected an integer >= 0")
    if isinstance(num_envs, bool) or not isinstance(num_envs, numbers.Integral) or num_envs < 1:
        raise ValueError(f"num_envs = {num_envs!r} is invalid: expected an integer >= 1")
    kwargs = {**PPO_DEFAULTS, **(ppo_kwargs or {})}
    steps = int(budget_seconds / dt + 1e-9) if np.isfinite(budget_seconds) else 0
    rollout = kwargs["n_steps"] * num_envs
    if steps < rollout:
        raise ValueError(
            f"budget_seconds = {budget_seconds!r} is invalid: expected at least one rollout, "
            f"{rollout} decisions = {rollout * dt:g} s"
        )
    steps -= steps % rollout
    kwargs.setdefault("batch_size", max(2, rollout // 4))
    lo, hi = config["target_velocity"]
    if eval_velocities is None:
        eval_velocities = (lo,) if lo == hi else (lo, hi)
    venv = FeasibleActions(
        make_vec_env(num_envs, target_velocity=target_velocity, **env_kwargs),
        config["action_params"],
    )
    normalizer = VecNormalize(venv, gamma=kwargs["gamma"])
    model = PPO(
        "MlpPolicy",
        normalizer,
        seed=int(seed),
        device="cpu",
        tensorboard_log=tensorboard_log,
        verbose=0,
        **kwargs,
    )
    trace = _Trace(normalizer, eval_velocities, env_kwargs, dt)
    with limited_torch_threads(torch_threads):
        model.learn(total_timesteps=steps, callback=trace, progress_bar=progress_bar)
    normalizer.training = False
    normalizer.norm_reward = False
    trace.record()
    return PPOResult(
        model=model,
        normalizer=normalizer,
        fitness=dict(trace.trace[-1]["fitness"]),
        steps=int(model.num_timesteps),
        simulated_seconds=model.num_timesteps * dt,
        episodes=trace.episodes,
        trace=trace.trace,
    )


def main(argv: list[str] | None = None) -> int:
    import argparse
    import json
    import sys

    argv = sys.argv[1:] if argv is None else list(argv)
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--env", choices=("QuadTrot-v0", "QuadCPG-v0"), default="QuadTrot-v0")
    env, rest = pre.parse_known_args(argv)
    if env.env == "QuadCPG-v0":
        from quadgait_env.ppo_cpg import main as cpg_main

        return cpg_main(rest)
    parser = argparse.ArgumentParser(
        description=(
            "Train PPO (Stable-Baselines3) on QuadTrot-v0 through the native Rust batch and "
            "score the deterministic policy by the episode fitness. Needs the 'rl' extra: "
            "pip install 'quadgait-env[rl]'."
        ),
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--env",
        choices=("QuadTrot-v0", "QuadCPG-v0"),
        default="QuadTrot-v0",
        help="The env; QuadCPG-v0 has its own options (--env QuadCPG-v0 --help).",
    )
    parser.add_argument(
        "--velocity",
        type=float,
        nargs="+",
        required=True,
        help=(
            "The commanded velocity in m/s; two values (low high) train one policy "
            "conditioned on a velocity drawn from [low, high] at each reset."
        ),
    )
    parser.add_argument(
        "--fitness", choices=FITNESSES, default="energy", help="The thesis fitness to minimise."
    )
    parser.add_argument(
        "--action-params",
        nargs="+",
        default=["step_height", "step_frequency"],
        help="The CPG parameters the policy sets (names of quadgait_env.spec.ACTION_BOUNDS).",
    )
    parser.add_argument(
        "--budget-seconds",
        type=float,
        default=3000.0,
        help="The training budget in simulated seconds (decisions times decision_interval).",
    )
    parser.add_argument("--seed", type=int, default=0, help="The seed of PPO and the envs.")
    parser.add_argument(
        "--out",
        required=True,
        help="The folder for the policy, its normaliser and the TensorBoard logs.",
    )
    args = parser.parse_args(argv)
    if len(args.velocity) > 2:
        parser.error("--velocity takes one value or (low, high)")
    target = args.velocity[0] if len(args.velocity) == 1 else tuple(args.velocity)
    try:
        result = train(
            target,
            budget_seconds=args.budget_seconds,
            seed=args.seed,
            tensorboard_log=str(Path(args.out) / "tensorboard"),
            progress_bar=True,
            fitness=args.fitness,
            action_params=args.action_params,
        )
    except ValueError as exc:
        parser.error(str(exc))
    result.save(Path(args.out) / "policy")
    print(
        json.dumps(
            {
                "fitness": {f"{v:g}": f for v, f in result.fitness.items()},
                "steps": result.steps,
                "simulated_seconds": result.simulated_seconds,
                "episodes": result.episodes,
                "model": str(Path(args.out) / "policy"),
            }
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
