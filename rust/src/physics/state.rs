//! The mutable simulation state (Pinocchio's `q`, `v` plus contact memory) and the scratch
//! `Data` sized once from the model. A [`State`] is `Copy`: evaluating a population clones
//! states, never models.

use nalgebra::{Quaternion, UnitQuaternion};

use crate::error::{check_finite, Error};
use crate::physics::model::{N_BODIES, N_CONTACTS, N_DOF, N_JOINTS};
use crate::physics::real::Real;
use crate::physics::spatial::{Force, JointPlacement, Motion, Placement, SpatialInertia, Vec3};
use crate::physics::transcendental::atan2;

/// Contact memory of eq. 3.19: for each contact point, whether it touched the ground at the
/// previous step and the ground point (x̂, ŷ) latched at its last touchdown (world, m).
/// `T` = `f64` for one environment, [`crate::physics::real::Lanes`] for a lock-step batch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactMemory<T: Real = f64> {
    /// Whether each point was in contact (z ≤ 0, or z ≤ h(x, y) on a height field) after the
    /// previous step.
    pub active: [T::Mask; N_CONTACTS],
    /// Touchdown point (x̂, ŷ) of each point, world frame, m; meaningful while `active`.
    pub anchor: [[T; 2]; N_CONTACTS],
    /// Ground height ẑ = h(x̂, ŷ) under each anchor, m (0 on the plane): the anchor is
    /// latched on the surface. A cache of the terrain at `anchor`, recomputed when a state is
    /// set from outside ([`crate::physics::contact::latch_anchor_heights`]).
    pub anchor_height: [T; N_CONTACTS],
}

impl<T: Real> Default for ContactMemory<T> {
    fn default() -> Self {
        ContactMemory {
            active: [T::mask_splat(false); N_CONTACTS],
            anchor: [[T::ZERO; 2]; N_CONTACTS],
            anchor_height: [T::ZERO; N_CONTACTS],
        }
    }
}

/// The robot's full dynamic state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// Base (trunk centre) position in the world frame, m.
    pub base_position: Vec3,
    /// Base orientation, `world_R_base` as a unit quaternion.
    pub base_orientation: UnitQuaternion<f64>,
    /// Base linear velocity (of the trunk centre) in the base frame, m/s.
    pub base_linear_velocity: Vec3,
    /// Base angular velocity in the base frame, rad/s.
    pub base_angular_velocity: Vec3,
    /// Joint angles in simulator order, rad.
    pub joint_positions: [f64; N_JOINTS],
    /// Joint rates, rad/s.
    pub joint_velocities: [f64; N_JOINTS],
    /// Ground-contact memory (eq. 3.19).
    pub contact: ContactMemory,
    /// Simulated time, s.
    pub time: f64,
}

impl Default for State {
    fn default() -> Self {
        State {
            base_position: Vec3::zeros(),
            base_orientation: UnitQuaternion::identity(),
            base_linear_velocity: Vec3::zeros(),
            base_angular_velocity: Vec3::zeros(),
            joint_positions: [0.0; N_JOINTS],
            joint_velocities: [0.0; N_JOINTS],
            contact: ContactMemory::default(),
            time: 0.0,
        }
    }
}

impl State {
    /// Builds a state from generalized coordinates `q` = [base position in world (3), base
    /// orientation quaternion (x, y, z, w), 16 joint angles] and velocities `v` = [base linear
    /// velocity in the base frame (3), base angular velocity in the base frame (3), 16 joint
    /// rates]. The quaternion is normalised; one with norm below 1e-6 is refused.
    pub fn from_qv(q: &[f64], v: &[f64]) -> Result<State, Error> {
        if q.len() != N_DOF + 1 {
            return Err(Error::invalid(
                "q",
                format!("an array of length {}", q.len()),
                "length 23",
            ));
        }
        if v.len() != N_DOF {
            return Err(Error::invalid(
                "v",
                format!("an array of length {}", v.len()),
                "length 22",
            ));
        }
        check_finite("q", q)?;
        check_finite("v", v)?;
        let quat = Quaternion::new(q[6], q[3], q[4], q[5]);
        let norm = quat.norm();
        if norm < 1e-6 {
            return Err(Error::invalid(
                "q[3:7] (base quaternion)",
                format!("a quaternion of norm {norm:e}"),
                "a quaternion of norm >= 1e-6 (it is normalised)",
            ));
        }
        let mut s = State {
            base_position: Vec3::new(q[0], q[1], q[2]),
            base_orientation: UnitQuaternion::from_quaternion(quat),
            base_linear_velocity: Vec3::new(v[0], v[1], v[2]),
            base_angular_velocity: Vec3::new(v[3], v[4], v[5]),
            ..State::default()
        };
        s.joint_positions.copy_from_slice(&q[7..]);
        s.joint_velocities.copy_from_slice(&v[6..]);
        Ok(s)
    }

    /// Generalized coordinates in the layout of [`State::from_qv`].
    pub fn q(&self) -> [f64; N_DOF + 1] {
        let mut q = [0.0; N_DOF + 1];
        q[..3].copy_from_slice(self.base_position.as_slice());
        let c = self.base_orientation.coords;
        q[3..7].copy_from_slice(&[c.x, c.y, c.z, c.w]);
        q[7..].copy_from_slice(&self.joint_positions);
        q
    }

    /// Generalized velocities in the layout of [`State::from_qv`].
    pub fn v(&self) -> [f64; N_DOF] {
        let mut v = [0.0; N_DOF];
        v[..3].copy_from_slice(self.base_linear_velocity.as_slice());
        v[3..6].copy_from_slice(self.base_angular_velocity.as_slice());
        v[6..].copy_from_slice(&self.joint_velocities);
        v
    }

    /// Whether every number in the state is finite.
    pub fn is_finite(&self) -> bool {
        self.q()
            .iter()
            .chain(self.v().iter())
            .all(|x| x.is_finite())
    }

    /// The base twist in body coordinates, `(ω, v)`.
    #[inline]
    pub fn base_twist(&self) -> Motion {
        Motion {
            ang: self.base_angular_velocity,
            lin: self.base_linear_velocity,
        }
    }

    /// Roll, pitch and yaw (rad) of the trunk: the Z-Y-X Euler angles of `world_R_base`,
    /// `R = Rz(yaw) Ry(pitch) Rx(roll)` (α, β, γ of §5.4.1): roll and yaw in [−π, π], pitch
    /// in [−π/2, π/2], each through [`atan2`] of the matrix entries (pitch as
    /// `atan2(−R₂₀, √(R₂₁² + R₂₂²))`). At `|R₂₀| ≥ 1` (pitch ±90°, where roll and yaw are
    /// one angle) yaw is 0 and roll takes the whole angle, as in nalgebra's `euler_angles`.
    pub fn roll_pitch_yaw(&self) -> [f64; 3] {
        let r = self.base_orientation.to_rotation_matrix();
        let m = r.matrix();
        let sin_pitch = -m[(2, 0)];
        if sin_pitch.abs() < 1.0 {
            let cos_pitch = (m[(2, 1)] * m[(2, 1)] + m[(2, 2)] * m[(2, 2)]).sqrt();
            [
                atan2(m[(2, 1)], m[(2, 2)]),
                atan2(sin_pitch, cos_pitch),
                atan2(m[(1, 0)], m[(0, 0)]),
            ]
        } else if sin_pitch >= 1.0 {
            [
                atan2(m[(0, 1)], m[(0, 2)]),
                std::f64::consts::FRAC_PI_2,
                0.0,
            ]
        } else {
            [
                -atan2(-m[(0, 1)], -m[(0, 2)]),
                -std::f64::consts::FRAC_PI_2,
                0.0,
            ]
        }
    }
}

/// Scratch and per-step outputs of the dynamics (Pinocchio's `Data`), sized once for the fixed
/// topology. Every field is in the frame its doc names. `T` = `f64` for one environment,
/// [`crate::physics::real::Lanes`] for a lock-step batch (one environment per lane).
#[derive(Clone, Debug)]
pub struct Data<T: Real = f64> {
    /// Placement of each body in its parent, `parent_from_child` (index = body; entry 0 unused).
    pub joint_placement: [JointPlacement<T>; N_BODIES],
    /// Placement of each body in the world, `world_from_body`.
    pub world_placement: [Placement<T>; N_BODIES],
    /// Twist of each body in its own coordinates.
    pub velocity: [Motion<T>; N_BODIES],
    /// Velocity-product acceleration `c_i = v_i × S q̇` of each body, body coordinates.
    pub bias_acceleration: [Motion<T>; N_BODIES],
    /// Scratch of the backward pass: the articulated-body inertia being gathered at each tree
    /// depth (index = depth, body coordinates); after the step, index 0 holds the trunk's.
    pub articulated_inertia: [SpatialInertia<T>; N_BODIES],
    /// Articulated bias force of each body, body coordinates.
    pub bias_force: [Force<T>; N_BODIES],
    /// `U = I^A S` of each body's parent joint.
    pub u_column: [Force<T>; N_BODIES],
    /// `D = Sᵀ I^A S` of each body's parent joint.
    pub d: [T; N_BODIES],
    /// `u = τ − Sᵀ p^A` of each body's parent joint.
    pub u: [T; N_BODIES],
    /// Spatial acceleration of each body, body coordinates, excluding gravity.
    pub acceleration: [Motion<T>; N_BODIES],
    /// External wrench on each body (contacts, walking aid), body coordinates.
    pub external_force: [Force<T>; N_BODIES],
    /// Contact memory after the step being computed (committed to the state on success).
    pub contact_next: ContactMemory<T>,
    /// Ground reaction force on each contact point, world frame, N (zero when not touching).
    pub contact_force: [Vec3<T>; N_CONTACTS],
    /// Position of each contact point, world frame, m.
    pub contact_position: [Vec3<T>; N_CONTACTS],
    /// Actuator (servo) torque of each joint, N·m, after clipping.
    pub joint_torque: [T; N_JOINTS],
    /// Actuator mechanical power `τ q̇` of each joint, W.
    pub joint_power: [T; N_JOINTS],
    /// Walking-aid torques `(u_roll, u_pitch, u_yaw)` of eq. 5.3, N·m (zero when off).
    pub aid_torque: [T; 3],
    /// Base acceleration: time derivative of the base twist in body coordinates, including
    /// gravity.
    pub base_acceleration: Motion<T>,
    /// Joint accelerations, rad/s².
    pub joint_acceleration: [T; N_JOINTS],
}

impl<T: Real> Default for Data<T> {
    fn default() -> Self {
        Data {
            joint_placement: [JointPlacement::default(); N_BODIES],
            world_placement: [Placement::identity(); N_BODIES],
            velocity: [Motion::ZERO; N_BODIES],
            bias_acceleration: [Motion::ZERO; N_BODIES],
            articulated_inertia: [SpatialInertia::zero(); N_BODIES],
            bias_force: [Force::ZERO; N_BODIES],
            u_column: [Force::ZERO; N_BODIES],
            d: [T::ZERO; N_BODIES],
            u: [T::ZERO; N_BODIES],
            acceleration: [Motion::ZERO; N_BODIES],
            external_force: [Force::ZERO; N_BODIES],
            contact_next: ContactMemory::default(),
            contact_force: [Vec3::zeros(); N_CONTACTS],
            contact_position: [Vec3::zeros(); N_CONTACTS],
            joint_torque: [T::ZERO; N_JOINTS],
            joint_power: [T::ZERO; N_JOINTS],
            aid_torque: [T::ZERO; 3],
            base_acceleration: Motion::ZERO,
            joint_acceleration: [T::ZERO; N_JOINTS],
        }
    }
}
