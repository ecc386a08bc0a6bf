//! Physics acceptance tests against independent truth: standing equilibrium (weight carried,
//! no creep), the passive drop (no tunnelling, no energy gain beyond the integrator's
//! contact-transition error, comes to rest), the walking aid of eq. 5.3 recomputed from the
//! state, and bit-for-bit determinism.
//!
//! Every tolerance is derived in a comment from the model's parameters (Table 3.1, the
//! contact constants of eqs. 3.17–3.19, the servo and aid gains) or from the properties of
//! semi-implicit Euler; the measured numbers are printed with `eprintln!` (run with
//! `cargo test --release --test physics -- --nocapture`).

use nalgebra::{UnitQuaternion, Vector3};
use quadgait::gait::pose::standing_state;
use quadgait::physics::contact::contact_potential_energy;
use quadgait::physics::dynamics::{forward_kinematics, kinetic_energy, potential_energy};
use quadgait::physics::model::{
    Model, ModelParams, KNEE_POINTS_START, N_BODIES, N_CONTACTS, N_JOINTS,
};
use quadgait::physics::state::{Data, State};
use quadgait::{step, Controls};

/// Stance height of every scenario, m (hips 0.5 m above the soles).
const STANCE_HEIGHT: f64 = 0.5;
/// Drop height of the passive drop, m: the whole standing pose is lifted by this much, so its
/// lowest points (the soles) start 0.5 m above the ground and the base at z = 0.5 + 0.5 m.
const DROP_HEIGHT: f64 = 0.5;
/// Initial trunk roll of the walking-aid test, rad.
const AID_ROLL: f64 = 0.1;

fn model_with_dt(dt: f64) -> Model {
    let mut p = ModelParams::default();
    p.integrator.dt = dt;
    Model::new(p).expect("valid parameters")
}

fn weight(model: &Model) -> f64 {
    model.total_mass * model.params.integrator.gravity
}

fn vertical_contact_force(data: &Data) -> f64 {
    data.contact_force.iter().map(|f| f.z).sum()
}

/// World position of every contact point (after `forward_kinematics` on `data`).
fn contact_points(model: &Model, data: &Data) -> [Vector3<f64>; N_CONTACTS] {
    std::array::from_fn(|i| {
        data.world_placement[model.contact_body[i]].point(&model.contact_point[i])
    })
}

fn lowest_point(model: &Model, state: &State) -> f64 {
    let mut data = Data::default();
    forward_kinematics(model, state, &mut data);
    contact_points(model, &data)
        .iter()
        .map(|p| p.z)
        .fold(f64::INFINITY, f64::min)
}

/// Elastic energy of the joint-limit stops, J: `½ k (q − limit)²` beyond a limit. The stop
/// spring is part of the passive mechanics (servo.rs applies `k (limit − q)`), so it belongs
/// in the mechanical energy exactly like the contact springs; leaving it out would make E
/// "rise" whenever a joint comes back out of a stop.
fn stop_energy(model: &Model, state: &State) -> f64 {
    let k = model.params.servo.limit_stiffness;
    (0..N_JOINTS)
        .map(|j| {
            let q = state.joint_positions[j];
            let beyond = (q - model.joint_upper[j]).max(0.0) + (q - model.joint_lower[j]).min(0.0);
            0.5 * k * beyond * beyond
        })
        .sum()
}

/// Mechanical energy E = kinetic + gravitational + contact elastic + joint-stop elastic (J),
/// and the kinetic part alone. Overwrites the kinematics in `probe`.
fn mechanical_energy(model: &Model, state: &State, probe: &mut Data) -> (f64, f64) {
    forward_kinematics(model, state, probe);
    let kinetic = kinetic_energy(model, probe);
    let total = kinetic
        + potential_energy(model, probe)
        + contact_potential_energy(model, state, probe)
        + stop_energy(model, state);
    (total, kinetic)
}

/// The standing pose lifted by `lift` m, servos off, aid off.
fn drop_start(model: &Model, lift: f64) -> (State, Controls) {
    let mut s = standing_state(model, STANCE_HEIGHT, 0.0).expect("valid stance");
    s.base_position.z += lift;
    let controls = Controls {
        joint_reference: s.joint_positions,
        servos: false,
        aid: false,
        push_force: quadgait::physics::spatial::Vec3::zeros(),
        trunk_angles: None,
    };
    (s, controls)
}

/// Tunnelling bound, m: even if the whole impact energy M g h of the drop were stored in the
/// springs of the fewest points that can hold the robot up (3, a tripod), they would sink
/// δ = sqrt(2 M g h / (3 K_z)) = 57 mm; deeper means the ground failed to stop the fall.
/// (The static version, M g / (3 K_z) = 3.3 mm, applies at rest but not to the impact: the
/// passive legs fold onto their knee stops and the contact forces reach ≈ 12 kN in total for
/// a few ms; the measured deepest point, ≈ 27 mm, is 8 times the static value.)
fn tunnel_depth(model: &Model) -> f64 {
    (2.0 * weight(model) * DROP_HEIGHT / (3.0 * model.params.contact.stiffness)).sqrt()
}

/// What a passive drop measured.
struct DropRun {
    /// Initial mechanical energy, J.
    e0: f64,
    /// Deepest contact point ever, m (negative = below the ground).
    min_point_z: f64,
    /// Largest rise of E above its running minimum, J.
    max_rise: f64,
    /// Largest per-step excess of ΔE over that step's crossing bound (see `run_drop`), J.
    worst_excess: f64,
    /// Sum of the crossing bounds over the run, J.
    crossing_total: f64,
    /// Largest ratio of ½ m_b v_b² (any body's centre of mass) to the energy available.
    max_speed_ratio: f64,
    /// Last time the kinetic energy was at or above `REST_KINETIC`, s.
    last_moving: f64,
    /// State and step outputs at the end.
    end: (State, Data),
}

/// Kinetic energy below which the robot counts as at rest, J: the whole 100 kg moving at
/// 0.14 mm/s, far below anything visible at the 1 ms frame rate.
const REST_KINETIC: f64 = 1e-6;

/// Round-off floor of the per-step energy balance, J. E ≈ 800 J is a sum of ~60 terms, each
/// good to a few ulps (1e-16 relative), so the difference of two E's carries ~1e-13 J of
/// noise; 1e-9 J is four orders above that and seven below the smallest touchdown
/// injection seen (0.01 J).
const ENERGY_ROUNDOFF: f64 = 1e-9;

/// Drops the robot from `DROP_HEIGHT + extra` m and runs `duration` s at `dt`.
///
/// Energy bookkeeping. Semi-implicit Euler with a penalty spring-damper (K, B) conserves the
/// modified energy `E − ½ K dt z ż` exactly when B = 0, so inside contact the true energy
/// changes per step by `−B ż² dt + ½ K dt² (ż² + z z̈)` (leading order, per point); the
/// damper outweighs the O(dt) oscillation term, and E can only fall, while `K dt / 2 < B`,
/// i.e. `dt < 2 B_z / K_z = 10 ms` for the ground and `2 d / k = 20 ms` for the joint stops,
/// whatever the mass involved. In free flight the scheme loses `½ m g² dt²` per
/// step. The one place it injects energy is a step in which a spring switches on or off:
/// a point crossing z = 0 during the step ends at a depth it reached without feeling any
/// force (entry), or felt the force of its deepest point over the whole step (exit); either
/// way the gain is at most `½ K Δz²`, Δz the point's vertical travel in that step (≈ v dt),
/// and likewise `½ K_xy |Δp_xy|²` for the anchor spring and `½ k Δq²` for a joint entering
/// or leaving a stop. So the test asserts at every step `ΔE ≤ Σ_crossings ½ K Δ² +
/// ENERGY_ROUNDOFF`: E never rises except by this O(dt²)-per-event amount.
fn run_drop(dt: f64, extra: f64, duration: f64) -> DropRun {
    let model = model_with_dt(dt);
    let c = &model.params.contact;
    let k_stop = model.params.servo.limit_stiffness;
    let (mut s, controls) = drop_start(&model, DROP_HEIGHT + extra);
    let mut data = Data::default();
    let mut probe = Data::default();
    let (e0, _) = mechanical_energy(&model, &s, &mut probe);
    let mut points = contact_points(&model, &probe);
    let mut prev_e = e0;
    let mut min_e = e0;
    let mut run = DropRun {
        e0,
        min_point_z: f64::INFINITY,
        max_rise: 0.0,
        worst_excess: f64::NEG_INFINITY,
        crossing_total: 0.0,
        max_speed_ratio: 0.0,
        last_moving: 0.0,
        end: (s, Data::default()),
    };
    // A body's kinetic energy cannot exceed the energy the drop makes available: E0 (taken
    // from z = 0), plus the injections allowed above, plus M g δ for the centre of mass
    // sinking at most the tunnelling depth δ below the ground.
    let available = |injected: f64| e0 + injected + weight(&model) * tunnel_depth(&model);
    let steps = (duration / dt).round() as usize;
    for _ in 0..steps {
        let q_before = s.joint_positions;
        step(&model, &mut s, &mut data, &controls).expect("the drop does not diverge");
        let (e, kinetic) = mechanical_energy(&model, &s, &mut probe);
        let now = contact_points(&model, &probe);
        let mut bound = 0.0;
        for (before, after) in points.iter().zip(now.iter()) {
            if (before.z > 0.0) != (after.z > 0.0) {
                let d = after - before;
                bound += 0.5 * c.stiffness * d.z * d.z
                    + 0.5 * c.slip_stiffness * (d.x * d.x + d.y * d.y);
            }
        }
        let joints = q_before.iter().zip(s.joint_positions.iter()).enumerate();
        for (j, (&before, &after)) in joints {
            let inside = |q: f64| (model.joint_lower[j]..=model.joint_upper[j]).contains(&q);
            if inside(before) != inside(after) {
                bound += 0.5 * k_stop * (after - before).powi(2);
            }
        }
        run.crossing_total += bound;
        run.worst_excess = run.worst_excess.max(e - prev_e - bound);
        run.max_rise = run.max_rise.max(e - min_e);
        min_e = min_e.min(e);
        prev_e = e;
        run.min_point_z = now.iter().map(|p| p.z).fold(run.min_point_z, f64::min);
        for b in 0..N_BODIES {
            let v = probe.velocity[b];
            let v_com = v.lin + v.ang.cross(&model.com[b]);
            let ratio = 0.5 * model.mass[b] * v_com.norm_squared() / available(run.crossing_total);
            run.max_speed_ratio = run.max_speed_ratio.max(ratio);
        }
        if kinetic >= REST_KINETIC {
            run.last_moving = s.time;
        }
        points = now;
    }
    run.end = (s, data);
    run
}

/// Point 3. Servos hold the stance angles, aid off.
///
/// Settling period 1 s: the slowest standing mode is the ≈ 4.5 Hz bounce of the trunk on the
/// servo-compliant legs (K_p = 2000 N·m/rad, K_d = 20 N·m·s/rad in series with the contact
/// springs), whose measured amplitude decays with a time constant of ≈ 0.23 s; its force
/// swing is 4 N (0.4 % of the weight) at 0.55 s, so 1 s (≈ 4 time constants) leaves ≈ 0.5 N.
#[test]
fn standing_robot_settles_carries_its_weight_and_does_not_creep() {
    let model = Model::thesis();
    let w = weight(&model);
    let mut s = standing_state(&model, STANCE_HEIGHT, 0.0).expect("valid stance");
    let controls = Controls::holding(s.joint_positions, false);
    let mut data = Data::default();
    let settle = (1.0 / model.dt()).round() as usize;
    let window = (5.0 / model.dt()).round() as usize;
    for _ in 0..settle {
        step(&model, &mut s, &mut data, &controls).unwrap();
    }
    let loaded = s.contact.active;
    let reference = data.contact_position;
    let (mut z_min, mut z_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut force_sum, mut worst_force) = (0.0, 0.0_f64);
    let mut creep = 0.0_f64;
    let mut max_slip_stretch = 0.0_f64;
    for _ in 0..window {
        step(&model, &mut s, &mut data, &controls).unwrap();
        z_min = z_min.min(s.base_position.z);
        z_max = z_max.max(s.base_position.z);
        let fz = vertical_contact_force(&data);
        force_sum += fz;
        worst_force = worst_force.max((fz - w).abs() / w);
        assert_eq!(
            s.contact.active, loaded,
            "a contact point lifted off or touched down at t = {:.3} s",
            s.time
        );
        for i in (0..N_CONTACTS).filter(|&i| loaded[i]) {
            creep = creep.max((data.contact_position[i] - reference[i]).norm());
            let f = data.contact_force[i];
            max_slip_stretch =
                max_slip_stretch.max(f.x.hypot(f.y) / model.params.contact.slip_stiffness);
        }
    }
    let mean_force = (force_sum / window as f64 - w).abs() / w;
    let n_loaded = loaded.iter().filter(|a| **a).count();
    eprintln!(
        "standing, 1 s settle + 5 s window at dt = {} s: trunk height {:.6} m, max-min {:.3e} m; \
         {n_loaded} loaded points, max contact-point displacement {:.3e} m (elastic anchor \
         stretch |f_xy|/K_xy up to {:.3e} m); sum f_z vs weight {w:.2} N: mean error {:.3e}, \
         worst instantaneous {:.3e} (relative)",
        model.dt(),
        s.base_position.z,
        z_max - z_min,
        creep,
        max_slip_stretch,
        mean_force,
        worst_force
    );
    // 1 mm: the brief's steadiness bound; it is 1.6× the whole static sink of the soles,
    // M g / (16 K_z) = 0.61 mm, so a trunk still bouncing or sagging would exceed it.
    assert!(
        z_max - z_min < 1e-3,
        "trunk height range {} m",
        z_max - z_min
    );
    // 0.1 mm creep tolerance. A foot that does not slide moves only by the elastic stretch
    // of its anchor spring (eq. 3.19), |f_xy| / K_xy, here a few µm (printed). Sliding under
    // the regularised friction of eq. 3.18 at a horizontal/vertical load ratio r goes at
    // ε r / B_xy, so 0.1 mm over 5 s flags any slide with r ≥ 3e-4; 0.1 mm is also 1/6 of
    // the static vertical sink (0.61 mm), the contact's own elastic length scale.
    assert!(creep < 1e-4, "contact points moved {creep} m");
    // 0.5 %: once settled there is no acceleration of the centre of mass, so Newton gives
    // sum f_z = M g exactly; the residual is the decayed bounce (≈ 0.5 N = 0.05 %).
    assert!(mean_force < 5e-3, "mean vertical force error {mean_force}");
    assert!(
        worst_force < 5e-3,
        "worst vertical force error {worst_force}"
    );
}

/// Point 4. Servos off, the standing pose lifted so that its soles start 0.5 m above the
/// ground (base at z = 0.5 + 0.5 m = 1.0 m), at dt = 1 ms and 0.5 ms.
#[test]
fn passive_drop_neither_tunnels_nor_gains_energy_and_comes_to_rest() {
    let model = Model::thesis();
    let w = weight(&model);
    let tunnel = tunnel_depth(&model);
    // At rest the weight is static; on the fewest points that can carry it (3) each sinks
    // M g / (3 K_z) = 3.3 mm.
    let static_three = w / (3.0 * model.params.contact.stiffness);
    // At rest after N = 2.5 s: the measured kinetic energy stays below 1e-6 J from
    // 2.2-2.3 s on (the last rocking on the front knees and soles decays with the contact and
    // joint damping); 2.5 s leaves margin, 3 s is simulated.
    let rest_after = 2.5;
    let mut rises = Vec::new();
    for dt in [1e-3, 5e-4] {
        let run = run_drop(dt, 0.0, 3.0);
        let (s, data) = &run.end;
        let fz = vertical_contact_force(data);
        let knee_trunk: f64 = data.contact_force[KNEE_POINTS_START..]
            .iter()
            .map(|f| f.z)
            .sum();
        let rest_depth = data
            .contact_position
            .iter()
            .map(|p| -p.z)
            .fold(0.0, f64::max);
        let (e_end, _) = mechanical_energy(&model, s, &mut Data::default());
        eprintln!(
            "drop dt = {dt} s: E0 {:.3} J -> {e_end:.3} J; largest rise of E over its running \
             minimum {:.4} J, worst per-step excess over the crossing bound {:.3e} J (sum of \
             bounds {:.3} J); deepest point {:.4} m (bound -{tunnel:.4} m); largest body \
             kinetic energy / available {:.3}; last KE >= {REST_KINETIC:e} J at {:.3} s; \
             rest: base z {:.5} m, sum f_z {fz:.3} N ({:.2e} rel), knee+trunk points carry \
             {knee_trunk:.1} N, deepest point {rest_depth:.3e} m (static 3-point \
             {static_three:.3e} m)",
            run.e0,
            run.max_rise,
            run.worst_excess,
            run.crossing_total,
            run.min_point_z,
            run.max_speed_ratio,
            run.last_moving,
            s.base_position.z,
            (fz - w).abs() / w,
        );
        assert!(
            run.worst_excess <= ENERGY_ROUNDOFF,
            "dt = {dt}: E rose {} J beyond the crossing bound",
            run.worst_excess
        );
        assert!(
            run.min_point_z > -tunnel,
            "dt = {dt}: point at {} m",
            run.min_point_z
        );
        assert!(
            run.max_speed_ratio <= 1.0,
            "dt = {dt}: speeds exceed the energy bound"
        );
        assert!(
            run.last_moving < rest_after,
            "dt = {dt}: still moving at {} s",
            run.last_moving
        );
        // The trunk rests on the folded legs: knee (or trunk) points carry part of the
        // weight, the trunk centre is above the ground and no point sinks deeper than the
        // static 3-point depth.
        assert!(
            knee_trunk > 0.0,
            "dt = {dt}: nothing rests on knee/trunk points"
        );
        let trunk_half = 0.5 * model.params.robot.trunk_size[2];
        assert!(
            s.base_position.z > trunk_half - static_three,
            "dt = {dt}: trunk sunk to {} m",
            s.base_position.z
        );
        assert!(
            rest_depth < static_three,
            "dt = {dt}: resting {rest_depth} m deep"
        );
        // Static at rest: sum f_z = M g within 0.5 % (as for standing).
        assert!((fz - w).abs() / w < 5e-3, "dt = {dt}: rest force {fz} N");
        rises.push(run.max_rise);
    }
    eprintln!(
        "drop: largest energy rise {:.4} J at 1 ms, {:.4} J at 0.5 ms (both the first \
         touchdown of the 16 sole corners; its size depends on where the touchdown falls \
         inside a step, see touchdown_energy_injection_is_second_order_in_dt)",
        rises[0], rises[1]
    );
}

/// Point 4, the energy tolerance quantified. The only energy the integrator injects is at a
/// spring's on/off step, at most `½ K Δz²` per point with Δz ≈ v dt (see `run_drop`): per
/// event O(dt²), not O(dt). Its actual size depends on where the touchdown instant falls
/// inside a step, so the drop is repeated with the height shifted by eighths of v dt (the
/// touchdown phase) and the largest rise over the phases is compared between dt and dt/2.
/// The worst case is all 16 sole corners landing together at v = sqrt(2 g h):
/// 16 · ½ K_z (v dt)² = 7.8 J at 1 ms (0.9 % of E0), 2.0 J at 0.5 ms.
#[test]
fn touchdown_energy_injection_is_second_order_in_dt() {
    let model = Model::thesis();
    let g = model.params.integrator.gravity;
    let v = (2.0 * g * DROP_HEIGHT).sqrt();
    let soles = 16.0;
    let mut worst = Vec::new();
    for dt in [1e-3, 5e-4] {
        let phases: Vec<f64> = (0..8)
            .map(|k| run_drop(dt, v * dt * k as f64 / 8.0, 0.36).max_rise)
            .collect();
        let largest = phases.iter().copied().fold(0.0, f64::max);
        let bound = soles * 0.5 * model.params.contact.stiffness * (v * dt).powi(2);
        eprintln!(
            "touchdown energy rise at dt = {dt} s over 8 phases: {phases:.4?} J; largest \
             {largest:.4} J, worst case 16 ½ K (v dt)² = {bound:.4} J"
        );
        assert!(
            largest <= bound,
            "dt = {dt}: rise {largest} J above {bound} J"
        );
        worst.push(largest);
    }
    let ratio = worst[1] / worst[0];
    eprintln!("touchdown energy rise ratio (dt/2 : dt) = {ratio:.3} (O(dt²): 0.25, O(dt): 0.5)");
    // Second order: halving dt must divide the worst rise by ≈ 4; 0.35 leaves room for the
    // coarse phase sampling and still rejects a first-order (0.5) injection.
    assert!(ratio < 0.35, "rise ratio {ratio}");
}

/// Roll α, pitch β, yaw γ (Z-Y-X, R = Rz(γ) Ry(β) Rx(α)) from the quaternion, and their rates
/// from the body angular velocity (p, q, r) by the Euler-rate relation
/// `α̇ = p + (q sin α + r cos α) tan β`, `β̇ = q cos α − r sin α`,
/// `γ̇ = (q sin α + r cos α) / cos β`.
fn euler_angles_and_rates(s: &State) -> ([f64; 3], [f64; 3]) {
    let q = s.base_orientation.quaternion();
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    let om = s.base_angular_velocity;
    let (sa, ca) = roll.sin_cos();
    let lateral = om.y * sa + om.z * ca;
    let rates = [
        om.x + lateral * pitch.tan(),
        om.y * ca - om.z * sa,
        lateral / pitch.cos(),
    ];
    ([roll, pitch, yaw], rates)
}

/// The standing pose rolled by `AID_ROLL` about the base x axis, then lowered or lifted so
/// that its lowest point just touches the ground; servos hold the stance angles.
fn rolled_start(model: &Model, aid: bool) -> (State, Controls) {
    let mut s = standing_state(model, STANCE_HEIGHT, 0.0).expect("valid stance");
    s.base_orientation = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), AID_ROLL);
    s.base_position.z -= lowest_point(model, &s);
    (s, Controls::holding(s.joint_positions, aid))
}

/// Runs `steps` steps; returns the first time after which |roll| stays below 0.01 rad, and
/// the largest mismatch between `data.aid_torque` and `K α + B α̇` computed here from the
/// state before each step (N·m, relative to 1 + |u|).
fn roll_recovery(model: &Model, aid: bool, steps: usize) -> (f64, f64) {
    let (k, b) = (model.params.aid.stiffness, model.params.aid.damping);
    let (mut s, controls) = rolled_start(model, aid);
    let mut data = Data::default();
    let mut settled_at = 0.0;
    let mut mismatch = 0.0_f64;
    for _ in 0..steps {
        let (angles, rates) = euler_angles_and_rates(&s);
        step(model, &mut s, &mut data, &controls).unwrap();
        for axis in 0..3 {
            let expected = if aid {
                k * angles[axis] + b * rates[axis]
            } else {
                0.0
            };
            let err = (data.aid_torque[axis] - expected).abs() / (1.0 + expected.abs());
            mismatch = mismatch.max(err);
        }
        if euler_angles_and_rates(&s).0[0].abs() >= 0.01 {
            settled_at = s.time;
        }
    }
    (settled_at, mismatch)
}

/// Point 5. Trunk rolled 0.1 rad, servos holding, aid on (eq. 5.3, K = 250 N·m/rad,
/// B = 1500 N·m·s/rad).
///
/// Roll-back time. Gravity tips the trunk about its low-side feet with a lever of about a
/// quarter metre (torque ≈ M g · 0.25 m ≈ 245 N·m at first), and the aid's damper resists with
/// B α̇, so the roll rate is ≈ 245 / 1500 = 0.16 rad/s and 0.1 → 0.01 rad takes ≈ 0.55 s
/// (the aid's own spring alone, time constant B / K = 6 s, would be far slower). Stated time:
/// |roll| < 0.01 rad within 1 s and for good. Without the aid the roll-back is not held back
/// by B, so it must be faster: that checks the torque acts on the trunk with the damping sign
/// (`data.aid_torque` alone could be right while the applied wrench is not).
#[test]
fn walking_aid_torque_follows_eq_5_3_and_rolls_the_trunk_back() {
    let model = Model::thesis();
    let steps = (2.0 / model.dt()).round() as usize;
    let (with_aid, mismatch) = roll_recovery(&model, true, steps);
    let (without_aid, mismatch_off) = roll_recovery(&model, false, steps);
    eprintln!(
        "aid: |roll| < 0.01 rad from {with_aid:.3} s on with the aid, {without_aid:.3} s \
         without; worst |aid_torque − (K α + B α̇)| / (1 + |u|) = {mismatch:.3e} (aid on), \
         {mismatch_off:.3e} (aid off, expected 0)"
    );
    // Two exact formulas for the same u in f64 differ by a few ulps of u and of the B α̇
    // term (|u| ≲ 400 N·m): 1e-9 relative is ~1e6 ulps, and a wrong gain, sign or angle
    // convention is off by O(1).
    assert!(mismatch < 1e-9, "aid torque mismatch {mismatch}");
    assert_eq!(mismatch_off, 0.0, "aid torque reported while off");
    assert!(with_aid < 1.0, "roll still above 0.01 rad at {with_aid} s");
    assert!(
        without_aid < with_aid,
        "the aid does not slow the roll-back ({with_aid} s vs {without_aid} s without)"
    );
}

/// The bits of the state the dynamics read: q, v, the time, which contact points are active
/// and the anchors of the active ones (an anchor is meaningful only while its point is in
/// contact, eq. 3.19).
fn dynamic_bits(s: &State) -> Vec<u64> {
    let mut bits: Vec<u64> = s
        .q()
        .iter()
        .chain(s.v().iter())
        .chain(std::iter::once(&s.time))
        .map(|x| x.to_bits())
        .collect();
    for (active, anchor) in s.contact.active.iter().zip(s.contact.anchor.iter()) {
        bits.push(u64::from(*active));
        if *active {
            bits.extend(anchor.iter().map(|x| x.to_bits()));
        }
    }
    bits
}

/// Every bit of the state: the dynamic bits and the anchors of the inactive points too.
fn state_bits(s: &State) -> Vec<u64> {
    let mut bits = dynamic_bits(s);
    bits.extend(s.contact.anchor.iter().flatten().map(|x| x.to_bits()));
    bits
}

fn advance(model: &Model, s: &mut State, data: &mut Data, controls: &Controls, steps: usize) {
    for _ in 0..steps {
        step(model, s, data, controls).unwrap();
    }
}

/// Point 6. The rolled start with servos and aid exercises contact touchdowns and anchors,
/// the aid, the servos and the articulated dynamics; 2000 steps (2 s). Every variant must
/// reproduce the reference run's full state bit for bit.
#[test]
fn same_initial_state_gives_bit_identical_trajectories() {
    const STEPS: usize = 2000;
    let model = Model::thesis();
    let (start, controls) = rolled_start(&model, true);
    let finish = |mut s: State, data: &mut Data, steps: usize| {
        advance(&model, &mut s, data, &controls, steps);
        s
    };
    let reference = finish(start, &mut Data::default(), STEPS);
    let mut runs = vec![(
        "fresh data again",
        finish(start, &mut Data::default(), STEPS),
    )];
    // Scratch data left over from an unrelated run (a drop): `Data` must carry nothing from
    // one step to the next.
    let mut stale = run_drop(1e-3, 0.0, 0.5).end.1;
    runs.push(("stale data", finish(start, &mut stale, STEPS)));
    // Copy the state half way (`State` is `Copy`: the copy is its clone) and finish both,
    // the original with its own data, the copy with fresh data.
    let mut data = Data::default();
    let half = finish(start, &mut data, STEPS / 2);
    let copy = half;
    runs.push(("split run", finish(half, &mut data, STEPS / 2)));
    runs.push((
        "copied state",
        finish(copy, &mut Data::default(), STEPS / 2),
    ));
    // Two threads at once, sharing the model.
    let threads: Vec<State> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|_| scope.spawn(|| finish(start, &mut Data::default(), STEPS)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    runs.extend(["thread 0", "thread 1"].into_iter().zip(threads));
    let mut failures = Vec::new();
    for (name, s) in &runs {
        if dynamic_bits(s) != dynamic_bits(&reference) {
            failures.push(format!("{name}: q, v or active contacts differ"));
        } else if state_bits(s) != state_bits(&reference) {
            let stale_anchors = (0..N_CONTACTS)
                .filter(|&i| s.contact.anchor[i] != reference.contact.anchor[i])
                .count();
            failures.push(format!(
                "{name}: dynamics identical, but {stale_anchors} anchors of inactive contact \
                 points differ"
            ));
        }
    }
    eprintln!(
        "determinism: {} state words after {STEPS} steps (t = {} s) compared in {} runs \
         (fresh, stale data, split, copied state, 2 threads); failures: {failures:?}",
        state_bits(&reference).len(),
        reference.time,
        runs.len()
    );
    assert!(failures.is_empty(), "not bit-identical: {failures:?}");
}
