//! The articulated-body algorithm against the mass-matrix solve `H⁻¹ (τ − b)` (both eq. 3.16),
//! on random states, and the free-floating conservation laws.

use nalgebra::{DVector, UnitQuaternion};
use quadgait::physics::dynamics::{
    bias_vector, forward_dynamics, forward_kinematics, kinetic_energy, mass_matrix, world_momentum,
};
use quadgait::physics::model::{Model, ModelParams, N_DOF, N_JOINTS};
use quadgait::physics::spatial::Vec3;
use quadgait::physics::state::{Data, State};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_state(rng: &mut ChaCha8Rng) -> State {
    let mut s = State {
        base_position: Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(0.0..1.0),
        ),
        base_orientation: UnitQuaternion::from_euler_angles(
            rng.random_range(-3.0..3.0),
            rng.random_range(-1.5..1.5),
            rng.random_range(-3.0..3.0),
        ),
        base_linear_velocity: Vec3::new(
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
        ),
        base_angular_velocity: Vec3::new(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
        ),
        ..State::default()
    };
    for j in 0..N_JOINTS {
        s.joint_positions[j] = rng.random_range(-1.5..1.5);
        s.joint_velocities[j] = rng.random_range(-5.0..5.0);
    }
    s
}

#[test]
fn aba_matches_mass_matrix_solve_on_200_random_states() {
    let model = Model::thesis();
    let mut data = Data::default();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let s = random_state(&mut rng);
        let mut tau = [0.0; N_JOINTS];
        for t in tau.iter_mut() {
            *t = rng.random_range(-100.0..100.0);
        }
        let a = forward_dynamics(&model, &s, &tau, &mut data).unwrap();
        let h = mass_matrix(&model, &s);
        let b = bias_vector(&model, &s);
        let mut gen = DVector::zeros(N_DOF);
        for j in 0..N_JOINTS {
            gen[6 + j] = tau[j];
        }
        let reference = h
            .cholesky()
            .expect("H is positive definite")
            .solve(&(gen - b));
        let rel = (DVector::from_row_slice(&a) - &reference).norm() / reference.norm().max(1.0);
        worst = worst.max(rel);
    }
    eprintln!("ABA vs H^-1(tau - b): worst relative error {worst:e}");
    assert!(worst <= 1e-8, "worst relative error {worst:e}");
}

#[test]
fn mass_matrix_is_symmetric_and_has_total_mass() {
    let model = Model::thesis();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let s = random_state(&mut rng);
    let h = mass_matrix(&model, &s);
    assert!((&h - h.transpose()).amax() < 1e-10);
    for k in 0..3 {
        assert!((h[(k, k)] - model.total_mass).abs() < 1e-10);
    }
}

/// Free floating, no gravity, no contact, no damping, zero torques: energy, linear and angular
/// momentum are invariants of the exact flow. Semi-implicit Euler is first order and
/// symplectic, so the energy error stays bounded and scales as O(dt): halving dt must roughly
/// halve the worst energy error over 2 s (ratio between 1.5 and 2.6 allows the O(dt²) part).
#[test]
fn free_floating_conserves_energy_and_momentum() {
    let run = |dt: f64| -> (f64, f64, f64) {
        let mut p = ModelParams::default();
        p.integrator.dt = dt;
        p.integrator.gravity = 0.0;
        p.servo.joint_damping = 0.0;
        p.servo.limit_stiffness = 0.0;
        p.servo.limit_damping = 0.0;
        let model = Model::new(p).unwrap();
        let mut s = State {
            base_position: Vec3::new(0.0, 0.0, 10.0),
            base_angular_velocity: Vec3::new(0.4, -0.3, 0.2),
            base_linear_velocity: Vec3::new(0.1, 0.2, -0.1),
            ..State::default()
        };
        for j in 0..N_JOINTS {
            s.joint_positions[j] = 0.3 * ((j as f64) * 0.7).sin();
            s.joint_velocities[j] = 1.0 * ((j as f64) * 1.3).cos();
        }
        let controls = quadgait::Controls {
            joint_reference: [0.0; N_JOINTS],
            servos: false,
            aid: false,
            push_force: quadgait::physics::spatial::Vec3::zeros(),
            trunk_angles: None,
        };
        let mut data = Data::default();
        forward_kinematics(&model, &s, &mut data);
        let e0 = kinetic_energy(&model, &data);
        let h0 = world_momentum(&model, &data);
        let (mut de, mut dl, mut da): (f64, f64, f64) = (0.0, 0.0, 0.0);
        let steps = (2.0 / dt).round() as usize;
        for _ in 0..steps {
            quadgait::step(&model, &mut s, &mut data, &controls).unwrap();
            forward_kinematics(&model, &s, &mut data);
            de = de.max((kinetic_energy(&model, &data) - e0).abs() / e0);
            let h = world_momentum(&model, &data);
            dl = dl.max((h.lin - h0.lin).norm() / h0.lin.norm());
            da = da.max((h.ang - h0.ang).norm() / h0.ang.norm());
        }
        (de, dl, da)
    };
    let (e1, l1, a1) = run(1e-3);
    let (e2, l2, a2) = run(5e-4);
    eprintln!(
        "relative drift over 2 s: dt=1ms energy {e1:e} linear momentum {l1:e} angular momentum {a1:e}; \
         dt=0.5ms {e2:e} {l2:e} {a2:e}"
    );
    for (name, coarse, fine) in [
        ("energy", e1, e2),
        ("linear momentum", l1, l2),
        ("angular momentum", a1, a2),
    ] {
        assert!(coarse < 0.01, "{name}: relative drift {coarse} at 1 ms");
        let ratio = coarse / fine;
        assert!(
            (1.5..2.6).contains(&ratio),
            "{name}: error ratio {ratio} is not first order"
        );
    }
}
