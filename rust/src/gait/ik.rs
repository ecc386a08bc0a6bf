//! Closed-form inverse and forward kinematics of one 4-DoF leg (thesis §3.1,
//! eqs. (3.1)–(3.15)), written for the quadgait joint convention.
//!
//! # Frames and joint convention
//! All positions are in the hip frame H of the leg: origin at the hip joint,
//! axes parallel to the trunk frame (x forward, y left, z up), in metres.
//! Angles are in radians; all zero means the leg hangs straight down with the
//! foot horizontal and pointing forward. The chain is
//!
//! `toe = Rx(q1) * ( Ry(q2) * ( (0,0,-a) + Ry(q3) * ( (0,0,-b) + Ry(q4) * (c,0,0) ) ) )`
//!
//! with `Rx`, `Ry` the right-handed elementary rotations, `a` the thigh, `b`
//! the shank and `c` the foot length. Positive `q2` swings the thigh
//! backwards. The inverse kinematics always returns the knee branch
//! `q3 >= 0`, which puts the knee ahead of the hip–ankle line. The foot pitch
//! is `mu = q2 + q3 + q4`; the foot line points along
//! `Rx(q1) * (cos mu, 0, -sin mu)`, so `mu = 0` keeps the foot parallel to
//! the trunk's x–y plane.
//!
//! # Mapping to the thesis
//! * (3.1): the thesis measures `q1` as `atan2(y, x)` in its own frames; here
//!   the abduction axis is x and the leg hangs along -z, so the leg plane is
//!   found as `q1 = atan2(y, -z)`. This always puts the toe on the -z side of
//!   the leg plane; the flipped branch `q1 ± pi` (leg swung over the hip) is
//!   never used.
//! * (3.2)–(3.5): the ankle point is the toe minus the foot vector
//!   `c * Rx(q1) * (cos mu, 0, -sin mu)` (the vector printed in (3.3) is not
//!   a unit vector), expressed directly in the sagittal leg plane.
//! * (3.6)–(3.11): planar two-link solution of hip → knee → ankle.
//! * (3.13)–(3.15): the foot pitch `gamma = mu` is the requested target, so
//!   (3.14) reduces to `gamma = mu` and `q4 = mu - q2 - q3`.

use crate::math::wrap_pi;
use crate::physics::model::RobotParams;
use crate::physics::transcendental::{atan2, sin_cos};

/// Distance (m) from the toe point down to the sole of the foot, measured in
/// the foot frame (vertical when `mu = 0` and the trunk is level): the
/// 0.22 x 0.05 x 0.05 m foot box of the model is centred on the ankle–toe
/// line, so its sole lies half its height below the toe.
pub const FOOT_HALF_HEIGHT: f64 = 0.5 * RobotParams::THESIS.foot_section[1];

/// Joint angles (rad) returned for non-finite input or invalid geometry: the
/// zero posture (leg straight down, foot horizontal), which is always a
/// valid configuration of the chain.
pub const SAFE_POSTURE: [f64; 4] = [0.0; 4];

/// Ankle distances (m) below this are treated as having no hip–ankle ray.
const DEGENERATE_DISTANCE: f64 = 1e-12;

/// Link lengths of one leg (m), thesis Table 3.1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegGeometry {
    /// Hip-to-knee length `a` (m), along -z of the thigh frame.
    pub thigh: f64,
    /// Knee-to-ankle length `b` (m), along -z of the shank frame.
    pub shank: f64,
    /// Ankle-to-toe length `c` (m), along +x of the foot frame.
    pub foot: f64,
}

impl LegGeometry {
    /// The thesis robot (Table 3.1): thigh 0.28 m, shank 0.27 m, foot 0.22 m, read from
    /// the model's [`RobotParams::THESIS`] (the one source of the link lengths).
    pub const THESIS: Self = Self {
        thigh: RobotParams::THESIS.thigh_length,
        shank: RobotParams::THESIS.shank_length,
        foot: RobotParams::THESIS.foot_length,
    };

    /// True when thigh and shank are finite and positive and the foot is
    /// finite and non-negative, i.e. when eqs. (3.6)–(3.11) are well defined.
    pub fn is_valid(&self) -> bool {
        self.thigh.is_finite()
            && self.thigh > 0.0
            && self.shank.is_finite()
            && self.shank > 0.0
            && self.foot.is_finite()
            && self.foot >= 0.0
    }
}

/// Result of [`leg_ik`] (one per leg from [`legs_ik`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint angles `[q1, q2, q3, q4]` (rad): `q1`, `q2`, `q4` in (-pi, pi],
    /// `q3` in [0, pi] (knee branch of eq. (3.8) with the + sign).
    pub q: [f64; 4],
    /// True when the target could not be met exactly: the ankle point was out
    /// of reach or degenerate and was moved onto the workspace boundary, or
    /// the input was non-finite and [`SAFE_POSTURE`] was returned.
    pub clamped: bool,
}

/// `sqrt(x² + y²)`; the overflow-safe (and much slower) `hypot` only for huge inputs.
#[inline]
fn norm2(x: f64, y: f64) -> f64 {
    if x.abs() < 1e150 && y.abs() < 1e150 {
        (x * x + y * y).sqrt()
    } else {
        x.hypot(y)
    }
}

/// The solution returned for non-finite input or invalid geometry.
const SAFE_SOLUTION: IkSolution = IkSolution {
    q: SAFE_POSTURE,
    clamped: true,
};

/// Closed-form leg inverse kinematics, eqs. (3.1)–(3.15).
///
/// `toe` is the toe-tip target in the hip frame H (m) and `mu` the foot pitch
/// target (rad, `mu = q2 + q3 + q4`, 0 = foot parallel to the trunk's x–y
/// plane, taken modulo 2pi). Returns the joint angles on the `q3 >= 0` knee
/// branch.
///
/// The workspace for a given `mu` is the set of targets whose ankle point
/// (toe minus the foot vector, eq. (3.3)) lies at a distance `l` from the hip
/// with `|a - b| <= l <= a + b`. Outside it (or when `l` is too small to
/// define a direction) the ankle point is moved along the hip–ankle ray to
/// the nearest boundary (straight down the leg plane if there is no ray),
/// the foot pitch `mu` is still met, and `clamped` is set; the forward
/// kinematics of the result then lies on the workspace boundary. A target on
/// the hip's x axis (`y = z = 0`) leaves `q1` free; `q1 = 0` is used. The
/// output is finite for all finite input; non-finite input or an invalid
/// `geom` (see [`LegGeometry::is_valid`]) returns [`SAFE_POSTURE`] with
/// `clamped = true`.
pub fn leg_ik(geom: &LegGeometry, toe: [f64; 3], mu: f64) -> IkSolution {
    let [x, y, z] = toe;
    if !(geom.is_valid() && x.is_finite() && y.is_finite() && z.is_finite() && mu.is_finite()) {
        return SAFE_SOLUTION;
    }
    let (q1, rho) = leg_plane(y, z);
    let pitch = FootPitch::new(mu);
    let ([q2, q3, q4], clamped) = sagittal(geom, x, rho, &pitch);
    IkSolution {
        q: [q1, q2, q3, q4],
        clamped,
    }
}

/// [`leg_ik`] of four toe targets (m, each leg's hip frame, leg order) at one foot pitch
/// `mu` (rad), bit for bit `toes.map(|t| leg_ik(geom, t, mu))`, with the work shared: the
/// geometry and `mu` are checked and `mu`'s sine and cosine taken once, and the in-plane
/// part (eqs. 3.2–3.15, three of the four `atan2`) is solved once per distinct pair
/// (forward coordinate `x`, leg-plane distance `rho`): it depends on nothing else, and
/// legs whose oscillators run in phase (the diagonal pairs of the trot, the lateral ones of
/// the pace, the front and hind ones of the bound) have bit-identical pairs.
pub fn legs_ik(geom: &LegGeometry, toes: &[[f64; 3]; 4], mu: f64) -> [IkSolution; 4] {
    let mut out = [SAFE_SOLUTION; 4];
    if !(geom.is_valid() && mu.is_finite()) {
        return out;
    }
    let pitch = FootPitch::new(mu);
    // Bits of (x, rho) of each solved leg: equal bits, equal in-plane solution.
    let mut solved: [Option<(u64, u64)>; 4] = [None; 4];
    for (l, &[x, y, z]) in toes.iter().enumerate() {
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            continue;
        }
        let (q1, rho) = leg_plane(y, z);
        let key = (x.to_bits(), rho.to_bits());
        let ([q2, q3, q4], clamped) = match (0..l).find(|&k| solved[k] == Some(key)) {
            Some(k) => {
                let [_, q2, q3, q4] = out[k].q;
                ([q2, q3, q4], out[k].clamped)
            }
            None => sagittal(geom, x, rho, &pitch),
        };
        solved[l] = Some(key);
        out[l] = IkSolution {
            q: [q1, q2, q3, q4],
            clamped,
        };
    }
    out
}

/// Eq. (3.1): `q1` and the distance `rho` (m) of the toe from the hip's x axis; in the leg
/// plane the toe sits at `(x, -rho)`. A toe below the hip axis in the hip's x–z plane
/// (`y = ±0`, `z < 0`, `rho > 0`) has `q1 = atan2(±0, -z) = ±0` exactly (IEEE 754 §9.2.1,
/// C Annex F.10.1.4), taken without evaluating [`atan2`].
#[inline]
fn leg_plane(y: f64, z: f64) -> (f64, f64) {
    let rho = norm2(y, z);
    let q1 = if rho > 0.0 {
        if y == 0.0 && z < 0.0 {
            y
        } else {
            wrap_pi(atan2(y, -z))
        }
    } else {
        0.0
    };
    (q1, rho)
}

/// The foot pitch target wrapped to (-pi, pi] (exact; keeps `q4` accurate for `mu` far
/// outside) with its sine and cosine.
struct FootPitch {
    mu: f64,
    sin: f64,
    cos: f64,
}

impl FootPitch {
    #[inline]
    fn new(mu: f64) -> FootPitch {
        let mu = wrap_pi(mu);
        let (sin, cos) = sin_cos(mu);
        FootPitch { mu, sin, cos }
    }
}

/// Eqs. (3.2)–(3.15) in the leg plane for a valid `geom` and a finite toe at `(x, -rho)`:
/// `[q2, q3, q4]` (rad) and whether the ankle point had to be moved onto the workspace
/// boundary (see [`leg_ik`]).
#[inline]
fn sagittal(geom: &LegGeometry, x: f64, rho: f64, pitch: &FootPitch) -> ([f64; 3], bool) {
    let (a, b, c) = (geom.thigh, geom.shank, geom.foot);
    // (3.3): ankle point in the leg plane (forward, up coordinates).
    let ankle_x = x - c * pitch.cos;
    let ankle_z = -rho + c * pitch.sin;
    let distance = norm2(ankle_x, ankle_z);

    let (min_reach, max_reach) = ((a - b).abs(), a + b);
    let degenerate = distance <= DEGENERATE_DISTANCE;
    let clamped = degenerate || distance > max_reach || distance < min_reach;
    // Angle of the hip→ankle ray from -z towards -x, the sense of q2 (β in (3.11)).
    let ray = if degenerate {
        0.0
    } else {
        atan2(-ankle_x, -ankle_z)
    };
    let reach = distance.clamp(min_reach, max_reach);

    // (3.6)–(3.9); the clamp only absorbs rounding at the boundary.
    let cos_q3 = ((reach * reach - a * a - b * b) / (2.0 * a * b)).clamp(-1.0, 1.0);
    let sin_q3 = ((1.0 - cos_q3) * (1.0 + cos_q3)).sqrt();
    let q3 = atan2(sin_q3, cos_q3);
    // (3.10)–(3.11).
    let alpha = atan2(b * sin_q3, a + b * cos_q3);
    let q2 = wrap_pi(ray - alpha);
    // (3.13)–(3.15) with gamma = mu.
    let q4 = wrap_pi(pitch.mu - q2 - q3);
    ([q2, q3, q4], clamped)
}

/// Forward kinematics of the chain in the module docs (the inverse of
/// eqs. (3.1)–(3.15)).
///
/// `q = [q1, q2, q3, q4]` in rad. Returns the toe-tip position in the hip
/// frame H (m) and the foot pitch `mu = q2 + q3 + q4` (eq. (3.13)) wrapped
/// to (-pi, pi].
pub fn leg_fk(geom: &LegGeometry, q: [f64; 4]) -> ([f64; 3], f64) {
    let [q1, q2, q3, q4] = q;
    let (a, b, c) = (geom.thigh, geom.shank, geom.foot);
    let knee_angle = q2 + q3;
    let mu = knee_angle + q4;
    // Toe in the leg plane before the abduction rotation Rx(q1).
    let (sin_q2, cos_q2) = sin_cos(q2);
    let (sin_knee, cos_knee) = sin_cos(knee_angle);
    let (sin_mu, cos_mu) = sin_cos(mu);
    let planar_x = -a * sin_q2 - b * sin_knee + c * cos_mu;
    let planar_z = -a * cos_q2 - b * cos_knee - c * sin_mu;
    let (sin_q1, cos_q1) = sin_cos(q1);
    (
        [planar_x, -planar_z * sin_q1, planar_z * cos_q1],
        wrap_pi(mu),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const GEOM: LegGeometry = LegGeometry::THESIS;

    #[test]
    fn thesis_geometry_is_table_3_1_read_from_the_model() {
        // Same bits as the literals this geometry had before it was derived from the model.
        assert_eq!(GEOM.thigh.to_bits(), 0.28f64.to_bits());
        assert_eq!(GEOM.shank.to_bits(), 0.27f64.to_bits());
        assert_eq!(GEOM.foot.to_bits(), 0.22f64.to_bits());
        assert_eq!(FOOT_HALF_HEIGHT.to_bits(), 0.025f64.to_bits());
    }

    type Mat3 = [[f64; 3]; 3];

    fn rot_x(angle: f64) -> Mat3 {
        let (s, c) = angle.sin_cos();
        [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
    }

    fn rot_y(angle: f64) -> Mat3 {
        let (s, c) = angle.sin_cos();
        [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    }

    fn mul(m: Mat3, v: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
    }

    fn add(u: [f64; 3], v: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| u[i] + v[i])
    }

    fn dist(u: [f64; 3], v: [f64; 3]) -> f64 {
        (0..3).map(|i| (u[i] - v[i]).powi(2)).sum::<f64>().sqrt()
    }

    /// The chain exactly as written in the module docs, with matrices.
    fn fk_by_matrices(q: [f64; 4]) -> [f64; 3] {
        let foot = mul(rot_y(q[3]), [GEOM.foot, 0.0, 0.0]);
        let shank = mul(rot_y(q[2]), add([0.0, 0.0, -GEOM.shank], foot));
        let thigh = mul(rot_y(q[1]), add([0.0, 0.0, -GEOM.thigh], shank));
        mul(rot_x(q[0]), thigh)
    }

    /// Ankle point of the target as defined in `leg_ik`'s docs, in H.
    fn ankle_of(toe: [f64; 3], q1: f64, mu: f64) -> [f64; 3] {
        let dir = mul(rot_x(q1), [mu.cos(), 0.0, -mu.sin()]);
        std::array::from_fn(|i| toe[i] - GEOM.foot * dir[i])
    }

    /// SplitMix64, so the tests need no dependency and are reproducible.
    struct Rng(u64);

    impl Rng {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn fk_matches_the_documented_matrix_chain() {
        let mut rng = Rng(1);
        for _ in 0..1000 {
            let q = std::array::from_fn(|_| rng.uniform(-PI, PI));
            let (toe, mu) = leg_fk(&GEOM, q);
            assert!(dist(toe, fk_by_matrices(q)) < 1e-14);
            assert!(wrap_pi(mu - (q[1] + q[2] + q[3])).abs() < 1e-14);
        }
        let (toe, mu) = leg_fk(&GEOM, [0.0; 4]);
        assert!(dist(toe, [0.22, 0.0, -0.55]) < 1e-15);
        assert_eq!(mu, 0.0);
    }

    #[test]
    fn positive_hip_pitch_swings_the_thigh_backwards() {
        let (toe, _) = leg_fk(&GEOM, [0.0, 0.3, 0.0, -0.3]);
        assert!(toe[0] < GEOM.foot);
    }

    #[test]
    fn fk_of_ik_reproduces_every_reachable_target_on_a_dense_grid() {
        let (a, b, c) = (GEOM.thigh, GEOM.shank, GEOM.foot);
        let extent = a + b + c + 0.01;
        let n = 41;
        let coordinate = |k: usize| -extent + 2.0 * extent * k as f64 / (n - 1) as f64;
        let mut reachable = 0;
        let mut unreachable = 0;
        for mu in [-PI / 2.0, -PI / 4.0, -0.1, 0.0, 0.3, PI / 4.0, PI / 2.0] {
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        let target = [coordinate(i), coordinate(j), coordinate(k)];
                        let rho = target[1].hypot(target[2]);
                        let l = (target[0] - c * mu.cos()).hypot(-rho + c * mu.sin());
                        let sol = leg_ik(&GEOM, target, mu);
                        assert!(sol.q.iter().all(|v| v.is_finite()));
                        if l > a + b + 1e-6 || l < (a - b).abs() - 1e-6 {
                            assert!(sol.clamped, "{target:?} {mu}");
                            unreachable += 1;
                        }
                        if l > a + b - 1e-6 || l < (a - b).abs() + 1e-6 {
                            continue;
                        }
                        reachable += 1;
                        assert!(!sol.clamped, "{target:?} {mu}");
                        assert!((0.0..=PI).contains(&sol.q[2]));
                        let (toe, mu_fk) = leg_fk(&GEOM, sol.q);
                        assert!(dist(toe, target) < 1e-9, "{target:?} {mu} {toe:?}");
                        assert!(wrap_pi(mu_fk - mu).abs() < 1e-9);
                    }
                }
            }
        }
        // The grid must actually sample both sides of the boundary densely.
        assert!(reachable > 50_000, "{reachable}");
        assert!(unreachable > 50_000, "{unreachable}");
    }

    #[test]
    fn ik_of_fk_recovers_joint_angles_on_the_knee_branch() {
        let mut rng = Rng(7);
        let mut checked = 0;
        while checked < 20_000 {
            let q = [
                rng.uniform(-1.4, 1.4),
                rng.uniform(-2.0, 2.0),
                rng.uniform(0.01, PI - 0.01),
                rng.uniform(-2.0, 2.0),
            ];
            let mu = q[1] + q[2] + q[3];
            let planar_z =
                -GEOM.thigh * q[1].cos() - GEOM.shank * (q[1] + q[2]).cos() - GEOM.foot * mu.sin();
            // (3.1) picks the plane with the toe below the hip axis, so only
            // such postures are recoverable.
            if planar_z > -1e-3 {
                continue;
            }
            let (toe, mu_fk) = leg_fk(&GEOM, q);
            let sol = leg_ik(&GEOM, toe, mu_fk);
            assert!(!sol.clamped);
            for (got, want) in sol.q.iter().zip(q) {
                assert!(wrap_pi(got - want).abs() < 1e-9, "{q:?} {:?}", sol.q);
            }
            checked += 1;
        }
    }

    #[test]
    fn unreachable_targets_are_clamped_onto_the_boundary_along_the_ray() {
        let (a, b) = (GEOM.thigh, GEOM.shank);
        let targets = [
            ([2.0, 0.3, -1.5], 0.0),
            ([0.0, 0.0, -0.9], 0.2),
            ([-0.5, -0.6, 0.4], -0.7),
            ([0.9, 0.0, 0.0], 0.0),
            ([0.225, 0.001, -0.004], 0.0),
            ([0.22, 0.0, 0.0], 0.0),
            ([1e300, -1e300, 1e308], 1e300),
            ([f64::MAX, f64::MAX, -f64::MAX], -3.0),
        ];
        for (target, requested_mu) in targets {
            let sol = leg_ik(&GEOM, target, requested_mu);
            let mu = wrap_pi(requested_mu);
            assert!(sol.clamped, "{target:?}");
            assert!(sol.q.iter().all(|v| v.is_finite()), "{target:?}");
            assert!(sol.q[2] >= 0.0);
            let (toe, mu_fk) = leg_fk(&GEOM, sol.q);
            assert!(wrap_pi(mu_fk - mu).abs() < 1e-9, "{target:?}");
            let reached = ankle_of(toe, sol.q[0], mu);
            let l = dist(reached, [0.0; 3]);
            assert!(
                (l - (a + b)).abs() < 1e-9 || (l - (a - b).abs()).abs() < 1e-9,
                "{target:?} {l}"
            );
            let wanted = ankle_of(target, sol.q[0], mu);
            let wanted_len = dist(wanted, [0.0; 3]);
            if target.iter().all(|v| v.abs() < 10.0) && wanted_len > 1e-9 {
                let cos_angle =
                    (0..3).map(|i| wanted[i] * reached[i]).sum::<f64>() / (wanted_len * l);
                assert!((cos_angle - 1.0).abs() < 1e-9, "{target:?}");
            }
        }
    }

    #[test]
    fn non_finite_input_or_bad_geometry_returns_the_safe_posture() {
        let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for value in bad {
            for slot in 0..4 {
                let mut input = [0.1, 0.0, -0.45, 0.0];
                input[slot] = value;
                let sol = leg_ik(&GEOM, [input[0], input[1], input[2]], input[3]);
                assert_eq!(
                    sol,
                    IkSolution {
                        q: SAFE_POSTURE,
                        clamped: true
                    }
                );
            }
        }
        let broken = LegGeometry { thigh: 0.0, ..GEOM };
        assert!(!broken.is_valid());
        assert!(leg_ik(&broken, [0.1, 0.0, -0.4], 0.0).clamped);
        assert!(legs_ik(&broken, &[[0.1, 0.0, -0.4]; 4], 0.0)
            .iter()
            .all(|s| *s == SAFE_SOLUTION));
        assert!(GEOM.is_valid());
    }

    fn bits(sol: &IkSolution) -> ([u64; 4], bool) {
        (sol.q.map(f64::to_bits), sol.clamped)
    }

    #[test]
    fn toe_in_the_hip_x_z_plane_gets_atan2_bits_for_q1() {
        for (y, z) in [(0.0, -0.45), (-0.0, -0.45), (-0.0, -1e-150), (0.0, -1e300)] {
            let q1 = leg_ik(&GEOM, [0.1, y, z], 0.0).q[0];
            assert_eq!(q1.to_bits(), atan2(y, -z).to_bits(), "{y} {z}");
        }
        // `rho = sqrt(z²)` underflows to 0: `q1 = +0` as for a toe on the hip axis.
        let q1 = leg_ik(&GEOM, [0.1, -0.0, -1e-300], 0.0).q[0];
        assert_eq!(q1.to_bits(), 0.0f64.to_bits());
        // Above the hip axis the libm path is taken: q1 = ±pi, wrapped to +pi.
        assert_eq!(leg_ik(&GEOM, [0.1, -0.0, 0.3], 0.0).q[0], PI);
    }

    #[test]
    fn legs_ik_is_leg_ik_bit_for_bit_and_shares_only_equal_in_plane_targets() {
        let mut rng = Rng(11);
        let special = [0.0, -0.0, 1e-300, 1e300, f64::NAN, f64::INFINITY];
        let geoms = [GEOM, LegGeometry { foot: 0.0, ..GEOM }];
        for n in 0..20_000 {
            let coordinate = |rng: &mut Rng| {
                if rng.uniform(0.0, 1.0) < 0.03 {
                    special[(rng.uniform(0.0, 6.0) as usize).min(5)]
                } else {
                    rng.uniform(-0.8, 0.8)
                }
            };
            let first = [
                coordinate(&mut rng),
                coordinate(&mut rng),
                coordinate(&mut rng),
            ];
            let mut toes = [first; 4];
            for toe in toes.iter_mut().skip(1) {
                // Mirrored (same x and rho, q1 negated), swapped y and z (same x and
                // rho, another q1), a new target, or the same one.
                *toe = match (rng.uniform(0.0, 4.0) as usize).min(3) {
                    0 => [first[0], -first[1], first[2]],
                    1 => [first[0], first[2], first[1]],
                    2 => [
                        coordinate(&mut rng),
                        coordinate(&mut rng),
                        coordinate(&mut rng),
                    ],
                    _ => first,
                };
            }
            let mu = if n % 2 == 0 {
                0.0
            } else {
                rng.uniform(-7.0, 7.0)
            };
            let geom = &geoms[n % 2];
            let together = legs_ik(geom, &toes, mu);
            for (toe, sol) in toes.iter().zip(&together) {
                assert_eq!(bits(sol), bits(&leg_ik(geom, *toe, mu)), "{toes:?} {mu}");
            }
        }
        assert!(legs_ik(&GEOM, &[[0.1, 0.0, -0.45]; 4], f64::NAN)
            .iter()
            .all(|s| *s == SAFE_SOLUTION));
    }
}
