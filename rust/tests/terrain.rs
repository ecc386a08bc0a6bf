//! Terrain physics: the plane path keeps its bits, a flat height field
//! equals the plane, and a servo-held robot on a slope holds below the friction angle and
//! slides at g (sin θ − μ cos θ) above it (with the Coulomb cone on).

use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use quadgait::gait::pose::standing_state;
use quadgait::physics::dynamics::forward_kinematics;
use quadgait::physics::model::{Model, ModelParams, N_BODIES, N_CONTACTS};
use quadgait::physics::state::{Data, State};
use quadgait::physics::step::{step, Controls};
use quadgait::physics::terrain::{GridExtent, HeightField, Terrain, TerrainSpec};

/// FNV-1a over the bits of every number of the state and of the contact forces.
fn fnv(state: &State, data: &Data) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    state
        .q()
        .iter()
        .chain(state.v().iter())
        .for_each(|x| eat(*x));
    state.contact.anchor.iter().flatten().for_each(|x| eat(*x));
    data.contact_force
        .iter()
        .flat_map(|f| f.iter())
        .for_each(|x| eat(*x));
    h
}

/// A lifted, rolled, sideways-moving start with servos tracking a moving reference: drop,
/// touchdowns, sliding and re-latching anchors on the plane.
fn plane_trajectory_hash() -> u64 {
    let model = Model::thesis();
    let mut s = standing_state(&model, 0.5, 0.0).unwrap();
    s.base_position.z += 0.05;
    s.base_orientation = nalgebra::UnitQuaternion::from_euler_angles(0.1, 0.05, 0.0);
    s.base_linear_velocity = nalgebra::Vector3::new(0.4, 0.3, 0.0);
    let reference = s.joint_positions;
    let mut data = Data::default();
    for k in 0..1500 {
        let mut r = reference;
        for (j, x) in r.iter_mut().enumerate() {
            *x += 0.2 * ((k as f64) * 0.01 + j as f64).sin();
        }
        let controls = Controls::holding(r, k % 2 == 0);
        step(&model, &mut s, &mut data, &controls).unwrap();
    }
    fnv(&s, &data)
}

/// The plane path's bits are pinned, so that no change moves every stored result unnoticed:
/// the hash below was printed by this trajectory once the step's sines, cosines, `atan2` and
/// rotation exponential became the polynomials of `physics::transcendental` (before that, at
/// a4260c4, it was the libm path's `0x446fa5ce347349a2`, unchanged by the terrain). A new hash
/// here means the stored results in `docs/results` must be regenerated with it.
#[test]
fn plane_path_keeps_its_bits() {
    assert_eq!(plane_trajectory_hash(), 0x37c5d44b4e810ad7);
}

fn flat_field() -> Terrain {
    let extent = GridExtent {
        x: [-2.0, 2.0],
        y: [-1.5, 1.5],
        spacing: 0.05,
    };
    Terrain::Field(Arc::new(HeightField::from_fn(&extent, |_, _| 0.0).unwrap()))
}

/// A flat height field gives the plane's trajectory. On it the normal is (−0, −0, 1) and the
/// interpolated height 0 exactly, so every operation of the surface path reduces exactly to
/// the plane's (products with ±0, additions of ±0), so the derived tolerance is zero: the
/// states must be equal, with and without the Coulomb cone.
#[test]
fn flat_height_field_equals_the_plane() {
    for cone in [false, true] {
        let mut p = ModelParams::default();
        p.contact.friction_cone = cone;
        let plane = Model::new(p).unwrap();
        let field = plane.clone().with_terrain(flat_field());
        let mut s0 = standing_state(&plane, 0.5, 0.0).unwrap();
        s0.base_position.z += 0.03;
        s0.base_linear_velocity = Vector3::new(0.3, -0.2, 0.0);
        let (mut a, mut b) = (s0, s0);
        let (mut da, mut db) = (Data::default(), Data::default());
        let controls = Controls::holding(s0.joint_positions, false);
        for _ in 0..1000 {
            step(&plane, &mut a, &mut da, &controls).unwrap();
            step(&field, &mut b, &mut db, &controls).unwrap();
        }
        assert_eq!(a.q(), b.q(), "cone {cone}");
        assert_eq!(a.v(), b.v(), "cone {cone}");
        assert_eq!(a.contact.anchor, b.contact.anchor, "cone {cone}");
        assert_eq!(da.contact_force, db.contact_force, "cone {cone}");
    }
}

/// The whole robot's centre-of-mass velocity, world frame, m/s.
fn com_velocity(model: &Model, s: &State) -> Vector3<f64> {
    let mut d = Data::default();
    forward_kinematics(model, s, &mut d);
    let mut p = Vector3::zeros();
    for i in 0..N_BODIES {
        let t = &d.velocity[i];
        let v = d.world_placement[i].rot * (t.lin + t.ang.cross(&model.com[i]));
        p += model.mass[i] * v;
    }
    p / model.total_mass
}

/// The standing robot tilted onto the inclined plane `h = tan θ (x − start)`, servos holding
/// its pose: every body rotated by `R_y(−θ)`, which maps world z onto the slope normal, so
/// the soles lie on the slope as they lay on the ground.
fn on_slope(theta: f64, mu: f64, cone: bool) -> (Model, State) {
    let start = -4.0;
    let mut p = ModelParams::default();
    p.contact.friction = mu;
    p.contact.friction_cone = cone;
    let extent = GridExtent {
        x: [-4.0, 3.0],
        y: [-1.5, 1.5],
        spacing: 0.05,
    };
    let terrain = TerrainSpec::Slope {
        angle: theta,
        start,
    }
    .build(&extent)
    .unwrap();
    let model = Model::new(p).unwrap().with_terrain(terrain);
    let mut s = standing_state(&model, 0.5, 0.0).unwrap();
    let r = UnitQuaternion::from_euler_angles(0.0, -theta, 0.0);
    s.base_position = r * s.base_position + Vector3::new(0.0, 0.0, -start * theta.tan());
    s.base_orientation = r;
    (model, s)
}

/// Steps `seconds` with the servos holding the standing pose of [`on_slope`].
fn run(model: &Model, s: &mut State, data: &mut Data, seconds: f64) {
    let stance = standing_state(model, 0.5, 0.0).unwrap().joint_positions;
    let controls = Controls::holding(stance, false);
    for _ in 0..(seconds / model.dt()).round() as usize {
        step(model, s, data, &controls).unwrap();
    }
}

/// Below the friction angle (μ = 0.5: 26.6°) on a 20° slope the robot holds. At rest the
/// viscous friction of eq. 3.18 vanishes, so the anchor springs alone carry the downhill
/// weight: `K_xy Σ d_i = M g sin θ` over the loaded sole points, i.e. a creep of
/// `M g sin θ / (N K_xy)` ≈ 0.4 mm for N = 16 points, and then no further motion. Checked: the
/// springs' sum carries the weight within 1 % (the rest is the residual damped vibration,
/// measured below 1e-4 m/s) and the COM moves < 1 µm in the last second, with and without
/// the cone cap; with it every loaded point is inside its cone (|f_t| ≤ μ f_n). Without it
/// the lightly loaded front points are not: eq. 3.19's spring ignores the cone.
#[test]
fn robot_on_a_slope_below_the_friction_angle_holds() {
    let (theta, mu) = (20f64.to_radians(), 0.5);
    for cone in [false, true] {
        let (model, mut s) = on_slope(theta, mu, cone);
        let mut data = Data::default();
        run(&model, &mut s, &mut data, 2.0);
        let c0 = s.base_position;
        run(&model, &mut s, &mut data, 1.0);
        let creep = (s.base_position - c0).norm();
        assert!(creep < 1e-6, "cone {cone}: COM crept {creep:e} m in 1 s");
        assert!(com_velocity(&model, &s).norm() < 1e-4);
        let n = Vector3::new(-theta.sin(), 0.0, theta.cos());
        let k = model.params.contact.slip_stiffness;
        let mut spring = Vector3::zeros();
        let mut loaded = 0;
        for i in 0..N_CONTACTS {
            if !s.contact.active[i] {
                continue;
            }
            loaded += 1;
            let f = data.contact_force[i];
            let fnorm = f.dot(&n);
            let ft = (f - fnorm * n).norm();
            if cone {
                assert!(ft <= mu * fnorm + 1e-9, "point {i}: |f_t| {ft} > μ f_n");
            }
            let a = s.contact.anchor[i];
            let d = data.contact_position[i] - Vector3::new(a[0], a[1], s.contact.anchor_height[i]);
            spring += -k * (d - d.dot(&n) * n);
        }
        let weight = model.total_mass * model.params.integrator.gravity;
        let downhill = weight * theta.sin();
        let along = spring.dot(&Vector3::new(theta.cos(), 0.0, theta.sin()));
        assert!(
            (along - downhill).abs() < 0.01 * downhill,
            "cone {cone}: springs carry {along} N of {downhill} N over {loaded} points"
        );
        let creep_bound = downhill / (loaded as f64 * k);
        println!("cone {cone}: {loaded} loaded points, mean anchor offset {creep_bound:.2e} m");
    }
}

/// Above the friction angle (μ = 0.5 on 35°), with the Coulomb cone, the robot slides at
/// `a = g (sin θ − μ cos θ)` = 1.609 m/s². Derivation of the tolerance: along the slope
/// `M a_t = M g sin θ − Σ|f_t|`, normal to it `Σ f_n = M (g cos θ + a_n)`. A sliding point
/// whose spring is dragged has `|f_t| = μ f_n` exactly, so `a_t = g sin θ − μ (g cos θ + a_n)`:
/// the error is `μ |ā_n|` (the mean normal acceleration over the window, from the penalty
/// bounce; measured) plus the deficit of points not at the cone. The latter is the time a
/// point needs after touchdown to stretch its spring to the cone, `μ f_n / (K_xy v)`, ≈ 1 step
/// at these loads: with all feet down throughout, below 1 % of the friction force, so the
/// tolerance is `μ |ā_n| + 0.01 μ g cos θ`. The regularisation ε of eq. 3.18 does not enter:
/// it only shifts the share between the viscous and the spring part of the capped force.
#[test]
fn robot_on_a_slope_above_the_friction_angle_slides_at_coulomb_acceleration() {
    let (theta, mu) = (35f64.to_radians(), 0.5);
    let g = 9.81;
    let (model, mut s) = on_slope(theta, mu, true);
    let mut data = Data::default();
    run(&model, &mut s, &mut data, 0.2);
    let (u, n) = (
        Vector3::new(theta.cos(), 0.0, theta.sin()),
        Vector3::new(-theta.sin(), 0.0, theta.cos()),
    );
    let v0 = com_velocity(&model, &s);
    let window = 0.5;
    run(&model, &mut s, &mut data, window);
    let v1 = com_velocity(&model, &s);
    let a_t = -(v1 - v0).dot(&u) / window;
    let a_n = (v1 - v0).dot(&n) / window;
    let expected = g * (theta.sin() - mu * theta.cos());
    let tol = mu * a_n.abs() + 0.01 * mu * g * theta.cos();
    println!("a = {a_t:.4} m/s² (expected {expected:.4}, tolerance {tol:.4}, ā_n = {a_n:.2e})");
    assert!(
        (a_t - expected).abs() <= tol,
        "a = {a_t}, expected {expected} ± {tol}"
    );
    // The thesis's eq. 3.19 without the cone: the anchor springs hold the robot anyway.
    let (model, mut s) = on_slope(theta, mu, false);
    let c0 = s.base_position;
    run(&model, &mut s, &mut data, 0.7);
    assert!((s.base_position - c0).norm() < 0.01);
}

/// A push is a force at the trunk's centre of mass: in free flight (no gravity, no ground
/// within reach) the whole robot's momentum changes by `F T`. Exact in continuous time; the
/// measured COM velocity uses the configuration at the end of each step, while semi-implicit
/// Euler updates the velocities with the one at its start, so the difference is O(dt) times
/// the legs' relative motion as the servos react to the acceleration `F/M` ≈ 1.3 m/s²:
/// allowed 0.1 % of `F T / M` (the measured is ~1e-4).
#[test]
fn push_changes_momentum_by_force_times_duration() {
    let mut p = ModelParams::default();
    p.integrator.gravity = 0.0;
    let model = Model::new(p).unwrap();
    let mut s = standing_state(&model, 0.5, 0.0).unwrap();
    s.base_position.z += 1.0;
    let mut data = Data::default();
    let mut controls = Controls::holding(s.joint_positions, false);
    controls.push_force = Vector3::new(120.0, -50.0, 0.0);
    let v0 = com_velocity(&model, &s);
    for _ in 0..100 {
        step(&model, &mut s, &mut data, &controls).unwrap();
    }
    let dv = com_velocity(&model, &s) - v0;
    let expected = controls.push_force * 0.1 / model.total_mass;
    assert!(
        (dv - expected).norm() < 1e-3 * expected.norm(),
        "Δv {dv:?} vs {expected:?}"
    );
}
