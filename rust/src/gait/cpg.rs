//! Kuramoto central pattern generator and toe-tip references (thesis
//! §2.2.2.1.2.1 and Chapter 4, eqs. (4.1)–(4.3), Figs. 4.2–4.8).
//!
//! Four phase oscillators, one per leg in the order FL=0, FR=1, HL=2, HR=3,
//! are coupled all-to-all through eq. (4.1) and lock at the phase pattern of
//! a [`Gait`]. Each leg's phase is turned into a toe-tip target in its hip
//! frame H (origin at the hip joint, axes parallel to the trunk frame:
//! x forward, y left, z up; metres), with amplitudes that follow eq. (4.2).
//! Joint references come from [`crate::gait::ik::leg_ik`] with the foot pitch
//! target [`FOOT_PITCH_TARGET`].

use crate::gait::ik::{LegGeometry, FOOT_HALF_HEIGHT};
use std::error::Error;
use std::f64::consts::{PI, TAU};
use std::fmt;
use std::str::FromStr;

/// Fore-aft toe position (m, hip frame) of the nominal stance: half the foot
/// length, so that with the foot horizontal (`mu = 0`) the foot is centred
/// under the hip.
pub const NOMINAL_TOE_X: f64 = LegGeometry::THESIS.foot / 2.0;

/// Foot pitch target `mu` (rad) for [`crate::gait::ik::leg_ik`]: 0 keeps the foot
/// parallel to the ground when the trunk is level.
pub const FOOT_PITCH_TARGET: f64 = 0.0;

/// Phase-error tolerance (rad) below which the network counts as locked for
/// [`Cpg::set_hold_until_locked`] (§4.5); it is the same 0.1 rad used as the
/// convergence criterion of the default coupling.
pub const LOCK_TOLERANCE: f64 = 0.1;

/// `cos(LOCK_TOLERANCE)`, spelled out because `cos` is not `const`.
const LOCK_COS: f64 = 0.995_004_165_278_025_8;

/// Longest integration step (s) of [`Cpg::step`]; longer `dt` is split into
/// equal substeps so that the explicit schemes stay accurate.
pub const MAX_SUBSTEP: f64 = 1e-3;

/// Lateral sign of each leg (left legs +y, right legs -y), in leg order.
const SIDE: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// Allowed range of the phase offsets (rad) of [`Cpg::set_offsets`]; wider
/// offsets only cost precision in the phase differences.
const OFFSET_LIMIT: f64 = TAU;

/// Names used in [`CpgError`] for the four phase offsets.
const OFFSET_NAMES: [&str; 4] = [
    "phase_offsets[0]",
    "phase_offsets[1]",
    "phase_offsets[2]",
    "phase_offsets[3]",
];

/// Quadruped gait, i.e. a locked phase pattern of the four legs (Figs. 4.2
/// and 4.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Gait {
    /// The thesis's crawl: legs lift in the sequence LF, RH, RF, LH, a
    /// quarter cycle apart.
    Walk,
    /// Diagonal pairs (FL+HR, FR+HL) in phase, half a cycle apart.
    Trot,
    /// Lateral pairs (left, right) in phase, half a cycle apart.
    Pace,
    /// Front pair and hind pair in phase, half a cycle apart.
    Bound,
}

impl Gait {
    /// All gaits, in declaration order.
    pub const ALL: [Gait; 4] = [Gait::Walk, Gait::Trot, Gait::Pace, Gait::Bound];

    /// Phase offsets (rad) per leg in leg order FL, FR, HL, HR, relative to
    /// FL: in the locked pattern `theta_i = theta_FL + offset_i`, so a leg
    /// that lifts later has a more negative offset. These give the desired
    /// phase shifts of eq. (4.1) via [`connection_matrix`].
    pub fn phase_offsets(self) -> [f64; 4] {
        match self {
            Gait::Walk => [0.0, -PI, -1.5 * PI, -0.5 * PI],
            Gait::Trot => [0.0, -PI, -PI, 0.0],
            Gait::Pace => [0.0, -PI, 0.0, -PI],
            Gait::Bound => [0.0, 0.0, -PI, -PI],
        }
    }

    /// Lower-case name as accepted by [`FromStr`] ("walk", "trot", "pace",
    /// "bound").
    pub fn name(self) -> &'static str {
        match self {
            Gait::Walk => "walk",
            Gait::Trot => "trot",
            Gait::Pace => "pace",
            Gait::Bound => "bound",
        }
    }
}

impl fmt::Display for Gait {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error of parsing a [`Gait`] name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseGaitError {
    /// The rejected input.
    pub input: String,
}

impl fmt::Display for ParseGaitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown gait {:?}; expected walk (or crawl), trot, pace or bound",
            self.input
        )
    }
}

impl Error for ParseGaitError {}

impl FromStr for Gait {
    type Err = ParseGaitError;

    /// Parses "walk" or "crawl", "trot", "pace", "bound", ignoring ASCII case
    /// and surrounding whitespace.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.trim();
        let is = |candidate: &str| name.eq_ignore_ascii_case(candidate);
        if is("walk") || is("crawl") {
            Ok(Gait::Walk)
        } else if is("trot") {
            Ok(Gait::Trot)
        } else if is("pace") {
            Ok(Gait::Pace)
        } else if is("bound") {
            Ok(Gait::Bound)
        } else {
            Err(ParseGaitError {
                input: s.to_owned(),
            })
        }
    }
}

/// Connection matrix of eq. (4.1) (Figs. 4.3–4.4): the desired phase
/// differences `dphi[i][j] = offsets[j] - offsets[i]` (rad) for per-leg
/// offsets in leg order. With these, `theta_i' = omega_i + sum_j lambda_ij
/// sin(theta_j - theta_i - dphi_ij)` is at rest relative to the pattern
/// exactly when `theta_i - theta_FL = offsets[i] - offsets[FL]`.
pub fn connection_matrix(offsets: [f64; 4]) -> [[f64; 4]; 4] {
    std::array::from_fn(|i| std::array::from_fn(|j| offsets[j] - offsets[i]))
}

/// Nominal stance toe targets (m) in each leg's hip frame, leg order FL, FR,
/// HL, HR: `x0 = NOMINAL_TOE_X` (foot centred under the hip), `y0 =
/// +foot_spread` for left and `-foot_spread` for right legs (positive
/// spread is outward), `z0 = -(stance_height - FOOT_HALF_HEIGHT)` so that the
/// sole is `stance_height` below the hip. These are the centres of the
/// oscillation of eq. (4.3) and the held references of §4.5.
pub fn nominal_stance(stance_height: f64, foot_spread: f64) -> [[f64; 3]; 4] {
    let z0 = -(stance_height - FOOT_HALF_HEIGHT);
    std::array::from_fn(|leg| [NOMINAL_TOE_X, SIDE[leg] * foot_spread, z0])
}

/// Parameters of the reference generator (Chapter 4; §4.2 for the thesis
/// values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CpgParams {
    /// Step frequency `omega / 2pi` of eq. (4.1) (Hz), range (0, 5].
    pub step_frequency: f64,
    /// Toe lift amplitude `R_z` of eq. (4.2) (m), range [0, 0.2].
    pub step_height: f64,
    /// Step size B of eq. (5.1) (m), range [0, 0.5]: the stride, i.e. the
    /// distance the trunk advances per gait cycle when the feet do not slip,
    /// so that `v = B * step_frequency` (eq. 5.1) holds kinematically. A
    /// foot is on the ground for the fraction `duty_factor` of the cycle, so
    /// its stance stroke is `duty_factor * B` and the fore-aft amplitude
    /// `R_x` of eq. (4.2) is `duty_factor * B / 2` (B/4 for the trot).
    pub step_size: f64,
    /// Height of the hip above the sole in the nominal stance (m), range
    /// [0.3, 0.56] (the leg is 0.575 m long with the foot horizontal).
    pub stance_height: f64,
    /// Outward lateral toe offset from below the hip (m), range [0, 0.2].
    pub foot_spread: f64,
    /// Duty factor: fraction of the cycle in stance (-), range [0.3, 0.9].
    pub duty_factor: f64,
    /// Coupling strength `lambda_ij` of eq. (4.1) for every pair i != j
    /// (rad/s), range (0, 50].
    pub coupling: f64,
    /// Gain `a` of the amplitude dynamics (see [`Cpg`]) (1/s), range
    /// (0, 100].
    pub amplitude_gain: f64,
}

impl CpgParams {
    /// Thesis trot (§4.2): step height 0.05 m, step size 0.2 m, 1.6 Hz,
    /// duty factor 0.5 (Fig. 4.2), hip 0.5 m above the ground, no spread.
    ///
    /// `coupling = 0.5` rad/s: after a walk→trot switch the two diagonal
    /// pairs are pi/2 apart and in the all-to-all network their separation
    /// obeys `D' = -4 lambda sin D`, so `tan(D/2) = exp(-4 lambda t)` and all
    /// pairwise errors fall below 0.1 rad after `ln(1/tan 0.05)/(4 lambda)`
    /// = 1.50 s, i.e. 1.44 cycles at 0.96 Hz (within the two-cycle target
    /// with 28% margin), while the largest per-leg frequency excursion
    /// `2 lambda = 1 rad/s` stays below 17% of `omega` at 0.96 Hz.
    ///
    /// `amplitude_gain = 10` 1/s: the critically damped amplitude has time
    /// constant `2/a = 0.2` s and settles a 0.1 m step to within 1 mm in
    /// 1.33 s (two trot cycles), at a peak rate `dR a / (2e)` = 0.18 m/s, far
    /// below the ~1 m/s cyclic toe speed.
    pub const TROT: Self = Self {
        step_frequency: 1.6,
        step_height: 0.05,
        step_size: 0.2,
        stance_height: 0.5,
        foot_spread: 0.0,
        duty_factor: 0.5,
        coupling: 0.5,
        amplitude_gain: 10.0,
    };

    /// Thesis crawl (§4.2): step height 0.025 m, step size 0.1 m, 0.96 Hz,
    /// duty factor 0.75 (Fig. 4.2); other values as [`CpgParams::TROT`].
    pub const CRAWL: Self = Self {
        step_frequency: 0.96,
        step_height: 0.025,
        step_size: 0.1,
        duty_factor: 0.75,
        ..Self::TROT
    };

    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`CpgError`] naming the first field that is NaN, infinite or out of
    /// range, with its value and the allowed range.
    pub fn validate(&self) -> Result<(), CpgError> {
        check("step_frequency", self.step_frequency, 0.0, 5.0, true, "Hz")?;
        check("step_height", self.step_height, 0.0, 0.2, false, "m")?;
        check("step_size", self.step_size, 0.0, 0.5, false, "m")?;
        check("stance_height", self.stance_height, 0.3, 0.56, false, "m")?;
        check("foot_spread", self.foot_spread, 0.0, 0.2, false, "m")?;
        check("duty_factor", self.duty_factor, 0.3, 0.9, false, "")?;
        check("coupling", self.coupling, 0.0, 50.0, true, "rad/s")?;
        check(
            "amplitude_gain",
            self.amplitude_gain,
            0.0,
            100.0,
            true,
            "1/s",
        )
    }
}

impl Default for CpgParams {
    /// [`CpgParams::TROT`].
    fn default() -> Self {
        Self::TROT
    }
}

/// A CPG parameter outside its allowed range (or not finite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CpgError {
    /// Name of the offending field, e.g. "step_frequency".
    pub parameter: &'static str,
    /// The rejected value.
    pub value: f64,
    /// Lower bound of the allowed range.
    pub min: f64,
    /// Upper bound of the allowed range (always inclusive).
    pub max: f64,
    /// Whether `min` itself is excluded.
    pub min_exclusive: bool,
    /// Unit of the parameter ("" for dimensionless).
    pub unit: &'static str,
}

impl fmt::Display for CpgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.min_exclusive { '(' } else { '[' };
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        write!(
            f,
            "{} = {}{unit} is outside the allowed range {open}{}, {}]{unit}",
            self.parameter, self.value, self.min, self.max
        )
    }
}

impl Error for CpgError {}

fn check(
    parameter: &'static str,
    value: f64,
    min: f64,
    max: f64,
    min_exclusive: bool,
    unit: &'static str,
) -> Result<(), CpgError> {
    // Written so that NaN fails every comparison.
    let above_min = if min_exclusive {
        value > min
    } else {
        value >= min
    };
    if above_min && value <= max {
        Ok(())
    } else {
        Err(CpgError {
            parameter,
            value,
            min,
            max,
            min_exclusive,
            unit,
        })
    }
}

/// Wraps an angle (rad) to (-pi, pi].
fn wrap_pi(angle: f64) -> f64 {
    let wrapped = angle.rem_euclid(TAU);
    if wrapped > PI {
        wrapped - TAU
    } else {
        wrapped
    }
}

/// Wraps an angle (rad) to [0, 2pi), cheaply when it is already there.
fn wrap_two_pi(angle: f64) -> f64 {
    if (0.0..TAU).contains(&angle) {
        return angle;
    }
    let wrapped = angle.rem_euclid(TAU);
    // rem_euclid of a tiny negative angle rounds up to exactly 2pi.
    if wrapped < TAU {
        wrapped
    } else {
        0.0
    }
}

/// `(sin x, cos x)` for `|x| <= pi`, accurate to a few ulp, without a libm
/// call: the CPG needs four per step and std's costs ~15 ns each. Taylor
/// series of `y = x/4` (|y| <= pi/4, truncation < 1e-17) evaluated in
/// Estrin form for a short dependency chain, then two double-angle steps.
fn sin_cos(x: f64) -> (f64, f64) {
    // Taylor coefficients of sin(y)/y and cos(y) in powers of y^2.
    const SIN: [f64; 9] = [
        1.0,
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5_040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
    ];
    const COS: [f64; 9] = [
        1.0,
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
    ];
    fn estrin(c: &[f64; 9], z: f64, z2: f64, z4: f64, z8: f64) -> f64 {
        let low = (c[0] + c[1] * z) + z2 * (c[2] + c[3] * z);
        let high = (c[4] + c[5] * z) + z2 * (c[6] + c[7] * z);
        low + z4 * high + z8 * c[8]
    }
    let y = 0.25 * x;
    let z = y * y;
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let mut s = y * estrin(&SIN, z, z2, z4, z8);
    let mut c = estrin(&COS, z, z2, z4, z8);
    for _ in 0..2 {
        (s, c) = (2.0 * s * c, (c - s) * (c + s));
    }
    (s, c)
}

/// Critically damped second-order state of the amplitude dynamics.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Damped {
    value: f64,
    rate: f64,
}

impl Damped {
    fn at_rest(value: f64) -> Self {
        Self { value, rate: 0.0 }
    }

    /// One semi-implicit Euler step of `r'' = a (a/4 (target - r) - r')`.
    fn step(&mut self, target: f64, gain: f64, h: f64) {
        self.rate += h * gain * (0.25 * gain * (target - self.value) - self.rate);
        self.value += h * self.rate;
    }
}

/// The CPG network: four coupled phase oscillators with amplitude states,
/// producing toe-tip references (eqs. (4.1)–(4.3)).
///
/// * Phases follow eq. (4.1) with `omega_i = 2 pi step_frequency`,
///   `lambda_ij = coupling` for all `i != j` and `dphi` from
///   [`connection_matrix`] of the current offsets.
/// * Amplitudes: eq. (4.2) as printed has `r'` on both sides; it is read as
///   the critically damped second-order system of the CPG literature
///   (Ijspeert 2008, Neural Networks 21), `r'' = a (a/4 (R - r) - r')` with
///   `a = amplitude_gain`, which reaches `R` without overshoot. Each leg has
///   `r_x -> duty_factor * step_size / 2` (fore-aft half-stroke, see
///   [`CpgParams::step_size`]) and `r_z -> step_height`.
///   Stance height, foot spread and duty factor pass through the same filter,
///   so that no parameter change makes the references jump.
/// * Initial state: `theta_i = offset_i / 2` (halfway between all legs in
///   phase and the pattern, so locking is visible; all phases equal would sit
///   exactly on an unstable equilibrium of the all-to-all network for every
///   gait), `r = 0`, the other filtered values at their targets, time 0.
#[derive(Clone, Copy, Debug)]
pub struct Cpg {
    params: CpgParams,
    offsets: [f64; 4],
    /// `(sin, cos)` of each offset, so that a step needs no trig on them.
    offset_phasors: [(f64, f64); 4],
    /// Oscillator phases (rad), kept in [0, 2pi).
    theta: [f64; 4],
    r_x: [Damped; 4],
    r_z: [Damped; 4],
    stance_height: Damped,
    foot_spread: Damped,
    duty_factor: Damped,
    time: f64,
    hold_until_locked: bool,
}

impl Cpg {
    /// Creates the network for `gait` with validated `params` in the initial
    /// state described on [`Cpg`]; the hold of §4.5 is off.
    ///
    /// # Errors
    /// [`CpgError`] from [`CpgParams::validate`].
    pub fn new(params: CpgParams, gait: Gait) -> Result<Self, CpgError> {
        params.validate()?;
        let offsets = gait.phase_offsets();
        Ok(Self {
            params,
            offsets,
            offset_phasors: offsets.map(f64::sin_cos),
            theta: offsets.map(|offset| wrap_two_pi(0.5 * offset)),
            r_x: [Damped::at_rest(0.0); 4],
            r_z: [Damped::at_rest(0.0); 4],
            stance_height: Damped::at_rest(params.stance_height),
            foot_spread: Damped::at_rest(params.foot_spread),
            duty_factor: Damped::at_rest(params.duty_factor),
            time: 0.0,
            hold_until_locked: false,
        })
    }

    /// Replaces the parameters at any time. Frequency and coupling act on
    /// eq. (4.1) at once (the phases stay continuous); amplitudes, stance
    /// height, spread and duty factor move to the new values through the
    /// critically damped dynamics.
    ///
    /// # Errors
    /// [`CpgError`] from [`CpgParams::validate`]; the old parameters are
    /// kept.
    pub fn set_params(&mut self, params: CpgParams) -> Result<(), CpgError> {
        params.validate()?;
        self.params = params;
        Ok(())
    }

    /// Switches to the connection matrix of `gait` (§4.3–4.4, gait
    /// transition by changing the coupling configuration); phases and
    /// amplitudes are not reset, so the references stay continuous.
    ///
    /// From an exactly locked pattern, walk ↔ trot and walk ↔ pace converge
    /// within [`CpgParams::TROT`]'s documented time (the legs regroup as two
    /// pairs pi/2 apart). Trot, pace and bound among themselves (two
    /// antiphase pairs) and walk ↔ bound (four phases a quarter cycle apart)
    /// instead start on an unstable equilibrium of the all-to-all eq. (4.1)
    /// and leave it only through residual phase errors, which takes many
    /// cycles; route such a switch through an intermediate pattern with
    /// [`Cpg::set_offsets`] that is a pi/2 regrouping from both ends, e.g.
    /// the four-beat `[0, -3pi/2, -pi, -pi/2]` between trot and bound.
    pub fn set_gait(&mut self, gait: Gait) {
        self.apply_offsets(gait.phase_offsets());
    }

    /// Switches to custom phase offsets (rad, per leg in leg order, same
    /// convention as [`Gait::phase_offsets`]) like [`Cpg::set_gait`].
    ///
    /// # Errors
    /// [`CpgError`] naming `phase_offsets[i]` if an offset is not in
    /// [-2pi, 2pi] (or not finite); the old offsets are kept.
    pub fn set_offsets(&mut self, offsets: [f64; 4]) -> Result<(), CpgError> {
        for (name, offset) in OFFSET_NAMES.into_iter().zip(offsets) {
            check(name, offset, -OFFSET_LIMIT, OFFSET_LIMIT, false, "rad")?;
        }
        self.apply_offsets(offsets);
        Ok(())
    }

    fn apply_offsets(&mut self, offsets: [f64; 4]) {
        self.offsets = offsets;
        self.offset_phasors = offsets.map(f64::sin_cos);
    }

    /// Enables or disables the start-up hold of §4.5: while it is on, the
    /// amplitude targets are zero, so the toe references settle at (or stay
    /// at) [`nominal_stance`] and [`Cpg::in_swing`] is all false. It turns
    /// itself off the first time every [`Cpg::phase_errors`] entry is below
    /// [`LOCK_TOLERANCE`] and stays off (later phase errors, e.g. after a
    /// gait switch, do not re-arm it); the amplitudes then rise smoothly.
    pub fn set_hold_until_locked(&mut self, hold: bool) {
        self.hold_until_locked = hold;
    }

    /// Whether the §4.5 hold is currently holding the references.
    pub fn is_holding(&self) -> bool {
        self.hold_until_locked
    }

    /// Advances the network by `dt` (s): forward Euler for eq. (4.1) and
    /// semi-implicit Euler (rate first, then value with the new rate) for the
    /// amplitude dynamics, in equal substeps of at most [`MAX_SUBSTEP`].
    /// Non-positive or non-finite `dt` does nothing.
    pub fn step(&mut self, dt: f64) {
        if !(dt > 0.0 && dt.is_finite()) {
            return;
        }
        if dt <= MAX_SUBSTEP {
            self.substep(dt);
            return;
        }
        let count = (dt / MAX_SUBSTEP).ceil();
        let h = dt / count;
        for _ in 0..count as u64 {
            self.substep(h);
        }
    }

    fn substep(&mut self, h: f64) {
        let (sin_e, cos_e) = self.error_phasors();
        if self.hold_until_locked {
            // cos of each phase error relative to FL, from the phasors.
            if (1..4).all(|i| cos_e[i] * cos_e[0] + sin_e[i] * sin_e[0] > LOCK_COS) {
                self.hold_until_locked = false;
            }
        }
        let rates = self.rates_from(&sin_e, &cos_e);
        for (theta, rate) in self.theta.iter_mut().zip(rates) {
            *theta = wrap_two_pi(*theta + h * rate);
        }

        let p = self.params;
        let gain = p.amplitude_gain;
        let (target_x, target_z) = if self.hold_until_locked {
            (0.0, 0.0)
        } else {
            (0.5 * p.duty_factor * p.step_size, p.step_height)
        };
        for (r_x, r_z) in self.r_x.iter_mut().zip(self.r_z.iter_mut()) {
            r_x.step(target_x, gain, h);
            r_z.step(target_z, gain, h);
        }
        self.stance_height.step(p.stance_height, gain, h);
        self.foot_spread.step(p.foot_spread, gain, h);
        self.duty_factor.step(p.duty_factor, gain, h);
        self.time += h;
    }

    /// `(sin, cos)` of `e_i = theta_i - offset_i` per leg; the pattern is
    /// locked when all `e_i` are equal.
    fn error_phasors(&self) -> ([f64; 4], [f64; 4]) {
        let mut sin_e = [0.0; 4];
        let mut cos_e = [0.0; 4];
        for (i, (&theta, &(sin_o, cos_o))) in self
            .theta
            .iter()
            .zip(self.offset_phasors.iter())
            .enumerate()
        {
            let centred = if theta >= PI { theta - TAU } else { theta };
            let (sin_t, cos_t) = sin_cos(centred);
            sin_e[i] = sin_t * cos_o - cos_t * sin_o;
            cos_e[i] = cos_t * cos_o + sin_t * sin_o;
        }
        (sin_e, cos_e)
    }

    /// Eq. (4.1) in mean-field form: with `dphi_ij = offset_j - offset_i`,
    /// `sum_j sin(theta_j - theta_i - dphi_ij) = sum_j sin(e_j - e_i)
    /// = cos e_i * sum_j sin e_j - sin e_i * sum_j cos e_j` (the `j = i` term
    /// is zero), which needs four sines instead of twelve.
    fn rates_from(&self, sin_e: &[f64; 4], cos_e: &[f64; 4]) -> [f64; 4] {
        let sum_sin: f64 = sin_e.iter().sum();
        let sum_cos: f64 = cos_e.iter().sum();
        let omega = TAU * self.params.step_frequency;
        let lambda = self.params.coupling;
        std::array::from_fn(|i| omega + lambda * (cos_e[i] * sum_sin - sin_e[i] * sum_cos))
    }

    /// Current phase velocities `theta_i'` of eq. (4.1) (rad/s), leg order.
    pub fn phase_rates(&self) -> [f64; 4] {
        let (sin_e, cos_e) = self.error_phasors();
        self.rates_from(&sin_e, &cos_e)
    }

    /// Toe-tip targets (m) in each leg's hip frame, leg order FL, FR, HL, HR,
    /// to be used with [`FOOT_PITCH_TARGET`].
    ///
    /// With phase `p = theta mod 2pi`, duty factor `beta` and nominal stance
    /// `(x0, y0, z0)` from [`nominal_stance`] (filtered stance height and
    /// spread):
    /// * swing, `p < 2pi (1 - beta)`, progress `s = p / (2pi (1 - beta))`:
    ///   `x = x0 - r_x cos(pi s)`, `z = z0 + r_z sin(pi s)`;
    /// * stance, progress `s = (p - 2pi (1 - beta)) / (2pi beta)`:
    ///   `x = x0 + r_x cos(pi s)`, `z = z0`;
    /// * `y = y0` (no lateral reference, §4.2).
    ///
    /// The foot moves forward (+x) in swing and backward in stance, and the
    /// path is continuous at both phase boundaries (Fig. 4.7). For `beta =
    /// 0.5` this is `x = x0 - r_x cos theta`, `z = z0 + r_z max(0, sin
    /// theta)`: the lift is the positive half of eq. (4.3)'s sinusoid and the
    /// fore-aft motion is eq. (4.3)'s `r (1 + sin)` shifted by -pi/2 and
    /// centred on `x0`, i.e. the x and z components are pi/2 apart (§4.2,
    /// Figs. 4.5–4.6), x being smallest where the lift starts.
    pub fn toe_targets(&self) -> [[f64; 3]; 4] {
        let swing = self.swing_length();
        // pi * progress per radian of phase, hoisted out of the leg loop.
        let (swing_scale, stance_scale) = (PI / swing, PI / (TAU - swing));
        let nominal = nominal_stance(self.stance_height.value, self.foot_spread.value);
        std::array::from_fn(|leg| {
            let [x0, y0, z0] = nominal[leg];
            let p = self.theta[leg];
            let (r_x, r_z) = (self.r_x[leg].value, self.r_z[leg].value);
            if p < swing {
                let (sin_s, cos_s) = sin_cos(swing_scale * p);
                [x0 - r_x * cos_s, y0, z0 + r_z * sin_s]
            } else {
                let (_, cos_s) = sin_cos(stance_scale * (p - swing));
                [x0 + r_x * cos_s, y0, z0]
            }
        })
    }

    /// Swing portion of the cycle `2pi (1 - beta)` (rad); the filtered duty
    /// factor is kept inside its validated range so both phases stay
    /// non-empty.
    fn swing_length(&self) -> f64 {
        TAU * (1.0 - self.duty_factor.value.clamp(0.3, 0.9))
    }

    /// Whether each leg's reference is in its swing phase (leg order); all
    /// false while the §4.5 hold is on.
    pub fn in_swing(&self) -> [bool; 4] {
        let swing = self.swing_length();
        let holding = self.hold_until_locked;
        self.theta.map(|p| !holding && p < swing)
    }

    /// Phase errors (rad, wrapped to (-pi, pi]) of each leg relative to FL:
    /// `(theta_i - theta_FL) - (offset_i - offset_FL)`; entry 0 is always 0
    /// and all are 0 in the locked pattern.
    pub fn phase_errors(&self) -> [f64; 4] {
        std::array::from_fn(|i| {
            wrap_pi((self.theta[i] - self.theta[0]) - (self.offsets[i] - self.offsets[0]))
        })
    }

    /// Oscillator phases `theta_i` (rad, in [0, 2pi)), leg order.
    pub fn phases(&self) -> [f64; 4] {
        self.theta
    }

    /// Current amplitudes `[r_x, r_z]` (m) per leg, leg order.
    pub fn amplitudes(&self) -> [[f64; 2]; 4] {
        std::array::from_fn(|leg| [self.r_x[leg].value, self.r_z[leg].value])
    }

    /// Current phase offsets (rad), leg order.
    pub fn offsets(&self) -> [f64; 4] {
        self.offsets
    }

    /// Current parameter targets.
    pub fn params(&self) -> CpgParams {
        self.params
    }

    /// Integrated time (s) since [`Cpg::new`].
    pub fn time(&self) -> f64 {
        self.time
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::ik::leg_ik;

    const DT: f64 = 1e-3;

    fn run(cpg: &mut Cpg, seconds: f64) {
        for _ in 0..(seconds / DT).round() as usize {
            cpg.step(DT);
        }
    }

    fn max_pairwise_error(cpg: &Cpg) -> f64 {
        let dphi = connection_matrix(cpg.offsets());
        let theta = cpg.phases();
        let mut worst: f64 = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                worst = worst.max(wrap_pi(theta[j] - theta[i] - dphi[i][j]).abs());
            }
        }
        worst
    }

    fn max_abs(values: [f64; 4]) -> f64 {
        values.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    #[test]
    fn fast_sin_cos_matches_std() {
        let n = 200_001;
        for k in 0..n {
            let x = -PI + TAU * k as f64 / (n - 1) as f64;
            let (s, c) = sin_cos(x);
            assert!((s - x.sin()).abs() < 2e-15, "{x}");
            assert!((c - x.cos()).abs() < 2e-15, "{x}");
        }
    }

    #[test]
    fn lock_cosine_matches_the_tolerance() {
        assert_eq!(LOCK_COS, LOCK_TOLERANCE.cos());
    }

    #[test]
    fn gait_names_parse() {
        for gait in Gait::ALL {
            assert_eq!(gait.name().parse::<Gait>(), Ok(gait));
            assert_eq!(gait.to_string(), gait.name());
        }
        assert_eq!(" Crawl ".parse::<Gait>(), Ok(Gait::Walk));
        assert_eq!("TROT".parse::<Gait>(), Ok(Gait::Trot));
        let err = "gallop".parse::<Gait>().unwrap_err();
        assert!(err.to_string().contains("gallop"));
    }

    #[test]
    fn connection_matrix_holds_offset_differences() {
        let offsets = Gait::Walk.phase_offsets();
        let m = connection_matrix(offsets);
        for i in 0..4 {
            assert_eq!(m[i][i], 0.0);
            for j in 0..4 {
                assert_eq!(m[i][j], -m[j][i]);
                assert_eq!(m[i][j], offsets[j] - offsets[i]);
            }
        }
    }

    #[test]
    fn mean_field_rates_equal_eq_4_1_summed_directly() {
        let mut cpg = Cpg::new(CpgParams::TROT, Gait::Walk).unwrap();
        for (k, gait) in Gait::ALL.into_iter().cycle().take(40).enumerate() {
            cpg.set_gait(gait);
            run(&mut cpg, 0.037 * k as f64);
            let dphi = connection_matrix(cpg.offsets());
            let theta = cpg.phases();
            let p = cpg.params();
            let rates = cpg.phase_rates();
            for i in 0..4 {
                let coupling: f64 = (0..4)
                    .filter(|&j| j != i)
                    .map(|j| p.coupling * (theta[j] - theta[i] - dphi[i][j]).sin())
                    .sum();
                let direct = TAU * p.step_frequency + coupling;
                assert!((rates[i] - direct).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn every_gait_locks_at_its_offsets() {
        for gait in Gait::ALL {
            let mut cpg = Cpg::new(CpgParams::TROT, gait).unwrap();
            assert!(max_abs(cpg.phase_errors()) > 1.0, "{gait}");
            run(&mut cpg, 15.0);
            let theta = cpg.phases();
            for (leg, offset) in gait.phase_offsets().into_iter().enumerate() {
                assert!(
                    wrap_pi(theta[leg] - theta[0] - offset).abs() < 1e-6,
                    "{gait}"
                );
            }
        }
    }

    /// Lift-off times of each leg, starting with the next FL lift-off.
    fn lift_off_times(cpg: &mut Cpg) -> [f64; 4] {
        let mut times = [f64::NAN; 4];
        let mut before = cpg.in_swing();
        while times.iter().any(|t| t.is_nan()) {
            cpg.step(DT);
            let now = cpg.in_swing();
            for leg in 0..4 {
                let started = !times[0].is_nan() || (leg == 0 && now[0] && !before[0]);
                if started && now[leg] && !before[leg] && times[leg].is_nan() {
                    times[leg] = cpg.time();
                }
            }
            before = now;
        }
        times
    }

    #[test]
    fn walk_lifts_lf_rh_rf_lh_a_quarter_cycle_apart_and_trot_lifts_diagonals() {
        let mut walk = Cpg::new(CpgParams::CRAWL, Gait::Walk).unwrap();
        run(&mut walk, 15.0);
        let times = lift_off_times(&mut walk);
        let period = 1.0 / CpgParams::CRAWL.step_frequency;
        for (leg, quarters) in [(3, 1.0), (1, 2.0), (2, 3.0)] {
            let expected = times[0] + quarters * period / 4.0;
            assert!((times[leg] - expected).abs() < 2.0 * DT, "{times:?}");
        }

        let mut trot = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
        run(&mut trot, 15.0);
        let times = lift_off_times(&mut trot);
        let half = 0.5 / CpgParams::TROT.step_frequency;
        assert!((times[3] - times[0]).abs() < 2.0 * DT, "{times:?}");
        assert!((times[1] - times[0] - half).abs() < 2.0 * DT, "{times:?}");
        assert!((times[2] - times[0] - half).abs() < 2.0 * DT, "{times:?}");
    }

    fn locked_at(gait: Gait) -> Cpg {
        let params = CpgParams {
            step_frequency: 0.96,
            ..CpgParams::TROT
        };
        let mut cpg = Cpg::new(params, gait).unwrap();
        run(&mut cpg, 20.0);
        assert!(max_pairwise_error(&cpg) < 1e-6);
        cpg
    }

    #[test]
    fn walk_trot_and_walk_pace_switches_converge_within_two_cycles_at_0_96_hz() {
        let pairs = [
            (Gait::Walk, Gait::Trot),
            (Gait::Trot, Gait::Walk),
            (Gait::Walk, Gait::Pace),
            (Gait::Pace, Gait::Walk),
        ];
        for (from, to) in pairs {
            let mut cpg = locked_at(from);
            cpg.set_gait(to);
            assert!(max_pairwise_error(&cpg) > 1.5);
            run(&mut cpg, 2.0 / 0.96);
            let error = max_pairwise_error(&cpg);
            assert!(error < 0.1, "{from} -> {to}: {error}");
        }
    }

    #[test]
    fn antiphase_regrouping_needs_an_intermediate_pattern() {
        // Documented on set_gait: trot -> bound directly sits on an
        // equilibrium, via the intermediate pattern it converges.
        let mut direct = locked_at(Gait::Trot);
        direct.set_gait(Gait::Bound);
        run(&mut direct, 2.0 / 0.96);
        assert!(max_pairwise_error(&direct) > 3.0);

        let mut routed = locked_at(Gait::Trot);
        routed
            .set_offsets([0.0, -1.5 * PI, -PI, -0.5 * PI])
            .unwrap();
        run(&mut routed, 2.0 / 0.96);
        assert!(max_pairwise_error(&routed) < 0.1);
        routed.set_gait(Gait::Bound);
        run(&mut routed, 2.0 / 0.96);
        assert!(max_pairwise_error(&routed) < 0.1);
    }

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

    /// Upper bound (m/s) on each toe reference's speed, from the current
    /// state: |x'| <= |r_x'| + pi r_x |s'| and |z'| <= |r_z'| + |z0'| + pi r_z
    /// |s'| with |s'| <= (|theta'| / 2pi + 2|beta'|) / min(beta, 1 - beta).
    fn speed_bounds(cpg: &Cpg) -> [f64; 4] {
        let beta = cpg.duty_factor.value.clamp(0.3, 0.9);
        let rates = cpg.phase_rates();
        std::array::from_fn(|leg| {
            let progress_rate =
                (rates[leg].abs() / TAU + 2.0 * cpg.duty_factor.rate.abs()) / beta.min(1.0 - beta);
            cpg.r_x[leg].rate.abs()
                + cpg.r_z[leg].rate.abs()
                + cpg.foot_spread.rate.abs()
                + cpg.stance_height.rate.abs()
                + PI * (cpg.r_x[leg].value.abs() + cpg.r_z[leg].value.abs()) * progress_rate
        })
    }

    #[test]
    fn parameter_and_gait_changes_never_make_the_reference_jump() {
        let base = CpgParams::TROT;
        let bigger = CpgParams {
            step_size: 0.4,
            step_height: 0.1,
            ..base
        };
        let faster = CpgParams {
            step_frequency: 3.0,
            ..bigger
        };
        let longer_stance = CpgParams {
            duty_factor: 0.7,
            ..faster
        };
        let lower = CpgParams {
            stance_height: 0.4,
            foot_spread: 0.1,
            ..longer_stance
        };
        let schedule = [bigger, faster, longer_stance, lower, base];
        let mut cpg = Cpg::new(base, Gait::Trot).unwrap();
        run(&mut cpg, 3.0);
        let mut largest_step: f64 = 0.0;
        // Measured across each change, so a jump at the change itself counts.
        let mut before = cpg.toe_targets();
        let mut bound_before = speed_bounds(&cpg);
        for (k, params) in schedule.into_iter().enumerate() {
            cpg.set_params(params).unwrap();
            if k == 3 {
                cpg.set_gait(Gait::Walk);
            }
            let bound_changed = speed_bounds(&cpg);
            for (old, new) in bound_before.iter_mut().zip(bound_changed) {
                *old = old.max(new);
            }
            for _ in 0..1500 {
                cpg.step(DT);
                let after = cpg.toe_targets();
                let bound_after = speed_bounds(&cpg);
                for leg in 0..4 {
                    let moved = (0..3)
                        .map(|i| (after[leg][i] - before[leg][i]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    let bound = 1.05 * bound_before[leg].max(bound_after[leg]) * DT + 1e-12;
                    assert!(
                        moved <= bound,
                        "leg {leg} after change {k}: {moved} > {bound}"
                    );
                    largest_step = largest_step.max(moved);
                }
                before = after;
                bound_before = bound_after;
            }
        }
        // The references did move substantially, so the bound was exercised.
        assert!(largest_step > 2e-3, "{largest_step}");
    }

    #[test]
    fn half_duty_x_and_z_are_a_quarter_cycle_apart() {
        let mut cpg = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
        run(&mut cpg, 10.0);
        let p = CpgParams::TROT;
        let [x0, _, z0] = nominal_stance(p.stance_height, p.foot_spread)[0];
        let steps = (1.0 / (p.step_frequency * DT)).round() as usize;
        let (mut x_min, mut z_max) = ((f64::INFINITY, 0.0), (f64::NEG_INFINITY, 0.0));
        for _ in 0..steps {
            cpg.step(DT);
            let theta = cpg.phases()[0];
            let toe = cpg.toe_targets()[0];
            assert!((toe[0] - (x0 - 0.5 * p.duty_factor * p.step_size * theta.cos())).abs() < 1e-9);
            assert!((toe[2] - (z0 + p.step_height * theta.sin().max(0.0))).abs() < 1e-9);
            if toe[0] < x_min.0 {
                x_min = (toe[0], theta);
            }
            if toe[2] > z_max.0 {
                z_max = (toe[2], theta);
            }
        }
        let step_phase = TAU * p.step_frequency * DT;
        // x is smallest where the lift starts, and the lift peaks pi/2 later.
        assert!(wrap_pi(x_min.1).abs() <= step_phase);
        assert!((wrap_pi(z_max.1 - x_min.1) - PI / 2.0).abs() <= 2.0 * step_phase);
    }

    #[test]
    fn foot_moves_forward_in_swing_and_backward_in_stance() {
        for (gait, params) in [
            (Gait::Trot, CpgParams::TROT),
            (Gait::Walk, CpgParams::CRAWL),
        ] {
            let mut cpg = Cpg::new(params, gait).unwrap();
            run(&mut cpg, 15.0);
            let (mut forward, mut backward) = ([0.0; 4], [0.0; 4]);
            for _ in 0..3000 {
                let (before, swing_before) = (cpg.toe_targets(), cpg.in_swing());
                cpg.step(DT);
                let (after, swing_after) = (cpg.toe_targets(), cpg.in_swing());
                for leg in 0..4 {
                    let dx = after[leg][0] - before[leg][0];
                    if swing_before[leg] && swing_after[leg] {
                        assert!(dx >= -1e-12);
                        forward[leg] += dx;
                    } else if !swing_before[leg] && !swing_after[leg] {
                        assert!(dx <= 1e-12);
                        assert_eq!(after[leg][2], before[leg][2]);
                        backward[leg] -= dx;
                    }
                }
            }
            for leg in 0..4 {
                assert!(forward[leg] > params.step_size && backward[leg] > params.step_size);
            }
        }
    }

    #[test]
    fn hold_keeps_nominal_stance_until_locked_and_then_releases_for_good() {
        let p = CpgParams::TROT;
        let mut cpg = Cpg::new(p, Gait::Walk).unwrap();
        cpg.set_hold_until_locked(true);
        let nominal = nominal_stance(p.stance_height, p.foot_spread);
        while cpg.is_holding() {
            assert_eq!(cpg.toe_targets(), nominal);
            assert_eq!(cpg.in_swing(), [false; 4]);
            cpg.step(DT);
            assert!(cpg.time() < 20.0, "never locked");
        }
        assert!(cpg.time() > 0.5);
        assert!(max_abs(cpg.phase_errors()) < LOCK_TOLERANCE + 0.01);
        cpg.set_gait(Gait::Trot);
        run(&mut cpg, 3.0);
        assert!(!cpg.is_holding());
        assert!(cpg.amplitudes()[0][0] > 0.045);
    }

    #[test]
    fn default_trot_and_crawl_references_are_reachable_without_clamping() {
        let geom = LegGeometry::THESIS;
        for (gait, params) in [
            (Gait::Trot, CpgParams::TROT),
            (Gait::Walk, CpgParams::CRAWL),
        ] {
            let mut cpg = Cpg::new(params, gait).unwrap();
            for _ in 0..5000 {
                cpg.step(DT);
                for toe in cpg.toe_targets() {
                    assert!(!leg_ik(&geom, toe, FOOT_PITCH_TARGET).clamped);
                }
            }
        }
        let stance = nominal_stance(0.5, 0.05);
        assert_eq!(stance[0], [0.11, 0.05, -0.475]);
        assert_eq!(stance[3], [0.11, -0.05, -0.475]);
    }

    #[test]
    fn validate_rejects_nan_and_out_of_range_values_by_name() {
        assert_eq!(CpgParams::TROT.validate(), Ok(()));
        assert_eq!(CpgParams::CRAWL.validate(), Ok(()));
        type Setter = fn(&mut CpgParams, f64);
        let fields: [(&str, Setter, f64, f64); 8] = [
            ("step_frequency", |p, v| p.step_frequency = v, 0.0, 5.01),
            ("step_height", |p, v| p.step_height = v, -0.01, 0.21),
            ("step_size", |p, v| p.step_size = v, -0.01, 0.51),
            ("stance_height", |p, v| p.stance_height = v, 0.29, 0.57),
            ("foot_spread", |p, v| p.foot_spread = v, -0.01, 0.21),
            ("duty_factor", |p, v| p.duty_factor = v, 0.29, 0.91),
            ("coupling", |p, v| p.coupling = v, 0.0, 51.0),
            ("amplitude_gain", |p, v| p.amplitude_gain = v, 0.0, 101.0),
        ];
        for (name, set, low, high) in fields {
            for value in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, low, high] {
                let mut params = CpgParams::TROT;
                set(&mut params, value);
                let err = params.validate().unwrap_err();
                assert_eq!(err.parameter, name);
                let message = err.to_string();
                assert!(
                    message.contains(name) && message.contains(&value.to_string()),
                    "{message}"
                );
                assert!(Cpg::new(params, Gait::Trot).is_err());
                let mut cpg = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
                assert_eq!(cpg.set_params(params).unwrap_err().parameter, name);
                assert_eq!(cpg.params(), CpgParams::TROT);
            }
        }
        let err = CpgParams {
            step_frequency: f64::NAN,
            ..CpgParams::TROT
        }
        .validate()
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "step_frequency = NaN Hz is outside the allowed range (0, 5] Hz"
        );
        let mut cpg = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
        assert_eq!(
            cpg.set_offsets([0.0, 1.0, f64::NAN, 0.0])
                .unwrap_err()
                .parameter,
            "phase_offsets[2]"
        );
        assert_eq!(cpg.offsets(), Gait::Trot.phase_offsets());
    }

    #[test]
    fn invalid_or_long_steps_stay_well_behaved() {
        let mut cpg = Cpg::new(CpgParams::TROT, Gait::Trot).unwrap();
        let before = cpg.phases();
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            cpg.step(dt);
        }
        assert_eq!(cpg.phases(), before);
        assert_eq!(cpg.time(), 0.0);
        cpg.step(2.5);
        assert!((cpg.time() - 2.5).abs() < 1e-9);
        assert!(cpg.toe_targets().iter().flatten().all(|v| v.is_finite()));
        assert!(cpg.phases().iter().all(|t| (0.0..TAU).contains(t)));
    }
}
