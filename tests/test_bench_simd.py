"""``benchmarks/bench_simd.py`` end to end on tiny sizes: one worker process per backend,
every figure measured, the JSON complete and its ratios formed from its own medians."""

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: The Ant-v5 figures need the ``bench`` extra (MuJoCo); without it they are reported as not
#: measured and the rest must still run.
HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None


def test_quick_bench_simd_runs_every_figure_under_each_backend(tmp_path):
    out = tmp_path / "simd.json"
    tiny = ["--populations", "4", "--episode-seconds", "0.25", "--sim-seconds", "1"]
    cmd = [sys.executable, str(ROOT / "benchmarks" / "bench_simd.py"), "--quick", *tiny]
    cmd += ["--repeats", "1", "--backends", "off,auto", "--out", str(out)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    result = json.loads(out.read_text())
    assert set(result["backends"]) == {"off", "auto"}
    names = {
        "evaluate n=4 threads=1",
        "evaluate n=4 threads=2",
        "QuadTrot-v0 (dt 0.25 s)",
        "QuadCPG-v0 (50 Hz)",
        "native make_vec N=16",
        "SyncVectorEnv N=16",
        "Simulator.step standing",
    } | ({"Ant-v5 (dt 0.05 s)", "MuJoCo mj_step standing, same URDF"} if HAS_MUJOCO else set())
    for backend in ("off", "auto"):
        b = result["backends"][backend]
        assert set(b["sim_seconds_per_wall_second"]) == names
        # 4 episodes of at most 0.25 s (a fall ends one early); 1 s of each env.
        assert 0 < b["sim_seconds_per_run"]["evaluate n=4 threads=1"] <= 1.0 + 1e-9
        assert b["sim_seconds_per_run"]["QuadTrot-v0 (dt 0.25 s)"] == 1.0
        for rate in b["sim_seconds_per_wall_second"].values():
            assert math.isfinite(rate) and rate > 0
        per_core = b["evaluate_sim_seconds_per_wall_second_per_core"]
        assert per_core["evaluate n=4 threads=2"] == (
            b["sim_seconds_per_wall_second"]["evaluate n=4 threads=2"] / 2
        )
    ratio = result["ratios"]["auto / off"]["QuadTrot-v0 (dt 0.25 s)"]
    rates = [result["backends"][b]["sim_seconds_per_wall_second"] for b in ("auto", "off")]
    assert ratio == rates[0]["QuadTrot-v0 (dt 0.25 s)"] / rates[1]["QuadTrot-v0 (dt 0.25 s)"]
    names = {result["backends"][b]["simd_backend"] for b in ("off", "auto")}
    assert len(result["verdicts"]) == 4 + 2 + (len(names) == 1)
    if HAS_MUJOCO:
        assert "QuadCPG-v0 / Ant-v5 >= 2.5x" in run.stdout
        assert "Simulator.step / MuJoCo >= 10x" in run.stdout
    else:
        assert "QuadCPG-v0 / Ant-v5: not measured (MuJoCo missing" in run.stdout


def test_bad_backend_is_refused():
    for bad in ("a b", "off@/no/such/tree"):
        cmd = [sys.executable, str(ROOT / "benchmarks" / "bench_simd.py"), "--backends", bad]
        run = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
        assert run.returncode == 2 and "--backends" in run.stderr
