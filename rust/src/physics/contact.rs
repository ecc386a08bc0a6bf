//! Penalty ground contact (thesis §3.3, eqs. 3.17–3.19) on the model's contact points.

use crate::physics::model::{Model, N_CONTACTS};
use crate::physics::spatial::{Force, Vec3};
use crate::physics::state::{Data, State};

/// Computes the ground reaction on every contact point and adds it to the bodies' external
/// wrenches. Needs [`crate::physics::dynamics::forward_kinematics`]. For a point at or below the
/// ground (z ≤ 0), with world velocity `ṗ`:
///
/// * eq. 3.17: `f_z = max(0, −K_z z − B_z ż)`: the ground pushes, never pulls;
/// * eq. 3.19: `f_xy = −f_z B_xy ṗ_xy / (‖ṗ_xy‖ + ε) − K_xy (p_xy − p̂_xy)`, where `p̂` is the
///   point's position latched when it touched down and re-latched at every new touchdown.
///
/// Writes `data.contact_position`, `data.contact_force` (world, N) and the updated touchdown
/// memory into `data.contact_next` (which the integrator commits only if the step succeeds).
pub fn apply_contacts(model: &Model, state: &State, data: &mut Data) {
    let c = &model.params.contact;
    for i in 0..N_CONTACTS {
        let b = model.contact_body[i];
        let r = &model.contact_point[i];
        let placement = &data.world_placement[b];
        let p = placement.point(r);
        data.contact_position[i] = p;
        if p.z > 0.0 {
            data.contact_next.active[i] = false;
            data.contact_next.anchor[i] = state.contact.anchor[i];
            data.contact_force[i] = Vec3::zeros();
            continue;
        }
        let twist = &data.velocity[b];
        let vel = placement.rot * (twist.lin + twist.ang.cross(r));
        let fz = (-c.stiffness * p.z - c.damping * vel.z).max(0.0);
        let anchor = if state.contact.active[i] {
            state.contact.anchor[i]
        } else {
            [p.x, p.y]
        };
        data.contact_next.active[i] = true;
        data.contact_next.anchor[i] = anchor;
        let speed = (vel.x * vel.x + vel.y * vel.y).sqrt();
        let scale = fz * c.friction / (speed + c.friction_epsilon);
        let f = Vec3::new(
            -scale * vel.x - c.slip_stiffness * (p.x - anchor[0]),
            -scale * vel.y - c.slip_stiffness * (p.y - anchor[1]),
            fz,
        );
        data.contact_force[i] = f;
        let f_body = placement.rot.tr_mul(&f);
        data.external_force[b] += Force {
            ang: r.cross(&f_body),
            lin: f_body,
        };
    }
}

/// Elastic energy stored in the contact springs, J: `½ K_z z²` for every point below the
/// ground plus `½ K_xy ‖p_xy − p̂_xy‖²` for every point in contact. Needs
/// [`crate::physics::dynamics::forward_kinematics`]. Part of the mechanical energy whose decay the
/// passive-drop test checks.
pub fn contact_potential_energy(model: &Model, state: &State, data: &Data) -> f64 {
    let c = &model.params.contact;
    let mut e = 0.0;
    for i in 0..N_CONTACTS {
        let p = data.world_placement[model.contact_body[i]].point(&model.contact_point[i]);
        if p.z <= 0.0 {
            e += 0.5 * c.stiffness * p.z * p.z;
            if state.contact.active[i] {
                let a = state.contact.anchor[i];
                let (dx, dy) = (p.x - a[0], p.y - a[1]);
                e += 0.5 * c.slip_stiffness * (dx * dx + dy * dy);
            }
        }
    }
    e
}
