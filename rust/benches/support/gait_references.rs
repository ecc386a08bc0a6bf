//! Gait-like servo references shared by the step benches and the callgrind examples, so that
//! every measured loop drives the same motion.

use quadgait::physics::state::State;
use quadgait::Controls;

/// Diagonal pairs (FL+HR, FR+HL) alternately swing the hip forward and bend the knee and
/// ankle at 1.6 Hz: sets the hip2, knee and ankle references (rad) of `controls` for time
/// `t` (s) around the `standing` joint angles, so that contacts make and break.
pub fn set_gait_references(standing: &State, controls: &mut Controls, t: f64) {
    for l in 0..4 {
        let phase = 2.0 * std::f64::consts::PI * 1.6 * t
            + if l == 0 || l == 3 {
                0.0
            } else {
                std::f64::consts::PI
            };
        let lift = phase.sin().max(0.0);
        let j = 4 * l;
        controls.joint_reference[j + 1] =
            standing.joint_positions[j + 1] - 0.2 * phase.cos() - 0.3 * lift;
        controls.joint_reference[j + 2] = standing.joint_positions[j + 2] + 0.5 * lift;
        controls.joint_reference[j + 3] = standing.joint_positions[j + 3] - 0.2 * lift;
    }
}
