//! Joint actuation: a PD position servo per joint with a torque limit, passive joint friction
//! and joint-limit stops.

use crate::physics::coefficients::Coefficients;
use crate::physics::model::{Model, N_JOINTS};
use crate::physics::real::Real;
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
    joint_torques_at(
        model,
        &state.joint_positions,
        &state.joint_velocities,
        reference,
        servos_on,
        data,
    )
}

/// [`joint_torques`] at any scalar type, from the joint angles `q` (rad) and rates `qd`
/// (rad/s); `servos_on` per lane.
#[inline(always)]
pub fn joint_torques_at<T: Real, M: Coefficients<T>>(
    coefficients: &M,
    q: &[T; N_JOINTS],
    qd: &[T; N_JOINTS],
    reference: &[T; N_JOINTS],
    servos_on: T::Mask,
    data: &mut Data<T>,
) -> [T; N_JOINTS] {
    let (joint_damping, limit_stiffness, limit_damping) = coefficients.joint_passive();
    let mut tau = [T::ZERO; N_JOINTS];
    for j in 0..N_JOINTS {
        let (kp, kd, lim) = coefficients.servo_gains(Model::joint_kind(j));
        let (q, qd) = (q[j], qd[j]);
        let servo = T::select(
            servos_on,
            (kp * (reference[j] - q) - kd * qd).clamp(-lim, lim),
            T::ZERO,
        );
        data.joint_torque[j] = servo;
        data.joint_power[j] = servo * qd;
        let (lower, upper) = coefficients.joint_limits(j);
        let stop = T::select(
            q.lt(lower),
            (limit_stiffness * (lower - q) - limit_damping * qd).max(T::ZERO),
            T::select(
                q.gt(upper),
                (limit_stiffness * (upper - q) - limit_damping * qd).min(T::ZERO),
                T::ZERO,
            ),
        );
        tau[j] = servo - joint_damping * qd + stop;
    }
    tau
}
