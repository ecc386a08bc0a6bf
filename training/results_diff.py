"""What moved between two versions of the stored results: ``python -m training.results_diff
--base REV`` compares every CSV and every findings page under ``docs/results`` in the working
tree with the same file at git revision ``REV``, and writes a Markdown report.

* **CSV cells.** Rows are paired by position when both files have the same columns and row
  count (the studies write their rows in a fixed order), else reported as reshaped. A numeric
  cell moved when its value changed at all (the results are deterministic, so any change is
  the new physics, not noise); the report gives per file the cells compared and moved, the
  median and largest relative change |new − old| / |old| (infinite from 0), and where the
  largest is. Text cells that changed (verdicts, chosen methods) are listed with their old and new
  value. Columns of wall-clock time (their name holds ``wall``) measure the machine, not the
  physics: they are counted apart.
* **Verdicts.** A line of a ``.md`` page is a verdict line when it holds a bold verdict
  (``**holds**``, ``**partly**``, ``**does not hold**``, ``**not testable**``, ``**met**``,
  ``**not met**``, including "the claim partly holds"), a "vs (x) better/worse/mixed" list, or
  is a table row with verdict cells (better, worse, mixed, as good, holds, partly, …).
  Verdict lines are paired by their order in the page and their label (a table row's first
  cell, else the line without its verdicts, numbers blanked, to 60 characters); a pair whose
  verdicts differ is reported.

Files only one side has (tracked, or new and not ignored) are listed as added or removed.
Nothing here depends on what the studies measure: the report is a diff, and its reader judges
the verdicts.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import re
import statistics
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_VERDICT = re.compile(
    r"\*\*(?:[^*]*?\b)?(does not hold|partly holds|holds|partly|not testable|not met|met)"
    r"\b[^*]*\*\*",
    re.IGNORECASE,
)
_VERSUS = re.compile(r"vs \(([a-z])\) (better|worse|mixed|as good)")
#: Table cells that are verdicts (the studies' comparison and finding columns).
_CELL_VERDICTS = {
    "better",
    "worse",
    "mixed",
    "as good",
    "holds",
    "partly",
    "does not hold",
    "not testable",
    "met",
    "not met",
}
_NUMBER = re.compile(r"[-+]?\d[\d,.]*(?:e[-+]?\d+)?")


@dataclass
class CsvChange:
    """How one CSV moved: numeric cells compared and moved, relative changes, text changes."""

    path: str
    compared: int = 0
    moved: int = 0
    relative: list[float] = field(default_factory=list)
    timing: int = 0
    largest: str = ""
    largest_relative: float = -1.0
    text: list[str] = field(default_factory=list)
    reshaped: str = ""


def _number(s: str) -> float | None:
    try:
        return float(s)
    except ValueError:
        return None


def _row_label(row: dict[str, str], columns: list[str]) -> str:
    return ", ".join(f"{c}={row[c]}" for c in columns[:3] if _number(row[c]) is None and row[c])


def compare_csv(path: str, old: str, new: str) -> list[CsvChange]:
    """Compares two CSV texts cell by cell (rows paired by position): one change per value of
    the first column when it holds text (a study's method or condition), else one."""
    a = list(csv.DictReader(io.StringIO(old)))
    b = list(csv.DictReader(io.StringIO(new)))
    cols_a = list(a[0].keys()) if a else []
    cols_b = list(b[0].keys()) if b else []
    if cols_a != cols_b or len(a) != len(b):
        change = CsvChange(path)
        change.reshaped = f"{len(a)} × {len(cols_a)} → {len(b)} × {len(cols_b)}"
        return [change]
    first = cols_a[0] if cols_a and _number(a[0][cols_a[0]]) is None else None
    groups: dict[str, CsvChange] = {}
    for i, (ra, rb) in enumerate(zip(a, b, strict=True)):
        key = f"{path} [{first}={ra[first]}]" if first else path
        change = groups.setdefault(key, CsvChange(key))
        label = _row_label(ra, cols_a) or f"row {i + 1}"
        for c in cols_a:
            x, y = ra[c], rb[c]
            fx, fy = _number(x), _number(y)
            if fx is None or fy is None:
                if x != y:
                    change.text.append(f"{c} at {label}: {x} → {y}")
                continue
            if "wall" in c:
                change.timing += 1
                continue
            change.compared += 1
            if x == y or (math.isnan(fx) and math.isnan(fy)):
                continue
            change.moved += 1
            if not (math.isfinite(fx) and math.isfinite(fy)) or fx == 0:
                rel = math.inf
            else:
                rel = abs(fy - fx) / abs(fx)
            change.relative.append(rel)
            if rel > change.largest_relative:
                change.largest_relative = rel
                change.largest = f"{c} at {label}: {x} → {y}"
    return list(groups.values())


def _cells(line: str) -> list[str]:
    return [c.strip().strip("*").strip() for c in line.strip().strip("|").split("|")]


def verdict_lines(text: str) -> list[tuple[str, tuple[str, ...]]]:
    """The verdict lines of a Markdown page: ``[(label, verdicts)]`` in page order. A table
    row's verdict cells are named by their column's header."""
    out = []
    lines = text.splitlines()
    header: list[str] = []
    for k, line in enumerate(lines):
        if line.startswith("|") and k + 1 < len(lines) and lines[k + 1].startswith("|---"):
            header = _cells(line)
            continue
        verdicts = [m.group(1).lower() for m in _VERDICT.finditer(line)]
        verdicts += [f"vs ({k}): {v}" for k, v in _VERSUS.findall(line)]
        if line.startswith("|"):
            cells = _cells(line)
            named = [header[i] if i < len(header) else f"col {i + 1}" for i in range(len(cells))]
            verdicts += [
                f"{n}: {c}"
                for n, c in zip(named, cells, strict=True)
                if c.lower() in _CELL_VERDICTS
            ]
        if verdicts:
            bare = _VERSUS.sub("", _VERDICT.sub("", line.strip()))
            label = _cells(line)[0] if line.startswith("|") else _NUMBER.sub("#", bare)[:60]
            out.append((label, tuple(verdicts)))
    return out


def compare_verdicts(path: str, old: str, new: str) -> list[str]:
    """The verdict lines whose verdicts differ between two versions of a page."""
    a, b = verdict_lines(old), verdict_lines(new)
    changes = []
    for (la, va), (lb, vb) in zip(a, b, strict=False):
        if la != lb:
            changes.append(f"`{path}`: line «{la}» became «{lb}» (verdict lines re-ordered?)")
        elif va != vb and len(va) == len(vb):
            moved = [
                f"{x} → {y.rsplit(': ', 1)[-1]}" for x, y in zip(va, vb, strict=True) if x != y
            ]
            changes.append(f"`{path}`: «{la}…»: {'; '.join(moved)}")
        elif va != vb:
            changes.append(f"`{path}`: «{la}…»: {', '.join(va)} → {', '.join(vb)}")
    if len(a) != len(b):
        changes.append(f"`{path}`: {len(a)} verdict lines → {len(b)}")
    return changes


def _git_show(base: str, path: str) -> str | None:
    r = subprocess.run(["git", "show", f"{base}:{path}"], cwd=ROOT, capture_output=True, text=True)
    return r.stdout if r.returncode == 0 else None


def _git_files(base: str, under: str) -> set[str]:
    r = subprocess.run(
        ["git", "ls-tree", "-r", "--name-only", base, under],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return set(r.stdout.split())


def _fmt(x: float) -> str:
    return "∞" if math.isinf(x) else f"{100 * x:.3g} %"


def report(base: str, under: str = "docs/results", skip: tuple[str, ...] = ()) -> str:
    """The Markdown report of what moved under ``under`` since ``base``."""
    old = {p for p in _git_files(base, under) if p.endswith((".csv", ".md"))}
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", under],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    new = {p for p in listed if p.endswith((".csv", ".md")) and (ROOT / p).is_file()}
    keep = sorted(p for p in old | new if not any(p.startswith(s) for s in skip))
    rows, verdicts, added, removed = [], [], [], []
    for p in keep:
        if p not in new:
            removed.append(p)
            continue
        if p not in old:
            added.append(p)
            continue
        before, after = _git_show(base, p), (ROOT / p).read_text()
        if before == after:
            continue
        if p.endswith(".csv"):
            rows += compare_csv(p, before, after)
        else:
            verdicts += compare_verdicts(p, before, after)
    lines = [f"Compared with `{base}`; files whose bytes are unchanged are left out.", ""]
    lines += [
        "| file | numeric cells moved | median / largest relative change | largest at | "
        "text cells changed | wall-time cells (not compared) |",
        "|---|---|---|---|---|---|",
    ]
    for c in rows:
        if c.reshaped:
            lines.append(f"| `{c.path}` | reshaped {c.reshaped} | | | | |")
            continue
        med = _fmt(statistics.median(c.relative)) if c.relative else "–"
        big = _fmt(max(c.relative)) if c.relative else "–"
        text = "; ".join(c.text[:4]) + (f"; … {len(c.text) - 4} more" if len(c.text) > 4 else "")
        lines.append(
            f"| `{c.path}` | {c.moved} of {c.compared} | {med} / {big} | {c.largest} | "
            f"{text or '–'} | {c.timing or '–'} |"
        )
    lines += ["", f"**Verdict lines that changed** ({len(verdicts)}):", ""]
    lines += [f"- {v}" for v in verdicts] or ["- none"]
    if added or removed:
        lines += ["", f"Added: {', '.join(added) or 'none'}."]
        lines += [f"Removed: {', '.join(removed) or 'none'}."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m training.results_diff",
        description="What moved in docs/results since a git revision: CSV cells and verdicts.",
    )
    ap.add_argument("--base", required=True, help="git revision of the old results")
    ap.add_argument("--under", default="docs/results", help="folder to compare")
    ap.add_argument(
        "--skip", nargs="*", default=[], help="path prefixes to leave out (e.g. unregenerated)"
    )
    ap.add_argument("--out", type=Path, help="write the report here (default: stdout)")
    args = ap.parse_args(argv)
    text = report(args.base, args.under, tuple(args.skip))
    if args.out:
        args.out.write_text(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
