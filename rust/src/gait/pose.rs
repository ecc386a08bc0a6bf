//! Named postures: the nominal standing pose built from the CPG's nominal stance (§4.2) by the
//! closed-form leg inverse kinematics (§3.1).

use crate::error::{check_range, Error};
use crate::gait::cpg::{nominal_stance, FOOT_PITCH_TARGET};
use crate::gait::ik::{legs_ik, LegGeometry, FOOT_HALF_HEIGHT};
use crate::physics::model::{Model, N_JOINTS};
use crate::physics::spatial::Vec3;
use crate::physics::state::State;

/// Leg link lengths of `model` for the inverse kinematics.
pub fn leg_geometry(model: &Model) -> LegGeometry {
    let r = &model.params.robot;
    LegGeometry {
        thigh: r.thigh_length,
        shank: r.shank_length,
        foot: r.foot_length,
    }
}

/// Joint angles (rad, simulator order) that put every toe at the nominal stance target:
/// foot centred under the hip, soles `stance_height` (m) below the hips, feet flat, feet
/// `foot_spread` (m) outward of the hips.
pub fn stance_joint_angles(
    model: &Model,
    stance_height: f64,
    foot_spread: f64,
) -> Result<[f64; N_JOINTS], Error> {
    check_range("stance_height", stance_height, 0.3, 0.56)?;
    check_range("foot_spread", foot_spread, 0.0, 0.2)?;
    let geometry = leg_geometry(model);
    let targets = nominal_stance(stance_height, foot_spread);
    let solutions = legs_ik(&geometry, &targets, FOOT_PITCH_TARGET);
    Ok(std::array::from_fn(|j| solutions[j / 4].q[j % 4]))
}

/// The standing state: trunk level at the origin of x and y, hips `stance_height` above the
/// ground, joints at [`stance_joint_angles`], everything at rest, soles touching z = 0.
pub fn standing_state(model: &Model, stance_height: f64, foot_spread: f64) -> Result<State, Error> {
    let q = stance_joint_angles(model, stance_height, foot_spread)?;
    let hip_z = model.params.robot.hip_offset[2];
    let sole_gap = FOOT_HALF_HEIGHT - 0.5 * model.params.robot.foot_section[1];
    Ok(State {
        base_position: Vec3::new(0.0, 0.0, stance_height - hip_z - sole_gap),
        joint_positions: q,
        ..State::default()
    })
}
