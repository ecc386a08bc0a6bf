//! Prints the episode summary of a few constant-action episodes (a quick look at the env).

use quadgait::batch::evaluate;
use quadgait::env::EnvConfig;

fn main() {
    for v in [0.05, 0.2, 0.4, 0.6] {
        for aid in [true, false] {
            let config = EnvConfig {
                target_velocity: (v, v),
                virtual_aid: aid,
                ..EnvConfig::default()
            };
            let actions = [-1.0, -1.0, 0.0, 0.0, -1.0, 1.0, 1.0, 1.0];
            let t = std::time::Instant::now();
            let out = evaluate(config, &actions, &[1, 2, 3, 4], 2).expect("valid");
            let wall = t.elapsed().as_secs_f64();
            for s in out {
                println!(
                    "v={v} aid={aid} fB={:.2} fE={:.1} V={:.3} fell={} t={:.2} CoT={:.2} wall/ep={:.3}",
                    s.fitness_balance, s.fitness_energy, s.mean_velocity, s.fell, s.simulated_time, s.cost_of_transport, wall / 4.0
                );
            }
        }
    }
}
