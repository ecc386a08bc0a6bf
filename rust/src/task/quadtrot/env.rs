//! The episode logic of the `QuadTrot-v0` environment, in Rust so that the single env, the
//! native vector batch and the batch fitness evaluation run the very same code.
//!
//! An episode: reset to the standing pose (plus seeded joint noise), sample the commanded
//! velocity, then at every decision the action sets CPG parameters (held for
//! `physics_steps` physics steps of the closed loop CPG → IK → servos → dynamics). The
//! reward of a decision is minus that interval's share of the selected thesis fitness
//! ([`crate::task::quadtrot::Fitness`]): with `F(t) = (t / T) f(t)`, where `f(t)` is the fitness of the
//! episode so far and `T` the episode duration, the balance and energy terms are
//! `r_B = −ΔF_B` and `r_E = −ΔF_E`, so that they telescope: over an episode that runs to `T`,
//! `Σ r_B = −f_B` and `Σ r_E = −f_E` exactly. `reward = w_B r_B + w_E r_E + r_fall`, where
//! the ordering term `r_fall` is 0 except on the last step of an episode, where it makes the
//! return exactly minus the episode fitness reported at the end (below).
//!
//! **Every fall scores worse than every completion**, by construction (a fitness that
//! ranks a fall above a completion would let an optimiser prefer falling), with the
//! fitness ceiling `C` ([`QuadTrotConfig::fitness_ceiling`], in the fitness's units):
//! - a complete episode scores `min(f(T), C)`, the thesis fitness unless it exceeds `C`
//!   (then `r_fall = f(T) − C` on its last step); the default `C` = 1e6 never binds in the
//!   thesis's action box (see the keyword's docs);
//! - an episode that falls (or diverges) at `t_fall` scores `C + fall_penalty (1 − t_fall/T)`
//!   whatever its fitness so far, so it is worse than every complete episode (strictly, for
//!   `fall_penalty > 0`), and an earlier fall worse than a later one. Its fall step's balance
//!   and energy terms are the usual shares; `r_fall = −(C + fall_penalty (1 − t_fall/T) −
//!   F(t_fall))` makes up the difference, so the rewards still telescope to exactly minus
//!   the score.

use std::sync::Arc;

use crate::error::Error;
use crate::gait::closed_loop::{FallCriterion, Walker};
use crate::gait::cpg::CpgParams;
use crate::gait::pose::standing_state;
use crate::math::standard_normal;
use crate::physics::model::{Model, ModelParams};
use crate::physics::terrain::TerrainSpec;
use crate::task::common::{
    check_model, check_step, denormalize, draw_in, Env, EpisodeRecord, OptionField, ResetOption,
    Robot, Switches, Units,
};

use super::action::{step_size, ActionParam};
use super::config::QuadTrotConfig;
use super::fitness::{Fitness, FitnessAccumulator};
use super::observation::{write_observation, OBS_DIM};
use super::outcome::{QuadTrotStep, QuadTrotSummary};
use super::spec::keyword;
use crate::gait::zmp_reference::ZmpReferenceParams;

/// One environment instance: state, controller and episode bookkeeping (and the record of
/// the episode's actions, see [`QuadTrotEnv::episode_record`]).
#[derive(Clone, Debug)]
pub struct QuadTrotEnv {
    config: Arc<QuadTrotConfig>,
    /// The robot in its closed loop, with the episode's generator.
    robot: Robot,
    acc: FitnessAccumulator,
    units: Units,
    target_velocity: f64,
    decisions: usize,
    /// `F(t) = (t / T) f(t)` of the episode so far, of each fitness term.
    shares: Shares,
    step_size: f64,
    done: bool,
    fell: bool,
    diverged: bool,
    obs_noise: [f64; OBS_DIM],
    /// Trunk x, y (m, world frame) at the episode's start.
    origin: [f64; 2],
    /// The decision in progress ([`Env::begin_step`] to [`Env::finish_step`]).
    decision: Decision,
}

/// The balance and energy terms' shares `F(t) = (t / T) f(t)` of the episode so far (module
/// docs), N·m and J/m.
/// What one action sets ([`QuadTrotEnv::decode_action`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decoded {
    /// The CPG parameters (physical units, clipped to the action bounds).
    pub cpg: CpgParams,
    /// The phase offsets of FL, FR, HL, HR (rad), when the action sets them.
    pub offsets: Option<[f64; 4]>,
    /// The hybrid CPG–ZMP reference's parameters under `reference="cpg_zmp"` (the
    /// configuration's, with the action's `zmp_gain` and `lipm_height`); `None` under "cpg".
    pub zmp: Option<ZmpReferenceParams>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Shares {
    balance: f64,
    energy: f64,
}

impl Shares {
    const ZERO: Shares = Shares {
        balance: 0.0,
        energy: 0.0,
    };

    /// `wb F_B + we F_E`, summed in that order.
    fn weighted(&self, wb: f64, we: f64) -> f64 {
        wb * self.balance + we * self.energy
    }
}

/// Where a decision's physics stands.
#[derive(Clone, Copy, Debug, Default)]
struct Decision {
    /// Trunk x, y (m, world frame) and episode time (s) when it began.
    x0: f64,
    y0: f64,
    t0: f64,
}

impl QuadTrotEnv {
    /// Draws the observation noise of the next observation (nothing when it is off).
    fn draw_observation_noise(&mut self) {
        let sigma = self.config.observation_noise;
        if sigma > 0.0 {
            for x in &mut self.obs_noise[1..43] {
                *x = sigma * standard_normal(&mut self.robot.rng);
            }
        }
    }

    /// The noise added to the current observation, if observation noise is on.
    pub fn observation_noise(&self) -> Option<&[f64; OBS_DIM]> {
        (self.config.observation_noise > 0.0).then_some(&self.obs_noise)
    }

    /// Commanded velocity of this episode, m/s.
    pub fn target_velocity(&self) -> f64 {
        self.target_velocity
    }

    /// What an action sets ([`Decoded`]): the CPG parameters (clipped to bounds; eq. 5.1
    /// for the step size when it is not an action), the phase offsets and the hybrid's
    /// parameters, where it sets them. `units` says whether the action is normalised (mapped
    /// by [`denormalize`]) or physical (used as given, clipped to the bounds).
    pub fn decode_action(&self, action: &[f64], units: Units) -> Decoded {
        let map = |a: f64, lo: f64, hi: f64| match units {
            Units::Normalized => denormalize(a, lo, hi),
            Units::Physical => a.clamp(lo, hi),
        };
        let c = &self.config;
        let mut d = Decoded {
            cpg: c.cpg,
            offsets: None,
            zmp: c.zmp_reference,
        };
        let p = &mut d.cpg;
        let mut i = 0;
        let mut has_size = false;
        for param in &c.action_params {
            let (lo, hi) = param.bounds();
            let x = map(action[i], lo, hi);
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
                    d.offsets = Some([
                        0.0,
                        x,
                        map(action[i + 1], lo, hi),
                        map(action[i + 2], lo, hi),
                    ]);
                }
                ActionParam::ZmpGain => {
                    if let Some(z) = &mut d.zmp {
                        z.gain = x;
                    }
                }
                ActionParam::LipmHeight => {
                    if let Some(z) = &mut d.zmp {
                        z.com_height = x;
                    }
                }
            }
            i += param.dims();
        }
        if !has_size {
            // Eq. 5.1: v = B ω, kept inside what the CPG accepts.
            p.step_size = step_size(self.target_velocity, p.step_frequency).clamp(0.0, 0.5);
        }
        d
    }

    /// One step with the CPG parameters in physical units (m, Hz, rad …, clipped to the
    /// action bounds): what a black-box optimiser decoded is simulated exactly, without a
    /// round trip through the normalised map (which moves ~1.5 % of values by one ulp).
    ///
    /// # Errors
    /// As [`Env::begin_step`]; nothing is simulated then.
    pub fn step_physical(&mut self, params: &[f64]) -> Result<QuadTrotStep, Error> {
        self.step_in(params, Units::Physical)
    }

    /// What reproduces the episode so far: the generator as it was at the episode's reset and
    /// the actions applied since (row-major, [`QuadTrotConfig::action_dim`] per decision).
    pub fn episode_record(&self) -> EpisodeRecord {
        self.robot.record(self.units)
    }

    /// Replays a record of an environment of the same configuration: resets from the recorded
    /// generator and applies the recorded actions, which reproduces that episode's state,
    /// generator and bookkeeping bit for bit (the simulation is deterministic).
    pub fn replay(&mut self, record: &EpisodeRecord) -> Result<(), Error> {
        let dim = self.config.action_dim();
        self.robot.rewind(record, dim)?;
        self.reset_with_rng();
        for a in record.actions.chunks(dim) {
            self.step_in(a, record.units)?;
        }
        Ok(())
    }

    /// The score of an episode that fell or diverged at `t_fall` (the simulated time):
    /// `C + fall_penalty (1 − t_fall / T)` (module docs).
    fn fall_score(&self) -> f64 {
        let c = &self.config;
        c.fitness_ceiling + c.fall_penalty * (1.0 - self.acc.time / c.episode_duration())
    }
}

impl Env for QuadTrotEnv {
    type Config = QuadTrotConfig;
    type Step = QuadTrotStep;
    type Summary = QuadTrotSummary;
    const NO_STEP: QuadTrotStep = QuadTrotStep::ZERO;

    fn build_model(config: &QuadTrotConfig) -> Result<Model, Error> {
        config.build_model()
    }

    fn model_spec(config: &QuadTrotConfig) -> (&ModelParams, &TerrainSpec) {
        (&config.model, &config.terrain)
    }

    /// Builds an environment from a validated configuration, reset with seed 0.
    fn new(config: Arc<QuadTrotConfig>, model: Arc<Model>) -> Result<QuadTrotEnv, Error> {
        config.validate()?;
        check_model(&model, &config.model, "Model::new(config.model)")?;
        let state = standing_state(&model, config.cpg.stance_height, config.cpg.foot_spread)?;
        let walker = Walker::new(&model, config.cpg, config.gait)?;
        let fall = FallCriterion {
            max_tilt: config.fall_tilt,
            min_height: config.fall_height,
        };
        let switches = Switches {
            aid: config.virtual_aid,
            pushes: config.push.is_on(),
            startup_hold: config.startup_hold,
            zmp_reference: config.zmp_reference,
        };
        let mut env = QuadTrotEnv {
            acc: FitnessAccumulator::new(&state),
            robot: Robot::new(model, state, walker, fall, switches),
            config,
            units: Units::Normalized,
            target_velocity: 0.0,
            decisions: 0,
            shares: Shares::ZERO,
            step_size: 0.0,
            done: true,
            fell: false,
            diverged: false,
            obs_noise: [0.0; OBS_DIM],
            origin: [0.0; 2],
            decision: Decision::default(),
        };
        env.reset(0);
        Ok(env)
    }

    fn config(&self) -> &QuadTrotConfig {
        &self.config
    }

    fn robot(&self) -> &Robot {
        &self.robot
    }

    fn robot_mut(&mut self) -> &mut Robot {
        &mut self.robot
    }

    /// Starts an episode continuing the current generator: standing pose with uniform
    /// joint-angle noise of half-width `reset_noise`, commanded velocity drawn from the range
    /// (or the episode's `target_velocity` option, drawing nothing, as a fixed range does).
    fn reset_with_rng(&mut self) {
        self.units = Units::Normalized;
        let c = self.config.clone();
        self.target_velocity = self.robot.start(
            (c.cpg, c.gait),
            c.reset_noise,
            &c.randomization,
            c.push,
            |rng, options| {
                options
                    .velocity
                    .unwrap_or_else(|| draw_in(rng, c.target_velocity))
            },
        );
        self.draw_observation_noise();
        let p = self.robot.state.base_position;
        self.origin = [p.x, p.y];
        self.acc = FitnessAccumulator::new(&self.robot.state);
        self.decisions = 0;
        self.shares = Shares::ZERO;
        self.step_size = c.cpg.step_size;
        self.done = false;
        self.fell = false;
        self.diverged = false;
    }

    /// Starts a decision with `action` in `units` (checked; on error nothing changes); the
    /// action sets the CPG parameters held for `physics_steps` physics steps.
    fn begin_step(&mut self, action: &[f64], units: Units) -> Result<(), Error> {
        check_step(action, self.config.action_dim(), self.done)?;
        let Decoded {
            cpg: params,
            offsets,
            zmp,
        } = self.decode_action(action, units);
        // Set on a copy and committed once every check passes: on error nothing changes.
        let mut walker = self.robot.walker;
        walker.set_params(params)?;
        if let Some(z) = zmp {
            walker.tune_zmp_reference(z)?;
        }
        if let Some(o) = offsets {
            walker
                .cpg
                .set_offsets(o)
                .map_err(|e| Error::invalid(e.parameter, e.value, &e.to_string()))?;
        }
        self.robot.walker = walker;
        self.robot.actions.extend_from_slice(action);
        self.units = units;
        self.step_size = params.step_size;
        self.decision = Decision {
            x0: self.robot.state.base_position.x,
            y0: self.robot.state.base_position.y,
            t0: self.acc.time,
        };
        self.robot.remaining = self.config.physics_steps;
        Ok(())
    }

    /// Advances the CPG, accumulates the fitness and applies the fall test.
    fn after_physics(&mut self, stepped: Result<(), Error>) {
        match self.robot.after_physics(stepped) {
            None => self.diverged = true,
            Some((_, fell)) => {
                let r = &self.robot;
                self.acc.add_step(r.model.dt(), &r.data, &r.state);
                self.fell |= fell;
            }
        }
    }

    /// Ends the decision and returns its step result.
    fn finish_step(&mut self) -> QuadTrotStep {
        let Decision { x0, y0, t0 } = self.decision;
        let mut result = QuadTrotStep {
            step_size: self.step_size,
            ..QuadTrotStep::ZERO
        };
        self.decisions += 1;
        self.draw_observation_noise();
        let c = &self.config;
        result.terminated = self.fell || self.diverged;
        result.diverged = self.diverged;
        result.truncated = !result.terminated && self.decisions >= c.episode_steps;
        // t / T; exactly 1 at the end of a complete episode (the summed time step drifts by
        // ulps from T), so that its fitness is exactly the thesis fitness f(T).
        let scale = if result.truncated {
            1.0
        } else {
            self.acc.time / c.episode_duration()
        };
        let shares = Shares {
            balance: scale * self.acc.balance(),
            energy: scale * self.acc.energy(),
        };
        let (wb, we) = c.fitness.weights(c.balance_weight, c.energy_weight);
        result.reward_balance = wb * -(shares.balance - self.shares.balance);
        result.reward_energy = we * -(shares.energy - self.shares.energy);
        self.shares = shares;
        let so_far = shares.weighted(wb, we);
        if result.terminated {
            result.reward_fall = -(self.fall_score() - so_far);
        } else if result.truncated && so_far > c.fitness_ceiling {
            result.reward_fall = so_far - c.fitness_ceiling;
        }
        result.reward = result.reward_balance + result.reward_energy + result.reward_fall;
        result.x_position = self.robot.state.base_position.x;
        result.y_position = self.robot.state.base_position.y;
        let [ox, oy] = self.origin;
        result.distance_from_origin = (result.x_position - ox).hypot(result.y_position - oy);
        let elapsed = self.acc.time - t0;
        if elapsed > 0.0 {
            result.x_velocity = (result.x_position - x0) / elapsed;
            result.y_velocity = (result.y_position - y0) / elapsed;
        }
        result.zmp = self.robot.zmp_now();
        self.done = result.terminated || result.truncated;
        result
    }

    fn is_done(&self) -> bool {
        self.done
    }

    fn ended(step: &QuadTrotStep) -> bool {
        step.terminated || step.truncated
    }

    /// Zero, keeping the step size in use.
    fn autoreset_step(&self, previous: &QuadTrotStep) -> QuadTrotStep {
        QuadTrotStep {
            step_size: previous.step_size,
            ..QuadTrotStep::ZERO
        }
    }

    fn action_dim(&self) -> usize {
        self.config.action_dim()
    }

    /// `target_velocity`, m/s, within the keyword's range.
    fn reset_options(&self) -> Vec<ResetOption> {
        let k = keyword("target_velocity").expect("a listed keyword");
        vec![ResetOption {
            name: "target_velocity",
            field: OptionField::Velocity,
            low: k.low,
            high: k.high,
            unit: "m/s",
            refused: None,
        }]
    }

    fn observation_dim(&self) -> usize {
        OBS_DIM
    }

    /// The observation of [`write_observation`].
    fn observation(&self, out: &mut [f64]) {
        let noise = self.observation_noise();
        write_observation(
            out,
            &self.robot.state,
            &self.robot.walker,
            self.target_velocity,
            noise,
        );
    }

    fn summary(&self) -> QuadTrotSummary {
        let c = &self.config;
        let (wb, we) = c.fitness.weights(c.balance_weight, c.energy_weight);
        let so_far = self.shares.weighted(wb, we);
        let fitness = if self.fell || self.diverged {
            self.fall_score()
        } else if self.done {
            so_far.min(c.fitness_ceiling)
        } else {
            so_far
        };
        let v = self.acc.mean_velocity();
        QuadTrotSummary {
            fitness,
            fitness_balance: self.acc.balance(),
            fitness_energy: self.acc.energy(),
            fitness_weighted: self
                .acc
                .value(Fitness::Weighted, c.balance_weight, c.energy_weight),
            mean_velocity: v,
            velocity_error: v - self.target_velocity,
            cost_of_transport: self.acc.cost_of_transport(
                self.robot.model.total_mass,
                self.robot.model.params.integrator.gravity,
            ),
            mean_power: self.acc.mean_power(),
            target_velocity: self.target_velocity,
            simulated_time: self.acc.time,
            min_support_margin: self.robot.zmp.min_margin(),
            mean_support_margin: self.robot.zmp.mean_margin(),
            fell: self.fell,
            diverged: self.diverged,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::quadtrot::observation::observation_bounds;

    #[test]
    fn physical_actions_are_simulated_exactly_as_given() {
        let config = Arc::new(QuadTrotConfig {
            physics_steps: 10,
            ..QuadTrotConfig::default()
        });
        let model = Arc::new(Model::new(config.model).unwrap());
        let mut env = QuadTrotEnv::new(config, model).unwrap();
        // 0.03 + 11 · 0.07 / 31 m and 0.8 + 5 · 1.7 / 31 Hz, values of a 5-bit GA grid.
        let x = [0.03 + 11.0 * 0.07 / 31.0, 0.8 + 5.0 * 1.7 / 31.0];
        env.step_physical(&x).unwrap();
        let mut obs = [0.0; OBS_DIM];
        env.observation(&mut obs);
        assert_eq!((obs[55], obs[56]), (x[0], x[1]));
    }

    #[test]
    fn observations_lie_within_the_bounds() {
        let config = Arc::new(QuadTrotConfig {
            action_params: vec![ActionParam::PhaseOffsets, ActionParam::DutyFactor],
            physics_steps: 50,
            ..QuadTrotConfig::default()
        });
        let model = Arc::new(Model::new(config.model).unwrap());
        let mut env = QuadTrotEnv::new(config, model).unwrap();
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

    #[test]
    fn a_replayed_record_is_the_episode_bit_for_bit() {
        let config = Arc::new(QuadTrotConfig {
            physics_steps: 20,
            target_velocity: (0.1, 0.4),
            ..QuadTrotConfig::default()
        });
        let model = Arc::new(Model::new(config.model).unwrap());
        let mut env = QuadTrotEnv::new(config.clone(), model.clone()).unwrap();
        env.reset(7);
        for k in 0..5 {
            env.step(&[(k as f64).sin(), 0.3]).unwrap();
        }
        let mut twin = QuadTrotEnv::new(config, model).unwrap();
        twin.replay(&env.episode_record()).unwrap();
        assert_eq!(twin.state(), env.state());
        assert_eq!(twin.summary(), env.summary());
        let (a, b) = (
            env.step(&[0.2, 0.1]).unwrap(),
            twin.step(&[0.2, 0.1]).unwrap(),
        );
        assert_eq!(a, b);
        env.reset_with_rng();
        twin.reset_with_rng();
        assert_eq!(twin.target_velocity(), env.target_velocity());
    }

    #[test]
    fn a_step_reports_the_planar_position_keys_of_ant_v5() {
        let config = Arc::new(QuadTrotConfig {
            physics_steps: 50,
            ..QuadTrotConfig::default()
        });
        let model = Arc::new(Model::new(config.model).unwrap());
        let mut env = QuadTrotEnv::new(config, model).unwrap();
        env.reset(5);
        let start = env.state().base_position;
        let mut before = start;
        for k in 0..4 {
            let r = env.step(&[0.3, (k as f64).sin()]).unwrap();
            let p = env.state().base_position;
            assert_eq!((r.x_position, r.y_position), (p.x, p.y));
            assert_eq!(r.distance_from_origin, (p.x - start.x).hypot(p.y - start.y));
            // Δy over the decision's simulated time (50 steps of dt, summed: a few ulps).
            let expected = (p.y - before.y) / (50.0 * env.model().dt());
            assert!((r.y_velocity - expected).abs() <= 1e-12 * (1.0 + expected.abs()));
            before = p;
        }
    }
}
