"""The CPG with reflexes: the thesis's own future work (§8: "reflexes" for rough terrain), after
Kimura's Tekken (Fukuoka, Kimura & Cohen 2003, Int. J. Robotics Research 22(3–4)), as a
vectorised NumPy policy over ``QuadCPG-v0`` observations.

The policy keeps the thesis's open-loop trot — one step frequency ``f`` (Hz), stride ``B``
(m, eq. 5.1: ``v = B f``) and step height ``h_s`` (m, eq. 4.2) for every leg — and adds, at the
control rate, the feedback of five reflexes. Each reads only what a real robot senses (no
privileged block): ``roll_pitch`` (rad, Z-Y-X Euler angles of the trunk: roll > 0 lowers the
right side, pitch > 0 lowers the nose), ``base_angular_velocity`` (rad/s, trunk frame; its x
and y components are the roll and pitch rates at a level trunk), ``cpg_phase_sin`` /
``cpg_phase_cos`` (the oscillator phases θ_i of eq. 4.1) and ``foot_contact`` (0/1).

With legs FL, FR, HL, HR, ``s_x = (+1, +1, −1, −1)`` (front/hind), ``s_y = (+1, −1, +1, −1)``
(left/right) and the hips at ``(s_x·0.6, s_y·0.3, 0)`` m in the trunk frame (Table 3.1), the
per-leg modulation is (gains in :data:`GAINS`, all ≥ 0 so that every reflex has the sign
stated here; 0 switches a reflex off):

1. **Vestibular (tilt → stance height)**, Kimura's vestibulospinal reflex: the toe target
   moves along the hip-frame z axis (up > 0) by ``Δz_i = k_roll·0.3·s_y·roll −
   k_pitch·0.6·s_x·pitch`` (m). That is ``k`` times the height error of leg i's hip corner, so
   the legs on the low side extend and those on the high side retract; ``k = 1`` levels a
   tilted trunk geometrically. Uses the residual toe offset (``residual_toe > 0``).
2. **Tilt/rate → step height**: every leg's step height grows by ``k_tilt·|(roll, pitch)| +
   k_rate·|(ω_x, ω_y)|`` (m): more clearance while the trunk is disturbed.
3. **Roll/roll rate → lateral foot placement**: every toe target moves by ``Δy = −(k_roll_y·roll
   + k_rate_y·ω_x)`` (m, hip frame): a trunk falling to its right (roll > 0) steps to the right,
   and the stance feet push it back to the left.
4. **Pitch/pitch rate → step length**: every leg's stride grows by ``k_pitch_B·pitch +
   k_rate_B·ω_y`` (m): a trunk pitching forward (pushed from behind) takes longer steps.
5. **Stumble correction** (Kimura's flexor reflex): a leg whose foot touches the ground in
   the middle of its swing (swing progress in :data:`STUMBLE_WINDOW`; swing is the phase
   ``θ mod 2π < 2π(1 − β)`` of the toe path, eq. 4.3, β the duty factor) sets its stumble
   trace ``s_i`` to 1; the trace decays as ``exp(−t/τ)`` (τ = :data:`STUMBLE_TIME`). While it
   is up, the leg's step height grows by ``k_stumble_h·s_i`` and, in swing, its toe is lifted
   by ``k_lift·s_i`` (m, residual z).

Outputs are mapped onto the normalised ``QuadCPG-v0`` action ``[frequency a | step_length |
step_height | residual toe (x, y, z) per leg]`` and clipped to [-1, 1]: the ranges clip each
modulation at the env's bounds (the residual at ±``residual_toe``).

The 13 tunable numbers — the base gait and the 10 gains — are :data:`PARAMETERS`; CMA-ES tunes
them in normalised units, :func:`from_unit` maps them to physical values.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Front (+1) / hind (−1) sign of each leg, order FL, FR, HL, HR.
SIDE_X = np.array([1.0, 1.0, -1.0, -1.0])
#: Left (+1) / right (−1) sign of each leg.
SIDE_Y = np.array([1.0, -1.0, 1.0, -1.0])
#: Hip position magnitudes in the trunk frame, m (Table 3.1; ``RobotParams::THESIS.hip_offset``).
HIP_X, HIP_Y = 0.6, 0.3
#: Swing progress interval in which a touchdown counts as a stumble: the toe path (eq. 4.3)
#: lifts the foot by ``h_s sin(π s)``, so between s = 0.2 and 0.8 the reference is at least
#: ``0.59 h_s`` above the stance height and a contact there is an obstacle, not lift-off lag
#: or the planned touchdown.
STUMBLE_WINDOW = (0.2, 0.8)
#: Decay time of the stumble trace, s: about one gait cycle at the 0.3 m/s trot (2.5 Hz →
#: 0.4 s), so the next swing of the leg still lifts higher.
STUMBLE_TIME = 0.5


@dataclass(frozen=True)
class Parameter:
    """One tunable number of the reflex controller: name, physical [low, high], unit, meaning."""

    name: str
    low: float
    high: float
    unit: str
    doc: str


#: Base gait (eq. 5.2's box for f and h_s; the stride box of eq. 5.2's step size) and the ten
#: reflex gains, in the order of the parameter vector.
PARAMETERS: tuple[Parameter, ...] = (
    Parameter("frequency", 0.8, 2.5, "Hz", "base step frequency f of every leg (eq. 5.2)"),
    Parameter("step_length", 0.01, 0.25, "m", "base stride B (eq. 5.1, v = B f)"),
    Parameter("step_height", 0.03, 0.1, "m", "base step height h_s (eq. 4.2)"),
    Parameter("roll_to_stance", 0.0, 1.5, "-", "vestibular: fraction of the roll height error"),
    Parameter("pitch_to_stance", 0.0, 1.5, "-", "vestibular: fraction of the pitch height error"),
    Parameter("tilt_to_step_height", 0.0, 0.3, "m/rad", "Δh_s per rad of |(roll, pitch)|"),
    Parameter("rate_to_step_height", 0.0, 0.03, "m/(rad/s)", "Δh_s per rad/s of |(ω_x, ω_y)|"),
    Parameter("roll_to_lateral", 0.0, 0.3, "m/rad", "toe −Δy per rad of roll"),
    Parameter("roll_rate_to_lateral", 0.0, 0.03, "m/(rad/s)", "toe −Δy per rad/s of ω_x"),
    Parameter("pitch_to_step_length", 0.0, 0.5, "m/rad", "ΔB per rad of pitch"),
    Parameter("pitch_rate_to_step_length", 0.0, 0.05, "m/(rad/s)", "ΔB per rad/s of ω_y"),
    Parameter("stumble_step_height", 0.0, 0.05, "m", "Δh_s of a leg at stumble trace 1"),
    Parameter("stumble_lift", 0.0, 0.05, "m", "toe lift in swing at stumble trace 1"),
)
NAMES: tuple[str, ...] = tuple(p.name for p in PARAMETERS)
#: The ten reflex gains (every parameter but the base gait).
GAIN_NAMES: tuple[str, ...] = NAMES[3:]
#: The five reflexes and their gains (for ablations: a reflex is off when its gains are 0).
REFLEXES: dict[str, tuple[str, ...]] = {
    "vestibular": ("roll_to_stance", "pitch_to_stance"),
    "step_height": ("tilt_to_step_height", "rate_to_step_height"),
    "lateral": ("roll_to_lateral", "roll_rate_to_lateral"),
    "stride": ("pitch_to_step_length", "pitch_rate_to_step_length"),
    "stumble": ("stumble_step_height", "stumble_lift"),
}
#: Observation blocks the policy reads.
OBSERVED_BLOCKS = (
    "roll_pitch",
    "base_angular_velocity",
    "cpg_phase_sin",
    "cpg_phase_cos",
    "foot_contact",
)


def from_unit(x: Any) -> dict[str, float]:
    """Physical parameters from a normalised vector (13,) in [-1, 1] (linear, ``-1 → low``)."""
    u = np.asarray(x, dtype=np.float64)
    if u.shape != (len(PARAMETERS),) or not np.all(np.isfinite(u)):
        raise ValueError(f"x must be {len(PARAMETERS)} finite numbers, got {x!r}")
    u = np.clip(u, -1.0, 1.0)
    pairs = zip(PARAMETERS, u, strict=True)
    return {p.name: p.low + (ui + 1.0) / 2.0 * (p.high - p.low) for p, ui in pairs}


def to_unit(params: Mapping[str, float]) -> np.ndarray:
    """The normalised vector (13,) of physical parameters (inverse of :func:`from_unit`)."""
    values = check_parameters(params)
    return np.array([2.0 * (values[p.name] - p.low) / (p.high - p.low) - 1.0 for p in PARAMETERS])


def check_parameters(params: Mapping[str, float]) -> dict[str, float]:
    """The parameters as floats, every name of :data:`PARAMETERS` present and in its range;
    ``ValueError`` naming the parameter, its value and the range otherwise."""
    unknown = set(params) - set(NAMES)
    if unknown:
        raise ValueError(f"unknown reflex parameters {sorted(unknown)}: expected {NAMES}")
    out: dict[str, float] = {}
    for p in PARAMETERS:
        if p.name not in params:
            raise ValueError(f"reflex parameter {p.name!r} is missing")
        v = params[p.name]
        ok = isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
        if not ok or not math.isfinite(float(v)) or not p.low <= float(v) <= p.high:
            raise ValueError(
                f"{p.name} = {v!r} is invalid: expected a number in [{p.low}, {p.high}] {p.unit}"
            )
        out[p.name] = float(v)
    return out


def open_loop(frequency: float, step_length: float, step_height: float) -> dict[str, float]:
    """The parameters of the bare open-loop gait (every gain 0)."""
    return check_parameters(
        {
            "frequency": frequency,
            "step_length": step_length,
            "step_height": step_height,
            **dict.fromkeys(GAIN_NAMES, 0.0),
        }
    )


@dataclass(frozen=True)
class ActionMap:
    """The physical ranges of the ``QuadCPG-v0`` action blocks (env keywords of the same names).

    ``base_frequency`` and ``frequency_offset`` (Hz): f_i = base + a_i · offset; ``step_length``
    and ``step_height`` (m): (low, high); ``residual_toe`` (m): the residual bound (> 0 here);
    ``control_frequency`` (Hz): the policy rate.
    """

    base_frequency: float
    frequency_offset: float
    step_length: tuple[float, float]
    step_height: tuple[float, float]
    residual_toe: float
    control_frequency: float

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> ActionMap:
        """The map of an env's validated configuration (``env.config``)."""

        def pair(v: Any) -> tuple[float, float]:
            return (float(v[0]), float(v[1])) if isinstance(v, (tuple, list)) else (v, v)

        amap = cls(
            float(config["base_frequency"]),
            float(config["frequency_offset"]),
            pair(config["step_length"]),
            pair(config["step_height"]),
            float(config["residual_toe"]),
            float(config["control_frequency"]),
        )
        if not amap.frequency_offset > 0:
            raise ValueError(
                f"frequency_offset = {amap.frequency_offset!r} is invalid for the reflex policy: "
                "expected > 0 Hz (the policy sets its step frequency through the frequency block)"
            )
        if not amap.residual_toe > 0:
            raise ValueError(
                f"residual_toe = {amap.residual_toe!r} is invalid for the reflex policy: "
                "expected > 0 m (the vestibular, lateral and lift reflexes act on the toe offset)"
            )
        return amap

    def normalise(self, f, length, height, toe) -> np.ndarray:
        """The (n, 24) normalised action of per-leg frequency (n, 4) Hz, stride (n, 4) m, step
        height (n, 4) m and toe offset (n, 4, 3) m, clipped to [-1, 1]."""

        def unit(x, lo_hi):
            lo, hi = lo_hi
            return 2.0 * (x - lo) / (hi - lo) - 1.0

        n = f.shape[0]
        blocks = (
            (f - self.base_frequency) / self.frequency_offset,
            unit(length, self.step_length),
            unit(height, self.step_height),
            toe.reshape(n, 12) / self.residual_toe,
        )
        return np.clip(np.concatenate(blocks, axis=1), -1.0, 1.0)


def _slices(layout: Sequence[tuple[str, int]]) -> dict[str, slice]:
    out, start = {}, 0
    for name, size in layout:
        out[name] = slice(start, start + int(size))
        start += int(size)
    missing = [b for b in OBSERVED_BLOCKS if b not in out]
    if missing:
        raise ValueError(f"observation layout lacks the blocks {missing} the reflexes read")
    return out


class ReflexPolicy:
    """The CPG-with-reflexes policy for a batch of ``num_envs`` QuadCPG-v0 envs (stateful: the
    stumble traces).

    Parameters
    ----------
    params : mapping, or a sequence of ``num_envs`` mappings
        Physical base gait and gains, the names of :data:`PARAMETERS` (see
        :func:`from_unit`): one set for every env, or one per env (a population).
    action_map : ActionMap
        The env's action ranges (``ActionMap.from_config(env.config)``).
    layout : sequence of (name, size)
        The observation layout (``quadgait_env.envs.quadcpg.OBSERVATION_LAYOUT``).
    num_envs : int
        Batch size (rows of every observation).
    duty_factor : float
        β of the gait's toe path (0.5 for the trot), in (0, 1).
    command_speed : float, optional
        The commanded speed (m/s) the base gait was tuned at. When given, each env's base
        stride follows its episode's command (the observation's ``command`` block): ``B ·
        v_cmd / command_speed``, eq. 5.1 at the tuned frequency, so that the gait tuned at
        one speed walks at every commanded one; None (default): the stride as tuned.
    """

    def __init__(
        self,
        params: Mapping[str, float] | Sequence[Mapping[str, float]],
        action_map: ActionMap,
        layout: Sequence[tuple[str, int]],
        num_envs: int,
        duty_factor: float = 0.5,
        command_speed: float | None = None,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise ValueError(f"num_envs = {num_envs!r} is invalid: expected an integer >= 1")
        if num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r} is invalid: expected an integer >= 1")
        rows = [params] if isinstance(params, Mapping) else list(params)
        if len(rows) not in (1, num_envs):
            raise ValueError(f"params has {len(rows)} entries: expected 1 or num_envs = {num_envs}")
        checked = [check_parameters(r) for r in rows]
        #: Parameters per env, arrays (n, 1) (broadcast over the legs).
        self.params = {
            k: np.array([[c[k]] for c in checked]) * np.ones((num_envs, 1)) for k in NAMES
        }
        self.action_map = action_map
        self._slices = _slices(layout)
        self.obs_dim = sum(int(s) for _, s in layout)
        if not 0.0 < duty_factor < 1.0:
            raise ValueError(f"duty_factor = {duty_factor!r} is invalid: expected in (0, 1)")
        self.num_envs = int(num_envs)
        self.swing = 2.0 * math.pi * (1.0 - duty_factor)
        self.decay = math.exp(-1.0 / (action_map.control_frequency * STUMBLE_TIME))
        self.stumble = np.zeros((self.num_envs, 4))
        if command_speed is not None and not (
            isinstance(command_speed, (int, float)) and 0.0 < command_speed <= 1.0
        ):
            raise ValueError(
                f"command_speed = {command_speed!r} is invalid: expected a speed in (0, 1] m/s"
            )
        self.command_speed = command_speed

    def reset(self, mask: Any = None) -> None:
        """Clears the stumble traces of the envs in ``mask`` (bool (n,); all if None): call it
        for every env whose observation starts a new episode."""
        if mask is None:
            self.stumble[:] = 0.0
        else:
            self.stumble[np.asarray(mask, dtype=bool)] = 0.0

    def _check(self, obs: Any) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float64)
        if o.shape != (self.num_envs, self.obs_dim):
            raise ValueError(
                f"observations must have shape {(self.num_envs, self.obs_dim)}, got {o.shape}"
            )
        if not np.all(np.isfinite(o)):
            raise ValueError("observations contain NaN or inf: the reflex policy refuses them")
        return o

    def modulation(self, obs: Any) -> dict[str, np.ndarray]:
        """The physical per-leg commands for observations (n, obs_dim), advancing the stumble
        traces by one control step: ``frequency`` (n, 4) Hz, ``step_length`` (n, 4) m,
        ``step_height`` (n, 4) m, ``toe`` (n, 4, 3) m (hip frame x, y, z), before clipping."""
        o = self._check(obs)
        p, s = self.params, self._slices
        roll, pitch = o[:, s["roll_pitch"]][:, 0:1], o[:, s["roll_pitch"]][:, 1:2]
        rate = o[:, s["base_angular_velocity"]]
        wx, wy = rate[:, 0:1], rate[:, 1:2]
        phase = np.mod(np.arctan2(o[:, s["cpg_phase_sin"]], o[:, s["cpg_phase_cos"]]), 2 * np.pi)
        in_swing = phase < self.swing
        progress = phase / self.swing
        contact = o[:, s["foot_contact"]] > 0.5
        stumbled = (
            in_swing & contact & (progress >= STUMBLE_WINDOW[0]) & (progress <= STUMBLE_WINDOW[1])
        )
        self.stumble = np.where(stumbled, 1.0, self.stumble * self.decay)
        n = o.shape[0]
        tilt = np.hypot(roll, pitch)
        spin = np.hypot(wx, wy)
        height = (
            p["step_height"]
            + p["tilt_to_step_height"] * tilt
            + p["rate_to_step_height"] * spin
            + p["stumble_step_height"] * self.stumble
        )
        base = p["step_length"]
        if self.command_speed is not None:
            base = base * (o[:, s["command"]][:, 0:1] / self.command_speed)
        length = np.broadcast_to(
            base + p["pitch_to_step_length"] * pitch + p["pitch_rate_to_step_length"] * wy,
            (n, 4),
        )
        toe = np.zeros((n, 4, 3))
        toe[:, :, 1] = -(p["roll_to_lateral"] * roll + p["roll_rate_to_lateral"] * wx)
        toe[:, :, 2] = (
            p["roll_to_stance"] * HIP_Y * SIDE_Y * roll
            - p["pitch_to_stance"] * HIP_X * SIDE_X * pitch
            + p["stumble_lift"] * self.stumble * in_swing
        )
        return {
            "frequency": np.broadcast_to(p["frequency"], (n, 4)).copy(),
            "step_length": np.array(length),
            "step_height": height,
            "toe": toe,
        }

    def __call__(self, obs: Any) -> np.ndarray:
        """The normalised actions (n, 24) in [-1, 1] for observations (n, obs_dim)."""
        m = self.modulation(obs)
        return self.action_map.normalise(
            m["frequency"], m["step_length"], m["step_height"], m["toe"]
        )
