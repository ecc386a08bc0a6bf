//! Spatial (6-D) algebra in Featherstone's convention, on nalgebra 3-vectors and 3×3 matrices.
//!
//! Every 6-vector is stored as an angular part and a linear part, in that order, expressed in
//! the coordinates of one body frame (body coordinates). Motion vectors (twists) are
//! `(ω, v_O)`: angular velocity and the velocity of the frame origin O; force vectors
//! (wrenches) are `(n_O, f)`: moment about O and force. See Featherstone, *Rigid Body Dynamics
//! Algorithms* (2008), ch. 2. The thesis's Newton–Euler model (eq. 3.16) is written in these
//! terms by [`crate::physics::dynamics`].

use nalgebra::{Matrix3, Vector3};

use crate::physics::real::Real;
use crate::physics::transcendental::sin_cos;

/// 3-vector of `f64` or of lanes (m, m/s, rad/s, N, N·m depending on use; each use says which).
pub type Vec3<T = f64> = Vector3<T>;
/// 3×3 matrix of `f64` or of lanes.
pub type Mat3<T = f64> = Matrix3<T>;

/// Skew-symmetric cross-product matrix: `skew(a) * b == a × b`.
#[inline]
pub fn skew<T: Real>(a: &Vec3<T>) -> Mat3<T> {
    let z = T::ZERO;
    Mat3::new(z, -a.z, a.y, a.z, z, -a.x, -a.y, a.x, z)
}

/// A spatial motion vector (twist or spatial acceleration) in body coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion<T: Real = f64> {
    /// Angular part (rad/s, or rad/s² for accelerations).
    pub ang: Vec3<T>,
    /// Linear part: velocity of the frame origin (m/s), or its spatial acceleration (m/s²).
    pub lin: Vec3<T>,
}

/// A spatial force vector (wrench) in body coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force<T: Real = f64> {
    /// Moment about the frame origin (N·m).
    pub ang: Vec3<T>,
    /// Force (N).
    pub lin: Vec3<T>,
}

impl<T: Real> Motion<T> {
    /// The zero twist.
    pub const ZERO: Motion<T> = Motion {
        ang: Vec3::new(T::ZERO, T::ZERO, T::ZERO),
        lin: Vec3::new(T::ZERO, T::ZERO, T::ZERO),
    };

    /// Motion cross product `self ×ₘ m` (Featherstone eq. 2.31).
    #[inline(always)]
    pub fn cross_motion(&self, m: &Motion<T>) -> Motion<T> {
        Motion {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }

    /// Force cross product `self ×* f` (Featherstone eq. 2.32).
    #[inline(always)]
    pub fn cross_force(&self, f: &Force<T>) -> Force<T> {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }

    /// Power pairing `self · f` (W when `self` is a twist and `f` a wrench).
    #[inline(always)]
    pub fn dot(&self, f: &Force<T>) -> T {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }
}

impl<T: Real> std::ops::Add for Motion<T> {
    type Output = Motion<T>;
    #[inline(always)]
    fn add(self, o: Motion<T>) -> Motion<T> {
        Motion {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl<T: Real> std::ops::Add for Force<T> {
    type Output = Force<T>;
    #[inline(always)]
    fn add(self, o: Force<T>) -> Force<T> {
        Force {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl<T: Real> std::ops::Sub for Force<T> {
    type Output = Force<T>;
    #[inline(always)]
    fn sub(self, o: Force<T>) -> Force<T> {
        Force {
            ang: self.ang - o.ang,
            lin: self.lin - o.lin,
        }
    }
}

impl<T: Real> std::ops::AddAssign for Force<T> {
    #[inline(always)]
    fn add_assign(&mut self, o: Force<T>) {
        self.ang += o.ang;
        self.lin += o.lin;
    }
}

impl<T: Real> Force<T> {
    /// The zero wrench.
    pub const ZERO: Force<T> = Force {
        ang: Vec3::new(T::ZERO, T::ZERO, T::ZERO),
        lin: Vec3::new(T::ZERO, T::ZERO, T::ZERO),
    };
}

/// A rigid placement of a child frame in a parent frame: `p_parent = rot * p_child + trans`.
///
/// `rot` is `parent_R_child` and `trans` is the child origin in parent coordinates (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement<T: Real = f64> {
    /// Rotation from child to parent coordinates.
    pub rot: Mat3<T>,
    /// Child frame origin expressed in the parent frame (m).
    pub trans: Vec3<T>,
}

impl<T: Real> Placement<T> {
    /// The identity placement.
    pub fn identity() -> Placement<T> {
        Placement {
            rot: Mat3::identity(),
            trans: Vec3::zeros(),
        }
    }

    /// Composition `self ∘ child`: the placement of a grandchild given its placement `child`
    /// in this placement's child frame.
    #[inline(always)]
    pub fn compose(&self, child: &Placement<T>) -> Placement<T> {
        Placement {
            rot: self.rot * child.rot,
            trans: self.trans + self.rot * child.trans,
        }
    }

    /// Maps a point from child to parent coordinates (m).
    #[inline(always)]
    pub fn point(&self, p: &Vec3<T>) -> Vec3<T> {
        self.rot * p + self.trans
    }

    /// Motion vector from child to parent coordinates.
    #[inline(always)]
    pub fn act_motion(&self, m: &Motion<T>) -> Motion<T> {
        let ang = self.rot * m.ang;
        Motion {
            ang,
            lin: self.rot * m.lin + self.trans.cross(&ang),
        }
    }

    /// Motion vector from parent to child coordinates.
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &Motion<T>) -> Motion<T> {
        Motion {
            ang: self.rot.tr_mul(&m.ang),
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
        }
    }

    /// Force vector from child to parent coordinates.
    #[inline(always)]
    pub fn act_force(&self, f: &Force<T>) -> Force<T> {
        let lin = self.rot * f.lin;
        Force {
            ang: self.rot * f.ang + self.trans.cross(&lin),
            lin,
        }
    }
}

/// A symmetric positive semi-definite 6×6 spatial inertia in block form
/// `[[A, B], [Bᵀ, C]]`, mapping a twist `(ω, v)` to a momentum `(A ω + B v, Bᵀ ω + C v)`.
///
/// Used both for rigid-body inertias and for articulated-body inertias (Featherstone §7.2).
/// Units: A in kg·m², B in kg·m, C in kg.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialInertia<T: Real = f64> {
    /// Angular–angular block (kg·m²), symmetric.
    pub a: Mat3<T>,
    /// Angular–linear block (kg·m).
    pub b: Mat3<T>,
    /// Linear–linear block (kg), symmetric.
    pub c: Mat3<T>,
}

impl SpatialInertia {
    /// Rigid-body inertia of mass `mass` (kg) with centre of mass `com` (m, body frame) and
    /// rotational inertia `inertia_com` about the centre of mass (kg·m², body axes)
    /// (Featherstone eq. 2.63).
    pub fn rigid(mass: f64, com: &Vec3, inertia_com: &Mat3) -> SpatialInertia {
        let cx = skew(com);
        SpatialInertia {
            a: inertia_com - mass * cx * cx,
            b: mass * cx,
            c: mass * Mat3::identity(),
        }
    }
}

impl<T: Real> SpatialInertia<T> {
    /// The zero inertia (a massless body).
    pub fn zero() -> SpatialInertia<T> {
        SpatialInertia {
            a: Mat3::zeros(),
            b: Mat3::zeros(),
            c: Mat3::zeros(),
        }
    }

    /// Momentum `I m` of a twist `m`.
    #[inline(always)]
    pub fn mul_motion(&self, m: &Motion<T>) -> Force<T> {
        Force {
            ang: self.a * m.ang + self.b * m.lin,
            lin: self.b.tr_mul(&m.ang) + self.c * m.lin,
        }
    }

    /// Expresses this inertia, given in a child frame, in the parent frame of `x`:
    /// `X* I X*ᵀ` with `X*` the child-to-parent force transform.
    #[inline(always)]
    pub fn to_parent(&self, x: &Placement<T>) -> SpatialInertia<T> {
        let r = &x.rot;
        let a = r * self.a * r.transpose();
        let b = r * self.b * r.transpose();
        let c = r * self.c * r.transpose();
        let t = skew(&x.trans);
        let tc = t * c;
        let bt = b * t;
        SpatialInertia {
            a: a - bt - bt.transpose() - tc * t,
            b: b + tc,
            c,
        }
    }
}

impl<T: Real> std::ops::AddAssign for SpatialInertia<T> {
    #[inline(always)]
    fn add_assign(&mut self, o: SpatialInertia<T>) {
        self.a += o.a;
        self.b += o.b;
        self.c += o.c;
    }
}

/// A rotation about one coordinate axis (the joint rotations of this robot), applied without
/// forming the 3×3 matrix: only the two coordinates orthogonal to the axis mix. This is the
/// hot path of the articulated-body algorithm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisRotation<T: Real = f64> {
    /// Rotation axis: 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// cos of the angle.
    pub cos: T,
    /// sin of the angle.
    pub sin: T,
}

#[inline(always)]
fn rot_vec<T: Real, const I: usize, const J: usize>(c: T, s: T, v: &Vec3<T>) -> Vec3<T> {
    let mut o = *v;
    o[I] = c * v[I] - s * v[J];
    o[J] = s * v[I] + c * v[J];
    o
}

#[inline(always)]
fn sandwich<T: Real, const I: usize, const J: usize>(c: T, s: T, m: &Mat3<T>) -> Mat3<T> {
    let mut r = *m;
    for col in 0..3 {
        let (a, b) = (m[(I, col)], m[(J, col)]);
        r[(I, col)] = c * a - s * b;
        r[(J, col)] = s * a + c * b;
    }
    let m = r;
    for row in 0..3 {
        let (a, b) = (m[(row, I)], m[(row, J)]);
        r[(row, I)] = c * a - s * b;
        r[(row, J)] = s * a + c * b;
    }
    r
}

#[inline(always)]
fn right_mul<T: Real, const I: usize, const J: usize>(c: T, s: T, m: &Mat3<T>) -> Mat3<T> {
    let mut r = *m;
    for row in 0..3 {
        let (a, b) = (m[(row, I)], m[(row, J)]);
        r[(row, I)] = c * a + s * b;
        r[(row, J)] = c * b - s * a;
    }
    r
}

impl<T: Real> AxisRotation<T> {
    /// Rotation by `angle` (rad) about `axis`.
    #[inline(always)]
    pub fn new(axis: usize, angle: T) -> AxisRotation<T> {
        let (sin, cos) = sin_cos(angle);
        AxisRotation { axis, cos, sin }
    }

    /// `R v`.
    #[inline(always)]
    pub fn apply(&self, v: &Vec3<T>) -> Vec3<T> {
        let (c, s) = (self.cos, self.sin);
        match self.axis {
            0 => rot_vec::<T, 1, 2>(c, s, v),
            1 => rot_vec::<T, 2, 0>(c, s, v),
            _ => rot_vec::<T, 0, 1>(c, s, v),
        }
    }

    /// `Rᵀ v`.
    #[inline(always)]
    pub fn apply_transpose(&self, v: &Vec3<T>) -> Vec3<T> {
        let (c, s) = (self.cos, -self.sin);
        match self.axis {
            0 => rot_vec::<T, 1, 2>(c, s, v),
            1 => rot_vec::<T, 2, 0>(c, s, v),
            _ => rot_vec::<T, 0, 1>(c, s, v),
        }
    }

    /// `R M Rᵀ`.
    #[inline(always)]
    pub fn sandwich(&self, m: &Mat3<T>) -> Mat3<T> {
        let (c, s) = (self.cos, self.sin);
        match self.axis {
            0 => sandwich::<T, 1, 2>(c, s, m),
            1 => sandwich::<T, 2, 0>(c, s, m),
            _ => sandwich::<T, 0, 1>(c, s, m),
        }
    }

    /// `M R` (composing a parent rotation with this joint rotation).
    #[inline(always)]
    pub fn right_multiply(&self, m: &Mat3<T>) -> Mat3<T> {
        let (c, s) = (self.cos, self.sin);
        match self.axis {
            0 => right_mul::<T, 1, 2>(c, s, m),
            1 => right_mul::<T, 2, 0>(c, s, m),
            _ => right_mul::<T, 0, 1>(c, s, m),
        }
    }

    /// The rotation as a matrix.
    pub fn matrix(&self) -> Mat3<T> {
        self.right_multiply(&Mat3::identity())
    }
}

/// Shape of a joint's fixed offset, so the hot loops skip work on zero components.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OffsetKind {
    /// No offset (hip2 sits at the hip1 point).
    Zero,
    /// Offset along z only (knee and ankle, down the link).
    AlongZ,
    /// Any offset (the hips on the trunk).
    General,
}

impl OffsetKind {
    /// Classifies an offset vector.
    pub fn of(t: &Vec3) -> OffsetKind {
        if t.x == 0.0 && t.y == 0.0 {
            if t.z == 0.0 {
                OffsetKind::Zero
            } else {
                OffsetKind::AlongZ
            }
        } else {
            OffsetKind::General
        }
    }
}

/// The placement of a body in its parent across a revolute joint: `p_parent = R p_child + t`
/// with `R` a rotation about one axis and `t` the joint origin in the parent (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointPlacement<T: Real = f64> {
    /// Joint rotation.
    pub rot: AxisRotation<T>,
    /// Joint origin in the parent frame, m.
    pub trans: Vec3<T>,
    /// Shape of `trans`.
    pub kind: OffsetKind,
}

impl<T: Real> Default for JointPlacement<T> {
    fn default() -> Self {
        JointPlacement {
            rot: AxisRotation::new(0, T::ZERO),
            trans: Vec3::zeros(),
            kind: OffsetKind::Zero,
        }
    }
}

impl<T: Real> JointPlacement<T> {
    /// `t × x`.
    #[inline(always)]
    fn t_cross(&self, x: &Vec3<T>) -> Vec3<T> {
        match self.kind {
            OffsetKind::Zero => Vec3::zeros(),
            OffsetKind::AlongZ => {
                let z = self.trans.z;
                Vec3::new(-z * x.y, z * x.x, T::ZERO)
            }
            OffsetKind::General => self.trans.cross(x),
        }
    }

    /// As a general [`Placement`].
    pub fn placement(&self) -> Placement<T> {
        Placement {
            rot: self.rot.matrix(),
            trans: self.trans,
        }
    }

    /// Motion vector from parent to child coordinates.
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &Motion<T>) -> Motion<T> {
        Motion {
            ang: self.rot.apply_transpose(&m.ang),
            lin: self.rot.apply_transpose(&(m.lin - self.t_cross(&m.ang))),
        }
    }

    /// Force vector from child to parent coordinates.
    #[inline(always)]
    pub fn act_force(&self, f: &Force<T>) -> Force<T> {
        let lin = self.rot.apply(&f.lin);
        Force {
            ang: self.rot.apply(&f.ang) + self.t_cross(&lin),
            lin,
        }
    }

    /// Expresses a spatial inertia given in the child frame in the parent frame
    /// (`X* I X*ᵀ`, see [`SpatialInertia::to_parent`]).
    #[inline(always)]
    pub fn inertia_to_parent(&self, i: &SpatialInertia<T>) -> SpatialInertia<T> {
        let a = self.rot.sandwich(&i.a);
        let b = self.rot.sandwich(&i.b);
        let c = self.rot.sandwich(&i.c);
        if self.kind == OffsetKind::Zero {
            return SpatialInertia { a, b, c };
        }
        // T C (columns t × C_k), B T (rows B_r × t = −t × B_r), (T C) T likewise.
        let tc = Mat3::from_columns(&[
            self.t_cross(&c.column(0).into_owned()),
            self.t_cross(&c.column(1).into_owned()),
            self.t_cross(&c.column(2).into_owned()),
        ]);
        let bt = Mat3::from_rows(&[
            (-self.t_cross(&b.row(0).transpose())).transpose(),
            (-self.t_cross(&b.row(1).transpose())).transpose(),
            (-self.t_cross(&b.row(2).transpose())).transpose(),
        ]);
        let tct = Mat3::from_rows(&[
            (-self.t_cross(&tc.row(0).transpose())).transpose(),
            (-self.t_cross(&tc.row(1).transpose())).transpose(),
            (-self.t_cross(&tc.row(2).transpose())).transpose(),
        ]);
        SpatialInertia {
            a: a - bt - bt.transpose() - tct,
            b: b + tc,
            c,
        }
    }
}

/// Rotation matrix about a body axis (0 = x, 1 = y, 2 = z) by `angle` (rad), right-handed.
#[inline]
pub fn axis_rotation(axis: usize, angle: f64) -> Mat3 {
    let (s, c) = sin_cos(angle);
    match axis {
        0 => Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_placement(seed: f64) -> Placement {
        let rot =
            axis_rotation(0, 0.3 + seed) * axis_rotation(1, -0.7 * seed) * axis_rotation(2, 1.1);
        Placement {
            rot,
            trans: Vec3::new(0.2 * seed, -0.4, 0.9),
        }
    }

    #[test]
    fn power_is_frame_invariant() {
        let x = random_placement(0.5);
        let m = Motion {
            ang: Vec3::new(0.1, -2.0, 0.3),
            lin: Vec3::new(1.0, 0.5, -0.25),
        };
        let f = Force {
            ang: Vec3::new(-0.4, 0.2, 3.0),
            lin: Vec3::new(2.0, -1.0, 0.7),
        };
        let mp = x.act_motion(&m);
        let fp = x.act_force(&f);
        assert!((mp.dot(&fp) - m.dot(&f)).abs() < 1e-12);
        let back = x.inv_act_motion(&mp);
        assert!((back.ang - m.ang).norm() < 1e-12 && (back.lin - m.lin).norm() < 1e-12);
    }

    #[test]
    fn joint_placement_matches_general_placement() {
        let i = SpatialInertia::rigid(
            2.0,
            &Vec3::new(0.3, -0.1, 0.05),
            &Mat3::new(0.5, 0.01, -0.02, 0.01, 0.4, 0.03, -0.02, 0.03, 0.3),
        );
        let m = Motion {
            ang: Vec3::new(0.3, 0.1, -0.2),
            lin: Vec3::new(-1.0, 0.4, 0.8),
        };
        let f = Force {
            ang: Vec3::new(-0.4, 0.2, 3.0),
            lin: Vec3::new(2.0, -1.0, 0.7),
        };
        for axis in 0..3 {
            for t in [
                Vec3::zeros(),
                Vec3::new(0.0, 0.0, -0.28),
                Vec3::new(0.6, -0.3, 0.1),
            ] {
                let jp = JointPlacement {
                    rot: AxisRotation::new(axis, 0.7),
                    trans: t,
                    kind: OffsetKind::of(&t),
                };
                let gp = Placement {
                    rot: axis_rotation(axis, 0.7),
                    trans: t,
                };
                assert!((jp.rot.matrix() - gp.rot).amax() < 1e-15);
                let (a, b) = (jp.inertia_to_parent(&i), i.to_parent(&gp));
                assert!((a.a - b.a).amax() < 1e-14 && (a.b - b.b).amax() < 1e-14);
                assert!((a.c - b.c).amax() < 1e-14);
                let (ma, mb) = (jp.inv_act_motion(&m), gp.inv_act_motion(&m));
                assert!((ma.ang - mb.ang).norm() < 1e-14 && (ma.lin - mb.lin).norm() < 1e-14);
                let (fa, fb) = (jp.act_force(&f), gp.act_force(&f));
                assert!((fa.ang - fb.ang).norm() < 1e-14 && (fa.lin - fb.lin).norm() < 1e-14);
                let r = Mat3::new(0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9);
                assert!((jp.rot.right_multiply(&r) - r * gp.rot).amax() < 1e-15);
            }
        }
    }

    #[test]
    fn inertia_transform_preserves_momentum_map() {
        let x = random_placement(-0.8);
        let i = SpatialInertia::rigid(
            3.0,
            &Vec3::new(0.1, -0.05, 0.2),
            &Mat3::from_diagonal(&Vec3::new(0.2, 0.3, 0.4)),
        );
        let m = Motion {
            ang: Vec3::new(0.3, 0.1, -0.2),
            lin: Vec3::new(-1.0, 0.4, 0.8),
        };
        // I_parent (X m) == X* (I m)
        let lhs = i.to_parent(&x).mul_motion(&x.act_motion(&m));
        let rhs = x.act_force(&i.mul_motion(&m));
        assert!((lhs.ang - rhs.ang).norm() < 1e-12);
        assert!((lhs.lin - rhs.lin).norm() < 1e-12);
    }
}
