//! What `QuadTrot-v0` ([`crate::task::quadtrot`]) and `QuadCPG-v0` ([`crate::task::quadcpg`])
//! share: the robot in its closed loop ([`Robot`]), how an episode starts — the standing pose
//! with seeded joint noise, the task's command draws, the per-reset randomisation of the
//! model, the pose placed on the terrain and the push schedule, in that order from one
//! generator (so that off draws nothing, and the order of the draws is part of each env's
//! bits) — and the physics steps of a decision, one lane each ([`Robot::next_lane`],
//! [`Robot::after_physics`]).

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::Error;
use crate::gait::closed_loop::{FallCriterion, Walker};
use crate::gait::cpg::{CpgParams, Gait};
use crate::physics::lanes::Lane;
use crate::physics::model::{Model, ModelParams};
use crate::physics::perturb::{PushSchedule, Pusher, Randomization};
use crate::physics::state::{Data, State};
use crate::physics::step::Controls;

use super::options::EpisodeOptions;
use super::units::Units;
use super::zmp_meter::{ZmpMeter, ZmpSample};

/// Magnitude bound of the observation components that have no physical bound (trunk
/// velocities and height, joint angles and rates; m, m/s, rad, rad/s), in both envs: they are
/// clamped to ±`OBS_LIMIT`, so that the observation space is bounded. Far above any state of
/// an episode (joint rates stay below ~100 rad/s); only the last finite state of a diverged
/// simulation can reach it.
pub const OBS_LIMIT: f64 = 1e4;

/// An episode as its env's `episode_record` gives it: enough to rebuild it bit for bit (the
/// simulation is deterministic).
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeRecord {
    /// ChaCha8 seed of the generator at the episode's reset.
    pub seed: [u8; 32],
    /// Its stream.
    pub stream: u64,
    /// Its word position.
    pub word_pos: u128,
    /// The actions applied, row-major.
    pub actions: Vec<f64>,
    /// Their units (one per episode: the units of its last step).
    pub units: Units,
    /// What the episode's reset set instead of drawing (and its curriculum level).
    pub options: EpisodeOptions,
}

/// What a robot's episodes switch on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switches {
    /// The virtual walking aid of §5.4.1 (eq. 5.3).
    pub aid: bool,
    /// The push schedule.
    pub pushes: bool,
    /// The §4.5 start-up hold at each episode's start.
    pub startup_hold: bool,
    /// The hybrid CPG–ZMP reference ([`crate::gait::closed_loop::Walker::set_zmp_reference`]);
    /// `None`: the pure CPG.
    pub zmp_reference: Option<crate::gait::zmp_reference::ZmpReferenceParams>,
}

/// The simulated robot in its closed loop (CPG → IK → servos → dynamics), the part of an
/// episode both envs run alike.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The model built from the configuration's model parameters.
    pub base_model: Arc<Model>,
    /// The model in use (`base_model`, or one drawn around it per reset when randomisation
    /// is on).
    pub model: Arc<Model>,
    /// The robot state.
    pub state: State,
    /// The outputs of the last physics step.
    pub data: Data,
    /// The closed-loop controller (CPG, IK, servos).
    pub walker: Walker,
    /// When the robot has fallen, checked after every physics step.
    pub fall: FallCriterion,
    /// The controls of the physics step in progress; between steps they keep the Euler
    /// angles of the last fall test (the virtual aid reuses them; `None` after a reset).
    pub controls: Controls,
    /// The push schedule.
    pub pusher: Pusher,
    /// The episode's generator (every draw of an episode, in the order of the env).
    pub rng: ChaCha8Rng,
    /// The generator as it was at the episode's start.
    pub episode_rng: ChaCha8Rng,
    /// The actions applied since the episode's start, row-major (the env appends them).
    pub actions: Vec<f64>,
    /// Physics steps left in the decision in progress (0: its physics is over).
    pub remaining: usize,
    /// The episode's ZMP samples ([`ZmpMeter`]), taken after every physics step's fall test.
    pub zmp: ZmpMeter,
    /// The options of the episode in progress (recorded with it).
    pub options: EpisodeOptions,
    /// The options the next [`Robot::start`] takes (then cleared: options last one episode).
    pub next_options: EpisodeOptions,
    /// World (x, y) offset of the standing pose at [`Robot::start`], m (the curriculum
    /// level's band of ground; default 0).
    pub start_offset: [f64; 2],
    switches: Switches,
}

impl Robot {
    /// The robot of `model` with `walker`, falling by `fall`, with what `switches` turns on;
    /// its state is `state` and its generator seeded with 0 until
    /// the first [`Robot::start`].
    pub fn new(
        model: Arc<Model>,
        state: State,
        walker: Walker,
        fall: FallCriterion,
        switches: Switches,
    ) -> Robot {
        let model_dt = model.dt();
        Robot {
            base_model: model.clone(),
            model,
            state,
            data: Data::default(),
            walker,
            fall,
            controls: Controls::holding([0.0; crate::physics::model::N_JOINTS], false),
            pusher: Pusher::new(PushSchedule::OFF, 0.0, &mut ChaCha8Rng::seed_from_u64(0)),
            rng: ChaCha8Rng::seed_from_u64(0),
            episode_rng: ChaCha8Rng::seed_from_u64(0),
            actions: Vec::new(),
            remaining: 0,
            zmp: ZmpMeter::new(model_dt),
            options: EpisodeOptions::default(),
            next_options: EpisodeOptions::default(),
            start_offset: [0.0; 2],
            switches,
        }
    }

    /// Starts an episode from the generator as it is: the standing pose
    /// ([`crate::gait::pose::standing_state`]) of the `cpg`'s stance height and foot spread
    /// plus uniform joint-angle noise of half-width `reset_noise` (rad), moved by
    /// [`Robot::start_offset`], then `draw_commands`
    /// (the task's commanded values, from the same generator, given the episode's options
    /// [`Robot::next_options`], which it takes; returned), then — if
    /// `randomization` is on — a fresh model drawn around `base_model.params` on its terrain,
    /// the pose placed on the ground of the model ([`crate::physics::contact::place_on_ground`])
    /// and the first push of the schedule `push` drawn. The walker restarts with `cpg` and
    /// `gait`; the contacts of the feet that start on the ground are latched, so that the
    /// first observation's contact flags are right (the first step would latch the same
    /// points).
    pub fn start<T>(
        &mut self,
        (cpg, gait): (CpgParams, Gait),
        reset_noise: f64,
        randomization: &Randomization,
        push: PushSchedule,
        draw_commands: impl FnOnce(&mut ChaCha8Rng, &EpisodeOptions) -> T,
    ) -> T {
        self.episode_rng = self.rng.clone();
        self.actions.clear();
        self.options = std::mem::take(&mut self.next_options);
        let rng = &mut self.rng;
        let mut state =
            crate::gait::pose::standing_state(&self.base_model, cpg.stance_height, cpg.foot_spread)
                .expect("validated stance");
        if reset_noise > 0.0 {
            for q in state.joint_positions.iter_mut() {
                *q += rng.random_range(-reset_noise..=reset_noise);
            }
        }
        if self.start_offset != [0.0; 2] {
            state.base_position.x += self.start_offset[0];
            state.base_position.y += self.start_offset[1];
        }
        let commands = draw_commands(rng, &self.options);
        if randomization.is_on() {
            let p = randomization.sample(&self.base_model.params, rng);
            let drawn = Model::new(p).expect("validated randomisation ranges");
            self.model = Arc::new(drawn.with_terrain(self.base_model.terrain.clone()));
        }
        crate::physics::contact::place_on_ground(&self.model, &mut state);
        self.pusher = Pusher::new(push, state.time, rng);
        self.state = state;
        self.controls.trunk_angles = None;
        self.remaining = 0;
        self.zmp = ZmpMeter::new(self.model.dt());
        self.walker = Walker::new(&self.model, cpg, gait).expect("validated CPG parameters");
        self.walker
            .set_zmp_reference(self.switches.zmp_reference)
            .expect("validated hybrid parameters");
        if self.switches.startup_hold {
            self.walker.cpg.set_hold_until_locked(true);
        }
        crate::physics::dynamics::forward_kinematics(&self.model, &self.state, &mut self.data);
        crate::physics::contact::apply_contacts(&self.model, &self.state, &mut self.data);
        self.state.contact = self.data.contact_next;
        commands
    }

    /// What reproduces the episode so far: the generator as it was at the episode's start
    /// and the actions applied since, in `units`.
    pub fn record(&self, units: Units) -> EpisodeRecord {
        EpisodeRecord {
            seed: self.episode_rng.get_seed(),
            stream: self.episode_rng.get_stream(),
            word_pos: self.episode_rng.get_word_pos(),
            actions: self.actions.clone(),
            units,
            options: self.options,
        }
    }

    /// The first part of a replay of `record` by an env of `dim` action components: the
    /// generator and the next episode's options set to the record's; the env then starts an
    /// episode continuing it and applies the record's actions.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `record.actions` when their number is not a
    /// multiple of `dim` (nothing changes).
    pub fn rewind(&mut self, record: &EpisodeRecord, dim: usize) -> Result<(), Error> {
        if !record.actions.len().is_multiple_of(dim) {
            return Err(Error::invalid(
                "record.actions",
                format!("{} values", record.actions.len()),
                &format!("a multiple of the action dimension {dim}"),
            ));
        }
        let mut rng = ChaCha8Rng::from_seed(record.seed);
        rng.set_stream(record.stream);
        rng.set_word_pos(record.word_pos);
        self.rng = rng;
        self.next_options = record.options;
        Ok(())
    }

    /// The next physics step of the decision in progress as a lane, or `None` when its
    /// physics is over: the servos hold the walker's references, the aid as configured, the
    /// push of the schedule at the state's time (when pushes are on), and the Euler angles
    /// the previous step's fall test left in the controls.
    pub fn next_lane(&mut self) -> Option<Lane<'_>> {
        if self.remaining == 0 {
            return None;
        }
        let angles = self.controls.trunk_angles.take();
        self.controls = Controls::holding(self.walker.joint_reference(), self.switches.aid);
        self.controls.trunk_angles = angles;
        if self.switches.pushes {
            self.controls.push_force = self.pusher.force_at(self.state.time, &mut self.rng);
        }
        Some(Lane {
            model: &self.model,
            state: &mut self.state,
            data: &mut self.data,
            controls: &mut self.controls,
        })
    }

    /// Completes the physics step of [`Robot::next_lane`] whose outcome is `stepped`. `None`
    /// when it diverged (the decision's physics is then over); otherwise the CPG advances by
    /// the time step, the servo references follow, the fall test runs on the new state, and
    /// the result is the trunk's roll, pitch, yaw (rad) and whether it fell (which ends the
    /// decision's physics).
    pub fn after_physics(&mut self, stepped: Result<(), Error>) -> Option<([f64; 3], bool)> {
        if stepped.is_err() {
            self.remaining = 0;
            return None;
        }
        self.walker.cpg.step(self.model.dt());
        self.walker.update_references(&self.model);
        let angles = self.state.roll_pitch_yaw();
        self.controls.trunk_angles = Some(angles);
        let fell = self
            .fall
            .has_fallen_at(angles, &self.state, &self.model.terrain);
        if fell {
            self.remaining = 0;
        } else {
            self.remaining -= 1;
        }
        self.zmp.after_step(&self.model, &self.state);
        Some((angles, fell))
    }

    /// The ZMP of the current state ([`super::zmp_sample`], reusing the meter's sample of it when
    /// the last step was sampled): what a step's `info` reports at its end; `None` when
    /// nothing pushes on the ground.
    pub fn zmp_now(&self) -> Option<ZmpSample> {
        self.zmp.now(&self.model, &self.state)
    }
}

/// Refuses a `model` an env is given that was not built from its configuration's model
/// parameters `params` (`build`: how the configuration builds it, which the error names).
///
/// # Errors
/// [`Error::InvalidParameter`] naming `model`.
pub fn check_model(model: &Model, params: &ModelParams, build: &str) -> Result<(), Error> {
    if model.params != *params {
        return Err(Error::invalid(
            "model",
            "a model built from other parameters than config.model",
            build,
        ));
    }
    Ok(())
}

/// A value drawn uniformly from `[lo, hi]` with `rng`, or `lo` without a draw when the range is
/// a single value (a fixed command: the generator then advances only for ranged commands).
pub fn draw_in<R: Rng>(rng: &mut R, (lo, hi): (f64, f64)) -> f64 {
    if hi > lo {
        rng.random_range(lo..=hi)
    } else {
        lo
    }
}

/// The checks every env's step makes before anything changes: `action` has `dim` entries, all
/// finite, and the episode has not ended (`done`).
///
/// # Errors
/// [`Error::InvalidParameter`] naming `action` (wrong length, NaN or inf) or `step` (after the
/// episode ended).
pub fn check_step(action: &[f64], dim: usize, done: bool) -> Result<(), Error> {
    if action.len() != dim {
        return Err(Error::invalid(
            "action",
            format!("an array of length {}", action.len()),
            &format!("shape ({dim},)"),
        ));
    }
    crate::error::check_finite("action", action)?;
    if done {
        return Err(Error::invalid(
            "step",
            "called after the episode ended",
            "reset() first",
        ));
    }
    Ok(())
}
