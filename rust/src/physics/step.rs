//! One physics step: contacts (eqs. 3.17–3.19), pushes, walking aid (eq. 5.3), servos, articulated-body
//! dynamics (eq. 3.16) and semi-implicit Euler integration.

use nalgebra::{Quaternion, UnitQuaternion};

use crate::error::Error;
use crate::physics::aid::apply_aid_to;
use crate::physics::contact::apply_contacts_at;
use crate::physics::dynamics::{aba_at, forward_kinematics_at, Configuration};
use crate::physics::model::{Model, N_JOINTS};
use crate::physics::servo::joint_torques_at;
use crate::physics::spatial::{Force, Mat3, Vec3};
use crate::physics::state::{Data, State};
use crate::physics::transcendental::rotation_exp;

/// What drives the robot during a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controls {
    /// Servo reference angle of each joint, rad (simulator joint order).
    pub joint_reference: [f64; N_JOINTS],
    /// Whether the PD servos act (off: joints are passive apart from friction and stops).
    pub servos: bool,
    /// Whether the virtual walking aid of §5.4.1 acts on the trunk.
    pub aid: bool,
    /// External push on the trunk at its centre of mass (the base origin), world frame, N:
    /// a perturbation, not part of the thesis model (zero by default, and then not applied).
    pub push_force: Vec3,
    /// The state's trunk roll, pitch and yaw (rad, [`State::roll_pitch_yaw`]) if the caller
    /// already has them (e.g. from the previous step's fall test), which the aid then uses
    /// instead of recomputing them; `None` (the default) computes them.
    pub trunk_angles: Option<[f64; 3]>,
}

impl Controls {
    /// Servos holding `reference`, aid as given.
    pub fn holding(reference: [f64; N_JOINTS], aid: bool) -> Controls {
        Controls {
            joint_reference: reference,
            servos: true,
            aid,
            push_force: Vec3::zeros(),
            trunk_angles: None,
        }
    }
}

/// Base or joint speed (m/s or rad/s) beyond which a step counts as diverged: a thousand times
/// anything the robot can do, far below where energies or forces overflow.
pub const MAX_SPEED: f64 = 1e3;
/// Distance from the world origin (m) beyond which a step counts as diverged.
pub const MAX_DISTANCE: f64 = 1e6;

/// Refuses a state the integrator would report as diverged before stepping it: a base or
/// joint speed component of at least [`MAX_SPEED`] (m/s, rad/s), or a base position component
/// of at least [`MAX_DISTANCE`] (m) in magnitude (NaN fails both). Within these bounds every
/// energy of the state is finite (kinetic energy of a 100 kg robot at 1e3 m/s is ~1e8 J), so
/// the `Simulator` checks them on every state it is given.
///
/// # Errors
/// [`Error::InvalidParameter`] naming the component (`v[i]` or `q[i]`), its value and the bound.
pub fn check_state_bounds(state: &State) -> Result<(), Error> {
    let v = state.v();
    if let Some(i) = v.iter().position(|x| x.is_nan() || x.abs() >= MAX_SPEED) {
        return Err(Error::invalid(
            &format!("v[{i}]"),
            v[i],
            &format!("|v[{i}]| < {MAX_SPEED:e} (m/s or rad/s; faster counts as diverged)"),
        ));
    }
    let q = state.q();
    if let Some(i) = (0..3).find(|&i| q[i].is_nan() || q[i].abs() >= MAX_DISTANCE) {
        return Err(Error::invalid(
            &format!("q[{i}]"),
            q[i],
            &format!("|q[{i}]| < {MAX_DISTANCE:e} m (farther counts as diverged)"),
        ));
    }
    Ok(())
}

/// Advances `state` by one time step `model.dt()`.
///
/// Semi-implicit (symplectic) Euler: `v ← v + dt a(q, v)`, then `q ← q ⊕ dt v` with the new
/// velocity; the base orientation is advanced by the exact rotation `exp(dt ω_B)` in the base
/// frame and renormalised, and the base position by `dt R_B v_B`.
///
/// On a non-finite acceleration, or a result that is non-finite or beyond [`MAX_SPEED`] /
/// [`MAX_DISTANCE`], the state is left unchanged and [`Error::Diverged`] is returned. On success `data` holds the contact forces, joint torques
/// and powers and aid torques that acted during the step.
pub fn step(
    model: &Model,
    state: &mut State,
    data: &mut Data,
    controls: &Controls,
) -> Result<(), Error> {
    let config = Configuration::of(state);
    forward_kinematics_at(model, &config, data);
    apply_contacts_at(model, &state.contact, data);
    let rot = data.world_placement[0].rot;
    apply_trunk_controls(
        model,
        state,
        controls,
        &rot,
        &mut data.external_force[0],
        &mut data.aid_torque,
    );
    let tau = joint_torques_at(
        model,
        &config.q,
        &config.qd,
        &controls.joint_reference,
        controls.servos,
        data,
    );
    if !aba_at(model, data, &tau) {
        return Err(Error::Diverged { time: state.time });
    }
    integrate(model, state, data)
}

/// Adds the push (`controls.push_force`, world, at the trunk's centre of mass) and, if on,
/// the walking aid (eq. 5.3) to the trunk's external wrench `trunk` (base coordinates;
/// `world_r_base` is the base orientation), and records the aid torques in `aid_torque`
/// (zero when off).
pub fn apply_trunk_controls(
    model: &Model,
    state: &State,
    controls: &Controls,
    world_r_base: &Mat3,
    trunk: &mut Force,
    aid_torque: &mut [f64; 3],
) {
    if controls.push_force != Vec3::zeros() {
        // At the trunk's centre of mass, so no moment; body coordinates like every wrench.
        trunk.lin += world_r_base.tr_mul(&controls.push_force);
    }
    if controls.aid {
        apply_aid_to(model, state, controls.trunk_angles, trunk, aid_torque);
    } else {
        *aid_torque = [0.0; 3];
    }
}

/// The integration half of [`step`]: from the accelerations in `data` (after the dynamics),
/// semi-implicit Euler as documented there, committing `data.contact_next`. On a non-finite
/// or out-of-bound result the state is left unchanged and [`Error::Diverged`] returned.
pub fn integrate(model: &Model, state: &mut State, data: &Data) -> Result<(), Error> {
    let dt = model.dt();
    let acc = &data.base_acceleration;
    let lin = state.base_linear_velocity + dt * acc.lin;
    let ang = state.base_angular_velocity + dt * acc.ang;
    let mut qd = state.joint_velocities;
    let mut q = state.joint_positions;
    for j in 0..N_JOINTS {
        qd[j] += dt * data.joint_acceleration[j];
        q[j] += dt * qd[j];
    }
    let position = state.base_position + dt * (state.base_orientation * lin);
    let half = 0.5 * dt * ang;
    let (w, [i, j, k]) = rotation_exp([half.x, half.y, half.z]);
    let orientation = UnitQuaternion::new_normalize(
        state.base_orientation.into_inner() * Quaternion::new(w, i, j, k),
    );
    let finite = lin
        .iter()
        .chain(ang.iter())
        .chain(position.iter())
        .all(|x| x.is_finite())
        && orientation.coords.iter().all(|x| x.is_finite())
        && q.iter().chain(qd.iter()).all(|x| x.is_finite());
    let bounded = lin.amax() < MAX_SPEED
        && ang.amax() < MAX_SPEED
        && position.amax() < MAX_DISTANCE
        && qd.iter().all(|x| x.abs() < MAX_SPEED);
    if !(finite && bounded) {
        return Err(Error::Diverged { time: state.time });
    }
    state.base_linear_velocity = lin;
    state.base_angular_velocity = ang;
    state.joint_velocities = qd;
    state.joint_positions = q;
    state.base_position = position;
    state.base_orientation = orientation;
    state.contact = data.contact_next;
    state.time += dt;
    Ok(())
}
