//! Driver of the per-stage cost model (`scripts/cost_model.sh`): runs a steady
//! closed-loop trot (or crawl) of `QuadTrot-v0`'s Rust core ([`QuadTrotEnv::step_physical`], the
//! very code the Python env, `make_vec` and `evaluate` run) or a standing robot on the bare
//! physics step, with the measured steps inside one `#[inline(never)]` function
//! (`measured_walk` / `measured_stand`) so that `valgrind --tool=callgrind
//! --collect-atstart=no --toggle-collect='*measured_*'` counts exactly those steps and nothing
//! of the start-up or warm-up. The stages are attributed afterwards from callgrind's per-instruction counts
//! (`--dump-instr=yes`) and the DWARF inline chains of the instructions, so the production
//! code is measured as compiled (fully inlined), not re-composed here.
//!
//! Usage: `cost_model {trot|crawl|stand|lanes} {plane|rough} STEPS` (STEPS a multiple of the
//! 250-step decision for `trot` and `crawl`). `crawl` is the same env with the thesis crawl
//! ([`Gait::Walk`], [`CpgParams::CRAWL`], its 0.025 m and 0.96 Hz as the action and the
//! command `B f` = 0.096 m/s of eq. 5.1): four distinct leg phases, where the trot has two
//! pairs of legs in phase. Prints the active contact points per step (mean, min, max) of the
//! measured steps, counted on a bit-identical replica run outside the measured function
//! (checked against the env's final state).
//!
//! `cost_model time {plane|rough} REPEATS` (not under valgrind) times, natively, each stage
//! that is a public function (on the trot's states after the warm-up) and the whole step,
//! walk step and env step, as the minimum over REPEATS of the mean over a 2000-step window,
//! and the core's clock from a chain of dependent integer additions (1 cycle each), so that
//! the stages' times can be set against their cycle bounds. Wall-clock figures on a shared
//! machine: quote the minimum, and the instruction counts for anything finer.

#[path = "cost_model/timing.rs"]
mod timing;

use std::hint::black_box;
use std::sync::Arc;

use quadgait::gait::closed_loop::walk_step;
use quadgait::gait::cpg::{CpgParams, Gait};
use quadgait::gait::pose::standing_state;
use quadgait::physics::lanes::{Backend, Isa};
use quadgait::physics::model::{KNEE_POINTS_START, N_CONTACTS, TRUNK_POINTS_START};
use quadgait::physics::terrain::TerrainSpec;
use quadgait::task::common::{normalize, step_envs, Env, LaneCache, Units};
use quadgait::task::quadtrot::{QuadTrotConfig, QuadTrotEnv};
use quadgait::{step, Controls, Data, Model, State};

/// Warm-up before the measured steps, in 250-step decisions (3 s: past the start-up hold and
/// the amplitude transients, in the trot's limit cycle).
pub(crate) const WARMUP_DECISIONS: usize = 12;
/// The constant action, physical units: the thesis trot of §4.2 (step height 0.05 m, step
/// frequency 1.6 Hz; the step size follows from eq. 5.1 and the commanded 0.2 m/s).
pub(crate) const TROT_ACTION: [f64; 2] = [0.05, 1.6];
/// The constant action of `crawl`, physical units: the thesis crawl of §4.2.
const CRAWL_ACTION: [f64; 2] = [0.025, 0.96];

#[inline(never)]
fn measured_walk(env: &mut QuadTrotEnv, action: &[f64; 2], decisions: usize) -> f64 {
    let mut reward = 0.0;
    for _ in 0..decisions {
        reward += env
            .step_physical(black_box(action))
            .expect("the thesis gait runs")
            .reward;
    }
    reward
}

#[inline(never)]
fn measured_lanes(
    envs: &mut [QuadTrotEnv],
    action: &[f64],
    decisions: usize,
    cache: &mut LaneCache,
) -> f64 {
    let mut reward = 0.0;
    for _ in 0..decisions {
        let mut group: Vec<(&mut QuadTrotEnv, &[f64])> =
            envs.iter_mut().map(|e| (e, black_box(action))).collect();
        let steps = step_envs(&mut group, Backend::Lanes(Isa::Baseline), cache)
            .expect("the thesis gait runs");
        reward += steps.iter().map(|s| s.reward).sum::<f64>();
    }
    reward
}

#[inline(never)]
fn measured_stand(
    model: &Model,
    state: &mut State,
    data: &mut Data,
    controls: &Controls,
    n: usize,
) {
    for _ in 0..n {
        step(model, state, data, black_box(controls)).expect("standing does not diverge");
    }
}

/// Mean, min and max number of active contact points over the steps of a run, and which
/// points were ever active.
struct ContactCount {
    sum: usize,
    steps: usize,
    min: usize,
    max: usize,
    ever: [bool; N_CONTACTS],
}

impl ContactCount {
    fn new() -> ContactCount {
        ContactCount {
            sum: 0,
            steps: 0,
            min: N_CONTACTS,
            max: 0,
            ever: [false; N_CONTACTS],
        }
    }

    fn add(&mut self, state: &State) {
        let n = state.contact.active.iter().filter(|&&a| a).count();
        self.sum += n;
        self.steps += 1;
        self.min = self.min.min(n);
        self.max = self.max.max(n);
        for (e, &a) in self.ever.iter_mut().zip(&state.contact.active) {
            *e |= a;
        }
    }

    fn report(&self) {
        println!(
            "active contact points per step: mean {:.2}, min {}, max {} of {N_CONTACTS} ({} steps)",
            self.sum as f64 / self.steps as f64,
            self.min,
            self.max,
            self.steps
        );
        let ever = |r: std::ops::Range<usize>| self.ever[r].iter().filter(|&&e| e).count();
        println!(
            "points ever active: {} of {KNEE_POINTS_START} foot, {} of 8 knee, {} of 8 trunk",
            ever(0..KNEE_POINTS_START),
            ever(KNEE_POINTS_START..TRUNK_POINTS_START),
            ever(TRUNK_POINTS_START..N_CONTACTS)
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: cost_model {trot|crawl|stand|lanes} {plane|rough} STEPS";
    let mode = args.get(1).map(String::as_str).expect(usage);
    let terrain = match args.get(2).map(String::as_str) {
        Some("plane") => TerrainSpec::Flat,
        // The rough ground of the terrain benchmark (BENCHMARKS.md).
        Some("rough") => TerrainSpec::Rough {
            rms: 0.03,
            correlation: 0.3,
            seed: 1,
        },
        _ => panic!("{usage}"),
    };
    let steps: usize = args.get(3).and_then(|s| s.parse().ok()).expect(usage);
    let mut config = QuadTrotConfig {
        terrain,
        ..QuadTrotConfig::default()
    };
    if mode == "crawl" {
        let p = CpgParams::CRAWL;
        let command = p.step_size * p.step_frequency;
        config = QuadTrotConfig {
            gait: Gait::Walk,
            cpg: p,
            target_velocity: (command, command),
            ..config
        };
    }
    let model = Arc::new(config.build_model().expect("valid model"));
    match mode {
        "trot" => walk(config, model, steps, &TROT_ACTION, "trot"),
        "crawl" => walk(config, model, steps, &CRAWL_ACTION, "crawl"),
        "stand" => stand(&model, steps),
        "lanes" => lanes(config, model, steps),
        "time" => timing::run(config, model, steps),
        _ => panic!("{usage}"),
    }
}

fn walk(config: QuadTrotConfig, model: Arc<Model>, steps: usize, action: &[f64; 2], name: &str) {
    let decision = config.physics_steps;
    assert!(
        steps.is_multiple_of(decision)
            && WARMUP_DECISIONS + steps / decision <= config.episode_steps,
        "STEPS must be a multiple of {decision} within one episode"
    );
    let mut env = QuadTrotEnv::new(Arc::new(config), model).expect("valid env");
    env.reset(0);
    for _ in 0..WARMUP_DECISIONS {
        env.step_physical(action).expect("warm-up runs");
    }
    // The replica: what `QuadTrotEnv::step_in` does per decision without pushes (set the CPG
    // parameters, then `walk_step` per physics step), counting contacts after every step.
    let params = env.decode_action(action, Units::Physical).cpg;
    let aid = env.config().virtual_aid;
    let (mut state, mut walker, mut data) = (*env.state(), *env.walker(), env.data().clone());
    let mut count = ContactCount::new();
    for k in 0..steps {
        if k % decision == 0 {
            walker.set_params(params).expect("valid parameters");
        }
        walk_step(env.model(), &mut state, &mut data, &mut walker, aid).expect("gait runs");
        count.add(&state);
    }
    let reward = measured_walk(&mut env, action, steps / decision);
    assert!(
        *env.state() == state,
        "the replica must follow the measured trajectory bit for bit"
    );
    count.report();
    println!(
        "{name}: {steps} measured steps after {WARMUP_DECISIONS} decisions, x = {:.4} m, reward {reward:.6}",
        state.base_position.x
    );
}

fn lanes(config: QuadTrotConfig, model: Arc<Model>, steps: usize) {
    let decision = config.physics_steps;
    assert!(
        steps.is_multiple_of(decision)
            && WARMUP_DECISIONS + steps / decision <= config.episode_steps,
        "STEPS must be a multiple of {decision} within one episode"
    );
    // The thesis trot as a normalised action (step_envs takes the env's actions).
    let action: Vec<f64> = config
        .action_params
        .iter()
        .zip(TROT_ACTION)
        .map(|(p, x)| {
            let (lo, hi) = p.bounds();
            normalize(x, lo, hi)
        })
        .collect();
    let config = Arc::new(config);
    let mut envs: Vec<QuadTrotEnv> = (0..4)
        .map(|seed| {
            let mut env = QuadTrotEnv::new(config.clone(), model.clone()).expect("valid env");
            env.reset(seed);
            env
        })
        .collect();
    let mut cache = LaneCache::default();
    let reward = measured_lanes(&mut envs, &action, WARMUP_DECISIONS, &mut cache);
    let measured = measured_lanes(&mut envs, &action, steps / decision, &mut cache);
    println!(
        "lanes: 4 envs x {steps} measured steps after {WARMUP_DECISIONS} decisions (reward {reward:.6}), \
         x = {:.4} m, reward {measured:.6}",
        envs[0].state().base_position.x
    );
}

fn stand(model: &Model, steps: usize) {
    let standing = standing_state(model, 0.5, 0.0).expect("valid stance");
    let mut state = standing;
    quadgait::physics::contact::place_on_ground(model, &mut state);
    let mut data = Data::default();
    let controls = Controls::holding(standing.joint_positions, true);
    // Warm-up: 1 s of settling onto the ground.
    for _ in 0..1000 {
        step(model, &mut state, &mut data, &controls).expect("settles");
    }
    let mut replica = (state, data.clone());
    let mut count = ContactCount::new();
    for _ in 0..steps {
        step(model, &mut replica.0, &mut replica.1, &controls).expect("stands");
        count.add(&replica.0);
    }
    measured_stand(model, &mut state, &mut data, &controls, steps);
    assert!(
        state == replica.0,
        "the replica must follow the measured trajectory"
    );
    count.report();
    println!(
        "stand: {steps} measured steps, z = {:.4} m",
        state.base_position.z
    );
}
