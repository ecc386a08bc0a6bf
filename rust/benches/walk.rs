//! Closed-loop walking throughput on one core: the full step of [`walk_step`] (CPG, IK of
//! the four legs, servos, physics) against the bare physics step [`step`] replaying the very
//! same servo references on the very same trajectory, so that the difference is the
//! reference generation alone (target: the closed loop runs at >= 90 % of the bare rate).
//! Both restart from the same snapshot of a trot in its limit cycle every 2 s of simulated
//! time. Also the two parts of the reference generation on their own.

use criterion::{criterion_group, criterion_main, Criterion};
use quadgait::gait::closed_loop::{thesis_params, walk_step, Walker};
use quadgait::gait::cpg::Gait;
use quadgait::gait::scenario::initial_state;
use quadgait::physics::model::{Model, N_JOINTS};
use quadgait::{step, Controls, Data};
use std::hint::black_box;

/// Steps between restarts from the snapshot (2 s at the default dt).
const SEGMENT: usize = 2000;

fn bench(c: &mut Criterion) {
    let model = Model::thesis();
    let params = thesis_params(Gait::Trot);
    let mut state = initial_state(&model, &params, 0, 0.005).unwrap();
    let mut walker = Walker::new(&model, params, Gait::Trot).unwrap();
    let mut data = Data::default();
    // 6 s: past the start-up, in the limit cycle.
    for _ in 0..6000 {
        walk_step(&model, &mut state, &mut data, &mut walker, false).unwrap();
    }
    let (state0, walker0) = (state, walker);
    let mut references = Vec::with_capacity(SEGMENT);
    for _ in 0..SEGMENT {
        references.push(walker.joint_reference());
        walk_step(&model, &mut state, &mut data, &mut walker, false).unwrap();
    }

    c.bench_function("walk_step_trot", |b| {
        let (mut state, mut walker, mut k) = (state0, walker0, 0);
        let mut data = Data::default();
        b.iter(|| {
            if k == SEGMENT {
                (state, walker, k) = (state0, walker0, 0);
            }
            walk_step(&model, &mut state, &mut data, &mut walker, false).unwrap();
            k += 1;
        })
    });

    c.bench_function("step_replaying_trot_references", |b| {
        let (mut state, mut k) = (state0, 0);
        let mut data = Data::default();
        let mut controls = Controls::holding([0.0; N_JOINTS], false);
        b.iter(|| {
            if k == SEGMENT {
                (state, k) = (state0, 0);
            }
            controls.joint_reference = references[k];
            step(&model, &mut state, &mut data, &controls).unwrap();
            k += 1;
        })
    });

    c.bench_function("cpg_step", |b| {
        let mut walker = walker0;
        b.iter(|| walker.cpg.step(black_box(model.dt())))
    });

    c.bench_function("walker_update_references", |b| {
        let mut walker = walker0;
        b.iter(|| {
            walker.update_references(black_box(&model));
            black_box(walker.joint_reference())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
