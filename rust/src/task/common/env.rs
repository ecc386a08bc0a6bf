//! The one interface every environment implements (EnvPool's `Env`): reset, the phases of a
//! step, done, the observation and the episode summary. The single env, the vector batch
//! ([`crate::task::common::Batch`]) and the population evaluation
//! ([`crate::task::common::evaluate_groups`]) run any [`Env`] and know none by name.
//!
//! A step is exactly [`Env::begin_step`], then [`Env::next_lane`] → one physics step →
//! [`Env::after_physics`] until `next_lane` gives `None`, then [`Env::finish_step`]: the
//! provided [`Env::step_in`] runs the physics steps alone, one after another; a lock-step
//! group ([`crate::task::common::step_envs`]) interleaves them for several envs, with the
//! same bits.

use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::Error;
use crate::gait::closed_loop::Walker;
use crate::physics::lanes::Lane;
use crate::physics::model::{Model, ModelParams};
use crate::physics::state::{Data, State};
use crate::physics::terrain::TerrainSpec;

use super::options::ResetOption;
use super::robot::Robot;
use super::units::Units;

/// An environment of the shared robot ([`Robot`]) in its closed loop.
pub trait Env: Clone + Send + Sync + Sized {
    /// What defines the environment (validated by [`Env::new`]).
    type Config: Clone + Send + Sync;
    /// What one step returns (its info keys are declared beside it).
    type Step: Copy + Send;
    /// What an episode reports when it ends.
    type Summary: Copy + Send;
    /// The result of a step that did nothing, before any step.
    const NO_STEP: Self::Step;

    /// The model of `config` on its terrain (what [`Env::new`] expects).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for model parameters or a terrain out of range.
    fn build_model(config: &Self::Config) -> Result<Model, Error>;

    /// What [`Env::build_model`] builds the model of `config` from: configurations with
    /// equal ones can share one model.
    fn model_spec(config: &Self::Config) -> (&ModelParams, &TerrainSpec);

    /// An environment of a validated configuration on `model` (built from it by
    /// [`Env::build_model`]), reset with seed 0.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the configuration field out of range, or `model`
    /// when it was built from other parameters.
    fn new(config: Arc<Self::Config>, model: Arc<Model>) -> Result<Self, Error>;

    /// The configuration.
    fn config(&self) -> &Self::Config;

    /// The robot in its closed loop, with the episode's generator.
    fn robot(&self) -> &Robot;

    /// The robot, to start an episode or a physics step on it.
    fn robot_mut(&mut self) -> &mut Robot;

    /// Starts an episode continuing the current generator (Gymnasium's `reset()` without a
    /// seed).
    fn reset_with_rng(&mut self);

    /// Starts a step with `action` in `units` (checked; on error nothing changes).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `action` (wrong length, NaN or inf, or units the
    /// env does not take) or `step` (after the episode ended).
    fn begin_step(&mut self, action: &[f64], units: Units) -> Result<(), Error>;

    /// Completes the physics step of [`Env::next_lane`] whose outcome is `stepped`.
    fn after_physics(&mut self, stepped: Result<(), Error>);

    /// Ends the step whose physics is over and returns its result.
    fn finish_step(&mut self) -> Self::Step;

    /// Whether the episode has ended (a further step needs a reset).
    fn is_done(&self) -> bool;

    /// Whether `step` ended the episode (terminated or truncated).
    fn ended(step: &Self::Step) -> bool;

    /// The result an autoreset step reports (it did nothing), after `previous`.
    fn autoreset_step(&self, previous: &Self::Step) -> Self::Step;

    /// Action components.
    fn action_dim(&self) -> usize;

    /// Observation components.
    fn observation_dim(&self) -> usize;

    /// Writes the observation into `out` ([`Env::observation_dim`] entries).
    fn observation(&self, out: &mut [f64]);

    /// Components of the privileged observation, the state an asymmetric critic may see and
    /// the policy must not (0: the env produces none).
    fn privileged_dim(&self) -> usize {
        0
    }

    /// Writes the privileged observation into `out` ([`Env::privileged_dim`] entries).
    fn privileged(&self, _out: &mut [f64]) {}

    /// The options Gymnasium's `reset(options=...)` takes in this configuration (read by
    /// [`crate::task::common::read_options`] into [`Robot::next_options`]).
    fn reset_options(&self) -> Vec<ResetOption>;

    /// The episode summary so far (final once the episode ended).
    fn summary(&self) -> Self::Summary;

    /// Starts an episode with a generator seeded by `seed`.
    fn reset(&mut self, seed: u64) {
        self.robot_mut().rng = ChaCha8Rng::seed_from_u64(seed);
        self.reset_with_rng();
    }

    /// One step with a normalised `action` (finite entries outside [−1, 1] are clipped).
    ///
    /// # Errors
    /// As [`Env::begin_step`]; nothing is simulated then.
    fn step(&mut self, action: &[f64]) -> Result<Self::Step, Error> {
        self.step_in(action, Units::Normalized)
    }

    /// One step with `action` in `units`, its physics steps run alone, in the layout of
    /// [`crate::physics::legs::layout`].
    ///
    /// # Errors
    /// As [`Env::begin_step`]; nothing is simulated then.
    fn step_in(&mut self, action: &[f64], units: Units) -> Result<Self::Step, Error> {
        let layout = crate::physics::legs::layout()?;
        self.begin_step(action, units)?;
        while let Some(lane) = self.next_lane() {
            let stepped = crate::physics::legs::step_with(
                layout,
                lane.model,
                lane.state,
                lane.data,
                lane.controls,
            );
            self.after_physics(stepped);
        }
        Ok(self.finish_step())
    }

    /// The next physics step of the step in progress, as a lane (its controls drawn: the
    /// CPG's references and the push), or `None` when the step's physics is over.
    fn next_lane(&mut self) -> Option<Lane<'_>> {
        self.robot_mut().next_lane()
    }

    /// Whether the step in progress has physics steps left.
    fn physics_pending(&self) -> bool {
        self.robot().remaining > 0
    }

    /// The current robot state.
    fn state(&self) -> &State {
        &self.robot().state
    }

    /// The model in use (randomised per reset when randomisation is on).
    fn model(&self) -> &Model {
        &self.robot().model
    }

    /// The model in use, shared (a randomised reset replaces it).
    fn model_arc(&self) -> &Arc<Model> {
        &self.robot().model
    }

    /// The outputs of the last physics step.
    fn data(&self) -> &Data {
        &self.robot().data
    }

    /// The closed-loop controller (CPG, IK, servos).
    fn walker(&self) -> &Walker {
        &self.robot().walker
    }
}
