//! Physics-step throughput on one core (issue: ≥ 350 simulated s per wall s at the default
//! dt): standing, gait-like moving servo references (contacts make and break), and one ABA
//! call. Results are recorded in BENCHMARKS.md.

use criterion::{criterion_group, criterion_main, Criterion};
use quadgait::gait::pose::standing_state;
use quadgait::physics::dynamics::forward_dynamics;
use quadgait::physics::model::{Model, N_JOINTS};
use quadgait::{step, Controls, Data};
use std::hint::black_box;

#[path = "support/gait_references.rs"]
mod gait_references;
use gait_references::set_gait_references;

fn bench(c: &mut Criterion) {
    let model = Model::thesis();
    let standing = standing_state(&model, 0.5, 0.0).unwrap();

    c.bench_function("step_standing", |b| {
        let mut state = standing;
        let mut data = Data::default();
        let controls = Controls::holding(standing.joint_positions, false);
        b.iter(|| {
            step(&model, &mut state, &mut data, &controls).unwrap();
        })
    });

    c.bench_function("step_gait_like_references", |b| {
        let mut state = standing;
        let mut data = Data::default();
        let mut controls = Controls::holding(standing.joint_positions, true);
        let dt = model.dt();
        let mut k = 0u64;
        b.iter(|| {
            let t = k as f64 * dt;
            k += 1;
            set_gait_references(&standing, &mut controls, t);
            step(&model, &mut state, &mut data, &controls).unwrap();
        })
    });

    c.bench_function("aba", |b| {
        let mut data = Data::default();
        let tau = [1.0; N_JOINTS];
        b.iter(|| {
            black_box(forward_dynamics(&model, black_box(&standing), &tau, &mut data).unwrap())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
