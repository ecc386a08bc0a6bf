//! The elementary functions the step calls — `sin_cos`, `atan2` and the rotation
//! quaternion's exponential — written once over [`Real`], so that one environment (`f64`)
//! and `W` environments in SIMD lanes ([`crate::physics::real::Lanes`]) evaluate the same
//! polynomials with the same operations in the same order and get the same bits.
//!
//! Every operation is a correctly rounded IEEE 754 `+ − × ÷ √`, a comparison, a bitwise
//! select or a sign change; no fused multiply–add is formed (Rust never contracts
//! `a * b + c`, and none is written), so no instruction set can change a result. Branches on
//! data are lane masks; a rare slow path (the second and third rounds of the argument
//! reduction, the large-argument fallback, the large-angle exponential) runs when any lane
//! needs it and each lane keeps its own path's result, so a lane's bits never depend on
//! its neighbours.
//!
//! Errors, measured against glibc's libm (`f64::sin_cos`, `f64::atan2`, themselves within
//! 1 ulp of the exact values) by `cargo test --profile ci --test transcendental` on
//! 2.2·10⁷ points, the domains' edges included; one ulp is the spacing of doubles at the
//! reference value:
//!
//! | function | domain | max error measured (bound tested) |
//! |---|---|---|
//! | [`sin_cos`] | `\|x\| ≤ 2²⁰·π/2` (beyond, ±∞, NaN: libm per lane) | 1 ulp (1) |
//! | [`atan2`] | all finite `(y, x)`, signed zeros as in C Annex F | 1 ulp (2) |
//! | [`rotation_exp`] | any `h`: polynomials to `\|h\| ≤ π/4`, then [`sin_cos`] | 1 ulp; 2 beyond (2) |
//!
//! The polynomials and the reduction constants are fdlibm's (`k_sin.c`, `k_cos.c`,
//! `e_rem_pio2.c`, `s_atan.c`, `e_atan2.c`: Copyright (C) 1993 by Sun Microsystems, Inc.
//! All rights reserved. Developed at SunSoft, a Sun Microsystems, Inc. business.
//! Permission to use, copy, modify, and distribute this software is freely granted,
//! provided that this notice is preserved.), evaluated without fdlibm's branches.

use crate::physics::real::Real;

const SIGN: u64 = 1 << 63;

/// `1.5 · 2⁵²`: adding and subtracting it rounds a double of magnitude < 2⁵¹ to an integer
/// (ties to even), whose low bits are then those of the sum's significand.
const TO_INT: f64 = 6755399441055744.0;
/// 2/π, 53 bits.
const INV_PIO2: f64 = f64::from_bits(0x3FE4_5F30_6DC9_C883);
/// π/2 in pieces: `PIO2_1` (33 bits) + `PIO2_1T`; `PIO2_1` + `PIO2_2` (33 bits) + `PIO2_2T`;
/// `PIO2_1` + `PIO2_2` + `PIO2_3` (33 bits) + `PIO2_3T`. A 33-bit piece times an integer
/// below 2²⁰ is exact.
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const PIO2_1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
const PIO2_2T: f64 = f64::from_bits(0x3BA3_198A_2E03_7073);
const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
const PIO2_3T: f64 = f64::from_bits(0x397B_839A_2520_49C1);
/// The largest `|x|` (rad) [`sin_cos`] reduces itself: `2²⁰ · π/2`.
pub const SIN_COS_REDUCED: f64 = 1_647_099.329_165_285_5;

/// Minimax coefficients of `sin x ≈ x + S1 x³ + … + S6 x¹³` on `|x| ≤ π/4`.
const S: [f64; 6] = [
    f64::from_bits(0xBFC5_5555_5555_5549),
    f64::from_bits(0x3F81_1111_1110_F8A6),
    f64::from_bits(0xBF2A_01A0_19C1_61D5),
    f64::from_bits(0x3EC7_1DE3_57B1_FE7D),
    f64::from_bits(0xBE5A_E5E6_8A2B_9CEB),
    f64::from_bits(0x3DE5_D93A_5ACF_D57C),
];
/// Minimax coefficients of `cos x ≈ 1 − x²/2 + C1 x⁴ + … + C6 x¹⁴` on `|x| ≤ π/4`.
const C: [f64; 6] = [
    f64::from_bits(0x3FA5_5555_5555_554C),
    f64::from_bits(0xBF56_C16C_16C1_5177),
    f64::from_bits(0x3EFA_01A0_19CB_1590),
    f64::from_bits(0xBE92_7E4F_809C_52AD),
    f64::from_bits(0x3E21_EE9E_BDB4_B1C4),
    f64::from_bits(0xBDA8_FAE9_BE88_38D4),
];

#[inline(always)]
fn k<T: Real>(c: f64) -> T {
    T::splat(c)
}

/// `sin(x + y)` for `|x| ≤ π/4 + ε` and a tail `|y| ≤ ulp(x)`; `z = x²`.
#[inline(always)]
fn sin_kernel<T: Real>(x: T, y: T, z: T) -> T {
    let w = z * z;
    let r = k::<T>(S[1]) + z * (k::<T>(S[2]) + z * k(S[3])) + z * w * (k::<T>(S[4]) + z * k(S[5]));
    let v = z * x;
    x - ((z * (k::<T>(0.5) * y - v * r) - y) - v * k(S[0]))
}

/// `cos(x + y)` for `|x| ≤ π/4 + ε` and a tail `|y| ≤ ulp(x)`; `z = x²`. With `y = 0` it
/// depends on `z` alone.
#[inline(always)]
fn cos_kernel<T: Real>(z: T, xy: T) -> T {
    let w = z * z;
    let r = z * (k::<T>(C[0]) + z * (k::<T>(C[1]) + z * k(C[2])))
        + w * w * (k::<T>(C[3]) + z * (k::<T>(C[4]) + z * k(C[5])));
    let hz = k::<T>(0.5) * z;
    let w = T::ONE - hz;
    w + (((T::ONE - w) - hz) + (z * r - xy))
}

/// One Cody–Waite round: from `t = x − n·p` (exact), `r = t − n·q` and its tail
/// `w` with `r − w ≈ x − n·(p + q + qt)`.
#[inline(always)]
fn round<T: Real>(t: T, n: T, q: f64, qt: f64) -> (T, T) {
    let w = n * k(q);
    let r = t - w;
    (r, n * k(qt) - ((t - r) - w))
}

/// `(sin x, cos x)` (x in rad), both within 1 ulp of libm's for
/// `|x| ≤` [`SIN_COS_REDUCED`] (`2²⁰·π/2`); `sin(±0) = ±0`, `cos(±0) = 1`, subnormals give
/// `(x, 1)`. Beyond that bound (and for ±∞, NaN) each such lane takes libm's
/// `f64::sin_cos`, so the result is as accurate there and the same on every backend.
///
/// `x = n·π/2 + y` with `n` the nearest integer to `x·2/π` and `y` in a head and a tail
/// (`|y| ≤ π/4 + ε`), carried to 85 bits of π/2 (Cody–Waite, two pieces), to 118 or to 151
/// where `x` lies so close to a multiple of π/2 that fewer bits would cancel (fdlibm's
/// criteria); then degree-13 and degree-14 minimax polynomials and the quadrant `n mod 4`.
#[inline(always)]
pub fn sin_cos<T: Real>(x: T) -> (T, T) {
    let biased = x * k(INV_PIO2) + k(TO_INT);
    let n = biased - k(TO_INT);
    let t = x - n * k(PIO2_1);
    let (mut r, mut w) = (t, n * k(PIO2_1T));
    let ax = x.abs();
    let second = (r - w).abs().lt(ax * k(1.0 / 131_072.0));
    if T::any(second) {
        let (r2, w2) = round(t, n, PIO2_2, PIO2_2T);
        let third = (r2 - w2).abs().lt(ax * k(1.0 / 1_125_899_906_842_624.0));
        let (r3, w3) = if T::any(third) {
            round(r2, n, PIO2_3, PIO2_3T)
        } else {
            (r2, w2)
        };
        r = T::select(second, T::select(third, r3, r2), r);
        w = T::select(second, T::select(third, w3, w2), w);
    }
    let y0 = r - w;
    let y1 = (r - y0) - w;
    let z = y0 * y0;
    let s = sin_kernel(y0, y1, z);
    let c = cos_kernel(z, y0 * y1);
    let odd = biased.bits_set(1);
    let half = biased.bits_set(2);
    let sin = T::select(odd, c, s);
    let cos = T::select(odd, s, c);
    let mut sin = T::select(half, -sin, sin);
    let mut cos = T::select(odd ^ half, -cos, cos);
    // Not `ax <= SIN_COS_REDUCED`: NaN fails it too.
    let outside = !ax.le(k(SIN_COS_REDUCED));
    if T::any(outside) {
        for i in 0..T::LANES {
            let xi = x.lane(i);
            if xi.is_nan() || xi.abs() > SIN_COS_REDUCED {
                let (s, c) = xi.sin_cos();
                sin.set_lane(i, s);
                cos.set_lane(i, c);
            }
        }
    }
    (sin, cos)
}

/// Interval bounds of the `atan` reduction and its centres `atan(c)` in a head and a tail.
const ATAN_BOUND: [f64; 4] = [0.4375, 0.6875, 1.1875, 2.4375];
const ATAN_HI: [f64; 4] = [
    f64::from_bits(0x3FDD_AC67_0561_BB4F),
    f64::from_bits(0x3FE9_21FB_5444_2D18),
    f64::from_bits(0x3FEF_730B_D281_F69B),
    f64::from_bits(0x3FF9_21FB_5444_2D18),
];
const ATAN_LO: [f64; 4] = [
    f64::from_bits(0x3C7A_2B7F_222F_65E2),
    f64::from_bits(0x3C81_A626_3314_5C07),
    f64::from_bits(0x3C70_0788_7AF0_CBBD),
    f64::from_bits(0x3C91_A626_3314_5C07),
];
/// Coefficients of `atan x ≈ x − x·(AT0 x² + AT1 x⁴ + … + AT10 x²²)` on `|x| ≤ 7/16`.
const AT: [f64; 11] = [
    f64::from_bits(0x3FD5_5555_5555_550D),
    f64::from_bits(0xBFC9_9999_9998_EBC4),
    f64::from_bits(0x3FC2_4924_9200_83FF),
    f64::from_bits(0xBFBC_71C6_FE23_1671),
    f64::from_bits(0x3FB7_45CD_C54C_206E),
    f64::from_bits(0xBFB3_B0F2_AF74_9A6D),
    f64::from_bits(0x3FB1_0D66_A0D0_3D51),
    f64::from_bits(0xBFAD_DE2D_52DE_FD9A),
    f64::from_bits(0x3FA9_7B4B_2476_0DEB),
    f64::from_bits(0xBFA2_B444_2C6A_6C2F),
    f64::from_bits(0x3F90_AD3A_E322_DA11),
];
/// π in a head and a tail, and π/2 (rounded).
const PI_HI: f64 = f64::from_bits(0x4009_21FB_5444_2D18);
const PI_LO: f64 = f64::from_bits(0x3CA1_A626_3314_5C07);
const PIO2: f64 = f64::from_bits(0x3FF9_21FB_5444_2D18);

/// `atan t` (rad) for `t ≥ 0` (`+∞` included): `t` is moved to `|t'| ≤ 7/16` by
/// `t' = (t − c)/(1 + c·t)` with `c` = 0, ½, 1, 3/2 (or `t' = −1/t` beyond 2.4375) and
/// `atan t = atan c + atan t'`.
#[inline(always)]
fn atan_nonnegative<T: Real>(t: T) -> T {
    let pick = |v: [f64; 5]| {
        let mut out = k::<T>(v[4]);
        for i in (0..4).rev() {
            out = T::select(t.lt(k(ATAN_BOUND[i])), k(v[i]), out);
        }
        out
    };
    // Per interval: t' = (p·t − q) / (u + v·t), the centre's head and tail.
    let p = pick([1.0, 2.0, 1.0, 1.0, 0.0]);
    let q = pick([0.0, 1.0, 1.0, 1.5, 1.0]);
    let u = pick([1.0, 2.0, 1.0, 1.0, 0.0]);
    let v = pick([0.0, 1.0, 1.0, 1.5, 1.0]);
    let hi = pick([0.0, ATAN_HI[0], ATAN_HI[1], ATAN_HI[2], ATAN_HI[3]]);
    let lo = pick([0.0, ATAN_LO[0], ATAN_LO[1], ATAN_LO[2], ATAN_LO[3]]);
    let far = t.lt(k(ATAN_BOUND[3]));
    // Beyond the last bound t' = −1/t, written out so that `t = ∞` gives −0.
    let num = T::select(far, p * t - q, -T::ONE);
    let den = T::select(far, u + v * t, t);
    let x = num / den;
    let z = x * x;
    let w = z * z;
    let s1 = z
        * (k::<T>(AT[0])
            + w * (k::<T>(AT[2])
                + w * (k::<T>(AT[4]) + w * (k::<T>(AT[6]) + w * (k::<T>(AT[8]) + w * k(AT[10]))))));
    let s2 = w
        * (k::<T>(AT[1])
            + w * (k::<T>(AT[3]) + w * (k::<T>(AT[5]) + w * (k::<T>(AT[7]) + w * k(AT[9])))));
    hi - ((x * (s1 + s2) - lo) - x)
}

/// `atan2(y, x)` (rad, in [−π, π]): the angle of the point `(x, y)` from the +x axis,
/// within 1 ulp of libm's for all finite `(y, x)` (2 ulp tested), with C Annex F's signed
/// zeros: `atan2(±0, +0 or x > 0) = ±0`, `atan2(±0, −0 or x < 0) = ±π`,
/// `atan2(y ≠ 0, ±0) = ±π/2`; NaN in, NaN out. Infinite arguments: `atan2(finite y, ±∞)`
/// is ±0 or ±π and `atan2(±∞, finite x) = ±π/2`; both infinite give NaN (libm: ±π/4,
/// ±3π/4).
#[inline(always)]
pub fn atan2<T: Real>(y: T, x: T) -> T {
    let (ax, ay) = (x.abs(), y.abs());
    let x_negative = x.bits_set(SIGN);
    let z = atan_nonnegative(ay / ax);
    let r = T::select(x_negative, k::<T>(PI_HI) - (z - k(PI_LO)), z);
    let r = T::select(ax.le(T::ZERO), k(PIO2), r);
    let r = T::select(ay.le(T::ZERO), T::select(x_negative, k(PI_HI), T::ZERO), r);
    let r = T::select(y.bits_set(SIGN), -r, r);
    let nan = !(x.le(x) & y.le(y));
    T::select(nan, x + y, r)
}

/// The largest `|h|²` (rad²) [`rotation_exp`] evaluates by its polynomials: `(π/4)²`.
const EXP_POLYNOMIAL: f64 = 0.616_850_275_068_084_9;

/// The exponential of the pure quaternion `(0, h)`: the unit quaternion
/// `(cos |h|, h · sin|h| / |h|)` (scalar first) of the rotation by the angle `2|h|` (rad)
/// about `h`, i.e. `exp(ω dt / 2)` for an angular velocity ω (rad/s) held over `dt` (s).
/// Exactly `(1, 0)` at `h = 0`. For `|h| ≤ π/4` (every step below a rotation of 90° in one
/// step) both factors are polynomials in `|h|²` (no square root, no division) and each
/// component is within 1 ulp of libm's `(cos |h|, h sin|h| / |h|)`; beyond, `|h|` by `sqrt`
/// and [`sin_cos`], within 2 ulp.
#[inline(always)]
pub fn rotation_exp<T: Real>(h: [T; 3]) -> (T, [T; 3]) {
    let z = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
    let w = z * z;
    let r = k::<T>(S[1]) + z * (k::<T>(S[2]) + z * k(S[3])) + z * w * (k::<T>(S[4]) + z * k(S[5]));
    let mut sinc = T::ONE + z * (k::<T>(S[0]) + z * r);
    let mut cos = cos_kernel(z, T::ZERO);
    let large = !z.le(k(EXP_POLYNOMIAL));
    if T::any(large) {
        let angle = z.sqrt();
        let (s, c) = sin_cos(angle);
        sinc = T::select(large, s / angle, sinc);
        cos = T::select(large, c, cos);
    }
    (cos, h.map(|hi| hi * sinc))
}
