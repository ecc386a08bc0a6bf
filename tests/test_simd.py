"""The lock-step SIMD lanes against the scalar fallback, from Python.

``QUADGAIT_SIMD`` and ``QUADGAIT_LAYOUT`` are read when a batch, an ``evaluate`` call, a
``simulate`` call, an env step or a ``Simulator`` starts, so each backend and layout runs in
its own interpreter; the criterion is bit identity (lanes across environments and lanes
across one environment's legs run the scalar step's own code, see ``rust/src/physics/lanes``
and ``rust/src/physics/legs``). Running ``off`` here exercises the fallback that a CPU
without AVX2 takes.
"""

import json
import os
import subprocess
import sys

import pytest

import quadgait_env

_PROBE = r"""
import json, numpy as np, gymnasium as gym, quadgait_env
from quadgait_env.evaluation import evaluate
acts = np.random.default_rng(3).uniform(-1, 1, size=(9, 2))
fit, info = evaluate(acts, seed=5, normalized=True, virtual_aid=False, push_force=900.0,
                     push_duration=0.2, push_interval=(0.5, 1.5))
envs = gym.make_vec("QuadTrot-v0", num_envs=5, vectorization_mode="vector_entry_point")
obs, _ = envs.reset(seed=1)
trace = [obs.tobytes().hex()]
for a in np.random.default_rng(4).uniform(-1, 1, size=(35, 5, 2)):
    obs, r, term, trunc, _ = envs.step(a)
    trace.append(obs.tobytes().hex() + r.tobytes().hex())
cpg = gym.make_vec("QuadCPG-v0", num_envs=5, vectorization_mode="vector_entry_point",
                   push_force=900.0, push_duration=0.2, push_interval=(0.5, 1.5))
obs, _ = cpg.reset(seed=2)
for a in np.random.default_rng(6).uniform(-1, 1, size=(60, 5, cpg.single_action_space.shape[0])):
    obs, r, term, trunc, _ = cpg.step(a)
    trace.append(obs.tobytes().hex() + r.tobytes().hex())
# Groups of different windows, velocities, fitnesses, units and physics share the lanes.
groups = [
    dict(params=acts[:3], seed=7, normalized=True, decision_interval=0.2, episode_duration=0.6,
         target_velocity=0.3, fitness="energy"),
    dict(params=[[0.05, 1.2], [0.08, 0.9]], seed=[1, 2], decision_interval=0.5,
         episode_duration=1.0, target_velocity=0.1, virtual_aid=False, push_force=900.0,
         push_duration=0.2, push_interval=(0.2, 0.4)),
    dict(params=acts[3:8], seed=9, normalized=True, episode_duration=0.75, terrain="rough",
         terrain_rms=0.01, friction=0.6),
    dict(params=acts[:6], seed=4, normalized=True, episode_duration=0.5, friction_cone=True,
         randomize_trunk_mass=(0.8, 1.2), randomize_friction=(0.6, 0.9)),
]
together = quadgait_env.evaluate_groups(groups)
alone = [quadgait_env.evaluate(**g) for g in groups]
assert [f.tobytes() for f, _ in together] == [f.tobytes() for f, _ in alone]
assert [i for _, i in together] == [i for _, i in alone]
trace.append("".join(f.tobytes().hex() for f, _ in together))
# Environments stepped alone (their legs in lanes unless the layout says otherwise), with
# pushes, randomisation, terrain and the friction cone.
rough = dict(push_force=900.0, push_duration=0.2, push_interval=(0.3, 0.6), terrain="rough",
             terrain_rms=0.01, friction_cone=True, randomize_trunk_mass=(0.8, 1.2),
             randomize_friction=(0.6, 0.9))
for env_id, steps in (("QuadTrot-v0", 8), ("QuadCPG-v0", 60)):
    env = gym.make(env_id, **rough)
    obs, _ = env.reset(seed=3)
    for a in np.random.default_rng(8).uniform(-1, 1, size=(steps, env.action_space.shape[0])):
        obs, r, term, trunc, _ = env.step(a)
        trace.append(obs.tobytes().hex() + np.float64(r).tobytes().hex())
        if term or trunc:
            obs, _ = env.reset()
sim = quadgait_env.Simulator()
sim.push_force = (40.0, -30.0, 0.0)
sim.step(700)
trace.append(np.asarray(sim.q).tobytes().hex() + np.asarray(sim.v).tobytes().hex())
roll = quadgait_env.simulate("trot", duration=1.5, virtual_aid=True)
trace.append(np.asarray(roll.base_position).tobytes().hex())
for threads in (1, 2):
    f, _ = evaluate(acts[:3], seed=5, normalized=True, num_threads=threads)
    trace.append(f.tobytes().hex())
print(json.dumps({"backend": quadgait_env.simd_backend(), "fit": fit.tobytes().hex(),
                  "fell": [bool(i["fell"]) for i in info], "trace": trace}))
"""


def _run(backend: str, layout: str = "auto") -> dict:
    env = dict(os.environ, QUADGAIT_SIMD=backend, QUADGAIT_LAYOUT=layout)
    out = subprocess.run(
        [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


def test_every_backend_gives_the_scalar_bits():
    scalar = _run("off")
    assert scalar["backend"] == ["off", 1]
    assert 0 < sum(scalar["fell"]) < len(scalar["fell"]), "the probe needs falls and finishes"
    for backend, layout in (
        ("auto", "auto"),
        ("auto", "envs"),
        ("auto", "legs"),
        ("baseline", "auto"),
        ("baseline", "legs"),
    ):
        lanes = _run(backend, layout)
        assert lanes["backend"][0] != "off"
        assert lanes["backend"][1] == (1 if layout == "legs" else 4)
        assert lanes["fit"] == scalar["fit"], (backend, layout)
        assert lanes["trace"] == scalar["trace"], (backend, layout)


def test_an_unknown_backend_is_refused_by_name(monkeypatch):
    monkeypatch.setenv("QUADGAIT_SIMD", "sse9")
    with pytest.raises(ValueError, match="QUADGAIT_SIMD.*auto, off"):
        quadgait_env.simd_backend()
    with pytest.raises(ValueError, match="QUADGAIT_SIMD"):
        quadgait_env.evaluate([[0.0, 0.0]], normalized=True)


def test_an_unknown_layout_is_refused_by_name(monkeypatch):
    monkeypatch.setenv("QUADGAIT_LAYOUT", "trunk")
    with pytest.raises(ValueError, match="QUADGAIT_LAYOUT.*auto, envs, legs"):
        quadgait_env.simd_backend()
    with pytest.raises(ValueError, match="QUADGAIT_LAYOUT"):
        quadgait_env.Simulator()
