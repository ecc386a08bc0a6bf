//! Spatial (6-D) algebra in Featherstone's convention, on nalgebra 3-vectors and 3×3 matrices.
//!
//! Every 6-vector is stored as an angular part and a linear part, in that order, expressed in
//! the coordinates of one body frame (body coordinates). Motion vectors (twists) are
//! `(ω, v_O)`: angular velocity and the velocity of the frame origin O; force vectors
//! (wrenches) are `(n_O, f)`: moment about O and force. See Featherstone, *Rigid Body Dynamics
//! Algorithms* (2008), ch. 2. The thesis's Newton–Euler model (eq. 3.16) is written in these
//! terms by [`crate::dynamics`].

use nalgebra::{Matrix3, Vector3};

/// 3-vector of `f64` (m, m/s, rad/s, N, N·m depending on use; each use says which).
pub type Vec3 = Vector3<f64>;
/// 3×3 matrix of `f64`.
pub type Mat3 = Matrix3<f64>;

/// Skew-symmetric cross-product matrix: `skew(a) * b == a × b`.
#[inline]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// A spatial motion vector (twist or spatial acceleration) in body coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Angular part (rad/s, or rad/s² for accelerations).
    pub ang: Vec3,
    /// Linear part: velocity of the frame origin (m/s), or its spatial acceleration (m/s²).
    pub lin: Vec3,
}

/// A spatial force vector (wrench) in body coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Moment about the frame origin (N·m).
    pub ang: Vec3,
    /// Force (N).
    pub lin: Vec3,
}

impl Motion {
    /// The zero twist.
    pub const ZERO: Motion = Motion {
        ang: Vec3::new(0.0, 0.0, 0.0),
        lin: Vec3::new(0.0, 0.0, 0.0),
    };

    /// Motion cross product `self ×ₘ m` (Featherstone eq. 2.31).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }

    /// Force cross product `self ×* f` (Featherstone eq. 2.32).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }

    /// Power pairing `self · f` (W when `self` is a twist and `f` a wrench).
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl std::ops::Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force {
            ang: self.ang - o.ang,
            lin: self.lin - o.lin,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.ang += o.ang;
        self.lin += o.lin;
    }
}

impl Force {
    /// The zero wrench.
    pub const ZERO: Force = Force {
        ang: Vec3::new(0.0, 0.0, 0.0),
        lin: Vec3::new(0.0, 0.0, 0.0),
    };
}

/// A rigid placement of a child frame in a parent frame: `p_parent = rot * p_child + trans`.
///
/// `rot` is `parent_R_child` and `trans` is the child origin in parent coordinates (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Rotation from child to parent coordinates.
    pub rot: Mat3,
    /// Child frame origin expressed in the parent frame (m).
    pub trans: Vec3,
}

impl Placement {
    /// The identity placement.
    pub fn identity() -> Placement {
        Placement {
            rot: Mat3::identity(),
            trans: Vec3::zeros(),
        }
    }

    /// Composition `self ∘ child`: the placement of a grandchild given its placement `child`
    /// in this placement's child frame.
    #[inline]
    pub fn compose(&self, child: &Placement) -> Placement {
        Placement {
            rot: self.rot * child.rot,
            trans: self.trans + self.rot * child.trans,
        }
    }

    /// Maps a point from child to parent coordinates (m).
    #[inline]
    pub fn point(&self, p: &Vec3) -> Vec3 {
        self.rot * p + self.trans
    }

    /// Motion vector from child to parent coordinates.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot * m.ang;
        Motion {
            ang,
            lin: self.rot * m.lin + self.trans.cross(&ang),
        }
    }

    /// Motion vector from parent to child coordinates.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.rot.tr_mul(&m.ang),
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
        }
    }

    /// Force vector from child to parent coordinates.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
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
pub struct SpatialInertia {
    /// Angular–angular block (kg·m²), symmetric.
    pub a: Mat3,
    /// Angular–linear block (kg·m).
    pub b: Mat3,
    /// Linear–linear block (kg), symmetric.
    pub c: Mat3,
}

impl SpatialInertia {
    /// The zero inertia (a massless body).
    pub fn zero() -> SpatialInertia {
        SpatialInertia {
            a: Mat3::zeros(),
            b: Mat3::zeros(),
            c: Mat3::zeros(),
        }
    }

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

    /// Momentum `I m` of a twist `m`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            ang: self.a * m.ang + self.b * m.lin,
            lin: self.b.tr_mul(&m.ang) + self.c * m.lin,
        }
    }

    /// Expresses this inertia, given in a child frame, in the parent frame of `x`:
    /// `X* I X*ᵀ` with `X*` the child-to-parent force transform.
    #[inline]
    pub fn to_parent(&self, x: &Placement) -> SpatialInertia {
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

impl std::ops::AddAssign for SpatialInertia {
    #[inline]
    fn add_assign(&mut self, o: SpatialInertia) {
        self.a += o.a;
        self.b += o.b;
        self.c += o.c;
    }
}

/// Rotation matrix about a body axis (0 = x, 1 = y, 2 = z) by `angle` (rad), right-handed.
#[inline]
pub fn axis_rotation(axis: usize, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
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
