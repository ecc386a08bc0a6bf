//! Amplitude dynamics of the CPG (thesis eq. (4.2)), read as a critically
//! damped second-order filter (see [`crate::gait::cpg::Cpg`]).

/// Critically damped second-order state of the amplitude dynamics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Damped {
    pub(super) value: f64,
    pub(super) rate: f64,
}

impl Damped {
    pub(super) fn at_rest(value: f64) -> Self {
        Self { value, rate: 0.0 }
    }

    /// One semi-implicit Euler step of `r'' = a (a/4 (target - r) - r')`.
    pub(super) fn step(&mut self, target: f64, gain: f64, h: f64) {
        self.rate += h * gain * (0.25 * gain * (target - self.value) - self.rate);
        self.value += h * self.rate;
    }
}

#[cfg(test)]
mod tests {
    use crate::gait::cpg::testing::*;
    use crate::gait::cpg::{Cpg, CpgParams, Gait};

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
}
