"""Batch fitness evaluation for black-box optimisers (GA, CMA-ES): n whole ``QuadTrot-v0``
episodes with constant actions, in parallel in Rust."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from quadgait_env import _core
from quadgait_env.envs.quadtrot import action_bounds, make_config, to_action
from quadgait_env.envs.vector import sub_env_seeds


def evaluate(
    params: np.ndarray,
    *,
    seed: int | Sequence[int] = 0,
    normalized: bool = False,
    num_threads: int = 0,
    **kwargs: Any,
) -> tuple[np.ndarray, list[dict[str, Any]]]:
    """Runs one full episode per row of ``params`` with the CPG parameters held constant.

    Parameters
    ----------
    params : array (n, k)
        CPG parameters in the order of ``action_params`` — physical units (m, Hz, rad …)
        unless ``normalized``, in which case they are actions (values outside [-1, 1] are
        clipped, as the env clips actions). Physical values are mapped to actions with
        :func:`quadgait_env.envs.quadtrot.to_action` and must lie within the action bounds.
    seed : int or sequence of n ints
        Episode ``i`` is reset exactly as ``QuadTrotEnv.reset(seed=seed + i)`` (or
        ``seed[i]``), so ``evaluate`` returns bit for bit what n env episodes with those
        seeds and constant actions give.
    num_threads : int
        Worker threads (0 = one per core).
    **kwargs
        ``QuadTrot-v0`` keywords (``target_velocity``, ``fitness``, ``virtual_aid`` …).

    Returns
    -------
    fitness : array (n,)
        The episode fitness (``info["fitness"]`` = −return) of each row.
    infos : list of n dicts
        The episode summaries (f_B, f_E, weighted, mean velocity, cost of transport, fell …).
    """
    if not isinstance(num_threads, (int, np.integer)) or not 0 <= num_threads <= 256:
        raise ValueError(
            f"num_threads = {num_threads!r} is invalid: expected an integer in [0, 256]"
        )
    config = make_config(**kwargs)
    names = config["action_params"]
    x = np.atleast_2d(np.asarray(params, dtype=np.float64))
    k = sum(3 if n == "phase_offsets" else 1 for n in names)
    if x.ndim != 2 or x.shape[1] != k:
        raise ValueError(
            f"params must have shape (n, {k}) for action_params {names}, got {x.shape}"
        )
    if not np.all(np.isfinite(x)):
        raise ValueError("params contain NaN or inf: expected finite numbers")
    if normalized:
        actions = x
    else:
        lo, hi = action_bounds(names)
        bad = np.argwhere((x < lo) | (x > hi))
        if bad.size:
            i, j = bad[0]
            raise ValueError(
                f"params[{i}, {j}] = {x[i, j]} is out of range: expected [{lo[j]}, {hi[j]}] "
                f"for {names}"
            )
        actions = to_action(x, names)
    n = x.shape[0]
    seed_list = [seed] if isinstance(seed, (int, np.integer)) else list(seed)
    for s in seed_list:
        if not isinstance(s, (int, np.integer)) or s < 0:
            raise ValueError(f"seed = {s!r} is invalid: expected integers >= 0")
    if isinstance(seed, (int, np.integer)):
        seeds = sub_env_seeds(int(seed), n)
    else:
        seeds = list(seed)
        if len(seeds) != n:
            raise ValueError(f"seed has {len(seeds)} entries: expected {n}")
        from gymnasium.utils import seeding

        from quadgait_env.envs.quadtrot import core_seed

        seeds = [core_seed(seeding.np_random(int(s))[0]) for s in seeds]
    infos = _core.evaluate(config, np.ascontiguousarray(actions), seeds, int(num_threads))
    return np.array([info["fitness"] for info in infos]), infos
