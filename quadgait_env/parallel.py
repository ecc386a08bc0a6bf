"""Population evaluation on this machine or spread over a Ray cluster.

:class:`PopulationEvaluator` evaluates a population of constant-action episodes with
:func:`quadgait_env.evaluate`, either in-process (``backend="local"``, the Rust batch across
this machine's cores) or as ``workers`` Ray tasks, each evaluating a contiguous slice of the
population through the same native batch. Each individual carries its own episode seed, so
the result is the same bits whatever the split (the Rust core gives the same bits on one
thread or many).

Running on a real cluster
-------------------------
1. Install this package on every node (``pip install quadgait-env`` or ``pip install -e .``
   from the same checkout): Ray workers import ``quadgait_env`` — code is not shipped.
2. On the head node: ``ray start --head --port=6379``; on each worker node:
   ``ray start --address=HEAD_IP:6379``.
3. Run the driver on any node with ``--backend ray --ray-address auto`` (or
   ``--ray-address HEAD_IP:6379``), e.g. ``python -m training.benchmark --out runs/bench
   --backend ray --ray-address auto``.

Without ``--ray-address`` a local Ray instance is started with one CPU per core.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from quadgait_env.evaluation import evaluate

BACKENDS = ("local", "ray")


def _evaluate_slice(
    actions: np.ndarray, seeds: list[int], num_threads: int, env_kwargs: dict[str, Any]
) -> tuple[np.ndarray, list[dict[str, Any]]]:
    return evaluate(actions, seed=seeds, normalized=True, num_threads=num_threads, **env_kwargs)


class PopulationEvaluator:
    """Evaluates populations of normalised actions, locally or on Ray workers.

    Parameters
    ----------
    backend : {"local", "ray"}
        Where episodes run.
    ray_address : str, optional
        Address of a running Ray cluster (``"auto"``, ``"IP:6379"``); default: start a local
        Ray instance (``ray.init(num_cpus=workers)``) unless Ray is already initialised.
    workers : int, optional
        Ray tasks per population (default: the cluster's CPU count). Ignored locally.
    threads_per_worker : int
        Rust threads per Ray task (default 1, so ``workers`` tasks fill ``workers`` CPUs).
    num_threads : int
        Rust threads for the local backend (0 = one per core).
    """

    def __init__(
        self,
        backend: str = "local",
        *,
        ray_address: str | None = None,
        workers: int | None = None,
        threads_per_worker: int = 1,
        num_threads: int = 0,
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend = {backend!r} is invalid: expected one of {BACKENDS}")
        if ray_address is not None and backend != "ray":
            raise ValueError("ray_address is only valid with backend = 'ray'")
        for name, value, low in (
            ("threads_per_worker", threads_per_worker, 1),
            ("num_threads", num_threads, 0),
            ("workers", 1 if workers is None else workers, 1),
        ):
            if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
                raise ValueError(f"{name} = {value!r} is invalid: expected an integer >= {low}")
        self.backend = backend
        self.num_threads = int(num_threads)
        self.threads_per_worker = int(threads_per_worker)
        self._remote = None
        if backend == "ray":
            import ray

            if not ray.is_initialized():
                if ray_address is None:
                    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
                else:
                    ray.init(address=ray_address, log_to_driver=False)
            self.workers = int(workers or max(1, int(ray.cluster_resources().get("CPU", 1))))
            self._remote = ray.remote(num_cpus=self.threads_per_worker)(_evaluate_slice)
        else:
            self.workers = 1

    def __call__(
        self, actions: np.ndarray, seeds: list[int], **env_kwargs: Any
    ) -> tuple[np.ndarray, list[dict[str, Any]]]:
        """Episode fitness and summaries of every row of ``actions``.

        Parameters
        ----------
        actions : array (n, k)
            Normalised actions in [-1, 1] (``action_params`` order).
        seeds : list of n ints
            Episode seed of each row (as ``QuadTrotEnv.reset(seed=...)``).
        **env_kwargs
            ``QuadTrot-v0`` keywords.

        Returns
        -------
        fitness : array (n,)
        infos : list of n dicts
            As :func:`quadgait_env.evaluate`.
        """
        x = np.atleast_2d(np.asarray(actions, dtype=np.float64))
        if len(seeds) != len(x):
            raise ValueError(f"seeds has {len(seeds)} entries: expected {len(x)}")
        if self._remote is None or len(x) == 1:
            return _evaluate_slice(x, list(seeds), self.num_threads, env_kwargs)
        import ray

        parts = np.array_split(np.arange(len(x)), min(self.workers, len(x)))
        futures = [
            self._remote.remote(
                x[idx], [seeds[i] for i in idx], self.threads_per_worker, env_kwargs
            )
            for idx in parts
            if len(idx)
        ]
        fitness, infos = [], []
        for f, inf in ray.get(futures):
            fitness.append(f)
            infos.extend(inf)
        return np.concatenate(fitness), infos
