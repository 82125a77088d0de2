//! `Lanes<W>`: `W` doubles operated on together, one per lane of a vector register. Each
//! operator is the same IEEE operation on every lane, so lane `l` of a result is bitwise the
//! `f64` operation on lane `l` of the operands (the number type of `real.rs`).

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// `W` doubles operated on together, lane by lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lanes<const W: usize>(pub(crate) [f64; W]);

impl<const W: usize> Default for Lanes<W> {
    #[inline(always)]
    fn default() -> Self {
        Lanes([0.0; W])
    }
}

impl<const W: usize> Lanes<W> {
    /// Lane `l`.
    #[inline(always)]
    pub(crate) fn lane(self, l: usize) -> f64 {
        self.0[l]
    }

    /// Lane by lane, `a` where `mask` holds, else `b`.
    #[inline(always)]
    pub(crate) fn select(mask: [bool; W], a: Self, b: Self) -> Self {
        Lanes(std::array::from_fn(|l| if mask[l] { a.0[l] } else { b.0[l] }))
    }

    /// Lane by lane, `f(x)`.
    #[inline(always)]
    pub(crate) fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Lanes(std::array::from_fn(|l| f(self.0[l])))
    }

    /// Lane by lane, `f(x, y)`.
    #[inline(always)]
    pub(crate) fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Lanes(std::array::from_fn(|l| f(self.0[l], other.0[l])))
    }
}

macro_rules! lane_operator {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const W: usize> $trait for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                self.zip(other, |a, b| a $op b)
            }
        }
    };
}
lane_operator!(Add, add, +);
lane_operator!(Sub, sub, -);
lane_operator!(Mul, mul, *);
lane_operator!(Div, div, /);

macro_rules! lane_operator_with_constant {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const W: usize> $trait<f64> for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, c: f64) -> Self {
                self.map(|a| a $op c)
            }
        }
    };
}
lane_operator_with_constant!(Add, add, +);
lane_operator_with_constant!(Sub, sub, -);
lane_operator_with_constant!(Mul, mul, *);

impl<const W: usize> Neg for Lanes<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<const W: usize> AddAssign for Lanes<W> {
    #[inline(always)]
    fn add_assign(&mut self, other: Self) {
        *self = *self + other;
    }
}

impl<const W: usize> SubAssign for Lanes<W> {
    #[inline(always)]
    fn sub_assign(&mut self, other: Self) {
        *self = *self - other;
    }
}

impl<const W: usize> From<f64> for Lanes<W> {
    /// `x` in every lane.
    #[inline(always)]
    fn from(x: f64) -> Self {
        Lanes([x; W])
    }
}
