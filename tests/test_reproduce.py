"""End-to-end check of the thesis reproduction (``training.reproduce_thesis``) on a tiny
budget: every output is written, from real GA runs, and an interrupted run resumes."""

import csv
import json

from training import reproduce_thesis as rt


def test_quick_reproduction_writes_everything_and_resumes(tmp_path, monkeypatch):
    monkeypatch.setattr(rt, "QUICK_VELOCITIES", (0.05, 0.3))
    args = ["--out", str(tmp_path), "--quick", "--generations", "2", "--no-progress"]
    assert rt.main(args) == 0
    for name in ("table_5_2", "table_6_1", "table_7_1"):
        rows = list(csv.DictReader((tmp_path / f"{name}.csv").read_text().splitlines()))
        assert [float(r["velocity"]) for r in rows] == [0.05, 0.3]
        for r in rows:
            f, h, size = float(r["step_frequency"]), float(r["step_height"]), float(r["step_size"])
            assert 0.8 <= f <= 2.5 and 0.03 <= h <= 0.1
            assert abs(size - float(r["velocity"]) / f) < 1e-9  # eq. 5.1
            assert 0.01 <= size <= 0.25  # eq. 5.2, offspring outside it are discarded
        assert (tmp_path / f"{name}.md").exists()
    validation = list(csv.DictReader((tmp_path / "no_aid_validation.csv").read_text().splitlines()))
    assert len(validation) == 6
    assert (tmp_path / "findings.md").read_text().startswith("# Findings")
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["episodes_requested"] == 3 * 2 * 2 * 20
    assert 0 < summary["episodes_simulated"] <= summary["episodes_requested"]
    assert len(summary["figures"]) == 6
    for fig in summary["figures"]:
        assert (tmp_path / fig).stat().st_size > 10_000

    # Interrupt: drop one finished cell; the rerun recomputes only that one, identically.
    cells = sorted((tmp_path / "cells").glob("*.json"))
    assert len(cells) == 6
    before = {p.name: json.loads(p.read_text()) for p in cells}
    untouched = {p.name: p.stat().st_mtime_ns for p in cells[1:]}
    cells[0].unlink()
    assert rt.main(args) == 0
    after = {p.name: json.loads(p.read_text()) for p in (tmp_path / "cells").glob("*.json")}
    assert {k: v["step_frequency"] for k, v in after.items()} == {
        k: v["step_frequency"] for k, v in before.items()
    }
    assert after[cells[0].name]["history"] == before[cells[0].name]["history"]
    for p in cells[1:]:
        assert p.stat().st_mtime_ns == untouched[p.name]


def test_settings_change_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(rt, "QUICK_VELOCITIES", (0.05,))
    base = ["--out", str(tmp_path), "--quick", "--no-progress"]
    assert rt.main([*base, "--generations", "2"]) == 0
    try:
        rt.main([*base, "--generations", "3"])
    except SystemExit as exc:
        assert exc.code == 2
    else:
        raise AssertionError("a run with other settings in the same folder was accepted")
