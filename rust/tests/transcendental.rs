//! The step's elementary functions (`physics::transcendental`) against glibc's libm, and the
//! SIMD lanes against the scalar `f64` evaluation of the same functions.
//!
//! Accuracy: the largest error, in ulps of the libm value, over 2·10⁷ points — random
//! points of the simulator's ranges and of the whole stated domains, and their edges: the
//! doubles nearest every multiple of π/2 up to 2²⁰·π/2 (where the argument reduction
//! cancels most), the quadrant boundaries, the `atan` interval bounds, signed zeros,
//! subnormals, the reduction bound and beyond, infinities and NaN. The maxima are printed
//! (`cargo test --profile ci --test transcendental -- --nocapture`) and bounded.
//!
//! Determinism: the same points through `Lanes<4>` and `Lanes<8>`, compiled for the build's
//! baseline and for AVX2 and AVX-512F where the CPU has them, give the scalar bits (a NaN
//! only its NaN-ness).

use std::f64::consts::{FRAC_PI_2, PI};

use quadgait::physics::real::{Lanes, Real};
use quadgait::physics::transcendental::{atan2, rotation_exp, sin_cos, SIN_COS_REDUCED};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `|a − b|` in ulps of `b` (the spacing of doubles above `|b|`); 0 when both are the same
/// NaN-ness or equal, infinite when one is NaN and the other not.
fn ulps(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        return if a.is_nan() == b.is_nan() {
            0.0
        } else {
            f64::INFINITY
        };
    }
    if a == b {
        return 0.0;
    }
    let spacing = b.abs().next_up() - b.abs();
    (a - b).abs() / spacing
}

/// Random doubles with magnitudes log-uniform over `[2^lo, 2^hi]`, random sign.
fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    let m = (rng.random_range(lo..hi) * std::f64::consts::LN_2).exp();
    if rng.random::<bool>() {
        m
    } else {
        -m
    }
}

/// `x` and its `n` neighbours on each side.
fn around(x: f64, n: usize, out: &mut Vec<f64>) {
    out.push(x);
    let (mut up, mut down) = (x, x);
    for _ in 0..n {
        up = up.next_up();
        down = down.next_down();
        out.push(up);
        out.push(down);
    }
}

const SPECIAL: [f64; 14] = [
    0.0,
    -0.0,
    5e-324,
    -5e-324,
    2.2250738585072014e-308,
    -1e-300,
    1.4901161193847656e-8,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
    1.0,
    -1.0,
    1e300,
    -1e22,
];

fn sin_cos_points() -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut x = Vec::with_capacity(12_000_000);
    // The simulator's angles: joints, phases, Euler angles, push directions.
    for _ in 0..4_000_000 {
        x.push(rng.random_range(-2.0 * PI..2.0 * PI));
    }
    // The whole reduced domain, and beyond it.
    for _ in 0..2_000_000 {
        x.push(log_uniform(&mut rng, -40.0, 20.65));
    }
    for _ in 0..10_000 {
        x.push(log_uniform(&mut rng, 20.65, 1000.0));
    }
    // Nearest doubles to k·π/2 (most cancellation) and to (k + 1/2)·π/2 (quadrant switch).
    for k in 1..=(1u32 << 20) {
        around(k as f64 * FRAC_PI_2, 2, &mut x);
        if k < 1 << 16 {
            around((k as f64 + 0.5) * FRAC_PI_2, 2, &mut x);
        }
    }
    around(SIN_COS_REDUCED, 3, &mut x);
    x.extend(SPECIAL);
    x.extend(SPECIAL.map(|v| -v));
    x
}

fn atan2_points() -> Vec<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut p = Vec::with_capacity(8_100_000);
    for _ in 0..3_000_000 {
        p.push((rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)));
    }
    for _ in 0..3_000_000 {
        p.push((
            log_uniform(&mut rng, -80.0, 80.0),
            log_uniform(&mut rng, -80.0, 80.0),
        ));
    }
    for _ in 0..200_000 {
        p.push((
            log_uniform(&mut rng, -1074.0, 1023.0),
            log_uniform(&mut rng, -1074.0, 1023.0),
        ));
    }
    // The `atan` interval bounds of |y/x| (and 2⁶⁶), in each quadrant, through x = ±1 and a
    // random scale.
    let mut t = Vec::new();
    for b in [
        0.4375,
        0.6875,
        1.1875,
        2.4375,
        1.0,
        0.5,
        1.5,
        2f64.powi(66),
        2f64.powi(-27),
    ] {
        around(b, 300, &mut t);
    }
    for &r in &t {
        for (sy, sx) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            p.push((sy * r, sx));
            let s = rng.random_range(0.1..10.0);
            p.push((sy * r * s, sx * s));
        }
    }
    for &y in SPECIAL.iter().chain(&SPECIAL.map(|v| -v)) {
        for &x in SPECIAL.iter().chain(&SPECIAL.map(|v| -v)) {
            p.push((y, x));
        }
    }
    p
}

#[test]
fn sin_cos_is_within_1_ulp_of_libm() {
    let x = sin_cos_points();
    assert!(x.len() > 9_000_000, "{}", x.len());
    let (mut worst_sin, mut worst_cos) = ((0.0, 0.0), (0.0, 0.0));
    for &v in &x {
        let (s, c) = sin_cos(v);
        let (rs, rc) = v.sin_cos();
        let (es, ec) = (ulps(s, rs), ulps(c, rc));
        if es > worst_sin.0 {
            worst_sin = (es, v);
        }
        if ec > worst_cos.0 {
            worst_cos = (ec, v);
        }
        if v == 0.0 {
            assert_eq!(s.to_bits(), v.to_bits(), "sin(±0) = ±0");
        }
    }
    println!(
        "sin_cos on {} points: sin {:.3} ulp (x = {:e}), cos {:.3} ulp (x = {:e})",
        x.len(),
        worst_sin.0,
        worst_sin.1,
        worst_cos.0,
        worst_cos.1
    );
    assert!(worst_sin.0 <= 1.0 && worst_cos.0 <= 1.0);
}

#[test]
fn atan2_is_within_2_ulp_of_libm() {
    let p = atan2_points();
    assert!(p.len() > 6_000_000, "{}", p.len());
    let mut worst = (0.0, (0.0, 0.0));
    for &(y, x) in &p {
        let (a, r) = (atan2(y, x), y.atan2(x));
        if y.is_infinite() && x.is_infinite() {
            assert!(a.is_nan());
            continue;
        }
        if a == 0.0 || r == 0.0 {
            assert_eq!(a.to_bits(), r.to_bits(), "atan2({y:e}, {x:e}): signed zero");
        }
        let e = ulps(a, r);
        if e > worst.0 {
            worst = (e, (y, x));
        }
    }
    println!(
        "atan2 on {} points: {:.3} ulp at (y, x) = ({:e}, {:e})",
        p.len(),
        worst.0,
        worst.1 .0,
        worst.1 .1
    );
    assert!(worst.0 <= 2.0);
}

#[test]
fn rotation_exp_is_within_2_ulp_per_component() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // Along an axis |h| is exact, so the reference (cos |h|, sin |h|) is libm's alone.
    let mut worst_axis = (0.0, 0.0);
    let mut worst_small: f64 = 0.0;
    let mut angles: Vec<f64> = (0..1_000_000)
        .map(|_| log_uniform(&mut rng, -40.0, 3.3))
        .collect();
    around(PI / 4.0, 20, &mut angles);
    angles.extend([0.0, -0.0, 5e-324, 1e-300]);
    for &a in &angles {
        for axis in 0..3 {
            let mut h = [0.0; 3];
            h[axis] = a;
            let (w, v) = rotation_exp(h);
            let (s, c) = a.sin_cos();
            let e = ulps(w, c).max(ulps(v[axis], s));
            if e > worst_axis.0 {
                worst_axis = (e, a);
            }
            if a.abs() <= PI / 4.0 {
                worst_small = worst_small.max(e);
            }
            assert!(v.iter().enumerate().all(|(i, x)| i == axis || *x == 0.0));
        }
    }
    // Any direction: against (cos θ, h sin θ / θ) at θ = √|h|², itself rounded twice.
    let mut worst_any: f64 = 0.0;
    for _ in 0..1_000_000 {
        let theta = log_uniform(&mut rng, -40.0, 1.5).abs();
        let d: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let h = d.map(|x| x / n * theta);
        let (w, v) = rotation_exp(h);
        let t = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
        let (s, c) = t.sin_cos();
        worst_any = worst_any.max(ulps(w, c));
        for i in 0..3 {
            worst_any = worst_any.max(ulps(v[i], h[i] * (s / t)));
        }
    }
    assert_eq!(rotation_exp([0.0; 3]), (1.0, [0.0; 3]));
    println!(
        "rotation_exp: {:.3} ulp along the axes ({} angles; at |h| = {:e}), {worst_small:.3} ulp \
         for |h| <= pi/4, {worst_any:.3} ulp against the libm composition in any direction \
         (1e6 points)",
        worst_axis.0,
        angles.len(),
        worst_axis.1
    );
    assert!(worst_axis.0 <= 2.0 && worst_any <= 3.0);
}

/// Every function of the module on `W` lanes at once (`#[inline(always)]`, so compiled for
/// the caller's target features).
#[inline(always)]
fn all<const W: usize>(x: Lanes<W>) -> Vec<Lanes<W>> {
    let (s, c) = sin_cos(x);
    let y = x * Lanes::splat(0.37) - Lanes::splat(0.1);
    let (w, v) = rotation_exp([x * Lanes::splat(0.5), y, Lanes::splat(0.2)]);
    vec![s, c, atan2(x, y), atan2(y, x), w, v[0], v[1], v[2]]
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn all_avx2<const W: usize>(x: Lanes<W>) -> Vec<Lanes<W>> {
    all(x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn all_avx512<const W: usize>(x: Lanes<W>) -> Vec<Lanes<W>> {
    all(x)
}

#[test]
fn lanes_give_the_scalar_bits_on_every_instruction_set() {
    let mut x: Vec<f64> = sin_cos_points().into_iter().step_by(40).collect();
    x.extend(atan2_points().into_iter().step_by(40).map(|(y, _)| y));
    // Mixed lanes: a point needing the reduction's later rounds or the libm fallback beside
    // ordinary ones, so the shared slow paths run with lanes that do not need them.
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut shuffled = x.clone();
    for i in (1..shuffled.len()).rev() {
        shuffled.swap(i, rng.random_range(0..=i));
    }
    x.extend(shuffled);
    assert!(x.len() > 400_000);
    let scalar: Vec<Vec<f64>> = x
        .iter()
        .map(|&v| {
            let (s, c) = sin_cos(v);
            let y = v * 0.37 - 0.1;
            let (w, h) = rotation_exp([v * 0.5, y, 0.2]);
            vec![s, c, atan2(v, y), atan2(y, v), w, h[0], h[1], h[2]]
        })
        .collect();
    let check = |name: &str, width: usize, f: &dyn Fn(&[f64]) -> Vec<Vec<f64>>| {
        for (k, chunk) in x.chunks_exact(width).enumerate() {
            let out = f(chunk);
            for (i, lane) in out.iter().enumerate() {
                let want = &scalar[k * width + i];
                for (o, a) in lane.iter().zip(want) {
                    // A NaN's sign and payload are not specified (IEEE 754 §6.2.3) and
                    // follow operand order, which the compiler may commute: NaN-ness only.
                    if !(o.is_nan() && a.is_nan()) {
                        assert_eq!(o.to_bits(), a.to_bits(), "{name}: x = {:e}", chunk[i]);
                    }
                }
            }
        }
    };
    fn unpack<const W: usize>(out: Vec<Lanes<W>>) -> Vec<Vec<f64>> {
        (0..W)
            .map(|i| out.iter().map(|l| l.0[i]).collect())
            .collect()
    }
    fn pack<const W: usize>(chunk: &[f64]) -> Lanes<W> {
        Lanes(std::array::from_fn(|i| chunk[i]))
    }
    check("baseline x4", 4, &|c| unpack(all::<4>(pack(c))));
    check("baseline x8", 8, &|c| unpack(all::<8>(pack(c))));
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2.
        check("avx2 x4", 4, &|c| unpack(unsafe { all_avx2::<4>(pack(c)) }));
        check("avx2 x8", 8, &|c| unpack(unsafe { all_avx2::<8>(pack(c)) }));
    }
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU has AVX-512F.
        check("avx512 x8", 8, &|c| {
            unpack(unsafe { all_avx512::<8>(pack(c)) })
        });
    }
}
