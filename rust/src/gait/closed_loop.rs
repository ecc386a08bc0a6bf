//! Closed-loop walking: CPG → inverse kinematics → joint servo references → dynamics, stepped
//! together at every physics step (thesis Chapter 4, Fig. 4.8).
//!
//! [`Walker::update_references`] turns the CPG's toe-tip targets (eqs. 4.1–4.3,
//! [`Cpg::toe_targets`], hip frames) into 16 servo reference angles with the closed-form leg
//! IK of §3.1 (eqs. 3.1–3.15, [`crate::gait::ik::leg_ik`]) at the foot pitch target `mu = 0`
//! ([`FOOT_PITCH_TARGET`]: the foot stays parallel to the trunk, so it lands flat when the
//! trunk is level). Each [`walk_step`] of `dt` (s) runs one physics step ([`crate::physics::step::step`]: contacts
//! eqs. 3.17–3.19, PD servos, optional walking aid eq. 5.3, dynamics eq. 3.16) with the
//! references of the CPG at the state's time `t`, which act during `[t, t + dt]` (consistent
//! with the explicit force evaluation of the step), then advances the CPG by the same `dt`
//! and recomputes the references for `t + dt`.
//!
//! [`Walker`] is `Copy` (a [`Cpg`] plus its last references and their diagnostics), so a GA
//! clones `(State, Walker)` pairs cheaply. Step frequency, height and size can be changed at
//! any time ([`Walker::set_params`], smoothed by the CPG's amplitude dynamics), the gait by
//! [`Cpg::set_gait`] (§4.3–4.4) and the §4.5 start-up hold by
//! [`Cpg::set_hold_until_locked`], all on [`Walker::cpg`].
//!
//! # Step size
//! [`CpgParams::step_size`] is the thesis's `B` of eq. 5.1 (`v = B f`): the trunk's advance
//! per cycle, the stance stroke being `duty_factor · B`. Read as the stroke instead, the §4.2
//! trot (0.2 m, 1.6 Hz, duty 0.5) asks for a peak fore-aft trunk acceleration of
//! `(stroke/2) (π f / duty)²` ≈ 10 m/s² (cosine stance profile, both stance legs in phase),
//! beyond the friction cone (μ = 0.8) and the 250 N·m hip torque limit: in that reading the
//! trot saturated hip2 17 % of the time, walked at 1.8 `B f` and changed speed by 3–11 % from
//! dt = 1 to 0.5 to 0.25 ms (irregular), while with `B` as the stride it walks at 1.17 `B f`
//! and converges in `dt` (`rust/tests/walk.rs`).
//!
//! Whole scripted runs (gait switches, parameter changes, [`crate::gait::scenario::simulate`])
//! live in [`crate::gait::scenario`].

use crate::error::Error;
use crate::gait::cpg::{Cpg, CpgError, CpgParams, Gait, FOOT_PITCH_TARGET};
use crate::gait::ik::{leg_fk, legs_ik};
use crate::gait::pose::leg_geometry;
use crate::gait::zmp_reference::{ZmpReference, ZmpReferenceParams};
use crate::physics::legs::{step_with, Layout};
use crate::physics::model::{Model, N_JOINTS, N_LEGS};
use crate::physics::spatial::Vec3;
use crate::physics::state::{Data, State};
use crate::physics::step::Controls;
use crate::physics::terrain::Terrain;

/// The thesis's manually tuned parameters of §4.2 for `gait`: [`CpgParams::CRAWL`] (0.025 m,
/// 0.1 m, 0.96 Hz, duty 0.75) for the crawl ([`Gait::Walk`]), [`CpgParams::TROT`] (0.05 m,
/// 0.2 m, 1.6 Hz, duty 0.5) for every other gait.
pub fn thesis_params(gait: Gait) -> CpgParams {
    if gait == Gait::Walk {
        CpgParams::CRAWL
    } else {
        CpgParams::TROT
    }
}

/// Converts a CPG parameter error into the crate's [`Error::InvalidParameter`].
pub(crate) fn cpg_error(e: CpgError) -> Error {
    let open = if e.min_exclusive { '(' } else { '[' };
    let unit = if e.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", e.unit)
    };
    Error::invalid(
        e.parameter,
        e.value,
        &format!("a finite number in {open}{}, {}]{unit}", e.min, e.max),
    )
}

/// The CPG-driven reference generator of Fig. 4.8 with the outputs of its last update.
///
/// `Copy`: 4 oscillators and a few arrays, no heap.
#[derive(Clone, Copy, Debug)]
pub struct Walker {
    /// The oscillator network (eqs. 4.1–4.3). Change gait or the §4.5 hold on it at any time;
    /// the references follow from the next [`walk_step`] (or [`Walker::update_references`]).
    pub cpg: Cpg,
    toe_targets: [[f64; 3]; N_LEGS],
    clamped: [bool; N_LEGS],
    joint_reference: [f64; N_JOINTS],
    /// Residual toe offsets added to the CPG's targets before the IK ([`Walker::set_toe_offsets`]).
    toe_offsets: Option<[[f64; 3]; N_LEGS]>,
    /// The hybrid CPG–ZMP reference's CoM correction ([`Walker::set_zmp_reference`]); `None`:
    /// the pure CPG.
    zmp: Option<ZmpReference>,
}

impl Walker {
    /// A walker for `gait` with validated `params` (CPG initial state as documented on
    /// [`Cpg`]), its references already computed for `model`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad CPG parameter.
    pub fn new(model: &Model, params: CpgParams, gait: Gait) -> Result<Walker, Error> {
        let cpg = Cpg::new(params, gait).map_err(cpg_error)?;
        let mut walker = Walker {
            cpg,
            toe_targets: [[0.0; 3]; N_LEGS],
            clamped: [false; N_LEGS],
            joint_reference: [0.0; N_JOINTS],
            toe_offsets: None,
            zmp: None,
        };
        walker.update_references(model);
        Ok(walker)
    }

    /// Replaces the CPG parameters ([`Cpg::set_params`]): frequency acts at once on eq. 4.1,
    /// step height/size, stance height, spread and duty factor move there smoothly.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the bad parameter; the old ones are kept.
    pub fn set_params(&mut self, params: CpgParams) -> Result<(), Error> {
        self.cpg.set_params(params).map_err(cpg_error)
    }

    /// Sets (or with `None` clears) a residual offset per leg (m, each leg's hip frame, leg
    /// order), added to the CPG's toe target before the IK from the next
    /// [`Walker::update_references`] on. Without offsets the targets are the CPG's, bit for
    /// bit (an offset of zero would turn a `-0.0` coordinate into `+0.0`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `toe_offsets[leg][axis]` if an entry is not finite;
    /// the old offsets are kept.
    pub fn set_toe_offsets(&mut self, offsets: Option<[[f64; 3]; N_LEGS]>) -> Result<(), Error> {
        if let Some(o) = &offsets {
            for (leg, xyz) in o.iter().enumerate() {
                for (axis, v) in xyz.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(Error::invalid(
                            &format!("toe_offsets[{leg}][{axis}]"),
                            v,
                            "a finite number (m)",
                        ));
                    }
                }
            }
        }
        self.toe_offsets = offsets;
        Ok(())
    }

    /// The residual toe offsets in use (m, hip frames), if any.
    pub fn toe_offsets(&self) -> Option<[[f64; 3]; N_LEGS]> {
        self.toe_offsets
    }

    /// Recomputes the servo references from the CPG's current toe targets (plus the residual
    /// offsets, if set): per leg, `leg_ik(toe_target, mu = 0)` (eqs. 3.1–3.15, the four legs
    /// solved together by [`legs_ik`]), each angle then clipped to the model's joint limits.
    /// A leg is flagged in [`Walker::clamped`] when its target was outside the IK workspace
    /// or an angle had to be clipped.
    pub fn update_references(&mut self, model: &Model) {
        self.toe_targets = self.cpg.toe_targets();
        if let Some(zmp) = &mut self.zmp {
            let [sx, sy] = zmp.update(&self.cpg);
            for target in self.toe_targets.iter_mut() {
                target[0] -= sx;
                target[1] -= sy;
            }
        }
        if let Some(offsets) = &self.toe_offsets {
            for (target, offset) in self.toe_targets.iter_mut().zip(offsets) {
                for (t, o) in target.iter_mut().zip(offset) {
                    *t += o;
                }
            }
        }
        let solutions = legs_ik(&leg_geometry(model), &self.toe_targets, FOOT_PITCH_TARGET);
        for (l, sol) in solutions.iter().enumerate() {
            let mut clamped = sol.clamped;
            for (k, &q) in sol.q.iter().enumerate() {
                let j = 4 * l + k;
                let clipped = q.clamp(model.joint_lower[j], model.joint_upper[j]);
                clamped |= clipped != q;
                self.joint_reference[j] = clipped;
            }
            self.clamped[l] = clamped;
        }
    }

    /// Turns the hybrid CPG–ZMP reference on with `params` (its carts at rest on the nominal
    /// motion, its preview filled at the next update) or, with `None`, off: every toe target
    /// is then shifted by minus the LIPM's CoM correction in the trunk frame before the IK
    /// ([`crate::gait::zmp_reference`]). The references change from the next
    /// [`Walker::update_references`].
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming a bad parameter; the walker is unchanged.
    pub fn set_zmp_reference(&mut self, params: Option<ZmpReferenceParams>) -> Result<(), Error> {
        self.zmp = match params {
            Some(p) => {
                let mut z = ZmpReference::new(p)?;
                z.start_at(self.cpg.time());
                Some(z)
            }
            None => None,
        };
        Ok(())
    }

    /// Gives the hybrid reference (on) the parameters `params`, keeping its carts' state:
    /// nothing changes when they are the ones in use ([`ZmpReference::retune`]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming a bad parameter, or `reference` when the hybrid is
    /// off; the walker is unchanged.
    pub fn tune_zmp_reference(&mut self, params: ZmpReferenceParams) -> Result<(), Error> {
        match &mut self.zmp {
            Some(z) => z.retune(params),
            None => Err(Error::invalid(
                "reference",
                "\"cpg\"",
                "\"cpg_zmp\" for the hybrid's parameters",
            )),
        }
    }

    /// The hybrid reference, if on: its ZMP reference and CoM correction (trunk frame, m).
    pub fn zmp_reference(&self) -> Option<&ZmpReference> {
        self.zmp.as_ref()
    }

    /// Toe-tip targets of the last update, m, each leg's hip frame (origin at the hip joint,
    /// axes parallel to the trunk), leg order FL, FR, HL, HR.
    pub fn toe_targets(&self) -> [[f64; 3]; N_LEGS] {
        self.toe_targets
    }

    /// Per leg, whether the last update could not meet its target exactly (IK workspace or
    /// joint limit, see [`Walker::update_references`]).
    pub fn clamped(&self) -> [bool; N_LEGS] {
        self.clamped
    }

    /// Servo reference angles of the last update, rad, simulator joint order.
    pub fn joint_reference(&self) -> [f64; N_JOINTS] {
        self.joint_reference
    }
}

/// One closed-loop step of `model.dt()`: one physics step with the servos holding the
/// walker's current references and the walking aid (§5.4.1) as `aid`, then the CPG advanced
/// by `dt` and the references recomputed ([`Walker::update_references`]). The walker's
/// outputs therefore always belong to its CPG's current time, which stays equal to
/// `state.time` when both start together; a change made on [`Walker::cpg`] reaches the
/// servos at the next step (or at once after an explicit `update_references`).
///
/// # Errors
/// [`Error::Diverged`] from [`crate::physics::step::step`]; the state and the walker are then left as
/// they were before the step.
pub fn walk_step(
    model: &Model,
    state: &mut State,
    data: &mut Data,
    walker: &mut Walker,
    aid: bool,
) -> Result<(), Error> {
    walk_step_in(Layout::Scalar, model, state, data, walker, aid)
}

/// [`walk_step`] with its physics step in `layout` (same bits in every layout).
///
/// # Errors
/// As [`walk_step`].
pub fn walk_step_in(
    layout: Layout,
    model: &Model,
    state: &mut State,
    data: &mut Data,
    walker: &mut Walker,
    aid: bool,
) -> Result<(), Error> {
    let controls = Controls::holding(walker.joint_reference, aid);
    step_with(layout, model, state, data, &controls)?;
    walker.cpg.step(model.dt());
    walker.update_references(model);
    Ok(())
}

/// World-frame toe-tip positions (m), leg order: the point `foot_length` along the foot's x
/// axis from the ankle, the point the IK targets. Needs
/// [`crate::physics::dynamics::forward_kinematics`] of the state of interest in `data`.
pub fn toe_positions_world(model: &Model, data: &Data) -> [[f64; 3]; N_LEGS] {
    let toe = Vec3::new(model.params.robot.foot_length, 0.0, 0.0);
    std::array::from_fn(|l| {
        let p = data.world_placement[4 * l + 4].point(&toe);
        [p.x, p.y, p.z]
    })
}

/// Actual toe-tip positions (m) in each leg's hip frame, from the joint angles by the leg
/// forward kinematics (inverse of eqs. 3.1–3.15): directly comparable with
/// [`Walker::toe_targets`].
pub fn toe_positions_hip(model: &Model, state: &State) -> [[f64; 3]; N_LEGS] {
    let geometry = leg_geometry(model);
    std::array::from_fn(|l| {
        let q = &state.joint_positions;
        leg_fk(
            &geometry,
            [q[4 * l], q[4 * l + 1], q[4 * l + 2], q[4 * l + 3]],
        )
        .0
    })
}

/// When a run counts as fallen: the trunk tilts too far or sinks too low. Checked after
/// every physics step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FallCriterion {
    /// Largest allowed |roll| and |pitch| of the trunk (Z-Y-X Euler angles of §5.4.1), rad.
    /// Default 0.5 rad (29°): an order of magnitude above the few-degree body angles of
    /// Figs. 4.9–4.10, and beyond it a 1.2 m trunk has a corner 0.3 m lower than level.
    pub max_tilt: f64,
    /// Smallest allowed height of the trunk centre (the hip plane) above the ground, m.
    /// Default 0.25 m: half the 0.5 m standing height, i.e. the legs have buckled.
    pub min_height: f64,
}

impl Default for FallCriterion {
    fn default() -> Self {
        FallCriterion {
            max_tilt: 0.5,
            min_height: 0.25,
        }
    }
}

impl FallCriterion {
    /// Whether `state` meets the criterion for a fall (trunk height above z = 0).
    pub fn has_fallen(&self, state: &State) -> bool {
        self.fallen(state.roll_pitch_yaw(), state.base_position.z)
    }

    /// Whether a trunk at `angles` (roll, pitch, yaw, rad) and `height` (m) has fallen.
    fn fallen(&self, [roll, pitch, _]: [f64; 3], height: f64) -> bool {
        // Written so that a NaN counts as fallen.
        !(roll.abs() <= self.max_tilt && pitch.abs() <= self.max_tilt && height >= self.min_height)
    }

    /// [`FallCriterion::has_fallen`] on `terrain`: the trunk height counts above the ground
    /// under the trunk centre (on the plane, exactly `has_fallen`).
    pub fn has_fallen_on(&self, state: &State, terrain: &Terrain) -> bool {
        self.has_fallen_at(state.roll_pitch_yaw(), state, terrain)
    }

    /// [`FallCriterion::has_fallen_on`] with the state's `angles` (`state.roll_pitch_yaw()`)
    /// already computed by the caller.
    pub fn has_fallen_at(&self, angles: [f64; 3], state: &State, terrain: &Terrain) -> bool {
        let p = &state.base_position;
        match terrain {
            Terrain::Plane => self.fallen(angles, p.z),
            Terrain::Field(f) => self.fallen(angles, p.z - f.height(p.x, p.y)),
        }
    }
}
