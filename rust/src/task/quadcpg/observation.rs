//! The observation of `QuadCPG-v0`: what a real robot senses (no position, no linear
//! velocity, no height unless `privileged_observation`), its [`observation_layout`],
//! [`observation_bounds`] and the writer [`write_observation`].
//!
//! | block | size | unit |
//! |---|---|---|
//! | `command` | 2 | commanded forward velocity m/s, yaw rate rad/s |
//! | `roll_pitch` | 2 | trunk roll, pitch (Z-Y-X Euler angles), rad |
//! | `base_angular_velocity` | 3 | trunk frame, rad/s |
//! | `joint_angles` | 16 | rad, simulator joint order |
//! | `joint_velocities` | 16 | rad/s |
//! | `cpg_phase_sin`, `cpg_phase_cos` | 4 + 4 | sin, cos of the oscillator phases θ_i |
//! | `cpg_frequency` | 4 | each leg's oscillator frequency `omega_i / 2pi`, Hz |
//! | `foot_contact` | 4 | any corner of the foot touching, 0/1 |
//! | `previous_action` | 12 or 24 | the last action, clipped to [−1, 1] (0 after a reset) |
//! | `base_linear_velocity` | 3 | privileged only: trunk frame, m/s |
//! | `trunk_height` | 1 | privileged only: trunk centre above the ground under it, m |
//! | `height_scan` | nx · ny | `height_scan` only: trunk height minus terrain height, m ([`crate::task::quadcpg::ScanGrid`]) |
//!
//! Legs are in the order FL, FR, HL, HR. Observation noise (Gaussian, `observation_noise` in
//! each block's units, drawn per control step) is added to the sensed blocks — roll/pitch,
//! angular velocity, joint angles and rates, the `privileged_observation` blocks and the
//! height scan — and kept inside the bounds. Unbounded quantities are clamped to
//! ±[`OBS_LIMIT`].
//!
//! With `privileged_obs`, the env also writes the *privileged vector* an asymmetric critic
//! may see ([`privileged_layout`], [`write_privileged`]); it is never part of the observation
//! (the policy's input), and carries no noise:
//!
//! | block | size | unit |
//! |---|---|---|
//! | `base_linear_velocity` | 3 | trunk frame, m/s |
//! | `trunk_height` | 1 | trunk centre above the ground under it, m |
//! | `foot_vertical_force` | 4 | per foot, the vertical (world z) ground reaction of the last physics step summed over its 8 corners, N (the normal force on level ground) |
//! | `height_scan` | nx · ny | the height scan of the `height_scan_*` grid (whether or not `height_scan` is on), m |
//! | `model_parameters` | 4 | the model in use, as the randomisation draws it: trunk mass kg, friction coefficient, servo gain scale (kp / the configured kp), contact stiffness N/m |

use std::f64::consts::{FRAC_PI_2, PI};

use crate::physics::model::{FOOT_POINTS, N_LEGS};
use crate::physics::transcendental::sin_cos;
use crate::task::common::{Robot, OBS_LIMIT};

use super::config::QuadCpgConfig;
use super::outcome::Command;
use super::spec::{COMMAND_VELOCITY_RANGE, COMMAND_YAW_RATE_RANGE, MAX_FREQUENCY};

/// The observation's blocks in order, (name, size), for `c`.
pub fn observation_layout(c: &QuadCpgConfig) -> Vec<(&'static str, usize)> {
    let mut l = vec![
        ("command", 2),
        ("roll_pitch", 2),
        ("base_angular_velocity", 3),
        ("joint_angles", 16),
        ("joint_velocities", 16),
        ("cpg_phase_sin", 4),
        ("cpg_phase_cos", 4),
        ("cpg_frequency", 4),
        ("foot_contact", 4),
        ("previous_action", c.action_dim()),
    ];
    if c.privileged_observation {
        l.push(("base_linear_velocity", 3));
        l.push(("trunk_height", 1));
    }
    if c.height_scan {
        l.push(("height_scan", c.scan.len()));
    }
    l
}

/// The privileged vector's blocks in order, (name, size), for `c` (empty without
/// `privileged_obs`; module docs).
pub fn privileged_layout(c: &QuadCpgConfig) -> Vec<(&'static str, usize)> {
    if !c.privileged_obs {
        return Vec::new();
    }
    vec![
        ("base_linear_velocity", 3),
        ("trunk_height", 1),
        ("foot_vertical_force", N_LEGS),
        ("height_scan", c.scan.len()),
        ("model_parameters", 4),
    ]
}

/// Number of privileged components for `c` (0 without `privileged_obs`).
pub fn privileged_dim(c: &QuadCpgConfig) -> usize {
    privileged_layout(c).iter().map(|(_, n)| n).sum()
}

/// Writes the privileged vector of `robot` into `out` ([`privileged_dim`] entries; module
/// docs for the layout), noise-free, each entry clamped to ±[`OBS_LIMIT`].
pub fn write_privileged(out: &mut [f64], c: &QuadCpgConfig, robot: &Robot) {
    let (s, model) = (&robot.state, &robot.model);
    let p = s.base_position;
    out[0..3].copy_from_slice(s.base_linear_velocity.as_slice());
    out[3] = p.z - model.terrain.height(p.x, p.y);
    for l in 0..N_LEGS {
        // The vertical component: the contact forces are the last physics step's outputs,
        // the same bits whichever way it was stepped, while the points they acted at are
        // not kept by the lock-step lanes.
        out[4 + l] = robot.data.contact_force[FOOT_POINTS * l..FOOT_POINTS * (l + 1)]
            .iter()
            .map(|f| f.z)
            .sum();
    }
    let n = c.scan.len();
    let yaw = s.roll_pitch_yaw()[2];
    c.scan
        .write(&mut out[8..8 + n], &model.terrain, [p.x, p.y, p.z], yaw);
    let (m, base) = (&model.params, &robot.base_model.params);
    out[8 + n] = m.robot.trunk_mass;
    out[9 + n] = m.contact.friction;
    out[10 + n] = m.servo.kp[0] / base.servo.kp[0];
    out[11 + n] = m.contact.stiffness;
    for x in out.iter_mut() {
        *x = x.clamp(-OBS_LIMIT, OBS_LIMIT);
    }
}

/// Number of observation components for `c` (the sizes of [`observation_layout`]).
pub fn observation_dim(c: &QuadCpgConfig) -> usize {
    observation_layout(c).iter().map(|(_, n)| n).sum()
}

/// Start of the sensed blocks roll_pitch … joint_velocities.
const SENSED: std::ops::Range<usize> = 2..39;
/// Start of the previous action.
const PREVIOUS: usize = 55;

/// Lower and upper bound of every component for `c`: the ranges the command keywords accept
/// ([0, 1] m/s, [−1, 1] rad/s) and (0, [`MAX_FREQUENCY`]] Hz for the oscillator frequencies —
/// the keywords' ranges rather than this configuration's, so that no bound is degenerate when
/// a command or the frequency is fixed (Gymnasium warns on low == high) —, the Euler-angle
/// ranges, ±[`OBS_LIMIT`] for rates, joints, velocities and height, ±1 for sin/cos and the
/// action, 0/1 for contacts.
pub fn observation_bounds(c: &QuadCpgConfig) -> (Vec<f64>, Vec<f64>) {
    let n = observation_dim(c);
    let (mut low, mut high) = (vec![0.0; n], vec![0.0; n]);
    let mut set = |range: std::ops::Range<usize>, lo: f64, hi: f64| {
        low[range.clone()].fill(lo);
        high[range].fill(hi);
    };
    set(0..1, COMMAND_VELOCITY_RANGE.0, COMMAND_VELOCITY_RANGE.1);
    set(1..2, COMMAND_YAW_RATE_RANGE.0, COMMAND_YAW_RATE_RANGE.1);
    set(2..3, -PI, PI);
    set(3..4, -FRAC_PI_2, FRAC_PI_2);
    set(4..39, -OBS_LIMIT, OBS_LIMIT);
    set(39..47, -1.0, 1.0);
    set(47..51, 0.0, MAX_FREQUENCY);
    set(51..55, 0.0, 1.0);
    set(PREVIOUS..PREVIOUS + c.action_dim(), -1.0, 1.0);
    set(PREVIOUS + c.action_dim()..n, -OBS_LIMIT, OBS_LIMIT);
    (low, high)
}

/// The indices that carry sensor noise (see the module docs): the sensed blocks, then
/// every block after the previous action.
pub fn noisy(c: &QuadCpgConfig) -> impl Iterator<Item = usize> {
    let appended = PREVIOUS + c.action_dim()..observation_dim(c);
    SENSED.chain(appended)
}

/// Writes the observation of `robot` under `command`, after `previous_action` (clipped), into
/// `out` ([`observation_dim`] entries; module docs for the layout), with the sensor `noise`
/// of the step, if observation noise is on.
pub fn write_observation(
    out: &mut [f64],
    c: &QuadCpgConfig,
    robot: &Robot,
    command: Command,
    previous_action: &[f64],
    noise: Option<&[f64]>,
) {
    let s = &robot.state;
    let cpg = &robot.walker.cpg;
    let (v, w) = (command.velocity, command.yaw_rate);
    out[0] = v;
    out[1] = w;
    let [roll, pitch, yaw] = s.roll_pitch_yaw();
    out[2] = roll;
    out[3] = pitch;
    out[4..7].copy_from_slice(s.base_angular_velocity.as_slice());
    out[7..23].copy_from_slice(&s.joint_positions);
    out[23..39].copy_from_slice(&s.joint_velocities);
    let phases = cpg.phases();
    let frequency = cpg.leg_frequencies();
    for l in 0..N_LEGS {
        let (sn, cs) = sin_cos(phases[l]);
        out[39 + l] = sn;
        out[43 + l] = cs;
        out[47 + l] = frequency[l];
        let touching = s.contact.active[FOOT_POINTS * l..FOOT_POINTS * (l + 1)]
            .iter()
            .any(|a| *a);
        out[51 + l] = if touching { 1.0 } else { 0.0 };
    }
    let k = c.action_dim();
    out[PREVIOUS..PREVIOUS + k].copy_from_slice(previous_action);
    let mut p = PREVIOUS + k;
    if c.privileged_observation {
        out[p..p + 3].copy_from_slice(s.base_linear_velocity.as_slice());
        let ground = robot
            .model
            .terrain
            .height(s.base_position.x, s.base_position.y);
        out[p + 3] = s.base_position.z - ground;
        p += 4;
    }
    if c.height_scan {
        let b = s.base_position;
        let n = c.scan.len();
        c.scan.write(
            &mut out[p..p + n],
            &robot.model.terrain,
            [b.x, b.y, b.z],
            yaw,
        );
    }
    for i in noisy(c) {
        out[i] = out[i].clamp(-OBS_LIMIT, OBS_LIMIT);
    }
    if let Some(noise) = noise {
        let (low, high) = observation_bounds(c);
        for i in noisy(c) {
            out[i] = (out[i] + noise[i]).clamp(low[i], high[i]);
        }
    }
}
