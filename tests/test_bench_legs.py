"""``benchmarks/bench_legs.py`` end to end on tiny sizes: a worker per layout (``off`` runs
scalar, ``auto`` the legs in lanes), every figure measured, ratios from its own medians."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_quick_bench_legs_measures_both_layouts_and_their_peers(tmp_path):
    pytest.importorskip("mujoco")
    out = tmp_path / "legs.json"
    cmd = [sys.executable, str(ROOT / "benchmarks" / "bench_legs.py")]
    cmd += ["--repeats", "1", "--sim-seconds", "0.5", "--out", str(out)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    result = json.loads(out.read_text())
    assert result["backends"]["scalar"][0] == "off"
    assert result["backends"]["legs"][0] != "off"
    for kind in ("per_wall_second", "per_cpu_second"):
        for rates in result[kind].values():
            assert len(rates) == 5 and all(math.isfinite(r) and r > 0 for r in rates.values())
    wall = result["per_wall_second"]
    ratios = result["ratios_wall"]
    assert ratios["legs"]["QuadTrot-v0 / Ant-v5"] == pytest.approx(
        wall["legs"]["QuadTrot-v0"] / wall["legs"]["Ant-v5"]
    )
    assert set(ratios["legs / scalar"]) == {
        "Simulator.step standing",
        "QuadTrot-v0",
        "QuadCPG-v0",
    }
    assert result["overhead_legs"]["physics per 1 ms step"] > 0
