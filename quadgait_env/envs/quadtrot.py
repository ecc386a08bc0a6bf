"""The ``QuadTrot-v0`` Gymnasium environment: CPG parameters as actions, thesis fitness terms
as rewards, on the Rust simulation core."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from quadgait_env import _core

#: Physical bounds of each action parameter (thesis eq. 5.2 for the first three), read from
#: the Rust core that applies them.
ACTION_BOUNDS: dict[str, tuple[float, float]] = dict(_core.ACTION_BOUNDS)
#: Units of each action parameter.
ACTION_UNITS = {
    "step_height": "m",
    "step_frequency": "Hz",
    "step_size": "m",
    "stance_height": "m",
    "duty_factor": "-",
    "foot_spread": "m",
    "phase_offsets": "rad",
}
#: Action dimensions each parameter takes (phase offsets: FR, HL, HR relative to FL).
ACTION_DIMS = {name: 3 if name == "phase_offsets" else 1 for name in ACTION_BOUNDS}
GAITS = ("walk", "crawl", "trot", "pace", "bound")
FITNESSES = ("balance", "energy", "weighted")
#: Default CPG base values per gait: (step height m, step frequency Hz, step size m, stance
#: height m, duty factor) — thesis §4.2 for walk/crawl and trot.
GAIT_DEFAULTS = {
    "walk": (0.025, 0.96, 0.1, 0.5, 0.75),
    "crawl": (0.025, 0.96, 0.1, 0.5, 0.75),
    "trot": (0.05, 1.6, 0.2, 0.5, 0.5),
    "pace": (0.05, 1.6, 0.2, 0.5, 0.5),
    "bound": (0.05, 1.6, 0.2, 0.5, 0.5),
}

OBSERVATION_STRUCTURE = {
    "target_velocity": 1,
    "roll_pitch_yaw": 3,
    "base_angular_velocity": 3,
    "base_linear_velocity": 3,
    "trunk_height": 1,
    "joint_angles": 16,
    "joint_velocities": 16,
    "cpg_phase_sin": 4,
    "cpg_phase_cos": 4,
    "foot_contact": 4,
    "cpg_params": 6,
}


def _finite_float(name: str, value: Any, low: float, high: float) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} = {value!r} is invalid: expected a number in [{low}, {high}]"
        ) from None
    if not (math.isfinite(x) and low <= x <= high):
        raise ValueError(
            f"{name} = {value!r} is invalid: expected a finite number in [{low}, {high}]"
        )
    return x


def make_config(
    *,
    target_velocity: float | tuple[float, float] = 0.2,
    fitness: str = "balance",
    balance_weight: float = 1.0,
    energy_weight: float = 1.0,
    virtual_aid: bool = True,
    gait: str = "trot",
    action_params: Sequence[str] = ("step_height", "step_frequency"),
    decision_interval: float = 0.25,
    episode_duration: float = 7.5,
    reset_noise: float = 0.01,
    fall_tilt: float = 0.5,
    fall_height: float = 0.25,
    fall_penalty: float = 100.0,
    dt: float = 1e-3,
    contact_stiffness: float = 1e5,
    contact_damping: float = 500.0,
    friction: float = 0.8,
    slip_stiffness: float = 5e4,
) -> dict[str, Any]:
    """Validates the environment keywords and returns the configuration dict of the Rust core.

    Every invalid value raises ``ValueError`` naming the keyword and the allowed range.
    """
    if isinstance(target_velocity, (tuple, list, np.ndarray)):
        if len(target_velocity) != 2:
            raise ValueError(
                f"target_velocity = {target_velocity!r} is invalid: expected a float or (low, high)"
            )
        lo = _finite_float("target_velocity[0]", target_velocity[0], 0.0, 1.0)
        hi = _finite_float("target_velocity[1]", target_velocity[1], lo, 1.0)
    else:
        lo = hi = _finite_float("target_velocity", target_velocity, 0.0, 1.0)
    if fitness not in FITNESSES:
        raise ValueError(f"fitness = {fitness!r} is invalid: expected one of {FITNESSES}")
    if gait not in GAITS:
        raise ValueError(f"gait = {gait!r} is invalid: expected one of {GAITS}")
    if isinstance(action_params, str):
        action_params = (action_params,)
    action_params = tuple(action_params)
    if not action_params:
        raise ValueError("action_params = () is invalid: expected at least one CPG parameter")
    for name in action_params:
        if name not in ACTION_BOUNDS:
            raise ValueError(
                f"action_params contains {name!r}: expected names from {tuple(ACTION_BOUNDS)}"
            )
    if len(set(action_params)) != len(action_params):
        raise ValueError(f"action_params = {action_params!r} is invalid: names must be distinct")
    if not isinstance(virtual_aid, (bool, np.bool_)):
        raise ValueError(f"virtual_aid = {virtual_aid!r} is invalid: expected True or False")
    if fitness == "balance" and not virtual_aid:
        gym.logger.warn(
            "fitness='balance' with virtual_aid=False: f_B (eq. 5.4) is built from the aid's "
            "torques, so every reward is 0"
        )
    dt = _finite_float("dt", dt, 1e-5, 5e-3)
    decision_interval = _finite_float("decision_interval", decision_interval, dt, 10.0)
    decision_steps = int(round(decision_interval / dt))
    if decision_steps > 100_000:
        raise ValueError(
            f"decision_interval = {decision_interval!r} is invalid: expected at most "
            f"100000 physics steps of dt = {dt} s, i.e. <= {100_000 * dt:g} s"
        )
    if abs(decision_steps * dt - decision_interval) > 1e-9:
        raise ValueError(
            f"decision_interval = {decision_interval!r} is invalid: "
            f"expected a multiple of dt = {dt}"
        )
    episode_duration = _finite_float("episode_duration", episode_duration, decision_interval, 600.0)
    episode_decisions = int(round(episode_duration / decision_interval))
    if abs(episode_decisions * decision_interval - episode_duration) > 1e-9:
        raise ValueError(
            f"episode_duration = {episode_duration!r} is invalid: expected a multiple of "
            f"decision_interval = {decision_interval}"
        )
    return {
        "target_velocity": (lo, hi),
        "fitness": fitness,
        "balance_weight": _finite_float("balance_weight", balance_weight, 0.0, 1e6),
        "energy_weight": _finite_float("energy_weight", energy_weight, 0.0, 1e6),
        "virtual_aid": bool(virtual_aid),
        "gait": gait,
        "action_params": list(action_params),
        "cpg": GAIT_DEFAULTS[gait],
        "decision_steps": decision_steps,
        "episode_decisions": episode_decisions,
        "reset_noise": _finite_float("reset_noise", reset_noise, 0.0, 0.05),
        "fall_tilt": _finite_float("fall_tilt", fall_tilt, 0.05, 1.5),
        "fall_height": _finite_float("fall_height", fall_height, 0.0, 0.5),
        "fall_penalty": _finite_float("fall_penalty", fall_penalty, 0.0, 1e9),
        "dt": dt,
        "contact_stiffness": _finite_float("contact_stiffness", contact_stiffness, 1e2, 1e8),
        "contact_damping": _finite_float("contact_damping", contact_damping, 0.0, 1e6),
        "friction": _finite_float("friction", friction, 0.0, 10.0),
        "slip_stiffness": _finite_float("slip_stiffness", slip_stiffness, 0.0, 1e8),
    }


def action_bounds(action_params: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """Physical (low, high) of every action dimension for ``action_params``."""
    lows, highs = [], []
    for name in action_params:
        lo, hi = ACTION_BOUNDS[name]
        lows += [lo] * ACTION_DIMS[name]
        highs += [hi] * ACTION_DIMS[name]
    return np.array(lows), np.array(highs)


def to_action(params: np.ndarray, action_params: Sequence[str]) -> np.ndarray:
    """Maps physical CPG parameters (..., k) to normalised actions in [-1, 1]."""
    lo, hi = action_bounds(action_params)
    return 2.0 * (np.asarray(params, dtype=np.float64) - lo) / (hi - lo) - 1.0


def to_params(action: np.ndarray, action_params: Sequence[str]) -> np.ndarray:
    """Maps normalised actions (clipped to [-1, 1]) to physical CPG parameters."""
    lo, hi = action_bounds(action_params)
    return lo + 0.5 * (np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0) + 1.0) * (hi - lo)


def action_space(k: int) -> spaces.Box:
    """The normalised action space of ``k`` dimensions (float32, as Stable-Baselines3
    recommends; the core reads actions as float64)."""
    return spaces.Box(-1.0, 1.0, (k,), np.float32)


def observation_space() -> spaces.Box:
    """The observation space: the per-component bounds of the Rust core."""
    return spaces.Box(np.array(_core.OBS_LOW), np.array(_core.OBS_HIGH), dtype=np.float64)


def core_seed(rng: np.random.Generator) -> int:
    """The Rust core's episode seed drawn from a Gymnasium generator (the same derivation in
    the single env and the vector batch, so that they give the same bits)."""
    return int(rng.integers(0, 2**63 - 1))


class QuadTrotEnv(gym.Env):
    r"""
    ## Description

    The 16-DoF, 100 kg quadruped of the thesis walks under a Kuramoto CPG (eqs. 4.1–4.3) whose
    toe-tip references are turned into joint references by closed-form inverse kinematics
    (eqs. 3.1–3.15) and tracked by PD servos, in full 3D Newton–Euler dynamics with penalty
    ground contact (eqs. 3.17–3.19). An action sets CPG parameters — by default step height
    and step frequency, as the thesis's GA tunes them (§5.1–5.2), with the step size following
    from the commanded velocity by eq. 5.1 (``l_s = v / f``). The reward is the thesis's
    fitness: the walking aid's torques (balance, eq. 5.4), the actuator energy per metre
    (eq. 6.1) or their weighted sum (eq. 7.1). Each decision holds the parameters for
    ``decision_interval`` seconds of the closed loop (physics steps of ``dt``, default 1 ms,
    all in Rust).

    ## Action Space

    ``Box(-1, 1, (k,), float32)`` over the parameters named by ``action_params``, mapped
    linearly to physical units: ``x = low + (a + 1) / 2 · (high − low)``. Actions of any
    float dtype are accepted and read as float64; finite actions outside [−1, 1] are clipped;
    NaN/inf raise ``ValueError`` before anything is simulated.

    | name | dims | low | high | unit |
    |---|---|---|---|---|
    | step_height | 1 | 0.03 | 0.1 | m (eq. 5.2) |
    | step_frequency | 1 | 0.8 | 2.5 | Hz (eq. 5.2) |
    | step_size | 1 | 0.01 | 0.25 | m (eq. 5.2; else l_s = v / f, eq. 5.1, capped at 0.5) |
    | stance_height | 1 | 0.42 | 0.54 | m, hip height above ground |
    | duty_factor | 1 | 0.4 | 0.8 | fraction of the cycle in stance |
    | foot_spread | 1 | 0 | 0.1 | m, outward toe offset |
    | phase_offsets | 3 | −π | π | rad, FR, HL, HR relative to FL |

    The step size is the stride: without slip the trunk would advance one step size per gait
    cycle, so that eq. 5.1 ``v = l_s f`` holds kinematically. In the dynamics the robot walks
    faster than commanded (about 1.2 × at the thesis trot, up to ~1.4 × at high frequencies:
    the trunk coasts at touchdown); ``info["mean_velocity"]`` and ``info["velocity_error"]``
    report it, and f_E is per metre actually travelled.

    ## Observation Space

    ``Box(low, high, (61,), float64)``; ``env.unwrapped.observation_structure`` gives the
    sizes. The bounds are those of each quantity; the components without one (velocities,
    height, joints) are clamped to ±10⁴ by the Rust core (``OBS_LIMIT``), far above any state of
    an episode, so that the space is bounded and every observation lies in it.

    | index | observation | low, high | unit |
    |---|---|---|---|
    | 0 | commanded velocity | 0, 1 | m/s |
    | 1–3 | trunk roll, pitch, yaw (Z-Y-X Euler angles) | ±π, ±π/2, ±π | rad |
    | 4–6 | trunk angular velocity, base frame | ±10⁴ | rad/s |
    | 7–9 | trunk linear velocity, base frame | ±10⁴ | m/s |
    | 10 | trunk centre height | ±10⁴ | m |
    | 11–26 | joint angles (``quadgait_env.JOINT_NAMES`` order) | ±10⁴ | rad |
    | 27–42 | joint rates | ±10⁴ | rad/s |
    | 43–46 | sin of the CPG phases (FL, FR, HL, HR) | ±1 | – |
    | 47–50 | cos of the CPG phases | ±1 | – |
    | 51–54 | foot contact flags (any corner of the foot touching) | 0, 1 | 0/1 |
    | 55 | CPG step height | 0, 0.2 | m |
    | 56 | CPG step frequency | 0, 5 | Hz |
    | 57 | CPG step size | 0, 0.5 | m |
    | 58 | CPG stance height | 0.3, 0.56 | m |
    | 59 | CPG duty factor | 0.3, 0.9 | – |
    | 60 | CPG foot spread | 0, 0.2 | m |

    ## Rewards

    ``reward = w_B · reward_balance + w_E · reward_energy + reward_fall``, where
    ``(w_B, w_E)`` is (1, 0) for ``fitness="balance"``, (0, 1) for ``"energy"`` and
    ``(balance_weight, energy_weight)`` for ``"weighted"`` (eq. 7.1). With ``T`` the episode
    duration and ``f(t)`` a fitness of the episode so far:

    - ``reward_balance = −Δ[(t/T) f_B(t)]``: f_B (eq. 5.4) is the time-mean of
      ``|u_roll| + |u_pitch| + |u_yaw|`` of the walking aid (absolute values are taken, the
      torques change sign), N·m;
    - ``reward_energy = −Δ[(t/T) f_E(t)]``: f_E (eq. 6.1) ``= P̄ / V̄``, the mean of
      ``Σ_j |τ_j q̇_j|`` (W) over the mean forward velocity (m/s, floored at 0.005), J/m;
    - ``reward_fall = −fall_penalty`` on the step where the robot falls or the simulation
      diverges, else 0.

    The terms telescope, so the **episode return is exactly minus the episode fitness**
    ``info["fitness"]`` reported at the end: for an episode that runs its full duration, the
    thesis fitness itself. GA, CMA-ES and PPO are all scored by this number. With the aid off,
    f_B is 0.

    ## Starting State

    The standing pose (hips 0.5 m above the ground, feet flat under the hips) at rest, with
    uniform noise of ±``reset_noise`` rad on every joint angle; the CPG starts unlocked with
    zero amplitudes (they rise smoothly, eq. 4.2). With a ``(low, high)`` ``target_velocity``
    the command is drawn uniformly at each reset.

    ## Episode End

    - Termination: the robot falls (|roll| or |pitch| > ``fall_tilt`` rad, or the trunk centre
      below ``fall_height`` m); or the simulation diverges (``info["diverged"] = True``; the
      observation is the last finite state — never NaN).
    - Truncation: after ``episode_duration`` seconds (default 7.5 s: six steps at the slowest
      thesis frequency, 0.8 Hz, §5.4.2).

    At the end, ``info`` carries ``fitness`` (= −return), ``fitness_balance`` (f_B),
    ``fitness_energy`` (f_E), ``fitness_weighted`` (eq. 7.1), ``mean_velocity``,
    ``velocity_error``, ``cost_of_transport`` (P̄ / (m g V̄)), ``mean_power``,
    ``target_velocity``, ``simulated_time``, ``fell`` and ``diverged``.

    ## Arguments

    ```python
    import gymnasium as gym
    import quadgait_env  # registers QuadTrot-v0
    env = gym.make("QuadTrot-v0", target_velocity=0.3, fitness="weighted")
    ```

    | keyword | default | meaning |
    |---|---|---|
    | target_velocity | 0.2 | commanded velocity, m/s, or (low, high) sampled per reset; in [0, 1] |
    | fitness | "balance" | "balance" (5.4), "energy" (6.1) or "weighted" (7.1) |
    | balance_weight, energy_weight | 1, 1 | w1, w2 of eq. 7.1 |
    | virtual_aid | True | the §5.4.1 spring-dampers on trunk roll/pitch/yaw |
    | gait | "trot" | "walk"/"crawl", "trot", "pace", "bound" |
    | action_params | ("step_height", "step_frequency") | CPG parameters set by the action |
    | decision_interval | 0.25 | s per action (a multiple of dt) |
    | episode_duration | 7.5 | s (a multiple of decision_interval) |
    | reset_noise | 0.01 | rad, joint-angle noise at reset |
    | fall_tilt, fall_height | 0.5, 0.25 | rad, m: fall thresholds |
    | fall_penalty | 100 | added to the fitness of an episode that falls |
    | dt | 1e-3 | s, physics step |
    | contact_stiffness, contact_damping | 1e5, 500 | K_z (N/m), B_z (N·s/m) per point, eq. 3.17 |
    | friction, slip_stiffness | 0.8, 5e4 | B_xy (–), K_xy (N/m), eqs. 3.18–3.19 |
    | render_mode | None | "rgb_array" (headless software renderer) or "human" |
    | render_size | (480, 480) | frame (width, height), px |

    ## Version History

    - v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}

    def __init__(
        self,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 480),
        **kwargs: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array", "human"):
            raise ValueError(
                f"render_mode = {render_mode!r} is invalid: expected None, 'rgb_array' or 'human'"
            )
        w, h = render_size
        _finite_float("render_size[0]", w, 16, 4096)
        _finite_float("render_size[1]", h, 16, 4096)
        self._kwargs = dict(kwargs)
        self._config = make_config(**kwargs)
        self._core = _core.EnvCoreHandle(self._config)
        self.render_mode = render_mode
        self.render_size = (int(w), int(h))
        self.action_params = tuple(self._config["action_params"])
        k = sum(ACTION_DIMS[n] for n in self.action_params)
        self.action_space = action_space(k)
        self.observation_space = observation_space()
        self.observation_structure = dict(OBSERVATION_STRUCTURE)
        self.dt = self._config["decision_steps"] * self._config["dt"]
        self._figure = None
        self._seeded = False

    @property
    def config(self) -> dict[str, Any]:
        """The validated configuration (physical units)."""
        return dict(self._config)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None or not self._seeded:
            # The Rust core owns the episode's randomness; it is seeded from Gymnasium's
            # generator (itself seeded by `seed`, or from OS entropy the first time).
            obs = self._core.reset(core_seed(self.np_random))
            self._seeded = True
        else:
            obs = self._core.reset(None)
        if self.render_mode == "human":
            self.render()
        return obs, {"target_velocity": float(obs[0])}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(
                f"action must have shape {self.action_space.shape}, got shape {a.shape}"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action = {a!r} is invalid: expected finite numbers (no NaN or inf)")
        obs, reward, terminated, truncated, info = self._core.step(a)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        frame = self._core.render(*self.render_size)
        if self.render_mode == "rgb_array":
            return frame
        import matplotlib.pyplot as plt

        if self._figure is None:
            plt.ion()
            self._figure = plt.figure("QuadTrot-v0")
            self._image = self._figure.gca().imshow(frame)
            self._figure.gca().set_axis_off()
        else:
            self._image.set_data(frame)
        self._figure.canvas.draw_idle()
        plt.pause(1e-3)
        return None

    def close(self):
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None

    def __getstate__(self):
        # The configuration is pickled, not the episode in progress: reset after loading.
        return {
            "kwargs": self._kwargs,
            "render_mode": self.render_mode,
            "render_size": self.render_size,
        }

    def __setstate__(self, state):
        self.__init__(
            render_mode=state["render_mode"], render_size=state["render_size"], **state["kwargs"]
        )
