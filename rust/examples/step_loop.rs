//! Runs a fixed number of standing physics steps; used with `valgrind --tool=callgrind` to
//! count instructions per step independently of machine noise.

use quadgait::gait::pose::standing_state;
use quadgait::physics::model::Model;
use quadgait::{step, Controls, Data};

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    let model = Model::thesis();
    let mut state = standing_state(&model, 0.5, 0.0).expect("valid stance");
    let mut data = Data::default();
    let controls = Controls::holding(state.joint_positions, true);
    for _ in 0..steps {
        step(&model, &mut state, &mut data, &controls).expect("standing does not diverge");
    }
    println!("z = {:.6} m after {steps} steps", state.base_position.z);
}
