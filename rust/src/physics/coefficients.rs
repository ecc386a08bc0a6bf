//! What the generic step reads of a model: its structure (tree, contact bodies, terrain, from
//! the [`Model`] itself) and its numbers at the step's scalar type — `f64` for one model,
//! [`crate::physics::real::Lanes`] of `W` models for a lock-step batch
//! ([`crate::physics::lanes::LaneModel`]), whose models may differ in every number
//! (randomised mass, friction, gains, stiffness) but not in structure.

use crate::physics::model::{Model, N_JOINTS};
use crate::physics::real::Real;
use crate::physics::spatial::{SpatialInertia, Vec3};

/// The penalty-contact coefficients of eqs. 3.17–3.19 ([`crate::physics::model::ContactParams`]).
#[derive(Clone, Copy, Debug)]
pub struct ContactCoefficients<T: Real> {
    /// Normal stiffness K_z, N/m.
    pub stiffness: T,
    /// Normal damping B_z, N·s/m.
    pub damping: T,
    /// Friction coefficient B_xy of eq. 3.19 (dimensionless).
    pub friction: T,
    /// Regulariser ε of eq. 3.19, m/s.
    pub friction_epsilon: T,
    /// Anti-slip anchor stiffness K_xy, N/m.
    pub slip_stiffness: T,
}

/// A model's numbers at scalar type `T`, and its structure.
pub trait Coefficients<T: Real> {
    /// Whether the step writes the outputs only a caller of the scalar step reads: every
    /// contact point's position, and the force and next memory of the points nowhere in
    /// contact (zero, and the previous memory). A lock-step batch unpacks only the points in
    /// contact ([`crate::physics::lanes::step_lanes`]) and skips them.
    const ALL_CONTACT_OUTPUTS: bool = true;
    /// The structure (tree, axes, offset kinds, contact bodies, terrain, flags): the same for
    /// every lane.
    fn structure(&self) -> &Model;
    /// Origin of joint `j` in its parent body, m.
    fn joint_origin(&self, j: usize) -> Vec3<T>;
    /// Spatial inertia of body `i` in its own frame.
    fn inertia(&self, i: usize) -> &SpatialInertia<T>;
    /// Gravitational acceleration magnitude, m/s² (acting along world −z).
    fn gravity(&self) -> T;
    /// Position of contact point `i` in its body frame, m.
    fn contact_point(&self, i: usize) -> Vec3<T>;
    /// Contact coefficients.
    fn contact(&self) -> ContactCoefficients<T>;
    /// Servo gains `(K_p, K_d, τ_max)` of joint kind `kind` (N·m/rad, N·m·s/rad, N·m).
    fn servo_gains(&self, kind: usize) -> (T, T, T);
    /// `(joint damping, limit stiffness, limit damping)` (N·m·s/rad, N·m/rad, N·m·s/rad).
    fn joint_passive(&self) -> (T, T, T);
    /// `(lower, upper)` limit of joint `j`, rad.
    fn joint_limits(&self, j: usize) -> (T, T);
}

impl Coefficients<f64> for Model {
    #[inline(always)]
    fn structure(&self) -> &Model {
        self
    }
    #[inline(always)]
    fn joint_origin(&self, j: usize) -> Vec3 {
        self.joint_origin[j]
    }
    #[inline(always)]
    fn inertia(&self, i: usize) -> &SpatialInertia {
        &self.inertia[i]
    }
    #[inline(always)]
    fn gravity(&self) -> f64 {
        self.params.integrator.gravity
    }
    #[inline(always)]
    fn contact_point(&self, i: usize) -> Vec3 {
        self.contact_point[i]
    }
    #[inline(always)]
    fn contact(&self) -> ContactCoefficients<f64> {
        let c = &self.params.contact;
        ContactCoefficients {
            stiffness: c.stiffness,
            damping: c.damping,
            friction: c.friction,
            friction_epsilon: c.friction_epsilon,
            slip_stiffness: c.slip_stiffness,
        }
    }
    #[inline(always)]
    fn servo_gains(&self, kind: usize) -> (f64, f64, f64) {
        let s = &self.params.servo;
        (s.kp[kind], s.kd[kind], s.torque_limit[kind])
    }
    #[inline(always)]
    fn joint_passive(&self) -> (f64, f64, f64) {
        let s = &self.params.servo;
        (s.joint_damping, s.limit_stiffness, s.limit_damping)
    }
    #[inline(always)]
    fn joint_limits(&self, j: usize) -> (f64, f64) {
        debug_assert!(j < N_JOINTS);
        (self.joint_lower[j], self.joint_upper[j])
    }
}
