//! The closed loop CPG → IK → servos → dynamics (thesis Chapter 4): the manually tuned gaits
//! of §4.2 walk without the virtual aid, the crawl → trot transition of §4.4, the trot/crawl
//! balance comparison of §4.5 and the time-step convergence of the walking speed.
//!
//! Speeds are measured over [`STEADY_FROM`]..20 s: the §4.5 hold releases at ≈ 2 s and the
//! amplitudes then settle within 1.33 s (see `CpgParams::TROT`), so by 5 s the gait is in
//! its limit cycle. Values measured when these tests were written are quoted next to each
//! bound; run with `--nocapture` to see the current ones.

use quadgait::gait::closed_loop::{
    thesis_params, toe_positions_hip, toe_positions_world, walk_step, Walker,
};
use quadgait::gait::cpg::{connection_matrix, CpgParams, Gait};
use quadgait::gait::ik::{leg_fk, leg_ik};
use quadgait::gait::pose::{leg_geometry, stance_joint_angles};
use quadgait::gait::scenario::{initial_state, simulate, ParamChange, Rollout, WalkConfig};
use quadgait::math::wrap_pi;
use quadgait::physics::dynamics::forward_kinematics;
use quadgait::physics::model::{Model, ModelParams, N_JOINTS};
use quadgait::{Data, Error};

/// Start of the steady-state window, s.
const STEADY_FROM: f64 = 5.0;

fn first_sample_at(r: &Rollout, t: f64) -> usize {
    r.time
        .iter()
        .position(|&s| s >= t - 1e-9)
        .expect("run too short")
}

/// Mean forward (world x) speed from `from` to the last sample, m/s.
fn mean_speed(r: &Rollout, from: f64) -> f64 {
    let (k0, k1) = (first_sample_at(r, from), r.len() - 1);
    (r.base_position[k1][0] - r.base_position[k0][0]) / (r.time[k1] - r.time[k0])
}

/// RMS of roll (`axis` 0) or pitch (1) over `from..to`, rad.
fn rms_angle(r: &Rollout, axis: usize, from: f64, to: f64) -> f64 {
    let (k0, k1) = (first_sample_at(r, from), first_sample_at(r, to));
    let sum: f64 = r.roll_pitch_yaw[k0..k1]
        .iter()
        .map(|a| a[axis] * a[axis])
        .sum();
    (sum / (k1 - k0) as f64).sqrt()
}

/// Largest pairwise phase error against the pattern of `offsets`, rad.
fn pairwise_phase_error(phase: &[f64; 4], offsets: [f64; 4]) -> f64 {
    let dphi = connection_matrix(offsets);
    let mut worst: f64 = 0.0;
    for i in 0..4 {
        for j in 0..4 {
            worst = worst.max(wrap_pi(phase[j] - phase[i] - dphi[i][j]).abs());
        }
    }
    worst
}

/// Thesis step size `B` and frequency `f` of §4.2 for `gait`.
fn thesis_step(gait: Gait) -> (f64, f64) {
    if gait == Gait::Walk {
        (0.1, 0.96)
    } else {
        (0.2, 1.6)
    }
}

/// The §4.2 run for `gait` and the checks shared by crawl and trot: 20 s without the aid and
/// without falling, on the feet only (knees and trunk never touch), references always
/// reachable, mean speed within 25 % of `B f` (eq. 5.1). Returns the rollout.
fn walks_without_aid(gait: Gait) -> Rollout {
    let model = Model::thesis();
    let config = WalkConfig::thesis(gait);
    assert!(!config.aid);
    let r = simulate(&model, &config).unwrap();
    assert!(!r.fell && !r.diverged, "{gait}: fell at {:?}", r.fall_time);
    assert_eq!(r.len(), 2000);
    assert!(r.aid_torque.iter().all(|u| *u == [0.0; 3]));
    assert!(r.body_contact_force.iter().all(|f| *f == [0.0; 3]));
    assert!(r.clamped.iter().all(|c| *c == [false; 4]));
    let (b, f) = thesis_step(gait);
    let v = mean_speed(&r, STEADY_FROM);
    let last = r.len() - 1;
    eprintln!(
        "{gait}: v = {v:.4} m/s, B f = {:.4} m/s, ratio {:.3}; lateral {:+.3} m, yaw {:+.3} rad \
         after {:.2} m; RMS roll {:.4} rad, pitch {:.4} rad",
        b * f,
        v / (b * f),
        r.base_position[last][1],
        r.roll_pitch_yaw[last][2],
        r.base_position[last][0],
        rms_angle(&r, 0, STEADY_FROM, 19.99),
        rms_angle(&r, 1, STEADY_FROM, 19.99),
    );
    // The lead's criterion. Without slip the trunk would move at exactly B f; servo
    // compliance lets the stance feet run on behind the hip at the end of stance, which
    // lengthens the effective stroke (measured: crawl 1.18, trot 1.17).
    assert!((v / (b * f) - 1.0).abs() < 0.25, "{gait}: v = {v}");
    r
}

#[test]
fn thesis_crawl_walks_forward_for_20_s_without_the_aid() {
    let r = walks_without_aid(Gait::Walk);
    let last = r.len() - 1;
    let (x, y, yaw) = (
        r.base_position[last][0],
        r.base_position[last][1],
        r.roll_pitch_yaw[last][2],
    );
    // Measured over seeds 0–7: lateral −0.28 … −0.32 m after 2.0 m, yaw −0.17 … −0.20 rad: a
    // steady right turn of ≈ 0.01 rad/s. The 2.5 cm swing scuffs the ground in 31 % of the
    // swing samples (the loaded stance legs sag by a few mm); at 5 cm lift the scuffing halves
    // and the yaw drift falls to −0.016 rad. Bounds: about twice the measured values.
    assert!(y.abs() < 0.3 * x, "lateral drift {y} after {x}");
    assert!(yaw.abs() < 0.4, "yaw drift {yaw}");
}

#[test]
fn thesis_trot_walks_forward_for_20_s_without_the_aid() {
    let r = walks_without_aid(Gait::Trot);
    let last = r.len() - 1;
    let (x, y, yaw) = (
        r.base_position[last][0],
        r.base_position[last][1],
        r.roll_pitch_yaw[last][2],
    );
    // Measured over seeds 0–7: |lateral| <= 0.032 m after 6.7 m, |yaw| <= 0.012 rad. Bounds
    // about three times that.
    assert!(y.abs() < 0.015 * x, "lateral drift {y} after {x}");
    assert!(yaw.abs() < 0.04, "yaw drift {yaw}");
}

#[test]
fn trot_is_smoother_than_crawl_at_equal_step_parameters() {
    // §4.5: "the trot gait is more balanced than crawl gait". Compared here with everything
    // but the connection matrix equal (the crawl's §4.2 step parameters, duty 0.75), as in
    // the transition of §4.4. With each gait's own §4.2 parameters the slow, short crawl is
    // the smoother one instead (measured RMS roll/pitch: crawl 0.0114/0.0065 rad, trot at
    // 1.6 Hz with twice the step 0.0156/0.0121 rad): the comparison of Figs. 4.9–4.10 mixes
    // the gait with a doubled step height and size and a 1.7× faster cycle.
    let model = Model::thesis();
    let crawl = simulate(&model, &WalkConfig::thesis(Gait::Walk)).unwrap();
    let trot = simulate(
        &model,
        &WalkConfig {
            gait: Gait::Trot,
            ..WalkConfig::thesis(Gait::Walk)
        },
    )
    .unwrap();
    assert!(!crawl.fell && !trot.fell);
    for (axis, name) in [(0, "roll"), (1, "pitch")] {
        let c = rms_angle(&crawl, axis, STEADY_FROM, 19.99);
        let t = rms_angle(&trot, axis, STEADY_FROM, 19.99);
        eprintln!("equal parameters, RMS {name}: crawl {c:.4} rad, trot {t:.4} rad");
        // Measured: roll 0.0114 vs 0.0015, pitch 0.0065 vs 0.0009 rad. Half the crawl's
        // value leaves a wide margin and still says "clearly smoother".
        assert!(t < 0.5 * c, "{name}: trot {t} vs crawl {c}");
    }
}

#[test]
fn crawl_to_trot_switch_at_4_s_does_not_fall_and_locks_within_two_cycles() {
    // §4.4: connection matrix switched at 4 s, step height and size unchanged (the crawl's),
    // and no §4.5 hold, as in the thesis.
    let model = Model::thesis();
    let config = WalkConfig {
        duration: 10.0,
        hold_until_locked: false,
        switch: Some((Gait::Trot, 4.0)),
        ..WalkConfig::thesis(Gait::Walk)
    };
    let r = simulate(&model, &config).unwrap();
    assert!(!r.fell && !r.diverged, "fell at {:?}", r.fall_time);
    let walk = Gait::Walk.phase_offsets();
    let trot = Gait::Trot.phase_offsets();
    let before = first_sample_at(&r, 3.99);
    assert!(pairwise_phase_error(&r.phase[before], walk) < 0.01);
    // Right after the switch the network is far from the trot pattern...
    let after = first_sample_at(&r, 4.0);
    assert!(pairwise_phase_error(&r.phase[after], trot) > 1.5);
    // ...and within two cycles of the 0.96 Hz oscillators it is locked to it (0.1 rad is the
    // CPG's lock tolerance; measured 0.03 rad).
    let locked = first_sample_at(&r, 4.0 + 2.0 / 0.96);
    let error = pairwise_phase_error(&r.phase[locked], trot);
    eprintln!("pairwise phase error two cycles after the switch: {error:.4} rad");
    assert!(error < 0.1, "{error}");
    // Diagonal legs then swing together.
    let k = first_sample_at(&r, 8.0);
    assert_eq!(r.in_swing[k][0], r.in_swing[k][3]);
    assert_eq!(r.in_swing[k][1], r.in_swing[k][2]);
    // It keeps walking forward in the new gait (measured 0.11 m/s; B f = 0.096 m/s).
    assert!(mean_speed(&r, 6.0) > 0.75 * 0.1 * 0.96);
}

#[test]
fn halving_dt_changes_the_trot_speed_by_less_than_2_percent() {
    let speed = |dt: f64| {
        let mut p = ModelParams::default();
        p.integrator.dt = dt;
        let model = Model::new(p).unwrap();
        let r = simulate(&model, &WalkConfig::thesis(Gait::Trot)).unwrap();
        assert!(!r.fell);
        mean_speed(&r, STEADY_FROM)
    };
    let (coarse, fine) = (speed(1e-3), speed(5e-4));
    eprintln!("trot speed: dt = 1 ms {coarse:.5} m/s, dt = 0.5 ms {fine:.5} m/s");
    // Measured: 0.3732 vs 0.3713 m/s (0.5 %).
    assert!((coarse / fine - 1.0).abs() < 0.02, "{coarse} vs {fine}");
}

#[test]
fn changing_step_size_and_frequency_mid_run_reaches_the_gait_started_with_them() {
    // At 8 s the trot's B goes 0.2 → 0.1 m and f 1.6 → 1.2 Hz. Once the CPG's amplitude
    // dynamics have settled (1.33 s) the robot must walk as if it had started with the new
    // parameters: same limit cycle, hence the same speed up to the phase of the cycle at
    // which the window ends (< 1 % of 10 s at these speeds; 3 % allowed).
    let model = Model::thesis();
    let new = CpgParams {
        step_size: 0.1,
        step_frequency: 1.2,
        ..CpgParams::TROT
    };
    let fresh = simulate(
        &model,
        &WalkConfig {
            params: new,
            ..WalkConfig::thesis(Gait::Trot)
        },
    )
    .unwrap();
    let v_fresh = mean_speed(&fresh, 10.0);

    let mut state = initial_state(&model, &thesis_params(Gait::Trot), 0, 0.005).unwrap();
    let mut walker = Walker::new(&model, thesis_params(Gait::Trot), Gait::Trot).unwrap();
    walker.cpg.set_hold_until_locked(true);
    let mut data = Data::default();
    let mut x_at = |t_end: f64, state: &mut quadgait::State, walker: &mut Walker| {
        while state.time < t_end - 1e-9 {
            let before = walker.joint_reference();
            walk_step(&model, state, &mut data, walker, false).unwrap();
            // Continuous references: no joint reference moves faster than 10 rad/s (the
            // swing's joint rates are a few rad/s), including across the change.
            let jump = (0..N_JOINTS)
                .map(|j| (walker.joint_reference()[j] - before[j]).abs())
                .fold(0.0, f64::max);
            assert!(
                jump < 10.0 * model.dt(),
                "reference jump {jump} at {}",
                state.time
            );
        }
        state.base_position.x
    };
    let x8 = x_at(8.0, &mut state, &mut walker);
    walker.set_params(new).unwrap();
    let x10 = x_at(10.0, &mut state, &mut walker);
    let x20 = x_at(20.0, &mut state, &mut walker);
    assert!(!quadgait::gait::closed_loop::FallCriterion::default().has_fallen(&state));
    let v_after = (x20 - x10) / 10.0;
    eprintln!(
        "trot B, f changed at 8 s (after {x8:.2} m): v = {v_after:.4} m/s, started with them: \
         {v_fresh:.4} m/s"
    );
    assert!(
        (v_after / v_fresh - 1.0).abs() < 0.03,
        "{v_after} vs {v_fresh}"
    );
}

#[test]
fn references_are_the_ik_of_the_toe_targets() {
    let model = Model::thesis();
    let geometry = leg_geometry(&model);
    let mut walker = Walker::new(&model, thesis_params(Gait::Trot), Gait::Trot).unwrap();
    let mut state = initial_state(&model, &thesis_params(Gait::Trot), 0, 0.0).unwrap();
    let mut data = Data::default();
    for _ in 0..1500 {
        walk_step(&model, &mut state, &mut data, &mut walker, true).unwrap();
        let q = walker.joint_reference();
        for (l, target) in walker.toe_targets().iter().enumerate() {
            let sol = leg_ik(&geometry, *target, 0.0);
            assert_eq!(&q[4 * l..4 * l + 4], &sol.q);
            let (toe, mu) = leg_fk(&geometry, sol.q);
            assert!((0..3).all(|i| (toe[i] - target[i]).abs() < 1e-12));
            assert!(mu.abs() < 1e-12, "the foot stays parallel to the trunk");
        }
        assert_eq!(walker.toe_targets(), walker.cpg.toe_targets());
        assert!((walker.cpg.time() - state.time).abs() < 1e-9);
    }
}

#[test]
fn the_hold_keeps_the_initial_posture_until_the_oscillators_lock() {
    let model = Model::thesis();
    let params = thesis_params(Gait::Walk);
    let standing = stance_joint_angles(&model, params.stance_height, params.foot_spread).unwrap();
    let mut walker = Walker::new(&model, params, Gait::Walk).unwrap();
    walker.cpg.set_hold_until_locked(true);
    let mut state = initial_state(&model, &params, 3, 0.0).unwrap();
    let mut data = Data::default();
    while walker.cpg.is_holding() {
        for (got, want) in walker.joint_reference().iter().zip(standing) {
            assert!((got - want).abs() < 1e-12);
        }
        walk_step(&model, &mut state, &mut data, &mut walker, false).unwrap();
        assert!(state.time < 10.0, "never locked");
    }
    // Released: the references start to move.
    let released = walker.joint_reference();
    for _ in 0..500 {
        walk_step(&model, &mut state, &mut data, &mut walker, false).unwrap();
    }
    assert!(walker.joint_reference() != released);
}

#[test]
fn copies_of_a_walker_and_state_evolve_identically() {
    let model = Model::thesis();
    let params = thesis_params(Gait::Trot);
    let mut state = initial_state(&model, &params, 1, 0.01).unwrap();
    let mut walker = Walker::new(&model, params, Gait::Trot).unwrap();
    let mut data = Data::default();
    for _ in 0..1000 {
        walk_step(&model, &mut state, &mut data, &mut walker, false).unwrap();
    }
    let run = |mut s: quadgait::State, mut w: Walker| {
        let mut d = Data::default();
        for _ in 0..1000 {
            walk_step(&model, &mut s, &mut d, &mut w, false).unwrap();
        }
        (s, w.joint_reference())
    };
    assert_eq!(run(state, walker), run(state, walker));
}

#[test]
fn toe_positions_in_hip_and_world_frames_agree() {
    let model = Model::thesis();
    let params = thesis_params(Gait::Trot);
    let mut state = initial_state(&model, &params, 0, 0.005).unwrap();
    let mut walker = Walker::new(&model, params, Gait::Trot).unwrap();
    let mut data = Data::default();
    for _ in 0..3 {
        for _ in 0..700 {
            walk_step(&model, &mut state, &mut data, &mut walker, false).unwrap();
        }
        forward_kinematics(&model, &state, &mut data);
        let world = toe_positions_world(&model, &data);
        let hip = toe_positions_hip(&model, &state);
        for l in 0..4 {
            let local = model.joint_origin[4 * l] + nalgebra::Vector3::from(hip[l]);
            let expected = state.base_position + state.base_orientation * local;
            assert!((0..3).all(|i| (world[l][i] - expected[i]).abs() < 1e-12));
        }
    }
}

#[test]
fn samples_hold_the_state_at_their_time() {
    let model = Model::thesis();
    let config = WalkConfig {
        duration: 1.0,
        record_interval: 0.02,
        ..WalkConfig::thesis(Gait::Trot)
    };
    let r = simulate(&model, &config).unwrap();
    assert_eq!(r.len(), 50);
    for (k, t) in r.time.iter().enumerate() {
        assert!((t - 0.02 * k as f64).abs() < 1e-9);
    }
    let start = initial_state(&model, &config.params, config.seed, config.reset_noise).unwrap();
    assert_eq!(r.joint_angle[0], start.joint_positions);
    let mut data = Data::default();
    forward_kinematics(&model, &start, &mut data);
    assert_eq!(r.toe_world[0], toe_positions_world(&model, &data));
    assert_eq!(r.toe_hip[0], toe_positions_hip(&model, &start));
}

#[test]
fn seeds_perturb_the_start_reproducibly() {
    let model = Model::thesis();
    let params = thesis_params(Gait::Trot);
    let a = initial_state(&model, &params, 5, 0.01).unwrap();
    assert_eq!(a, initial_state(&model, &params, 5, 0.01).unwrap());
    assert!(a != initial_state(&model, &params, 6, 0.01).unwrap());
    let nominal = stance_joint_angles(&model, 0.5, 0.0).unwrap();
    for (q, q0) in a.joint_positions.iter().zip(nominal) {
        assert!((q - q0).abs() <= 0.01);
    }
    // The lowest foot corner touches the ground.
    let mut data = Data::default();
    forward_kinematics(&model, &a, &mut data);
    let lowest = (0..32)
        .map(|i| {
            data.world_placement[model.contact_body[i]]
                .point(&model.contact_point[i])
                .z
        })
        .fold(f64::INFINITY, f64::min);
    assert!(lowest.abs() < 1e-12);
}

#[test]
fn invalid_scenarios_are_refused_by_name() {
    let model = Model::thesis();
    let base = WalkConfig::thesis(Gait::Trot);
    let name_of = |config: WalkConfig| match simulate(&model, &config) {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    let mut c = base.clone();
    c.duration = f64::NAN;
    assert_eq!(name_of(c), "duration");
    c = base.clone();
    c.switch = Some((Gait::Walk, 25.0));
    assert_eq!(name_of(c), "switch_time");
    c = base.clone();
    c.record_interval = 0.0105;
    assert_eq!(name_of(c), "record_interval");
    c = base.clone();
    c.reset_noise = -0.1;
    assert_eq!(name_of(c), "reset_noise");
    c = base.clone();
    c.params.step_height = f64::INFINITY;
    assert_eq!(name_of(c), "step_height");
    c = base.clone();
    c.fall.max_tilt = 0.0;
    assert_eq!(name_of(c), "max_tilt");
    let change = |time: f64, step_size: f64| ParamChange {
        time,
        params: CpgParams {
            step_size,
            ..CpgParams::TROT
        },
    };
    c = base.clone();
    c.changes = vec![change(5.0, 0.1), change(4.0, 0.1)];
    assert_eq!(name_of(c), "changes[1].time");
    c = base.clone();
    c.changes = vec![change(5.0, f64::NAN)];
    assert_eq!(name_of(c), "changes[0].step_size");
}
