//! How an episode starts, shared by `QuadTrot-v0` ([`crate::task::env`]) and `QuadCPG-v0`
//! ([`crate::task::quadcpg`]): the standing pose with seeded joint noise, the task's command
//! draws, the per-reset randomisation of the model, the pose placed on the terrain and the
//! push schedule, in that order from one generator (so that off draws nothing, and the
//! order of the draws is part of each env's bits).

use std::sync::Arc;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::error::Error;
use crate::gait::closed_loop::Walker;
use crate::physics::lanes::Lane;
use crate::physics::model::Model;
use crate::physics::perturb::{PushSchedule, Pusher, Randomization};
use crate::physics::state::{Data, State};
use crate::physics::step::Controls;

/// What an episode start draws, besides the task's commands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    /// The standing pose (hips `stance_height` above the ground, feet flat, at rest, joint
    /// noise ±`reset_noise` rad), placed on the terrain.
    pub state: State,
    /// The push schedule's state at the start.
    pub pusher: Pusher,
}

/// Starts an episode on `base` (the model of the configuration): standing pose
/// ([`crate::gait::pose::standing_state`]) plus uniform joint-angle noise of half-width
/// `reset_noise` (rad), then `draw_commands` (the task's commanded values, from the same
/// generator), then — if `randomization` is on — a fresh model drawn around `base.params`
/// on `base`'s terrain (written to `model`; left alone otherwise), the pose placed on the
/// ground of `model` ([`crate::physics::contact::place_on_ground`]) and the first push drawn.
#[allow(clippy::too_many_arguments)]
pub fn start_episode<T>(
    base: &Arc<Model>,
    model: &mut Arc<Model>,
    stance: (f64, f64),
    reset_noise: f64,
    randomization: &Randomization,
    push: PushSchedule,
    rng: &mut ChaCha8Rng,
    draw_commands: impl FnOnce(&mut ChaCha8Rng) -> T,
) -> (Start, T) {
    let mut state =
        crate::gait::pose::standing_state(model, stance.0, stance.1).expect("validated stance");
    if reset_noise > 0.0 {
        for q in state.joint_positions.iter_mut() {
            *q += rng.random_range(-reset_noise..=reset_noise);
        }
    }
    let commands = draw_commands(rng);
    if randomization.is_on() {
        let p = randomization.sample(&base.params, rng);
        let drawn = Model::new(p).expect("validated randomisation ranges");
        *model = Arc::new(drawn.with_terrain(base.terrain.clone()));
    }
    crate::physics::contact::place_on_ground(model, &mut state);
    let pusher = Pusher::new(push, state.time, rng);
    (Start { state, pusher }, commands)
}

/// Computes `data` for `state` (kinematics and contacts) and latches the touchdown of the
/// feet that start on the ground, so that the first observation's contact flags are right
/// (the first step would latch the same points).
pub fn settle_contacts(model: &Model, state: &mut State, data: &mut Data) {
    crate::physics::dynamics::forward_kinematics(model, state, data);
    crate::physics::contact::apply_contacts(model, state, data);
    state.contact = data.contact_next;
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

/// What one closed-loop physics step of an env needs, its lane: the walker's references held
/// by the servos, the aid as configured, the push of `pusher` at the state's time (when
/// `pushes`), and the Euler angles the previous step's fall test left in `controls` (the aid
/// reuses them; `None` after a reset).
#[allow(clippy::too_many_arguments)]
pub(crate) fn closed_loop_lane<'a>(
    model: &'a Model,
    state: &'a mut State,
    data: &'a mut Data,
    controls: &'a mut Controls,
    walker: &Walker,
    aid: bool,
    pushes: bool,
    pusher: &mut Pusher,
    rng: &mut ChaCha8Rng,
) -> Lane<'a> {
    let angles = controls.trunk_angles.take();
    *controls = Controls::holding(walker.joint_reference(), aid);
    controls.trunk_angles = angles;
    if pushes {
        controls.push_force = pusher.force_at(state.time, rng);
    }
    Lane {
        model,
        state,
        data,
        controls,
    }
}
