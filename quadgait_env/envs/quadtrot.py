"""The ``QuadTrot-v0`` Gymnasium environment: CPG parameters as actions, thesis fitness terms
as rewards, on the Rust simulation core."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from quadgait_env import _core, spec
from quadgait_env.envs.native import (  # noqa: F401  (check_* and core_seed re-exported)
    NativeEnv,
    check_actions,
    check_render,
    core_seed,
    indent,
)
from quadgait_env.spec import (  # noqa: F401  (re-exported for existing callers)
    ACTION_BOUNDS,
    ACTION_DIMS,
    ACTION_UNITS,
    FITNESSES,
    GAIT_DEFAULTS,
    GAITS,
    OBSERVATION_STRUCTURE,
    action_bounds,
    to_action,
    to_params,
)


def make_config(**kwargs: Any) -> dict[str, Any]:
    """The full configuration of the keywords (see :func:`quadgait_env.spec.resolve`): every
    keyword with its default filled in and the derived integers; validated by the Rust core,
    ``ValueError`` naming the keyword and its range."""
    config = spec.resolve(kwargs)
    if config["fitness"] == "balance" and not config["virtual_aid"]:
        gym.logger.warn(
            "fitness='balance' with virtual_aid=False: f_B (eq. 5.4) is built from the aid's "
            "torques, so every reward is 0"
        )
    return config


def action_space(k: int) -> spaces.Box:
    """The normalised action space of ``k`` dimensions (float32, as Stable-Baselines3
    recommends; the core reads actions as float64)."""
    return spaces.Box(-1.0, 1.0, (k,), np.float32)


def observation_space() -> spaces.Box:
    """The observation space: the per-component bounds of the Rust core."""
    return spaces.Box(np.array(_core.OBS_LOW), np.array(_core.OBS_HIGH), dtype=np.float64)


class QuadTrotEnv(NativeEnv):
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

    ACTION_TABLE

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

    ``reward = reward_balance + reward_energy + reward_fall`` exactly (the terms in ``info``
    are weighted, as Ant-v5's are, and sum to the reward bit for bit in that order):
    ``reward_balance = w_B r_B``, ``reward_energy = w_E r_E``, where
    ``(w_B, w_E)`` is (1, 0) for ``fitness="balance"``, (0, 1) for ``"energy"`` and
    ``(balance_weight, energy_weight)`` for ``"weighted"`` (eq. 7.1). With ``T`` the episode
    duration and ``f(t)`` a fitness of the episode so far:

    - ``r_B = −Δ[(t/T) f_B(t)]``: f_B (eq. 5.4) is the time-mean of
      ``|u_roll| + |u_pitch| + |u_yaw|`` of the walking aid (absolute values are taken, the
      torques change sign), N·m;
    - ``r_E = −Δ[(t/T) f_E(t)]``: f_E (eq. 6.1) ``= P̄ / V̄``, the mean of
      ``Σ_j |τ_j q̇_j|`` (W) over the mean forward velocity (m/s, floored at 0.005), J/m;
    - ``reward_fall``, the ordering term: 0 except on the last step, where it makes the return
      minus the episode's score (see Episode End): on the step where the robot falls or the
      simulation diverges at ``t_fall``, ``−(C + fall_penalty · (1 − t_fall/T) − F(t_fall))``
      with ``F`` the weighted ``(t/T) f`` so far and ``C`` the ``fitness_ceiling``; on the
      last step of a complete episode with ``f > C``, ``f − C``.

    Every step's ``info`` also has ``x_position`` (trunk centre x after the step, world frame,
    m), ``x_velocity`` (its mean rate over the step, m/s), ``step_size`` (the l_s in use, m),
    ``diverged``, and the ZMP of the ground reaction at the step's end: ``zmp_x``, ``zmp_y``,
    ``zmp_z`` (on the support plane, world frame, m) and ``support_margin`` (its signed
    distance to the support polygon of the touching contact points, m, positive inside; NaN
    when nothing touches; ``docs/zmp.md``). The terms telescope, so the **episode return is
    exactly minus the episode fitness**
    ``info["fitness"]`` reported at the end: for an episode that runs its full duration, the
    thesis fitness itself (``min(f, C)``; the default ``C`` = 1e6 is ~400× the largest
    complete-episode fitness of the thesis's action box, so it never binds there). GA,
    CMA-ES and PPO are all scored by this number. With the aid off, f_B is 0.

    ## Starting State

    The standing pose (hips 0.5 m above the ground, feet flat under the hips) at rest, with
    uniform noise of ±``reset_noise`` rad on every joint angle; the CPG starts unlocked with
    zero amplitudes (they rise smoothly, eq. 4.2). With a ``(low, high)`` ``target_velocity``
    the command is drawn uniformly at each reset.

    ## Episode End

    - Termination: the robot falls (|roll| or |pitch| > ``fall_tilt`` rad, or the trunk centre
      below ``fall_height`` m); or the simulation diverges (``info["diverged"] = True``; the
      observation is the last finite state — never NaN). **Every fall scores worse than every
      completion**, by construction: a complete episode scores ``min(f, C)`` with ``C`` the
      ``fitness_ceiling`` (in the fitness's units, default 1e6), a fallen or diverged one
      ``C + fall_penalty · (1 − t_fall / T)`` whatever its fitness so far — above every
      complete episode (strictly, for ``fall_penalty > 0``), and the earlier the fall the
      worse. The fall step's ``reward_fall`` makes up the difference, so the return is still
      exactly −fitness.
    - Truncation: after ``episode_duration`` seconds (default 7.5 s: six steps at the slowest
      thesis frequency, 0.8 Hz, §5.4.2).

    At the end, ``info`` carries ``fitness`` (= −return), ``fitness_balance`` (f_B),
    ``fitness_energy`` (f_E), ``fitness_weighted`` (eq. 7.1), ``mean_velocity``,
    ``velocity_error``, ``cost_of_transport`` (P̄ / (m g V̄)), ``mean_power``,
    ``target_velocity``, ``simulated_time``, ``min_support_margin`` and
    ``mean_support_margin`` (m, over the ZMP sampled every 10 ms of the episode), ``fell`` and
    ``diverged``.

    ## Arguments

    ```python
    import gymnasium as gym
    import quadgait_env  # registers QuadTrot-v0
    env = gym.make("QuadTrot-v0", target_velocity=0.3, fitness="weighted")
    ```

    KEYWORD_TABLE

    ``render_mode`` (None, "rgb_array" — the headless software renderer — or "human") and
    ``render_size`` ((480, 480): frame width, height in px) are the other keywords. The
    stability-checked keywords are refused beyond what semi-implicit Euler integrates stably
    at the given ``dt``, the bounds every physics model is checked against (the bound is in
    the error; the derivation in ``rust/src/physics/stability.rs``): at the default 1 ms and
    the other defaults, ``contact_stiffness <= 5.2e5`` N/m, ``contact_damping <= 710`` N·s/m
    (the two share one budget), ``slip_stiffness <= 3.1e6`` N/m, ``servo_gain_scale <= 1.91``,
    ``friction_epsilon >= 0.1 · friction / 0.8`` m/s (the last grows with ``dt``); at the
    other defaults, ``dt <= 1.34`` ms, and ``friction_epsilon`` must then be raised with it.
    ``servo_gain_scale`` multiplies every servo kp by itself and every kd by its square root,
    so that the damping ratio ζ = kd / (2 √(kp I)) of each joint is unchanged.

    ``gym.make`` registers ``max_episode_steps = 30`` (7.5 s / 0.25 s, the defaults). The env
    truncates by itself at ``episode_duration``; if you pass another ``episode_duration`` or
    ``decision_interval``, pass ``max_episode_steps=episode_duration / decision_interval``
    too, or the ``TimeLimit`` wrapper cuts a longer episode at 30 decisions: the wrapper is
    outside the env, which cannot see it (``gym.make`` gives the env a spec without the
    limit). The native vector env receives the limit and refuses one below
    ``episode_duration / decision_interval``.

    ## Version History

    - v0: initial release.
    """

    #: ``render_fps`` is set per instance to ``1 / decision_interval`` (one frame per decision),
    #: so that a recorded video plays in real time; 4 at the defaults.
    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 4}
    _title = "QuadTrot-v0"

    _make_config = staticmethod(make_config)

    @staticmethod
    def _make_core(kwargs: dict[str, Any]) -> Any:
        return _core.EnvCoreHandle(spec.forward(kwargs))

    def _build(self) -> None:
        self.action_params = tuple(self._config["action_params"])
        self.action_space = action_space(self._config["action_dim"])
        self.observation_space = observation_space()
        self.observation_structure = dict(OBSERVATION_STRUCTURE)
        self._set_interval(self._config["decision_steps"] * self._config["dt"])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Gymnasium's reset; ``options={"target_velocity": v}`` (m/s, in [0, 1]) commands
        ``v`` for this episode, with the bits of an env made with ``target_velocity=v``;
        other keys raise ``ValueError``."""
        obs = self._reset_core(seed, options)
        return obs, {"target_velocity": float(obs[0])}


#: ``inspect.signature(QuadTrotEnv)`` (and ``help``) lists every keyword with its default.
QuadTrotEnv.__signature__ = spec.signature()  # type: ignore[attr-defined]
QuadTrotEnv.__doc__ = QuadTrotEnv.__doc__.replace(
    "    ACTION_TABLE", indent(spec.action_table())
).replace("    KEYWORD_TABLE", indent(spec.keyword_table()))
