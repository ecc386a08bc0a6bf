//! Penalty ground contact (thesis §3.3, eqs. 3.17–3.19) on the model's contact points, on the
//! plane z = 0 or on a height-field [`Terrain`].

use crate::physics::model::{ContactParams, Model, N_CONTACTS};
use crate::physics::spatial::{Force, Vec3};
use crate::physics::state::{ContactMemory, Data, State};
use crate::physics::terrain::{Surface, Terrain};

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
/// [`ContactParams::friction_cone`] the tangential force is capped at `B_xy f_n` and the
/// anchor dragged along (stick–slip).
///
/// Writes `data.contact_position`, `data.contact_force` (world, N) and the updated touchdown
/// memory into `data.contact_next` (which the integrator commits only if the step succeeds).
pub fn apply_contacts(model: &Model, state: &State, data: &mut Data) {
    let c = &model.params.contact;
    let field = match &model.terrain {
        Terrain::Plane => None,
        Terrain::Field(f) => Some(&**f),
    };
    for i in 0..N_CONTACTS {
        let b = model.contact_body[i];
        let r = &model.contact_point[i];
        let placement = &data.world_placement[b];
        let p = placement.point(r);
        data.contact_position[i] = p;
        let touching = match field {
            None => p.z <= 0.0,
            Some(f) => p.z <= f.local_max_height(p.x, p.y),
        };
        let surface = match field {
            Some(f) if touching => f.surface(p.x, p.y),
            _ => Surface {
                height: 0.0,
                dx: 0.0,
                dy: 0.0,
            },
        };
        if !touching || p.z > surface.height {
            data.contact_next.active[i] = false;
            data.contact_next.anchor[i] = state.contact.anchor[i];
            data.contact_next.anchor_height[i] = state.contact.anchor_height[i];
            data.contact_force[i] = Vec3::zeros();
            continue;
        }
        let twist = &data.velocity[b];
        let vel = placement.rot * (twist.lin + twist.ang.cross(r));
        let f = match field {
            None if !c.friction_cone => {
                plane_force(c, &state.contact, &mut data.contact_next, i, &p, &vel)
            }
            _ => surface_force(
                c,
                &surface,
                &state.contact,
                &mut data.contact_next,
                i,
                &p,
                &vel,
            ),
        };
        data.contact_force[i] = f;
        let f_body = placement.rot.tr_mul(&f);
        data.external_force[b] += Force {
            ang: r.cross(&f_body),
            lin: f_body,
        };
    }
}

/// Eqs. 3.17–3.19 on the plane z = 0 exactly as the thesis states them (no cone).
#[inline]
fn plane_force(
    c: &ContactParams,
    memory: &ContactMemory,
    next: &mut ContactMemory,
    i: usize,
    p: &Vec3,
    vel: &Vec3,
) -> Vec3 {
    let fz = (-c.stiffness * p.z - c.damping * vel.z).max(0.0);
    let anchor = if memory.active[i] {
        memory.anchor[i]
    } else {
        [p.x, p.y]
    };
    next.active[i] = true;
    next.anchor[i] = anchor;
    next.anchor_height[i] = 0.0;
    let speed = (vel.x * vel.x + vel.y * vel.y).sqrt();
    let scale = fz * c.friction / (speed + c.friction_epsilon);
    Vec3::new(
        -scale * vel.x - c.slip_stiffness * (p.x - anchor[0]),
        -scale * vel.y - c.slip_stiffness * (p.y - anchor[1]),
        fz,
    )
}

/// Eqs. 3.17–3.19 along the normal and in the tangent plane of `surface` (height and gradient
/// under `p`; level at 0 for the plane), with the Coulomb cap if
/// [`ContactParams::friction_cone`].
#[inline]
fn surface_force(
    c: &ContactParams,
    surface: &Surface,
    memory: &ContactMemory,
    next: &mut ContactMemory,
    i: usize,
    p: &Vec3,
    vel: &Vec3,
) -> Vec3 {
    let nz = 1.0 / (1.0 + surface.dx * surface.dx + surface.dy * surface.dy).sqrt();
    let n = Vec3::new(-surface.dx * nz, -surface.dy * nz, nz);
    let depth = (surface.height - p.z) * nz;
    let vn = vel.x * n.x + vel.y * n.y + vel.z * n.z;
    let fn_ = (c.stiffness * depth - c.damping * vn).max(0.0);
    let (anchor, anchor_z) = if memory.active[i] {
        (memory.anchor[i], memory.anchor_height[i])
    } else {
        ([p.x, p.y], surface.height)
    };
    let vt = vel - vn * n;
    let d = Vec3::new(p.x - anchor[0], p.y - anchor[1], p.z - anchor_z);
    let dn = d.x * n.x + d.y * n.y + d.z * n.z;
    let dt = d - dn * n;
    let speed = (vt.x * vt.x + vt.y * vt.y + vt.z * vt.z).sqrt();
    let scale = fn_ * c.friction / (speed + c.friction_epsilon);
    let mut ft = Vec3::new(
        -scale * vt.x - c.slip_stiffness * dt.x,
        -scale * vt.y - c.slip_stiffness * dt.y,
        -scale * vt.z - c.slip_stiffness * dt.z,
    );
    let (mut anchor, mut anchor_z) = (anchor, anchor_z);
    if c.friction_cone && c.slip_stiffness > 0.0 {
        let limit = c.friction * fn_;
        let norm = ft.norm();
        if norm > limit {
            // Cap the total tangential force at the cone and move the anchor so that the
            // spring supplies exactly the capped force minus the viscous part.
            ft *= limit / norm;
            let spring = ft + scale * vt;
            let a = p + spring / c.slip_stiffness;
            // Latch it on the surface: move it along n onto the tangent plane at (x, y), so
            // that its tangential offset stays exactly −spring / K_xy (the plane differs from
            // the surface by the curvature times the offset², ≲ μ f_n / K_xy ≈ 1 mm).
            let lambda =
                nz * (surface.height + surface.dx * (a.x - p.x) + surface.dy * (a.y - p.y) - a.z);
            let a = a + lambda * n;
            anchor = [a.x, a.y];
            anchor_z = a.z;
        }
    }
    next.active[i] = true;
    next.anchor[i] = anchor;
    next.anchor_height[i] = anchor_z;
    fn_ * n + ft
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
    for i in 0..N_CONTACTS {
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
        .map(|i| {
            let p = data.world_placement[model.contact_body[i]].point(&model.contact_point[i]);
            f.height(p.x, p.y) - p.z
        })
        .fold(f64::NEG_INFINITY, f64::max);
    state.base_position.z += lift;
}
