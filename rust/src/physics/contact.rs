//! Penalty ground contact (thesis §3.3, eqs. 3.17–3.19) on the model's contact points, on the
//! plane z = 0 or on a height-field [`Terrain`].

use crate::physics::coefficients::{Coefficients, ContactCoefficients};
use crate::physics::model::{Model, N_CONTACTS};
use crate::physics::real::Real;
use crate::physics::spatial::{Force, Motion, Placement, Vec3};
use crate::physics::state::{ContactMemory, Data, State};
use crate::physics::terrain::{HeightField, Terrain};

/// Computes the ground reaction on every contact point and adds it to the bodies' external
/// wrenches. Needs [`crate::physics::dynamics::forward_kinematics`]. On the plane, for a point
/// at or below the ground (z ≤ 0), with world velocity `ṗ`:
///
/// * eq. 3.17: `f_z = max(0, −K_z z − B_z ż)`: the ground pushes, never pulls;
/// * eq. 3.19: `f_xy = −f_z B_xy ṗ_xy / (‖ṗ_xy‖ + ε) − K_xy (p_xy − p̂_xy)`, where `p̂` is the
///   point's position latched when it touched down and re-latched at every new touchdown.
///
/// On a height field `h(x, y)` the same laws act along the local surface normal
/// `n = (−h_x, −h_y, 1)/√(1 + h_x² + h_y²)` and in its tangent plane: a point with
/// `z ≤ h(x, y)` has penetration `d = (h − z) n_z` (its distance to the tangent plane),
/// `f_n = max(0, K_z d − B_z ṗ·n)`, the friction uses the tangential velocity
/// `ṗ_t = ṗ − (ṗ·n) n`, and the anchor spring the tangential part of `p − p̂`, with the
/// anchor `p̂ = (x, y, h(x, y))` latched on the surface. With
/// [`crate::physics::model::ContactParams::friction_cone`] the tangential force is capped at `B_xy f_n` and the
/// anchor dragged along (stick–slip).
///
/// Writes `data.contact_position`, `data.contact_force` (world, N) and the updated touchdown
/// memory into `data.contact_next` (which the integrator commits only if the step succeeds).
pub fn apply_contacts(model: &Model, state: &State, data: &mut Data) {
    apply_contacts_at(model, &state.contact, data);
}

/// [`apply_contacts`] at any scalar type, from the contact memory `memory` (the state's).
/// Branch-free across lanes: a point's force is computed in every lane where any lane
/// touches, and selected per lane (zero, memory released, where that lane does not touch).
/// Without [`Coefficients::ALL_CONTACT_OUTPUTS`] (the lanes) the positions, and the force and
/// memory of the points no lane touches, are not written.
#[inline(always)]
pub fn apply_contacts_at<T: Real, M: Coefficients<T>>(
    coefficients: &M,
    memory: &ContactMemory<T>,
    data: &mut Data<T>,
) {
    apply_contact_points(coefficients, memory, data, 0..N_CONTACTS);
}

/// [`apply_contacts_at`] on the contact points `points` only (the leg lanes run the trunk's
/// points with it and the legs' in lanes).
#[inline(always)]
pub fn apply_contact_points<T: Real, M: Coefficients<T>>(
    coefficients: &M,
    memory: &ContactMemory<T>,
    data: &mut Data<T>,
    points: std::ops::Range<usize>,
) {
    let model = coefficients.structure();
    let c = coefficients.contact();
    let cone = model.params.contact.friction_cone;
    let field = match &model.terrain {
        Terrain::Plane => None,
        Terrain::Field(f) => Some(&**f),
    };
    for i in points {
        let b = model.contact_body[i];
        let was = PointMemory {
            active: memory.active[i],
            anchor: memory.anchor[i],
            anchor_height: memory.anchor_height[i],
        };
        let point = contact_at(
            &c,
            cone,
            field,
            model.contact_enabled[i],
            &coefficients.contact_point(i),
            &data.world_placement[b],
            &data.velocity[b],
            &was,
        );
        if M::ALL_CONTACT_OUTPUTS {
            data.contact_position[i] = point.position;
        }
        let next = &mut data.contact_next;
        next.active[i] = point.next.active;
        match point.wrench {
            None => {
                if M::ALL_CONTACT_OUTPUTS {
                    next.anchor[i] = was.anchor;
                    next.anchor_height[i] = was.anchor_height;
                    data.contact_force[i] = Vec3::zeros();
                }
            }
            Some(wrench) => {
                next.anchor[i] = point.next.anchor;
                next.anchor_height[i] = point.next.anchor_height;
                data.contact_force[i] = point.force;
                data.external_force[b] =
                    add_where(point.next.active, &data.external_force[b], &wrench);
            }
        }
    }
}

/// One contact point's memory (eq. 3.19): whether it was in contact, its anchor (x̂, ŷ)
/// (world, m) and the ground height ẑ under it (m).
#[derive(Clone, Copy, Debug)]
pub struct PointMemory<T: Real> {
    /// Whether the point was in contact.
    pub active: T::Mask,
    /// Anchor (x̂, ŷ), world, m.
    pub anchor: [T; 2],
    /// Ground height under the anchor, m.
    pub anchor_height: T,
}

/// One contact point's step ([`contact_at`]).
#[derive(Clone, Copy, Debug)]
pub struct PointContact<T: Real> {
    /// The point's world position, m.
    pub position: Vec3<T>,
    /// Its memory after the step; the anchor and height only where `wrench` is `Some`
    /// (elsewhere it keeps its memory).
    pub next: PointMemory<T>,
    /// Its ground reaction, world, N (zero per lane where not in contact); only where `wrench`
    /// is `Some`, else zero.
    pub force: Vec3<T>,
    /// The wrench on its body (body coordinates) to add per lane where `next.active`, or
    /// `None` when no lane is in contact.
    pub wrench: Option<Force<T>>,
}

/// Eqs. 3.17–3.19 for one contact point at `r` (m, body frame) on a body of world placement
/// `placement` and twist `twist` (body coordinates), with memory `was`; `enabled` false: the
/// point never touches. The one code of every layout: the scalar step and the lanes
/// (environments or legs) call it per point.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn contact_at<T: Real>(
    c: &ContactCoefficients<T>,
    cone: bool,
    field: Option<&HeightField>,
    enabled: bool,
    r: &Vec3<T>,
    placement: &Placement<T>,
    twist: &Motion<T>,
    was: &PointMemory<T>,
) -> PointContact<T> {
    let p = placement.point(r);
    let (touching, ground) = match field {
        _ if !enabled => (T::mask_splat(false), Ground::LEVEL),
        None => (p.z.le(T::ZERO), Ground::LEVEL),
        Some(f) => Ground::under(f, &p),
    };
    let contact = touching & !p.z.gt(ground.height);
    if !T::any(contact) {
        return PointContact {
            position: p,
            next: PointMemory {
                active: contact,
                anchor: was.anchor,
                anchor_height: was.anchor_height,
            },
            force: Vec3::zeros(),
            wrench: None,
        };
    }
    let vel = placement.rot * (twist.lin + twist.ang.cross(r));
    let (f, anchor, anchor_z) = if field.is_none() && !cone {
        plane_force(c, was, &p, &vel)
    } else {
        surface_force(c, cone, &ground, was, &p, &vel)
    };
    let f_body = placement.rot.tr_mul(&f);
    PointContact {
        position: p,
        next: PointMemory {
            active: contact,
            anchor: [0, 1].map(|k| T::select(contact, anchor[k], was.anchor[k])),
            anchor_height: T::select(contact, anchor_z, was.anchor_height),
        },
        force: select3(contact, &f, &Vec3::zeros()),
        wrench: Some(Force {
            ang: r.cross(&f_body),
            lin: f_body,
        }),
    }
}

/// Per lane, `e + w` where `m`, else `e`.
#[inline(always)]
pub fn add_where<T: Real>(m: T::Mask, e: &Force<T>, w: &Force<T>) -> Force<T> {
    let pushed = *e + *w;
    Force {
        ang: select3(m, &pushed.ang, &e.ang),
        lin: select3(m, &pushed.lin, &e.lin),
    }
}

/// Per lane, `a` where `m`, else `b`.
#[inline(always)]
fn select3<T: Real>(m: T::Mask, a: &Vec3<T>, b: &Vec3<T>) -> Vec3<T> {
    Vec3::new(
        T::select(m, a.x, b.x),
        T::select(m, a.y, b.y),
        T::select(m, a.z, b.z),
    )
}

/// The ground under a contact point: height h (m) and gradient (h_x, h_y) at its (x, y).
#[derive(Clone, Copy, Debug)]
struct Ground<T: Real> {
    height: T,
    dx: T,
    dy: T,
}

impl<T: Real> Ground<T> {
    /// The plane z = 0.
    const LEVEL: Ground<T> = Ground {
        height: T::ZERO,
        dx: T::ZERO,
        dy: T::ZERO,
    };

    /// Per lane: whether `p` is at or below the field's local maximum, and the surface under
    /// it there (level at 0 elsewhere, unused).
    #[inline(always)]
    fn under(field: &HeightField, p: &Vec3<T>) -> (T::Mask, Ground<T>) {
        let mut touching = T::mask_splat(false);
        let mut g: Ground<T> = Ground::LEVEL;
        for l in 0..T::LANES {
            let (x, y, z) = (p.x.lane(l), p.y.lane(l), p.z.lane(l));
            if z <= field.local_max_height(x, y) {
                let s = field.surface(x, y);
                g.height.set_lane(l, s.height);
                g.dx.set_lane(l, s.dx);
                g.dy.set_lane(l, s.dy);
                touching = touching | lane_mask::<T>(l);
            }
        }
        (touching, g)
    }
}

/// The mask true in lane `l` only.
#[inline(always)]
fn lane_mask<T: Real>(l: usize) -> T::Mask {
    let mut one = T::ZERO;
    one.set_lane(l, 1.0);
    T::ZERO.lt(one)
}

/// Eqs. 3.17–3.19 on the plane z = 0 exactly as the thesis states them (no cone); returns the
/// force (world, N) and the anchor to latch (x̂, ŷ) and its height.
#[inline(always)]
fn plane_force<T: Real>(
    c: &ContactCoefficients<T>,
    was: &PointMemory<T>,
    p: &Vec3<T>,
    vel: &Vec3<T>,
) -> (Vec3<T>, [T; 2], T) {
    let fz = (-c.stiffness * p.z - c.damping * vel.z).max(T::ZERO);
    let anchor = [
        T::select(was.active, was.anchor[0], p.x),
        T::select(was.active, was.anchor[1], p.y),
    ];
    let speed = (vel.x * vel.x + vel.y * vel.y).sqrt();
    let scale = fz * c.friction / (speed + c.friction_epsilon);
    let f = Vec3::new(
        -scale * vel.x - c.slip_stiffness * (p.x - anchor[0]),
        -scale * vel.y - c.slip_stiffness * (p.y - anchor[1]),
        fz,
    );
    (f, anchor, T::ZERO)
}

/// Eqs. 3.17–3.19 along the normal and in the tangent plane of `ground` (height and gradient
/// under `p`; level at 0 for the plane), with the Coulomb cap if `cone`
/// ([`crate::physics::model::ContactParams::friction_cone`]); returns the force (world, N)
/// and the anchor to latch (x̂, ŷ) and its height ẑ.
#[inline(always)]
fn surface_force<T: Real>(
    c: &ContactCoefficients<T>,
    cone: bool,
    ground: &Ground<T>,
    was: &PointMemory<T>,
    p: &Vec3<T>,
    vel: &Vec3<T>,
) -> (Vec3<T>, [T; 2], T) {
    let nz = T::ONE / (T::ONE + ground.dx * ground.dx + ground.dy * ground.dy).sqrt();
    let n = Vec3::new(-ground.dx * nz, -ground.dy * nz, nz);
    let depth = (ground.height - p.z) * nz;
    let vn = vel.x * n.x + vel.y * n.y + vel.z * n.z;
    let fn_ = (c.stiffness * depth - c.damping * vn).max(T::ZERO);
    let anchor = [
        T::select(was.active, was.anchor[0], p.x),
        T::select(was.active, was.anchor[1], p.y),
    ];
    let anchor_z = T::select(was.active, was.anchor_height, ground.height);
    let vt = vel - n * vn;
    let d = Vec3::new(p.x - anchor[0], p.y - anchor[1], p.z - anchor_z);
    let dn = d.x * n.x + d.y * n.y + d.z * n.z;
    let dt = d - n * dn;
    let speed = (vt.x * vt.x + vt.y * vt.y + vt.z * vt.z).sqrt();
    let scale = fn_ * c.friction / (speed + c.friction_epsilon);
    let ft = Vec3::new(
        -scale * vt.x - c.slip_stiffness * dt.x,
        -scale * vt.y - c.slip_stiffness * dt.y,
        -scale * vt.z - c.slip_stiffness * dt.z,
    );
    if !cone {
        return (n * fn_ + ft, anchor, anchor_z);
    }
    let limit = c.friction * fn_;
    let norm = ft.dot(&ft).sqrt();
    let capped = T::ZERO.lt(c.slip_stiffness) & norm.gt(limit);
    if !T::any(capped) {
        return (n * fn_ + ft, anchor, anchor_z);
    }
    // Cap the total tangential force at the cone and move the anchor so that the spring
    // supplies exactly the capped force minus the viscous part.
    let ft_cap = ft * (limit / norm);
    let spring = ft_cap + vt * scale;
    let a = p + spring / c.slip_stiffness;
    // Latch it on the surface: move it along n onto the tangent plane at (x, y), so that its
    // tangential offset stays exactly −spring / K_xy (the plane differs from the surface by
    // the curvature times the offset², ≲ μ f_n / K_xy ≈ 1 mm).
    let lambda = nz * (ground.height + ground.dx * (a.x - p.x) + ground.dy * (a.y - p.y) - a.z);
    let a = a + n * lambda;
    let ft = select3(capped, &ft_cap, &ft);
    let anchor = [
        T::select(capped, a.x, anchor[0]),
        T::select(capped, a.y, anchor[1]),
    ];
    let anchor_z = T::select(capped, a.z, anchor_z);
    (n * fn_ + ft, anchor, anchor_z)
}

/// Re-derives every anchor's ground height ẑ = h(x̂, ŷ) from the model's terrain (after a
/// contact memory was set from outside, e.g. from Python, which passes only (x̂, ŷ)).
pub fn latch_anchor_heights(model: &Model, memory: &mut ContactMemory) {
    for i in 0..N_CONTACTS {
        let [x, y] = memory.anchor[i];
        memory.anchor_height[i] = model.terrain.height(x, y);
    }
}

/// Elastic energy stored in the contact springs, J: `½ K_z d²` for every point below the
/// ground (penetration `d` along the normal, `−z` on the plane) plus `½ K_xy ‖Δp_t‖²` (the
/// tangential offset from the anchor; `‖p_xy − p̂_xy‖` on the plane) for every point in
/// contact. Needs [`crate::physics::dynamics::forward_kinematics`]. Part of the mechanical
/// energy whose decay the passive-drop test checks.
pub fn contact_potential_energy(model: &Model, state: &State, data: &Data) -> f64 {
    let c = &model.params.contact;
    let mut e = 0.0;
    for i in (0..N_CONTACTS).filter(|&i| model.contact_enabled[i]) {
        let p = data.world_placement[model.contact_body[i]].point(&model.contact_point[i]);
        match &model.terrain {
            Terrain::Plane => {
                if p.z <= 0.0 {
                    e += 0.5 * c.stiffness * p.z * p.z;
                    if state.contact.active[i] {
                        let a = state.contact.anchor[i];
                        let (dx, dy) = (p.x - a[0], p.y - a[1]);
                        e += 0.5 * c.slip_stiffness * (dx * dx + dy * dy);
                    }
                }
            }
            Terrain::Field(f) => {
                let s = f.surface(p.x, p.y);
                if p.z <= s.height {
                    let nz = 1.0 / (1.0 + s.dx * s.dx + s.dy * s.dy).sqrt();
                    let n = Vec3::new(-s.dx * nz, -s.dy * nz, nz);
                    let depth = (s.height - p.z) * nz;
                    e += 0.5 * c.stiffness * depth * depth;
                    if state.contact.active[i] {
                        let a = state.contact.anchor[i];
                        let d = p - Vec3::new(a[0], a[1], state.contact.anchor_height[i]);
                        let dt = d - d.dot(&n) * n;
                        e += 0.5 * c.slip_stiffness * dt.norm_squared();
                    }
                }
            }
        }
    }
    e
}

/// Moves the base of `state` vertically so that its lowest contact point, relative to a
/// height-field ground, just touches it: by the largest `h(x, y) − z` over the contact points
/// (up or down; the other points are then above the ground, and the robot settles onto the
/// highest obstacle under it). On the plane the state is left as it is (bit for bit).
pub fn place_on_ground(model: &Model, state: &mut State) {
    let Terrain::Field(f) = &model.terrain else {
        return;
    };
    let mut data = Data::default();
    crate::physics::dynamics::forward_kinematics(model, state, &mut data);
    let lift = (0..N_CONTACTS)
        .filter(|&i| model.contact_enabled[i])
        .map(|i| {
            let p = data.world_placement[model.contact_body[i]].point(&model.contact_point[i]);
            f.height(p.x, p.y) - p.z
        })
        .fold(f64::NEG_INFINITY, f64::max);
    state.base_position.z += lift;
}
