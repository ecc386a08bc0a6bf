"""The robustness benchmark (training.robustness): a smaller-still --quick run end to end in
the real QuadCPG-v0 (every method, two conditions), resume, and the verdict statistics."""

from __future__ import annotations

import csv
import json
import warnings

import numpy as np
import pytest

from training.robustness import report
from training.robustness.cli import main
from training.robustness.store import StaleStageWarning

TINY = [
    "--quick",
    "--no-progress",
    "--episodes", "3",
    "--duration", "1.5",
    "--retune-generations", "1",
    "--retune-episodes", "1",
    "--retune-duration", "1",
    "--reflex-generations", "1",
    "--reflex-episodes", "1",
    "--reflex-duration", "1",
    "--conditions", "flat", "rough_2cm",
]  # fmt: skip
METHODS = {"thesis_ga", "cmaes_flat", "cmaes_retuned", "reflex_open", "reflex"}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("robustness")
    assert main(["--out", str(out), *TINY, "--figure", str(out / "copy" / "fig.png")]) == 0
    return out


def test_tiny_quick_run_writes_every_output(run_dir):
    rows = list(csv.DictReader((run_dir / "robustness.csv").open()))
    assert {(r["condition"], r["method"]) for r in rows} == {
        (c, m) for c in ("flat", "rough_2cm") for m in METHODS
    }
    for r in rows:
        assert int(r["episodes"]) == 3
        assert 0.0 <= float(r["fall_rate"]) <= 1.0
        assert float(r["velocity_error_median"]) >= 0.0
    md = (run_dir / "robustness.md").read_text()
    assert report.CRITERION in md and "not run: no PPO policy" in md
    assert md.index("Criterion") < md.index("| condition | d vs a |")
    assert "- flat: (d) CPG + reflexes" in md
    assert "| rough_2cm | stumble | " in md  # the reflex ablation, 2 episodes a cell (--quick)
    ablated = json.loads((run_dir / "cells" / "flat__reflex_without_stumble.json").read_text())
    assert ablated["settings"]["policy"]["params"]["stumble_lift"] == 0.0
    assert (run_dir / "robustness.png").stat().st_size > 10_000
    assert (run_dir / "copy" / "fig.png").exists()
    cell = json.loads((run_dir / "cells" / "rough_2cm__reflex.json").read_text())
    # Rough-terrain episodes are spread over the evaluation terrains, 1.5 s each.
    assert cell["settings"]["terrains"] == [2001, 2002, 2003, 2004]
    assert all(0.0 < t <= 1.5 + 1e-9 for t in cell["episodes"]["episode_time"])


def test_resume_reuses_valid_stages_and_recomputes_a_damaged_one(run_dir):
    cell = run_dir / "cells" / "flat__thesis_ga.json"
    tuned = run_dir / "tuned" / "reflex.json"
    before = {p: p.stat().st_mtime_ns for p in (cell, tuned)}
    record = json.loads(cell.read_text())
    record["episodes"]["fell"] = record["episodes"]["fell"][:-1]
    cell.write_text(json.dumps(record))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main(["--out", str(run_dir), *TINY]) == 0
    stale = [w for w in caught if issubclass(w.category, StaleStageWarning)]
    assert len(stale) == 1 and "flat__thesis_ga.json" in str(stale[0].message)
    assert tuned.stat().st_mtime_ns == before[tuned]
    assert len(json.loads(cell.read_text())["episodes"]["fell"]) == 3


def test_same_seeds_same_numbers_on_one_thread(run_dir, tmp_path):
    """Determinism: the flat re-tuning and its cells, rerun alone on one Rust thread, give the
    fixture's numbers bit for bit (they do not depend on the other conditions)."""
    flat = [a for a in TINY if a != "rough_2cm"]
    assert main(["--out", str(tmp_path), *flat, "--threads", "1", "--ablation-episodes", "0"]) == 0
    for rel in ("tuned/cmaes_flat.json", "cells/flat__cmaes_retuned.json"):
        a = json.loads((run_dir / rel).read_text())
        b = json.loads((tmp_path / rel).read_text())
        key = "unit" if rel.startswith("tuned") else "episodes"
        assert a[key] == b[key], rel


def test_help_names_the_extra_and_shows_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "rl extra" in text and "(default: 40; --quick: 4)" in text


def test_bad_arguments_are_refused(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path), "--episodes", "0"])
    assert "--episodes = 0 is invalid" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path), "--duration", "nan"])
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path), "--episodes", "5", "--ablation-episodes", "6"])
    assert "at most --episodes = 5" in capsys.readouterr().err


def _cell(falls, speed, velocity=None):
    n = len(speed)
    return {
        "fell": [i < falls for i in range(n)],
        "episode_speed_error": list(speed),
        "episode_velocity_error": list(speed if velocity is None else velocity),
    }


def test_verdict_statistics():
    rng = np.random.default_rng(0)
    low, high = rng.uniform(0.02, 0.04, 20), rng.uniform(0.10, 0.14, 20)
    same = rng.uniform(0.05, 0.06, 20)
    assert report.compare(_cell(0, high), _cell(15, low))[0] == "better"  # falls first
    assert report.compare(_cell(2, low), _cell(3, high))[0] == "better"  # then tracking
    assert report.compare(_cell(2, high), _cell(3, low))[0] == "worse"
    assert report.compare(_cell(1, low, same), _cell(1, high, same[::-1]))[0] == "better"
    assert report.compare(_cell(1, low, high), _cell(1, high, low))[0] == "mixed"
    assert report.compare(_cell(1, same), _cell(1, same[::-1]))[0] == "as good"
    # Significant but below the minimum effect (0.01 m/s): no difference.
    tiny = np.full(20, 0.100) + rng.uniform(0, 1e-4, 20)
    assert report.compare(_cell(0, tiny), _cell(0, tiny + 0.005))[0] == "as good"
    assert report.compare(_cell(0, tiny), _cell(0, tiny + 0.02))[0] == "better"
    assert report.wilson(0, 20)[0] == 0.0 and 0.15 < report.wilson(0, 20)[1] < 0.17


def test_ablation_compares_the_same_episodes():
    from training.robustness.conditions import BY_NAME
    from training.robustness.run import eval_seeds, matching

    for name in ("rough_2cm", "push"):
        cond = BY_NAME[name]
        big = [s for g in eval_seeds(cond, 40) for s in g]
        small = [s for g in eval_seeds(cond, 20) for s in g]
        assert set(small) <= set(big) and len(set(big)) == 40
        assert matching(cond, {"seed": big}, 40, 20)["seed"] == small


def test_the_cmaes_start_is_the_stored_benchmark_optimum():
    # (b) is the best of the stored benchmark's three CMA-ES seeds at 0.3 m/s (thesis2d,
    # energy); regenerating the benchmark must carry its new optimum here.
    from pathlib import Path

    from training.robustness.conditions import CMAES_FLAT, VELOCITY

    path = Path(__file__).resolve().parents[1] / "docs/results/benchmark/benchmark.csv"
    rows = [
        r
        for r in csv.DictReader(path.open())
        if (r["method"], r["space"], r["fitness"]) == ("cmaes", "thesis2d", "energy")
        and float(r["velocity"]) == VELOCITY
    ]
    best = min(rows, key=lambda r: float(r["best_fitness"]))
    h_s, f = json.loads(best["best_params"])
    assert (CMAES_FLAT["step_height"], CMAES_FLAT["frequency"]) == (h_s, f)
    assert CMAES_FLAT["step_length"] == VELOCITY / f
