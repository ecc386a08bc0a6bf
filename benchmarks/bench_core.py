"""Simulation-core throughput from Python, on one core, with peers measured in the same run.

``python benchmarks/bench_core.py [--repeats 5] [--json FILE]``

Figures (medians over repeats):

* physics steps per second while standing (servos holding, aid off) — ``Simulator.step``;
* steps per second of the closed-loop trot (CPG + IK + servos + physics; contacts make and
  break) — ``quadgait_env.simulate``;
* forward dynamics (ABA) µs per call through Python — beside Pinocchio's ``pin.aba`` through
  its Python bindings on the same states (both pay one binding call);
* MuJoCo stepping the same robot (our URDF loaded by MuJoCo, with a free joint, a floor and
  position servos of the same gains) at the same 1 ms step, ``mj_step`` looped in C.

Pure-Rust figures without any Python are in ``cargo bench --bench step``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

import quadgait_env as qg


def timed(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def bench_standing(repeats: int, steps: int) -> float:
    sim = qg.Simulator()

    def run():
        sim.reset()
        sim.step(steps)

    return steps / statistics.median(timed(run, repeats))


def bench_trot(repeats: int, duration: float) -> float:
    qg.simulate("trot", duration=duration)
    steps = int(round(duration / 1e-3))
    wall = statistics.median(timed(lambda: qg.simulate("trot", duration=duration), repeats))
    return steps / wall


def random_states(n: int, rng: np.random.Generator):
    states = []
    for _ in range(n):
        q = np.zeros(23)
        q[:3] = rng.uniform(-1, 1, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = rng.uniform(-1, 1, 16)
        v = rng.uniform(-2, 2, 22)
        tau = np.concatenate([np.zeros(6), rng.uniform(-50, 50, 16)])
        states.append((q, v, tau))
    return states


def bench_aba(repeats: int, calls: int) -> dict[str, float]:
    import pinocchio as pin

    states = random_states(calls, np.random.default_rng(0))
    model = pin.buildModelFromXML(qg.robot_urdf(), pin.JointModelFreeFlyer())
    data = model.createData()

    def ours():
        for q, v, tau in states:
            qg.forward_dynamics(q, v, tau)

    def theirs():
        for q, v, tau in states:
            pin.aba(model, data, q, v, tau)

    return {
        "quadgait_aba_us_per_call_python": 1e6 * statistics.median(timed(ours, repeats)) / calls,
        "pinocchio_aba_us_per_call_python": 1e6 * statistics.median(timed(theirs, repeats)) / calls,
    }


def mujoco_model():
    """Our URDF in MuJoCo: free-floating trunk, a floor, position servos of our gains; MuJoCo's
    default soft contacts on the link boxes (a different contact model from ours)."""
    import mujoco

    spec = mujoco.MjSpec.from_string(qg.robot_urdf())
    spec.option.timestep = 1e-3
    trunk = spec.worldbody.first_body()
    trunk.add_freejoint()
    trunk.pos = [0, 0, 0.5]
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[10, 10, 0.1])
    for leg in qg.LEG_NAMES:
        # MuJoCo refuses moving bodies without mass; our hip links (between hip1 and hip2)
        # are massless, so they get a negligible 1 mg here.
        hip = spec.body(f"{leg}_hip")
        hip.mass = 1e-6
        hip.inertia = [1e-9, 1e-9, 1e-9]
        hip.explicitinertial = True
    sim = qg.Simulator()
    for name in qg.JOINT_NAMES:
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gainprm[0] = 2000.0
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm[:3] = [0.0, -2000.0, -20.0]
        act.ctrlrange = [-3, 3]
        spec.joint(name).ref = 0.0
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[7:] = sim.joint_positions
    data.ctrl[:] = sim.joint_positions
    return mujoco, model, data


def mujoco_standing(steps: int):
    """A timed run of ``steps`` MuJoCo steps (1 ms) from the standing pose on the same URDF,
    reset before each run: a callable returning its wall seconds."""
    mujoco, model, data = mujoco_model()
    start = data.qpos.copy()

    def run() -> float:
        data.qpos[:] = start
        data.qvel[:] = 0
        t = time.perf_counter()
        mujoco.mj_step(model, data, nstep=steps)
        return time.perf_counter() - t

    return run


def bench_mujoco(repeats: int, steps: int) -> float:
    run = mujoco_standing(steps)
    return steps / statistics.median(run() for _ in range(repeats))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json")
    args = parser.parse_args()
    os.environ.setdefault("RAYON_NUM_THREADS", "1")
    results = {
        "machine": platform.processor() or platform.machine(),
        "load_average": os.getloadavg(),
        "standing_steps_per_s": bench_standing(args.repeats, 20_000),
        "trot_closed_loop_steps_per_s": bench_trot(args.repeats, 20.0),
    }
    results.update(bench_aba(args.repeats, 20_000))
    try:
        results["mujoco_same_robot_steps_per_s"] = bench_mujoco(args.repeats, 20_000)
    except Exception as exc:  # noqa: BLE001 - the peer is optional; say why it is missing
        results["mujoco_same_robot_steps_per_s"] = f"not measured: {exc}"
    dt = 1e-3
    for key in ("standing_steps_per_s", "trot_closed_loop_steps_per_s"):
        results[key.replace("steps_per_s", "sim_s_per_wall_s")] = results[key] * dt
    for key, value in results.items():
        print(f"{key:40s} {value:.4g}" if isinstance(value, float) else f"{key:40s} {value}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
