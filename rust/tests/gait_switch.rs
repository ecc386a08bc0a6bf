//! Interpolated and phase-triggered gait switches, the running integrals of a rollout and the
//! parallel batch of `simulate` runs (`gait::scenario`).

use quadgait::gait::cpg::{connection_matrix, Gait};
use quadgait::gait::scenario::{simulate, simulate_batch, Rollout, SwitchShape, WalkConfig};
use quadgait::physics::model::Model;
use std::f64::consts::{PI, TAU};

fn wrap_pi(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI {
        w - TAU
    } else {
        w
    }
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

/// The §4.4 crawl → trot switch at 4 s (no §4.5 hold), over `duration` s, of `d` s.
fn crawl_to_trot(d: f64, shape: SwitchShape) -> WalkConfig {
    WalkConfig {
        duration: 8.0,
        hold_until_locked: false,
        switch: Some((Gait::Trot, 4.0)),
        switch_duration: d,
        switch_shape: shape,
        ..WalkConfig::thesis(Gait::Walk)
    }
}

/// Largest pairwise error of the recorded phases against the pattern the switch is moving
/// through (old offsets until 4 s, then interpolated, then the trot's), from 3 s on.
fn worst_tracking_error(r: &Rollout, d: f64, shape: SwitchShape) -> f64 {
    let (old, new) = (Gait::Walk.phase_offsets(), Gait::Trot.phase_offsets());
    let mut worst: f64 = 0.0;
    for (t, phase) in r.time.iter().zip(&r.phase).filter(|(t, _)| **t >= 3.0) {
        let s = if d > 0.0 {
            ((t - 4.0) / d).clamp(0.0, 1.0)
        } else if *t >= 4.0 {
            1.0
        } else {
            0.0
        };
        let w = shape.weight(s);
        let pattern = std::array::from_fn(|l| old[l] + w * (new[l] - old[l]));
        worst = worst.max(pairwise_phase_error(phase, pattern));
    }
    worst
}

#[test]
fn an_interpolated_switch_keeps_the_network_near_the_moving_pattern() {
    let model = Model::thesis();
    let abrupt = simulate(&model, &crawl_to_trot(0.0, SwitchShape::Linear)).unwrap();
    let linear = simulate(&model, &crawl_to_trot(2.0, SwitchShape::Linear)).unwrap();
    assert!(!abrupt.fell && !linear.fell);
    // Time accumulates 4000 steps of 1 ms, so it is 4 s to rounding (~1e-12 s).
    for r in [&abrupt, &linear] {
        assert!((r.switch_start.unwrap() - 4.0).abs() < 1e-9);
    }
    let e_abrupt = worst_tracking_error(&abrupt, 0.0, SwitchShape::Linear);
    let e_linear = worst_tracking_error(&linear, 2.0, SwitchShape::Linear);
    eprintln!("worst pairwise error: abrupt {e_abrupt:.3} rad, linear over 2 s {e_linear:.3} rad");
    // Abrupt: the crawl pattern is π/2 from the trot's for the hind legs, so the error starts
    // at π/2 (1.571 rad).
    assert!(e_abrupt > 1.5, "{e_abrupt}");
    // Linear over d = 2 s: the pattern's hind offsets move at r = (π/2)/d = 0.785 rad/s, and
    // the pairwise error of the all-to-all network relaxes as D' = −4λ sin D (λ = 0.5 rad/s,
    // `CpgParams::TROT`), so it lags by the steady D = asin(r / 4λ) = 0.40 rad; 0.5 rad
    // allows for the start-up transient of the lag (it approaches 0.40 from below).
    assert!(e_linear < 0.5, "{e_linear}");
    // Both end locked to the trot: within 0.1 rad (the CPG lock tolerance) 3 s after the end.
    let last = r_last_phase(&linear);
    assert!(pairwise_phase_error(&last, Gait::Trot.phase_offsets()) < 0.1);
}

fn r_last_phase(r: &Rollout) -> [f64; 4] {
    *r.phase.last().unwrap()
}

#[test]
fn a_phase_triggered_switch_waits_for_the_front_left_phase() {
    let model = Model::thesis();
    let target = 1.0;
    let config = WalkConfig {
        switch_phase: Some(target),
        record_interval: 1e-3,
        ..crawl_to_trot(1.0, SwitchShape::Smooth)
    };
    let r = simulate(&model, &config).unwrap();
    let start = r.switch_start.expect("switched");
    // At most one cycle of the 0.96 Hz crawl after the switch time.
    assert!((4.0..=4.0 + 1.0 / 0.96 + 1e-3).contains(&start), "{start}");
    let k = r
        .time
        .iter()
        .position(|&t| (t - start).abs() < 1e-9)
        .unwrap();
    let (before, now) = (r.phase[k - 1][0], r.phase[k][0]);
    assert!(wrap_pi(before - target) < 0.0 && wrap_pi(now - target) >= 0.0);
}

#[test]
fn running_integrals_match_the_recorded_samples() {
    let model = Model::thesis();
    let config = WalkConfig {
        duration: 2.0,
        aid: true,
        record_interval: 1e-3,
        ..WalkConfig::thesis(Gait::Trot)
    };
    let r = simulate(&model, &config).unwrap();
    let dt = model.dt();
    // With one sample per step the integrals are the same sums of the same terms.
    let energy: f64 = r
        .joint_power
        .iter()
        .map(|p| p.iter().map(|x| x.abs()).sum::<f64>() * dt)
        .sum();
    assert_eq!(r.energy, energy);
    let aid: f64 = r.aid_torque.iter().map(|u| u[1].abs() * dt).sum();
    assert_eq!(r.aid_impulse[1], aid);
    assert!(r.energy > 0.0 && r.aid_impulse[1] > 0.0);
    assert!((r.simulated_time - 2.0).abs() < 1e-9);
}

#[test]
fn the_batch_gives_the_bits_of_single_runs_on_any_thread_count() {
    let model = Model::thesis();
    let configs = [
        crawl_to_trot(0.0, SwitchShape::Linear),
        crawl_to_trot(1.5, SwitchShape::Smooth),
        WalkConfig {
            duration: 3.0,
            seed: 7,
            ..WalkConfig::thesis(Gait::Pace)
        },
    ];
    let jobs: Vec<_> = configs.iter().map(|c| (model.clone(), c.clone())).collect();
    let one = simulate_batch(&jobs, 1).unwrap();
    let two = simulate_batch(&jobs, 2).unwrap();
    for ((config, a), b) in configs.iter().zip(one).zip(two) {
        let single = simulate(&model, config).unwrap();
        assert_eq!(a.unwrap(), single);
        assert_eq!(b.unwrap(), single);
    }
}
