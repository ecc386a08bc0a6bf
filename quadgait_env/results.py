"""Writing result files: atomic writes with ordinary permissions, and output paths checked
before any work starts.

Every long run in ``training/`` and :mod:`quadgait_env.tuning` writes through
:func:`write_atomic` (a temporary file in the target folder, then ``os.replace``), so an
interrupted run leaves either the old file or the new one, never half of one. The files get
mode ``0o666 & ~umask`` (0644 under the usual umask 022), like a plain ``open(path, "w")``:
:func:`tempfile.mkstemp` alone would leave them 0600.

:func:`check_out_dir` and :func:`check_out_file` turn a bad ``--out``/``--json`` path into a
``ValueError`` that names it, before a GA or study spends minutes and then cannot save.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = [
    "CHECKSUM_KEY",
    "HelpFormatter",
    "check_out_dir",
    "check_out_file",
    "checked_record",
    "file_mode",
    "record_with_checksum",
    "write_atomic",
]

#: The key under which a JSON result record carries its checksum.
CHECKSUM_KEY = "sha256"


def _digest(record: dict) -> str:
    body = {k: v for k, v in record.items() if k != CHECKSUM_KEY}
    canonical = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def record_with_checksum(record: dict) -> str:
    """The JSON text of ``record`` with its SHA-256 (of the canonical JSON of the other keys)
    under :data:`CHECKSUM_KEY`, so that a file edited since it was written — even within its
    values' ranges — is told apart on reading (:func:`checked_record`)."""
    return json.dumps({**record, CHECKSUM_KEY: _digest(record)})


def checked_record(text: str) -> tuple[dict | None, str | None]:
    """The record of a file written by :func:`record_with_checksum` and None, or None and why
    it is not to be trusted (not a JSON object, no checksum, or one that does not match)."""
    try:
        record = json.loads(text)
    except ValueError as exc:
        return None, f"not JSON ({exc})"
    if not isinstance(record, dict):
        return None, f"expected a JSON object, found {type(record).__name__}"
    stored = record.get(CHECKSUM_KEY)
    if stored is None:
        return None, f"no {CHECKSUM_KEY} checksum"
    if stored != _digest(record):
        return None, f"its {CHECKSUM_KEY} checksum does not match: the file was changed"
    return {k: v for k, v in record.items() if k != CHECKSUM_KEY}, None


def file_mode() -> int:
    """The mode a new file gets under the current umask (``0o666 & ~umask``)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def write_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Writes ``text`` (UTF-8) to ``path`` atomically with mode ``0o666 & ~umask``.

    The parent folder is created if needed. The text goes to a temporary file in the same
    folder, which is flushed, given the mode and renamed over ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        os.fchmod(fd, file_mode())
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_checkpoint_folder(
    root: str | os.PathLike[str],
    name: str,
    fill: Callable[[Path], None],
    state: dict,
    keep: int = 2,
) -> None:
    """Writes the checkpoint ``root/name/`` — what ``fill(folder)`` writes, plus
    ``state.json`` — into a temporary folder renamed into place, so an interrupted run leaves
    whole checkpoints only; points ``root/latest.json`` at it and keeps the newest ``keep``
    numbered checkpoints."""
    import shutil

    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    tmp = root / f".tmp-{name}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    fill(tmp)
    write_atomic(tmp / "state.json", json.dumps(state))
    shutil.rmtree(root / name, ignore_errors=True)
    os.replace(tmp, root / name)
    write_atomic(root / "latest.json", json.dumps({"checkpoint": name}))
    for old in sorted(p for p in root.iterdir() if p.is_dir() and p.name.isdigit())[:-keep]:
        shutil.rmtree(old)


def _probe_writable(folder: Path, what: str) -> None:
    """Raises ``ValueError`` unless a file can be created (and removed) in ``folder``."""
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".write-test.")
    except OSError as exc:
        raise ValueError(f"{what} = {str(folder)!r} is not writable: {exc.strerror}") from None
    os.close(fd)
    os.unlink(tmp)


def check_out_dir(path: str | os.PathLike[str], what: str = "--out") -> Path:
    """Checks (and creates) an output folder before any work is done.

    Parameters
    ----------
    path : str or path
        The folder; created with its parents if missing.
    what : str
        The option's name for the error message.

    Returns
    -------
    Path
        The folder.

    Raises
    ------
    ValueError
        If ``path`` is empty, names an existing non-folder (or has one among its parents),
        cannot be created, or is not writable.
    """
    text = os.fspath(path)
    if not text.strip():
        raise ValueError(f"{what} = {text!r} is invalid: expected a folder path, not empty")
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{what} = {text!r} is a file: expected a folder (or a new path)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise ValueError(
            f"{what} = {text!r} cannot be created: a parent of it is a file, not a folder"
        ) from None
    except OSError as exc:
        raise ValueError(f"{what} = {text!r} cannot be created: {exc.strerror}") from None
    _probe_writable(out, what)
    return out


def check_out_file(path: str | os.PathLike[str], what: str = "--json") -> Path:
    """Checks that a result file can be written (its folder exists and is writable, and the
    path is not a folder) before any work is done; nothing is created.

    Raises
    ------
    ValueError
        If ``path`` is empty, is a folder, or its folder is missing or not writable.
    """
    text = os.fspath(path)
    if not text.strip():
        raise ValueError(f"{what} = {text!r} is invalid: expected a file path, not empty")
    target = Path(text)
    if target.is_dir():
        raise ValueError(f"{what} = {text!r} is a folder: expected a file path")
    parent = target.parent
    if not parent.is_dir():
        raise ValueError(f"{what} = {text!r} is invalid: its folder {str(parent)!r} does not exist")
    _probe_writable(parent, what)
    return target


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` formatter of every quadgait CLI: appends "(default: X)" to an option's help
    unless the text already states its default, the option is required, or it is a flag or
    has no default."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if (
            "default" in text.lower()
            or action.required
            or action.default is None
            or action.default is False
            or action.default is argparse.SUPPRESS
        ):
            return text
        return super()._get_help_string(action)
