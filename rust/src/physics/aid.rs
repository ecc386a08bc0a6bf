//! The virtual walking aid (thesis §5.4.1, eq. 5.3): torsional spring-dampers that pull the
//! trunk's roll α, pitch β and yaw γ back towards zero.

use crate::physics::model::Model;
use crate::physics::spatial::{Force, Vec3};
use crate::physics::state::{Data, State};
use crate::physics::transcendental::sin_cos;

/// Roll, pitch and yaw angles (rad) and their rates (rad/s) of the trunk.
///
/// With `R = Rz(γ) Ry(β) Rx(α)` the world angular velocity is `ω = E (α̇, β̇, γ̇)` with
/// `E = [Rz Ry e_x, Rz e_y, e_z]`; inverted in closed form below (singular only at β = ±90°,
/// where cos β is kept away from zero).
pub fn trunk_angles_and_rates(state: &State) -> ([f64; 3], [f64; 3]) {
    let t = TrunkAngles::of(state, state.roll_pitch_yaw());
    (t.angles, t.rates)
}

/// The trunk's Euler angles, their rates and the sines and cosines of pitch and yaw.
struct TrunkAngles {
    angles: [f64; 3],
    rates: [f64; 3],
    pitch: (f64, f64),
    yaw: (f64, f64),
}

impl TrunkAngles {
    /// From `state` and its `angles` ([`State::roll_pitch_yaw`]).
    fn of(state: &State, angles: [f64; 3]) -> TrunkAngles {
        let (sb, cb) = sin_cos(angles[1]);
        let (sg, cg) = sin_cos(angles[2]);
        let w = state.base_orientation * state.base_angular_velocity;
        let a = cg * w.x + sg * w.y;
        let roll_rate = a / guard_cos(cb);
        let pitch_rate = -sg * w.x + cg * w.y;
        let yaw_rate = w.z + sb * roll_rate;
        TrunkAngles {
            angles,
            rates: [roll_rate, pitch_rate, yaw_rate],
            pitch: (sb, cb),
            yaw: (sg, cg),
        }
    }
}

fn guard_cos(c: f64) -> f64 {
    const MIN: f64 = 1e-6;
    if c.abs() < MIN {
        MIN.copysign(c)
    } else {
        c
    }
}

/// Applies the walking aid to the trunk and records its torques in `data.aid_torque`.
///
/// Eq. 5.3: `u_roll = K α + B α̇`, `u_pitch = K β + B β̇`, `u_yaw = K γ + B γ̇`, with
/// K = `aid.stiffness` (N·m/rad) and B = `aid.damping` (N·m·s/rad). The three torques act as
/// the generalized forces `−u` on the Euler angles, i.e. the world torque `τ` solving
/// `Eᵀ τ = −u`, so the spring stores exactly `½ K (α² + β² + γ²)` and the damper dissipates
/// `B (α̇² + β̇² + γ̇²)`. (For small angles τ ≈ −u about the trunk's x, y, z axes.)
pub fn apply_aid(model: &Model, state: &State, data: &mut Data) {
    apply_aid_to(
        model,
        state,
        None,
        &mut data.external_force[0],
        &mut data.aid_torque,
    );
}

/// [`apply_aid`] on the trunk's external wrench `trunk` (base coordinates), recording the
/// torques in `aid_torque`; `angles` are `state.roll_pitch_yaw()` if the caller has them
/// (computed here otherwise).
pub fn apply_aid_to(
    model: &Model,
    state: &State,
    angles: Option<[f64; 3]>,
    trunk: &mut Force,
    aid_torque: &mut [f64; 3],
) {
    let k = model.params.aid.stiffness;
    let b = model.params.aid.damping;
    let t = TrunkAngles::of(state, angles.unwrap_or_else(|| state.roll_pitch_yaw()));
    let (angles, rates) = (t.angles, t.rates);
    let u: [f64; 3] = std::array::from_fn(|i| k * angles[i] + b * rates[i]);
    *aid_torque = u;
    let ((sb, cb), (sg, cg)) = (t.pitch, t.yaw);
    let tz = -u[2];
    let p = (-u[0] + sb * tz) / guard_cos(cb);
    let q = -u[1];
    let tau_world = Vec3::new(cg * p - sg * q, sg * p + cg * q, tz);
    let tau_base = state.base_orientation.inverse_transform_vector(&tau_world);
    *trunk += Force {
        ang: tau_base,
        lin: Vec3::zeros(),
    };
}
