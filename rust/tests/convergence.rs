//! The default time step (`integrator.dt` = 1 ms) is chosen by convergence: halving it to
//! 0.5 ms must change the standing trunk height by < 0.5 mm and the rest pose of a passive
//! drop (final base height and orientation, mean joint angles) by < 1 %.
//!
//! Semi-implicit Euler is first order, so halving dt removes about half of the step's error:
//! the 1 ms → 0.5 ms change is about the whole remaining error at 1 ms. 0.5 mm is the scale of
//! the standing robot's static contact sink (M g / (16 K_z) = 0.61 mm); 1 % of the rest pose
//! is the scale below which a dropped robot's final posture is "the same". The numbers are
//! printed (`cargo test --release --test convergence -- --nocapture`).

use quadgait::gait::pose::standing_state;
use quadgait::physics::model::{Model, ModelParams, N_JOINTS, N_LEGS};
use quadgait::physics::state::{Data, State};
use quadgait::{step, Controls};

/// Stance height, m.
const STANCE_HEIGHT: f64 = 0.5;
/// Drop height of the soles, m (base at z = 0.5 + 0.5 m), servos off.
const DROP_HEIGHT: f64 = 0.5;
/// The two time steps compared, s.
const STEPS: [f64; 2] = [1e-3, 5e-4];

fn model_with_dt(dt: f64) -> Model {
    let mut p = ModelParams::default();
    p.integrator.dt = dt;
    Model::new(p).expect("valid parameters")
}

fn run(
    model: &Model,
    s: &mut State,
    controls: &Controls,
    seconds: f64,
    mut each: impl FnMut(&State),
) {
    let mut data = Data::default();
    for _ in 0..(seconds / model.dt()).round() as usize {
        step(model, s, &mut data, controls).expect("no divergence");
        each(s);
    }
}

/// Mean trunk height (m) over 1–3 s of standing with the servos holding the stance (the 1 s
/// settling period is justified in physics.rs: the slowest standing mode decays in ≈ 0.23 s).
fn standing_height(dt: f64) -> f64 {
    let model = model_with_dt(dt);
    let mut s = standing_state(&model, STANCE_HEIGHT, 0.0).expect("valid stance");
    let controls = Controls::holding(s.joint_positions, false);
    let (mut sum, mut n) = (0.0, 0usize);
    run(&model, &mut s, &controls, 3.0, |s| {
        if s.time > 1.0 {
            sum += s.base_position.z;
            n += 1;
        }
    });
    sum / n as f64
}

#[test]
fn halving_dt_changes_standing_height_by_less_than_half_a_millimetre() {
    let [coarse, fine] = STEPS.map(standing_height);
    let change = (coarse - fine).abs();
    eprintln!(
        "standing trunk height (mean over 1-3 s): {coarse:.9} m at 1 ms, {fine:.9} m at 0.5 ms, \
         change {change:.3e} m"
    );
    assert!(change < 5e-4, "standing height changed by {change} m");
}

/// Rest pose after a 3 s passive drop (at rest from ≈ 2.3 s on, see physics.rs).
fn drop_rest_pose(dt: f64) -> State {
    let model = model_with_dt(dt);
    let mut s = standing_state(&model, STANCE_HEIGHT, 0.0).expect("valid stance");
    s.base_position.z += DROP_HEIGHT;
    let controls = Controls {
        joint_reference: s.joint_positions,
        servos: false,
        aid: false,
        push_force: quadgait::physics::spatial::Vec3::zeros(),
        trunk_angles: None,
    };
    run(&model, &mut s, &controls, 3.0, |_| {});
    s
}

/// Mean angle of each joint kind (hip1, hip2, knee, ankle) over the four legs, rad.
fn mean_joint_angles(s: &State) -> [f64; 4] {
    std::array::from_fn(|k| {
        (0..N_LEGS)
            .map(|l| s.joint_positions[4 * l + k])
            .sum::<f64>()
            / N_LEGS as f64
    })
}

/// `[a, b, …]` in scientific notation.
fn exponents(xs: &[f64]) -> String {
    let items: Vec<String> = xs.iter().map(|x| format!("{x:.2e}")).collect();
    format!("[{}]", items.join(", "))
}

#[test]
fn halving_dt_changes_the_passive_drop_rest_pose_by_less_than_one_percent() {
    let [coarse, fine] = STEPS.map(drop_rest_pose);
    let height = (coarse.base_position.z - fine.base_position.z).abs() / fine.base_position.z;
    // Orientation: the rotation angle between the two rest orientations. The rest attitude
    // is nearly level (|roll|, |pitch| ≈ 2 mrad), so "1 % of the angle" would be a µrad
    // criterion; 1 % of a radian (0.01 rad = 0.57°) is the scale used for every angle that
    // sits near zero (also hip1 below, which is zero by left-right symmetry).
    let tilt = coarse.base_orientation.angle_to(&fine.base_orientation);
    let [mc, mf] = [mean_joint_angles(&coarse), mean_joint_angles(&fine)];
    let joints: [f64; 4] = std::array::from_fn(|k| (mc[k] - mf[k]).abs() / mf[k].abs().max(1.0));
    let (worst_joint, worst) = (0..N_JOINTS)
        .map(|j| {
            let (a, b) = (coarse.joint_positions[j], fine.joint_positions[j]);
            (j, (a - b).abs() / b.abs().max(1.0))
        })
        .fold((0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc });
    eprintln!(
        "drop rest pose 1 ms vs 0.5 ms: base height {:.6} / {:.6} m ({height:.2e} rel); \
         orientation differs by {tilt:.2e} rad (rpy {} / {}); mean joint angles \
         (hip1, hip2, knee, ankle) {mc:.5?} / {mf:.5?} rad, relative changes {}; \
         largest single-joint change {worst:.2e} (joint {worst_joint}: {:.5} / {:.5} rad)",
        coarse.base_position.z,
        fine.base_position.z,
        exponents(&coarse.roll_pitch_yaw()),
        exponents(&fine.roll_pitch_yaw()),
        exponents(&joints),
        coarse.joint_positions[worst_joint],
        fine.joint_positions[worst_joint],
    );
    assert!(height < 0.01, "base height changed by {height}");
    assert!(tilt < 0.01, "orientation changed by {tilt} rad");
    for (k, change) in joints.iter().enumerate() {
        assert!(
            *change < 0.01,
            "mean angle of joint kind {k} changed by {change}"
        );
    }
}
