//! The ZMP measured in every episode of both envs: the ground reaction's ZMP and its signed
//! support margin ([`crate::physics::zmp`]) sampled every [`ZMP_SAMPLE_PERIOD`] of simulated
//! time from the episode's start, with the episode's minimum and mean margin over those
//! samples, and the instant value at the end of each env step for its `info`.
//!
//! Each sample is the support of the state after a physics step, with the contact forces its
//! next step applies (the same as `simulate`'s rollout records). The meter reads the state
//! and never writes it: the simulation's bits do not depend on it.

use crate::physics::model::Model;
use crate::physics::state::State;
use crate::physics::zmp::support;

/// Simulated time between the ZMP samples of an episode's summary, s: the LIPM preview's
/// period, 10 physics steps at the default 1 ms. Fine enough to resolve a 0.4 s trot half
/// cycle's weight transfer (its smoothstep ramps last ≥ 40 ms at 10 % transfer); the samples
/// cost one kinematics and contact pass each, a few percent of the physics.
pub const ZMP_SAMPLE_PERIOD: f64 = 0.01;

/// The ZMP at one instant: its position on the support plane (world frame, m) and its signed
/// margin to the support polygon (m, positive inside).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZmpSample {
    /// The ZMP, world frame, m.
    pub zmp: [f64; 3],
    /// Signed distance to the support polygon's boundary, m (positive inside).
    pub margin: f64,
}

/// The ZMP of `state` under `model`, or `None` when nothing pushes on the ground.
pub fn zmp_sample(model: &Model, state: &State) -> Option<ZmpSample> {
    support(model, state).map(|s| ZmpSample {
        zmp: [s.zmp.x, s.zmp.y, s.zmp.z],
        margin: s.margin,
    })
}

/// `zmp`'s x, y, z (world frame, m) and margin (m), NaN for `None`: the `zmp_x`, `zmp_y`,
/// `zmp_z` and `support_margin` info columns of a step in both envs.
pub fn zmp_values(zmp: Option<ZmpSample>) -> [f64; 4] {
    match zmp {
        Some(ZmpSample {
            zmp: [x, y, z],
            margin,
        }) => [x, y, z, margin],
        None => [f64::NAN; 4],
    }
}

/// An episode's ZMP samples so far: their count, minimum and sum of the margin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ZmpMeter {
    every: usize,
    countdown: usize,
    samples: usize,
    min_margin: f64,
    sum_margin: f64,
    /// The sample of the last counted step, if that step was sampled (`Some(None)`: sampled,
    /// nothing touching), so that the state's ZMP is not computed twice.
    latest: Option<Option<ZmpSample>>,
}

impl ZmpMeter {
    /// A meter for an episode starting now, sampling every [`ZMP_SAMPLE_PERIOD`] of
    /// simulated time at the time step `dt` (s): every `round(period / dt)` steps, at least 1.
    pub fn new(dt: f64) -> ZmpMeter {
        let every = ((ZMP_SAMPLE_PERIOD / dt).round() as usize).max(1);
        ZmpMeter {
            every,
            countdown: every,
            samples: 0,
            min_margin: f64::INFINITY,
            sum_margin: 0.0,
            latest: None,
        }
    }

    /// Counts one physics step that ended in `state`, sampling it when its turn has come.
    #[inline]
    pub fn after_step(&mut self, model: &Model, state: &State) {
        self.countdown -= 1;
        if self.countdown > 0 {
            self.latest = None;
            return;
        }
        self.countdown = self.every;
        let sample = zmp_sample(model, state);
        if let Some(s) = sample {
            self.samples += 1;
            self.min_margin = self.min_margin.min(s.margin);
            self.sum_margin += s.margin;
        }
        self.latest = Some(sample);
    }

    /// The ZMP of `state`, the state of the last counted step: that step's sample when it was
    /// sampled, else [`zmp_sample`] computed now.
    pub fn now(&self, model: &Model, state: &State) -> Option<ZmpSample> {
        match self.latest {
            Some(sample) => sample,
            None => zmp_sample(model, state),
        }
    }

    /// The smallest margin over the samples with a ground reaction, m (`None`: none yet).
    pub fn min_margin(&self) -> Option<f64> {
        (self.samples > 0).then_some(self.min_margin)
    }

    /// The mean margin over the samples with a ground reaction, m (`None`: none yet).
    pub fn mean_margin(&self) -> Option<f64> {
        (self.samples > 0).then(|| self.sum_margin / self.samples as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::pose::standing_state;
    use crate::physics::contact::place_on_ground;
    use crate::physics::model::ModelParams;

    #[test]
    fn samples_every_period_and_keeps_min_and_mean() {
        let model = Model::new(ModelParams::default()).unwrap();
        let mut state = standing_state(&model, 0.5, 0.0).unwrap();
        place_on_ground(&model, &mut state);
        // 2 mm into the ground: the soles push (exactly on it they carry nothing).
        state.base_position.z -= 0.002;
        let mut meter = ZmpMeter::new(model.dt());
        assert_eq!(meter.every, 10);
        for _ in 0..9 {
            meter.after_step(&model, &state);
        }
        assert_eq!(meter.min_margin(), None);
        meter.after_step(&model, &state);
        let one = zmp_sample(&model, &state).unwrap().margin;
        assert_eq!(meter.min_margin(), Some(one));
        assert_eq!(meter.mean_margin(), Some(one));
        for _ in 0..10 {
            meter.after_step(&model, &state);
        }
        assert_eq!(meter.samples, 2);
        assert_eq!(meter.mean_margin(), Some((one + one) / 2.0));
    }
}
