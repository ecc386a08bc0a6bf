//! Times one environment's physics step, scalar against its legs in lanes, on one thread:
//! `cargo run --release --example legs_loop [STEPS] [REPS]`. Two loops: the standing robot
//! (the bare step holding the standing pose) and the thesis trot's closed loop (CPG → IK →
//! step, aid on). The layouts alternate and the fastest of REPS is kept (per thread CPU
//! time). Prints ns per step for each layout this CPU has and checks that every layout ends
//! in the scalar bits.

use std::time::Instant;

use quadgait::gait::closed_loop::{thesis_params, walk_step_in, Walker};
use quadgait::gait::cpg::Gait;
use quadgait::gait::pose::standing_state;
use quadgait::gait::scenario::initial_state;
use quadgait::physics::lanes::Isa;
use quadgait::physics::legs::{step_with, Layout};
use quadgait::physics::model::Model;
use quadgait::{Controls, Data, State};

fn stand(model: &Model, layout: Layout, steps: usize) -> (f64, State) {
    let mut s = standing_state(model, 0.5, 0.0).expect("valid stance");
    let c = Controls::holding(s.joint_positions, false);
    let mut d = Data::default();
    let t = Instant::now();
    for _ in 0..steps {
        step_with(layout, model, &mut s, &mut d, &c).expect("no divergence");
    }
    (t.elapsed().as_secs_f64(), s)
}

fn trot(model: &Model, layout: Layout, steps: usize) -> (f64, State) {
    let params = thesis_params(Gait::Trot);
    let mut s = initial_state(model, &params, 0, 0.005).expect("valid start");
    let mut w = Walker::new(model, params, Gait::Trot).expect("valid walker");
    let mut d = Data::default();
    let t = Instant::now();
    for _ in 0..steps {
        walk_step_in(layout, model, &mut s, &mut d, &mut w, true).expect("no divergence");
    }
    (t.elapsed().as_secs_f64(), s)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args.get(1).map_or(3000, |a| a.parse().expect("STEPS"));
    let reps: usize = args.get(2).map_or(9, |a| a.parse().expect("REPS"));
    let model = Model::thesis();
    let mut layouts = vec![Layout::Scalar];
    layouts.extend(
        [Isa::Baseline, Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|i| i.available())
            .map(Layout::Legs),
    );
    type Run = fn(&Model, Layout, usize) -> (f64, State);
    for (name, run) in [("stand", stand as Run), ("trot", trot as Run)] {
        let mut best = vec![f64::MAX; layouts.len()];
        let mut ends = vec![None; layouts.len()];
        for _ in 0..reps {
            for (k, layout) in layouts.iter().enumerate() {
                let (t, s) = run(&model, *layout, steps);
                best[k] = best[k].min(t);
                ends[k] = Some(s);
            }
        }
        let same = ends.iter().all(|e| e == &ends[0]);
        for (k, layout) in layouts.iter().enumerate() {
            println!(
                "{name:5} {:14} {:7.0} ns/step  {:5.2}x scalar",
                layout.name(),
                best[k] / steps as f64 * 1e9,
                best[0] / best[k]
            );
        }
        println!("{name:5} same bits: {same}");
    }
}
