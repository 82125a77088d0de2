//! `sin` and `cos` of one angle together, for the planar kinematics (a few times cheaper than
//! the C library's, which took a tenth of a substep): Cody–Waite reduction by `π/2` in three
//! parts, then the Taylor series of `sin` and `cos` on `[−π/4, π/4]`, cut where the next term is
//! below 1e-19, evaluated by Estrin's scheme. Within 3e-16 of the library's (the tests check it); angles beyond 1.6e6 rad, and
//! non-finite ones, go to the library.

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
    if !x.is_finite() || x.abs() >= MAX_REDUCED {
        return x.sin_cos();
    }
    // Nearest integer to x·2/π without a library call: adding and removing 1.5·2^52 rounds to
    // an integer (ties to even) for |x·2/π| < 2^51.
    const ROUND: f64 = 6755399441055744.0;
    let k = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    // Both tails by Estrin's scheme (pairs, then pairs of pairs): a third of Horner's chain of
    // dependent operations, which is what a substep waits on.
    let r2 = r * r;
    let (r4, r8) = (r2 * r2, (r2 * r2) * (r2 * r2));
    let sin_tail = ((S3 + r2 * S5) + r4 * (S7 + r2 * S9)) + r8 * ((S11 + r2 * S13) + r4 * (S15 + r2 * S17));
    let cos_tail = ((C4 + r2 * C6) + r4 * (C8 + r2 * C10)) + r8 * ((C12 + r2 * C14) + r4 * (C16 + r2 * C18));
    let s = r + r * r2 * sin_tail;
    let c = (1.0 - 0.5 * r2) + r2 * r2 * cos_tail;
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
