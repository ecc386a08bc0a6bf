//! `cost_model time`: native wall-clock time of the stages of the closed-loop step on the
//! trot's own states, and the core clock, for setting the stages against their cycle bounds.
//!
//! The stages of the physics step share `Data` (each needs the outputs of the ones before
//! it), so on each state of a recorded 2000-step window of the trot the stages before a
//! stage run once and the stage itself once or `1 + REPS` times: the difference of the two
//! timings, divided by `REPS`, is the stage's own time. The bare step replays the window's
//! servo references on the same trajectory; the walk step and the env step run the
//! trajectory itself.

use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

use quadgait::gait::closed_loop::{walk_step, Walker};
use quadgait::physics::aid::apply_aid;
use quadgait::physics::contact::apply_contacts;
use quadgait::physics::dynamics::{aba_from_kinematics, forward_kinematics};
use quadgait::physics::model::N_JOINTS;
use quadgait::physics::servo::joint_torques;
use quadgait::task::common::{Env, Units};
use quadgait::task::quadtrot::{QuadTrotConfig, QuadTrotEnv};
use quadgait::{step, Controls, Data, Model, State};

use super::{TROT_ACTION, WARMUP_DECISIONS};

/// Steps of the timed window (8 decisions of 250 steps).
const WINDOW: usize = 2000;
/// Steps timed at once: one decision.
const CHUNK: usize = 250;
/// A timed loop over one chunk of the window (the argument: its index).
type Timed<'a> = Box<dyn FnMut(usize) + 'a>;
/// Extra repetitions of a stage per state when timing it on its own.
const REPS: usize = 4;
/// The physics stages in step order, each needing the ones before it.
const STAGES: [&str; 5] = [
    "kinematics (ABA pass 1)",
    "contacts",
    "walking aid",
    "servos",
    "ABA passes 2-3",
];

/// Core clock, GHz, from one timing of 100 dependent instructions (register operands) per
/// loop iteration, `latency` cycles each (the loop's own counter runs in parallel on other
/// ports): `add` (1 cycle) or `imul` (3 cycles) on Golden Cove. Register operands, because
/// its renamer folds `add reg, imm` chains (they would run at > 1 per cycle). About 1 ms
/// each, so that some samples fall between preemptions on a loaded machine.
#[cfg(target_arch = "x86_64")]
fn clock_ghz(imul: bool) -> f64 {
    use std::arch::asm;
    let iter: u64 = if imul { 10_000 } else { 30_000 };
    let (mut x, one): (u64, u64) = (1, black_box(1));
    let t = Instant::now();
    for _ in 0..iter {
        // SAFETY: register-only arithmetic on `x`, no memory access.
        unsafe {
            if imul {
                asm!(".rept 100", "imul {0}, {1}", ".endr", inout(reg) x, in(reg) one,
                    options(nomem, nostack));
            } else {
                asm!(".rept 100", "add {0}, {1}", ".endr", inout(reg) x, in(reg) one,
                    options(nomem, nostack));
            }
        }
    }
    black_box(x);
    let latency = if imul { 3.0 } else { 1.0 };
    (iter * 100) as f64 * latency / t.elapsed().as_secs_f64() / 1e9
}

/// No clock reading off x86-64 (the chains are x86 assembly).
#[cfg(not(target_arch = "x86_64"))]
fn clock_ghz(_imul: bool) -> f64 {
    f64::NAN
}

pub fn run(config: QuadTrotConfig, model: Arc<Model>, repeats: usize) {
    let aid = config.virtual_aid;
    let mut env = QuadTrotEnv::new(Arc::new(config), model.clone()).expect("valid env");
    env.reset(0);
    for _ in 0..WARMUP_DECISIONS {
        env.step_physical(&TROT_ACTION).expect("warm-up runs");
    }
    let params = env.decode_action(&TROT_ACTION, Units::Physical).cpg;
    assert_eq!(env.config().physics_steps, CHUNK, "one chunk per decision");
    // The window: states, references and walkers before every step, the env before every
    // decision (by the replica of `QuadTrotEnv::step_in`, checked bit for bit at the end).
    let mut states: Vec<State> = Vec::with_capacity(WINDOW);
    let mut references: Vec<[f64; N_JOINTS]> = Vec::with_capacity(WINDOW);
    let mut walkers: Vec<Walker> = Vec::with_capacity(WINDOW);
    let mut envs: Vec<QuadTrotEnv> = Vec::new();
    let (mut state, mut walker, mut data) = (*env.state(), *env.walker(), env.data().clone());
    for k in 0..WINDOW {
        if k % CHUNK == 0 {
            walker.set_params(params).expect("valid parameters");
            envs.push(env.clone());
            env.step_physical(&TROT_ACTION).expect("trot runs");
        }
        states.push(state);
        references.push(walker.joint_reference());
        walkers.push(walker);
        walk_step(&model, &mut state, &mut data, &mut walker, aid).expect("trot runs");
    }
    assert!(
        *env.state() == state,
        "the replica must follow the env bit for bit"
    );
    let m = &*model;
    let (states, references, walkers, envs) = (&states, &references, &walkers, &envs);
    let steps = |c: usize| c * CHUNK..(c + 1) * CHUNK;
    // Stage `depth` (0 kinematics, 1 contacts, 2 aid, 3 servos, 4 ABA passes 2-3) run `reps`
    // times on each state after the stages before it ran once: the difference of
    // reps = 1 + REPS and reps = 1, divided by REPS, is the stage's own time.
    let stage = |depth: usize, reps: usize| {
        let mut data = Data::default();
        move |c: usize| {
            for k in steps(c) {
                let (s, r) = (&states[k], &references[k]);
                let mut tau = [0.0; N_JOINTS];
                for d in 0..=depth {
                    for _ in 0..if d == depth { reps } else { 1 } {
                        match d {
                            0 => forward_kinematics(m, s, &mut data),
                            1 => apply_contacts(m, s, &mut data),
                            2 => apply_aid(m, s, &mut data),
                            3 => tau = joint_torques(m, s, black_box(r), true, &mut data),
                            _ => aba_from_kinematics(m, &mut data, &tau, s.time).expect("finite"),
                        }
                    }
                }
                black_box((&data, tau));
            }
        }
    };
    let ik = |reps: usize| {
        move |c: usize| {
            let mut w: Walker = walkers[c * CHUNK];
            for _ in steps(c) {
                w.cpg.step(black_box(m.dt()));
                for _ in 0..reps {
                    w.update_references(black_box(m));
                }
            }
            black_box(w);
        }
    };
    let mut bare_data = Data::default();
    let mut controls = Controls::holding([0.0; N_JOINTS], aid);
    let bare = move |c: usize| {
        let mut s = states[c * CHUNK];
        for k in steps(c) {
            controls.joint_reference = references[k];
            step(m, &mut s, &mut bare_data, &controls).expect("replay runs");
        }
        black_box(s);
    };
    let mut walk_data = Data::default();
    let walk = move |c: usize| {
        let (mut s, mut w) = (states[c * CHUNK], walkers[c * CHUNK]);
        w.set_params(params).expect("valid parameters");
        for _ in steps(c) {
            walk_step(m, &mut s, &mut walk_data, &mut w, aid).expect("trot runs");
        }
        black_box(s);
    };
    let cpg = |c: usize| {
        let mut w: Walker = walkers[c * CHUNK];
        for _ in steps(c) {
            w.cpg.step(black_box(m.dt()));
        }
        black_box(w);
    };
    // The clone (a few hundred ns) is timed with the 250 steps (~1 ms): < 0.1 %.
    let env_step = |c: usize| {
        let mut e = envs[c].clone();
        black_box(e.step_physical(&TROT_ACTION).expect("trot runs"));
    };
    let mut runs: Vec<(&str, Timed<'_>)> = Vec::new();
    for (depth, name) in STAGES.iter().enumerate() {
        runs.push((name, Box::new(stage(depth, 1))));
        runs.push((name, Box::new(stage(depth, 1 + REPS))));
    }
    runs.push(("IK (update_references)", Box::new(ik(1))));
    runs.push(("IK (update_references)", Box::new(ik(1 + REPS))));
    runs.push(("CPG step", Box::new(cpg)));
    runs.push(("bare physics step (replay)", Box::new(bare)));
    runs.push(("closed-loop walk_step", Box::new(walk)));
    runs.push(("env step (QuadTrot-v0 core)", Box::new(env_step)));
    // Rounds interleave the measurements, so that a slow minute of this shared machine
    // does not fall on one of them only; each decision-long chunk (~1 ms, shorter than a
    // scheduler slice) keeps its minimum over the rounds, so a preempted chunk is discarded
    // by itself. Preemption only ever makes a clock chain look slower: the clock is the
    // highest reading.
    let chunks = WINDOW / CHUNK;
    let mut best = vec![vec![f64::INFINITY; chunks]; runs.len()];
    let mut ghz = [0.0f64; 2];
    for _ in 0..repeats {
        for ((_, f), best) in runs.iter_mut().zip(best.iter_mut()) {
            for (c, b) in best.iter_mut().enumerate() {
                let t = Instant::now();
                f(c);
                *b = b.min(t.elapsed().as_secs_f64() * 1e9);
            }
        }
        for _ in 0..20 {
            ghz[0] = ghz[0].max(clock_ghz(false));
            ghz[1] = ghz[1].max(clock_ghz(true));
        }
    }
    let ns: Vec<f64> = best
        .iter()
        .map(|b| b.iter().sum::<f64>() / WINDOW as f64)
        .collect();
    println!(
        "clock: {:.2} GHz (dependent add chain), {:.2} GHz (dependent imul chain)",
        ghz[0], ghz[1]
    );
    println!(
        "ns per step, per {CHUNK}-step chunk the minimum of {repeats} interleaved repeats, \
         mean over a {WINDOW}-step window:"
    );
    let own = |k: usize| (ns[2 * k + 1] - ns[2 * k]) / REPS as f64;
    for (k, name) in STAGES.iter().enumerate() {
        println!("  stage {name:<28} {:8.1}", own(k));
    }
    println!(
        "  stage {:<28} {:8.1}",
        "IK (update_references)",
        own(STAGES.len())
    );
    let n = 2 * STAGES.len() + 2;
    for (k, name) in runs[n..].iter().map(|(name, _)| *name).enumerate() {
        println!("  {name:<34} {:8.1}", ns[n + k]);
    }
    let (bare, walk, env_ns) = (ns[n + 1], ns[n + 2], ns[n + 3]);
    println!("  bare / walk_step                   {:8.3}", bare / walk);
    println!("  bare / env step                    {:8.3}", bare / env_ns);
}
