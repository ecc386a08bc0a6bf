"""Native core of quadgait (Rust, pyo3): the thesis quadruped's dynamics and simulator.

Frames, units, the layouts of ``q``, ``v``, accelerations and ``tau``, and the joint, leg and
contact-point order are stated once, in ``docs/conventions.md``.

Every function validates its arguments (any array-like of real numbers is accepted: lists,
integer, float32 and non-contiguous arrays are read as float64): a wrong shape, a non-numeric,
complex or non-finite value or an out-of-range parameter raises ``ValueError`` naming the
parameter and what is allowed, before any state changes. A diverging simulation raises
``RuntimeError``; no function returns NaN or inf.
"""

from collections.abc import Mapping, Sequence
from typing import Any, Final, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ACTIONS",
    "ACTION_BOUNDS",
    "GAIT_DEFAULTS",
    "KEYWORDS",
    "OBSERVATION_LAYOUT",
    "STEP_INFO_KEYS",
    "SUMMARY_KEYS",
    "check_config",
    "denormalize",
    "feasible_frequencies",
    "normalize",
    "step_size",
    "BODY_NAMES",
    "BatchHandle",
    "EnvCoreHandle",
    "JOINT_NAMES",
    "LEG_NAMES",
    "N_CONTACTS",
    "OBS_DIM",
    "OBS_HIGH",
    "OBS_LOW",
    "QUADCPG_KEYWORDS",
    "QUADCPG_STEP_INFO_KEYS",
    "QUADCPG_SUMMARY_KEYS",
    "QuadCpgBatchHandle",
    "QuadCpgHandle",
    "quadcpg_check_config",
    "quadcpg_open_loop_action",
    "Rollout",
    "Simulator",
    "bias_forces",
    "forward_dynamics",
    "mass_matrix",
    "evaluate_groups",
    "robot_mjcf",
    "robot_urdf",
    "simd_backend",
    "simulate",
    "simulate_batch",
]

JOINT_NAMES: Final[list[str]]
"""The 16 joint names in simulator order (= the URDF joint names), e.g. ``"fl_hip1"``."""

BODY_NAMES: Final[list[str]]
"""The 17 body (URDF link) names: ``"trunk"``, then per leg hip (massless), thigh, shank,
foot. Body ``4 * leg + k + 1`` is the child of joint ``4 * leg + k``."""

LEG_NAMES: Final[list[str]]
"""The 4 leg names in leg order: ``["fl", "fr", "hl", "hr"]``."""

N_CONTACTS: Final[int]
"""Number of ground-contact points: 32 foot corners + 8 knee points + 8 trunk corners = 48."""

OBS_DIM: Final[int]
"""Number of components of a ``QuadTrot-v0`` observation: 61 (layout in
:class:`quadgait_env.QuadTrotEnv`)."""

ACTION_BOUNDS: Final[dict[str, tuple[float, float]]]
"""Physical (low, high) of each ``QuadTrot-v0`` action parameter, by name (m, Hz, rad, or
dimensionless for the duty factor): the single source of ``quadgait_env.spec.ACTION_BOUNDS``."""

ACTIONS: Final[list[dict[str, Any]]]
"""The action parameters in documentation order, each ``{"name", "dims", "low", "high",
"unit", "doc"}`` (``rust/src/task/quadtrot/action.rs``), read by :mod:`quadgait_env.spec`."""

KEYWORDS: Final[list[dict[str, Any]]]
"""The ``QuadTrot-v0`` keywords in documentation order, each ``{"name", "kind", "choices",
"default", "low", "high", "unit", "doc"}`` (``rust/src/task/quadtrot/spec.rs``), read by
:mod:`quadgait_env.spec`."""

GAIT_DEFAULTS: Final[dict[str, tuple[float, float, float, float, float]]]
"""Base CPG values per gait name: (step height m, step frequency Hz, step size m, stance
height m, duty factor), thesis §4.2."""

OBSERVATION_LAYOUT: Final[list[tuple[str, int]]]
"""The observation's blocks in order, (name, size); sizes sum to :data:`OBS_DIM`."""

STEP_INFO_KEYS: Final[list[str]]
"""The per-step info keys besides ``diverged``: ``reward_balance``, ``reward_energy``,
``reward_fall`` (weighted; they sum to the reward; ``reward_fall`` is the ordering term of a
fall or of a complete episode above ``fitness_ceiling``), ``x_position`` (m), ``x_velocity``
(m/s), ``step_size`` (m)."""

SUMMARY_KEYS: Final[list[str]]
"""The episode-summary keys (:meth:`EnvCoreHandle.summary`)."""

QUADCPG_KEYWORDS: Final[list[dict[str, Any]]]
"""The ``QuadCPG-v0`` keywords in documentation order, each as in :data:`KEYWORDS`
(``rust/src/task/quadcpg/spec.rs``; the shared entries are those of :data:`KEYWORDS`); a
``range`` keyword may default to a ``(low, high)`` tuple."""

QUADCPG_STEP_INFO_KEYS: Final[list[str]]
"""The ``QuadCPG-v0`` per-step info keys besides ``diverged``, in the order of
:meth:`QuadCpgBatchHandle.step`'s ``terms`` columns: ``reward_tracking``, ``reward_energy``,
``reward_balance``, ``reward_alive``, ``reward_fall`` (weighted; they sum to the reward),
``x_position`` (m), ``x_velocity`` (m/s), ``yaw_rate`` (rad/s), ``tracking_velocity`` (m/s),
``tracking_yaw_rate`` (rad/s), ``command_velocity`` (m/s), ``command_yaw_rate`` (rad/s),
``energy`` (J), ``fell``."""

QUADCPG_SUMMARY_KEYS: Final[list[str]]
"""The ``QuadCPG-v0`` episode-summary keys: ``episode_mean_velocity`` (m/s),
``episode_velocity_error`` (m/s), ``episode_speed_error`` (m/s), ``episode_yaw_rate_error``
(rad/s), ``episode_cost_of_transport``, ``episode_energy`` (J), ``episode_time`` (s)."""

def quadcpg_check_config(config: Mapping[str, Any]) -> dict[str, Any]:
    """Validates ``QuadCPG-v0`` keywords (types converted by ``quadgait_env.spec.forward``)
    and returns the derived values: ``control_steps``, ``episode_steps``,
    ``control_interval`` (s), ``action_dim``, ``observation_dim``, ``observation_layout``
    (list of (name, size)), ``observation_low``, ``observation_high`` (lists),
    ``privileged_dim`` and ``privileged_layout`` (0 and empty without ``privileged_obs``) and
    the per-step reward bounds ``r_min``, ``r_max``.

    Raises:
        ValueError: an invalid keyword, naming it and its range.
    """

def quadcpg_open_loop_action(
    config: Mapping[str, Any], frequency: float, step_length: float, step_height: float
) -> list[float]:
    """The constant normalised action of an open-loop gait for the keywords ``config``: every
    leg at ``frequency`` (Hz), ``step_length`` (m) and ``step_height`` (m), residual 0.

    Raises:
        ValueError: an invalid keyword, or a value outside its configured range.
    """

def step_size(velocity: float, frequency: float) -> float:
    """Eq. 5.1: the step size l_s = v / f, m, for velocity ``v`` (m/s) and frequency ``f``
    (Hz)."""

def feasible_frequencies(velocity: float) -> tuple[float, float] | None:
    """Eq. 5.2 via eq. 5.1: the step-frequency interval (f_lo, f_hi), Hz, that keeps
    l_s = v / f in [0.01, 0.25] m and f in [0.8, 2.5] Hz; None when it is empty."""

def denormalize(
    a: NDArray[np.float64], low: NDArray[np.float64], high: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``low + (clip(a, -1, 1) + 1) / 2 · (high − low)`` elementwise over three float64 arrays
    of one shape: the env's action map.

    Raises:
        ValueError: the shapes differ.
    """

def normalize(
    x: NDArray[np.float64], low: NDArray[np.float64], high: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``2 (x − low) / (high − low) − 1`` elementwise (not clipped), the inverse of
    :func:`denormalize`.

    Raises:
        ValueError: the shapes differ.
    """

def check_config(config: Mapping[str, Any]) -> dict[str, int]:
    """Validates environment keywords (types converted by ``quadgait_env.spec.forward``) and
    returns ``decision_steps``, ``episode_decisions`` and ``action_dim``.

    Raises:
        ValueError: a keyword out of range or unstable at ``dt``, naming it and the bound.
    """

OBS_LOW: Final[list[float]]
"""Lower bound of each of the :data:`OBS_DIM` observation components, in its unit (m/s, rad,
rad/s, m, Hz, ...): 0 for the commanded velocity, -π, -π/2, -π for roll, pitch, yaw, -1 for
the CPG phase sin/cos, 0 for contact flags and CPG parameters (0.3 for stance height and duty
factor), and -1e4 for the velocities, trunk height, joint angles and rates, which the core
clamps to ±1e4."""

OBS_HIGH: Final[list[float]]
"""Upper bound of each observation component (see :data:`OBS_LOW`): 1 m/s for the commanded
velocity, π, π/2, π for roll, pitch, yaw, 1 for sin/cos and contact flags, 0.2 m, 5 Hz,
0.5 m, 0.56 m, 0.9, 0.2 m for the CPG step height, step frequency, step size, stance height,
duty factor and foot spread, and 1e4 for the clamped components."""

def forward_dynamics(q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
    """Accelerations of the free-floating default (thesis) robot: eq. 3.16 solved with no
    contact (u_E = 0), gravity 9.81 m/s² along world -z, no servos, friction or joint stops.

    Args:
        q: generalized coordinates, shape (23,) (module layout: world position, quaternion
            x, y, z, w, joint angles in rad).
        v: generalized velocities, shape (22,) (base frame m/s and rad/s, joint rad/s).
        tau: generalized forces, shape (22,); ``tau[0:6]`` (the unactuated base) must be 0,
            ``tau[6:]`` are the joint torques, N·m.

    Returns:
        ``dv/dt``, shape (22,): ``[d/dt v_B (base frame, m/s²), d/dt ω_B (base frame,
        rad/s²), joint accelerations (rad/s²)]`` (equal to Pinocchio's ``aba``).

    Raises:
        ValueError: wrong shape, NaN/inf, quaternion of norm < 1e-6 (or overflowing),
            nonzero ``tau[0:6]``.
        RuntimeError: the result is not finite (finite but huge velocities or torques
            overflowed); no NaN or inf is ever returned.
    """

def mass_matrix(q: ArrayLike) -> NDArray[np.float64]:
    """The joint-space inertia matrix H(q) of eq. 3.16 of the default robot, shape (22, 22),
    symmetric positive definite, rows and columns in the layout of ``v`` (kg, kg·m, kg·m²).

    Args:
        q: generalized coordinates, shape (23,).

    Raises:
        ValueError: wrong shape, NaN/inf or a quaternion of norm < 1e-6 (or overflowing).
    """

def bias_forces(q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
    """The bias vector b(q, v) = C(q, v) v + g(q) of eq. 3.16 of the default robot (Coriolis,
    centrifugal and gravity terms), shape (22,), in the layout of ``tau`` (base force N and
    moment N·m in the base frame, joint torques N·m): ``H(q) dv/dt + b(q, v) = tau``.

    Args:
        q: generalized coordinates, shape (23,).
        v: generalized velocities, shape (22,).

    Raises:
        ValueError: wrong shape, NaN/inf or a quaternion of norm < 1e-6 (or overflowing).
        RuntimeError: the result is not finite (finite but huge velocities overflowed).
    """

def robot_mjcf(
    *,
    foot: str | None = None,
    ankle: str | None = None,
    torque_limit: float | None = None,
) -> str:
    """MJCF (MuJoCo >= 3 XML) of the default model under the readings ``foot``, ``ankle`` and
    ``torque_limit`` of :func:`simulate` (same names and choices), on the ground
    plane z = 0 with the walking aid off.

    Frames as quadgait's (world z up; body ``"trunk"`` with a free joint ``"base"``, placed at
    (0, 0, 0.6) m in ``qpos0``; every other body frame on its parent joint's axis); bodies,
    hinges and position actuators named as :data:`BODY_NAMES` and :data:`JOINT_NAMES`, except
    the massless hip links (MuJoCo refuses massless moving bodies): both hip hinges, ``hip1``
    first, sit in the thigh body, at their common origin
    (actuator ``j`` drives joint ``j``: ``ctrl`` is the 16 servo references, rad). Masses
    (kg), centres of mass (m, body frame), full inertias about the centre of mass (kg·m²,
    body axes), joint origins, axes and ranges (rad), servo kp (N·m/rad), kd (N·m·s/rad),
    torque limits (N·m), joint damping (N·m·s/rad), time step (s) and gravity (m/s²) are
    those simulated, written with 17 significant digits. Each enabled contact point (the
    foot model's, 2 per knee, 8 trunk corners) is a sphere of radius 5 mm whose surface passes
    through the point; the link boxes are visual only. The contact softness (``solref`` in
    MuJoCo's direct form from K_z, B_z and the number of sole points) and every difference
    from eqs. 3.17-3.19 (no touchdown-latched anchor spring, mass-normalised soft constraint,
    exact Coulomb cone) are documented in ``rust/src/physics/mjcf.rs``.

    Raises:
        ValueError: an unknown ``foot`` or ``ankle`` name, or ``torque_limit``
            outside [1, 1000] N·m.
    """

def robot_urdf() -> str:
    """URDF (XML) of the default (thesis) model: root link ``"trunk"`` (no floating joint:
    loaders add one, e.g. Pinocchio's ``JointModelFreeFlyer``), joints and links named as
    :data:`JOINT_NAMES` and :data:`BODY_NAMES`, inertias, joint axes and limits exactly those
    simulated (17 significant digits), link boxes as visual and collision geometry."""

@final
class Simulator:
    """The quadruped simulator: model, state and servo controls.

    Each :meth:`step` applies penalty ground contact (eqs. 3.17-3.19) on the 48 contact
    points, the optional virtual walking aid (eq. 5.3), PD joint servos (torque-clipped),
    passive joint friction and joint-limit stops, solves the articulated-body dynamics
    (eq. 3.16) and integrates with semi-implicit Euler. All forces are computed from the state
    at the start of the step. A new simulator stands at rest in the nominal standing pose with
    the servos holding it and the walking aid as ``virtual_aid`` says.

    Simulators pickle (and ``copy.deepcopy``) mid-run; a copy continues bit-identically.

    Args (all keyword-only):
        dt: physics time step, s, in [1e-6, 0.01].
        gravity: gravitational acceleration magnitude, m/s², >= 0, acting along world -z.
        contact_stiffness: vertical penalty spring K_z per contact point, N/m, > 0.
        contact_damping: vertical damper B_z per point, N·s/m, >= 0.
        friction: friction coefficient B_xy (dimensionless), >= 0.
        friction_epsilon: slip speed below which friction fades out linearly, m/s, > 0.
        slip_stiffness: horizontal anti-slip spring K_xy to the touchdown point, N/m, >= 0.
        kp: servo proportional gain, N·m/rad, >= 0: a number or 4 values per joint kind
            (hip1, hip2, knee, ankle). Default 2000.
        kd: servo derivative gain, N·m·s/rad, >= 0 (number or 4 values). Default 20.
        torque_limit: servo torque limit, N·m, > 0 (number or 4 values). Default 250.
        joint_damping: passive viscous joint friction, N·m·s/rad, >= 0.
        aid_stiffness: walking-aid spring K on roll, pitch, yaw, N·m/rad, >= 0.
        aid_damping: walking-aid damper B, N·m·s/rad, >= 0.
        trunk_mass: trunk mass, kg, > 0 (Table 3.1: 50; total robot mass = trunk + 50 kg).
        virtual_aid: whether the walking aid of §5.4.1 acts from the start.
        stance_height: height of the hips above the ground in the initial standing pose, m,
            in [0.3, 0.56].
        terrain: the ground (not part of the thesis model; default ``None``: the plane
            z = 0, bit-identical to the thesis model). A kind name or a dict
            ``{"kind": ..., ...}``, SI units, angles in rad: ``"flat"``; ``"rough"`` (smooth
            random bumps: ``rms`` height, m, in [0, 0.2], default 0.02; ``correlation``
            length ℓ, m, in [4 spacing, 5], default 0.3, autocorrelation
            rms² exp(-r²/ℓ²); ``seed``, int >= 0, default 0); ``"slope"`` (``angle``, rad, in
            [-π/4, π/4], default 0.1, rising along +x from x = ``start``, m, default 1);
            ``"steps"`` (riser ``height``, m, in [-0.3, 0.3], default 0.05; tread ``run``, m,
            in [4 spacing, 10], default 0.4; first riser at ``start``, default 1). Any kind
            takes the grid ``x`` = (min, max), default (-5, 35), ``y``, default (-10, 10), m,
            and ``spacing``, m, default 0.05 (at most 4e6 samples); outside it the ground
            continues level. Heights are a C¹ quadratic B-spline of the samples; eqs.
            3.17-3.19 act along the local surface normal. The standing pose is moved up or down so
            that its lowest contact point just touches the ground.
        friction_cone: cap the tangential contact force at ``friction`` × normal force,
            dragging the anti-slip anchor along (stick-slip; default off: the thesis's eq.
            3.19, whose anchor spring holds any load, so nothing slides even on a slope
            steeper than the friction angle).

    Raises:
        ValueError: a parameter out of range, naming it and the allowed range; or a spring,
            damper or servo gain that semi-implicit Euler cannot integrate at ``dt``, naming
            it and its largest allowed value (rust/src/physics/stability.rs).
    """

    def __new__(
        cls,
        *,
        dt: float = 1e-3,
        gravity: float = 9.81,
        contact_stiffness: float = 1e5,
        contact_damping: float = 500.0,
        friction: float = 0.8,
        friction_epsilon: float = 0.1,
        slip_stiffness: float = 5e4,
        kp: float | ArrayLike | None = None,
        kd: float | ArrayLike | None = None,
        torque_limit: float | ArrayLike | None = None,
        joint_damping: float = 1.0,
        aid_stiffness: float = 250.0,
        aid_damping: float = 1500.0,
        trunk_mass: float = 50.0,
        virtual_aid: bool = False,
        stance_height: float = 0.5,
        terrain: str | dict[str, object] | None = None,
        friction_cone: bool = False,
    ) -> Simulator: ...
    def reset(
        self,
        q: ArrayLike | None = None,
        v: ArrayLike | None = None,
        *,
        stance_height: float | None = None,
    ) -> None:
        """Resets the state and restarts time at 0 s; clears the contact memory.

        With no ``q``: the standing pose at ``stance_height`` (m, in [0.3, 0.56]; default the
        last one used), at rest. With ``q`` (shape (23,)) and optionally ``v`` (shape (22,),
        default zeros): that state. The servo references are then set to the new joint angles.

        Raises:
            ValueError: bad shape, NaN/inf, quaternion of norm < 1e-6 (or overflowing), ``v``
                without ``q`` or
                ``stance_height`` out of range; the state is then unchanged.
        """

    def set_joint_references(self, reference: ArrayLike) -> None:
        """Sets the 16 servo reference angles, rad, shape (16,), in :data:`JOINT_NAMES` order.
        They act from the next step on.

        Raises:
            ValueError: wrong shape or NaN/inf; the references are then unchanged.
        """

    def step(self, n: int = 1) -> None:
        """Advances the simulation by ``n`` >= 0 steps of ``dt`` (the GIL is released).

        Raises:
            ValueError: ``n`` < 0.
            RuntimeError: the simulation diverged (a non-finite acceleration or state); the
                state (``q``, ``v``, ``time``, contact memory) is left exactly as it was before
                the failing step, and the earlier steps of this call are kept.
        """

    def ground_height(self, x: float, y: float) -> float:
        """Ground height at world ``(x, y)``, m (0 on the plane).

        Raises:
            ValueError: NaN/inf coordinates.
        """

    @property
    def terrain(self) -> dict[str, object]:
        """The terrain as a dict (``kind``, its parameters, ``x``, ``y``, ``spacing``); pass
        it back as ``terrain=`` to rebuild the same ground bit for bit."""

    @property
    def friction_cone(self) -> bool:
        """Whether the Coulomb cap of the tangential contact force is on."""

    @property
    def push_force(self) -> NDArray[np.float64]:
        """External force on the trunk at its centre of mass, world frame, N, shape (3,),
        applied at every step until changed (default zeros: none). A perturbation, not part
        of the thesis model.

        Raises (setter):
            ValueError: wrong shape, NaN/inf or a component beyond 1e5 N.
        """

    @push_force.setter
    def push_force(self, force: ArrayLike) -> None: ...
    @property
    def servos_enabled(self) -> bool:
        """Whether the PD servos act (settable). Off: joints are passive apart from friction
        and joint-limit stops."""

    @servos_enabled.setter
    def servos_enabled(self, on: bool) -> None: ...
    @property
    def virtual_aid(self) -> bool:
        """Whether the virtual walking aid (eq. 5.3) acts on the trunk (settable)."""

    @virtual_aid.setter
    def virtual_aid(self, on: bool) -> None: ...
    @property
    def dt(self) -> float:
        """Physics time step, s."""

    @property
    def time(self) -> float:
        """Simulated time since the last reset, s."""

    @property
    def total_mass(self) -> float:
        """Total robot mass, kg (100 with the default trunk mass)."""

    @property
    def q(self) -> NDArray[np.float64]:
        """Generalized coordinates, shape (23,): world position (m), unit quaternion
        world_R_base (x, y, z, w), joint angles (rad). A fresh copy."""

    @property
    def v(self) -> NDArray[np.float64]:
        """Generalized velocities, shape (22,): base linear (m/s) and angular (rad/s) velocity
        in the base frame, joint rates (rad/s). A fresh copy."""

    @property
    def base_position(self) -> NDArray[np.float64]:
        """Trunk centre position, world frame, m, shape (3,) (= ``q[0:3]``)."""

    @property
    def base_orientation(self) -> NDArray[np.float64]:
        """Unit quaternion world_R_base, order (x, y, z, w), shape (4,) (= ``q[3:7]``)."""

    @property
    def roll_pitch_yaw(self) -> NDArray[np.float64]:
        """Trunk roll, pitch, yaw, rad, shape (3,): Z-Y-X Euler angles of world_R_base,
        ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (α, β, γ of §5.4.1)."""

    @property
    def base_linear_velocity(self) -> NDArray[np.float64]:
        """Trunk centre velocity in the base frame, m/s, shape (3,) (= ``v[0:3]``)."""

    @property
    def base_angular_velocity(self) -> NDArray[np.float64]:
        """Trunk angular velocity in the base frame, rad/s, shape (3,) (= ``v[3:6]``)."""

    @property
    def joint_positions(self) -> NDArray[np.float64]:
        """Joint angles, rad, shape (16,), :data:`JOINT_NAMES` order (= ``q[7:]``)."""

    @property
    def joint_velocities(self) -> NDArray[np.float64]:
        """Joint rates, rad/s, shape (16,) (= ``v[6:]``)."""

    @property
    def joint_references(self) -> NDArray[np.float64]:
        """Current servo reference angles, rad, shape (16,)."""

    @property
    def joint_torques(self) -> NDArray[np.float64]:
        """Servo (actuator) torque of each joint in the last step, N·m, shape (16,), after
        clipping to ±torque_limit; excludes passive friction and joint-limit stops. Zero
        before the first step; not cleared by :meth:`reset`."""

    @property
    def joint_power(self) -> NDArray[np.float64]:
        """Actuator mechanical power ``joint_torques * joint rate`` of each joint in the last
        step, W, shape (16,) (the rate at the start of that step)."""

    @property
    def aid_torques(self) -> NDArray[np.float64]:
        """Walking-aid torques ``(u_roll, u_pitch, u_yaw)`` of eq. 5.3 in the last step, N·m,
        shape (3,); zero when the aid is off."""

    @property
    def contact_forces(self) -> NDArray[np.float64]:
        """Ground reaction force on each contact point, world frame, N, shape (48, 3); zero
        for points above the ground. These are the forces that acted during the last step
        (computed from the state at its start); after construction or :meth:`reset`, those
        of the current state. At rest, ``contact_forces[:, 2].sum()`` ≈ total weight."""

    @property
    def contact_positions(self) -> NDArray[np.float64]:
        """Position of each contact point, world frame, m, shape (48, 3), where
        :attr:`contact_forces` acted: at the start of the last step (after construction or
        :meth:`reset`, of the current state)."""

    @property
    def contact_active(self) -> NDArray[np.bool_]:
        """Contact memory of eq. 3.19, shape (48,): whether each point was touching the ground
        (z <= 0) at the start of the last step. Cleared (all False) by :meth:`reset`."""

    @property
    def foot_positions(self) -> NDArray[np.float64]:
        """Toe point of each foot (tip of the foot, ``foot_length`` ahead of the ankle along
        the foot) in the current state, world frame, m, shape (4, 3), leg order."""

    def energy(self) -> tuple[float, float, float]:
        """Energies of the current state, J: ``(kinetic, gravitational potential relative to
        z = 0, elastic energy stored in the contact springs)``."""

    def urdf(self) -> str:
        """URDF (XML) of this simulator's model (see :func:`robot_urdf`)."""

    def __getstate__(self) -> dict[str, Any]:
        """Pickle support: model parameters, state, contact memory and controls."""

    def __setstate__(self, d: dict[str, Any]) -> None:
        """Pickle support: restores what :meth:`__getstate__` saved."""

@final
class Rollout:
    """The record of one :func:`simulate` run: numpy arrays on a common time axis.

    Sample ``k`` is the state at ``time[k]`` (every ``record_interval`` from 0; the last one
    before ``duration``, or before the fall). Per-step quantities (torques, power, forces, aid
    torques) are those evaluated at that state, i.e. the ones that acted during the physics
    step starting there. Frames: *world* is the world frame; *hip* is each leg's hip frame
    (origin at the hip joint, axes parallel to the trunk: x forward, y left, z up). Legs in
    the order FL, FR, HL, HR; joints in simulator order (:data:`JOINT_NAMES`). ``len(r)`` is
    the number of samples ``n``. Not constructible from Python.
    """

    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times, s, shape (n,)."""

    @property
    def base_position(self) -> NDArray[np.float64]:
        """Trunk centre position, world frame, m, shape (n, 3)."""

    @property
    def roll_pitch_yaw(self) -> NDArray[np.float64]:
        """Trunk roll, pitch, yaw (Z-Y-X Euler angles α, β, γ of §5.4.1), rad, shape (n, 3)."""

    @property
    def base_velocity(self) -> NDArray[np.float64]:
        """Trunk centre linear velocity, world frame, m/s, shape (n, 3)."""

    @property
    def toe_target(self) -> NDArray[np.float64]:
        """CPG toe-tip targets (eqs. 4.1-4.3), hip frames, m, shape (n, 4, 3)."""

    @property
    def toe_hip(self) -> NDArray[np.float64]:
        """Actual toe tips (leg forward kinematics of the joint angles), hip frames, m, shape
        (n, 4, 3): directly comparable with :attr:`toe_target`."""

    @property
    def toe_world(self) -> NDArray[np.float64]:
        """Actual toe tips, world frame, m, shape (n, 4, 3)."""

    @property
    def joint_angle(self) -> NDArray[np.float64]:
        """Joint angles, rad, shape (n, 16)."""

    @property
    def joint_reference(self) -> NDArray[np.float64]:
        """Servo reference angles (IK of the toe targets, eqs. 3.1-3.15, foot pitch 0), rad,
        shape (n, 16)."""

    @property
    def joint_torque(self) -> NDArray[np.float64]:
        """Servo torques after clipping to ±torque_limit, N·m, shape (n, 16)."""

    @property
    def joint_power(self) -> NDArray[np.float64]:
        """Servo mechanical power ``torque * joint rate``, W, shape (n, 16)."""

    @property
    def foot_force(self) -> NDArray[np.float64]:
        """Ground reaction on each foot (sum over its 8 corners, eqs. 3.17-3.19), world frame,
        N, shape (n, 4, 3)."""

    @property
    def body_contact_force(self) -> NDArray[np.float64]:
        """Ground reaction on the knees and the trunk together, world frame, N, shape (n, 3);
        zero unless they touch the ground."""

    @property
    def aid_torque(self) -> NDArray[np.float64]:
        """Walking-aid torques ``(u_roll, u_pitch, u_yaw)`` of eq. 5.3, N·m, shape (n, 3);
        zero when the aid is off."""

    @property
    def zmp(self) -> NDArray[np.float64]:
        """ZMP (centre of pressure) of the ground reaction on the support plane, world frame,
        m, shape (n, 3): on the plane ground the point of z = 0 about which the contact
        forces have no horizontal moment; on a height field the same on the plane through
        the touching points (normal-force-weighted) normal to their mean surface normal. NaN
        where nothing touches. From the forces the state's next step applies."""

    @property
    def support_margin(self) -> NDArray[np.float64]:
        """Signed distance of :attr:`zmp` to the boundary of the support polygon (the convex
        hull of the touching contact points on the support plane), m, shape (n,): positive
        inside, negative outside; a hull of one or two points (point feet in a trot) has no
        inside, so its margin is minus the distance to it. NaN where nothing touches."""

    @property
    def phase(self) -> NDArray[np.float64]:
        """CPG oscillator phases θ_i of eq. 4.1, rad in [0, 2π), shape (n, 4)."""

    @property
    def phase_error(self) -> NDArray[np.float64]:
        """Phase errors relative to FL against the pattern in force (the gait's offsets), rad
        in (-π, π], shape (n, 4); all 0 when locked."""

    @property
    def in_swing(self) -> NDArray[np.bool_]:
        """Whether each leg's reference is in its swing phase, shape (n, 4)."""

    @property
    def clamped(self) -> NDArray[np.bool_]:
        """Whether each leg's target was outside the IK workspace or needed a joint angle
        clipped to its limits, shape (n, 4)."""

    @property
    def fell(self) -> bool:
        """Whether the run met the fall criterion (see :func:`simulate`)."""

    @property
    def fall_time(self) -> float | None:
        """Time of the first physics step that ended in a fall, s; None if it did not fall."""

    @property
    def diverged(self) -> bool:
        """Whether the integration diverged (non-finite accelerations); the run then stops."""

    @property
    def params(self) -> dict[str, Any]:
        """Every effective input of the run: gait, switch_to, switch_time, the CPG parameters
        (step_height, step_size, step_frequency, duty_factor, stance_height, foot_spread,
        coupling, amplitude_gain; the gait's defaults filled in), changes (as complete
        parameter dicts), duration, virtual_aid, seed, reset_noise, hold_until_locked,
        record_interval, dt, max_tilt, min_height, switch_duration, switch_shape,
        switch_phase."""

    @property
    def simulated_time(self) -> float:
        """Simulated time of the completed physics steps, s."""

    @property
    def final_base_position(self) -> tuple[float, float, float]:
        """Trunk centre position after the last completed step, world frame, m."""

    @property
    def energy(self) -> float:
        """Actuator energy ``Σ_steps Σ_j |τ_j q̇_j| dt`` of every completed step, J (eq. 6.1's
        numerator times the duration; exact, not from the samples)."""

    @property
    def aid_impulse(self) -> tuple[float, float, float]:
        """``Σ_steps |u| dt`` of the walking-aid torques (roll, pitch, yaw; eq. 5.3), N·m·s:
        eq. 5.4's f_B times the duration, per axis (0 with the aid off)."""

    @property
    def tilt_square_integral(self) -> tuple[float, float]:
        """``Σ_steps φ² dt`` of trunk roll and pitch, rad²·s (RMS tilt =
        ``sqrt(integral / simulated_time)``)."""

    @property
    def switch_start(self) -> float | None:
        """When the gait switch began, s; None without a switch (or if the run ended first)."""

    def __len__(self) -> int:
        """Number of samples."""

def simulate(
    gait: str = "trot",
    *,
    step_height: float | None = None,
    step_size: float | None = None,
    step_frequency: float | None = None,
    duration: float = 20.0,
    virtual_aid: bool = False,
    switch_to: str | None = None,
    switch_time: float | None = None,
    changes: Sequence[tuple[float, Mapping[str, float]]] | None = None,
    seed: int = 0,
    reset_noise: float = 0.005,
    hold_until_locked: bool = True,
    duty_factor: float | None = None,
    stance_height: float | None = None,
    foot_spread: float | None = None,
    coupling: float | None = None,
    amplitude_gain: float | None = None,
    record_interval: float = 0.01,
    dt: float = 1e-3,
    max_tilt: float = 0.5,
    min_height: float = 0.25,
    switch_duration: float = 0.0,
    switch_shape: str = "linear",
    switch_phase: float | None = None,
    servo_gain_scale: float = 1.0,
    friction_epsilon: float = 0.1,
    foot: str | None = None,
    ankle: str | None = None,
    torque_limit: float | None = None,
    reference: str = "cpg",
    zmp_gain: float = 1.0,
    lipm_height: float = 0.5,
    preview_horizon: float = 1.0,
) -> Rollout:
    """Walks the thesis robot with the closed loop of Chapter 4 (Fig. 4.8): at every physics
    step the Kuramoto CPG (eqs. 4.1-4.3) gives toe-tip targets in the hip frames, the leg IK
    (eqs. 3.1-3.15, foot kept parallel to the trunk) turns them into servo references, and
    the dynamics (eq. 3.16, contact eqs. 3.17-3.19) advance; the GIL is released meanwhile.

    The robot starts standing in the nominal stance (toes under the hips), every joint angle
    perturbed by seeded uniform noise of half-width ``reset_noise`` and the trunk moved so that
    the lowest foot corner touches the ground; the same seed gives the same bits.

    **Fell**: after every step, ``|roll| > max_tilt`` or ``|pitch| > max_tilt`` (rad) or the
    trunk centre (the hip plane) lower than ``min_height`` (m) above the ground. Integration
    stops at the first fall (or divergence); the arrays then end at the last sample before it.

    Args:
        gait: ``"crawl"`` (or ``"walk"``), ``"trot"``, ``"pace"`` or ``"bound"`` (Fig. 4.4).
        step_height: toe lift R_z, m, [0, 0.2]. Default: the gait's §4.2 value (crawl 0.025,
            otherwise 0.05).
        step_size: step size B of eq. 5.1, m, [0, 0.5]: the trunk's advance per cycle
            (``v = B f`` without slip); the toes sweep ``duty_factor * B`` in the hip frame.
            Default: crawl 0.1, otherwise 0.2.
        step_frequency: f, Hz, (0, 5]. Default: crawl 0.96, otherwise 1.6.
        duration: simulated time, s, [dt, 600].
        virtual_aid: whether the torsional spring-dampers of §5.4.1 (eq. 5.3) act on the trunk.
        switch_to: gait whose connection matrix replaces the initial one at ``switch_time``
            (§4.3-4.4); phases, amplitudes and the other parameters carry on.
        switch_time: s, [0, duration]; default 4.0 (the thesis's) when ``switch_to`` is given,
            not allowed without it.
        changes: ``(time, {name: value})`` pairs in nondecreasing time order within
            [0, duration], each applied on top of the parameters in force (names: step_height,
            step_size, step_frequency, duty_factor, stance_height, foot_spread, coupling,
            amplitude_gain). The frequency changes at once, the rest smoothly through the
            CPG's amplitude dynamics (Fig. 4.1).
        seed: seed of the initial perturbation, an integer in [0, 2**64).
        reset_noise: half-width of the initial joint-angle noise, rad, [0, 0.05].
        hold_until_locked: the §4.5 start-up hold: toe targets stay at the nominal stance
            until every oscillator phase error is below 0.1 rad (the thesis used it for the
            single-gait runs, not for the transition).
        duty_factor: fraction of the cycle in stance, [0.3, 0.9]. Default: crawl 0.75,
            otherwise 0.5.
        stance_height: hip height above the soles in the nominal stance, m, [0.3, 0.56];
            default 0.5.
        foot_spread: outward lateral toe offset from below the hip, m, [0, 0.2]; default 0.
        coupling: Kuramoto coupling λ of eq. 4.1, rad/s, (0, 50]; default 0.5.
        amplitude_gain: gain of the critically damped amplitude dynamics (eq. 4.2), 1/s,
            (0, 100]; default 10.
        record_interval: sample spacing, s: an integer multiple of ``dt``, at most 1.
        dt: physics time step, s, [1e-6, 0.01].
        max_tilt: fall threshold on |roll| and |pitch|, rad, [0.01, 1.5].
        min_height: fall threshold on the trunk-centre height, m, [0, 1].
        switch_duration: s, [0, 10]. 0: the connection matrix is replaced at once (§4.4);
            otherwise each leg's phase offset moves from the old gait's to the new gait's
            over this time (and the connection matrix of eq. 4.1 with them).
        switch_shape: ``"linear"`` (weight s of the new offsets at switch fraction s) or
            ``"smooth"`` (3s² − 2s³).
        switch_phase: rad, [0, 2π): if given, the switch begins at the first step at or
            after ``switch_time`` at which FL's CPG phase passes this value.
        servo_gain_scale: s > 0 multiplying every joint servo's gains (kp × s, kd × √s, which
            keeps each servo's damping ratio; §3.3 servos); at most the semi-implicit Euler
            bound at ``dt`` (≈ 1.91 at 1 ms; the error gives the bound). Default 1: the
            thesis gains.
        friction_epsilon: slip speed ε of the friction law (eq. 3.18), m/s: at least
            ``0.1 · (friction / 0.8) · (dt / 1 ms)`` (0.1 at the defaults, the default).
        foot: which foot points meet the ground: ``"box"`` (the foot box's 8 corners),
            ``"sole"`` (its 4 lower corners, Fig. 3.8), ``"line"`` (heel and toe on the sole's
            centre line) or ``"point"`` (under the toe tip); default ``"box"``.
        ankle: the ankle drive: ``"stiff"`` (every joint's servo), ``"compliant"`` (kp / 10,
            same damping ratio), ``"limited"`` (±20 N·m) or ``"passive"`` (no actuator);
            default ``"stiff"``.
        torque_limit: every joint servo's torque limit, N·m, [1, 1000]; default 250.
        reference: ``"cpg"`` (the CPG's toe paths alone) or ``"cpg_zmp"``, the hybrid: a ZMP
            reference from the support polygons the CPG's phases imply (the stance feet's
            centres, weighted by stance weights that ramp over 10 % of each stance), turned by
            the LIPM preview controller (Kajita et al. 2003: T = 10 ms, Q_e = 1, R = 1e-6) into
            a horizontal CoM correction that shifts every toe target the opposite way in the
            trunk frame before the IK (``rust/src/gait/zmp_reference.rs``).
        zmp_gain: scale of that correction, [0, 2] (0: the pure CPG's bits); ``"cpg_zmp"`` only.
        lipm_height: the cart-table's CoM height z_c, m, [0.1, 1]; ``"cpg_zmp"`` only.
        preview_horizon: the preview, s, [0.01, 2.5]; ``"cpg_zmp"`` only.

    Raises:
        ValueError: an argument is out of range, NaN or inconsistent; the message starts with
            its name.
    """

def simulate_batch(
    scenarios: Sequence[Mapping[str, Any]], *, num_threads: int = 0
) -> list[Rollout]:
    """Runs one :func:`simulate` per scenario (a dict of its keyword arguments, ``gait``
    included; unknown keys are refused) in parallel on ``num_threads`` Rust threads (0 = one
    per core, at most 256) with the GIL released. Each run owns its state and generator, so
    the rollouts are bit-identical to calling :func:`simulate` one by one, on any thread
    count. Every scenario is validated before any is simulated; a ``ValueError`` names the
    scenario index and the parameter."""

@final
class EnvCoreHandle:
    """One ``QuadTrot-v0`` environment in Rust (episode logic, rewards, fitness, rendering);
    :class:`quadgait_env.QuadTrotEnv` wraps it and documents the observation, reward and
    episode semantics. A new handle is reset with seed 0.

    Args:
        config: environment keywords, types converted by ``quadgait_env.spec.forward``
            (validated here; missing ones take their default).

    Raises:
        ValueError: an invalid keyword, naming it and its range.
    """

    def __new__(cls, config: Mapping[str, Any]) -> EnvCoreHandle: ...
    def reset(
        self, seed: int | None = None, options: Mapping[str, float] | None = None
    ) -> NDArray[np.float64]:
        """Starts an episode and returns its first observation, shape (:data:`OBS_DIM`,).

        Args:
            seed: seeds the episode's generator (joint-angle noise, commanded velocity),
                an integer in [0, 2**64); ``None`` continues the current generator.
            options: ``{"target_velocity": v}`` (m/s, in [0, 1]) commands ``v`` for this
                episode instead of drawing it (the bits of an env with that fixed command).

        Raises:
            ValueError: an unknown option key (the allowed ones listed), a value that is not
                a real number or out of its range; nothing changes.
        """

    def step(
        self, action: ArrayLike
    ) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]:
        """One decision: holds the CPG parameters of ``action`` (normalised to [-1, 1],
        clipped; shape (k,)) for ``decision_steps`` physics steps.

        Returns:
            ``(obs, reward, terminated, truncated, info)``: ``info`` has the
            :data:`STEP_INFO_KEYS` and ``diverged``, plus the episode summary
            (:meth:`summary`) at the episode's end.

        Raises:
            ValueError: wrong shape, NaN/inf (nothing is simulated), or the episode has
                ended (reset first).
        """

    def summary(self) -> dict[str, Any]:
        """The episode summary so far: ``fitness`` (= -return), ``fitness_balance`` (N·m),
        ``fitness_energy`` (J/m), ``fitness_weighted``, ``mean_velocity`` (m/s),
        ``velocity_error`` (m/s), ``cost_of_transport``, ``mean_power`` (W),
        ``target_velocity`` (m/s), ``simulated_time`` (s), ``fell``, ``diverged``."""

    @property
    def done(self) -> bool:
        """Whether the episode has ended (a step then needs a reset)."""

    @property
    def time(self) -> float:
        """Simulated time of the episode, s."""

    def body_placements(self) -> NDArray[np.float64]:
        """World placements of the 17 bodies (:data:`BODY_NAMES` order), shape (17, 12):
        row ``b`` is body ``b``'s 3×4 matrix ``[R | p]`` (rotation world_R_body, position
        in m), row-major."""

    def render(self, width: int, height: int) -> NDArray[np.uint8]:
        """An RGB frame, shape (height, width, 3), from a camera following the trunk, drawn
        by the headless software renderer (no GPU, display or OpenGL).

        Raises:
            ValueError: a size the renderer refuses.
        """

    def qv(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The robot state ``(q, v)``, shapes (23,) and (22,) (module layout)."""

    def copy(self) -> EnvCoreHandle:
        """An independent copy, the episode in progress included (``copy.deepcopy``)."""

    def episode_record(self) -> tuple[list[int], int, tuple[int, int], list[float]]:
        """What rebuilds the episode so far (for pickling): the generator at its reset as
        ``(seed bytes (32), stream, word position as (high, low) 64-bit halves)`` and the
        actions applied since, row-major."""

    def replay(
        self,
        seed: Sequence[int],
        stream: int,
        word_pos: tuple[int, int],
        actions: Sequence[float],
        options: Mapping[str, float] | None = None,
    ) -> None:
        """Rebuilds the episode of :meth:`episode_record` and :meth:`episode_options` (a
        handle of the same keywords) bit for bit.

        Raises:
            ValueError: a malformed record.
        """

    def check_reset_options(self, options: Mapping[str, float] | None = None) -> None:
        """Checks ``options`` as :meth:`reset` would, changing nothing.

        Raises:
            ValueError: as :meth:`reset`.
        """

    def reset_options(self) -> list[tuple[str, float, float, str, str | None]]:
        """The options :meth:`reset` takes: ``(name, low, high, unit, refused)``, bounds
        inclusive, ``refused`` the reason this configuration refuses the option, or None."""

    def episode_options(self) -> list[tuple[str, float]]:
        """What the episode's reset took as given instead of drawing (its options, and its
        curriculum level where a curriculum is on), ``(name, value)`` pairs (for pickling,
        with :meth:`episode_record`)."""

    def privileged(self) -> NDArray[np.float64] | None:
        """The privileged vector of the current state (``privileged_obs``; None when the env
        makes none)."""

@final
class BatchHandle:
    """``num_envs`` ``QuadTrot-v0`` environments stepped in parallel in Rust (rayon, GIL
    released), with Gymnasium's NEXT_STEP autoreset; wrapped by
    :class:`quadgait_env.QuadTrotVectorEnv` and the SB3 adapter. Sub-env ``i`` gives the same
    bits as an :class:`EnvCoreHandle` with the same seeds, on any number of threads.

    Args:
        config: environment keywords (as for :class:`EnvCoreHandle`).
        num_envs: number of sub-environments, >= 1.
        num_threads: worker threads (0 = one per core).

    Raises:
        ValueError: an invalid configuration entry, ``num_envs`` or ``num_threads``.
    """

    def __new__(cls, config: Mapping[str, Any], num_envs: int, num_threads: int) -> BatchHandle: ...
    def reset(self, seeds: Sequence[int] | None = None) -> NDArray[np.float64]:
        """Resets every sub-env (sub-env ``i`` with ``seeds[i]``, or continuing its
        generator) and returns the observations, shape (num_envs, :data:`OBS_DIM`).

        Raises:
            ValueError: ``seeds`` does not have ``num_envs`` entries.
        """

    def step(
        self, actions: NDArray[np.float64]
    ) -> tuple[
        NDArray[np.float64],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        NDArray[np.float64],
        NDArray[np.bool_],
    ]:
        """Steps every sub-env with its row of ``actions`` (C-contiguous float64, shape
        (num_envs, k), normalised to [-1, 1]); a sub-env whose episode ended at the previous
        step is reset instead (its action ignored, reward 0, not done).

        Returns:
            ``(obs (n, OBS_DIM), rewards (n,), terminated (n,), truncated (n,), terms (n, 7),
            was_reset (n,))``; the columns of ``terms`` are the :data:`STEP_INFO_KEYS`, then
            ``diverged`` as 0/1.

        Raises:
            ValueError: wrong shape, not C-contiguous float64, or NaN/inf (checked before
                any sub-env is stepped).
        """

    def privileged(self) -> NDArray[np.float64]:
        """The sub-envs' privileged vectors after the last reset or step, shape (num_envs,
        privileged_dim) (no columns when the env makes none)."""

    def reset_finished(self) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Resets at once the sub-envs whose episode ended at the last step (the same-step
        reset of Stable-Baselines3), continuing their generators: ``(obs (n, OBS_DIM),
        reset_mask (n,))``. Their next step is then a normal one."""

    def summary(self, i: int) -> dict[str, Any]:
        """The episode summary of sub-env ``i`` (keys of :meth:`EnvCoreHandle.summary`),
        valid right after its episode ended.

        Raises:
            ValueError: ``i`` out of range.
        """

@final
class QuadCpgHandle:
    """One ``QuadCPG-v0`` environment in Rust; :class:`quadgait_env.envs.quadcpg.QuadCPGEnv`
    wraps it and documents its semantics. A new handle is reset with seed 0.

    Args:
        config: ``QuadCPG-v0`` keywords, types converted by ``quadgait_env.spec.forward``.

    Raises:
        ValueError: an invalid keyword, naming it and its range.
    """

    def __new__(cls, config: Mapping[str, Any]) -> QuadCpgHandle: ...
    def reset(
        self, seed: int | None = None, options: Mapping[str, float] | None = None
    ) -> NDArray[np.float64]:
        """Starts an episode and returns its first observation.

        Args:
            seed: seeds the episode's generator (joint noise, commands, randomisation,
                pushes, observation noise), an integer in [0, 2**64); ``None`` continues it.
                A seeded reset starts the curriculum at level 0.
            options: for this episode, ``command_velocity`` (m/s, [0, 1]) and
                ``command_yaw_rate`` (rad/s, [-1, 1]) instead of drawing them (the bits of an
                env with that fixed command), and, with a curriculum, ``terrain_level``
                (integer in [0, curriculum_levels - 1]) instead of the curriculum's rule.

        Raises:
            ValueError: an unknown option key (the allowed ones listed), a value that is not
                a real number or out of its range, or a level without a curriculum; nothing
                changes.
        """

    @property
    def level(self) -> int:
        """The episode's curriculum level (0 without a curriculum)."""

    def step(
        self, action: ArrayLike
    ) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]:
        """One control step with ``action`` (normalised to [-1, 1], clipped; shape (k,)).

        Returns:
            ``(obs, reward, terminated, truncated, info)``: ``info`` has the
            :data:`QUADCPG_STEP_INFO_KEYS` and ``diverged``, plus the
            :data:`QUADCPG_SUMMARY_KEYS` at the episode's end.

        Raises:
            ValueError: wrong shape or NaN/inf (the state is unchanged), or the episode has
                ended (reset first).
        """

    def summary(self) -> dict[str, Any]:
        """The episode summary so far: the :data:`QUADCPG_SUMMARY_KEYS` and ``fell``."""

    @property
    def done(self) -> bool:
        """Whether the episode has ended."""

    @property
    def time(self) -> float:
        """Simulated time of the robot state, s."""

    def render(self, width: int, height: int) -> NDArray[np.uint8]:
        """An RGB frame, shape (height, width, 3), from a camera following the trunk (the
        headless software renderer).

        Raises:
            ValueError: a size the renderer refuses.
        """

    def qv(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The robot state ``(q, v)``, shapes (23,) and (22,) (module layout)."""

    def copy(self) -> QuadCpgHandle:
        """An independent copy, the episode in progress included."""

    def episode_record(self) -> tuple[list[int], int, tuple[int, int], list[float]]:
        """What rebuilds the episode so far (for pickling): the generator at its reset as
        ``(seed bytes (32), stream, word position as (high, low) 64-bit halves)`` and the
        actions applied since, row-major."""

    def replay(
        self,
        seed: Sequence[int],
        stream: int,
        word_pos: tuple[int, int],
        actions: Sequence[float],
        options: Mapping[str, float] | None = None,
    ) -> None:
        """Rebuilds the episode of :meth:`episode_record` and :meth:`episode_options` (a
        handle of the same keywords) bit for bit.

        Raises:
            ValueError: a malformed record.
        """

    def check_reset_options(self, options: Mapping[str, float] | None = None) -> None:
        """Checks ``options`` as :meth:`reset` would, changing nothing.

        Raises:
            ValueError: as :meth:`reset`.
        """

    def reset_options(self) -> list[tuple[str, float, float, str, str | None]]:
        """The options :meth:`reset` takes: ``(name, low, high, unit, refused)``, bounds
        inclusive, ``refused`` the reason this configuration refuses the option, or None."""

    def episode_options(self) -> list[tuple[str, float]]:
        """What the episode's reset took as given instead of drawing (its options, and its
        curriculum level where a curriculum is on), ``(name, value)`` pairs (for pickling,
        with :meth:`episode_record`)."""

    def privileged(self) -> NDArray[np.float64] | None:
        """The privileged vector of the current state (``privileged_obs``; None when the env
        makes none)."""

@final
class QuadCpgBatchHandle:
    """``num_envs`` ``QuadCPG-v0`` environments stepped in parallel in Rust (rayon, GIL
    released) with NEXT_STEP autoreset; wrapped by
    :class:`quadgait_env.envs.quadcpg_vector.QuadCPGVectorEnv` and the SB3 adapter. Sub-env
    ``i`` gives the same bits as a :class:`QuadCpgHandle` with the same seeds, on any number
    of threads.

    Args:
        config: ``QuadCPG-v0`` keywords (as for :class:`QuadCpgHandle`).
        num_envs: number of sub-environments, >= 1.
        num_threads: worker threads (0 = one per core).

    Raises:
        ValueError: an invalid keyword, ``num_envs`` or ``num_threads``.
    """

    def __new__(
        cls, config: Mapping[str, Any], num_envs: int, num_threads: int
    ) -> QuadCpgBatchHandle: ...
    def reset(self, seeds: Sequence[int] | None = None) -> NDArray[np.float64]:
        """Resets every sub-env (sub-env ``i`` with ``seeds[i]``, or continuing its
        generator) and returns the observations, shape (num_envs, observation_dim).

        Raises:
            ValueError: ``seeds`` does not have ``num_envs`` entries.
        """

    def step(
        self, actions: NDArray[np.float64]
    ) -> tuple[
        NDArray[np.float64],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        NDArray[np.float64],
        NDArray[np.bool_],
    ]:
        """Steps every sub-env with its row of ``actions`` (C-contiguous float64, shape
        (num_envs, k)); a sub-env whose episode ended at the previous step is reset instead
        (its action ignored, reward 0, not done).

        Returns:
            ``(obs, rewards, terminated, truncated, terms, was_reset)``; the columns of
            ``terms`` (n, 18) are the :data:`QUADCPG_STEP_INFO_KEYS` (``fell`` as 0/1), then
            ``diverged`` as 0/1.

        Raises:
            ValueError: wrong shape, not C-contiguous float64, or NaN/inf (checked before
                any sub-env is stepped).
        """

    def privileged(self) -> NDArray[np.float64]:
        """The sub-envs' privileged vectors after the last reset or step, shape (num_envs,
        privileged_dim) (no columns when the env makes none)."""

    def reset_finished(self) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Resets at once the sub-envs whose episode ended at the last step (same-step reset):
        ``(obs, reset_mask)``."""

    def summary(self, i: int) -> dict[str, Any]:
        """The episode summary of sub-env ``i`` (the :data:`QUADCPG_SUMMARY_KEYS`), valid
        right after its episode ended.

        Raises:
            ValueError: ``i`` out of range.
        """

def simd_backend() -> tuple[str, int]:
    """The physics backend and the environments a batch steps per lane group: ``("off", 1)``
    (scalar) or the SIMD instruction set (``"baseline"``, ``"avx2"``, ``"avx512"``) from the
    environment variable ``QUADGAIT_SIMD`` (``auto`` by default: AVX2 where the CPU has it),
    with 4 or 8 environments per group, or 1 with ``QUADGAIT_LAYOUT=legs`` (each environment
    alone, its four legs in the lanes). Every backend and layout gives the same bits.

    Raises:
        ValueError: ``QUADGAIT_SIMD`` names no backend, or one this CPU lacks, or
            ``QUADGAIT_LAYOUT`` is not ``auto``, ``envs`` or ``legs``.
    """

def evaluate_groups(
    groups: Sequence[tuple[Mapping[str, Any], NDArray[np.float64], Sequence[int], bool]],
    num_threads: int,
    env_id: str = "QuadTrot-v0",
) -> list[list[dict[str, Any]]]:
    """Runs groups of constant-action episodes as one batch: each group is ``(config, actions,
    seeds, physical)``, one whole episode per row of ``actions`` (float64, shape (n, k),
    normalised to [-1, 1], or with ``physical`` CPG parameters in physical units, used exactly
    as given and clipped to the action bounds) with the action held constant, episode ``i``
    reset with ``seeds[i]``; all groups' episodes share the ``num_threads`` workers (0 = one
    per core, at most 256) and the lock-step SIMD lanes, with the GIL released; bit for bit
    what :class:`EnvCoreHandle` episodes give alone. Checks for signals every 50 ms (Ctrl-C raises
    ``KeyboardInterrupt``). ``env_id`` is ``"QuadTrot-v0"`` or ``"QuadCPG-v0"`` (whose configs
    are its keywords and whose actions must be normalised).

    Returns:
        One list of episode summaries per group, in row order (the env's summary keys).

    Raises:
        ValueError: a group's shape mismatch with its seeds, NaN/inf or an invalid
            configuration.
    """
