"""PPO (Stable-Baselines3) on ``QuadTrot-v0`` through the native Rust batch
(:func:`quadgait_env.envs.sb3.make_vec_env`): a per-velocity policy, or one conditioned on the
commanded velocity (``target_velocity=(low, high)``; the velocity is observation 0).

The stack is ``NativeSB3VecEnv -> FeasibleActions -> VecNormalize``: actions are mapped into
:func:`quadgait_env.spec.feasible_action_box` of each sub-env's commanded velocity (the same
feasible set the GA and CMA-ES search), and observations and rewards are normalised (the
fitness spans 1 to 1e5). The policy is scored as GA and CMA-ES are: the env's episode-end
fitness ``info["fitness"]`` of its deterministic policy from ``reset(seed=s)``.

Why not Ray rollout workers: one ``VecEnv`` step already runs all sub-envs in parallel in
Rust with the GIL released, so a machine's cores are used without process hops; Ray would add
a serialisation round trip per 0.25 s decision for ~61 floats per env. Ray pays off for
black-box methods, whose unit of work is a whole episode (:mod:`quadgait_env.parallel`).
For ``QuadCPG-v0``, whose PPO runs longer, :mod:`.rllib` trains on Ray RLlib's env runners
(one native batch each) for more cores than one machine has; on one machine it is about 3x
slower than SB3 in-process (BENCHMARKS.md).

Command line: ``python -m quadgait_env.rl --velocity 0.3 --out runs/ppo`` (``--velocity 0.0125
0.6`` for the conditioned policy): SB3 progress bar, TensorBoard logs in ``runs/ppo/tensorboard``,
the policy in ``runs/ppo/policy.zip`` + ``policy.vecnormalize.pkl`` (:func:`load`).
``--env QuadCPG-v0`` selects :mod:`quadgait_env.rl.quadcpg` (closed-loop CPG modulation at
50 Hz); ``python -m quadgait_env.ppo`` is the same command.

Needs ``stable-baselines3`` (``pip install "quadgait-env[rl]"``).
"""

from __future__ import annotations

import json
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadgait_env.envs.quadtrot import QuadTrotEnv, make_config
from quadgait_env.envs.sb3 import make_vec_env
from quadgait_env.results import HelpFormatter
from quadgait_env.rl.common import (  # noqa: F401  (shared names re-exported for callers)
    PPO,
    BaseCallback,
    BudgetDecay,
    MixedVecEnv,
    VecEnv,
    VecEnvWrapper,
    VecNormalize,
    json_keywords,
    limited_torch_threads,
    load,
    parse_keyword,
    rows_csv,
    save_pair,
    torch,
    write_checkpoint,
)
from quadgait_env.spec import FITNESSES, denormalize, feasible_action_box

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

    def record(self, final: bool = False) -> None:
        """Scores the policy at each velocity, appends the trace row and records the fitness
        to TensorBoard (``eval/fitness_V``; written at SB3's next dump, or now if ``final``)."""
        fitness = {
            v: float(policy_fitness(self.model, self.normalizer, v, **self.env_kwargs)[0][0])
            for v in self.velocities
        }
        for v, f in fitness.items():
            self.logger.record(f"eval/fitness_{v:g}", f)
        if final:
            self.logger.dump(self.num_timesteps)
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
    trace.record(final=True)
    return PPOResult(
        model=model,
        normalizer=normalizer,
        fitness=dict(trace.trace[-1]["fitness"]),
        steps=int(model.num_timesteps),
        simulated_seconds=model.num_timesteps * dt,
        episodes=trace.episodes,
        trace=trace.trace,
    )


def parser():
    """The ``QuadTrot-v0`` command line's parser (``python -m quadgait_env.rl --env QuadTrot-v0
    --help``)."""
    import argparse

    from quadgait_env.rl.cli import add_common_arguments

    parser = argparse.ArgumentParser(
        prog="python -m quadgait_env.rl --env QuadTrot-v0",
        description=(
            "Train PPO (Stable-Baselines3) on QuadTrot-v0 through the native Rust batch and "
            "score the deterministic policy by the episode fitness; the deterministic policy's "
            "fitness at each rollout start goes to TensorBoard (eval/fitness_V). Needs the "
            "'rl' extra: pip install 'quadgait-env[rl]'."
        ),
        formatter_class=HelpFormatter,
    )
    add_common_arguments(parser, "QuadTrot-v0")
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
    return parser


def main(argv: list[str] | None = None) -> int:
    """The ``QuadTrot-v0`` command line (``python -m quadgait_env.rl --help``)."""
    import sys

    argv = sys.argv[1:] if argv is None else list(argv)
    cli = parser()
    args = cli.parse_args(argv)
    if len(args.velocity) > 2:
        cli.error("--velocity takes one value or (low, high)")
    target = args.velocity[0] if len(args.velocity) == 1 else tuple(args.velocity)
    try:
        result = train(
            target,
            budget_seconds=args.budget_seconds,
            seed=args.seed,
            tensorboard_log=str(Path(args.out) / "tensorboard"),
            progress_bar=True,
            torch_threads=args.torch_threads,
            fitness=args.fitness,
            action_params=args.action_params,
        )
    except ValueError as exc:
        cli.error(str(exc))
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
