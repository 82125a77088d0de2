//! `sin` and `cos` of one angle together, for the planar kinematics (a few times cheaper than
//! the C library's, which took a tenth of a substep): Cody–Waite reduction by `π/2` in three
//! parts, then the Taylor series of `sin` and `cos` on `[−π/4, π/4]`, cut where the next term is
//! below 1e-19, evaluated by Estrin's scheme. Within 3e-16 of the library's (the tests check it); angles beyond 1.6e6 rad, and
//! non-finite ones, go to the library.

use std::ops::{Add, Mul, Sub};

use super::simd::Lanes;

/// `π/2` as `PIO2_1 + PIO2_2 + PIO2_3`, the first two with 33 significant bits so that
/// `k · PIO2_1` and `k · PIO2_2` are exact for `|k| < 2^20`.
const PIO2_1: f64 = 1.5707963267341256;
const PIO2_2: f64 = 6.077100506303966e-11;
const PIO2_3: f64 = 2.0222662487959506e-21;
/// Largest `|x|` reduced here (`|k| < 2^20`).
const MAX_REDUCED: f64 = 1.6e6;

// sin r = r + r³ Σ S_n r^(n−3), cos r = 1 − r²/2 + r⁴ Σ C_n r^(n−4): the series' own
// coefficients ±1/n!.
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5040.0;
const S9: f64 = 1.0 / 362880.0;
const S11: f64 = -1.0 / 39916800.0;
const S13: f64 = 1.0 / 6227020800.0;
const S15: f64 = -1.0 / 1307674368000.0;
const S17: f64 = 1.0 / 355687428096000.0;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40320.0;
const C10: f64 = -1.0 / 3628800.0;
const C12: f64 = 1.0 / 479001600.0;
const C14: f64 = -1.0 / 87178291200.0;
const C16: f64 = 1.0 / 20922789888000.0;
const C18: f64 = -1.0 / 6402373705728000.0;

/// `(sin x, cos x)`.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if !reducible(x) {
        return x.sin_cos();
    }
    let (s, c, k) = reduced(x);
    quadrant(s, c, k)
}

/// [`sin_cos`] of every lane: the reduction, the series and the quadrant in the lanes (the
/// quadrant `k mod 4` exactly, as `k − 4⌊k/4⌋` of an integer-valued `k`), and the library's
/// angles lane by lane.
#[inline(always)]
pub(crate) fn sin_cos_lanes<const W: usize>(x: Lanes<W>) -> (Lanes<W>, Lanes<W>) {
    let (s, c, k) = reduced(x);
    let q = k.zip(k, |k, _| k - 4.0 * (k * 0.25).floor());
    let pick = |q: f64, s: f64, c: f64| {
        let (sin, cos) = if q < 2.0 { (s, c) } else { (-s, -c) };
        if q == 1.0 || q == 3.0 { (cos, -sin) } else { (sin, cos) }
    };
    let mut sin = Lanes(std::array::from_fn(|l| pick(q.0[l], s.0[l], c.0[l]).0));
    let mut cos = Lanes(std::array::from_fn(|l| pick(q.0[l], s.0[l], c.0[l]).1));
    let reducible_lanes: [bool; W] = std::array::from_fn(|l| reducible(x.0[l]));
    if reducible_lanes.contains(&false) {
        for l in 0..W {
            if !reducible_lanes[l] {
                (sin.0[l], cos.0[l]) = x.0[l].sin_cos();
            }
        }
    }
    (sin, cos)
}

/// Whether `x` is reduced here (else the library takes it).
#[inline(always)]
fn reducible(x: f64) -> bool {
    x.is_finite() && x.abs() < MAX_REDUCED
}

/// `sin r`, `cos r` and `k` for `x = k·π/2 + r`, `|r| ≤ π/4`.
#[inline(always)]
fn reduced<T>(x: T) -> (T, T, T)
where
    T: Copy + Add<Output = T> + Sub<Output = T> + Mul<Output = T> + From<f64>,
    T: Add<f64, Output = T> + Sub<f64, Output = T> + Mul<f64, Output = T>,
{
    // Nearest integer to x·2/π without a library call: adding and removing 1.5·2^52 rounds to
    // an integer (ties to even) for |x·2/π| < 2^51.
    const ROUND: f64 = 6755399441055744.0;
    let k = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    // Both tails by Estrin's scheme (pairs, then pairs of pairs): a third of Horner's chain of
    // dependent operations, which is what a substep waits on. (A constant added on the right:
    // addition is commutative, bit for bit.)
    let r2 = r * r;
    let (r4, r8) = (r2 * r2, (r2 * r2) * (r2 * r2));
    let sin_tail = ((r2 * S5 + S3) + r4 * (r2 * S9 + S7)) + r8 * ((r2 * S13 + S11) + r4 * (r2 * S17 + S15));
    let cos_tail = ((r2 * C6 + C4) + r4 * (r2 * C10 + C8)) + r8 * ((r2 * C14 + C12) + r4 * (r2 * C18 + C16));
    let s = r + r * r2 * sin_tail;
    let c = (T::from(1.0) - r2 * 0.5) + r2 * r2 * cos_tail;
    (s, c, k)
}

/// `(sin x, cos x)` from those of the reduced angle and its quadrant `k`.
#[inline(always)]
fn quadrant(s: f64, c: f64, k: f64) -> (f64, f64) {
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::sin_cos;
    use snn4hrl_core::Rng;

    #[test]
    fn agrees_with_the_library_to_a_few_units_in_the_last_place() {
        let mut rng = Rng::new(5);
        let mut worst = 0.0f64;
        let special = [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            1e5,
            -1e6,
            1.7e6,
        ];
        let random = (0..200_000).map(|i| match i % 3 {
            0 => rng.uniform_range(-4.0, 4.0),
            1 => rng.uniform_range(-1e3, 1e3),
            _ => rng.uniform_range(-1e6, 1e6),
        });
        for x in special.into_iter().chain(random) {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            worst = worst.max((s - ls).abs()).max((c - lc).abs());
        }
        assert!(worst <= 3e-16, "largest difference {worst:e}");
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        // Exact where it must be: sin 0 = 0, cos 0 = 1.
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }
}
