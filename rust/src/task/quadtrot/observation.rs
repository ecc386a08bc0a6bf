//! The observation of `QuadTrot-v0`: its layout ([`OBSERVATION_LAYOUT`], read by the Python
//! side), bounds and the writer [`write_observation`].

use crate::gait::closed_loop::Walker;
use crate::physics::model::{FOOT_POINTS, N_LEGS};
use crate::physics::state::State;
use crate::physics::transcendental::sin_cos;
use crate::task::common::OBS_LIMIT;

/// The observation's blocks in order: (name, size). Sizes sum to [`OBS_DIM`].
pub const OBSERVATION_LAYOUT: [(&str, usize); 11] = [
    ("target_velocity", 1),
    ("roll_pitch_yaw", 3),
    ("base_angular_velocity", 3),
    ("base_linear_velocity", 3),
    ("trunk_height", 1),
    ("joint_angles", 16),
    ("joint_velocities", 16),
    ("cpg_phase_sin", 4),
    ("cpg_phase_cos", 4),
    ("foot_contact", 4),
    ("cpg_params", 6),
];

/// Number of observation components (see [`write_observation`]).
pub const OBS_DIM: usize = 61;

/// Observation components clamped to ±[`OBS_LIMIT`].
const OBS_UNBOUNDED: std::ops::Range<usize> = 4..43;

/// Lower and upper bound of every observation component (see [`write_observation`]):
/// the commanded-velocity range of [`crate::task::quadtrot::QuadTrotConfig::validate`], the ranges of the Z-Y-X Euler
/// angles, ±1 for sin/cos, 0/1 contact flags, the ranges [`crate::gait::cpg::CpgParams::validate`] accepts for
/// the CPG parameters, and ±[`OBS_LIMIT`] for the rest.
pub fn observation_bounds() -> ([f64; OBS_DIM], [f64; OBS_DIM]) {
    use std::f64::consts::{FRAC_PI_2, PI};
    let mut low = [0.0; OBS_DIM];
    let mut high = [0.0; OBS_DIM];
    let ranges: [(std::ops::Range<usize>, f64, f64); 13] = [
        (0..1, 0.0, 1.0),
        (1..2, -PI, PI),
        (2..3, -FRAC_PI_2, FRAC_PI_2),
        (3..4, -PI, PI),
        (OBS_UNBOUNDED, -OBS_LIMIT, OBS_LIMIT),
        (43..51, -1.0, 1.0),
        (51..55, 0.0, 1.0),
        (55..56, 0.0, 0.2),
        (56..57, 0.0, 5.0),
        (57..58, 0.0, 0.5),
        (58..59, 0.3, 0.56),
        (59..60, 0.3, 0.9),
        (60..61, 0.0, 0.2),
    ];
    for (range, lo, hi) in ranges {
        low[range.clone()].fill(lo);
        high[range].fill(hi);
    }
    (low, high)
}

/// Writes the observation of the robot in state `s` under `walker`, commanded to walk at
/// `target_velocity` (m/s), into `out` ([`OBS_DIM`] entries), with the sensor `noise` of
/// the step, if observation noise is on:
///
/// | index | meaning | unit |
/// |---|---|---|
/// | 0 | commanded velocity | m/s |
/// | 1–3 | trunk roll, pitch, yaw | rad |
/// | 4–6 | trunk angular velocity, base frame | rad/s |
/// | 7–9 | trunk linear velocity, base frame | m/s |
/// | 10 | trunk centre height | m |
/// | 11–26 | joint angles (simulator order) | rad |
/// | 27–42 | joint rates | rad/s |
/// | 43–46 | sin of the CPG phases (FL, FR, HL, HR) | – |
/// | 47–50 | cos of the CPG phases | – |
/// | 51–54 | foot contact flags (any foot corner touching) | 0/1 |
/// | 55–60 | CPG step height (m), step frequency (Hz), step size (m), stance height (m), duty factor, foot spread (m) | |
///
/// Components 4–42 are clamped to ±[`OBS_LIMIT`] (see [`observation_bounds`]).
pub fn write_observation(
    out: &mut [f64],
    s: &State,
    walker: &Walker,
    target_velocity: f64,
    noise: Option<&[f64; OBS_DIM]>,
) {
    out[0] = target_velocity;
    out[1..4].copy_from_slice(&s.roll_pitch_yaw());
    out[4..7].copy_from_slice(s.base_angular_velocity.as_slice());
    out[7..10].copy_from_slice(s.base_linear_velocity.as_slice());
    out[10] = s.base_position.z;
    out[11..27].copy_from_slice(&s.joint_positions);
    out[27..43].copy_from_slice(&s.joint_velocities);
    let phases = walker.cpg.phases();
    for l in 0..N_LEGS {
        let (sn, cs) = sin_cos(phases[l]);
        out[43 + l] = sn;
        out[47 + l] = cs;
        let touching = s.contact.active[FOOT_POINTS * l..FOOT_POINTS * (l + 1)]
            .iter()
            .any(|a| *a);
        out[51 + l] = if touching { 1.0 } else { 0.0 };
    }
    let p = walker.cpg.params();
    out[55..61].copy_from_slice(&[
        p.step_height,
        p.step_frequency,
        p.step_size,
        p.stance_height,
        p.duty_factor,
        p.foot_spread,
    ]);
    for x in &mut out[OBS_UNBOUNDED] {
        *x = x.clamp(-OBS_LIMIT, OBS_LIMIT);
    }
    if let Some(noise) = noise {
        // Sensor noise on the sensed components 1–42, kept inside the declared bounds.
        let (low, high) = observation_bounds();
        for i in 1..43 {
            out[i] = (out[i] + noise[i]).clamp(low[i], high[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::cpg::CpgParams;
    #[test]
    fn the_layout_covers_the_observation() {
        assert_eq!(
            OBSERVATION_LAYOUT.iter().map(|(_, n)| n).sum::<usize>(),
            OBS_DIM
        );
    }

    #[test]
    fn observation_bounds_of_the_cpg_parameters_are_the_validated_ranges() {
        let (low, high) = observation_bounds();
        type Setter = fn(&mut CpgParams, f64);
        let fields: [(usize, Setter); 6] = [
            (55, |p, v| p.step_height = v),
            (56, |p, v| p.step_frequency = v),
            (57, |p, v| p.step_size = v),
            (58, |p, v| p.stance_height = v),
            (59, |p, v| p.duty_factor = v),
            (60, |p, v| p.foot_spread = v),
        ];
        for (i, set) in fields {
            let with = |v: f64| {
                let mut p = CpgParams::TROT;
                set(&mut p, v);
                p.validate()
            };
            assert!(with(high[i]).is_ok(), "component {i}");
            assert!(with(high[i] + 1e-9).is_err(), "component {i}");
            assert!(with(low[i] - 1e-9).is_err(), "component {i}");
        }
    }
}
