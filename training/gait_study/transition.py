"""Part 3: a gait transition tuned by evolution (the thesis's future work a).

The commanded speed ramps from ``v0`` to ``v1`` (held ``hold0`` s, ramped linearly over
``ramp`` s, held ``hold1`` s) while the closed loop (``quadgait_env._core.simulate_batch``:
CPG → IK → servos → dynamics, aid off, §4.5 start-up hold on) switches from the crawl to the
trot. The CPG parameters follow per-gait schedules P_g(v) — the CMA-ES optima of part 2
interpolated linearly in speed (held constant beyond a gait's feasible speeds) — sent as
parameter changes every ``CHANGE_INTERVAL`` s. A switch at time t_s of duration d moves the
phase offsets (connection matrix, eq. 4.1) from the crawl's to the trot's over d (Rust,
``switch_duration``/``switch_shape``) and blends the parameters P_walk → P_trot over the same
window with the same weight; an optional ``switch_phase`` delays the offset change (not the
parameter blend) until FL's phase passes it (< one cycle).

Evolved (CMA-ES, 6 variables): switch speed v_s (t_s from the ramp), switch duration
d ∈ [0, 3] s, shape (linear/smoothstep), switch phase ∈ [0, 2π), and a cadence scale per
gait s_g ∈ [0.8, 1.25] (frequency × s_g, step size / s_g: same kinematic speed).
Objective J = ½ (e / e_ref + θ / θ_ref): e the actuator energy per metre over the run (J/m),
θ = sqrt(RMS roll² + RMS pitch²) (rad), refs from the thesis-style abrupt switch at 4 s
(seed 0). Infeasible (fell, diverged, distance off the commanded ∫v dt by > 10 %, or mean
speed of the final hold off v1 by > 10 %): J = 10 + violation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadgait_env.cmaes import CMAES
from training.gait_study.common import Backend
from training.gait_study.energetics import PARAMS

CHANGE_INTERVAL = 0.05
#: Relative tolerance on the run's distance (against ∫ v dt) and on the mean speed of the final
#: hold (against v1): the ramp's counterpart of part 2's 10 % speed criterion.
SPEED_TOLERANCE = 0.1
#: Decision variables: name, low, high (CMA-ES works in [-1, 1] mapped linearly to these).
VARIABLES = (
    ("switch_speed", 0.0, 1.0),  # fraction of (v0, v1); mapped to m/s in Ramp.decode
    ("switch_duration", 0.0, 3.0),
    ("shape", -1.0, 1.0),
    ("switch_phase", 0.0, 2 * math.pi - 1e-9),
    ("cadence_walk", 0.8, 1.25),
    ("cadence_trot", 0.8, 1.25),
)
#: CPG ranges the blended parameters are clipped to (``CpgParams::validate``).
CPG_LIMITS = {
    "step_height": (0.0, 0.2),
    "step_frequency": (0.05, 5.0),
    "step_size": (0.0, 0.5),
    "duty_factor": (0.3, 0.9),
    "stance_height": (0.3, 0.56),
}


@dataclass(frozen=True)
class Ramp:
    """The speed ramp and the per-gait schedules (``schedules[gait]`` = (speeds, params))."""

    v0: float
    v1: float
    hold0: float
    ramp: float
    hold1: float
    schedules: dict[str, tuple[list[float], list[list[float]]]]

    @property
    def duration(self) -> float:
        """Scenario length, s."""
        return self.hold0 + self.ramp + self.hold1

    def speed(self, t: np.ndarray | float) -> np.ndarray:
        """Commanded speed at time ``t``, m/s."""
        s = np.clip((np.asarray(t) - self.hold0) / self.ramp, 0.0, 1.0)
        return self.v0 + s * (self.v1 - self.v0)

    def commanded_distance(self) -> float:
        """∫ v dt over the scenario, m."""
        return self.v0 * self.hold0 + 0.5 * (self.v0 + self.v1) * self.ramp + self.v1 * self.hold1

    def time_at(self, v: float) -> float:
        """When the ramp commands ``v`` (in [v0, v1]), s."""
        return self.hold0 + (v - self.v0) / (self.v1 - self.v0) * self.ramp

    def params(self, gait: str, v: float, cadence: float) -> np.ndarray:
        """P_gait(v) with the cadence scale applied (frequency × c, step size / c)."""
        speeds, table = self.schedules[gait]
        p = np.array([np.interp(v, speeds, [row[j] for row in table]) for j in range(len(PARAMS))])
        p[PARAMS.index("step_frequency")] *= cadence
        p[PARAMS.index("step_size")] /= cadence
        return p

    def scenario(self, z: dict[str, Any], seed: int, record_interval: float) -> dict[str, Any]:
        """The ``simulate_batch`` scenario of decoded variables ``z`` (see :meth:`decode`)."""
        t_s, d = z["switch_time"], z["switch_duration"]
        smooth = z["shape"] == "smooth"

        def blended(t: float) -> dict[str, float]:
            v = float(self.speed(t))
            s = 1.0 if (d == 0 and t >= t_s) else (np.clip((t - t_s) / d, 0, 1) if d else 0.0)
            w = s * s * (3 - 2 * s) if smooth else s
            p = (1 - w) * self.params("walk", v, z["cadence_walk"]) + w * self.params(
                "trot", v, z["cadence_trot"]
            )
            return {
                name: float(np.clip(x, *CPG_LIMITS[name]))
                for name, x in zip(PARAMS, p, strict=True)
            }

        times = np.arange(CHANGE_INTERVAL, self.duration - 1e-9, CHANGE_INTERVAL)
        grid = sorted(set(np.round(times, 9).tolist()) | {round(t_s, 9)} - {0.0})
        scenario: dict[str, Any] = {
            "gait": "walk",
            **blended(0.0),
            "duration": self.duration,
            "virtual_aid": False,
            "switch_to": "trot",
            "switch_time": float(t_s),
            "switch_duration": float(d),
            "switch_shape": z["shape"],
            "switch_phase": z["switch_phase"],
            "changes": [(float(t), blended(float(t))) for t in grid if t < self.duration],
            "seed": int(seed),
            "hold_until_locked": True,
            "record_interval": record_interval,
        }
        return scenario

    def decode(self, a: np.ndarray) -> dict[str, Any]:
        """Decision vector in [-1, 1]^6 → switch time, duration, shape, phase, cadences."""
        x = {
            name: lo + 0.5 * (float(np.clip(ai, -1, 1)) + 1) * (hi - lo)
            for (name, lo, hi), ai in zip(VARIABLES, a, strict=True)
        }
        # Keep the switch inside the ramp, 5 % from either end.
        v_s = self.v0 + (0.05 + 0.9 * x["switch_speed"]) * (self.v1 - self.v0)
        return {
            "switch_speed": v_s,
            "switch_time": self.time_at(v_s),
            "switch_duration": round(x["switch_duration"], 3),
            "shape": "smooth" if x["shape"] > 0 else "linear",
            "switch_phase": x["switch_phase"],
            "cadence_walk": x["cadence_walk"],
            "cadence_trot": x["cadence_trot"],
        }

    def abrupt(self, switch_time: float) -> dict[str, Any]:
        """The thesis-style switch: connection matrix and parameters replaced at once."""
        v_s = float(self.speed(switch_time))
        return {
            "switch_speed": v_s,
            "switch_time": switch_time,
            "switch_duration": 0.0,
            "shape": "linear",
            "switch_phase": None,
            "cadence_walk": 1.0,
            "cadence_trot": 1.0,
        }


#: The transition window around a switch starting at t_s of duration d: [t_s − 1, t_s + d + 3] s.
WINDOW = (1.0, 3.0)


def measures(s: dict[str, Any], ramp: Ramp, switch_duration: float) -> dict[str, Any]:
    """Energy per metre, RMS tilt over the run and over the transition window (from the
    samples), peak tilt, distance error and feasibility of one summary."""
    tilt = math.hypot(s["rms_roll"], s["rms_pitch"])
    t = np.asarray(s["time"])
    window_tilt = math.nan
    if s["switch_start"] is not None and len(t):
        t0, t1 = s["switch_start"] - WINDOW[0], s["switch_start"] + switch_duration + WINDOW[1]
        k = (t >= t0) & (t <= t1)
        if np.any(k):
            sq = np.square(s["roll"])[k] + np.square(s["pitch"])[k]
            window_tilt = float(np.sqrt(np.mean(sq)))
    peak = max(
        (max(abs(r), abs(p)) for r, p in zip(s["roll"], s["pitch"], strict=True)), default=0.0
    )
    target = ramp.commanded_distance()
    dist_err = abs(s["distance"] - target) / target
    # Mean speed over the final hold, from the sample at its start to the final position.
    hold_start = ramp.hold0 + ramp.ramp
    k = int(np.searchsorted(t, hold_start - 1e-9)) if len(t) else 0
    if k < len(t) and s["simulated_time"] > t[k]:
        v_end = (s["final_x"] - s["x"][k]) / (s["simulated_time"] - t[k])
    else:
        v_end = math.nan
    end_err = abs(v_end - ramp.v1) / ramp.v1 if math.isfinite(v_end) else math.inf
    fell = bool(s["fell"] or s["diverged"])
    return {
        "energy_per_metre": s["energy_per_metre"],
        "tilt": tilt,
        "window_tilt": window_tilt,
        "peak_tilt": peak,
        "distance": s["distance"],
        "distance_error": dist_err,
        "final_speed": v_end,
        "final_speed_error": end_err,
        "fell": fell,
        "feasible": (not fell) and dist_err <= SPEED_TOLERANCE and end_err <= SPEED_TOLERANCE,
        "switch_start": s["switch_start"],
    }


def objective(m: dict[str, Any], ref: dict[str, Any]) -> float:
    """J of one run's measures against the reference run's."""
    if not m["feasible"]:
        excess = max(0.0, m["distance_error"] - SPEED_TOLERANCE)
        excess += min(10.0, max(0.0, m["final_speed_error"] - SPEED_TOLERANCE))
        return 10.0 + excess + (1.0 if m["fell"] else 0.0)
    return 0.5 * (m["energy_per_metre"] / ref["energy_per_metre"] + m["tilt"] / ref["tilt"])


def evolve(
    ramp: Ramp, ref: dict[str, Any], backend: Backend, *, seed: int, popsize: int, gens: int
) -> dict[str, Any]:
    """One CMA-ES run over the 6 transition variables (episode seed 0); the best point."""
    es = CMAES(len(VARIABLES), seed=seed, popsize=popsize)
    best: dict[str, Any] | None = None
    history = []
    for _ in range(gens):
        a = es.ask()
        zs = [ramp.decode(x) for x in a]
        sums = backend.simulate([ramp.scenario(z, 0, 0.1) for z in zs])
        ms = [measures(s, ramp, z["switch_duration"]) for s, z in zip(sums, zs, strict=True)]
        j = np.array([objective(m, ref) for m in ms])
        es.tell(j)
        history.append(float(j.min()))
        k = int(np.argmin(j))
        if best is None or j[k] < best["objective"]:
            best = {"objective": float(j[k]), "action": a[k].tolist(), "variables": zs[k]}
    assert best is not None
    return {
        "seed": seed,
        "best": best,
        "best_per_generation": history,
        "evaluations": es.evaluations,
    }
