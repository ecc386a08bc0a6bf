//! Toe-tip path of the CPG (thesis eq. (4.3), Figs. 4.5–4.7): each leg's
//! phase and amplitudes turned into a toe target in its hip frame.

use super::{nominal_stance, sin_cos_distinct, Cpg};
use crate::physics::transcendental::sin_cos;
use std::f64::consts::{PI, TAU};

impl Cpg {
    /// Toe-tip targets (m) in each leg's hip frame, leg order FL, FR, HL, HR,
    /// to be used with [`FOOT_PITCH_TARGET`](super::FOOT_PITCH_TARGET).
    ///
    /// With phase `p = theta mod 2pi`, duty factor `beta` and nominal stance
    /// `(x0, y0, z0)` from [`nominal_stance`] (filtered stance height and
    /// spread):
    /// * swing, `p < 2pi (1 - beta)`, progress `s = p / (2pi (1 - beta))`:
    ///   `x = x0 - r_x cos(pi s)`, `z = z0 + r_z sin(pi s)`;
    /// * stance, progress `s = (p - 2pi (1 - beta)) / (2pi beta)`:
    ///   `x = x0 + r_x cos(pi s)`, `z = z0`;
    /// * `y = y0` (no lateral reference, §4.2).
    ///
    /// The foot moves forward (+x) in swing and backward in stance, and the
    /// path is continuous at both phase boundaries (Fig. 4.7). For `beta =
    /// 0.5` this is `x = x0 - r_x cos theta`, `z = z0 + r_z max(0, sin
    /// theta)`: the lift is the positive half of eq. (4.3)'s sinusoid and the
    /// fore-aft motion is eq. (4.3)'s `r (1 + sin)` shifted by -pi/2 and
    /// centred on `x0`, i.e. the x and z components are pi/2 apart (§4.2,
    /// Figs. 4.5–4.6), x being smallest where the lift starts.
    pub fn toe_targets(&self) -> [[f64; 3]; 4] {
        let swing = self.swing_length();
        // pi * progress per radian of phase, hoisted out of the leg loop.
        let (swing_scale, stance_scale) = (PI / swing, PI / (TAU - swing));
        let nominal = nominal_stance(self.stance_height.value, self.foot_spread.value);
        // `pi s` per leg; legs in phase share its sine and cosine.
        let pi_s = self.theta.map(|p| {
            if p < swing {
                swing_scale * p
            } else {
                stance_scale * (p - swing)
            }
        });
        let phasors = sin_cos_distinct(pi_s);
        std::array::from_fn(|leg| {
            let [x0, y0, z0] = nominal[leg];
            let (r_x, r_z) = (self.r_x[leg].value, self.r_z[leg].value);
            let (sin_s, cos_s) = phasors[leg];
            if self.theta[leg] < swing {
                [x0 - r_x * cos_s, y0, z0 + r_z * sin_s]
            } else {
                [x0 + r_x * cos_s, y0, z0]
            }
        })
    }

    /// The horizontal toe targets (m, each leg's hip frame) and stance weights (0–1) the
    /// network predicts `ahead` seconds on, every phase advanced at its leg's frequency and
    /// the amplitudes, stance and duty factor as they are now (a locked gait at steady
    /// parameters: the coupling's corrections and the parameters' filtering are ignored).
    /// A leg's weight is 0 in swing and rises to 1 and back by a smoothstep over the first
    /// and last `transfer` of its stance (a fraction in (0, 0.5]), so that a centroid weighted
    /// by them moves continuously from one support polygon to the next.
    pub fn predicted_support(&self, ahead: f64, transfer: f64) -> [([f64; 2], f64); 4] {
        let swing = self.swing_length();
        let nominal = nominal_stance(self.stance_height.value, self.foot_spread.value);
        let frequencies = self.leg_frequencies();
        std::array::from_fn(|leg| {
            let p = (self.theta[leg] + TAU * frequencies[leg] * ahead).rem_euclid(TAU);
            let [x0, y0, _] = nominal[leg];
            let r_x = self.r_x[leg].value;
            if p < swing {
                ([x0 - r_x * sin_cos(PI * p / swing).1, y0], 0.0)
            } else {
                let s = (p - swing) / (TAU - swing);
                let edge = (s.min(1.0 - s) / transfer).min(1.0);
                let weight = edge * edge * (3.0 - 2.0 * edge);
                ([x0 + r_x * sin_cos(PI * s).1, y0], weight)
            }
        })
    }

    /// Swing portion of the cycle `2pi (1 - beta)` (rad); the filtered duty
    /// factor is kept inside its validated range so both phases stay
    /// non-empty.
    fn swing_length(&self) -> f64 {
        TAU * (1.0 - self.duty_factor.value.clamp(0.3, 0.9))
    }

    /// Whether each leg's reference is in its swing phase (leg order); all
    /// false while the §4.5 hold is on.
    pub fn in_swing(&self) -> [bool; 4] {
        let swing = self.swing_length();
        let holding = self.hold_until_locked;
        self.theta.map(|p| !holding && p < swing)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::cpg::testing::*;
    use crate::gait::cpg::{CpgParams, Gait, FOOT_PITCH_TARGET};
    use crate::gait::ik::{leg_ik, LegGeometry};
    use crate::math::wrap_pi;

    /// Upper bound (m/s) on each toe reference's speed, from the current
    /// state: |x'| <= |r_x'| + pi r_x |s'| and |z'| <= |r_z'| + |z0'| + pi r_z
    /// |s'| with |s'| <= (|theta'| / 2pi + 2|beta'|) / min(beta, 1 - beta).
    fn speed_bounds(cpg: &Cpg) -> [f64; 4] {
        let beta = cpg.duty_factor.value.clamp(0.3, 0.9);
        let rates = cpg.phase_rates();
        std::array::from_fn(|leg| {
            let progress_rate =
                (rates[leg].abs() / TAU + 2.0 * cpg.duty_factor.rate.abs()) / beta.min(1.0 - beta);
            cpg.r_x[leg].rate.abs()
                + cpg.r_z[leg].rate.abs()
                + cpg.foot_spread.rate.abs()
                + cpg.stance_height.rate.abs()
                + PI * (cpg.r_x[leg].value.abs() + cpg.r_z[leg].value.abs()) * progress_rate
        })
    }

    #[test]
    fn parameter_and_gait_changes_never_make_the_reference_jump() {
        let base = CpgParams::TROT;
        let bigger = CpgParams {
            step_size: 0.4,
            step_height: 0.1,
            ..base
        };
        let faster = CpgParams {
            step_frequency: 3.0,
            ..bigger
        };
        let longer_stance = CpgParams {
            duty_factor: 0.7,
            ..faster
        };
        let lower = CpgParams {
            stance_height: 0.4,
            foot_spread: 0.1,
            ..longer_stance
        };
        let schedule = [bigger, faster, longer_stance, lower, base];
        let mut cpg = Cpg::new(base, Gait::Trot).unwrap();
        run(&mut cpg, 3.0);
        let mut largest_step: f64 = 0.0;
        // Measured across each change, so a jump at the change itself counts.
        let mut before = cpg.toe_targets();
        let mut bound_before = speed_bounds(&cpg);
        for (k, params) in schedule.into_iter().enumerate() {
            cpg.set_params(params).unwrap();
            if k == 3 {
                cpg.set_gait(Gait::Walk);
            }
            let bound_changed = speed_bounds(&cpg);
            for (old, new) in bound_before.iter_mut().zip(bound_changed) {
                *old = old.max(new);
            }
            for _ in 0..1500 {
                cpg.step(DT);
                let after = cpg.toe_targets();
                let bound_after = speed_bounds(&cpg);
                for leg in 0..4 {
                    let moved = (0..3)
                        .map(|i| (after[leg][i] - before[leg][i]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    let bound = 1.05 * bound_before[leg].max(bound_after[leg]) * DT + 1e-12;
                    assert!(
                        moved <= bound,
                        "leg {leg} after change {k}: {moved} > {bound}"
                    );
                    largest_step = largest_step.max(moved);
                }
                before = after;
                bound_before = bound_after;
            }
        }
        // The references did move substantially, so the bound was exercised.
        assert!(largest_step > 2e-3, "{largest_step}");
    }

    #[test]
    fn half_duty_x_and_z_are_a_quarter_cycle_apart() {
        let mut cpg = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
        run(&mut cpg, 10.0);
        let p = CpgParams::TROT;
        let [x0, _, z0] = nominal_stance(p.stance_height, p.foot_spread)[0];
        let steps = (1.0 / (p.step_frequency * DT)).round() as usize;
        let (mut x_min, mut z_max) = ((f64::INFINITY, 0.0), (f64::NEG_INFINITY, 0.0));
        for _ in 0..steps {
            cpg.step(DT);
            let theta = cpg.phases()[0];
            let toe = cpg.toe_targets()[0];
            assert!((toe[0] - (x0 - 0.5 * p.duty_factor * p.step_size * theta.cos())).abs() < 1e-9);
            assert!((toe[2] - (z0 + p.step_height * theta.sin().max(0.0))).abs() < 1e-9);
            if toe[0] < x_min.0 {
                x_min = (toe[0], theta);
            }
            if toe[2] > z_max.0 {
                z_max = (toe[2], theta);
            }
        }
        let step_phase = TAU * p.step_frequency * DT;
        // x is smallest where the lift starts, and the lift peaks pi/2 later.
        assert!(wrap_pi(x_min.1).abs() <= step_phase);
        assert!((wrap_pi(z_max.1 - x_min.1) - PI / 2.0).abs() <= 2.0 * step_phase);
    }

    #[test]
    fn foot_moves_forward_in_swing_and_backward_in_stance() {
        for (gait, params) in [
            (Gait::Trot, CpgParams::TROT),
            (Gait::Walk, CpgParams::CRAWL),
        ] {
            let mut cpg = Cpg::new(params, gait).unwrap();
            run(&mut cpg, 15.0);
            let (mut forward, mut backward) = ([0.0; 4], [0.0; 4]);
            for _ in 0..3000 {
                let (before, swing_before) = (cpg.toe_targets(), cpg.in_swing());
                cpg.step(DT);
                let (after, swing_after) = (cpg.toe_targets(), cpg.in_swing());
                for leg in 0..4 {
                    let dx = after[leg][0] - before[leg][0];
                    if swing_before[leg] && swing_after[leg] {
                        assert!(dx >= -1e-12);
                        forward[leg] += dx;
                    } else if !swing_before[leg] && !swing_after[leg] {
                        assert!(dx <= 1e-12);
                        assert_eq!(after[leg][2], before[leg][2]);
                        backward[leg] -= dx;
                    }
                }
            }
            for leg in 0..4 {
                assert!(forward[leg] > params.step_size && backward[leg] > params.step_size);
            }
        }
    }

    #[test]
    fn default_trot_and_crawl_references_are_reachable_without_clamping() {
        let geom = LegGeometry::THESIS;
        for (gait, params) in [
            (Gait::Trot, CpgParams::TROT),
            (Gait::Walk, CpgParams::CRAWL),
        ] {
            let mut cpg = Cpg::new(params, gait).unwrap();
            for _ in 0..5000 {
                cpg.step(DT);
                for toe in cpg.toe_targets() {
                    assert!(!leg_ik(&geom, toe, FOOT_PITCH_TARGET).clamped);
                }
            }
        }
        let stance = nominal_stance(0.5, 0.05);
        assert_eq!(stance[0], [0.11, 0.05, -0.475]);
        assert_eq!(stance[3], [0.11, -0.05, -0.475]);
    }
}
