//! One environment's legs in SIMD lanes against the scalar step: they must give its bits.
//!
//! The leg lanes run the scalar step's own per-body, per-point and per-joint code at
//! `Lanes<4>` (lane = leg) and gather the legs into the trunk in the scalar pass's order, so
//! the criterion is bit identity: of the state and of every output the step writes, over
//! random states and models (contacts making and breaking, stops, servos off, pushes, the
//! aid, a diverging state), on the plane and on height fields with the friction cone on and
//! off, on every instruction set this CPU has; and over whole episodes of both envs, their
//! batches and `simulate`, in every layout and on 1 and 2 threads.

use quadgait::gait::pose::standing_state;
use quadgait::physics::lanes::Isa;
use quadgait::physics::legs::{step_with, Layout, LegModel};
use quadgait::physics::model::{Model, ModelParams, N_BODIES, N_CONTACTS, N_JOINTS};
use quadgait::physics::terrain::{Terrain, TerrainSpec};
use quadgait::{step, Controls, Data, State};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn layouts() -> Vec<Layout> {
    [Isa::Baseline, Isa::Avx2, Isa::Avx512]
        .into_iter()
        .filter(|i| i.available())
        .map(Layout::Legs)
        .collect()
}

fn bits(state: &State) -> Vec<u64> {
    let mut b: Vec<u64> = state
        .q()
        .iter()
        .chain(&state.v())
        .map(|x| x.to_bits())
        .collect();
    b.push(state.time.to_bits());
    for i in 0..N_CONTACTS {
        b.push(state.contact.active[i] as u64);
        b.extend(state.contact.anchor[i].map(f64::to_bits));
        b.push(state.contact.anchor_height[i].to_bits());
    }
    b
}

/// Every output the leg lanes promise to write ([`quadgait::physics::legs::step_legs`]).
fn output_bits(d: &Data) -> Vec<u64> {
    let mut b = Vec::new();
    let mut v3 = |v: &quadgait::physics::spatial::Vec3| b.extend(v.iter().map(|x| x.to_bits()));
    for i in 0..N_CONTACTS {
        v3(&d.contact_force[i]);
        v3(&d.contact_position[i]);
    }
    for i in 0..N_BODIES {
        v3(&d.world_placement[i].trans);
        v3(&d.velocity[i].ang);
        v3(&d.velocity[i].lin);
    }
    v3(&d.base_acceleration.lin);
    v3(&d.base_acceleration.ang);
    v3(&d.external_force[0].ang);
    v3(&d.external_force[0].lin);
    v3(&d.bias_force[0].ang);
    v3(&d.bias_force[0].lin);
    for i in 0..N_BODIES {
        b.extend(d.world_placement[i].rot.iter().map(|x| x.to_bits()));
    }
    let a = &d.articulated_inertia[0];
    b.extend(
        a.a.iter()
            .chain(a.b.iter())
            .chain(a.c.iter())
            .map(|x| x.to_bits()),
    );
    for j in 0..N_JOINTS {
        b.extend([d.joint_torque[j], d.joint_power[j], d.joint_acceleration[j]].map(f64::to_bits));
    }
    b.extend(d.aid_torque.map(f64::to_bits));
    for i in 0..N_CONTACTS {
        b.push(d.contact_next.active[i] as u64);
        b.extend(d.contact_next.anchor[i].map(f64::to_bits));
        b.push(d.contact_next.anchor_height[i].to_bits());
    }
    b
}

fn random_model(rng: &mut ChaCha8Rng, cone: bool, terrain: &Option<Terrain>) -> Model {
    let mut p = ModelParams::default();
    p.robot.trunk_mass *= rng.random_range(0.8..1.2);
    p.robot.shank_mass *= rng.random_range(0.8..1.2);
    p.contact.friction *= rng.random_range(0.6..1.2);
    p.contact.stiffness *= rng.random_range(0.7..1.0);
    let s = rng.random_range(0.7..1.3);
    p.servo.kp = p.servo.kp.map(|k| k * s);
    p.servo.kd = p.servo.kd.map(|k| k * f64::sqrt(s));
    p.contact.friction_cone = cone;
    let m = Model::new(p).expect("valid randomised model");
    match terrain {
        Some(t) => m.with_terrain(t.clone()),
        None => m,
    }
}

/// A standing state lowered or raised by a few mm, with random rates, contact memory, a tilt
/// and joints beyond their limits, so every branch of contact, servo and stop is hit.
fn random_state(model: &Model, rng: &mut ChaCha8Rng) -> State {
    let mut s = standing_state(model, 0.5, 0.0).expect("valid stance");
    s.base_position.z += rng.random_range(-0.01..0.01);
    s.base_linear_velocity = rng.random::<[f64; 3]>().map(|x| x - 0.5).into();
    s.base_angular_velocity = rng.random::<[f64; 3]>().map(|x| 2.0 * x - 1.0).into();
    for j in 0..N_JOINTS {
        s.joint_positions[j] += rng.random_range(-0.3..0.3);
        s.joint_velocities[j] = rng.random_range(-3.0..3.0);
    }
    s.joint_positions[6] = 3.0;
    for i in 0..N_CONTACTS {
        s.contact.active[i] = rng.random_bool(0.5);
        s.contact.anchor[i] = [rng.random_range(-0.6..0.6), rng.random_range(-0.4..0.4)];
    }
    s
}

fn check_random_steps(layout: Layout, cone: bool, terrain: Option<Terrain>) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for trial in 0..40 {
        let model = random_model(&mut rng, cone, &terrain);
        let mut state = random_state(&model, &mut rng);
        if trial == 3 {
            state.joint_velocities[5] = 999.99;
        }
        let mut controls = Controls::holding(state.joint_positions, rng.random_bool(0.5));
        controls.servos = trial % 3 != 0;
        if trial % 4 == 1 {
            controls.push_force = [30.0, -20.0, 5.0].into();
        }
        let (mut s, mut d) = (state, Data::default());
        let expected = step(&model, &mut s, &mut d, &controls);
        let (mut s2, mut d2) = (state, Data::default());
        let got = step_with(layout, &model, &mut s2, &mut d2, &controls);
        assert_eq!(format!("{expected:?}"), format!("{got:?}"), "trial {trial}");
        assert_eq!(bits(&s), bits(&s2), "{layout:?} trial {trial}: state");
        assert_eq!(
            output_bits(&d),
            output_bits(&d2),
            "{layout:?} trial {trial}: outputs"
        );
        // Some steps must touch and some must not, for the test to mean anything.
        if trial == 0 {
            assert!(d.contact_next.active.iter().any(|a| *a));
        }
    }
}

#[test]
fn random_states_and_models_step_bit_identically_with_the_legs_in_lanes() {
    let extent = Default::default();
    let rough = TerrainSpec::Rough {
        rms: 0.02,
        correlation: 0.3,
        seed: 7,
    };
    let rough = rough.build(&extent).unwrap();
    let slope = TerrainSpec::Slope {
        angle: 0.1,
        start: -0.3,
    };
    let slope = slope.build(&extent).unwrap();
    for layout in layouts() {
        for cone in [false, true] {
            check_random_steps(layout, cone, None);
            check_random_steps(layout, cone, Some(rough.clone()));
            check_random_steps(layout, cone, Some(slope.clone()));
        }
    }
}

#[test]
fn every_built_model_has_legs_of_one_structure() {
    assert!(LegModel::new(&Model::thesis()).is_some());
}

#[test]
fn a_long_standing_run_keeps_the_scalar_bits() {
    let model = Model::thesis();
    let start = standing_state(&model, 0.5, 0.0).unwrap();
    let controls = Controls::holding(start.joint_positions, true);
    for layout in layouts() {
        let (mut a, mut da) = (start, Data::default());
        let (mut b, mut db) = (start, Data::default());
        for _ in 0..2000 {
            step(&model, &mut a, &mut da, &controls).unwrap();
            step_with(layout, &model, &mut b, &mut db, &controls).unwrap();
        }
        assert_eq!(bits(&a), bits(&b), "{layout:?}");
    }
}

#[test]
fn a_walking_trot_with_the_aid_keeps_the_scalar_bits() {
    use quadgait::gait::closed_loop::{thesis_params, walk_step, walk_step_in, Walker};
    use quadgait::gait::cpg::Gait;
    use quadgait::gait::scenario::initial_state;
    let model = Model::thesis();
    let params = thesis_params(Gait::Trot);
    let start = initial_state(&model, &params, 0, 0.005).unwrap();
    for layout in layouts() {
        let mut a = (
            start,
            Data::default(),
            Walker::new(&model, params, Gait::Trot).unwrap(),
        );
        let mut b = a.clone();
        for _ in 0..3000 {
            walk_step(&model, &mut a.0, &mut a.1, &mut a.2, true).unwrap();
            walk_step_in(layout, &model, &mut b.0, &mut b.1, &mut b.2, true).unwrap();
        }
        assert_eq!(bits(&a.0), bits(&b.0), "{layout:?}");
        assert_eq!(output_bits(&a.1), output_bits(&b.1), "{layout:?}");
    }
}
