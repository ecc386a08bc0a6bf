//! Batched physics in SIMD lanes: `W` environments stepped in lock-step, one per lane.
//!
//! The step is the scalar [`crate::physics::step::step`]'s own generic code
//! ([`forward_kinematics_at`](crate::physics::dynamics::forward_kinematics_at),
//! [`apply_contacts_at`](crate::physics::contact::apply_contacts_at),
//! [`joint_torques_at`](crate::physics::servo::joint_torques_at),
//! [`aba_at`](crate::physics::dynamics::aba_at)) run at [`Lanes<W>`] (structure of arrays).
//! What stays per lane in scalar code: the state's quaternion to matrix, the push and the
//! walking aid (eq. 5.3, Euler angles through `atan2`), and the integration (quaternion
//! exponential). So every lane's result is bit-identical to [`crate::physics::step::step`] on
//! that lane's model, state and controls alone (`rust/tests/lanes.rs`).
//!
//! The lanes' models may differ in every number (randomised trunk mass, friction, servo gains,
//! contact stiffness: [`LaneModel::set_lane`]) but must share the structure: the tree, the
//! contact bodies, the terrain and the friction-cone flag.
//!
//! [`step_lanes`] runs the same code compiled three times with different target features
//! (the build's baseline, AVX2, AVX-512F), all giving the same bits; which one, and the lane
//! count (4, or 8 for AVX-512), is chosen at run time ([`backend`]: the environment variable
//! `QUADGAIT_SIMD=auto|off|baseline|avx2|avx512`, default `auto` = AVX2 where the CPU has it,
//! else the baseline; `off` is the scalar path, one environment at a time). With
//! `QUADGAIT_LAYOUT=legs` batches step each environment alone, its legs in lanes
//! ([`crate::physics::legs`]).

mod dispatch;
mod step;

pub use dispatch::{backend, layout_choice, simd_backend, Backend, Isa, LayoutChoice};
pub use step::{step_lanes, Lane, LaneScratch};

use crate::error::Error;
use crate::physics::coefficients::{Coefficients, ContactCoefficients};
use crate::physics::model::{Model, N_BODIES, N_CONTACTS, N_JOINTS};
use crate::physics::real::{Lanes, Real};
use crate::physics::spatial::{Mat3, SpatialInertia, Vec3};
use crate::physics::terrain::Terrain;

/// `W` models' numbers in lanes, and their shared structure.
#[derive(Clone, Debug)]
pub struct LaneModel<const W: usize> {
    structure: Model,
    joint_origin: [Vec3<Lanes<W>>; N_JOINTS],
    inertia: [SpatialInertia<Lanes<W>>; N_BODIES],
    gravity: Lanes<W>,
    contact_point: [Vec3<Lanes<W>>; N_CONTACTS],
    contact: ContactCoefficients<Lanes<W>>,
    servo: [(Lanes<W>, Lanes<W>, Lanes<W>); 4],
    passive: (Lanes<W>, Lanes<W>, Lanes<W>),
    limits: [(Lanes<W>, Lanes<W>); N_JOINTS],
}

/// Whether `a` and `b` can share lanes: same tree, contact bodies, terrain and cone flag.
pub fn same_structure(a: &Model, b: &Model) -> bool {
    let terrain = match (&a.terrain, &b.terrain) {
        (Terrain::Plane, Terrain::Plane) => true,
        (Terrain::Field(x), Terrain::Field(y)) => std::sync::Arc::ptr_eq(x, y),
        _ => false,
    };
    terrain
        && a.parent == b.parent
        && a.joint_axis == b.joint_axis
        && a.joint_offset_kind == b.joint_offset_kind
        && a.contact_body == b.contact_body
        && a.contact_enabled == b.contact_enabled
        && a.params.contact.friction_cone == b.params.contact.friction_cone
}

#[inline]
fn set3<const W: usize>(v: &mut Vec3<Lanes<W>>, l: usize, x: &Vec3) {
    for k in 0..3 {
        v[k].0[l] = x[k];
    }
}

#[inline]
fn set33<const W: usize>(m: &mut Mat3<Lanes<W>>, l: usize, x: &Mat3) {
    for k in 0..9 {
        m[k].0[l] = x[k];
    }
}

impl<const W: usize> LaneModel<W> {
    /// Every lane holding `model`.
    pub fn new(model: &Model) -> LaneModel<W> {
        let z = Lanes::<W>::ZERO;
        let mut m = LaneModel {
            structure: model.clone(),
            joint_origin: [Vec3::zeros(); N_JOINTS],
            inertia: [SpatialInertia::zero(); N_BODIES],
            gravity: z,
            contact_point: [Vec3::zeros(); N_CONTACTS],
            contact: ContactCoefficients {
                stiffness: z,
                damping: z,
                friction: z,
                friction_epsilon: z,
                slip_stiffness: z,
            },
            servo: [(z, z, z); 4],
            passive: (z, z, z),
            limits: [(z, z); N_JOINTS],
        };
        for l in 0..W {
            m.write_lane(l, model);
        }
        m
    }

    /// Puts `model` in lane `l`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if its structure differs from the lanes'
    /// ([`same_structure`]).
    pub fn set_lane(&mut self, l: usize, model: &Model) -> Result<(), Error> {
        if !same_structure(&self.structure, model) {
            return Err(Error::invalid(
                "model",
                "a different tree, terrain or friction-cone flag",
                "the structure of the batch's other lanes",
            ));
        }
        self.write_lane(l, model);
        Ok(())
    }

    fn write_lane(&mut self, l: usize, model: &Model) {
        for j in 0..N_JOINTS {
            set3(&mut self.joint_origin[j], l, &model.joint_origin[j]);
            self.limits[j].0 .0[l] = model.joint_lower[j];
            self.limits[j].1 .0[l] = model.joint_upper[j];
        }
        for i in 0..N_BODIES {
            let (dst, src) = (&mut self.inertia[i], &model.inertia[i]);
            set33(&mut dst.a, l, &src.a);
            set33(&mut dst.b, l, &src.b);
            set33(&mut dst.c, l, &src.c);
        }
        for i in 0..N_CONTACTS {
            set3(&mut self.contact_point[i], l, &model.contact_point[i]);
        }
        self.gravity.0[l] = model.params.integrator.gravity;
        let c = model.contact();
        self.contact.stiffness.0[l] = c.stiffness;
        self.contact.damping.0[l] = c.damping;
        self.contact.friction.0[l] = c.friction;
        self.contact.friction_epsilon.0[l] = c.friction_epsilon;
        self.contact.slip_stiffness.0[l] = c.slip_stiffness;
        for k in 0..4 {
            let (kp, kd, lim) = model.servo_gains(k);
            self.servo[k].0 .0[l] = kp;
            self.servo[k].1 .0[l] = kd;
            self.servo[k].2 .0[l] = lim;
        }
        let (d, ks, kd) = model.joint_passive();
        self.passive.0 .0[l] = d;
        self.passive.1 .0[l] = ks;
        self.passive.2 .0[l] = kd;
    }
}

impl<const W: usize> Coefficients<Lanes<W>> for LaneModel<W> {
    const ALL_CONTACT_OUTPUTS: bool = false;
    #[inline(always)]
    fn structure(&self) -> &Model {
        &self.structure
    }
    #[inline(always)]
    fn joint_origin(&self, j: usize) -> Vec3<Lanes<W>> {
        self.joint_origin[j]
    }
    #[inline(always)]
    fn inertia(&self, i: usize) -> &SpatialInertia<Lanes<W>> {
        &self.inertia[i]
    }
    #[inline(always)]
    fn gravity(&self) -> Lanes<W> {
        self.gravity
    }
    #[inline(always)]
    fn contact_point(&self, i: usize) -> Vec3<Lanes<W>> {
        self.contact_point[i]
    }
    #[inline(always)]
    fn contact(&self) -> ContactCoefficients<Lanes<W>> {
        self.contact
    }
    #[inline(always)]
    fn servo_gains(&self, kind: usize) -> (Lanes<W>, Lanes<W>, Lanes<W>) {
        self.servo[kind]
    }
    #[inline(always)]
    fn joint_passive(&self) -> (Lanes<W>, Lanes<W>, Lanes<W>) {
        self.passive
    }
    #[inline(always)]
    fn joint_limits(&self, j: usize) -> (Lanes<W>, Lanes<W>) {
        self.limits[j]
    }
}
