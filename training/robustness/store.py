"""Saved stages of a robustness run (one JSON file each, written atomically): reused on resume
only if made with this run's settings and their payload validates; anything else gives a
warning naming the file and is recomputed (the pattern of :mod:`training.cells`)."""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from quadgait_env.results import write_atomic


class StaleStageWarning(UserWarning):
    """A saved stage failed validation and is recomputed."""


def canonical(settings: Any) -> Any:
    """``settings`` as JSON would give it back (tuples → lists), for comparisons."""
    return json.loads(json.dumps(settings))


def finite(x: Any) -> bool:
    """A real, finite number (not a bool)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def load(
    path: Path, settings: dict[str, Any], problem: Callable[[dict[str, Any]], str | None]
) -> dict[str, Any] | None:
    """The saved record at ``path`` if it exists, has ``settings`` and ``problem(record)`` is
    None; else None (with a :class:`StaleStageWarning` unless the file is missing)."""
    if not path.exists():
        return None
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        warnings.warn(f"{path}: unreadable ({exc}); recomputing it", StaleStageWarning, 2)
        return None
    if not isinstance(record, dict):
        why: str | None = f"expected a JSON object, found {type(record).__name__}"
    elif record.get("settings") != canonical(settings):
        why = "made with other settings"
    else:
        why = problem(record)
    if why is not None:
        warnings.warn(f"{path}: {why}; recomputing it", StaleStageWarning, 2)
        return None
    return record


def save(path: Path, settings: dict[str, Any], payload: dict[str, Any]) -> dict[str, Any]:
    """Writes ``{**payload, "settings": settings}`` atomically and returns it (as reloaded)."""
    record = canonical({**payload, "settings": settings})
    write_atomic(path, json.dumps(record))
    return record


def cached(
    path: Path,
    settings: dict[str, Any],
    problem: Callable[[dict[str, Any]], str | None],
    compute: Callable[[], dict[str, Any]],
) -> tuple[dict[str, Any], bool]:
    """(record, computed): the validated saved record (computed False), or ``compute()``
    saved and checked with ``problem`` (computed True)."""
    record = load(path, settings, problem)
    if record is not None:
        return record, False
    record = save(path, settings, compute())
    why = problem(record)
    if why is not None:
        raise RuntimeError(f"{path}: the computed stage does not validate: {why}")
    return record, True
