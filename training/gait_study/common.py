"""Shared pieces of the gait study: the one batch path (local Rust threads or Ray), atomic
part files validated on resume, and small statistics helpers."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from quadgait_env import _core
from quadgait_env.parallel import PopulationEvaluator

#: Robot mass for the cost of transport P / (m g v), kg (Table 3.1: 50 kg trunk + 4 legs).
ROBOT_MASS = 100.0
G = 9.81


def ramp_summary(r: Any) -> dict[str, Any]:
    """The numbers the transition study needs from a :class:`quadgait_env._core.Rollout`
    (picklable, so that Ray workers return it): distance along world x (m), energy (J),
    energy per metre (J/m), RMS roll and pitch (rad), fell/diverged, switch start (s), and the
    recorded time, x position, x velocity, roll and pitch samples and the final x (m)."""
    t = float(r.simulated_time)
    x0 = float(r.base_position[0, 0]) if len(r) else 0.0
    distance = float(r.final_base_position[0]) - x0
    roll2, pitch2 = r.tilt_square_integral
    return {
        "simulated_time": t,
        "distance": distance,
        "energy": float(r.energy),
        "energy_per_metre": float(r.energy) / max(distance, 1e-3),
        "rms_roll": math.sqrt(roll2 / t) if t > 0 else math.nan,
        "rms_pitch": math.sqrt(pitch2 / t) if t > 0 else math.nan,
        "fell": bool(r.fell),
        "diverged": bool(r.diverged),
        "fall_time": r.fall_time,
        "switch_start": r.switch_start,
        "time": np.asarray(r.time).tolist(),
        "x": np.asarray(r.base_position)[:, 0].tolist(),
        "final_x": float(r.final_base_position[0]),
        "velocity_x": np.asarray(r.base_velocity)[:, 0].tolist(),
        "roll": np.asarray(r.roll_pitch_yaw)[:, 0].tolist(),
        "pitch": np.asarray(r.roll_pitch_yaw)[:, 1].tolist(),
    }


def _simulate_slice(scenarios: list[dict[str, Any]], num_threads: int) -> list[dict[str, Any]]:
    rollouts = _core.simulate_batch(scenarios, num_threads=num_threads)
    return [ramp_summary(r) for r in rollouts]


class Backend:
    """Every population of the study goes through here: constant-parameter episodes
    (:func:`quadgait_env.evaluate` via :class:`quadgait_env.parallel.PopulationEvaluator`) and
    closed-loop scenarios (:func:`quadgait_env._core.simulate_batch`), each population one
    call, on this machine's Rust threads (``"local"``) or split over Ray tasks (``"ray"``).
    Each row carries its own seed, so the split does not change a bit.
    """

    def __init__(
        self, name: str = "local", *, ray_address: str | None = None, num_threads: int = 0
    ) -> None:
        self.name = name
        self.evaluator = PopulationEvaluator(name, ray_address=ray_address, num_threads=num_threads)
        self.num_threads = num_threads
        self._remote = None
        if name == "ray":
            import ray

            self._remote = ray.remote(num_cpus=1)(_simulate_slice)
        self.episodes = 0
        self.scenarios = 0

    def evaluate(
        self, actions: np.ndarray, seeds: Sequence[int], **env_kwargs: Any
    ) -> tuple[np.ndarray, list[dict[str, Any]]]:
        """``evaluate`` of normalised ``actions`` with per-row ``seeds`` (one batch)."""
        self.episodes += len(actions)
        return self.evaluator(np.asarray(actions), list(seeds), **env_kwargs)

    def simulate(self, scenarios: list[dict[str, Any]]) -> list[dict[str, Any]]:
        """:func:`ramp_summary` of ``simulate_batch(scenarios)`` (one batch)."""
        self.scenarios += len(scenarios)
        if self._remote is None or len(scenarios) == 1:
            return _simulate_slice(scenarios, self.num_threads)
        import ray

        parts = np.array_split(
            np.arange(len(scenarios)), min(self.evaluator.workers, len(scenarios))
        )
        futures = [self._remote.remote([scenarios[i] for i in idx], 1) for idx in parts if len(idx)]
        return [s for chunk in ray.get(futures) for s in chunk]


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def write_atomic(path: Path, text: str) -> None:
    """Writes ``text`` to ``path`` through a temporary file and a rename (never half-written),
    mode 0644."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class Parts:
    """Per-part result files ``DIR/parts/<name>.json`` holding ``{"key": ..., "result": ...}``.

    :meth:`get` returns a stored result only if its file parses, its key equals the expected
    one (the part's settings) and ``validate(result)`` passes; otherwise it says why on
    stderr-free ``notes`` and recomputes. ``fresh=True`` ignores stored parts.
    """

    def __init__(self, out: Path, *, fresh: bool = False) -> None:
        self.dir = out / "parts"
        self.fresh = fresh
        self.notes: list[str] = []
        self.reused = 0
        self.computed = 0

    def get(
        self,
        name: str,
        key: dict[str, Any],
        compute: Callable[[], dict[str, Any]],
        validate: Callable[[dict[str, Any]], None],
    ) -> dict[str, Any]:
        path = self.dir / f"{name}.json"
        key = _jsonable(key)
        if path.exists() and not self.fresh:
            try:
                stored = json.loads(path.read_text())
                if stored.get("key") != key:
                    raise ValueError("its settings differ from this run's")
                validate(stored["result"])
                self.reused += 1
                return stored["result"]
            except (ValueError, KeyError, TypeError, json.JSONDecodeError) as exc:
                self.notes.append(f"{path}: recomputed ({exc})")
        result = _jsonable(compute())
        validate(result)
        write_atomic(path, json.dumps({"key": key, "result": result}))
        self.computed += 1
        return result


def require_finite(values: Any, what: str) -> None:
    """Raises ``ValueError`` unless every number in ``values`` is finite."""
    a = np.asarray(values, dtype=np.float64)
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} is empty or not finite")


def spearman(a: Sequence[float], b: Sequence[float]) -> float:
    """Spearman rank correlation (average ranks for ties); NaN for fewer than 3 points."""
    from scipy.stats import spearmanr

    if len(a) < 3:
        return math.nan
    return float(spearmanr(a, b).statistic)


def write_csv(path: Path, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """Atomic CSV with ``header``; floats to 6 significant digits."""

    def cell(v: Any) -> str:
        if isinstance(v, float):
            return f"{v:.6g}"
        return str(v)

    lines = [",".join(header)] + [",".join(cell(v) for v in row) for row in rows]
    write_atomic(path, "\n".join(lines) + "\n")
