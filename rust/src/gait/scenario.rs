//! Scripted walking runs on the [`crate::gait::closed_loop`]: a scenario (optional gait
//! switch, over a duration and at a phase, and parameter changes, seeded initial
//! perturbation, fall detection) run by [`simulate`] into a [`Rollout`] sampled on a common
//! time axis — the engine behind the Python `quadgait_env.simulate` and the Chapter 4
//! figures — and [`simulate_batch`], many scenarios in parallel with the same bits.

use crate::gait::zmp_reference::ZmpReferenceParams;
use crate::physics::zmp::support;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{check_range, Error};
use crate::gait::closed_loop::{
    cpg_error, thesis_params, toe_positions_hip, toe_positions_world, walk_step_in, FallCriterion,
    Walker,
};
use crate::gait::cpg::{CpgParams, Gait};
use crate::gait::pose::standing_state;
use crate::physics::dynamics::forward_kinematics;
use crate::physics::model::{Model, FOOT_POINTS, KNEE_POINTS_START, N_CONTACTS, N_JOINTS, N_LEGS};
use crate::physics::spatial::Vec3;
use crate::physics::state::{Data, State};

/// A change of the CPG parameters during a [`simulate`] run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamChange {
    /// When it applies, s: at the first step starting at or after it.
    pub time: f64,
    /// The new parameters ([`Walker::set_params`]: the frequency acts at once, amplitudes,
    /// stance and duty factor move there through the CPG's critically damped dynamics).
    pub params: CpgParams,
}

/// How the phase offsets (and so the connection matrix of eq. 4.1) move across a gait switch
/// of nonzero [`WalkConfig::switch_duration`]: with `s` the elapsed fraction of the switch,
/// each offset is `old + w(s) (new − old)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SwitchShape {
    /// `w(s) = s`.
    #[default]
    Linear,
    /// `w(s) = 3 s² − 2 s³` (smoothstep: zero rate of change at both ends).
    Smooth,
}

impl SwitchShape {
    /// The weight `w(s)` of the new offsets at switch fraction `s` in [0, 1].
    pub fn weight(self, s: f64) -> f64 {
        match self {
            SwitchShape::Linear => s,
            SwitchShape::Smooth => s * s * (3.0 - 2.0 * s),
        }
    }

    /// Lower-case name ("linear", "smooth").
    pub fn name(self) -> &'static str {
        match self {
            SwitchShape::Linear => "linear",
            SwitchShape::Smooth => "smooth",
        }
    }
}

/// Whether the forward phase arc from `from` to `to` (rad, one step of a phase that only
/// advances) passes `target` (rad); all three are compared modulo 2π.
fn crossed(from: f64, to: f64, target: f64) -> bool {
    let tau = std::f64::consts::TAU;
    (target - from).rem_euclid(tau) <= (to - from).rem_euclid(tau)
}

/// A walking scenario for [`simulate`].
#[derive(Clone, Debug, PartialEq)]
pub struct WalkConfig {
    /// Initial gait (connection matrix of Fig. 4.4).
    pub gait: Gait,
    /// CPG parameters (§4.2's are [`CpgParams::CRAWL`] and [`CpgParams::TROT`]).
    pub params: CpgParams,
    /// Simulated duration, s, in (0, 600].
    pub duration: f64,
    /// Whether the virtual walking aid of §5.4.1 (eq. 5.3) acts.
    pub aid: bool,
    /// Optional gait switch `(gait, time)` (§4.4: crawl → trot at 4 s), time in s within
    /// `[0, duration]`: the connection matrix is replaced, phases and amplitudes continue.
    pub switch: Option<(Gait, f64)>,
    /// Duration of the switch, s, in [0, 10]: 0 replaces the connection matrix at once (§4.4);
    /// otherwise the phase offsets move from the old gait's to the new gait's over this time
    /// along [`WalkConfig::switch_shape`] ([`Cpg::set_offsets`](crate::gait::cpg::Cpg::set_offsets) at every step) and reach the
    /// new gait's exactly at its end.
    pub switch_duration: f64,
    /// Interpolation of the offsets during a switch of nonzero duration.
    pub switch_shape: SwitchShape,
    /// Optional phase trigger, rad in [0, 2π): the switch then begins at the first step at or
    /// after the switch time during whose preceding step FL's CPG phase θ_FL passed this
    /// value (at most one cycle later).
    pub switch_phase: Option<f64>,
    /// Parameter changes (Fig. 4.1: frequency and amplitude modulation), in nondecreasing
    /// time order within `[0, duration]`.
    pub changes: Vec<ParamChange>,
    /// The §4.5 start-up hold: toe references stay at the nominal stance until the
    /// oscillators lock ([`Cpg::set_hold_until_locked`](crate::gait::cpg::Cpg::set_hold_until_locked)).
    pub hold_until_locked: bool,
    /// Seed of the initial perturbation.
    pub seed: u64,
    /// Initial perturbation: every joint angle of the standing pose gets independent uniform
    /// noise in `[-reset_noise, reset_noise]`, rad, range [0, 0.05]; the trunk is then lowered
    /// or raised so that the lowest foot corner touches the ground.
    pub reset_noise: f64,
    /// Record interval, s: a positive integer multiple of `dt`, at most 1 s.
    pub record_interval: f64,
    /// Fall detection; integration stops at the first fall.
    pub fall: FallCriterion,
    /// The hybrid CPG–ZMP reference ([`Walker::set_zmp_reference`]); `None`: the pure CPG.
    pub zmp_reference: Option<ZmpReferenceParams>,
}

impl WalkConfig {
    /// The thesis's manually tuned scenario for `gait` (§4.2): [`thesis_params`], 20 s, no
    /// aid, no switch, the §4.5 hold on, seed 0, 0.005 rad reset noise, 10 ms records, the
    /// default fall test.
    pub fn thesis(gait: Gait) -> WalkConfig {
        WalkConfig {
            gait,
            params: thesis_params(gait),
            duration: 20.0,
            aid: false,
            switch: None,
            switch_duration: 0.0,
            switch_shape: SwitchShape::Linear,
            switch_phase: None,
            changes: Vec::new(),
            hold_until_locked: true,
            seed: 0,
            reset_noise: 0.005,
            record_interval: 0.01,
            fall: FallCriterion::default(),
            zmp_reference: None,
        }
    }

    /// Checks every field for a model with time step `dt` (s) and returns the record stride
    /// in steps.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad field and its allowed range.
    pub fn validate(&self, dt: f64) -> Result<usize, Error> {
        self.params.validate().map_err(cpg_error)?;
        check_range("duration", self.duration, dt, 600.0)?;
        if let Some((_, time)) = self.switch {
            check_range("switch_time", time, 0.0, self.duration)?;
        }
        check_range("switch_duration", self.switch_duration, 0.0, 10.0)?;
        if let Some(phase) = self.switch_phase {
            if !(phase.is_finite() && (0.0..std::f64::consts::TAU).contains(&phase)) {
                return Err(Error::invalid(
                    "switch_phase",
                    phase,
                    "a finite number in [0, 2π) rad",
                ));
            }
        }
        let mut earliest = 0.0;
        for (i, change) in self.changes.iter().enumerate() {
            earliest = check_range(
                &format!("changes[{i}].time"),
                change.time,
                earliest,
                self.duration,
            )?;
            change.params.validate().map_err(|e| {
                let mut e = cpg_error(e);
                if let Error::InvalidParameter { name, .. } = &mut e {
                    *name = format!("changes[{i}].{name}");
                }
                e
            })?;
        }
        check_range("reset_noise", self.reset_noise, 0.0, 0.05)?;
        check_range("record_interval", self.record_interval, dt, 1.0)?;
        let stride = (self.record_interval / dt).round();
        if (stride * dt - self.record_interval).abs() > 1e-9 * self.record_interval {
            return Err(Error::invalid(
                "record_interval",
                self.record_interval,
                &format!("an integer multiple of dt = {dt} s"),
            ));
        }
        check_range("max_tilt", self.fall.max_tilt, 0.01, 1.5)?;
        check_range("min_height", self.fall.min_height, 0.0, 1.0)?;
        Ok(stride as usize)
    }
}

/// Everything [`simulate`] recorded, sample `k` at `time[k]`. Per-step quantities (torques,
/// forces, power, aid) are those evaluated at that sample's state, i.e. the ones that acted
/// during the step starting there. Frames: "world" is the world frame, "hip" each leg's hip
/// frame (axes parallel to the trunk). Leg order FL, FR, HL, HR; joints in simulator order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rollout {
    /// Sample times, s.
    pub time: Vec<f64>,
    /// Trunk centre position, world, m.
    pub base_position: Vec<[f64; 3]>,
    /// Trunk roll, pitch, yaw (Z-Y-X Euler angles of §5.4.1), rad.
    pub roll_pitch_yaw: Vec<[f64; 3]>,
    /// Trunk linear velocity, world, m/s.
    pub base_velocity: Vec<[f64; 3]>,
    /// CPG toe-tip targets, hip frames, m.
    pub toe_target: Vec<[[f64; 3]; N_LEGS]>,
    /// Actual toe tips, hip frames, m ([`toe_positions_hip`]).
    pub toe_hip: Vec<[[f64; 3]; N_LEGS]>,
    /// Actual toe tips, world, m ([`toe_positions_world`]).
    pub toe_world: Vec<[[f64; 3]; N_LEGS]>,
    /// Joint angles, rad.
    pub joint_angle: Vec<[f64; N_JOINTS]>,
    /// Servo references, rad.
    pub joint_reference: Vec<[f64; N_JOINTS]>,
    /// Servo torques after clipping, N·m.
    pub joint_torque: Vec<[f64; N_JOINTS]>,
    /// Servo mechanical power `τ q̇`, W.
    pub joint_power: Vec<[f64; N_JOINTS]>,
    /// Ground reaction on each foot (sum over its 8 corners, eqs. 3.17–3.19), world, N.
    pub foot_force: Vec<[[f64; 3]; N_LEGS]>,
    /// Ground reaction on the knees and the trunk together (nonzero only when they touch the
    /// ground), world, N.
    pub body_contact_force: Vec<[f64; 3]>,
    /// Walking-aid torques `(u_roll, u_pitch, u_yaw)` of eq. 5.3, N·m (zero when off).
    pub aid_torque: Vec<[f64; 3]>,
    /// ZMP of the ground reaction on the support plane ([`crate::physics::zmp`]), world, m,
    /// and its signed distance to the support polygon's boundary, m (positive inside;
    /// [`crate::physics::zmp::Support::margin`]); `None` where nothing pushes on the ground.
    pub zmp: Vec<Option<([f64; 3], f64)>>,
    /// CPG phases θ_i of eq. 4.1, rad in [0, 2π).
    pub phase: Vec<[f64; N_LEGS]>,
    /// CPG phase errors relative to FL and the current pattern ([`Cpg::phase_errors`](crate::gait::cpg::Cpg::phase_errors)), rad.
    pub phase_error: Vec<[f64; N_LEGS]>,
    /// Whether each leg's reference is in swing.
    pub in_swing: Vec<[bool; N_LEGS]>,
    /// Whether each leg's reference was clamped ([`Walker::clamped`]).
    pub clamped: Vec<[bool; N_LEGS]>,
    /// Whether the run met the [`FallCriterion`].
    pub fell: bool,
    /// Time of the first step that ended in a fall, s (`None` if it did not fall).
    pub fall_time: Option<f64>,
    /// Whether the integration diverged ([`Error::Diverged`]); the run then stops too.
    pub diverged: bool,
    /// Simulated time of the completed physics steps, s.
    pub simulated_time: f64,
    /// Trunk centre position after the last completed step, world, m.
    pub final_base_position: [f64; 3],
    /// Actuator energy of every completed step, `Σ_steps Σ_j |τ_j q̇_j| dt`, J (the numerator
    /// of eq. 6.1's f_E times the duration; exact, not from the samples).
    pub energy: f64,
    /// `Σ_steps |u| dt` of each walking-aid torque (roll, pitch, yaw; eq. 5.3), N·m·s: eq. 5.4's
    /// f_B times the duration, per axis.
    pub aid_impulse: [f64; 3],
    /// `Σ_steps φ² dt` of trunk roll and pitch, rad²·s (the RMS tilt is
    /// `sqrt(integral / simulated_time)`).
    pub tilt_square_integral: [f64; 2],
    /// When the gait switch began, s (`None` without a switch or before it).
    pub switch_start: Option<f64>,
}

impl Rollout {
    fn record(&mut self, model: &Model, state: &State, data: &Data, walker: &Walker) {
        self.time.push(state.time);
        let p = state.base_position;
        self.base_position.push([p.x, p.y, p.z]);
        self.roll_pitch_yaw.push(state.roll_pitch_yaw());
        let v = state.base_orientation * state.base_linear_velocity;
        self.base_velocity.push([v.x, v.y, v.z]);
        self.toe_target.push(walker.toe_targets());
        self.toe_hip.push(toe_positions_hip(model, state));
        self.toe_world.push(toe_positions_world(model, data));
        self.joint_angle.push(state.joint_positions);
        self.joint_reference.push(walker.joint_reference());
        self.joint_torque.push(data.joint_torque);
        self.joint_power.push(data.joint_power);
        let mut feet = [[0.0; 3]; N_LEGS];
        for (l, foot) in feet.iter_mut().enumerate() {
            let sum: Vec3 = data.contact_force[FOOT_POINTS * l..FOOT_POINTS * (l + 1)]
                .iter()
                .sum();
            *foot = [sum.x, sum.y, sum.z];
        }
        self.foot_force.push(feet);
        let body: Vec3 = data.contact_force[KNEE_POINTS_START..N_CONTACTS]
            .iter()
            .sum();
        self.body_contact_force.push([body.x, body.y, body.z]);
        self.aid_torque.push(data.aid_torque);
        self.zmp
            .push(support(model, state).map(|s| ([s.zmp.x, s.zmp.y, s.zmp.z], s.margin)));
        self.phase.push(walker.cpg.phases());
        self.phase_error.push(walker.cpg.phase_errors());
        self.in_swing.push(walker.cpg.in_swing());
        self.clamped.push(walker.clamped());
    }

    /// Adds one completed physics step from `before` to `after` (forces in `data`) to the
    /// running integrals.
    fn accumulate(&mut self, before: &State, after: &State, data: &Data, dt: f64) {
        self.energy += data.joint_power.iter().map(|p| p.abs()).sum::<f64>() * dt;
        for (sum, u) in self.aid_impulse.iter_mut().zip(data.aid_torque) {
            *sum += u.abs() * dt;
        }
        let [roll, pitch, _] = before.roll_pitch_yaw();
        self.tilt_square_integral[0] += roll * roll * dt;
        self.tilt_square_integral[1] += pitch * pitch * dt;
        self.simulated_time = after.time;
        let p = after.base_position;
        self.final_base_position = [p.x, p.y, p.z];
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

/// The initial state of [`simulate`]: the standing pose of [`standing_state`] at the CPG's
/// stance height and spread (toes at the nominal stance of §4.2), every joint angle perturbed
/// by seeded uniform noise of half-width `reset_noise` (rad), and the trunk moved vertically
/// so that the lowest foot corner is exactly on the ground.
///
/// # Errors
/// [`Error::InvalidParameter`] if the stance is out of range.
pub fn initial_state(
    model: &Model,
    params: &CpgParams,
    seed: u64,
    reset_noise: f64,
) -> Result<State, Error> {
    let mut state = standing_state(model, params.stance_height, params.foot_spread)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for q in state.joint_positions.iter_mut() {
        *q += reset_noise * rng.random_range(-1.0..=1.0);
    }
    let mut data = Data::default();
    forward_kinematics(model, &state, &mut data);
    let lowest = (0..KNEE_POINTS_START)
        .filter(|&i| model.contact_enabled[i])
        .map(|i| {
            data.world_placement[model.contact_body[i]]
                .point(&model.contact_point[i])
                .z
        })
        .fold(f64::INFINITY, f64::min);
    state.base_position.z -= lowest;
    Ok(state)
}

/// Runs a walking scenario from [`initial_state`]: [`walk_step_in`] at every physics step (in
/// the layout of [`crate::physics::legs::layout`]), the
/// optional gait switch and parameter changes applied at the first step starting at or after
/// their times, a sample
/// recorded every `record_interval` from t = 0 (the last one before `duration`), and the fall
/// test after every step. At a fall or a divergence integration stops: the arrays then end
/// at the last sample before it and [`Rollout::fell`], [`Rollout::fall_time`] or
/// [`Rollout::diverged`] say why.
///
/// # Errors
/// [`Error::InvalidParameter`] from [`WalkConfig::validate`] or for a bad `QUADGAIT_SIMD` /
/// `QUADGAIT_LAYOUT`.
pub fn simulate(model: &Model, config: &WalkConfig) -> Result<Rollout, Error> {
    let layout = crate::physics::legs::layout()?;
    let dt = model.dt();
    let stride = config.validate(dt)?;
    let mut state = initial_state(model, &config.params, config.seed, config.reset_noise)?;
    let mut walker = Walker::new(model, config.params, config.gait)?;
    walker.cpg.set_hold_until_locked(config.hold_until_locked);
    walker.set_zmp_reference(config.zmp_reference)?;
    let mut data = Data::default();
    let steps = (config.duration / dt).round() as usize;
    let mut switch = config.switch;
    // An interpolated switch in progress: (start time, old offsets, new gait).
    let mut blending: Option<(f64, [f64; 4], Gait)> = None;
    let mut previous_phase = walker.cpg.phases()[0];
    let mut changes = config.changes.iter().peekable();
    let mut rollout = Rollout::default();
    let samples = steps.div_ceil(stride);
    rollout.time.reserve(samples);
    rollout.final_base_position = [
        state.base_position.x,
        state.base_position.y,
        state.base_position.z,
    ];
    for i in 0..steps {
        // Half a step of slack so that an event time on the grid is not missed by rounding.
        let due = |time: f64| state.time + 0.5 * dt >= time;
        let phase = walker.cpg.phases()[0];
        if let Some((gait, time)) = switch {
            let on_phase = config
                .switch_phase
                .is_none_or(|target| i > 0 && crossed(previous_phase, phase, target));
            if due(time) && on_phase {
                if config.switch_duration > 0.0 {
                    blending = Some((state.time, walker.cpg.offsets(), gait));
                } else {
                    walker.cpg.set_gait(gait);
                }
                rollout.switch_start = Some(state.time);
                switch = None;
            }
        }
        previous_phase = phase;
        if let Some((start, old, gait)) = blending {
            let s = (state.time - start) / config.switch_duration;
            if s + 0.5 * dt / config.switch_duration >= 1.0 {
                walker.cpg.set_gait(gait);
                blending = None;
            } else {
                let w = config.switch_shape.weight(s);
                let new = gait.phase_offsets();
                let offsets = std::array::from_fn(|l| old[l] + w * (new[l] - old[l]));
                walker.cpg.set_offsets(offsets).map_err(cpg_error)?;
            }
        }
        while let Some(change) = changes.next_if(|c| due(c.time)) {
            walker.set_params(change.params)?;
        }
        let (before, before_walker) = (state, walker);
        if walk_step_in(
            layout,
            model,
            &mut state,
            &mut data,
            &mut walker,
            config.aid,
        )
        .is_err()
        {
            rollout.diverged = true;
            break;
        }
        rollout.accumulate(&before, &state, &data, dt);
        if i % stride == 0 {
            // `data` holds the kinematics and forces evaluated at `before`.
            rollout.record(model, &before, &data, &before_walker);
        }
        if config.fall.has_fallen(&state) {
            rollout.fell = true;
            rollout.fall_time = Some(state.time);
            break;
        }
    }
    Ok(rollout)
}

/// Runs every `(model, config)` job with [`simulate`] on a pool of `threads` workers
/// (0 = one per core), in parallel (rayon). Each run owns its state and generator, so the
/// results are bit-identical to running the jobs one by one, whatever `threads` is.
///
/// # Errors
/// [`Error::InvalidParameter`] for an unusable thread count; per job, as [`simulate`].
pub fn simulate_batch(
    jobs: &[(Model, WalkConfig)],
    threads: usize,
) -> Result<Vec<Result<Rollout, Error>>, Error> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| {
            Error::invalid(
                "num_threads",
                threads,
                &format!("a usable thread count ({e})"),
            )
        })?;
    Ok(pool.install(|| {
        jobs.par_iter()
            .map(|(model, config)| simulate(model, config))
            .collect()
    }))
}
