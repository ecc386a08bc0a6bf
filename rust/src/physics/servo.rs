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
    let passive = coefficients.joint_passive();
    let mut tau = [T::ZERO; N_JOINTS];
    for j in 0..N_JOINTS {
        let joint = joint_torque(
            coefficients.servo_gains(Model::joint_kind(j)),
            passive,
            coefficients.joint_limits(j),
            q[j],
            qd[j],
            reference[j],
            servos_on,
        );
        data.joint_torque[j] = joint.servo;
        data.joint_power[j] = joint.power;
        tau[j] = joint.total;
    }
    tau
}

/// One joint's torques ([`joint_torque`]), N·m, and the servo's power, W.
#[derive(Clone, Copy, Debug)]
pub struct JointTorque<T: Real> {
    /// The servo's torque after clipping (zero with the servos off).
    pub servo: T,
    /// Its mechanical power `τ_s q̇`.
    pub power: T,
    /// The torque on the joint: servo, passive friction and limit stop.
    pub total: T,
}

/// The torques of one joint (as [`joint_torques`] documents) from its servo gains
/// `(K_p, K_d, τ_max)`, the passive coefficients `(joint damping, limit stiffness, limit
/// damping)`, its limits `(lower, upper)` (rad), its angle `q`, rate `qd` and reference (rad,
/// rad/s). The one code of every layout.
#[inline(always)]
pub fn joint_torque<T: Real>(
    (kp, kd, lim): (T, T, T),
    (joint_damping, limit_stiffness, limit_damping): (T, T, T),
    (lower, upper): (T, T),
    q: T,
    qd: T,
    reference: T,
    servos_on: T::Mask,
) -> JointTorque<T> {
    let servo = T::select(
        servos_on,
        (kp * (reference - q) - kd * qd).clamp(-lim, lim),
        T::ZERO,
    );
    let stop = T::select(
        q.lt(lower),
        (limit_stiffness * (lower - q) - limit_damping * qd).max(T::ZERO),
        T::select(
            q.gt(upper),
            (limit_stiffness * (upper - q) - limit_damping * qd).min(T::ZERO),
            T::ZERO,
        ),
    );
    JointTorque {
        servo,
        power: servo * qd,
        total: servo - joint_damping * qd + stop,
    }
}
