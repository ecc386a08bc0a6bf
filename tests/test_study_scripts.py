"""The MuJoCo sim-to-sim comparison and the hybrid-reference study run end to end on their
quick settings and write what their docs promise, with the criteria before the numbers."""

import csv

import pytest

from training import cpg_zmp


def test_sim_to_sim_quick_writes_its_table(tmp_path):
    pytest.importorskip("mujoco")
    from training import sim_to_sim

    sim_to_sim.main(["--out", str(tmp_path), "--quick"])
    md = (tmp_path / "sim_to_sim.md").read_text()
    assert md.index("Agreement criterion") < md.index("| foot | run |")
    rows = list(csv.DictReader((tmp_path / "sim_to_sim.csv").open()))
    # Box and point feet, the two thesis gaits each; both simulators walk the box-foot crawl.
    assert len(rows) == 4
    crawl = next(r for r in rows if r["foot"] == "box" and r["run"].startswith("crawl"))
    assert float(crawl["speed_quadgait"]) > 0.05 and float(crawl["speed_mujoco"]) > 0.05


def test_cpg_zmp_quick_tunes_both_references_and_states_its_verdicts(tmp_path):
    assert cpg_zmp.main(["--out", str(tmp_path), "--quick", "--no-progress"]) == 0
    md = (tmp_path / "cpg_zmp.md").read_text()
    assert md.index("## Criteria") < md.index("## Thesis GA") < md.index("Verdicts (ga)")
    assert md.index("Verdicts (ga)") < md.index("## CMA-ES") < md.index("Verdicts (cmaes)")
    rows = list(csv.DictReader((tmp_path / "cpg_zmp.csv").open()))
    assert len(rows) == 2 * 3 * 2 * 2  # speeds × tasks × references × methods
    assert {(r["reference"], r["method"]) for r in rows} == {
        (ref, m) for ref in ("cpg", "cpg_zmp") for m in ("ga", "cmaes")
    }
    tuned = [r for r in rows if r["method"] == "cmaes" and r["reference"] == "cpg_zmp"]
    assert all(0.0 <= float(r["zmp_gain"]) <= 2.0 for r in tuned)
    assert all(0.3 <= float(r["lipm_height"]) <= 0.8 for r in tuned)
    assert (tmp_path / "cpg_zmp_trajectories.png").stat().st_size > 10_000
    # Resuming reuses every cell: the same table, byte for byte.
    cpg_zmp.main(["--out", str(tmp_path), "--quick", "--no-progress"])
    assert (tmp_path / "cpg_zmp.md").read_text() == md
