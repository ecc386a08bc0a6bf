"""The ``QuadCPG-v0`` Gymnasium environment: closed-loop control of the thesis's Kuramoto CPG
at a control rate — per-leg frequency, stride and lift (and optionally a residual toe offset)
— tracking velocity and yaw-rate commands, on the Rust simulation core."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from quadgait_env import _core, spec
from quadgait_env.envs.native import NativeEnv, indent

#: The observation's blocks in order, ``[(name, size)]``, at the defaults (12 actions, no
#: privileged blocks); ``env.unwrapped.observation_layout`` gives an instance's.
OBSERVATION_LAYOUT: list[tuple[str, int]] = [
    (name, int(n)) for name, n in _core.quadcpg_check_config({})["observation_layout"]
]
#: Per-step ``info`` keys (besides ``diverged``) and the episode-summary keys.
STEP_INFO_KEYS = spec.QUADCPG_STEP_INFO_KEYS
SUMMARY_KEYS = spec.QUADCPG_SUMMARY_KEYS


def make_config(**kwargs: Any) -> dict[str, Any]:
    """The full configuration of the keywords (:func:`quadgait_env.spec.resolve_quadcpg`),
    validated by the Rust core: ``ValueError`` naming the keyword and its range."""
    return spec.resolve_quadcpg(kwargs)


def open_loop_action(
    frequency: float, step_length: float, step_height: float, **kwargs: Any
) -> np.ndarray:
    """The constant normalised action (float64: exact; the env reads actions as float64, the
    space's float32 would move 1.6 Hz by 6e-9 Hz) of an open-loop gait:
    every leg at ``frequency`` (Hz), ``step_length`` (stride B of eq. 5.1, m) and
    ``step_height`` (R_z of eq. 4.2, m), residual toe offsets 0, for an env made with the
    keywords ``kwargs``. ``ValueError`` names a value outside its configured range. E.g. the
    §4.2 trot: ``open_loop_action(1.6, 0.2, 0.05)``."""
    config = make_config(**kwargs)
    f0, df = config["base_frequency"], config["frequency_offset"]
    ranges = {
        "frequency": (f0 - df, f0 + df),
        "step_length": config["step_length"],
        "step_height": config["step_height"],
    }
    given = {"frequency": frequency, "step_length": step_length, "step_height": step_height}
    values = [
        spec._number(name, given[name], {"low": lo, "high": hi})
        for name, (lo, hi) in ranges.items()
    ]
    forwarded = spec.forward(kwargs, spec.QUADCPG_KEYWORDS, "QuadCPG-v0")
    a = _core.quadcpg_open_loop_action(forwarded, *values)
    return np.asarray(a, dtype=np.float64)


def privileged_space(config: dict[str, Any]) -> spaces.Box | None:
    """The space of ``info["privileged"]`` for ``config`` (``privileged_obs=True``), or None:
    unbounded (``±1e4`` as the observation's unbounded blocks) float64 of
    ``config["privileged_dim"]`` components."""
    n = config["privileged_dim"]
    return spaces.Box(-1e4, 1e4, (n,), np.float64) if n else None


def observation_table(config: dict[str, Any]) -> str:
    """The Markdown table of the observation blocks of ``config`` (index range, name, size)."""
    rows = ["| index | block | size |", "|---|---|---|"]
    i = 0
    for name, n in config["observation_layout"]:
        rows.append(f"| {i}–{i + n - 1} | {name} | {n} |" if n > 1 else f"| {i} | {name} | 1 |")
        i += n
    return "\n".join(rows)


class QuadCPGEnv(NativeEnv):
    r"""
    ## Description

    The 16-DoF, 100 kg quadruped of the thesis under closed-loop CPG control, in the manner of
    CPG-RL (Bellegarda & Ijspeert, 2022): at each control step (default 50 Hz) the policy sets,
    per leg, the oscillator frequency of the Kuramoto network (eq. 4.1, ``omega_i / 2pi``), the
    stride B (eq. 5.1: the leg's fore-aft amplitude targets ``duty · B / 2``) and the toe lift
    R_z (eq. 4.2) — both amplitudes move there through the CPG's critically damped amplitude
    dynamics, so the references never jump — and, with ``residual_toe > 0``, a toe offset per
    leg added to the CPG's target before the closed-form IK (eqs. 3.1–3.15). The PD servos
    track the references in full 3D dynamics with penalty contact (eqs. 3.16–3.19), for
    ``1 / (control_frequency · dt)`` physics steps per control step, all in Rust. The episode
    tracks a forward-velocity and a yaw-rate command drawn per reset, optionally on rough
    ground, slopes or steps, under pushes and per-reset randomisation (the keywords shared
    with ``QuadTrot-v0``). The virtual aid is off by default: the robot can fall.

    ## Action Space

    ``Box(-1, 1, (12,), float32)`` (24 with ``residual_toe > 0``), in blocks
    ``[frequency a_0..a_3 | step_length 4 | step_height 4 | residual toe (x, y, z) per leg 12]``,
    legs FL, FR, HL, HR. Each component maps linearly onto its range,
    ``x = low + (a + 1)/2 · (high − low)``, finite values outside [−1, 1] clipped: frequency
    onto ``base_frequency ± frequency_offset`` (so ``f_i = base + a_i · offset``, default
    0.2–2.2 Hz), step length onto ``step_length`` (default 0–0.4 m), step height onto
    ``step_height`` (0–0.1 m), the residual onto ``±residual_toe`` m (hip frame: x forward,
    y left, z up). NaN, inf or a wrong shape raise ``ValueError`` naming ``action`` before
    anything changes. :func:`open_loop_action` gives the constant action of an open-loop gait;
    the §4.2 trot (1.6 Hz, 0.2 m, 0.05 m) is ``[0.4]*4 + [0]*8`` at the defaults.

    ## Observation Space

    ``Box(low, high, (67,), float64)`` at the defaults (79 with the residual, +4 with
    ``privileged_observation``); :data:`OBSERVATION_LAYOUT` names the blocks. Only what a robot
    senses: the command (m/s, rad/s), trunk roll and pitch (Z-Y-X Euler angles, rad), trunk
    angular velocity (trunk frame, rad/s), joint angles (rad) and rates (rad/s) in
    ``quadgait_env.JOINT_NAMES`` order, sin and cos of the four oscillator phases, each leg's
    oscillator frequency (Hz), foot contact flags (0/1) and the previous action (clipped).
    ``privileged_observation=True`` appends the trunk's linear velocity (trunk frame, m/s) and
    its height above the ground under it (m); ``height_scan=True`` appends the trunk height
    minus the terrain height (m) at ``height_scan_nx × height_scan_ny`` points
    ``height_scan_spacing`` apart in the trunk's yaw frame (x along the heading, y left,
    centred on the trunk; point (i, j) is component ``j · nx + i``). With
    ``privileged_obs=True``, ``info["privileged"]`` (after every reset and step, never in the
    observation; :attr:`privileged_space`, :attr:`privileged_layout`) holds base velocity,
    height, per-foot vertical contact forces, the height scan and the model parameters the
    randomisation draws, for an asymmetric critic (``docs/quadcpg.md``). Rates, joints and
    velocities are clamped to ±10⁴. ``observation_noise`` adds Gaussian noise (their units) to
    the sensed blocks (roll/pitch to joint rates, the ``privileged_observation`` blocks and the
    height scan; never to ``info["privileged"]``), drawn per control step.

    OBSERVATION_TABLE

    ## Rewards

    ``reward = reward_tracking + reward_energy + reward_balance + reward_alive + reward_fall``
    exactly (weighted terms, summed in that order). Per control step of Δt s (the step's
    simulated time: 0.02 s, shorter only on a fall):

    - ``reward_tracking = w_t Δt · ½[exp(−(e_v/σ_v)²) + exp(−(e_ω/σ_ω)²)]``, in [0, w_t Δt]:
      ``e_v`` the forward velocity over the trailing ``tracking_window`` (default 1 s; the
      heading-projected displacement over the window's time) minus the command, ``e_ω`` the
      yaw rate over the window minus its command. The window averages out the trot's
      within-stride surge (over single 20 ms steps the §4.2 trot's velocity has a standard
      deviation of 0.33 m/s about its mean; over 1 s, 0.025 m/s);
    - ``reward_energy = −w_e Δt · min(E / (m g v_s Δt), 5)``: ``E = ∫ Σ_j |τ_j q̇_j| dt`` over
      the step (J), ``m g`` the robot's weight, ``v_s = max(|v_cmd|, 0.1 m/s)`` — the step's
      cost of transport at the commanded speed, capped at 5;
    - ``reward_balance = −w_b Δt · min(b, 4)``, ``b`` the step's mean of
      ``(φ² + θ²)/(0.1 rad)² + (ω_x² + ω_y²)/(1 rad/s)²`` (roll, pitch, trunk-frame rates);
    - ``reward_alive = w_a Δt``;
    - ``reward_fall``: 0, except on the step where the robot falls (or the simulation
      diverges) at control step k: ``N r_min − k r_max − fall_penalty``.

    Weights are per second, so returns do not depend on the control rate. Defaults:
    ``w_t = 1``, ``w_e = 0.1``, ``w_b = 0.2``, ``w_a = 0.1``, ``fall_penalty = 1``,
    ``σ_v = 0.1`` m/s, ``σ_ω = 0.2`` rad/s: for the §4.2 trot (aid off, commanded its own
    0.37 m/s; 5–20 s) the terms are, per second, tracking 0.97, energy −0.16 (cost of
    transport ≈ 1.6), balance −0.03, alive 0.1. Each step (``reward_fall`` aside) lies in
    ``[r_min, r_max]`` with ``r_min = −Δt (5 w_e + 4 w_b) = −0.026`` and
    ``r_max = Δt (w_t + w_a) = 0.022`` at the defaults (``env.unwrapped.config["r_min"]``).
    So a complete episode of N steps returns at least ``N r_min`` (−26 at the defaults), and
    one that falls at most ``N r_min − fall_penalty``: **a fall always scores worse than
    finishing**.

    Every step's ``info`` has the ``reward_*`` terms, ``x_position`` (m, world),
    ``x_velocity`` (m/s, the step's displacement projected on the trunk heading at its start,
    over its time), ``yaw_rate`` (rad/s, the step's mean), ``tracking_velocity`` and
    ``tracking_yaw_rate`` (over the window, as scored), ``command_velocity``,
    ``command_yaw_rate``, ``energy`` (J), ``fell``, ``diverged``, and the ZMP of the
    ground reaction at the step's end: ``zmp_x``, ``zmp_y``, ``zmp_z`` (on the support plane,
    world frame, m) and ``support_margin`` (its signed distance to the support polygon of the
    touching contact points, m, positive inside; NaN when nothing touches; ``docs/zmp.md``).

    ## Starting State

    The gait's standing pose (hips 0.5 m above the ground, feet flat), at rest, with uniform
    noise of ±``reset_noise`` rad on every joint; the CPG starts unlocked with zero amplitudes
    (they rise within ~1 s, eq. 4.2) under the zero action's modulation. The commands are
    drawn uniformly from ``command_velocity`` and ``command_yaw_rate``, or set by
    ``reset(options=...)`` (:meth:`reset`). With ``terrain_curriculum`` or
    ``command_curriculum`` the episode's level (:attr:`terrain_level`) rises by one after an
    episode that did not fall and walked at least 0.8 of the commanded distance, falls by one
    after one that walked less than half of it; the robot starts on its level's band of ground
    and the velocity range widens with the level (``docs/quadcpg.md``).

    ## Episode End

    - Termination: the robot falls (|roll| or |pitch| > ``fall_tilt`` rad, or the trunk
      centre less than ``fall_height`` m above the ground under it, checked after every
      physics step) or the simulation diverges (``info["diverged"]``).
    - Truncation: after ``episode_duration`` s (default 20 s: 1000 control steps).

    At the end ``info`` also has ``episode_mean_velocity`` (forward distance / time, m/s),
    ``episode_velocity_error`` (mean over control steps of ``|x_velocity − command|``, m/s;
    it includes the within-stride surge), ``episode_speed_error``
    (``|episode_mean_velocity − command_velocity|``, m/s), ``episode_yaw_rate_error`` (rad/s,
    as the velocity error), ``episode_cost_of_transport`` (``E / (m g d)``, d the forward
    distance; inf if d ≤ 0), ``episode_energy`` (J), ``episode_time`` (s), and
    ``episode_min_support_margin`` and ``episode_mean_support_margin`` (m, over the ZMP
    sampled every 10 ms of the episode).

    ## Arguments

    ```python
    import gymnasium as gym
    import quadgait_env  # registers QuadCPG-v0
    env = gym.make("QuadCPG-v0", command_velocity=(0.2, 0.4), terrain="rough")
    ```

    KEYWORD_TABLE

    ``render_mode`` (None, "rgb_array" or "human") and ``render_size`` ((480, 480) px) are
    the other keywords. The stability-checked keywords are refused as in ``QuadTrot-v0``.
    ``gym.make`` registers ``max_episode_steps = 1000`` (20 s at 50 Hz); with another
    ``episode_duration`` or ``control_frequency`` pass ``max_episode_steps`` too.

    ## Version History

    - v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 50}
    _title = "QuadCPG-v0"

    _make_config = staticmethod(make_config)

    @staticmethod
    def _make_core(kwargs: dict[str, Any]) -> Any:
        return _core.QuadCpgHandle(spec.forward(kwargs, spec.QUADCPG_KEYWORDS, "QuadCPG-v0"))

    def _build(self) -> None:
        c = self._config
        self.action_space = spaces.Box(-1.0, 1.0, (c["action_dim"],), np.float32)
        self.observation_space = spaces.Box(
            np.array(c["observation_low"]), np.array(c["observation_high"]), dtype=np.float64
        )
        self.observation_layout = [(name, int(n)) for name, n in c["observation_layout"]]
        self.privileged_layout = [(name, int(n)) for name, n in c["privileged_layout"]]
        self.privileged_space = privileged_space(c)
        self._set_interval(c["control_interval"])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Gymnasium's reset; ``options`` may set ``command_velocity`` (m/s, [0, 1]),
        ``command_yaw_rate`` (rad/s, [-1, 1]) — with the bits of an env made with that fixed
        command — and, with a curriculum, ``terrain_level`` (integer in [0, L - 1]) for this
        episode; other keys, values out of range and a level without a curriculum raise
        ``ValueError``."""
        obs = self._reset_core(seed, options)
        info = {"command_velocity": float(obs[0]), "command_yaw_rate": float(obs[1])}
        return obs, self._with_privileged(info)

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        return obs, reward, terminated, truncated, self._with_privileged(info)

    def _with_privileged(self, info: dict[str, Any]) -> dict[str, Any]:
        privileged = self._core.privileged()
        if privileged is not None:
            info["privileged"] = privileged
        return info

    @property
    def terrain_level(self) -> int:
        """The episode's curriculum level (0 without a curriculum)."""
        return int(self._core.level)


#: ``inspect.signature(QuadCPGEnv)`` (and ``help``) lists every keyword with its default.
QuadCPGEnv.__signature__ = spec.signature(spec.QUADCPG_KEYWORDS)  # type: ignore[attr-defined]
QuadCPGEnv.__doc__ = QuadCPGEnv.__doc__.replace(
    "    KEYWORD_TABLE", indent(spec.keyword_table(spec.QUADCPG_KEYWORDS))
).replace("    OBSERVATION_TABLE", indent(observation_table(spec.resolve_quadcpg({}))))
