//! Kuramoto central pattern generator and toe-tip references (thesis
//! §2.2.2.1.2.1 and Chapter 4, eqs. (4.1)–(4.3), Figs. 4.2–4.8).
//!
//! Four phase oscillators, one per leg in the order FL=0, FR=1, HL=2, HR=3,
//! are coupled all-to-all through eq. (4.1) and lock at the phase pattern of
//! a [`Gait`]. Each leg's phase is turned into a toe-tip target in its hip
//! frame H (origin at the hip joint, axes parallel to the trunk frame:
//! x forward, y left, z up; metres), with amplitudes that follow eq. (4.2).
//! Joint references come from [`crate::gait::ik::leg_ik`] with the foot pitch
//! target [`FOOT_PITCH_TARGET`].
//!
//! The module is split along the chapter's ideas: [`params`] (the tunable
//! [`CpgParams`] and their validation), [`network`] (the phase oscillators of
//! eq. (4.1) and the amplitude states of eq. (4.2)) and [`toe_path`] (the
//! toe-tip path of eq. (4.3)). Everything is re-exported here, so
//! `crate::gait::cpg::X` names every public item.

mod amplitude;
pub mod modulation;
pub mod network;
pub mod params;
pub mod toe_path;

pub use modulation::LegModulation;
pub use network::Cpg;
pub use params::{CpgError, CpgParams};

use crate::gait::ik::{LegGeometry, FOOT_HALF_HEIGHT};
use crate::physics::transcendental::sin_cos;
use std::error::Error;
use std::f64::consts::{PI, TAU};
use std::fmt;
use std::str::FromStr;

/// Fore-aft toe position (m, hip frame) of the nominal stance: half the foot
/// length, so that with the foot horizontal (`mu = 0`) the foot is centred
/// under the hip.
pub const NOMINAL_TOE_X: f64 = LegGeometry::THESIS.foot / 2.0;

/// Foot pitch target `mu` (rad) for [`crate::gait::ik::leg_ik`]: 0 keeps the foot
/// parallel to the ground when the trunk is level.
pub const FOOT_PITCH_TARGET: f64 = 0.0;

/// Phase-error tolerance (rad) below which the network counts as locked for
/// [`Cpg::set_hold_until_locked`] (§4.5); it is the same 0.1 rad used as the
/// convergence criterion of the default coupling.
pub const LOCK_TOLERANCE: f64 = 0.1;

/// `cos(LOCK_TOLERANCE)`, spelled out because `cos` is not `const`.
const LOCK_COS: f64 = 0.995_004_165_278_025_8;

/// Longest integration step (s) of [`Cpg::step`]; longer `dt` is split into
/// equal substeps so that the explicit schemes stay accurate.
pub const MAX_SUBSTEP: f64 = 1e-3;

/// Lateral sign of each leg (left legs +y, right legs -y), in leg order.
const SIDE: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// Allowed range of the phase offsets (rad) of [`Cpg::set_offsets`]; wider
/// offsets only cost precision in the phase differences.
const OFFSET_LIMIT: f64 = TAU;

/// Names used in [`CpgError`] for the four phase offsets.
const OFFSET_NAMES: [&str; 4] = [
    "phase_offsets[0]",
    "phase_offsets[1]",
    "phase_offsets[2]",
    "phase_offsets[3]",
];

/// Quadruped gait, i.e. a locked phase pattern of the four legs (Figs. 4.2
/// and 4.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Gait {
    /// The thesis's crawl: legs lift in the sequence LF, RH, RF, LH, a
    /// quarter cycle apart.
    Walk,
    /// Diagonal pairs (FL+HR, FR+HL) in phase, half a cycle apart.
    Trot,
    /// Lateral pairs (left, right) in phase, half a cycle apart.
    Pace,
    /// Front pair and hind pair in phase, half a cycle apart.
    Bound,
}

impl Gait {
    /// All gaits, in declaration order.
    pub const ALL: [Gait; 4] = [Gait::Walk, Gait::Trot, Gait::Pace, Gait::Bound];

    /// Phase offsets (rad) per leg in leg order FL, FR, HL, HR, relative to
    /// FL: in the locked pattern `theta_i = theta_FL + offset_i`, so a leg
    /// that lifts later has a more negative offset. These give the desired
    /// phase shifts of eq. (4.1) via [`connection_matrix`].
    pub fn phase_offsets(self) -> [f64; 4] {
        match self {
            Gait::Walk => [0.0, -PI, -1.5 * PI, -0.5 * PI],
            Gait::Trot => [0.0, -PI, -PI, 0.0],
            Gait::Pace => [0.0, -PI, 0.0, -PI],
            Gait::Bound => [0.0, 0.0, -PI, -PI],
        }
    }

    /// Lower-case name as accepted by [`FromStr`] ("walk", "trot", "pace",
    /// "bound").
    pub fn name(self) -> &'static str {
        match self {
            Gait::Walk => "walk",
            Gait::Trot => "trot",
            Gait::Pace => "pace",
            Gait::Bound => "bound",
        }
    }
}

impl fmt::Display for Gait {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error of parsing a [`Gait`] name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseGaitError {
    /// The rejected input.
    pub input: String,
}

impl fmt::Display for ParseGaitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown gait {:?}; expected walk (or crawl), trot, pace or bound",
            self.input
        )
    }
}

impl Error for ParseGaitError {}

impl FromStr for Gait {
    type Err = ParseGaitError;

    /// Parses "walk" or "crawl", "trot", "pace", "bound", ignoring ASCII case
    /// and surrounding whitespace.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.trim();
        let is = |candidate: &str| name.eq_ignore_ascii_case(candidate);
        if is("walk") || is("crawl") {
            Ok(Gait::Walk)
        } else if is("trot") {
            Ok(Gait::Trot)
        } else if is("pace") {
            Ok(Gait::Pace)
        } else if is("bound") {
            Ok(Gait::Bound)
        } else {
            Err(ParseGaitError {
                input: s.to_owned(),
            })
        }
    }
}

/// Connection matrix of eq. (4.1) (Figs. 4.3–4.4): the desired phase
/// differences `dphi[i][j] = offsets[j] - offsets[i]` (rad) for per-leg
/// offsets in leg order. With these, `theta_i' = omega_i + sum_j lambda_ij
/// sin(theta_j - theta_i - dphi_ij)` is at rest relative to the pattern
/// exactly when `theta_i - theta_FL = offsets[i] - offsets[FL]`.
pub fn connection_matrix(offsets: [f64; 4]) -> [[f64; 4]; 4] {
    std::array::from_fn(|i| std::array::from_fn(|j| offsets[j] - offsets[i]))
}

/// Nominal stance toe targets (m) in each leg's hip frame, leg order FL, FR,
/// HL, HR: `x0 = NOMINAL_TOE_X` (foot centred under the hip), `y0 =
/// +foot_spread` for left and `-foot_spread` for right legs (positive
/// spread is outward), `z0 = -(stance_height - FOOT_HALF_HEIGHT)` so that the
/// sole is `stance_height` below the hip. These are the centres of the
/// oscillation of eq. (4.3) and the held references of §4.5.
pub fn nominal_stance(stance_height: f64, foot_spread: f64) -> [[f64; 3]; 4] {
    let z0 = -(stance_height - FOOT_HALF_HEIGHT);
    std::array::from_fn(|leg| [NOMINAL_TOE_X, SIDE[leg] * foot_spread, z0])
}

/// [`sin_cos`] of four angles (rad, each in [-pi, pi]), evaluated once per distinct angle
/// (bitwise): legs whose oscillators run in phase (the pairs of the trot, pace and bound)
/// share their phase, so their sines and cosines are the same numbers.
pub(super) fn sin_cos_distinct(angles: [f64; 4]) -> [(f64, f64); 4] {
    let mut out = [(0.0, 0.0); 4];
    for i in 0..4 {
        out[i] = match (0..i).find(|&k| angles[k].to_bits() == angles[i].to_bits()) {
            Some(k) => out[k],
            None => sin_cos(angles[i]),
        };
    }
    out
}

#[cfg(test)]
pub(crate) mod testing {
    use super::*;
    use crate::math::wrap_pi;

    pub const DT: f64 = 1e-3;

    pub fn run(cpg: &mut Cpg, seconds: f64) {
        for _ in 0..(seconds / DT).round() as usize {
            cpg.step(DT);
        }
    }

    pub fn max_pairwise_error(cpg: &Cpg) -> f64 {
        let dphi = connection_matrix(cpg.offsets());
        let theta = cpg.phases();
        let mut worst: f64 = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                worst = worst.max(wrap_pi(theta[j] - theta[i] - dphi[i][j]).abs());
            }
        }
        worst
    }

    pub fn max_abs(values: [f64; 4]) -> f64 {
        values.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    pub fn locked_at(gait: Gait) -> Cpg {
        let params = CpgParams {
            step_frequency: 0.96,
            ..CpgParams::TROT
        };
        let mut cpg = Cpg::new(params, gait).unwrap();
        run(&mut cpg, 20.0);
        assert!(max_pairwise_error(&cpg) < 1e-6);
        cpg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gait_names_parse() {
        for gait in Gait::ALL {
            assert_eq!(gait.name().parse::<Gait>(), Ok(gait));
            assert_eq!(gait.to_string(), gait.name());
        }
        assert_eq!(" Crawl ".parse::<Gait>(), Ok(Gait::Walk));
        assert_eq!("TROT".parse::<Gait>(), Ok(Gait::Trot));
        let err = "gallop".parse::<Gait>().unwrap_err();
        assert!(err.to_string().contains("gallop"));
    }

    #[test]
    fn sin_cos_distinct_is_sin_cos_of_each_angle_bit_for_bit() {
        for angles in [
            [0.3, 0.3, -2.0, 0.3],
            [0.0, -0.0, 0.0, -0.0],
            [1.0, 2.0, 3.0, -3.0],
            [PI, -PI, PI, 0.5],
        ] {
            let together = sin_cos_distinct(angles);
            for (angle, (s, c)) in angles.iter().zip(together) {
                let (s_alone, c_alone) = sin_cos(*angle);
                assert_eq!(
                    (s.to_bits(), c.to_bits()),
                    (s_alone.to_bits(), c_alone.to_bits())
                );
            }
        }
    }

    #[test]
    fn connection_matrix_holds_offset_differences() {
        let offsets = Gait::Walk.phase_offsets();
        let m = connection_matrix(offsets);
        for i in 0..4 {
            assert_eq!(m[i][i], 0.0);
            for j in 0..4 {
                assert_eq!(m[i][j], -m[j][i]);
                assert_eq!(m[i][j], offsets[j] - offsets[i]);
            }
        }
    }
}
