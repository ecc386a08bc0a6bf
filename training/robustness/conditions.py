"""The benchmark's task, its five ground/perturbation conditions (sized from the robot's
physics) and the gaits the open-loop methods start from.

Task: ``QuadCPG-v0`` trot at a commanded 0.3 m/s forward (yaw rate 0), aid off. 0.3 m/s is a
speed at which both reference gaits exist: the thesis GA's (Table 6.1) and the benchmark's
CMA-ES optimum (docs/results/benchmark, thesis2d space, energy fitness eq. 6.1).

Conditions (each a set of env keywords on top of the task; six, the issue's five plus a
strong push):

* ``flat`` — the thesis plane.
* ``rough_1cm``, ``rough_2cm`` — smooth random bumps of RMS height 0.01 and 0.02 m
  (correlation length 0.3 m). Sizing: the reference gaits lift the foot h_s = 0.03–0.04 m;
  a Gaussian field's bumps lie within ±2 RMS 95 % of the time, so at 0.01 m RMS (±0.02 m)
  the swing clears them, while at 0.02 m RMS (±0.04 m, a peak-to-trough range like the
  0.05 m step of ``terrain_step_height``) it does not, and the 0.22 m foot lands on slopes of
  up to ~0.04 / 0.3 rad within its length. The first is "rough but within the clearance",
  the second "beyond it".
* ``slope`` — a 0.1 rad (5.7°) incline rising along +x from x = 1 m: far below the friction
  angle (atan 0.8 = 0.67 rad), so it can be walked, but it asks m g sin θ ≈ 98 N of extra
  traction and tilts the trunk.
* ``push`` — horizontal pushes of 300 N for 0.1 s in a random direction every 2–4 s. The
  impulse 30 N·s changes the 100 kg robot's velocity by 0.3 m/s, as large as the commanded
  speed.
* ``push_strong`` — the same at 1800 N (Δv = 1.8 m/s): near the robot's tip-over threshold.
  A rigid point-mass estimate puts it at sqrt(2 g Δh) = 1.3 m/s (raising the 0.5 m high
  centre of mass over the 0.3 m lateral support half-width, Δh = 0.083 m); measured with the
  open-loop optimum (b), 20 episodes of 20 s: no fall up to Δv = 1.3 m/s, 4/20 at 1.6 m/s,
  18/20 at 2.0 m/s. 1.8 m/s lies where some but not all episodes fall, where a difference in
  fall rate can show. (The 0.3 m/s pushes and the rough and sloped ground topple no gait in
  that scan: the wide, low robot fails there by stalling, which the tracking error shows.)

Rough-terrain episodes are spread over several terrain seeds (the ground is fixed per env);
tuning and evaluation use disjoint seeds, so nothing is evaluated on the ground it was tuned
on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

#: Commanded forward velocity, m/s.
VELOCITY = 0.3
#: The task's keywords, the same for every method: command, aid off, 20 s episodes.
TASK: dict[str, Any] = {
    "command_velocity": VELOCITY,
    "command_yaw_rate": 0.0,
    "virtual_aid": False,
    "episode_duration": 20.0,
}
#: The action range of the open-loop and reflex methods: a frequency range holding eq. 5.2's
#: [0.8, 2.5] Hz (f_i = 1.65 ± 0.85 Hz), where the thesis and CMA-ES gaits live (PPO keeps
#: the keywords it was trained with).
GAIT_RANGE: dict[str, Any] = {"base_frequency": 1.65, "frequency_offset": 0.85}
#: The residual toe bound of the reflex controller, m (its vestibular offset at the 0.1 rad
#: slope, 0.6 m x 0.1 rad = 0.06 m at full levelling, is clipped to it).
REFLEX_RESIDUAL_TOE = 0.05


@dataclass(frozen=True)
class Condition:
    """A ground/perturbation setting: its name, env keywords, and the terrain seeds its
    evaluation and tuning episodes are spread over (None: the keywords need none)."""

    name: str
    kwargs: dict[str, Any]
    doc: str
    eval_terrains: tuple[int, ...] | None = None
    tune_terrains: tuple[int, ...] | None = None


CONDITIONS: tuple[Condition, ...] = (
    Condition("flat", {"terrain": "flat"}, "the thesis plane"),
    Condition(
        "rough_1cm",
        {"terrain": "rough", "terrain_rms": 0.01, "terrain_correlation": 0.3},
        "bumps RMS 0.01 m, correlation 0.3 m",
        (1001, 1002, 1003, 1004),
        (1, 2),
    ),
    Condition(
        "rough_2cm",
        {"terrain": "rough", "terrain_rms": 0.02, "terrain_correlation": 0.3},
        "bumps RMS 0.02 m, correlation 0.3 m",
        (2001, 2002, 2003, 2004),
        (11, 12),
    ),
    Condition(
        "slope",
        {"terrain": "slope", "terrain_angle": 0.1, "terrain_start": 1.0},
        "0.1 rad incline from x = 1 m",
    ),
    Condition(
        "push",
        {"push_force": 300.0, "push_duration": 0.1, "push_interval": (2.0, 4.0)},
        "300 N x 0.1 s pushes, random direction, every 2-4 s",
    ),
    Condition(
        "push_strong",
        {"push_force": 1800.0, "push_duration": 0.1, "push_interval": (2.0, 4.0)},
        "1800 N x 0.1 s pushes (Δv 1.8 m/s), random direction, every 2-4 s",
    ),
)
BY_NAME: dict[str, Condition] = {c.name: c for c in CONDITIONS}

#: Model randomisation of the reflex controller's tuning episodes (per reset): trunk mass
#: ±10 %, friction −30 % to 0 (0.8 is the stability bound of the viscous friction at the
#: default friction_epsilon and dt), servo gain ±20 %, contact stiffness ±25 %.
RANDOMISATION: dict[str, Any] = {
    "randomize_trunk_mass": (0.9, 1.1),
    "randomize_friction": (0.7, 1.0),
    "randomize_servo_gain": (0.8, 1.2),
    "randomize_contact_stiffness": (0.75, 1.25),
}

#: (a) The thesis GA gait at 0.3 m/s, energy fitness (Table 6.1, docs/results/thesis/
#: table_6_1.md "thesis" columns): f = 2.5 Hz, h_s = 0.03 m; stride B = v / f (eq. 5.1).
#: The thesis tuned it with the §5.4.1 walking aid on; here it walks without.
THESIS_GA = {"frequency": 2.5, "step_height": 0.03, "step_length": VELOCITY / 2.5}
#: (b) The benchmark's CMA-ES optimum at 0.3 m/s on flat ground (docs/results/benchmark/
#: benchmark.csv: cmaes, thesis2d, energy, seed 1, the best of the three seeds, fitness 694.4
#: J/m): best_params = (h_s, f) = (0.039945355447702696 m, 2.499829813975076 Hz), B = v / f.
#: Tuned in QuadTrot-v0 (7.5 s episodes, walking aid on, as the thesis); here aid off.
CMAES_FLAT = {
    "frequency": 2.499829813975076,
    "step_height": 0.039945355447702696,
    "step_length": VELOCITY / 2.499829813975076,
}


def episode_groups(condition: Condition, n: int, tuning: bool) -> list[tuple[dict, int]]:
    """The envs an ``n``-episode set of ``condition`` runs in: ``[(env keywords, episodes)]``,
    the episodes split as evenly as possible over the condition's terrain seeds."""
    terrains = condition.tune_terrains if tuning else condition.eval_terrains
    if not terrains:
        return [(dict(condition.kwargs), n)]
    k = len(terrains)
    sizes = [n // k + (1 if i < n % k else 0) for i in range(k)]
    return [
        ({**condition.kwargs, "terrain_seed": float(t)}, size)
        for t, size in zip(terrains, sizes, strict=True)
        if size > 0
    ]
