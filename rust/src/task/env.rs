//! The episode logic of the `QuadTrot-v0` environment, in Rust so that the single env, the
//! native vector batch and the batch fitness evaluation run the very same code.
//!
//! An episode: reset to the standing pose (plus seeded joint noise), sample the commanded
//! velocity, then at every decision the action sets CPG parameters (held for
//! `decision_steps` physics steps of the closed loop CPG → IK → servos → dynamics). The
//! reward of a decision is minus that interval's share of the selected thesis fitness
//! ([`crate::task::fitness`]): with `F(t) = (t / T) f(t)`, where `f(t)` is the fitness of the
//! episode so far and `T` the episode duration, the balance and energy terms are
//! `r_B = −ΔF_B` and `r_E = −ΔF_E`, so that they telescope: over an episode that runs to `T`,
//! `Σ r_B = −f_B` and `Σ r_E = −f_E` exactly. `reward = w_B r_B + w_E r_E + r_fall`, with
//! `r_fall = −fall_penalty` on the step where the robot falls and 0 otherwise; the episode
//! return is minus the episode fitness reported at the end.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{check_non_negative, check_positive, check_range, Error};
use crate::gait::closed_loop::{walk_step, FallCriterion, Walker};
use crate::gait::cpg::{CpgParams, Gait};
use crate::gait::pose::standing_state;
use crate::physics::model::{Model, ModelParams, FOOT_POINTS, N_LEGS};
use crate::physics::state::{Data, State};
use crate::task::fitness::{Fitness, FitnessAccumulator};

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
}

impl ActionParam {
    /// Every action parameter with its Python name, in documentation order.
    pub const ALL: [(&'static str, ActionParam); 7] = [
        ("step_height", ActionParam::StepHeight),
        ("step_frequency", ActionParam::StepFrequency),
        ("step_size", ActionParam::StepSize),
        ("stance_height", ActionParam::StanceHeight),
        ("duty_factor", ActionParam::DutyFactor),
        ("foot_spread", ActionParam::FootSpread),
        ("phase_offsets", ActionParam::PhaseOffsets),
    ];

    /// Parses the Python name.
    pub fn parse(name: &str) -> Option<ActionParam> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, p)| *p)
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
            ActionParam::StepHeight => (0.03, 0.1),
            ActionParam::StepFrequency => (0.8, 2.5),
            ActionParam::StepSize => (0.01, 0.25),
            ActionParam::StanceHeight => (0.42, 0.54),
            ActionParam::DutyFactor => (0.4, 0.8),
            ActionParam::FootSpread => (0.0, 0.1),
            ActionParam::PhaseOffsets => (-std::f64::consts::PI, std::f64::consts::PI),
        }
    }
}

/// Maps a normalised action component in [−1, 1] (clipped) to `[low, high]`.
#[inline]
pub fn denormalize(a: f64, low: f64, high: f64) -> f64 {
    low + 0.5 * (a.clamp(-1.0, 1.0) + 1.0) * (high - low)
}

/// Everything that defines an environment (validated by [`EnvConfig::validate`]).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvConfig {
    /// Robot, contact, servo, aid and integrator parameters.
    pub model: ModelParams,
    /// Commanded forward velocity range (low, high), m/s; sampled uniformly at each reset
    /// (low == high for a fixed command).
    pub target_velocity: (f64, f64),
    /// The fitness scored.
    pub fitness: Fitness,
    /// w1 of eq. 7.1.
    pub balance_weight: f64,
    /// w2 of eq. 7.1.
    pub energy_weight: f64,
    /// Whether the virtual walking aid acts (the thesis tunes with it on).
    pub virtual_aid: bool,
    /// Gait of the connection matrix.
    pub gait: Gait,
    /// The CPG parameters the action sets, in action order.
    pub action_params: Vec<ActionParam>,
    /// Base CPG parameters (the ones the action does not set).
    pub cpg: CpgParams,
    /// Physics steps per decision.
    pub decision_steps: usize,
    /// Decisions per episode (the episode lasts `decision_steps × episode_decisions × dt`).
    pub episode_decisions: usize,
    /// Half-width of the uniform joint-angle noise at reset, rad.
    pub reset_noise: f64,
    /// The robot has fallen when |roll| or |pitch| exceeds this, rad.
    pub fall_tilt: f64,
    /// The robot has fallen when the trunk centre is lower than this, m.
    pub fall_height: f64,
    /// Added to the episode fitness when the robot falls.
    pub fall_penalty: f64,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            model: ModelParams::default(),
            target_velocity: (0.2, 0.2),
            fitness: Fitness::Balance,
            balance_weight: 1.0,
            energy_weight: 1.0,
            virtual_aid: true,
            gait: Gait::Trot,
            action_params: vec![ActionParam::StepHeight, ActionParam::StepFrequency],
            cpg: CpgParams::TROT,
            decision_steps: 250,
            episode_decisions: 30,
            reset_noise: 0.01,
            fall_tilt: 0.5,
            fall_height: 0.25,
            fall_penalty: 100.0,
        }
    }
}

impl EnvConfig {
    /// Number of action dimensions.
    pub fn action_dim(&self) -> usize {
        self.action_params.iter().map(|p| p.dims()).sum()
    }

    /// Checks every field; the error names the parameter and its allowed range.
    pub fn validate(&self) -> Result<(), Error> {
        self.model.validate()?;
        let (lo, hi) = self.target_velocity;
        check_range("target_velocity", lo, 0.0, 1.0)?;
        check_range("target_velocity", hi, lo, 1.0)?;
        check_non_negative("balance_weight", self.balance_weight)?;
        check_non_negative("energy_weight", self.energy_weight)?;
        if self.action_params.is_empty() {
            return Err(Error::invalid(
                "action_params",
                "()",
                "at least one CPG parameter",
            ));
        }
        for (i, p) in self.action_params.iter().enumerate() {
            if self.action_params[..i].contains(p) {
                return Err(Error::invalid(
                    "action_params",
                    format!("{p:?} twice"),
                    "distinct names",
                ));
            }
        }
        self.cpg
            .validate()
            .map_err(|e| Error::invalid(e.parameter, e.value, &e.to_string()))?;
        if self.decision_steps == 0 || self.decision_steps > 100_000 {
            return Err(Error::invalid(
                "decision_interval",
                self.decision_steps,
                "1 to 100000 physics steps",
            ));
        }
        if self.episode_decisions == 0 {
            return Err(Error::invalid(
                "episode_duration",
                0,
                "at least one decision interval",
            ));
        }
        check_range("reset_noise", self.reset_noise, 0.0, 0.05)?;
        check_range("fall_tilt", self.fall_tilt, 0.05, 1.5)?;
        check_range("fall_height", self.fall_height, 0.0, 0.5)?;
        check_non_negative("fall_penalty", self.fall_penalty)?;
        check_positive("dt", self.model.integrator.dt)?;
        Ok(())
    }

    /// Episode duration T, s.
    pub fn episode_duration(&self) -> f64 {
        (self.decision_steps * self.episode_decisions) as f64 * self.model.integrator.dt
    }
}

/// Number of observation components (see [`EnvCore::observation`]).
pub const OBS_DIM: usize = 61;

/// Magnitude bound of the observation components that have no physical bound (trunk
/// velocities and height, joint angles and rates; m, m/s, rad, rad/s): they are clamped to
/// ±`OBS_LIMIT`, so that the observation space is bounded. Far above any state of an
/// episode (joint rates stay below ~100 rad/s); only the last finite state of a diverged
/// simulation can reach it.
pub const OBS_LIMIT: f64 = 1e4;

/// Observation components clamped to ±[`OBS_LIMIT`].
const OBS_UNBOUNDED: std::ops::Range<usize> = 4..43;

/// Lower and upper bound of every observation component (see [`EnvCore::observation`]):
/// the commanded-velocity range of [`EnvConfig::validate`], the ranges of the Z-Y-X Euler
/// angles, ±1 for sin/cos, 0/1 contact flags, the ranges [`CpgParams::validate`] accepts for
/// the CPG parameters, and ±[`OBS_LIMIT`] for the rest.
pub fn observation_bounds() -> ([f64; OBS_DIM], [f64; OBS_DIM]) {
    use std::f64::consts::{FRAC_PI_2, PI};
    let mut low = [0.0; OBS_DIM];
    let mut high = [0.0; OBS_DIM];
    let ranges: [(std::ops::Range<usize>, f64, f64); 13] = [
        (0..1, 0.0, 1.0),
        (1..2, -PI, PI),
        (2..3, -FRAC_PI_2, FRAC_PI_2),
        (3..4, -PI, PI),
        (OBS_UNBOUNDED, -OBS_LIMIT, OBS_LIMIT),
        (43..51, -1.0, 1.0),
        (51..55, 0.0, 1.0),
        (55..56, 0.0, 0.2),
        (56..57, 0.0, 5.0),
        (57..58, 0.0, 0.5),
        (58..59, 0.3, 0.56),
        (59..60, 0.3, 0.9),
        (60..61, 0.0, 0.2),
    ];
    for (range, lo, hi) in ranges {
        low[range.clone()].fill(lo);
        high[range].fill(hi);
    }
    (low, high)
}

/// What one decision step returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepResult {
    /// `w_B r_B + w_E r_E + r_fall`.
    pub reward: f64,
    /// `r_B = −ΔF_B` (unweighted).
    pub reward_balance: f64,
    /// `r_E = −ΔF_E` (unweighted).
    pub reward_energy: f64,
    /// `−fall_penalty` on a fall, else 0.
    pub reward_fall: f64,
    /// The robot fell or the simulation diverged.
    pub terminated: bool,
    /// The episode reached its duration.
    pub truncated: bool,
    /// The simulation produced a non-finite value (the state is the last finite one).
    pub diverged: bool,
    /// The step size in use, m (eq. 5.1 when not an action).
    pub step_size: f64,
}

impl StepResult {
    /// The result of a step that did nothing (an autoreset step).
    pub fn zero() -> StepResult {
        StepResult {
            reward: 0.0,
            reward_balance: 0.0,
            reward_energy: 0.0,
            reward_fall: 0.0,
            terminated: false,
            truncated: false,
            diverged: false,
            step_size: 0.0,
        }
    }
}

/// The episode's fitness values, reported when it ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeSummary {
    /// The selected fitness of the episode, `−return`: `(t_end / T) f(t_end)` plus the fall
    /// penalty if it fell (for a complete episode, exactly the thesis fitness).
    pub fitness: f64,
    /// f_B (eq. 5.4) over the simulated time, N·m.
    pub fitness_balance: f64,
    /// f_E (eq. 6.1) over the simulated time, J/m.
    pub fitness_energy: f64,
    /// w1 f_B + w2 f_E (eq. 7.1).
    pub fitness_weighted: f64,
    /// Mean forward velocity V̄, m/s.
    pub mean_velocity: f64,
    /// V̄ − commanded velocity, m/s.
    pub velocity_error: f64,
    /// Dimensionless cost of transport P̄ / (m g V̄).
    pub cost_of_transport: f64,
    /// Mean actuator power P̄, W.
    pub mean_power: f64,
    /// Commanded velocity, m/s.
    pub target_velocity: f64,
    /// Simulated time, s.
    pub simulated_time: f64,
    /// Whether the robot fell.
    pub fell: bool,
    /// Whether the simulation diverged.
    pub diverged: bool,
}

/// One environment instance: state, controller and episode bookkeeping. `Clone` is cheap
/// (no heap data besides the shared configuration).
#[derive(Clone, Debug)]
pub struct EnvCore {
    config: std::sync::Arc<EnvConfig>,
    model: std::sync::Arc<Model>,
    state: State,
    data: Data,
    walker: Walker,
    fall: FallCriterion,
    acc: FitnessAccumulator,
    rng: ChaCha8Rng,
    target_velocity: f64,
    decisions: usize,
    shares: (f64, f64),
    step_size: f64,
    done: bool,
    fell: bool,
    diverged: bool,
}

impl EnvCore {
    /// Builds an environment from a validated configuration; call [`EnvCore::reset`] before
    /// stepping.
    pub fn new(
        config: std::sync::Arc<EnvConfig>,
        model: std::sync::Arc<Model>,
    ) -> Result<EnvCore, Error> {
        config.validate()?;
        if model.params != config.model {
            return Err(Error::invalid(
                "model",
                "a model built from other parameters than config.model",
                "Model::new(config.model)",
            ));
        }
        let state = standing_state(&model, config.cpg.stance_height, config.cpg.foot_spread)?;
        let walker = Walker::new(&model, config.cpg, config.gait)?;
        let fall = FallCriterion {
            max_tilt: config.fall_tilt,
            min_height: config.fall_height,
        };
        let mut env = EnvCore {
            walker,
            fall,
            acc: FitnessAccumulator::new(&state),
            config,
            model,
            state,
            data: Data::default(),
            rng: ChaCha8Rng::seed_from_u64(0),
            target_velocity: 0.0,
            decisions: 0,
            shares: (0.0, 0.0),
            step_size: 0.0,
            done: true,
            fell: false,
            diverged: false,
        };
        env.reset(0);
        Ok(env)
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The current robot state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The outputs of the last physics step.
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// Whether the episode has ended (a further step needs a reset).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// Commanded velocity of this episode, m/s.
    pub fn target_velocity(&self) -> f64 {
        self.target_velocity
    }

    /// Starts an episode with a generator seeded by `seed`: standing pose with uniform
    /// joint-angle noise of half-width `reset_noise`, commanded velocity drawn from the range.
    pub fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.reset_with_rng();
    }

    /// Starts an episode continuing the current generator (Gymnasium's `reset()` without a
    /// seed).
    pub fn reset_with_rng(&mut self) {
        let c = &self.config;
        let mut state = standing_state(&self.model, c.cpg.stance_height, c.cpg.foot_spread)
            .expect("validated stance");
        if c.reset_noise > 0.0 {
            for q in state.joint_positions.iter_mut() {
                *q += self.rng.random_range(-c.reset_noise..=c.reset_noise);
            }
        }
        let (lo, hi) = c.target_velocity;
        self.target_velocity = if hi > lo {
            self.rng.random_range(lo..=hi)
        } else {
            lo
        };
        self.state = state;
        self.walker = Walker::new(&self.model, c.cpg, c.gait).expect("validated CPG parameters");
        self.acc = FitnessAccumulator::new(&state);
        self.decisions = 0;
        self.shares = (0.0, 0.0);
        self.step_size = c.cpg.step_size;
        self.done = false;
        self.fell = false;
        self.diverged = false;
        crate::physics::dynamics::forward_kinematics(&self.model, &self.state, &mut self.data);
        crate::physics::contact::apply_contacts(&self.model, &self.state, &mut self.data);
        // The feet start on the ground: latch their touchdown now, so the first observation's
        // contact flags are right (the first step would latch the same points).
        self.state.contact = self.data.contact_next;
    }

    /// The CPG parameters an action gives (clipped to bounds; eq. 5.1 for the step size when
    /// it is not an action) and the phase offsets it sets, if any.
    pub fn action_to_cpg(&self, action: &[f64]) -> (CpgParams, Option<[f64; 4]>) {
        let c = &self.config;
        let mut p = c.cpg;
        let mut offsets = None;
        let mut i = 0;
        let mut has_size = false;
        for param in &c.action_params {
            let (lo, hi) = param.bounds();
            let x = denormalize(action[i], lo, hi);
            match param {
                ActionParam::StepHeight => p.step_height = x,
                ActionParam::StepFrequency => p.step_frequency = x,
                ActionParam::StepSize => {
                    p.step_size = x;
                    has_size = true;
                }
                ActionParam::StanceHeight => p.stance_height = x,
                ActionParam::DutyFactor => p.duty_factor = x,
                ActionParam::FootSpread => p.foot_spread = x,
                ActionParam::PhaseOffsets => {
                    offsets = Some([
                        0.0,
                        x,
                        denormalize(action[i + 1], lo, hi),
                        denormalize(action[i + 2], lo, hi),
                    ]);
                }
            }
            i += param.dims();
        }
        if !has_size {
            // Eq. 5.1: v = B ω, kept inside what the CPG accepts.
            p.step_size = (self.target_velocity / p.step_frequency).clamp(0.0, 0.5);
        }
        (p, offsets)
    }

    /// Applies one action for `decision_steps` physics steps.
    ///
    /// `action` must have [`EnvConfig::action_dim`] finite entries (checked; on error nothing
    /// is simulated); finite entries outside [−1, 1] are clipped.
    pub fn step(&mut self, action: &[f64]) -> Result<StepResult, Error> {
        let dim = self.config.action_dim();
        if action.len() != dim {
            return Err(Error::invalid(
                "action",
                format!("an array of length {}", action.len()),
                &format!("shape ({dim},)"),
            ));
        }
        crate::error::check_finite("action", action)?;
        if self.done {
            return Err(Error::invalid(
                "step",
                "called after the episode ended",
                "reset() first",
            ));
        }
        let (params, offsets) = self.action_to_cpg(action);
        self.walker.set_params(params)?;
        if let Some(o) = offsets {
            self.walker
                .cpg
                .set_offsets(o)
                .map_err(|e| Error::invalid(e.parameter, e.value, &e.to_string()))?;
        }
        self.step_size = params.step_size;
        let dt = self.model.dt();
        let aid = self.config.virtual_aid;
        let mut result = StepResult {
            step_size: params.step_size,
            ..StepResult::zero()
        };
        for _ in 0..self.config.decision_steps {
            let stepped = walk_step(
                &self.model,
                &mut self.state,
                &mut self.data,
                &mut self.walker,
                aid,
            );
            if stepped.is_err() {
                self.diverged = true;
                break;
            }
            self.acc.add_step(dt, &self.data, &self.state);
            if self.fall.has_fallen(&self.state) {
                self.fell = true;
                break;
            }
        }
        self.decisions += 1;
        let c = &self.config;
        result.terminated = self.fell || self.diverged;
        result.diverged = self.diverged;
        result.truncated = !result.terminated && self.decisions >= c.episode_decisions;
        // t / T; exactly 1 at the end of a complete episode (the summed time step drifts by
        // ulps from T), so that its fitness is exactly the thesis fitness f(T).
        let scale = if result.truncated {
            1.0
        } else {
            self.acc.time / c.episode_duration()
        };
        let shares = (scale * self.acc.balance(), scale * self.acc.energy());
        result.reward_balance = -(shares.0 - self.shares.0);
        result.reward_energy = -(shares.1 - self.shares.1);
        self.shares = shares;
        if result.terminated {
            result.reward_fall = -c.fall_penalty;
        }
        let (wb, we) = c.fitness.weights(c.balance_weight, c.energy_weight);
        result.reward = wb * result.reward_balance + we * result.reward_energy + result.reward_fall;
        self.done = result.terminated || result.truncated;
        Ok(result)
    }

    /// The episode's fitness values so far (final once the episode ended).
    pub fn summary(&self) -> EpisodeSummary {
        let c = &self.config;
        let (wb, we) = c.fitness.weights(c.balance_weight, c.energy_weight);
        let penalty = if self.fell || self.diverged {
            c.fall_penalty
        } else {
            0.0
        };
        let v = self.acc.mean_velocity();
        EpisodeSummary {
            fitness: wb * self.shares.0 + we * self.shares.1 + penalty,
            fitness_balance: self.acc.balance(),
            fitness_energy: self.acc.energy(),
            fitness_weighted: self
                .acc
                .value(Fitness::Weighted, c.balance_weight, c.energy_weight),
            mean_velocity: v,
            velocity_error: v - self.target_velocity,
            cost_of_transport: self
                .acc
                .cost_of_transport(self.model.total_mass, self.model.params.integrator.gravity),
            mean_power: self.acc.mean_power(),
            target_velocity: self.target_velocity,
            simulated_time: self.acc.time,
            fell: self.fell,
            diverged: self.diverged,
        }
    }

    /// Writes the observation into `out` ([`OBS_DIM`] entries):
    ///
    /// | index | meaning | unit |
    /// |---|---|---|
    /// | 0 | commanded velocity | m/s |
    /// | 1–3 | trunk roll, pitch, yaw | rad |
    /// | 4–6 | trunk angular velocity, base frame | rad/s |
    /// | 7–9 | trunk linear velocity, base frame | m/s |
    /// | 10 | trunk centre height | m |
    /// | 11–26 | joint angles (simulator order) | rad |
    /// | 27–42 | joint rates | rad/s |
    /// | 43–46 | sin of the CPG phases (FL, FR, HL, HR) | – |
    /// | 47–50 | cos of the CPG phases | – |
    /// | 51–54 | foot contact flags (any foot corner touching) | 0/1 |
    /// | 55–60 | CPG step height (m), step frequency (Hz), step size (m), stance height (m), duty factor, foot spread (m) | |
    ///
    /// Components 4–42 are clamped to ±[`OBS_LIMIT`] (see [`observation_bounds`]).
    pub fn observation(&self, out: &mut [f64]) {
        let s = &self.state;
        out[0] = self.target_velocity;
        out[1..4].copy_from_slice(&s.roll_pitch_yaw());
        out[4..7].copy_from_slice(s.base_angular_velocity.as_slice());
        out[7..10].copy_from_slice(s.base_linear_velocity.as_slice());
        out[10] = s.base_position.z;
        out[11..27].copy_from_slice(&s.joint_positions);
        out[27..43].copy_from_slice(&s.joint_velocities);
        let phases = self.walker.cpg.phases();
        for l in 0..N_LEGS {
            let (sn, cs) = phases[l].sin_cos();
            out[43 + l] = sn;
            out[47 + l] = cs;
            let touching = s.contact.active[FOOT_POINTS * l..FOOT_POINTS * (l + 1)]
                .iter()
                .any(|a| *a);
            out[51 + l] = if touching { 1.0 } else { 0.0 };
        }
        let p = self.walker.cpg.params();
        out[55..61].copy_from_slice(&[
            p.step_height,
            p.step_frequency,
            p.step_size,
            p.stance_height,
            p.duty_factor,
            p.foot_spread,
        ]);
        for x in &mut out[OBS_UNBOUNDED] {
            *x = x.clamp(-OBS_LIMIT, OBS_LIMIT);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;

    #[test]
    fn observation_bounds_of_the_cpg_parameters_are_the_validated_ranges() {
        let (low, high) = observation_bounds();
        type Setter = fn(&mut CpgParams, f64);
        let fields: [(usize, Setter); 6] = [
            (55, |p, v| p.step_height = v),
            (56, |p, v| p.step_frequency = v),
            (57, |p, v| p.step_size = v),
            (58, |p, v| p.stance_height = v),
            (59, |p, v| p.duty_factor = v),
            (60, |p, v| p.foot_spread = v),
        ];
        for (i, set) in fields {
            let with = |v: f64| {
                let mut p = CpgParams::TROT;
                set(&mut p, v);
                p.validate()
            };
            assert!(with(high[i]).is_ok(), "component {i}");
            assert!(with(high[i] + 1e-9).is_err(), "component {i}");
            assert!(with(low[i] - 1e-9).is_err(), "component {i}");
        }
    }

    #[test]
    fn observations_lie_within_the_bounds() {
        let config = Arc::new(EnvConfig {
            action_params: vec![ActionParam::PhaseOffsets, ActionParam::DutyFactor],
            decision_steps: 50,
            ..EnvConfig::default()
        });
        let model = Arc::new(Model::new(config.model).unwrap());
        let mut env = EnvCore::new(config, model).unwrap();
        let (low, high) = observation_bounds();
        let mut obs = [0.0; OBS_DIM];
        for k in 0..20 {
            let a = (k as f64 * 0.7).sin();
            if env.step(&[a, -a, 2.0 * a, 3.0 * a]).unwrap().terminated {
                break;
            }
            env.observation(&mut obs);
            for i in 0..OBS_DIM {
                assert!(
                    (low[i]..=high[i]).contains(&obs[i]),
                    "component {i} = {}",
                    obs[i]
                );
            }
        }
    }
}
