//! One lock-step physics step of `W` lanes ([`step_lanes`]).

// Lane loops index several arrays by the lane (or joint) number in step: the shape the
// vectoriser turns into one vector instruction per operation.
#![allow(clippy::needless_range_loop)]

use crate::error::Error;
use crate::physics::contact::apply_contacts_at;
use crate::physics::dynamics::{aba_at, forward_kinematics_at, Configuration};
use crate::physics::lanes::dispatch::Isa;
use crate::physics::lanes::LaneModel;
use crate::physics::model::{Model, N_CONTACTS, N_JOINTS};
use crate::physics::real::{LaneMask, Lanes, Real};
use crate::physics::servo::joint_torques_at;
use crate::physics::spatial::{Force, Mat3, Motion, Placement, Vec3};
use crate::physics::state::{ContactMemory, Data, State};
use crate::physics::step::{apply_trunk_controls, integrate, Controls};

/// One environment in a lane: its model (the one packed in that lane of the [`LaneModel`]),
/// state, scratch data and controls, as [`crate::physics::step::step`] takes them.
pub struct Lane<'a> {
    /// The lane's model.
    pub model: &'a Model,
    /// The lane's state, advanced by one step on success.
    pub state: &'a mut State,
    /// The lane's outputs: after the step its contact forces, contact memory, joint torques
    /// and powers, aid torques and accelerations hold what [`crate::physics::step::step`]
    /// would have written. The kinematics (`world_placement`, `velocity`,
    /// `contact_position`) and the articulated-body scratch are left as they were: recompute
    /// them with [`crate::physics::dynamics::forward_kinematics`] where needed.
    pub data: &'a mut Data,
    /// The lane's controls.
    pub controls: &'a Controls,
}

/// The lanes' working memory, allocated once ([`LaneScratch::new`]) and reused.
#[derive(Clone, Debug)]
pub struct LaneScratch<const W: usize> {
    data: Data<Lanes<W>>,
    config: Configuration<Lanes<W>>,
    memory: ContactMemory<Lanes<W>>,
    reference: [Lanes<W>; N_JOINTS],
}

impl<const W: usize> LaneScratch<W> {
    /// Zeroed scratch, on the heap (tens of kB).
    pub fn new() -> Box<LaneScratch<W>> {
        let z = Lanes::<W>::ZERO;
        Box::new(LaneScratch {
            data: Data::default(),
            config: Configuration {
                base: Placement::identity(),
                base_twist: Motion::ZERO,
                q: [z; N_JOINTS],
                qd: [z; N_JOINTS],
            },
            memory: ContactMemory::default(),
            reference: [z; N_JOINTS],
        })
    }
}

/// Steps every `Some` lane by one physics step, as [`crate::physics::step::step`] would
/// alone, with the instruction set `isa` (see [`Isa::detect`]; one this CPU lacks runs the
/// baseline code); `None` lanes are idle (they compute a copy of the first busy lane and
/// write nothing). Returns each busy lane's result.
pub fn step_lanes<const W: usize>(
    model: &LaneModel<W>,
    lanes: &mut [Option<Lane<'_>>; W],
    scratch: &mut LaneScratch<W>,
    isa: Isa,
) -> [Option<Result<(), Error>>; W] {
    // An instruction set the CPU lacks runs the baseline code (same bits), so that no safe
    // call can execute an instruction this CPU does not have (`available` is a cached check).
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the guard checked that the CPU has AVX-512F.
        Isa::Avx512 if isa.available() => unsafe { step_avx512(model, lanes, scratch) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the guard checked that the CPU has AVX2.
        Isa::Avx2 if isa.available() => unsafe { step_avx2(model, lanes, scratch) },
        _ => step_generic(model, lanes, scratch),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn step_avx2<const W: usize>(
    model: &LaneModel<W>,
    lanes: &mut [Option<Lane<'_>>; W],
    scratch: &mut LaneScratch<W>,
) -> [Option<Result<(), Error>>; W] {
    step_generic(model, lanes, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn step_avx512<const W: usize>(
    model: &LaneModel<W>,
    lanes: &mut [Option<Lane<'_>>; W],
    scratch: &mut LaneScratch<W>,
) -> [Option<Result<(), Error>>; W] {
    step_generic(model, lanes, scratch)
}

#[inline(always)]
fn step_generic<const W: usize>(
    model: &LaneModel<W>,
    lanes: &mut [Option<Lane<'_>>; W],
    scratch: &mut LaneScratch<W>,
) -> [Option<Result<(), Error>>; W] {
    let mut results: [Option<Result<(), Error>>; W] = std::array::from_fn(|_| None);
    let Some(first) = lanes.iter().position(Option::is_some) else {
        return results;
    };
    let LaneScratch {
        data,
        config,
        memory,
        reference,
    } = scratch;
    let servos = pack(lanes, first, config, memory, reference);
    forward_kinematics_at(model, config, data);
    apply_contacts_at(model, memory, data);
    // The trunk wrenches go back as whole vectors (an idle lane keeps its value), so that the
    // ABA's vector loads of them are not fed by four scalar stores each.
    let e = &mut data.external_force[0];
    let mut trunk: [Force; W] = std::array::from_fn(|l| Force {
        ang: Vec3::new(e.ang.x.0[l], e.ang.y.0[l], e.ang.z.0[l]),
        lin: Vec3::new(e.lin.x.0[l], e.lin.y.0[l], e.lin.z.0[l]),
    });
    for (l, lane) in lanes.iter_mut().enumerate() {
        let Some(lane) = lane else { continue };
        let rot = Mat3::from_fn(|r, c| data.world_placement[0].rot[(r, c)].0[l]);
        apply_trunk_controls(
            lane.model,
            lane.state,
            lane.controls,
            &rot,
            &mut trunk[l],
            &mut lane.data.aid_torque,
        );
    }
    for k in 0..3 {
        e.ang[k] = Lanes(std::array::from_fn(|l| trunk[l].ang[k]));
        e.lin[k] = Lanes(std::array::from_fn(|l| trunk[l].lin[k]));
    }
    let tau = joint_torques_at(model, &config.q, &config.qd, reference, servos, data);
    let ok = aba_at(model, data, &tau);
    for (l, lane) in lanes.iter_mut().enumerate() {
        let Some(lane) = lane else { continue };
        unpack(data, l, &lane.state.contact, lane.data);
        results[l] = Some(if ok.get(l) {
            integrate(lane.model, lane.state, lane.data)
        } else {
            Err(Error::Diverged {
                time: lane.state.time,
            })
        });
    }
    results
}

/// Puts the busy lanes' configurations, contact memories (flags, and the anchors of the
/// points some lane has in contact) and joint references into the scratch; an idle lane gets
/// the first busy lane's (`first`). Returns the lanes' servo switches.
///
/// Each lane vector is assembled from the lanes' scalars and stored whole: stored lane by
/// lane, its first vector load (the kinematics, the contact test) would wait on a failed
/// store-to-load forward.
#[inline(always)]
fn pack<const W: usize>(
    lanes: &[Option<Lane<'_>>; W],
    first: usize,
    config: &mut Configuration<Lanes<W>>,
    memory: &mut ContactMemory<Lanes<W>>,
    reference: &mut [Lanes<W>; N_JOINTS],
) -> LaneMask<W> {
    let busy: [&Lane<'_>; W] = std::array::from_fn(|l| {
        lanes[l]
            .as_ref()
            .or(lanes[first].as_ref())
            .expect("a busy lane")
    });
    let c: [Configuration; W] = std::array::from_fn(|l| Configuration::of(busy[l].state));
    let gather = |f: &dyn Fn(usize) -> f64| Lanes(std::array::from_fn(f));
    for k in 0..9 {
        config.base.rot[k] = gather(&|l| c[l].base.rot[k]);
    }
    for k in 0..3 {
        config.base.trans[k] = gather(&|l| c[l].base.trans[k]);
        config.base_twist.ang[k] = gather(&|l| c[l].base_twist.ang[k]);
        config.base_twist.lin[k] = gather(&|l| c[l].base_twist.lin[k]);
    }
    for j in 0..N_JOINTS {
        config.q[j] = gather(&|l| c[l].q[j]);
        config.qd[j] = gather(&|l| c[l].qd[j]);
        reference[j] = gather(&|l| busy[l].controls.joint_reference[j]);
    }
    // Anchors are read only where a lane's memory is active (elsewhere a touchdown latches
    // the point itself, and a free point keeps its state's anchor, see `unpack`).
    for i in 0..N_CONTACTS {
        let active = LaneMask::from_bools(std::array::from_fn(|l| busy[l].state.contact.active[i]));
        memory.active[i] = active;
        if !Lanes::any(active) {
            continue;
        }
        let m = |l: usize| &busy[l].state.contact;
        memory.anchor[i][0] = gather(&|l| m(l).anchor[i][0]);
        memory.anchor[i][1] = gather(&|l| m(l).anchor[i][1]);
        memory.anchor_height[i] = gather(&|l| m(l).anchor_height[i]);
    }
    LaneMask::from_bools(std::array::from_fn(|l| busy[l].controls.servos))
}

/// Copies lane `l`'s step outputs from the lanes' data into `out`; `memory` is the lane's
/// contact memory before the step, which a point not in contact keeps (so only the points in
/// contact in this lane are copied from the lanes).
#[inline(always)]
fn unpack<const W: usize>(data: &Data<Lanes<W>>, l: usize, memory: &ContactMemory, out: &mut Data) {
    let v3 = |v: &Vec3<Lanes<W>>| Vec3::new(v.x.0[l], v.y.0[l], v.z.0[l]);
    let next = &data.contact_next;
    out.contact_next = *memory;
    out.contact_force = [Vec3::zeros(); N_CONTACTS];
    for i in 0..N_CONTACTS {
        // Read in place: copying the mask out by value, then indexing it by the run-time lane,
        // made the compiler store it to the stack and reload one word (a store-forwarding
        // stall per point).
        let active = next.active[i].0[l] != 0;
        out.contact_next.active[i] = active;
        if active {
            out.contact_force[i] = v3(&data.contact_force[i]);
            out.contact_next.anchor[i] = [next.anchor[i][0].0[l], next.anchor[i][1].0[l]];
            out.contact_next.anchor_height[i] = next.anchor_height[i].0[l];
        }
    }
    for j in 0..N_JOINTS {
        out.joint_torque[j] = data.joint_torque[j].0[l];
        out.joint_power[j] = data.joint_power[j].0[l];
        out.joint_acceleration[j] = data.joint_acceleration[j].0[l];
    }
    out.base_acceleration = Motion {
        ang: v3(&data.base_acceleration.ang),
        lin: v3(&data.base_acceleration.lin),
    };
}
