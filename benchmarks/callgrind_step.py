"""Native instructions per physics step from Python, by callgrind: noise-free, unlike wall time.

``python benchmarks/callgrind_step.py [--trees DIR,DIR] [--out FILE.json]``

Each case runs in the real Python interpreter (``sys.executable``, not a shim) under
``valgrind --tool=callgrind`` twice, with a short and a long run; the difference of the two
runs' instructions executed in the native module and in libm, over the difference of their
physics steps, is the cost of one step, without interpreter start-up, imports and model
building. (The interpreter's own count differs by some 10⁷ instructions between two runs of
the same code, more than the steps between them cost, so it is kept apart as
``all_per_step``, not used.) The same difference of the executed double-precision arithmetic
instructions (``--dump-instr=yes``, each executed address's mnemonic from ``objdump -d``:
add, sub, mul, div, sqrt, min, max, FMA = 2, scalar or packed with its lane count;
``benchmarks/cost_model_tools.py``) in the same objects gives the counted flops per step.
Cases:

* ``standing off``, ``standing avx2``: ``Simulator.step(n)`` holding the standing pose
  (servos on, aid off), scalar (``QUADGAIT_SIMD=off``) and with the four legs in AVX2 lanes
  (``QUADGAIT_SIMD=avx2``, ``QUADGAIT_LAYOUT=auto``);
* ``quadtrot off``, ``quadtrot avx2``: one ``gym.make("QuadTrot-v0")`` stepped with the
  normalised action 0 (0.25 s decisions), the native part of its steps per physics step;
* ``evaluate off``: ``evaluate`` of 4 episodes of the default gait (normalised action 0,
  seed 1) on one thread under ``QUADGAIT_SIMD=off`` (scalar, one episode after another);
  per env-step, closed loop (CPG, IK, fitness) included;
* ``evaluate avx2``, ``evaluate baseline``: the same under ``QUADGAIT_SIMD=avx2`` (``auto``
  on an AVX2 CPU) and ``baseline``: the 4 episodes in one lane group of AVX2 or SSE2
  instructions (valgrind decodes AVX2, not AVX-512).

``--trees`` lists source trees whose ``quadgait_env`` is imported (``PYTHONPATH``), e.g. the
current one and another commit built side by side; ratios are against the first. Build them
with ``scripts/dev-build.sh`` (the ``ci`` profile): Valgrind 3.19 does not decode a VEX
``vmovq`` between high xmm registers that the release profile's fat LTO emits in the
leg-lane step, and stops that case with SIGILL.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cost_model_tools import disassemble, fp_kind, parse_callgrind  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

#: Short and long run of each case: physics steps (standing) or episode seconds (evaluate).
STAND_STEPS = (1000, 3000)
EPISODE_SECONDS = (0.5, 1.5)
ENVS = 4

STAND = """
import quadgait_env as qg
s = qg.Simulator()
s.reset()
s.step({n})
print(int(round(s.time / s.dt)))
"""

EVALUATE = """
import numpy as np
import quadgait_env as qg
_, infos = qg.evaluate(np.zeros(({envs}, 2)), seed=1, normalized=True, num_threads=1,
                       episode_duration={seconds})
print(int(round(sum(i["simulated_time"] for i in infos) / 1e-3)))
"""

QUADTROT = """
import gymnasium as gym
import numpy as np
import quadgait_env  # noqa: F401
env = gym.make("QuadTrot-v0")
env.reset(seed=1)
a = np.zeros(env.action_space.shape)
for _ in range({decisions}):
    env.step(a)
d = quadgait_env.spec.DEFAULTS
print({decisions} * int(round(d["decision_interval"] / d["dt"])))
"""
DECISIONS = (2, 6)


#: Objects whose floating-point arithmetic is counted: the native module and libm.
COUNTED = ("_core.", "libm.so")
_DISASSEMBLY: dict[str, dict] = {}


def flops(path: Path) -> dict[str, float]:
    """Executed instructions of a callgrind file in the counted objects (``"native
    instructions"``) and their FP arithmetic: flops (lanes × flops per lane) and instructions
    per kind (``"mul x4"``)."""
    selfc, _, _ = parse_callgrind(path)
    out: dict[str, float] = defaultdict(float)
    for (ob, _fn), costs in selfc.items():
        if not ob or not any(c in ob for c in COUNTED):
            continue
        if ob not in _DISASSEMBLY:
            _DISASSEMBLY[ob] = disassemble(Path(ob))
        insns = _DISASSEMBLY[ob]
        for addr, count in costs.items():
            out["native instructions"] += count
            kind = fp_kind(*insns[addr]) if addr in insns else None
            if kind:
                op, lanes, per = kind
                out[f"{op} x{lanes}"] += count
                out["flops"] += count * lanes * per
    return dict(out)


def instructions(tree: Path, code: str, simd: str) -> tuple[int, int, dict]:
    """Total instructions of one callgrind run of ``code``, the steps it printed and its
    counted FP arithmetic."""
    env = {**os.environ, "QUADGAIT_SIMD": simd, "PYTHONPATH": str(tree)}
    # Once natively first, so that both runs of a case find the tree's bytecode compiled: a
    # first import compiling it would inflate the short run alone and bias the difference.
    subprocess.run([sys.executable, "-c", code], env=env, cwd=tree, check=True, capture_output=True)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        run = subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                "--dump-instr=yes",
                f"--callgrind-out-file={out}",
                sys.executable,
                "-c",
                code,
            ],
            capture_output=True,
            text=True,
            env=env,
            cwd=tree,
        )
        if run.returncode != 0:
            raise RuntimeError(
                f"callgrind of {code!r} under QUADGAIT_SIMD={simd} in {tree} exited with "
                f"{run.returncode}:\n{run.stderr[-3000:]}"
            )
        total = re.search(r"^(?:summary|totals): (\d+)", out.read_text(), re.M)
        fp = flops(out)
    return int(total.group(1)), int(run.stdout.split()[-1]), fp


def per_step(tree: Path, case: str) -> dict:
    kind, simd = case.split()
    if kind == "standing":
        codes = [STAND.format(n=n) for n in STAND_STEPS]
    elif kind == "quadtrot":
        codes = [QUADTROT.format(decisions=n) for n in DECISIONS]
    else:
        codes = [EVALUATE.format(envs=ENVS, seconds=s) for s in EPISODE_SECONDS]
    runs = [instructions(tree, code, simd) for code in codes]
    (i0, s0, f0), (i1, s1, f1) = runs
    steps = s1 - s0
    return {
        "instructions": [i0, i1],
        "steps": [s0, s1],
        "per_step": (f1["native instructions"] - f0["native instructions"]) / steps,
        "all_per_step": (i1 - i0) / steps,
        "fp_per_step": {
            k: (f1.get(k, 0.0) - f0.get(k, 0.0)) / steps
            for k in sorted(f1)
            if k != "native instructions"
        },
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trees", default=str(ROOT), help="source trees, comma-separated")
    parser.add_argument("--out", help="write the results as JSON to this file")
    args = parser.parse_args(argv)
    trees = [Path(t).resolve() for t in args.trees.split(",") if t]
    for t in trees:
        if not (t / "quadgait_env").is_dir():
            parser.error(f"--trees: {t} holds no quadgait_env")
    cases = [
        "standing off",
        "standing avx2",
        "evaluate off",
        "evaluate avx2",
        "evaluate baseline",
        "quadtrot off",
        "quadtrot avx2",
    ]
    results = {str(t): {c: per_step(t, c) for c in cases} for t in trees}
    base = str(trees[0])
    for t, r in results.items():
        print(t)
        for c in cases:
            ratio = results[base][c]["per_step"] / r[c]["per_step"]
            fl = r[c]["fp_per_step"].get("flops", 0.0)
            print(
                f"  {c:<20} {r[c]['per_step']:10.0f} instructions per step ({ratio:.2f}x), "
                f"{fl:8.0f} flops"
            )
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
