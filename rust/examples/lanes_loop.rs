//! Times the thesis trot's closed loop (CPG → IK → physics) for `N` environments, scalar one
//! after another against lock-step lanes, on one thread: `cargo run --release --example
//! lanes_loop [STEPS] [N] [ISA] [REPS]`
//! (ISA: only that backend, e.g. `baseline` under valgrind, which cannot run AVX; `none`: the
//! scalar path only; `all`: every backend). Runs are interleaved and the fastest of REPS kept. Prints ns per environment-step for each backend the CPU has and
//! checks that every backend ends in the same bits.

use std::time::Instant;

use quadgait::gait::closed_loop::{thesis_params, Walker};
use quadgait::gait::cpg::Gait;
use quadgait::gait::scenario::initial_state;
use quadgait::physics::lanes::{step_lanes, Isa, Lane, LaneModel, LaneScratch};
use quadgait::physics::model::Model;
use quadgait::{step, Controls, Data, State};

fn start(model: &Model, n: usize) -> Vec<(State, Walker, Data)> {
    let params = thesis_params(Gait::Trot);
    (0..n)
        .map(|i| {
            let s = initial_state(model, &params, i as u64, 0.01).expect("valid start");
            let w = Walker::new(model, params, Gait::Trot).expect("valid walker");
            (s, w, Data::default())
        })
        .collect()
}

fn scalar(model: &Model, envs: &mut [(State, Walker, Data)], steps: usize) {
    for (s, w, d) in envs.iter_mut() {
        for _ in 0..steps {
            let c = Controls::holding(w.joint_reference(), true);
            step(model, s, d, &c).expect("no divergence");
            w.cpg.step(model.dt());
            w.update_references(model);
        }
    }
}

fn lanes<const W: usize>(
    model: &Model,
    envs: &mut [(State, Walker, Data)],
    steps: usize,
    isa: Isa,
) {
    let lm = LaneModel::<W>::new(model);
    let mut scratch = LaneScratch::<W>::new();
    for chunk in envs.chunks_mut(W) {
        for _ in 0..steps {
            let controls: Vec<Controls> = chunk
                .iter()
                .map(|(_, w, _)| Controls::holding(w.joint_reference(), true))
                .collect();
            let mut it = chunk.iter_mut().zip(&controls);
            let mut group: [Option<Lane>; W] = std::array::from_fn(|_| {
                it.next().map(|((s, _, d), c)| Lane {
                    model,
                    state: s,
                    data: d,
                    controls: c,
                })
            });
            for r in step_lanes(&lm, &mut group, &mut scratch, isa)
                .into_iter()
                .flatten()
            {
                r.expect("no divergence");
            }
            for (_, w, _) in chunk.iter_mut() {
                w.cpg.step(model.dt());
                w.update_references(model);
            }
        }
    }
}

/// The fastest of `reps` interleaved runs of each backend (ns per env-step): on a shared
/// machine the minimum is the run least disturbed by other jobs.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(200);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(16);
    let only = args.get(3).filter(|o| o.as_str() != "all").cloned();
    let reps: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(15);
    let model = Model::thesis();
    let backends: Vec<(Isa, usize)> = [(Isa::Baseline, 4), (Isa::Avx2, 4), (Isa::Avx512, 8)]
        .into_iter()
        .filter(|(isa, _)| isa.available() && only.as_deref().is_none_or(|o| o == isa.name()))
        .collect();
    let mut best = vec![f64::INFINITY; backends.len() + 1];
    let mut same = vec![true; backends.len()];
    for _ in 0..reps {
        let mut reference = start(&model, n);
        let t = Instant::now();
        scalar(&model, &mut reference, steps);
        best[0] = best[0].min(t.elapsed().as_secs_f64());
        for (k, &(isa, w)) in backends.iter().enumerate() {
            let mut envs = start(&model, n);
            let t = Instant::now();
            if w == 8 {
                lanes::<8>(&model, &mut envs, steps, isa);
            } else {
                lanes::<4>(&model, &mut envs, steps, isa);
            }
            best[k + 1] = best[k + 1].min(t.elapsed().as_secs_f64());
            same[k] &= envs.iter().zip(&reference).all(|(a, b)| {
                a.0.q()
                    .iter()
                    .zip(b.0.q())
                    .all(|(x, y)| x.to_bits() == y.to_bits())
                    && a.0
                        .v()
                        .iter()
                        .zip(b.0.v())
                        .all(|(x, y)| x.to_bits() == y.to_bits())
            });
        }
    }
    let per = |t: f64| t * 1e9 / (steps * n) as f64;
    println!("scalar      {:8.1} ns per env-step", per(best[0]));
    for (k, &(isa, w)) in backends.iter().enumerate() {
        println!(
            "{:<8}x{w} {:8.1} ns per env-step  ({:.2}x scalar, same bits: {})",
            isa.name(),
            per(best[k + 1]),
            best[0] / best[k + 1],
            same[k]
        );
    }
}
