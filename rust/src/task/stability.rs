//! Stability bounds of the explicit integration for the env keywords: the contact spring,
//! damper and anti-slip spring, the servo gain scale and the friction ε, against `dt` and
//! the masses ([`stability_limits`]); [`crate::task::spec::build_config`] refuses the rest.

use crate::error::Error;
use crate::physics::model::{ModelParams, FOOT_POINTS};

/// The stable upper bounds of the penalty-contact and servo parameters for time step `dt`
/// (semi-implicit Euler) and the given model, and the lowest stable friction ε.
///
/// Semi-implicit (symplectic) Euler on `m ẍ = −k x − c ẋ` is stable for `ω dt < 2`, with
/// `ω = √(k/m)`, and its damping term alone for `c dt / m < 2`. The lightest body a contact
/// point carries is the foot (mass m_f, 3.85 kg), standing on its `FOOT_POINTS` (8) points:
/// `FOOT_POINTS K / m_f < 4 / dt²` for the vertical spring K_z and the horizontal anti-slip
/// spring K_xy alike, and `FOOT_POINTS B_z dt / m_f < 2` for the damper (at 1 ms: K < 1.93e6
/// N/m, B_z < 962 N·s/m; the default dt then needs dt < 1.92 ms for B_z = 500). The servo
/// (`kp s` and `kd √s`) on the lightest joint, the ankle, with the foot's inertia about it
/// `I = m_f (L²/3 + h²/12)` (a box of length L pivoting at its end): `s kp / I < 4 / dt²` and
/// `√s kd dt / I < 2`. Friction is viscous below the slip speed ε with gain `μ f_z / ε` per
/// point; the load f_z is not known in advance (impacts reach kN), so ε's bound keeps the
/// dimensionless gain `μ dt / ε` at or below that of the default, verified through landing
/// impacts (0.1 m/s at μ = 0.8, dt = 1 ms): `ε ≥ 0.1 m/s · (μ / 0.8) · (dt / 1 ms)`.
///
/// These are sufficient, not tight: the rest of the leg and the trunk share the foot's
/// load, so the measured divergence thresholds at 1 ms (aid off, extreme actions) are ~5–20×
/// higher (K_z 1e7–3e7, B_z 2e4–5e4, K_xy 5e6–1e7 N/m), which every refused example of
/// issue 10 exceeds.
pub fn stability_limits(model: &ModelParams, dt: f64) -> StabilityLimits {
    let r = &model.robot;
    let inertia = r.foot_mass
        * (r.foot_length * r.foot_length / 3.0 + r.foot_section[1] * r.foot_section[1] / 12.0);
    let points = FOOT_POINTS as f64;
    let s = &model.servo;
    let kp = s.kp.iter().cloned().fold(0.0, f64::max);
    let kd = s.kd.iter().cloned().fold(0.0, f64::max);
    let servo_stiff = if kp > 0.0 {
        4.0 * inertia / (kp * dt * dt)
    } else {
        f64::INFINITY
    };
    let servo_damp = if kd > 0.0 {
        (2.0 * inertia / (kd * dt)).powi(2)
    } else {
        f64::INFINITY
    };
    StabilityLimits {
        contact_stiffness: 4.0 * r.foot_mass / (points * dt * dt),
        contact_damping: 2.0 * r.foot_mass / (points * dt),
        slip_stiffness: 4.0 * r.foot_mass / (points * dt * dt),
        servo_gain_scale: servo_stiff.min(servo_damp),
        friction_epsilon_per_friction: 0.1 / 0.8 * dt / 1e-3,
    }
}

/// The bounds of [`stability_limits`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityLimits {
    /// Highest K_z, N/m.
    pub contact_stiffness: f64,
    /// Highest B_z, N·s/m.
    pub contact_damping: f64,
    /// Highest K_xy, N/m.
    pub slip_stiffness: f64,
    /// Highest servo gain scale.
    pub servo_gain_scale: f64,
    /// Lowest ε per unit friction coefficient, m/s.
    pub friction_epsilon_per_friction: f64,
}

/// Checks `value < limit`, where `limit ∝ dt^(−power)`. The error names `name`, or `dt` with
/// its own bound when the caller set dt but not `name` (`dt_only`).
pub(crate) fn below(
    name: &str,
    value: f64,
    limit: f64,
    why: &str,
    dt: f64,
    power: i32,
    dt_only: bool,
) -> Result<(), Error> {
    if value < limit {
        return Ok(());
    }
    if dt_only {
        let dt_max = dt * (limit / value).powf(1.0 / power as f64);
        return Err(Error::invalid(
            "dt",
            dt,
            &format!("a value below {dt_max:.4e} s for {name} = {value} ({why})"),
        ));
    }
    Err(Error::invalid(
        name,
        value,
        &format!("a value below {limit:.4e} ({why})"),
    ))
}
