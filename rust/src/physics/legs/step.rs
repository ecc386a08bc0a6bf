//! One environment's physics step with its legs in lanes ([`step_legs`]).

// Lane loops index several arrays by the lane (or leg body) number in step.
#![allow(clippy::needless_range_loop)]

use crate::error::Error;
use crate::physics::coefficients::{Coefficients, ContactCoefficients};
use crate::physics::contact::{add_where, apply_contact_points, contact_at, PointMemory};
use crate::physics::dynamics::{
    articulate, body_acceleration, body_kinematics, rigid_bias, solve_base, sum, with_gravity,
    Configuration,
};
use crate::physics::lanes::Isa;
use crate::physics::legs::{
    leg_body, leg_point, leg_point_body, LegLanes, LegModel, LEG_BODIES, LEG_POINTS,
};
use crate::physics::model::{Model, N_CONTACTS, N_LEGS, TRUNK_POINTS_START};
use crate::physics::real::{LaneMask, Lanes, Real};
use crate::physics::servo::joint_torque;
use crate::physics::spatial::{
    Force, JointPlacement, Mat3, Motion, Placement, SpatialInertia, Vec3,
};
use crate::physics::state::{Data, State};
use crate::physics::step::{apply_trunk_controls, integrate, Controls};
use crate::physics::terrain::Terrain;

type L = LegLanes;

/// The leg lanes' working memory (body `k` of every leg, lane = leg), allocated once
/// ([`LegScratch::new`]) and reused.
#[derive(Clone, Debug)]
pub struct LegScratch {
    joint: [JointPlacement<L>; LEG_BODIES],
    world: [Placement<L>; LEG_BODIES],
    velocity: [Motion<L>; LEG_BODIES],
    bias_acceleration: [Motion<L>; LEG_BODIES],
    external: [Force<L>; LEG_BODIES],
    gathered: [SpatialInertia<L>; LEG_BODIES],
    bias_force: [Force<L>; LEG_BODIES],
    u_column: [Force<L>; LEG_BODIES],
    d: [L; LEG_BODIES],
    u: [L; LEG_BODIES],
    acceleration: [Motion<L>; LEG_BODIES],
}

impl LegScratch {
    /// Zeroed scratch, on the heap (a few kB).
    pub fn new() -> Box<LegScratch> {
        Box::new(LegScratch {
            joint: [JointPlacement::default(); LEG_BODIES],
            world: [Placement::identity(); LEG_BODIES],
            velocity: [Motion::ZERO; LEG_BODIES],
            bias_acceleration: [Motion::ZERO; LEG_BODIES],
            external: [Force::ZERO; LEG_BODIES],
            gathered: [SpatialInertia::zero(); LEG_BODIES],
            bias_force: [Force::ZERO; LEG_BODIES],
            u_column: [Force::ZERO; LEG_BODIES],
            d: [L::ZERO; LEG_BODIES],
            u: [L::ZERO; LEG_BODIES],
            acceleration: [Motion::ZERO; LEG_BODIES],
        })
    }
}

/// Advances `state` by one step exactly as [`crate::physics::step::step`] (same bits, same
/// errors), with the legs of `model` (gathered in `legs`, [`LegModel::new`]) in lanes and the
/// instruction set `isa` (one this CPU lacks runs the baseline code, same bits).
///
/// `data` receives the step's outputs as the scalar step writes them: every body's world
/// placement and twist, every contact point's position, force and next memory, the joint
/// torques, powers and accelerations, the aid torques, the base acceleration, the trunk's
/// external wrench, articulated inertia and bias force. The articulated-body scratch of the
/// leg bodies (joint placements, bias accelerations and forces, `U`, `D`, `u`, spatial
/// accelerations, external wrenches) stays in the scratch.
pub fn step_legs(
    model: &Model,
    legs: &LegModel,
    scratch: &mut LegScratch,
    state: &mut State,
    data: &mut Data,
    controls: &Controls,
    isa: Isa,
) -> Result<(), Error> {
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the guard checked that the CPU has AVX-512F.
        Isa::Avx512 if isa.available() => unsafe {
            step_avx512(model, legs, scratch, state, data, controls)
        },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the guard checked that the CPU has AVX2.
        Isa::Avx2 if isa.available() => unsafe {
            step_avx2(model, legs, scratch, state, data, controls)
        },
        _ => step_generic(model, legs, scratch, state, data, controls),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn step_avx2(
    model: &Model,
    legs: &LegModel,
    scratch: &mut LegScratch,
    state: &mut State,
    data: &mut Data,
    controls: &Controls,
) -> Result<(), Error> {
    step_generic(model, legs, scratch, state, data, controls)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn step_avx512(
    model: &Model,
    legs: &LegModel,
    scratch: &mut LegScratch,
    state: &mut State,
    data: &mut Data,
    controls: &Controls,
) -> Result<(), Error> {
    step_generic(model, legs, scratch, state, data, controls)
}

/// `x` in every lane.
#[inline(always)]
fn splat3(v: &Vec3) -> Vec3<L> {
    Vec3::new(L::splat(v.x), L::splat(v.y), L::splat(v.z))
}

#[inline(always)]
fn splat_motion(m: &Motion) -> Motion<L> {
    Motion {
        ang: splat3(&m.ang),
        lin: splat3(&m.lin),
    }
}

/// Lane `l` of `v`.
#[inline(always)]
fn lane3(v: &Vec3<L>, l: usize) -> Vec3 {
    Vec3::new(v.x.0[l], v.y.0[l], v.z.0[l])
}

#[inline(always)]
fn lane_force(f: &Force<L>, l: usize) -> Force {
    Force {
        ang: lane3(&f.ang, l),
        lin: lane3(&f.lin, l),
    }
}

#[inline(always)]
fn lane_motion(m: &Motion<L>, l: usize) -> Motion {
    Motion {
        ang: lane3(&m.ang, l),
        lin: lane3(&m.lin, l),
    }
}

#[inline(always)]
fn lane_mat(m: &Mat3<L>, l: usize) -> Mat3 {
    Mat3::from_fn(|r, c| m[(r, c)].0[l])
}

#[inline(always)]
fn lane_inertia(i: &SpatialInertia<L>, l: usize) -> SpatialInertia {
    SpatialInertia {
        a: lane_mat(&i.a, l),
        b: lane_mat(&i.b, l),
        c: lane_mat(&i.c, l),
    }
}

/// The four legs' values `f(l)` in lanes.
#[inline(always)]
fn gather(f: impl Fn(usize) -> f64) -> L {
    Lanes(std::array::from_fn(f))
}

#[inline(always)]
fn step_generic(
    model: &Model,
    legs: &LegModel,
    s: &mut LegScratch,
    state: &mut State,
    data: &mut Data,
    controls: &Controls,
) -> Result<(), Error> {
    let config = Configuration::of(state);
    // Kinematics: the trunk, then body k of every leg at once.
    data.world_placement[0] = config.base;
    data.velocity[0] = config.base_twist;
    data.bias_acceleration[0] = Motion::ZERO;
    data.external_force[0] = Force::ZERO;
    let trunk = Placement {
        rot: config.base.rot.map(L::splat),
        trans: splat3(&config.base.trans),
    };
    let trunk_twist = splat_motion(&config.base_twist);
    let q: [L; LEG_BODIES] = std::array::from_fn(|k| gather(|l| config.q[leg_body(l, k) - 1]));
    let qd: [L; LEG_BODIES] = std::array::from_fn(|k| gather(|l| config.qd[leg_body(l, k) - 1]));
    for k in 0..LEG_BODIES {
        let (parent, parent_twist) = if k == 0 {
            (&trunk, &trunk_twist)
        } else {
            (&s.world[k - 1], &s.velocity[k - 1])
        };
        let body = body_kinematics(
            legs.axis[k],
            legs.joint_origin[k],
            legs.kind[k],
            q[k],
            qd[k],
            parent,
            parent_twist,
        );
        s.joint[k] = body.joint;
        s.world[k] = body.world;
        s.velocity[k] = body.velocity;
        s.bias_acceleration[k] = body.bias_acceleration;
        s.external[k] = Force::ZERO;
    }
    // Contacts: point p of every leg at once, then the trunk's points.
    let c = model.contact();
    let cl = ContactCoefficients {
        stiffness: L::splat(c.stiffness),
        damping: L::splat(c.damping),
        friction: L::splat(c.friction),
        friction_epsilon: L::splat(c.friction_epsilon),
        slip_stiffness: L::splat(c.slip_stiffness),
    };
    let cone = model.params.contact.friction_cone;
    let field = match &model.terrain {
        Terrain::Plane => None,
        Terrain::Field(f) => Some(&**f),
    };
    let memory = &state.contact;
    for p in 0..LEG_POINTS {
        let k = leg_point_body(p);
        let idx: [usize; N_LEGS] = std::array::from_fn(|l| leg_point(l, p));
        let was = PointMemory {
            active: LaneMask::from_bools(std::array::from_fn(|l| memory.active[idx[l]])),
            anchor: [
                gather(|l| memory.anchor[idx[l]][0]),
                gather(|l| memory.anchor[idx[l]][1]),
            ],
            anchor_height: gather(|l| memory.anchor_height[idx[l]]),
        };
        let point = contact_at(
            &cl,
            cone,
            field,
            legs.enabled[p],
            &legs.point[p],
            &s.world[k],
            &s.velocity[k],
            &was,
        );
        let next = &mut data.contact_next;
        for l in 0..N_LEGS {
            data.contact_position[idx[l]] = lane3(&point.position, l);
            next.active[idx[l]] = point.next.active.get(l);
        }
        match point.wrench {
            None => {
                for i in idx {
                    next.anchor[i] = memory.anchor[i];
                    next.anchor_height[i] = memory.anchor_height[i];
                    data.contact_force[i] = Vec3::zeros();
                }
            }
            Some(wrench) => {
                for (l, i) in idx.into_iter().enumerate() {
                    next.anchor[i] = [point.next.anchor[0].0[l], point.next.anchor[1].0[l]];
                    next.anchor_height[i] = point.next.anchor_height.0[l];
                    data.contact_force[i] = lane3(&point.force, l);
                }
                s.external[k] = add_where(point.next.active, &s.external[k], &wrench);
            }
        }
    }
    apply_contact_points(model, memory, data, TRUNK_POINTS_START..N_CONTACTS);
    let rot = data.world_placement[0].rot;
    apply_trunk_controls(
        model,
        state,
        controls,
        &rot,
        &mut data.external_force[0],
        &mut data.aid_torque,
    );
    // Servos: joint k of every leg at once.
    let (damping, stiffness, limit_damping) = model.joint_passive();
    let passive = (
        L::splat(damping),
        L::splat(stiffness),
        L::splat(limit_damping),
    );
    let servos = L::mask_splat(controls.servos);
    let mut tau = [L::ZERO; LEG_BODIES];
    for k in 0..LEG_BODIES {
        let (kp, kd, lim) = model.servo_gains(k);
        let reference = gather(|l| controls.joint_reference[leg_body(l, k) - 1]);
        let joint = joint_torque(
            (L::splat(kp), L::splat(kd), L::splat(lim)),
            passive,
            legs.limits[k],
            q[k],
            qd[k],
            reference,
            servos,
        );
        for l in 0..N_LEGS {
            let j = leg_body(l, k) - 1;
            data.joint_torque[j] = joint.servo.0[l];
            data.joint_power[j] = joint.power.0[l];
        }
        tau[k] = joint.total;
    }
    // ABA backward pass over every leg at once, foot first.
    let mut hip = None;
    for k in (0..LEG_BODIES).rev() {
        // By reference: a copied inertia of lanes (864 B) is a `memcpy` call.
        let (ia, pa) = if k == LEG_BODIES - 1 {
            let i = &legs.inertia[k];
            (i, rigid_bias(i, &s.velocity[k], &s.external[k]))
        } else {
            (&s.gathered[k], s.bias_force[k])
        };
        let body = articulate(
            legs.axis[k],
            ia,
            &pa,
            tau[k],
            &s.bias_acceleration[k],
            &s.joint[k],
        );
        s.u_column[k] = body.u_column;
        s.d[k] = body.d;
        s.u[k] = body.u;
        if k == 0 {
            hip = Some(body);
        } else {
            let i = &legs.inertia[k - 1];
            s.gathered[k - 1] = sum(i, &body.inertia_in_parent);
            s.bias_force[k - 1] =
                rigid_bias(i, &s.velocity[k - 1], &s.external[k - 1]) + body.bias_in_parent;
        }
    }
    let hip = hip.expect("legs have a hip body");
    // The trunk gathers the legs in the scalar pass's order: the last leg first.
    let last = N_LEGS - 1;
    let mut inertia = sum(
        &model.inertia[0],
        &lane_inertia(&hip.inertia_in_parent, last),
    );
    let mut bias = rigid_bias(
        &model.inertia[0],
        &data.velocity[0],
        &data.external_force[0],
    ) + lane_force(&hip.bias_in_parent, last);
    for l in (0..last).rev() {
        inertia = sum(&inertia, &lane_inertia(&hip.inertia_in_parent, l));
        bias += lane_force(&hip.bias_in_parent, l);
    }
    data.articulated_inertia[0] = inertia;
    data.bias_force[0] = bias;
    let (a0, ok) = solve_base(&inertia, &bias);
    data.acceleration[0] = a0;
    // Forward pass over every leg at once, hip first.
    let a0_lanes = splat_motion(&a0);
    for k in 0..LEG_BODIES {
        let parent = if k == 0 {
            &a0_lanes
        } else {
            &s.acceleration[k - 1]
        };
        let (a, qdd) = body_acceleration(
            legs.axis[k],
            &s.joint[k],
            parent,
            &s.bias_acceleration[k],
            &s.u_column[k],
            s.u[k],
            s.d[k],
        );
        s.acceleration[k] = a;
        for l in 0..N_LEGS {
            data.joint_acceleration[leg_body(l, k) - 1] = qdd.0[l];
        }
    }
    data.base_acceleration = with_gravity(&a0, &rot, model.gravity());
    for k in 0..LEG_BODIES {
        let rot = &s.world[k].rot;
        for l in 0..N_LEGS {
            let b = leg_body(l, k);
            data.world_placement[b] = Placement {
                rot: lane_mat(rot, l),
                trans: lane3(&s.world[k].trans, l),
            };
            data.velocity[b] = lane_motion(&s.velocity[k], l);
        }
    }
    if !ok {
        return Err(Error::Diverged { time: state.time });
    }
    integrate(model, state, data)
}
