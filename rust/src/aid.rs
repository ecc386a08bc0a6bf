//! The virtual walking aid (thesis §5.4.1, eq. 5.3): torsional spring-dampers that pull the
//! trunk's roll α, pitch β and yaw γ back towards zero.

use nalgebra::Matrix3;

use crate::model::Model;
use crate::spatial::{Force, Vec3};
use crate::state::{Data, State};

/// Maps Z-Y-X Euler rates `(α̇, β̇, γ̇)` to the world angular velocity: `ω = E (α̇, β̇, γ̇)`.
fn euler_rate_matrix(pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sb, cb) = pitch.sin_cos();
    let (sg, cg) = yaw.sin_cos();
    Matrix3::new(cg * cb, -sg, 0.0, sg * cb, cg, 0.0, -sb, 0.0, 1.0)
}

/// Roll, pitch and yaw angles (rad) and their rates (rad/s) of the trunk.
pub fn trunk_angles_and_rates(state: &State) -> ([f64; 3], [f64; 3]) {
    let angles = state.roll_pitch_yaw();
    let e = euler_rate_matrix(angles[1], angles[2]);
    let omega_world = state.base_orientation * state.base_angular_velocity;
    let rates = e
        .lu()
        .solve(&omega_world)
        .map_or([0.0; 3], |r| [r.x, r.y, r.z]);
    (angles, rates)
}

/// Applies the walking aid to the trunk and records its torques in `data.aid_torque`.
///
/// Eq. 5.3: `u_roll = K α + B α̇`, `u_pitch = K β + B β̇`, `u_yaw = K γ + B γ̇`, with
/// K = `aid.stiffness` (N·m/rad) and B = `aid.damping` (N·m·s/rad). The three torques act as
/// the generalized forces `−u` on the Euler angles, i.e. the world torque `τ = −E⁻ᵀ u` with
/// `ω = E (α̇, β̇, γ̇)`, so the spring stores exactly `½ K (α² + β² + γ²)` and the damper
/// dissipates `B (α̇² + β̇² + γ̇²)`. (For small angles τ ≈ −u about the trunk's x, y, z axes.)
pub fn apply_aid(model: &Model, state: &State, data: &mut Data) {
    let k = model.params.aid.stiffness;
    let b = model.params.aid.damping;
    let (angles, rates) = trunk_angles_and_rates(state);
    let u = Vec3::new(
        k * angles[0] + b * rates[0],
        k * angles[1] + b * rates[1],
        k * angles[2] + b * rates[2],
    );
    data.aid_torque = [u.x, u.y, u.z];
    let e = euler_rate_matrix(angles[1], angles[2]);
    if let Some(tau_world) = e.transpose().lu().solve(&(-u)) {
        let tau_base = state.base_orientation.inverse() * tau_world;
        data.external_force[0] += Force {
            ang: tau_base,
            lin: Vec3::zeros(),
        };
    }
}
