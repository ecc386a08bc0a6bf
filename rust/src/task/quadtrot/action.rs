//! The action of `QuadTrot-v0`: which CPG parameters it sets, their physical bounds and
//! units, the map between physical values and normalised actions in [−1, 1], eq. 5.1
//! (`l_s = v / f`) and the feasible step-frequency interval of eq. 5.2 for a velocity. The one
//! home of these numbers: the Python side (`quadgait_env.spec`) reads them from here.

use std::f64::consts::PI;

/// A CPG parameter an action can set, with its bounds (physical units).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionParam {
    /// Step height h_s, m; bounds of eq. 5.2: [0.03, 0.1].
    StepHeight,
    /// Step frequency ω_s, Hz; bounds of eq. 5.2: [0.8, 2.5].
    StepFrequency,
    /// Step size l_s, m; bounds of eq. 5.2: [0.01, 0.25]. Without it, l_s = v / ω_s (eq. 5.1).
    StepSize,
    /// Hip height above the ground in the nominal stance, m: [0.42, 0.54].
    StanceHeight,
    /// Fraction of the cycle in stance: [0.4, 0.8].
    DutyFactor,
    /// Outward lateral toe offset, m: [0, 0.1].
    FootSpread,
    /// Phase offsets of FR, HL, HR relative to FL (three action dimensions), rad: [−π, π].
    PhaseOffsets,
    /// Scale of the hybrid CPG–ZMP reference's CoM correction, dimensionless: [0, 2]
    /// (`reference="cpg_zmp"` only; [`crate::gait::zmp_reference::ZmpReferenceParams::gain`]).
    ZmpGain,
    /// CoM height z_c of the hybrid's cart-table (LIPM), m: [0.3, 0.8] (`reference="cpg_zmp"`
    /// only; [`crate::gait::zmp_reference::ZmpReferenceParams::com_height`]).
    LipmHeight,
}

impl ActionParam {
    /// Every action parameter with its Python name, in documentation order.
    pub const ALL: [(&'static str, ActionParam); 9] = [
        ("step_height", ActionParam::StepHeight),
        ("step_frequency", ActionParam::StepFrequency),
        ("step_size", ActionParam::StepSize),
        ("stance_height", ActionParam::StanceHeight),
        ("duty_factor", ActionParam::DutyFactor),
        ("foot_spread", ActionParam::FootSpread),
        ("phase_offsets", ActionParam::PhaseOffsets),
        ("zmp_gain", ActionParam::ZmpGain),
        ("lipm_height", ActionParam::LipmHeight),
    ];

    /// Parses the Python name.
    pub fn parse(name: &str) -> Option<ActionParam> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, p)| *p)
    }

    /// The Python name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, p)| *p == self)
            .map(|(n, _)| *n)
            .expect("every parameter is listed")
    }

    /// Whether it sets a parameter of the hybrid CPG–ZMP reference (valid only under
    /// `reference="cpg_zmp"`).
    pub fn is_hybrid(self) -> bool {
        matches!(self, ActionParam::ZmpGain | ActionParam::LipmHeight)
    }

    /// Number of action dimensions it takes.
    pub fn dims(self) -> usize {
        if self == ActionParam::PhaseOffsets {
            3
        } else {
            1
        }
    }

    /// (low, high) in physical units.
    pub fn bounds(self) -> (f64, f64) {
        match self {
            ActionParam::StepHeight => STEP_HEIGHT_RANGE,
            ActionParam::StepFrequency => STEP_FREQUENCY_RANGE,
            ActionParam::StepSize => STEP_SIZE_RANGE,
            ActionParam::StanceHeight => (0.42, 0.54),
            ActionParam::DutyFactor => (0.4, 0.8),
            ActionParam::FootSpread => (0.0, 0.1),
            ActionParam::PhaseOffsets => (-PI, PI),
            ActionParam::ZmpGain => (0.0, 2.0),
            ActionParam::LipmHeight => (0.3, 0.8),
        }
    }

    /// The unit of the physical value ("-" for a dimensionless one).
    pub fn unit(self) -> &'static str {
        match self {
            ActionParam::StepFrequency => "Hz",
            ActionParam::DutyFactor | ActionParam::ZmpGain => "-",
            ActionParam::PhaseOffsets => "rad",
            _ => "m",
        }
    }

    /// One-line description.
    pub fn doc(self) -> &'static str {
        match self {
            ActionParam::StepHeight => "step height h_s (eq. 5.2)",
            ActionParam::StepFrequency => "step frequency f (eq. 5.2)",
            ActionParam::StepSize => {
                "step size l_s (eq. 5.2; else l_s = v / f, eq. 5.1, capped at 0.5)"
            }
            ActionParam::StanceHeight => "hip height above the ground",
            ActionParam::DutyFactor => "fraction of the cycle in stance",
            ActionParam::FootSpread => "outward toe offset",
            ActionParam::PhaseOffsets => "FR, HL, HR phase relative to FL",
            ActionParam::ZmpGain => "cpg_zmp: scale of the CoM correction",
            ActionParam::LipmHeight => "cpg_zmp: the cart-table's CoM height z_c",
        }
    }
}

/// Eq. 5.2: step-height interval, m.
pub const STEP_HEIGHT_RANGE: (f64, f64) = (0.03, 0.1);
/// Eq. 5.2: step-frequency interval, Hz.
pub const STEP_FREQUENCY_RANGE: (f64, f64) = (0.8, 2.5);
/// Eq. 5.2: step-size interval, m.
pub const STEP_SIZE_RANGE: (f64, f64) = (0.01, 0.25);

/// Eq. 5.1, `v = l_s f`: the step size, m, that walks at `velocity` (m/s) with step
/// frequency `frequency` (Hz).
#[inline]
pub fn step_size(velocity: f64, frequency: f64) -> f64 {
    velocity / frequency
}

/// Eq. 5.2 through eq. 5.1: the step frequencies (Hz) `[f_lo, f_hi]` at which the step size
/// `l_s = v / f` lies in [`STEP_SIZE_RANGE`] and `f` in [`STEP_FREQUENCY_RANGE`], for a
/// velocity `v ≥ 0` (m/s); `None` when that set is empty (v > 0.25 m × 2.5 Hz = 0.625 m/s).
/// `l_s ≥ 0.01` gives `f ≤ v / 0.01`, `l_s ≤ 0.25` gives `f ≥ v / 0.25`.
pub fn feasible_frequencies(velocity: f64) -> Option<(f64, f64)> {
    if !(velocity.is_finite() && velocity >= 0.0) {
        return None;
    }
    let (f_min, f_max) = STEP_FREQUENCY_RANGE;
    let (l_min, l_max) = STEP_SIZE_RANGE;
    let lo = f_min.max(velocity / l_max);
    let hi = f_max.min(velocity / l_min);
    (lo <= hi).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::common::{denormalize, normalize};

    #[test]
    fn the_maps_are_inverse_and_the_feasible_interval_keeps_eq_5_1_in_bounds() {
        for (_, p) in ActionParam::ALL {
            let (lo, hi) = p.bounds();
            for a in [-1.0, -0.3, 0.0, 0.7, 1.0] {
                let back = normalize(denormalize(a, lo, hi), lo, hi);
                // One rounding in each map: a few ulps of the unit interval.
                assert!((back - a).abs() < 1e-12, "{p:?} {a}");
            }
        }
        for v in [0.0125, 0.1, 0.3, 0.6, 0.625] {
            let (lo, hi) = feasible_frequencies(v).unwrap();
            for f in [lo, hi] {
                let l = step_size(v, f);
                assert!(
                    (0.01 - 1e-15..=0.25 + 1e-15).contains(&l),
                    "v {v} f {f} l {l}"
                );
            }
        }
        assert_eq!(feasible_frequencies(0.7), None);
        assert_eq!(feasible_frequencies(f64::NAN), None);
    }
}
