//! The episode of `QuadCPG-v0`, in Rust so that the single env and the native batch run the
//! same code: reset (standing pose, joint noise, command draws, randomisation, pushes:
//! [`crate::task::common::Robot`]), then per control step the action's per-leg modulation of the CPG
//! ([`crate::task::quadcpg::open_loop_action`] inverts it) held for `physics_steps` physics steps of the closed
//! loop, the reward of [`crate::task::quadcpg::RewardWeights`] and the fall rule of `QuadTrot-v0`
//! ([`FallCriterion::has_fallen_on`], height above the terrain), checked after every physics
//! step.

use std::collections::VecDeque;
use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::Error;
use crate::gait::closed_loop::{FallCriterion, Walker};
use crate::gait::cpg::LegModulation;
use crate::math::standard_normal;
use crate::math::wrap_pi;
use crate::physics::model::{Model, ModelParams};
use crate::physics::state::State;
use crate::physics::terrain::TerrainSpec;
use crate::physics::transcendental::sin_cos;
use crate::task::common::{
    check_model, check_step, draw_in, Env, EpisodeRecord, OptionField, ResetOption, Robot,
    Switches, Units,
};

use super::action::decode;
use super::config::QuadCpgConfig;
use super::observation::{
    noisy, observation_dim, privileged_dim, write_observation, write_privileged,
};
use super::outcome::{Command, QuadCpgStep, QuadCpgSummary};
use super::reward::{balance_integrand, terms, StepMeasure};
use super::spec::{COMMAND_VELOCITY_RANGE, COMMAND_YAW_RATE_RANGE};

/// Velocities over the tracking window.
struct Window {
    velocity: f64,
    yaw_rate: f64,
}

/// One `QuadCPG-v0` environment.
#[derive(Clone, Debug)]
pub struct QuadCpgEnv {
    config: Arc<QuadCpgConfig>,
    /// The robot in its closed loop, with the episode's generator.
    robot: Robot,
    command: Command,
    previous_action: Vec<f64>,
    obs_noise: Vec<f64>,
    /// The last `tracking_window` control steps' (forward displacement m, yaw change rad,
    /// elapsed s), oldest first.
    window: VecDeque<[f64; 3]>,
    steps: usize,
    done: bool,
    fell: bool,
    // Episode sums.
    time: f64,
    distance: f64,
    energy: f64,
    velocity_error: f64,
    yaw_rate_error: f64,
    /// Trunk x, y (m, world frame) at the episode's start.
    origin: [f64; 2],
    /// The control step in progress ([`Env::begin_step`] to [`Env::finish_step`]).
    decision: ControlStep,
    /// The curriculum level of the episode (0 without a curriculum).
    level: usize,
}

/// What a control step in progress has measured so far.
#[derive(Clone, Copy, Debug)]
struct ControlStep {
    /// Trunk x, y (m) and yaw (rad) when it began.
    start: [f64; 3],
    measure: StepMeasure,
    fell: bool,
    diverged: bool,
}

const NO_STEP: ControlStep = ControlStep {
    start: [0.0; 3],
    measure: StepMeasure {
        elapsed: 0.0,
        velocity: 0.0,
        yaw_rate: 0.0,
        energy: 0.0,
        balance_integral: 0.0,
    },
    fell: false,
    diverged: false,
};

impl QuadCpgEnv {
    /// The episode's commands.
    pub fn command(&self) -> Command {
        self.command
    }

    /// The curriculum level of the episode, 0 (easiest) to `curriculum_levels − 1` (0
    /// without a curriculum).
    pub fn level(&self) -> usize {
        self.level
    }

    /// The last action, clipped to [−1, 1] (zeros after a reset).
    pub fn previous_action(&self) -> &[f64] {
        &self.previous_action
    }

    /// Control steps taken in this episode.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The noise of the current observation, if observation noise is on.
    pub fn observation_noise(&self) -> Option<&[f64]> {
        (self.config.observation_noise > 0.0).then_some(&self.obs_noise[..])
    }

    fn draw_observation_noise(&mut self) {
        let sigma = self.config.observation_noise;
        if sigma > 0.0 {
            for i in noisy(&self.config) {
                self.obs_noise[i] = sigma * standard_normal(&mut self.robot.rng);
            }
        }
    }

    fn apply(&mut self, action: &[f64]) -> Result<(), Error> {
        let d = decode(&self.config, action);
        let m: LegModulation = d.modulation;
        self.robot
            .walker
            .cpg
            .set_modulation(Some(m))
            .map_err(crate::gait::closed_loop::cpg_error)?;
        self.robot.walker.set_toe_offsets(d.toe_offsets)
    }

    /// What reproduces the episode so far: the generator as it was at the episode's reset and
    /// the actions applied since (row-major, [`QuadCpgConfig::action_dim`] per control step).
    pub fn episode_record(&self) -> EpisodeRecord {
        self.robot.record(Units::Normalized)
    }

    /// Replays a record of an environment of the same configuration: resets from the recorded
    /// generator and applies the recorded actions, which reproduces that episode's state,
    /// generator and bookkeeping bit for bit (the simulation is deterministic).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `record.units` (physical units: `QuadCPG-v0` has
    /// only normalised actions), `record.actions` (not whole actions) or the failing step's
    /// parameter.
    pub fn replay(&mut self, record: &EpisodeRecord) -> Result<(), Error> {
        if record.units != Units::Normalized {
            return Err(Error::invalid(
                "record.units",
                format!("{:?}", record.units),
                "Normalized (QuadCPG-v0 actions are normalised)",
            ));
        }
        let dim = self.config.action_dim();
        self.robot.rewind(record, dim)?;
        self.reset_with_rng();
        for a in record.actions.chunks(dim) {
            self.step(a)?;
        }
        Ok(())
    }
}

impl Env for QuadCpgEnv {
    type Config = QuadCpgConfig;
    type Step = QuadCpgStep;
    type Summary = QuadCpgSummary;
    const NO_STEP: QuadCpgStep = QuadCpgStep::ZERO;

    fn build_model(config: &QuadCpgConfig) -> Result<Model, Error> {
        config.build_model()
    }

    fn model_spec(config: &QuadCpgConfig) -> (&ModelParams, &TerrainSpec) {
        (&config.model, &config.terrain)
    }

    /// An environment of a validated configuration on `model` (built from it by
    /// [`QuadCpgConfig::build_model`]), reset with seed 0.
    fn new(config: Arc<QuadCpgConfig>, model: Arc<Model>) -> Result<QuadCpgEnv, Error> {
        config.validate()?;
        check_model(&model, &config.model, "QuadCpgConfig::build_model()")?;
        let walker = Walker::new(&model, config.cpg, config.gait)?;
        let n = observation_dim(&config);
        let k = config.action_dim();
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
        let mut env = QuadCpgEnv {
            robot: Robot::new(model, State::default(), walker, fall, switches),
            command: Command::ZERO,
            previous_action: vec![0.0; k],
            obs_noise: vec![0.0; n],
            window: VecDeque::with_capacity(config.tracking_steps()),
            steps: 0,
            done: true,
            fell: false,
            time: 0.0,
            distance: 0.0,
            energy: 0.0,
            velocity_error: 0.0,
            yaw_rate_error: 0.0,
            origin: [0.0; 2],
            decision: NO_STEP,
            level: 0,
            config,
        };
        env.reset(0);
        Ok(env)
    }

    fn config(&self) -> &QuadCpgConfig {
        &self.config
    }

    fn robot(&self) -> &Robot {
        &self.robot
    }

    fn robot_mut(&mut self) -> &mut Robot {
        &mut self.robot
    }

    /// Starts an episode with a generator seeded by `seed`; the curriculum starts afresh at
    /// level 0 (the same seed gives the same episode, whatever came before).
    fn reset(&mut self, seed: u64) {
        self.robot.rng = ChaCha8Rng::seed_from_u64(seed);
        self.level = 0;
        // No episode before this one for the curriculum's rule.
        self.done = false;
        self.reset_with_rng();
    }

    /// Starts an episode continuing the current generator: the curriculum level (the
    /// episode's `terrain_level` option; else, after an episode that ended, the level
    /// [`crate::task::quadcpg::Curriculum::next_level`] gives; else the level so far), the
    /// standing pose with joint noise (on the level's band of ground with the terrain
    /// curriculum), then the commanded velocity and yaw rate (uniform in their ranges — the
    /// velocity's the level's with the command curriculum — in that order, each given by the
    /// episode's option instead, drawing nothing, as a fixed range does), randomisation and
    /// pushes ([`Robot::start`]); the CPG starts as in `QuadTrot-v0` (unlocked phases, zero
    /// amplitudes) modulated by the zero action.
    fn reset_with_rng(&mut self) {
        let c = self.config.clone();
        let mut velocity_range = c.command_velocity;
        if let Some(cur) = c.curriculum {
            let level = match self.robot.next_options.level {
                Some(level) => level,
                None if self.done && self.steps > 0 => cur.next_level(
                    self.level,
                    self.distance,
                    self.command.velocity,
                    c.episode_duration(),
                    self.fell,
                ),
                None => self.level,
            };
            self.level = level;
            self.robot.next_options.level = Some(level);
            if cur.terrain {
                self.robot.start_offset = [0.0, cur.band_centre(level)];
            }
            velocity_range = cur.command_range(level, c.command_velocity);
        }
        self.command = self.robot.start(
            (c.cpg, c.gait),
            c.reset_noise,
            &c.randomization,
            c.push,
            |rng, options| {
                let velocity = options
                    .velocity
                    .unwrap_or_else(|| draw_in(rng, velocity_range));
                Command {
                    velocity,
                    yaw_rate: options
                        .yaw_rate
                        .unwrap_or_else(|| draw_in(rng, c.command_yaw_rate)),
                }
            },
        );
        self.previous_action.fill(0.0);
        self.apply(&vec![0.0; c.action_dim()])
            .expect("the zero action is in range");
        self.robot.walker.update_references(&self.robot.model);
        self.window.clear();
        let p = self.robot.state.base_position;
        self.origin = [p.x, p.y];
        self.steps = 0;
        self.done = false;
        self.fell = false;
        self.time = 0.0;
        self.distance = 0.0;
        self.energy = 0.0;
        self.velocity_error = 0.0;
        self.yaw_rate_error = 0.0;
        self.draw_observation_noise();
    }

    /// Starts a control step with the normalised `action` (checked; on error nothing
    /// changes): its per-leg modulation of the CPG is held for `physics_steps` physics steps.
    /// `QuadCPG-v0` takes normalised actions only (`units` = [`Units::Normalized`]).
    fn begin_step(&mut self, action: &[f64], units: Units) -> Result<(), Error> {
        if units != Units::Normalized {
            return Err(Error::invalid(
                "units",
                format!("{units:?}"),
                "Normalized (QuadCPG-v0 actions are normalised)",
            ));
        }
        check_step(action, self.config.action_dim(), self.done)?;
        self.apply(action)?;
        self.robot.actions.extend_from_slice(action);
        for (p, a) in self.previous_action.iter_mut().zip(action) {
            *p = a.clamp(-1.0, 1.0);
        }
        let p = self.robot.state.base_position;
        self.decision = ControlStep {
            start: [p.x, p.y, self.robot.state.roll_pitch_yaw()[2]],
            ..NO_STEP
        };
        self.robot.remaining = self.config.physics_steps;
        Ok(())
    }

    /// Accumulates the step's elapsed time, energy and balance integral, and the fall.
    fn after_physics(&mut self, stepped: Result<(), Error>) {
        let d = &mut self.decision;
        match self.robot.after_physics(stepped) {
            None => d.diverged = true,
            Some((angles, fell)) => {
                let (r, m) = (&self.robot, &mut d.measure);
                let dt = r.model.dt();
                m.elapsed += dt;
                m.energy += r.data.joint_power.iter().map(|p| p.abs()).sum::<f64>() * dt;
                let w = &r.state.base_angular_velocity;
                m.balance_integral += balance_integrand(angles[0], angles[1], w.x, w.y) * dt;
                d.fell |= fell;
            }
        }
    }

    /// Ends the control step and returns its result.
    fn finish_step(&mut self) -> QuadCpgStep {
        let c = self.config.clone();
        let ControlStep {
            start: [x0, y0, yaw0],
            measure: mut m,
            fell,
            diverged,
            ..
        } = self.decision;
        let p = self.robot.state.base_position;
        let yaw1 = self.robot.state.roll_pitch_yaw()[2];
        let (sin_yaw0, cos_yaw0) = sin_cos(yaw0);
        let forward = (p.x - x0) * cos_yaw0 + (p.y - y0) * sin_yaw0;
        let lateral = (p.y - y0) * cos_yaw0 - (p.x - x0) * sin_yaw0;
        let y_velocity = if m.elapsed > 0.0 {
            lateral / m.elapsed
        } else {
            0.0
        };
        if m.elapsed > 0.0 {
            m.velocity = forward / m.elapsed;
            m.yaw_rate = wrap_pi(yaw1 - yaw0) / m.elapsed;
        }
        if self.window.len() == c.tracking_steps() {
            self.window.pop_front();
        }
        self.window
            .push_back([forward, wrap_pi(yaw1 - yaw0), m.elapsed]);
        // Summed afresh each step (no running sums to drift), oldest first.
        let [d, turn, t] = self
            .window
            .iter()
            .fold([0.0; 3], |[d, y, t], w| [d + w[0], y + w[1], t + w[2]]);
        let window = if t > 0.0 {
            Window {
                velocity: d / t,
                yaw_rate: turn / t,
            }
        } else {
            Window {
                velocity: 0.0,
                yaw_rate: 0.0,
            }
        };
        let tracked = StepMeasure {
            velocity: window.velocity,
            yaw_rate: window.yaw_rate,
            ..m
        };
        let weight = self.robot.model.total_mass * self.robot.model.params.integrator.gravity;
        let [tracking, energy, balance, alive] = terms(&c.weights, &tracked, weight, self.command);
        self.steps += 1;
        let terminated = fell || diverged;
        let reward_fall = if terminated {
            let (r_min, r_max) = c.weights.bounds(c.control_interval());
            c.episode_steps as f64 * r_min - self.steps as f64 * r_max - c.weights.fall_penalty
        } else {
            0.0
        };
        let truncated = !terminated && self.steps >= c.episode_steps;
        self.time += m.elapsed;
        self.distance += forward;
        self.energy += m.energy;
        self.velocity_error += (m.velocity - self.command.velocity).abs();
        self.yaw_rate_error += (m.yaw_rate - self.command.yaw_rate).abs();
        self.fell = terminated;
        self.done = terminated || truncated;
        self.draw_observation_noise();
        QuadCpgStep {
            reward: tracking + energy + balance + alive + reward_fall,
            reward_tracking: tracking,
            reward_energy: energy,
            reward_balance: balance,
            reward_alive: alive,
            reward_fall,
            x_position: p.x,
            x_velocity: m.velocity,
            y_position: p.y,
            y_velocity,
            distance_from_origin: (p.x - self.origin[0]).hypot(p.y - self.origin[1]),
            yaw_rate: m.yaw_rate,
            energy: m.energy,
            tracking_velocity: window.velocity,
            tracking_yaw_rate: window.yaw_rate,
            command: self.command,
            fell: terminated,
            diverged,
            terminated,
            truncated,
            zmp: self.robot.zmp_now(),
        }
    }

    fn is_done(&self) -> bool {
        self.done
    }

    fn ended(step: &QuadCpgStep) -> bool {
        step.terminated || step.truncated
    }

    /// Zero, with the new episode's commands.
    fn autoreset_step(&self, _previous: &QuadCpgStep) -> QuadCpgStep {
        QuadCpgStep {
            command: self.command,
            ..QuadCpgStep::ZERO
        }
    }

    fn action_dim(&self) -> usize {
        self.config.action_dim()
    }

    fn observation_dim(&self) -> usize {
        observation_dim(&self.config)
    }

    /// `command_velocity` (m/s) and `command_yaw_rate` (rad/s) within the keywords' ranges,
    /// and `terrain_level` in [0, L − 1] where a curriculum is on (refused otherwise).
    fn reset_options(&self) -> Vec<ResetOption> {
        let levels = self.config.curriculum.map_or(1, |c| c.levels);
        vec![
            ResetOption {
                name: "command_velocity",
                field: OptionField::Velocity,
                low: COMMAND_VELOCITY_RANGE.0,
                high: COMMAND_VELOCITY_RANGE.1,
                unit: "m/s",
                refused: None,
            },
            ResetOption {
                name: "command_yaw_rate",
                field: OptionField::YawRate,
                low: COMMAND_YAW_RATE_RANGE.0,
                high: COMMAND_YAW_RATE_RANGE.1,
                unit: "rad/s",
                refused: None,
            },
            ResetOption {
                name: "terrain_level",
                field: OptionField::Level,
                low: 0.0,
                high: (levels - 1) as f64,
                unit: "-",
                refused: self.config.curriculum.is_none().then_some(
                    "no level: it needs terrain_curriculum=True or command_curriculum=True",
                ),
            },
        ]
    }

    fn privileged_dim(&self) -> usize {
        privileged_dim(&self.config)
    }

    /// The privileged vector of [`write_privileged`].
    fn privileged(&self, out: &mut [f64]) {
        write_privileged(out, &self.config, &self.robot);
    }

    /// The observation of [`write_observation`].
    fn observation(&self, out: &mut [f64]) {
        let noise = self.observation_noise();
        let (c, robot) = (&self.config, &self.robot);
        write_observation(out, c, robot, self.command, &self.previous_action, noise);
    }

    /// The episode so far (final once it ended).
    fn summary(&self) -> QuadCpgSummary {
        let n = self.steps.max(1) as f64;
        let weight = self.robot.model.total_mass * self.robot.model.params.integrator.gravity;
        let mean_velocity = if self.time > 0.0 {
            self.distance / self.time
        } else {
            0.0
        };
        QuadCpgSummary {
            mean_velocity,
            velocity_error: self.velocity_error / n,
            speed_error: (mean_velocity - self.command.velocity).abs(),
            yaw_rate_error: self.yaw_rate_error / n,
            cost_of_transport: if self.distance > 0.0 {
                self.energy / (weight * self.distance)
            } else {
                f64::INFINITY
            },
            energy: self.energy,
            time: self.time,
            min_support_margin: self.robot.zmp.min_margin(),
            mean_support_margin: self.robot.zmp.mean_margin(),
            fell: self.fell,
        }
    }
}
