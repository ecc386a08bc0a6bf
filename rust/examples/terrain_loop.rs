//! Runs the gait-like stepping of `benches/terrain.rs` on one terrain for a given number of
//! steps; with `valgrind --tool=callgrind` it counts instructions per step on the plane vs a
//! height field independently of machine noise. Usage: `terrain_loop {plane|rough|slope} N
//! [P]`, P the rough ground's RMS height in m (default 0.03) or the slope's angle in degrees
//! (default 10).

use quadgait::gait::pose::standing_state;
use quadgait::physics::model::Model;
use quadgait::physics::terrain::{GridExtent, TerrainSpec};
use quadgait::{step, Controls, Data};

#[path = "../benches/support/gait_references.rs"]
mod gait_references;
use gait_references::set_gait_references;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let param = args
        .get(3)
        .map(|s| s.parse::<f64>().expect("P is a number"));
    let spec = match args.get(1).map(String::as_str) {
        Some("rough") => TerrainSpec::Rough {
            rms: param.unwrap_or(0.03),
            correlation: 0.3,
            seed: 1,
        },
        Some("slope") => TerrainSpec::Slope {
            angle: param.unwrap_or(10.0).to_radians(),
            start: -5.0,
        },
        _ => TerrainSpec::Flat,
    };
    let steps: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let terrain = spec.build(&GridExtent::default()).expect("valid terrain");
    let model = Model::thesis().with_terrain(terrain);
    let standing = standing_state(&model, 0.5, 0.0).expect("valid stance");
    let mut state = standing;
    state.base_position.z += model.terrain.height(0.0, 0.0) + 0.1;
    let mut data = Data::default();
    let mut controls = Controls::holding(standing.joint_positions, true);
    for k in 0..steps {
        let t = k as f64 * model.dt();
        set_gait_references(&standing, &mut controls, t);
        step(&model, &mut state, &mut data, &controls).expect("no divergence");
    }
    println!(
        "x = {:.4} m, z = {:.4} m after {steps} steps",
        state.base_position.x, state.base_position.z
    );
}
