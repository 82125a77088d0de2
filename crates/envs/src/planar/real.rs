//! The number type of the smooth dynamics: `f64` for one state, or [`Lanes`] for `W` states at
//! once, one per lane of a vector register.
//!
//! The kinematics, the fluid force, the joint forces and the articulated-body algorithm are
//! written once over [`Real`]. Each operation on `Lanes` is the same IEEE operation on every lane
//! (Rust never fuses a multiply and an add unless asked), so lane `l` of a `W`-wide computation
//! rounds exactly as the `f64` computation of state `l`: the lanes give bitwise the scalar path's
//! results, whatever instructions they compile to.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

use super::simd::Lanes;

/// A number of the smooth dynamics. Constants of the model are `f64` and combine with it
/// directly (`x * 2.0`, `x + 1.0`, `x - 1.0`); a constant on the left is [`Real::splat`]ted.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + Mul<f64, Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
{
    /// `x` in every lane.
    fn splat(x: f64) -> Self;
    /// `|x|`.
    fn magnitude(self) -> Self;
    /// `x` clamped to `[lo, hi]`, as `f64::clamp`.
    fn clamped(self, lo: f64, hi: f64) -> Self;
    /// `(sin x, cos x)` by the planar solver's own routine (`trig.rs`).
    fn sin_and_cos(self) -> (Self, Self);
    /// `f64::min` (the number where the other is NaN).
    fn minimum(self, other: Self) -> Self;
    /// `f64::max` (the number where the other is NaN).
    fn maximum(self, other: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn magnitude(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn clamped(self, lo: f64, hi: f64) -> Self {
        f64::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn sin_and_cos(self) -> (Self, Self) {
        super::trig::sin_cos(self)
    }
    #[inline(always)]
    fn minimum(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline(always)]
    fn maximum(self, other: Self) -> Self {
        f64::max(self, other)
    }
}

impl<const W: usize> Real for Lanes<W> {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Lanes([x; W])
    }
    #[inline(always)]
    fn magnitude(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn clamped(self, lo: f64, hi: f64) -> Self {
        self.map(|a| a.clamp(lo, hi))
    }
    #[inline(always)]
    fn sin_and_cos(self) -> (Self, Self) {
        super::trig::sin_cos_lanes(self)
    }
    #[inline(always)]
    fn minimum(self, other: Self) -> Self {
        self.zip(other, f64::min)
    }
    #[inline(always)]
    fn maximum(self, other: Self) -> Self {
        self.zip(other, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_lane_rounds_as_its_own_double() {
        // Operands chosen so that every operation rounds, and signed zeros and infinities
        // appear; each lane of each operation must be the f64 operation's bits.
        let a = [0.1, -0.0, 3.0, 1e308, -7.25, f64::MIN_POSITIVE, 2.0 / 3.0, f64::INFINITY];
        let b = [0.2, 0.0, -1.0 / 3.0, 10.0, 0.0, 0.5, -1e-300, 1.0];
        let (x, y) = (Lanes(a), Lanes(b));
        let bits = |v: Lanes<8>| v.0.map(f64::to_bits);
        let each = |f: fn(f64, f64) -> f64| std::array::from_fn::<_, 8, _>(|l| f(a[l], b[l]).to_bits());
        assert_eq!(bits(x + y), each(|p, q| p + q));
        assert_eq!(bits(x - y), each(|p, q| p - q));
        assert_eq!(bits(x * y), each(|p, q| p * q));
        assert_eq!(bits(x / y), each(|p, q| p / q));
        assert_eq!(bits(x * 0.3), each(|p, _| p * 0.3));
        assert_eq!(bits(x + 0.3), each(|p, _| p + 0.3));
        assert_eq!(bits(x - 0.3), each(|p, _| p - 0.3));
        assert_eq!(bits(-x), each(|p, _| -p));
        assert_eq!(bits(x.magnitude()), each(|p, _| p.abs()));
        assert_eq!(bits(x.clamped(-1.0, 1.0)), each(|p, _| p.clamp(-1.0, 1.0)));
        let (s, c) = x.sin_and_cos();
        let (ss, cc) = (each(|p, _| p.sin_and_cos().0), each(|p, _| p.sin_and_cos().1));
        assert_eq!((bits(s), bits(c)), (ss, cc));
    }
}
