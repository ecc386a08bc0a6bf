//! The Kuramoto phase network of eq. (4.1) with the amplitude states of
//! eq. (4.2): four coupled oscillators, one per leg (thesis Chapter 4).

use super::amplitude::Damped;
use super::modulation::LegModulation;
use super::params::{check, CpgError, CpgParams};
use super::{sin_cos_distinct, Gait, LOCK_COS, MAX_SUBSTEP, OFFSET_LIMIT, OFFSET_NAMES};
use crate::math::{wrap_pi, wrap_two_pi};
use crate::physics::transcendental::sin_cos;
use std::f64::consts::{PI, TAU};

/// The CPG network: four coupled phase oscillators with amplitude states,
/// producing toe-tip references (eqs. (4.1)–(4.3)).
///
/// * Phases follow eq. (4.1) with `omega_i = 2 pi step_frequency` (or the leg's own
///   frequency under a [`LegModulation`], [`Cpg::set_modulation`]),
///   `lambda_ij = coupling` for all `i != j` and `dphi` from
///   [`connection_matrix`](super::connection_matrix) of the current offsets.
/// * Amplitudes: eq. (4.2) as printed has `r'` on both sides; it is read as
///   the critically damped second-order system of the CPG literature
///   (Ijspeert 2008, Neural Networks 21), `r'' = a (a/4 (R - r) - r')` with
///   `a = amplitude_gain`, which reaches `R` without overshoot. Each leg has
///   `r_x -> duty_factor * step_size / 2` (fore-aft half-stroke, see
///   [`CpgParams::step_size`]) and `r_z -> step_height` (per leg under a modulation).
///   Stance height, foot spread and duty factor pass through the same filter,
///   so that no parameter change makes the references jump.
/// * Initial state: `theta_i = offset_i / 2` (halfway between all legs in
///   phase and the pattern, so locking is visible; all phases equal would sit
///   exactly on an unstable equilibrium of the all-to-all network for every
///   gait), `r = 0`, the other filtered values at their targets, time 0.
#[derive(Clone, Copy, Debug)]
pub struct Cpg {
    pub(super) params: CpgParams,
    pub(super) offsets: [f64; 4],
    /// `(sin, cos)` of each offset, so that a step needs no trig on them.
    pub(super) offset_phasors: [(f64, f64); 4],
    /// Oscillator phases (rad), kept in [0, 2pi).
    pub(super) theta: [f64; 4],
    pub(super) r_x: [Damped; 4],
    pub(super) r_z: [Damped; 4],
    pub(super) stance_height: Damped,
    pub(super) foot_spread: Damped,
    pub(super) duty_factor: Damped,
    pub(super) time: f64,
    pub(super) hold_until_locked: bool,
    /// Per-leg frequencies and amplitude targets ([`Cpg::set_modulation`]); `None`: every leg
    /// at the shared parameters.
    pub(super) modulation: Option<LegModulation>,
}

impl Cpg {
    /// Creates the network for `gait` with validated `params` in the initial
    /// state described on [`Cpg`]; the hold of §4.5 is off.
    ///
    /// # Errors
    /// [`CpgError`] from [`CpgParams::validate`].
    pub fn new(params: CpgParams, gait: Gait) -> Result<Self, CpgError> {
        params.validate()?;
        let offsets = gait.phase_offsets();
        Ok(Self {
            params,
            offsets,
            offset_phasors: offsets.map(sin_cos),
            theta: offsets.map(|offset| wrap_two_pi(0.5 * offset)),
            r_x: [Damped::at_rest(0.0); 4],
            r_z: [Damped::at_rest(0.0); 4],
            stance_height: Damped::at_rest(params.stance_height),
            foot_spread: Damped::at_rest(params.foot_spread),
            duty_factor: Damped::at_rest(params.duty_factor),
            time: 0.0,
            hold_until_locked: false,
            modulation: None,
        })
    }

    /// Replaces the parameters at any time. Frequency and coupling act on
    /// eq. (4.1) at once (the phases stay continuous); amplitudes, stance
    /// height, spread and duty factor move to the new values through the
    /// critically damped dynamics.
    ///
    /// # Errors
    /// [`CpgError`] from [`CpgParams::validate`]; the old parameters are
    /// kept.
    pub fn set_params(&mut self, params: CpgParams) -> Result<(), CpgError> {
        params.validate()?;
        self.params = params;
        Ok(())
    }

    /// Switches to the connection matrix of `gait` (§4.3–4.4, gait
    /// transition by changing the coupling configuration); phases and
    /// amplitudes are not reset, so the references stay continuous.
    ///
    /// From an exactly locked pattern, walk ↔ trot and walk ↔ pace converge
    /// within [`CpgParams::TROT`]'s documented time (the legs regroup as two
    /// pairs pi/2 apart). Trot, pace and bound among themselves (two
    /// antiphase pairs) and walk ↔ bound (four phases a quarter cycle apart)
    /// instead start on an unstable equilibrium of the all-to-all eq. (4.1)
    /// and leave it only through residual phase errors, which takes many
    /// cycles; route such a switch through an intermediate pattern with
    /// [`Cpg::set_offsets`] that is a pi/2 regrouping from both ends, e.g.
    /// the four-beat `[0, -3pi/2, -pi, -pi/2]` between trot and bound.
    pub fn set_gait(&mut self, gait: Gait) {
        self.apply_offsets(gait.phase_offsets());
    }

    /// Switches to custom phase offsets (rad, per leg in leg order, same
    /// convention as [`Gait::phase_offsets`]) like [`Cpg::set_gait`].
    ///
    /// # Errors
    /// [`CpgError`] naming `phase_offsets[i]` if an offset is not in
    /// [-2pi, 2pi] (or not finite); the old offsets are kept.
    pub fn set_offsets(&mut self, offsets: [f64; 4]) -> Result<(), CpgError> {
        for (name, offset) in OFFSET_NAMES.into_iter().zip(offsets) {
            check(name, offset, -OFFSET_LIMIT, OFFSET_LIMIT, false, "rad")?;
        }
        self.apply_offsets(offsets);
        Ok(())
    }

    fn apply_offsets(&mut self, offsets: [f64; 4]) {
        self.offsets = offsets;
        self.offset_phasors = offsets.map(sin_cos);
    }

    /// Enables or disables the start-up hold of §4.5: while it is on, the
    /// amplitude targets are zero, so the toe references settle at (or stay
    /// at) [`nominal_stance`](super::nominal_stance) and [`Cpg::in_swing`] is all false. It turns
    /// itself off the first time every [`Cpg::phase_errors`] entry is below
    /// [`LOCK_TOLERANCE`](super::LOCK_TOLERANCE) and stays off (later phase errors, e.g. after a
    /// gait switch, do not re-arm it); the amplitudes then rise smoothly.
    pub fn set_hold_until_locked(&mut self, hold: bool) {
        self.hold_until_locked = hold;
    }

    /// Whether the §4.5 hold is currently holding the references.
    pub fn is_holding(&self) -> bool {
        self.hold_until_locked
    }

    /// Advances the network by `dt` (s): forward Euler for eq. (4.1) and
    /// semi-implicit Euler (rate first, then value with the new rate) for the
    /// amplitude dynamics, in equal substeps of at most [`MAX_SUBSTEP`].
    /// Non-positive or non-finite `dt` does nothing.
    pub fn step(&mut self, dt: f64) {
        if !(dt > 0.0 && dt.is_finite()) {
            return;
        }
        if dt <= MAX_SUBSTEP {
            self.substep(dt);
            return;
        }
        let count = (dt / MAX_SUBSTEP).ceil();
        let h = dt / count;
        for _ in 0..count as u64 {
            self.substep(h);
        }
    }

    fn substep(&mut self, h: f64) {
        let (sin_e, cos_e) = self.error_phasors();
        if self.hold_until_locked {
            // cos of each phase error relative to FL, from the phasors.
            if (1..4).all(|i| cos_e[i] * cos_e[0] + sin_e[i] * sin_e[0] > LOCK_COS) {
                self.hold_until_locked = false;
            }
        }
        let rates = self.rates_from(&sin_e, &cos_e);
        for (theta, rate) in self.theta.iter_mut().zip(rates) {
            *theta = wrap_two_pi(*theta + h * rate);
        }

        let p = self.params;
        let gain = p.amplitude_gain;
        let (size, height) = match &self.modulation {
            Some(m) => (m.step_size, m.step_height),
            None => ([p.step_size; 4], [p.step_height; 4]),
        };
        for leg in 0..4 {
            let (target_x, target_z) = if self.hold_until_locked {
                (0.0, 0.0)
            } else {
                (0.5 * p.duty_factor * size[leg], height[leg])
            };
            self.r_x[leg].step(target_x, gain, h);
            self.r_z[leg].step(target_z, gain, h);
        }
        self.stance_height.step(p.stance_height, gain, h);
        self.foot_spread.step(p.foot_spread, gain, h);
        self.duty_factor.step(p.duty_factor, gain, h);
        self.time += h;
    }

    /// `(sin, cos)` of `e_i = theta_i - offset_i` per leg; the pattern is
    /// locked when all `e_i` are equal.
    fn error_phasors(&self) -> ([f64; 4], [f64; 4]) {
        let mut sin_e = [0.0; 4];
        let mut cos_e = [0.0; 4];
        let centred = self
            .theta
            .map(|theta| if theta >= PI { theta - TAU } else { theta });
        for (i, (&(sin_t, cos_t), &(sin_o, cos_o))) in sin_cos_distinct(centred)
            .iter()
            .zip(self.offset_phasors.iter())
            .enumerate()
        {
            sin_e[i] = sin_t * cos_o - cos_t * sin_o;
            cos_e[i] = cos_t * cos_o + sin_t * sin_o;
        }
        (sin_e, cos_e)
    }

    /// Eq. (4.1) in mean-field form: with `dphi_ij = offset_j - offset_i`,
    /// `sum_j sin(theta_j - theta_i - dphi_ij) = sum_j sin(e_j - e_i)
    /// = cos e_i * sum_j sin e_j - sin e_i * sum_j cos e_j` (the `j = i` term
    /// is zero), which needs four sines instead of twelve.
    fn rates_from(&self, sin_e: &[f64; 4], cos_e: &[f64; 4]) -> [f64; 4] {
        let sum_sin: f64 = sin_e.iter().sum();
        let sum_cos: f64 = cos_e.iter().sum();
        let frequency = self.leg_frequencies();
        let lambda = self.params.coupling;
        std::array::from_fn(|i| {
            TAU * frequency[i] + lambda * (cos_e[i] * sum_sin - sin_e[i] * sum_cos)
        })
    }

    /// Current phase velocities `theta_i'` of eq. (4.1) (rad/s), leg order.
    pub fn phase_rates(&self) -> [f64; 4] {
        let (sin_e, cos_e) = self.error_phasors();
        self.rates_from(&sin_e, &cos_e)
    }

    /// Phase errors (rad, wrapped to (-pi, pi]) of each leg relative to FL:
    /// `(theta_i - theta_FL) - (offset_i - offset_FL)`; entry 0 is always 0
    /// and all are 0 in the locked pattern.
    pub fn phase_errors(&self) -> [f64; 4] {
        std::array::from_fn(|i| {
            wrap_pi((self.theta[i] - self.theta[0]) - (self.offsets[i] - self.offsets[0]))
        })
    }

    /// Oscillator phases `theta_i` (rad, in [0, 2pi)), leg order.
    pub fn phases(&self) -> [f64; 4] {
        self.theta
    }

    /// Current amplitudes `[r_x, r_z]` (m) per leg, leg order.
    pub fn amplitudes(&self) -> [[f64; 2]; 4] {
        std::array::from_fn(|leg| [self.r_x[leg].value, self.r_z[leg].value])
    }

    /// Current phase offsets (rad), leg order.
    pub fn offsets(&self) -> [f64; 4] {
        self.offsets
    }

    /// Current parameter targets.
    pub fn params(&self) -> CpgParams {
        self.params
    }

    /// Integrated time (s) since [`Cpg::new`].
    pub fn time(&self) -> f64 {
        self.time
    }
}

impl Cpg {
    /// Sets (or with `None` clears) the per-leg modulation. Frequencies act on eq. (4.1) at
    /// once, amplitudes move to their new targets through the critically damped dynamics, as
    /// with [`Cpg::set_params`]; while it is set, the shared `step_frequency`, `step_size` and
    /// `step_height` of the parameters are not used.
    ///
    /// # Errors
    /// [`CpgError`] from [`LegModulation::validate`]; the old modulation is kept.
    pub fn set_modulation(&mut self, modulation: Option<LegModulation>) -> Result<(), CpgError> {
        if let Some(m) = &modulation {
            m.validate()?;
        }
        self.modulation = modulation;
        Ok(())
    }

    /// The per-leg modulation in use, if any.
    pub fn modulation(&self) -> Option<LegModulation> {
        self.modulation
    }

    /// The oscillator frequency `omega_i / 2pi` of each leg (Hz): the modulation's, or the
    /// shared `step_frequency`.
    pub fn leg_frequencies(&self) -> [f64; 4] {
        match &self.modulation {
            Some(m) => m.frequency,
            None => [self.params.step_frequency; 4],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::cpg::testing::*;
    use crate::gait::cpg::{connection_matrix, nominal_stance, LOCK_TOLERANCE};

    #[test]
    fn lock_cosine_matches_the_tolerance() {
        assert_eq!(LOCK_COS, LOCK_TOLERANCE.cos());
    }

    #[test]
    fn mean_field_rates_equal_eq_4_1_summed_directly() {
        let mut cpg = Cpg::new(CpgParams::TROT, Gait::Walk).unwrap();
        for (k, gait) in Gait::ALL.into_iter().cycle().take(40).enumerate() {
            cpg.set_gait(gait);
            run(&mut cpg, 0.037 * k as f64);
            let dphi = connection_matrix(cpg.offsets());
            let theta = cpg.phases();
            let p = cpg.params();
            let rates = cpg.phase_rates();
            for i in 0..4 {
                let coupling: f64 = (0..4)
                    .filter(|&j| j != i)
                    .map(|j| p.coupling * (theta[j] - theta[i] - dphi[i][j]).sin())
                    .sum();
                let direct = TAU * p.step_frequency + coupling;
                assert!((rates[i] - direct).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn every_gait_locks_at_its_offsets() {
        for gait in Gait::ALL {
            let mut cpg = Cpg::new(CpgParams::TROT, gait).unwrap();
            assert!(max_abs(cpg.phase_errors()) > 1.0, "{gait}");
            run(&mut cpg, 15.0);
            let theta = cpg.phases();
            for (leg, offset) in gait.phase_offsets().into_iter().enumerate() {
                assert!(
                    wrap_pi(theta[leg] - theta[0] - offset).abs() < 1e-6,
                    "{gait}"
                );
            }
        }
    }

    /// Lift-off times of each leg, starting with the next FL lift-off.
    fn lift_off_times(cpg: &mut Cpg) -> [f64; 4] {
        let mut times = [f64::NAN; 4];
        let mut before = cpg.in_swing();
        while times.iter().any(|t| t.is_nan()) {
            cpg.step(DT);
            let now = cpg.in_swing();
            for leg in 0..4 {
                let started = !times[0].is_nan() || (leg == 0 && now[0] && !before[0]);
                if started && now[leg] && !before[leg] && times[leg].is_nan() {
                    times[leg] = cpg.time();
                }
            }
            before = now;
        }
        times
    }

    #[test]
    fn walk_lifts_lf_rh_rf_lh_a_quarter_cycle_apart_and_trot_lifts_diagonals() {
        let mut walk = Cpg::new(CpgParams::CRAWL, Gait::Walk).unwrap();
        run(&mut walk, 15.0);
        let times = lift_off_times(&mut walk);
        let period = 1.0 / CpgParams::CRAWL.step_frequency;
        for (leg, quarters) in [(3, 1.0), (1, 2.0), (2, 3.0)] {
            let expected = times[0] + quarters * period / 4.0;
            assert!((times[leg] - expected).abs() < 2.0 * DT, "{times:?}");
        }

        let mut trot = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
        run(&mut trot, 15.0);
        let times = lift_off_times(&mut trot);
        let half = 0.5 / CpgParams::TROT.step_frequency;
        assert!((times[3] - times[0]).abs() < 2.0 * DT, "{times:?}");
        assert!((times[1] - times[0] - half).abs() < 2.0 * DT, "{times:?}");
        assert!((times[2] - times[0] - half).abs() < 2.0 * DT, "{times:?}");
    }

    #[test]
    fn walk_trot_and_walk_pace_switches_converge_within_two_cycles_at_0_96_hz() {
        let pairs = [
            (Gait::Walk, Gait::Trot),
            (Gait::Trot, Gait::Walk),
            (Gait::Walk, Gait::Pace),
            (Gait::Pace, Gait::Walk),
        ];
        for (from, to) in pairs {
            let mut cpg = locked_at(from);
            cpg.set_gait(to);
            assert!(max_pairwise_error(&cpg) > 1.5);
            run(&mut cpg, 2.0 / 0.96);
            let error = max_pairwise_error(&cpg);
            assert!(error < 0.1, "{from} -> {to}: {error}");
        }
    }

    #[test]
    fn antiphase_regrouping_needs_an_intermediate_pattern() {
        // Documented on set_gait: trot -> bound directly sits on an
        // equilibrium, via the intermediate pattern it converges.
        let mut direct = locked_at(Gait::Trot);
        direct.set_gait(Gait::Bound);
        run(&mut direct, 2.0 / 0.96);
        assert!(max_pairwise_error(&direct) > 3.0);

        let mut routed = locked_at(Gait::Trot);
        routed
            .set_offsets([0.0, -1.5 * PI, -PI, -0.5 * PI])
            .unwrap();
        run(&mut routed, 2.0 / 0.96);
        assert!(max_pairwise_error(&routed) < 0.1);
        routed.set_gait(Gait::Bound);
        run(&mut routed, 2.0 / 0.96);
        assert!(max_pairwise_error(&routed) < 0.1);
    }

    #[test]
    fn hold_keeps_nominal_stance_until_locked_and_then_releases_for_good() {
        let p = CpgParams::TROT;
        let mut cpg = Cpg::new(p, Gait::Walk).unwrap();
        cpg.set_hold_until_locked(true);
        let nominal = nominal_stance(p.stance_height, p.foot_spread);
        while cpg.is_holding() {
            assert_eq!(cpg.toe_targets(), nominal);
            assert_eq!(cpg.in_swing(), [false; 4]);
            cpg.step(DT);
            assert!(cpg.time() < 20.0, "never locked");
        }
        assert!(cpg.time() > 0.5);
        assert!(max_abs(cpg.phase_errors()) < LOCK_TOLERANCE + 0.01);
        cpg.set_gait(Gait::Trot);
        run(&mut cpg, 3.0);
        assert!(!cpg.is_holding());
        assert!(cpg.amplitudes()[0][0] > 0.045);
    }

    #[test]
    fn invalid_or_long_steps_stay_well_behaved() {
        let mut cpg = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
        let before = cpg.phases();
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            cpg.step(dt);
        }
        assert_eq!(cpg.phases(), before);
        assert_eq!(cpg.time(), 0.0);
        cpg.step(2.5);
        assert!((cpg.time() - 2.5).abs() < 1e-9);
        assert!(cpg.toe_targets().iter().flatten().all(|v| v.is_finite()));
        assert!(cpg.phases().iter().all(|t| (0.0..TAU).contains(t)));
    }

    #[test]
    fn amplitudes_reach_their_targets_monotonically_without_overshoot() {
        let settle = 1.5;
        let mut cpg = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
        let check = |cpg: &mut Cpg, target: [f64; 2]| {
            let mut previous = cpg.amplitudes()[0];
            let rising = [target[0] > previous[0], target[1] > previous[1]];
            for k in 1..=3000 {
                cpg.step(DT);
                let now = cpg.amplitudes()[0];
                for axis in 0..2 {
                    let (sign, change) = if rising[axis] {
                        (1.0, now[axis] - previous[axis])
                    } else {
                        (-1.0, previous[axis] - now[axis])
                    };
                    assert!(change >= -1e-15, "not monotone");
                    assert!(sign * (target[axis] - now[axis]) >= -1e-15, "overshoot");
                    if k as f64 * DT >= settle {
                        assert!((now[axis] - target[axis]).abs() < 1e-3);
                    }
                }
                previous = now;
            }
        };
        // r_x targets duty_factor * step_size / 2 (0.5 * 0.2 / 2).
        check(&mut cpg, [0.05, 0.05]);
        cpg.set_params(CpgParams {
            step_size: 0.1,
            step_height: 0.1,
            ..CpgParams::TROT
        })
        .unwrap();
        check(&mut cpg, [0.025, 0.1]);
    }

    #[test]
    fn shared_modulation_is_bit_identical_to_none() {
        for (gait, params) in [
            (Gait::Trot, CpgParams::TROT),
            (Gait::Walk, CpgParams::CRAWL),
        ] {
            let mut plain = Cpg::new(params, gait).unwrap();
            let mut modulated = plain;
            modulated
                .set_modulation(Some(LegModulation::shared(&params)))
                .unwrap();
            for _ in 0..3000 {
                plain.step(DT);
                modulated.step(DT);
                assert_eq!(plain.phases(), modulated.phases());
                assert_eq!(plain.toe_targets(), modulated.toe_targets());
                assert_eq!(plain.phase_rates(), modulated.phase_rates());
            }
        }
    }

    #[test]
    fn per_leg_targets_and_frequencies_act_per_leg() {
        let p = CpgParams::TROT;
        let mut cpg = Cpg::new(p, Gait::Trot).unwrap();
        let m = LegModulation {
            frequency: [1.0, 1.2, 1.4, 1.6],
            step_size: [0.1, 0.2, 0.3, 0.4],
            step_height: [0.02, 0.04, 0.06, 0.08],
        };
        cpg.set_modulation(Some(m)).unwrap();
        assert_eq!(cpg.leg_frequencies(), m.frequency);
        run(&mut cpg, 3.0);
        for leg in 0..4 {
            let [r_x, r_z] = cpg.amplitudes()[leg];
            assert!((r_x - 0.5 * p.duty_factor * m.step_size[leg]).abs() < 1e-3);
            assert!((r_z - m.step_height[leg]).abs() < 1e-3);
        }
        // With zero coupling each phase turns at its own 2pi f_i.
        cpg.set_params(CpgParams {
            coupling: 1e-300,
            ..p
        })
        .unwrap();
        for (rate, f) in cpg.phase_rates().iter().zip(m.frequency) {
            assert!((rate - std::f64::consts::TAU * f).abs() < 1e-9);
        }
    }

    #[test]
    fn bad_entries_are_refused_by_name_and_the_old_modulation_kept() {
        let mut cpg = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
        let good = LegModulation::shared(&CpgParams::TROT);
        cpg.set_modulation(Some(good)).unwrap();
        let mut bad = good;
        bad.frequency[2] = 0.0;
        assert_eq!(
            cpg.set_modulation(Some(bad)).unwrap_err().parameter,
            "frequency[2]"
        );
        let mut bad = good;
        bad.step_height[1] = f64::NAN;
        assert_eq!(
            cpg.set_modulation(Some(bad)).unwrap_err().parameter,
            "step_height[1]"
        );
        let mut bad = good;
        bad.step_size[3] = 0.6;
        assert_eq!(
            cpg.set_modulation(Some(bad)).unwrap_err().parameter,
            "step_size[3]"
        );
        assert_eq!(cpg.modulation(), Some(good));
    }

    #[test]
    fn validate_rejects_nan_and_out_of_range_values_by_name() {
        assert_eq!(CpgParams::TROT.validate(), Ok(()));
        assert_eq!(CpgParams::CRAWL.validate(), Ok(()));
        type Setter = fn(&mut CpgParams, f64);
        let fields: [(&str, Setter, f64, f64); 8] = [
            ("step_frequency", |p, v| p.step_frequency = v, 0.0, 5.01),
            ("step_height", |p, v| p.step_height = v, -0.01, 0.21),
            ("step_size", |p, v| p.step_size = v, -0.01, 0.51),
            ("stance_height", |p, v| p.stance_height = v, 0.29, 0.57),
            ("foot_spread", |p, v| p.foot_spread = v, -0.01, 0.21),
            ("duty_factor", |p, v| p.duty_factor = v, 0.29, 0.91),
            ("coupling", |p, v| p.coupling = v, 0.0, 51.0),
            ("amplitude_gain", |p, v| p.amplitude_gain = v, 0.0, 101.0),
        ];
        for (name, set, low, high) in fields {
            for value in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, low, high] {
                let mut params = CpgParams::TROT;
                set(&mut params, value);
                let err = params.validate().unwrap_err();
                assert_eq!(err.parameter, name);
                let message = err.to_string();
                assert!(
                    message.contains(name) && message.contains(&value.to_string()),
                    "{message}"
                );
                assert!(Cpg::new(params, Gait::Trot).is_err());
                let mut cpg = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
                assert_eq!(cpg.set_params(params).unwrap_err().parameter, name);
                assert_eq!(cpg.params(), CpgParams::TROT);
            }
        }
        let err = CpgParams {
            step_frequency: f64::NAN,
            ..CpgParams::TROT
        }
        .validate()
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "step_frequency = NaN Hz is outside the allowed range (0, 5] Hz"
        );
        let mut cpg = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
        assert_eq!(
            cpg.set_offsets([0.0, 1.0, f64::NAN, 0.0])
                .unwrap_err()
                .parameter,
            "phase_offsets[2]"
        );
        assert_eq!(cpg.offsets(), Gait::Trot.phase_offsets());
    }
}
