//! The `QuadCPG-v0` batch: [`crate::task::batch::Batch`] over [`QuadCpgEnv`] (rayon,
//! NEXT_STEP autoreset; every sub-environment owns its state and generator, so the results
//! are bit-identical to N single environments with the same seeds, whatever the number of
//! threads).

use std::sync::Arc;

use crate::error::Error;
use crate::task::batch::{Batch, BatchEnv};
use crate::task::quadcpg::env::{CpgStep, CpgSummary, QuadCpgEnv};
use crate::task::quadcpg::QuadCpgConfig;

/// A batch of `QuadCPG-v0` environments.
pub type CpgBatch = Batch<QuadCpgEnv>;

/// `n` copies of the environment of `config` on a pool of `threads` workers (0 = one per
/// core); sub-env `i` starts from seed `i` until the first seeded reset.
pub fn new_batch(config: QuadCpgConfig, n: usize, threads: usize) -> Result<CpgBatch, Error> {
    let model = Arc::new(config.build_model()?);
    let env = QuadCpgEnv::new(Arc::new(config), model)?;
    Batch::from_env(env, CpgStep::ZERO, n, threads)
}

impl BatchEnv for QuadCpgEnv {
    type Step = CpgStep;
    type Summary = CpgSummary;
    fn reset(&mut self, seed: u64) {
        QuadCpgEnv::reset(self, seed)
    }
    fn reset_with_rng(&mut self) {
        QuadCpgEnv::reset_with_rng(self)
    }
    fn step(&mut self, action: &[f64]) -> Result<CpgStep, Error> {
        QuadCpgEnv::step(self, action)
    }
    fn observation(&self, out: &mut [f64]) {
        QuadCpgEnv::observation(self, out)
    }
    fn summary(&self) -> CpgSummary {
        QuadCpgEnv::summary(self)
    }
    fn action_dim(&self) -> usize {
        self.config().action_dim()
    }
    fn observation_dim(&self) -> usize {
        self.config().observation_dim()
    }
    fn ended(step: &CpgStep) -> bool {
        step.terminated || step.truncated
    }
    /// Zero, with the new episode's commands.
    fn autoreset_step(&self, _previous: &CpgStep) -> CpgStep {
        CpgStep {
            command: self.command(),
            ..CpgStep::ZERO
        }
    }
    fn step_group(
        envs: &mut [(&mut QuadCpgEnv, &[f64])],
        backend: crate::physics::lanes::Backend,
        cache: &mut crate::task::lanes::LaneCache,
    ) -> Result<Vec<CpgStep>, Error> {
        crate::task::lanes::step_envs(envs, backend, cache)
    }
}
