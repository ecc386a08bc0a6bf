//! The scalar types the dynamics is written over: `f64` (one environment) and [`Lanes`]
//! (`W` environments in lock-step, one per SIMD lane, structure of arrays).
//!
//! Every function of the hot path ([`crate::physics::dynamics`], [`crate::physics::contact`],
//! [`crate::physics::servo`], [`crate::physics::spatial`]) is generic over [`Real`], so the
//! batched physics runs the *same* source as the scalar one. A [`Lanes`] operation applies
//! the `f64` operation lane by lane (`+ − × ÷`, `sqrt`, `max`, comparisons: each correctly
//! rounded in IEEE 754, so identical whether done in a vector register or not), and the
//! transcendental functions ([`crate::physics::transcendental`]) are polynomials written once
//! over these operations. The batched results are therefore bit-identical to the scalar ones
//! (tested in `rust/tests/lanes.rs`), and no fused multiply–add is ever formed (Rust never
//! contracts `a * b + c`).
//!
//! Branches on data become masks: a comparison gives a [`Real::Mask`] (`bool` for `f64`) and
//! [`Real::select`] picks per lane, so a lane whose foot is in the air and one whose foot is
//! on the ground go through the same instructions (the masked penalty force of eq. 3.17).

// Lane loops index several arrays by the lane (or joint) number in step: the shape the
// vectoriser turns into one vector instruction per operation.
#![allow(clippy::needless_range_loop)]

use std::fmt::Debug;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, BitXor, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

use nalgebra::Scalar;
use num_traits::{One, Zero};

/// A real number type for the dynamics: `f64` or `W` lanes of `f64`.
pub trait Real:
    Scalar
    + Copy
    + Zero
    + One
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Send
    + Sync
{
    /// Per-lane truth values of a comparison.
    type Mask: Copy
        + Debug
        + PartialEq
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + BitXor<Output = Self::Mask>
        + Not<Output = Self::Mask>
        + Send
        + Sync
        + 'static;
    /// Number of lanes (1 for `f64`).
    const LANES: usize;
    /// Zero in every lane.
    const ZERO: Self;
    /// One in every lane.
    const ONE: Self;
    /// `x` in every lane.
    fn splat(x: f64) -> Self;
    /// Lane `i` (`i < LANES`).
    fn lane(self, i: usize) -> f64;
    /// Sets lane `i` to `x`.
    fn set_lane(&mut self, i: usize, x: f64);
    /// Square root per lane (IEEE, correctly rounded).
    fn sqrt(self) -> Self;
    /// `f64::max` per lane.
    fn max(self, o: Self) -> Self;
    /// `f64::min` per lane.
    fn min(self, o: Self) -> Self;
    /// `f64::clamp` per lane (`lo ≤ hi`).
    fn clamp(self, lo: Self, hi: Self) -> Self;
    /// `|self|` per lane (clears the sign bit; exact).
    fn abs(self) -> Self;
    /// Per lane: whether any bit of `bits` is set in the IEEE 754 representation (e.g.
    /// `1 << 63`: the sign, `-0.0` included).
    fn bits_set(self, bits: u64) -> Self::Mask;
    /// `self <= o` per lane.
    fn le(self, o: Self) -> Self::Mask;
    /// `self < o` per lane.
    fn lt(self, o: Self) -> Self::Mask;
    /// `self > o` per lane.
    fn gt(self, o: Self) -> Self::Mask;
    /// Per lane: `a` where `m`, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// The same truth value in every lane.
    fn mask_splat(b: bool) -> Self::Mask;
    /// Whether `m` holds in some lane.
    fn any(m: Self::Mask) -> bool;
}

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, x: f64) {
        *self = x;
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: f64) -> f64 {
        f64::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: f64) -> f64 {
        f64::min(self, o)
    }
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> f64 {
        f64::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn bits_set(self, bits: u64) -> bool {
        self.to_bits() & bits != 0
    }
    #[inline(always)]
    fn le(self, o: f64) -> bool {
        self <= o
    }
    #[inline(always)]
    fn lt(self, o: f64) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: f64) -> bool {
        self > o
    }
    #[inline(always)]
    fn select(m: bool, a: f64, b: f64) -> f64 {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn mask_splat(b: bool) -> bool {
        b
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
}

/// `W` environments' values of one quantity, one per lane (units those of the quantity).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const W: usize>(pub [f64; W]);

/// Per-lane truth values, as all-ones (true) or all-zeros (false) 64-bit words, so that
/// comparisons and [`Real::select`] compile to vector compares and bitwise blends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(transparent)]
pub struct LaneMask<const W: usize>(pub [u64; W]);

impl<const W: usize> LaneMask<W> {
    /// The mask with lane `i` set to `b[i]`.
    #[inline(always)]
    pub fn from_bools(b: [bool; W]) -> LaneMask<W> {
        LaneMask(b.map(|x| if x { u64::MAX } else { 0 }))
    }

    /// Whether lane `i` holds.
    #[inline(always)]
    pub fn get(self, i: usize) -> bool {
        self.0[i] != 0
    }
}

macro_rules! lane_binop {
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt) => {
        impl<const W: usize> $tr for Lanes<W> {
            type Output = Lanes<W>;
            #[inline(always)]
            fn $f(self, o: Lanes<W>) -> Lanes<W> {
                let mut r = self.0;
                for i in 0..W {
                    r[i] = self.0[i] $op o.0[i];
                }
                Lanes(r)
            }
        }
        impl<const W: usize> $atr for Lanes<W> {
            #[inline(always)]
            fn $af(&mut self, o: Lanes<W>) {
                *self = *self $op o;
            }
        }
    };
}
lane_binop!(Add, add, AddAssign, add_assign, +);
lane_binop!(Sub, sub, SubAssign, sub_assign, -);
lane_binop!(Mul, mul, MulAssign, mul_assign, *);
lane_binop!(Div, div, DivAssign, div_assign, /);

impl<const W: usize> Neg for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn neg(self) -> Lanes<W> {
        Lanes(self.0.map(|x| -x))
    }
}

impl<const W: usize> Zero for Lanes<W> {
    #[inline(always)]
    fn zero() -> Self {
        Lanes([0.0; W])
    }
    #[inline(always)]
    fn is_zero(&self) -> bool {
        self.0.iter().all(|x| *x == 0.0)
    }
}

impl<const W: usize> One for Lanes<W> {
    #[inline(always)]
    fn one() -> Self {
        Lanes([1.0; W])
    }
}

impl<const W: usize> BitAnd for LaneMask<W> {
    type Output = LaneMask<W>;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        let mut r = self.0;
        for i in 0..W {
            r[i] &= o.0[i];
        }
        LaneMask(r)
    }
}

impl<const W: usize> BitOr for LaneMask<W> {
    type Output = LaneMask<W>;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        let mut r = self.0;
        for i in 0..W {
            r[i] |= o.0[i];
        }
        LaneMask(r)
    }
}

impl<const W: usize> BitXor for LaneMask<W> {
    type Output = LaneMask<W>;
    #[inline(always)]
    fn bitxor(self, o: Self) -> Self {
        let mut r = self.0;
        for i in 0..W {
            r[i] ^= o.0[i];
        }
        LaneMask(r)
    }
}

impl<const W: usize> Not for LaneMask<W> {
    type Output = LaneMask<W>;
    #[inline(always)]
    fn not(self) -> Self {
        LaneMask(self.0.map(|b| !b))
    }
}

impl<const W: usize> Lanes<W> {
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = self.0;
        for i in 0..W {
            r[i] = f(self.0[i], o.0[i]);
        }
        Lanes(r)
    }

    #[inline(always)]
    fn compare(self, o: Self, f: impl Fn(f64, f64) -> bool) -> LaneMask<W> {
        let mut r = [0u64; W];
        for i in 0..W {
            r[i] = if f(self.0[i], o.0[i]) { u64::MAX } else { 0 };
        }
        LaneMask(r)
    }
}

impl<const W: usize> Real for Lanes<W> {
    type Mask = LaneMask<W>;
    const LANES: usize = W;
    const ZERO: Self = Lanes([0.0; W]);
    const ONE: Self = Lanes([1.0; W]);
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Lanes([x; W])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, x: f64) {
        self.0[i] = x;
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.zip(o, f64::max)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.zip(o, f64::min)
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        let mut r = self.0;
        for i in 0..W {
            r[i] = self.0[i].clamp(lo.0[i], hi.0[i]);
        }
        Lanes(r)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Lanes(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn bits_set(self, bits: u64) -> LaneMask<W> {
        LaneMask(
            self.0
                .map(|x| if x.to_bits() & bits != 0 { u64::MAX } else { 0 }),
        )
    }
    #[inline(always)]
    fn le(self, o: Self) -> LaneMask<W> {
        self.compare(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> LaneMask<W> {
        self.compare(o, |a, b| a < b)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> LaneMask<W> {
        self.compare(o, |a, b| a > b)
    }
    #[inline(always)]
    fn select(m: LaneMask<W>, a: Self, b: Self) -> Self {
        let mut r = b.0;
        for i in 0..W {
            r[i] = f64::from_bits((a.0[i].to_bits() & m.0[i]) | (b.0[i].to_bits() & !m.0[i]));
        }
        Lanes(r)
    }
    #[inline(always)]
    fn mask_splat(b: bool) -> LaneMask<W> {
        LaneMask([if b { u64::MAX } else { 0 }; W])
    }
    #[inline(always)]
    fn any(m: LaneMask<W>) -> bool {
        m.0.iter().fold(0, |a, b| a | b) != 0
    }
}

impl<const W: usize> Default for Lanes<W> {
    fn default() -> Self {
        Lanes([0.0; W])
    }
}
