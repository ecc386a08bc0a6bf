//! The keyword spec of `QuadCPG-v0` ([`KEYWORDS`], read by `quadgait_env.spec` like
//! `QuadTrot-v0`'s; [`crate::task::quadcpg::build_config`] reads values against it). The
//! model, contact, servo, fall and coupling keywords are the common entries both envs list
//! (`crate::task::common::DT` …) and the terrain, push, randomisation and noise keywords
//! those of [`PERTURBATION_KEYWORDS`], read by the same code.

use crate::task::common::{
    concat, find, flag, numeric, pair, Keyword, Kind, CONTACT_DAMPING, CONTACT_STIFFNESS,
    CPG_COUPLING, DT, FALL_HEIGHT, FALL_TILT, FRICTION, FRICTION_EPSILON, GAIT,
    PERTURBATION_KEYWORDS, PHYSICS_KEYWORDS, RESET_NOISE, SERVO_GAIN_SCALE, SLIP_STIFFNESS,
};

use super::reward::RewardWeights;

const F: Kind = Kind::Float;

/// Highest oscillator frequency, Hz: the range of [`crate::gait::cpg::CpgParams`]'s
/// `step_frequency`.
pub const MAX_FREQUENCY: f64 = 5.0;
/// Range `command_velocity` accepts, m/s.
pub const COMMAND_VELOCITY_RANGE: (f64, f64) = (0.0, 1.0);
/// Most points per axis of the height scan.
pub const MAX_SCAN_POINTS: f64 = 41.0;
/// Most curriculum levels.
pub const MAX_LEVELS: f64 = 20.0;
/// Range `command_yaw_rate` accepts, rad/s.
pub const COMMAND_YAW_RATE_RANGE: (f64, f64) = (-1.0, 1.0);

/// The task's own keywords and the shared ones it reads, in documentation order.
const TASK_KEYWORDS: [Keyword; 39] = [
    numeric(
        "control_frequency",
        F,
        50.0,
        0.1,
        1000.0,
        "Hz",
        "policy rate; 1 / (control_frequency · dt) must be an integer number of physics steps",
    ),
    numeric(
        "episode_duration",
        F,
        20.0,
        1e-3,
        600.0,
        "s",
        "episode length T, a multiple of the control interval",
    ),
    DT,
    GAIT,
    CPG_COUPLING,
    pair(
        "command_velocity",
        (0.1, 0.5),
        COMMAND_VELOCITY_RANGE.0,
        COMMAND_VELOCITY_RANGE.1,
        "m/s",
        "commanded forward velocity, or (low, high) drawn uniformly per reset",
    ),
    pair(
        "command_yaw_rate",
        (-0.2, 0.2),
        COMMAND_YAW_RATE_RANGE.0,
        COMMAND_YAW_RATE_RANGE.1,
        "rad/s",
        "commanded yaw rate, or (low, high) drawn uniformly per reset",
    ),
    numeric(
        "base_frequency",
        F,
        1.2,
        0.01,
        MAX_FREQUENCY,
        "Hz",
        "centre of every leg's oscillator frequency f_i = base + a_i · offset (eq. 4.1)",
    ),
    numeric(
        "frequency_offset",
        F,
        1.0,
        0.0,
        MAX_FREQUENCY,
        "Hz",
        "half-width of the per-leg frequency range; base ± offset must lie in (0, 5] Hz",
    ),
    pair(
        "step_length",
        (0.0, 0.4),
        0.0,
        0.5,
        "m",
        "range of the per-leg stride B (eq. 5.1; r_x targets duty · B / 2), or one value",
    ),
    pair(
        "step_height",
        (0.0, 0.1),
        0.0,
        0.2,
        "m",
        "range of the per-leg toe lift R_z (eq. 4.2), or one value",
    ),
    numeric(
        "residual_toe",
        F,
        0.0,
        0.0,
        0.1,
        "m",
        "0: off; > 0 adds 12 actions, a toe offset per leg (x, y, z, hip frame) in ±residual_toe",
    ),
    numeric(
        "tracking_weight",
        F,
        RewardWeights::DEFAULT.tracking,
        0.0,
        1e3,
        "1/s",
        "w_t: reward w_t Δt · ½[exp(−(e_v/σ_v)²) + exp(−(e_ω/σ_ω)²)] per control step",
    ),
    numeric(
        "energy_weight",
        F,
        RewardWeights::DEFAULT.energy,
        0.0,
        1e3,
        "1/s",
        "w_e: cost w_e Δt · min(E / (m g max(v_cmd, 0.1) Δt), 5) per control step",
    ),
    numeric(
        "balance_weight",
        F,
        RewardWeights::DEFAULT.balance,
        0.0,
        1e3,
        "1/s",
        "w_b: cost w_b Δt · min(mean[(φ²+θ²)/0.1² + (ω_x²+ω_y²)/1²], 4) per control step",
    ),
    numeric(
        "alive_weight",
        F,
        RewardWeights::DEFAULT.alive,
        0.0,
        1e3,
        "1/s",
        "w_a: reward w_a Δt per control step",
    ),
    numeric(
        "fall_penalty",
        F,
        RewardWeights::DEFAULT.fall_penalty,
        0.0,
        1e6,
        "-",
        "a fall at step k adds N r_min − k r_max − fall_penalty (below every complete return)",
    ),
    numeric(
        "velocity_sigma",
        F,
        RewardWeights::DEFAULT.velocity_sigma,
        0.01,
        10.0,
        "m/s",
        "σ_v, width of the velocity-tracking kernel",
    ),
    numeric(
        "yaw_rate_sigma",
        F,
        RewardWeights::DEFAULT.yaw_rate_sigma,
        0.01,
        10.0,
        "rad/s",
        "σ_ω, width of the yaw-rate-tracking kernel",
    ),
    numeric(
        "tracking_window",
        F,
        1.0,
        0.0,
        10.0,
        "s",
        "the tracking term scores velocity and yaw rate over this trailing window (0: one step)",
    ),
    flag(
        "virtual_aid",
        false,
        "the §5.4.1 spring-dampers on trunk roll/pitch/yaw (off: the robot can fall)",
    ),
    flag(
        "privileged_observation",
        false,
        "append base linear velocity (3, trunk frame) and trunk height above the terrain (1)",
    ),
    flag(
        "height_scan",
        false,
        "append trunk height minus terrain height at a grid of points in the trunk's yaw frame",
    ),
    numeric(
        "height_scan_nx",
        F,
        11.0,
        1.0,
        MAX_SCAN_POINTS,
        "-",
        "height scan: points along the heading (integer), centred on the trunk",
    ),
    numeric(
        "height_scan_ny",
        F,
        7.0,
        1.0,
        MAX_SCAN_POINTS,
        "-",
        "height scan: points across the heading (integer), centred on the trunk",
    ),
    numeric(
        "height_scan_spacing",
        F,
        0.2,
        0.02,
        0.5,
        "m",
        "height scan: distance between neighbouring points (default grid 2.0 m × 1.2 m)",
    ),
    flag(
        "privileged_obs",
        false,
        "a privileged vector for an asymmetric critic beside the observation, never in it",
    ),
    flag(
        "terrain_curriculum",
        false,
        "levels of the terrain's kind side by side along y, its magnitude 0 → keyword value",
    ),
    flag(
        "command_curriculum",
        false,
        "the command_velocity range widens with the level from command_curriculum_start",
    ),
    numeric(
        "curriculum_levels",
        F,
        10.0,
        2.0,
        MAX_LEVELS,
        "-",
        "levels L of the curricula (integer); a level rises or falls by the distance walked",
    ),
    pair(
        "command_curriculum_start",
        (0.2, 0.3),
        COMMAND_VELOCITY_RANGE.0,
        COMMAND_VELOCITY_RANGE.1,
        "m/s",
        "command_curriculum: the command_velocity range at level 0 (within command_velocity)",
    ),
    RESET_NOISE,
    FALL_TILT,
    FALL_HEIGHT,
    CONTACT_STIFFNESS,
    CONTACT_DAMPING,
    FRICTION,
    SLIP_STIFFNESS,
    FRICTION_EPSILON,
];

/// Every `QuadCPG-v0` keyword, in documentation order (the last ones shared with
/// `QuadTrot-v0`: `servo_gain_scale`, [`PERTURBATION_KEYWORDS`] and [`PHYSICS_KEYWORDS`]).
pub const KEYWORDS: [Keyword; 65] = concat(
    concat::<40, 17, 57>(
        concat::<39, 1, 40>(TASK_KEYWORDS, [SERVO_GAIN_SCALE]),
        PERTURBATION_KEYWORDS,
    ),
    PHYSICS_KEYWORDS,
);

/// Looks a keyword up by name.
pub fn keyword(name: &str) -> Option<&'static Keyword> {
    find(&KEYWORDS, name)
}
