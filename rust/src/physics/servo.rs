//! Joint actuation: a PD position servo per joint with a torque limit, passive joint friction
//! and joint-limit stops.

use crate::physics::model::{Model, N_JOINTS};
use crate::physics::state::{Data, State};

/// Computes the joint torques (N·m) applied to the dynamics and records the actuator part.
///
/// * servo (when `servos_on`): `τ_s = clip(K_p (q_ref − q) − K_d q̇, ±τ_max)`, written to
///   `data.joint_torque`; its mechanical power `τ_s q̇` (W) goes to `data.joint_power`, the
///   quantity summed by the energy fitness (eq. 6.1);
/// * passive friction `−b q̇`;
/// * limit stop beyond a joint limit: `k (limit − q) − d q̇`, only ever pushing back inside.
pub fn joint_torques(
    model: &Model,
    state: &State,
    reference: &[f64; N_JOINTS],
    servos_on: bool,
    data: &mut Data,
) -> [f64; N_JOINTS] {
    let s = &model.params.servo;
    let mut tau = [0.0; N_JOINTS];
    for j in 0..N_JOINTS {
        let kind = Model::joint_kind(j);
        let q = state.joint_positions[j];
        let qd = state.joint_velocities[j];
        let servo = if servos_on {
            let lim = s.torque_limit[kind];
            (s.kp[kind] * (reference[j] - q) - s.kd[kind] * qd).clamp(-lim, lim)
        } else {
            0.0
        };
        data.joint_torque[j] = servo;
        data.joint_power[j] = servo * qd;
        let stop = if q < model.joint_lower[j] {
            (s.limit_stiffness * (model.joint_lower[j] - q) - s.limit_damping * qd).max(0.0)
        } else if q > model.joint_upper[j] {
            (s.limit_stiffness * (model.joint_upper[j] - q) - s.limit_damping * qd).min(0.0)
        } else {
            0.0
        };
        tau[j] = servo - s.joint_damping * qd + stop;
    }
    tau
}
