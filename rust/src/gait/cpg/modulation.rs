//! Per-leg modulation of the CPG (issue 11, item 3): a frequency `omega_i / 2pi` per leg in
//! eq. (4.1) and per-leg amplitude targets of eq. (4.2), as a closed-loop controller sets them
//! at its control rate (CPG-RL, Bellegarda & Ijspeert 2022). Without a modulation every leg
//! takes the shared [`CpgParams`] values, and the network is bit for bit the thesis's.

use super::params::{check, CpgError, CpgParams};
use super::Cpg;

/// Per-leg targets of the oscillators, leg order FL, FR, HL, HR; the same ranges as the
/// shared fields of [`CpgParams`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegModulation {
    /// `omega_i / 2pi` of eq. (4.1) per leg (Hz), each in (0, 5].
    pub frequency: [f64; 4],
    /// Step size B of eq. (5.1) per leg (m), each in [0, 0.5]: the leg's `r_x` targets
    /// `duty_factor * B_i / 2`.
    pub step_size: [f64; 4],
    /// Toe lift amplitude `R_z` of eq. (4.2) per leg (m), each in [0, 0.2].
    pub step_height: [f64; 4],
}

const FREQUENCY_NAMES: [&str; 4] = [
    "frequency[0]",
    "frequency[1]",
    "frequency[2]",
    "frequency[3]",
];
const SIZE_NAMES: [&str; 4] = [
    "step_size[0]",
    "step_size[1]",
    "step_size[2]",
    "step_size[3]",
];
const HEIGHT_NAMES: [&str; 4] = [
    "step_height[0]",
    "step_height[1]",
    "step_height[2]",
    "step_height[3]",
];

impl LegModulation {
    /// Every leg at the shared values of `params`: a network with this modulation steps bit
    /// for bit like one without.
    pub fn shared(params: &CpgParams) -> Self {
        Self {
            frequency: [params.step_frequency; 4],
            step_size: [params.step_size; 4],
            step_height: [params.step_height; 4],
        }
    }

    /// Checks every entry against the range of its [`CpgParams`] field.
    ///
    /// # Errors
    /// [`CpgError`] naming the first bad entry, e.g. `frequency[2]`.
    pub fn validate(&self) -> Result<(), CpgError> {
        for leg in 0..4 {
            check(
                FREQUENCY_NAMES[leg],
                self.frequency[leg],
                0.0,
                5.0,
                true,
                "Hz",
            )?;
            check(SIZE_NAMES[leg], self.step_size[leg], 0.0, 0.5, false, "m")?;
            check(
                HEIGHT_NAMES[leg],
                self.step_height[leg],
                0.0,
                0.2,
                false,
                "m",
            )?;
        }
        Ok(())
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
    use crate::gait::cpg::Gait;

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
}
