//! One environment's physics step with its four legs in four SIMD lanes (`Lanes<4>`, lane
//! `l` = leg `l`), the trunk in scalar code.
//!
//! The robot is a trunk and four legs of the same shape (four bodies on four revolute joints,
//! 8 foot points and 2 knee points each), so the per-leg work of a step is four copies of one
//! computation: the kinematics of each leg's bodies, their contact points (eqs. 3.17–3.19),
//! the servo torques, the ABA's backward pass over each leg (each hip's articulated inertia
//! and bias force in the trunk frame) and its forward pass from the trunk's acceleration.
//! Those run in lanes; the trunk — its 8 contact points, the push and the walking aid, the sum
//! of the four legs' contributions, the 6×6 base solve, gravity and the integration — runs
//! once in scalar code ([`step_legs`]).
//!
//! **Same bits as the scalar step.** Each lane runs the scalar step's own per-body,
//! per-point and per-joint functions
//! ([`body_kinematics`](crate::physics::dynamics::body_kinematics),
//! [`contact_at`](crate::physics::contact::contact_at),
//! [`joint_torque`](crate::physics::servo::joint_torque),
//! [`articulate`](crate::physics::dynamics::articulate),
//! [`body_acceleration`](crate::physics::dynamics::body_acceleration)) at [`Lanes`], with the
//! trunk's placement, twist and acceleration splat into every lane; every lane operation is
//! the correctly rounded `f64` one, and the sines and cosines are the same polynomials
//! ([`crate::physics::transcendental`]). The trunk gathers the
//! legs in the scalar pass's order — its rigid inertia plus leg 3, then leg 2, 1, 0 — so every
//! sum is the same sum. Tested in `rust/tests/legs.rs`.
//!
//! Which step runs is a [`Layout`], chosen at run time ([`layout`]).

mod step;

pub use step::{step_legs, LegScratch};

use std::cell::RefCell;

use crate::error::Error;
use crate::physics::lanes::{layout_choice, Isa, LayoutChoice};
use crate::physics::model::{
    Model, FOOT_POINTS, KNEE_POINTS_START, N_BODIES, N_CONTACTS, N_LEGS, TRUNK_POINTS_START,
};
use crate::physics::real::Lanes;
use crate::physics::spatial::{OffsetKind, SpatialInertia, Vec3};
use crate::physics::state::{Data, State};
use crate::physics::step::{step, Controls};

/// Bodies (and joints) per leg: hip1 link, thigh, shank, foot.
pub const LEG_BODIES: usize = 4;
/// Contact points per leg: the foot's [`FOOT_POINTS`], then the knee's two.
pub const LEG_POINTS: usize = FOOT_POINTS + 2;

/// Four legs' values of one quantity, lane `l` = leg `l`.
pub type LegLanes = Lanes<N_LEGS>;

/// Body index of body `k` (0 hip1 link … 3 foot) of leg `l`; its joint is this minus one.
#[inline(always)]
pub fn leg_body(l: usize, k: usize) -> usize {
    1 + LEG_BODIES * l + k
}

/// Contact-point index of point `p` of leg `l` (`p` < [`FOOT_POINTS`]: foot corner `p`; else
/// knee point `p − FOOT_POINTS`).
#[inline(always)]
pub fn leg_point(l: usize, p: usize) -> usize {
    if p < FOOT_POINTS {
        FOOT_POINTS * l + p
    } else {
        KNEE_POINTS_START + 2 * l + (p - FOOT_POINTS)
    }
}

/// The leg body (0 … 3) carrying leg point `p`: the foot for its corners, the shank for the
/// knee points.
#[inline(always)]
pub fn leg_point_body(p: usize) -> usize {
    if p < FOOT_POINTS {
        3
    } else {
        2
    }
}

/// A model's per-leg numbers gathered in lanes (lane = leg), once per model: joint origins
/// (m, parent frame), spatial inertias (body frame), joint limits (rad) and contact points (m,
/// body frame), with the legs' shared structure (joint axes, offset kinds, enabled points).
/// The coefficients that are the same for every leg (servo gains, passive joint terms,
/// contact law, gravity) are read from the model at each step.
#[derive(Clone, Debug)]
pub struct LegModel {
    id: u64,
    axis: [usize; LEG_BODIES],
    kind: [OffsetKind; LEG_BODIES],
    joint_origin: [Vec3<LegLanes>; LEG_BODIES],
    inertia: [SpatialInertia<LegLanes>; LEG_BODIES],
    limits: [(LegLanes, LegLanes); LEG_BODIES],
    point: [Vec3<LegLanes>; LEG_POINTS],
    enabled: [bool; LEG_POINTS],
}

impl LegModel {
    /// The legs of `model` in lanes, or `None` if its legs do not share one structure (tree,
    /// axes, offset kinds, contact bodies, enabled points) or a point beyond the legs' is not
    /// on the trunk; every model [`Model::new`] builds has four legs of one structure.
    pub fn new(model: &Model) -> Option<LegModel> {
        let same = (0..N_LEGS).all(|l| {
            (0..LEG_BODIES).all(|k| {
                let (b, j) = (leg_body(l, k), leg_body(l, k) - 1);
                model.parent[b] == if k == 0 { 0 } else { b - 1 }
                    && model.joint_axis[j] == model.joint_axis[k]
                    && model.joint_offset_kind[j] == model.joint_offset_kind[k]
            }) && (0..LEG_POINTS).all(|p| {
                let i = leg_point(l, p);
                model.contact_body[i] == leg_body(l, leg_point_body(p))
                    && model.contact_enabled[i] == model.contact_enabled[leg_point(0, p)]
            })
        }) && (TRUNK_POINTS_START..N_CONTACTS).all(|i| model.contact_body[i] == 0)
            && N_BODIES == 1 + N_LEGS * LEG_BODIES;
        if !same {
            return None;
        }
        let lanes = |f: &dyn Fn(usize) -> f64| Lanes(std::array::from_fn(f));
        let vec = |f: &dyn Fn(usize) -> Vec3| {
            let v: [Vec3; N_LEGS] = std::array::from_fn(f);
            Vec3::new(lanes(&|l| v[l].x), lanes(&|l| v[l].y), lanes(&|l| v[l].z))
        };
        let mat = |m: &dyn Fn(usize) -> crate::physics::spatial::Mat3| {
            let v: [crate::physics::spatial::Mat3; N_LEGS] = std::array::from_fn(m);
            crate::physics::spatial::Mat3::from_fn(|r, c| lanes(&|l| v[l][(r, c)]))
        };
        Some(LegModel {
            id: model.id(),
            axis: std::array::from_fn(|k| model.joint_axis[k]),
            kind: std::array::from_fn(|k| model.joint_offset_kind[k]),
            joint_origin: std::array::from_fn(|k| vec(&|l| model.joint_origin[leg_body(l, k) - 1])),
            inertia: std::array::from_fn(|k| SpatialInertia {
                a: mat(&|l| model.inertia[leg_body(l, k)].a),
                b: mat(&|l| model.inertia[leg_body(l, k)].b),
                c: mat(&|l| model.inertia[leg_body(l, k)].c),
            }),
            limits: std::array::from_fn(|k| {
                (
                    lanes(&|l| model.joint_lower[leg_body(l, k) - 1]),
                    lanes(&|l| model.joint_upper[leg_body(l, k) - 1]),
                )
            }),
            point: std::array::from_fn(|p| vec(&|l| model.contact_point[leg_point(l, p)])),
            enabled: std::array::from_fn(|p| model.contact_enabled[leg_point(0, p)]),
        })
    }
}

/// How one environment's physics step runs. Every layout gives the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// [`crate::physics::step::step`], `f64`.
    Scalar,
    /// [`step_legs`]: the legs in four lanes, compiled for this instruction set.
    Legs(Isa),
}

impl Layout {
    /// `"scalar"` or `"legs-<instruction set>"`.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Scalar => "scalar",
            Layout::Legs(Isa::Baseline) => "legs-baseline",
            Layout::Legs(Isa::Avx2) => "legs-avx2",
            Layout::Legs(Isa::Avx512) => "legs-avx512",
        }
    }
}

/// The layout of an environment stepped alone (a `Simulator`, one env, `simulate`, and every
/// environment a batch steps alone) that the environment variables ask for:
/// `QUADGAIT_SIMD=off` is [`Layout::Scalar`]; otherwise `QUADGAIT_LAYOUT=legs` is
/// [`Layout::Legs`] with `QUADGAIT_SIMD`'s instruction set, `auto` (the default) likewise
/// where that is AVX2 or AVX-512 (with the baseline it is [`Layout::Scalar`]), and `envs`
/// (lanes across environments only) is [`Layout::Scalar`].
///
/// # Errors
/// [`Error::InvalidParameter`] naming the variable, for a value it does not take.
pub fn layout() -> Result<Layout, Error> {
    let backend = crate::physics::lanes::simd_backend()?;
    Ok(match (backend, layout_choice()?) {
        (crate::physics::lanes::Backend::Lanes(isa), LayoutChoice::Legs) => Layout::Legs(isa),
        // Two lanes per SSE2 instruction do not pay for the legs' packing (0.75–0.8× the
        // scalar step, `examples/legs_loop.rs`): `auto` puts the legs in lanes from AVX2 on.
        (crate::physics::lanes::Backend::Lanes(isa), LayoutChoice::Auto)
            if isa != Isa::Baseline =>
        {
            Layout::Legs(isa)
        }
        _ => Layout::Scalar,
    })
}

/// Each thread's gathered leg models (a few, most recent first) and scratch.
struct Cache {
    models: Vec<(u64, Option<Box<LegModel>>)>,
    scratch: Box<LegScratch>,
}

/// Models kept per thread: a batch stepping its environments alone on one thread
/// alternates between their (randomised) models.
const CACHED_MODELS: usize = 8;

thread_local! {
    static CACHE: RefCell<Option<Cache>> = const { RefCell::new(None) };
}

/// One physics step of `state` as [`crate::physics::step::step`] (same bits, same outputs in
/// `data`), in `layout`. The leg lanes gather `model`'s legs once per model
/// ([`Model::id`]) and thread; a model whose legs differ in structure runs the scalar step.
///
/// # Errors
/// As [`crate::physics::step::step`].
pub fn step_with(
    layout: Layout,
    model: &Model,
    state: &mut State,
    data: &mut Data,
    controls: &Controls,
) -> Result<(), Error> {
    let Layout::Legs(isa) = layout else {
        return step(model, state, data, controls);
    };
    CACHE.with(|cache| {
        let mut cache = cache.borrow_mut();
        let cache = cache.get_or_insert_with(|| Cache {
            models: Vec::with_capacity(CACHED_MODELS),
            scratch: LegScratch::new(),
        });
        let id = model.id();
        match cache.models.iter().position(|(i, _)| *i == id) {
            Some(0) => {}
            Some(k) => cache.models[..=k].rotate_right(1),
            None => {
                cache.models.truncate(CACHED_MODELS - 1);
                cache
                    .models
                    .insert(0, (id, LegModel::new(model).map(Box::new)));
            }
        }
        match &cache.models[0].1 {
            Some(legs) => {
                debug_assert_eq!(legs.id, id);
                step_legs(model, legs, &mut cache.scratch, state, data, controls, isa)
            }
            None => step(model, state, data, controls),
        }
    })
}
