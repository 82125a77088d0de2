//! Matrix products for the narrow shapes of these networks, computed element by element as
//! `matrixmultiply`'s FMA kernels compute them, so the results are bitwise the same.
//!
//! `matrixmultiply::dgemm` (0.3, on a CPU with AVX-512F, or with FMA and AVX2) computes each
//! element of `C ← A·B + β·C` so: the inner dimension is cut into blocks of [`KC`] = 256; per
//! block `acc = +0`, then `acc = fma(a_ik, b_kj, acc)` for `k` in order; then
//! `c_ij ← acc + β′·c_ij`, with `β′ = β` for the first block and 1 for the others (and `c_ij ←
//! acc` when `β′ = 0`). Its tiling, its packing and the order in which it visits the elements do
//! not enter any element's value. The kernels here do the same arithmetic for every element, but
//! without packing, with the output width a compile-time constant and the accumulators of a few
//! rows of `C` in registers, and with the option of starting from a bias row instead of `C`
//! (`acc + bias_j` is what `matrixmultiply` gives after the bias has been copied into `C`). The
//! tests compare them with `matrixmultiply` bit for bit on every shape they cover.

/// The block of the inner dimension after which `matrixmultiply` adds its partial sums into `C`
/// (its `D_KC`).
pub(crate) const KC: usize = 256;

/// The FMA instruction sets these kernels are compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Fma {
    /// AVX-512F (which has FMA): eight doubles per register.
    Avx512,
    /// FMA with AVX2: four doubles per register.
    Avx2,
}

/// The FMA set of this CPU, if `matrixmultiply` runs one of its FMA kernels here; `None` where
/// it runs another kernel (then only `matrixmultiply` itself gives its numbers).
pub(crate) fn detect() -> Option<Fma> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return Some(Fma::Avx512);
        }
        if std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2") {
            return Some(Fma::Avx2);
        }
    }
    None
}

/// What `C` holds before the product is added.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Init<'a> {
    /// Nothing (`β = 0`): `C ← A·B`.
    Zero,
    /// Its current values (`β = 1`): `C ← A·B + C`.
    Keep,
    /// This row in every row (`C ← A·B + 1·biasᵀ`): what `matrixmultiply` gives with `β = 1`
    /// after the bias has been copied into every row.
    Bias(&'a [f64]),
}

/// Output widths covered, with the rows of `C` whose accumulators are kept in registers at once.
macro_rules! covered_widths {
    ($mac:ident) => {
        $mac!(1 => 8, 2 => 8, 3 => 8, 4 => 8, 5 => 4, 6 => 4, 7 => 4, 8 => 4, 16 => 4, 32 => 2, 64 => 1)
    };
}

/// Whether an output width `n` is covered.
pub(crate) fn covers(n: usize) -> bool {
    macro_rules! is_one_of {
        ($($n:literal => $r:literal),*) => { matches!(n, $($n)|*) };
    }
    covered_widths!(is_one_of)
}

/// `C ← A·B + C₀` (`C₀` from `init`) with `A` `m × k` (stored `k × m` when `a_t`), `B` `k × n`
/// and `C` `m × n`, all row-major and exactly that long or longer. Returns `false`, touching
/// nothing, when the width `n` is not [covered](covers).
#[allow(unsafe_code)]
pub(crate) fn gemm(
    fma: Fma,
    m: usize,
    k: usize,
    n: usize,
    a: &[f64],
    a_t: bool,
    b: &[f64],
    init: Init<'_>,
    c: &mut [f64],
) -> bool {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n, "fma_gemm: buffer too small");
    if let Init::Bias(bias) = init {
        assert!(bias.len() >= n, "fma_gemm: bias too short");
    }
    if !covers(n) {
        return false;
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f,fma")]
        fn avx512(m: usize, k: usize, n: usize, a: &[f64], a_t: bool, b: &[f64], init: Init<'_>, c: &mut [f64]) {
            by_width(m, k, n, a, a_t, b, init, c)
        }
        #[target_feature(enable = "avx2,fma")]
        fn avx2(m: usize, k: usize, n: usize, a: &[f64], a_t: bool, b: &[f64], init: Init<'_>, c: &mut [f64]) {
            by_width(m, k, n, a, a_t, b, init, c)
        }
        assert!(detect().is_some_and(|d| d == fma || fma == Fma::Avx2), "{fma:?} is not available on this CPU");
        match fma {
            // SAFETY: the assert above: the CPU reports AVX-512F; the lengths are checked above.
            Fma::Avx512 if n == 32 => unsafe { wide32::rows(m, k, a, a_t, b, init, c) },
            // SAFETY: as above.
            Fma::Avx512 if n == 2 && (!a_t || m.is_multiple_of(8)) => unsafe {
                narrow2::rows(m, k, a, a_t, b, init, c)
            },
            // SAFETY: the assert above: the CPU reports these instructions.
            Fma::Avx512 => unsafe { avx512(m, k, n, a, a_t, b, init, c) },
            // SAFETY: as above (AVX-512F implies FMA and AVX2).
            Fma::Avx2 => unsafe { avx2(m, k, n, a, a_t, b, init, c) },
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        // `detect` never returns a set here.
        let _ = (fma, m, k, a, a_t, b, init, c);
        unreachable!("no FMA kernels on this architecture")
    }
    true
}

/// Dispatches on the width (a covered one) and the layout of `A`.
#[inline(always)]
fn by_width(m: usize, k: usize, n: usize, a: &[f64], a_t: bool, b: &[f64], init: Init<'_>, c: &mut [f64]) {
    macro_rules! dispatch {
        ($($n:literal => $r:literal),*) => {
            match (n, a_t) {
                $(
                    ($n, false) => rows::<$n, $r, false>(m, k, a, b, init, c),
                    ($n, true) => rows::<$n, $r, true>(m, k, a, b, init, c),
                )*
                _ => unreachable!("width {n} is not covered"),
            }
        };
    }
    covered_widths!(dispatch)
}

/// Puts one block's sum for column `j` into `c`: `c ← sum` (the first block, `β = 0`),
/// `c ← sum + bias_j` (the first block from a bias) or `c ← sum + c`.
#[inline(always)]
fn add_block(first_block: bool, init: Init<'_>, j: usize, sum: f64, c: &mut f64) {
    *c = match (first_block, init) {
        (true, Init::Zero) => sum,
        (true, Init::Bias(bias)) => sum + bias[j],
        _ => sum + *c,
    };
}

/// Every row of `C`, `R` at a time, then the rest one by one.
#[inline(always)]
fn rows<const N: usize, const R: usize, const A_T: bool>(
    m: usize,
    k: usize,
    a: &[f64],
    b: &[f64],
    init: Init<'_>,
    c: &mut [f64],
) {
    let mut i = 0;
    while i + R <= m {
        row_block::<N, R, A_T>(i, m, k, a, b, init, c);
        i += R;
    }
    while i < m {
        row_block::<N, 1, A_T>(i, m, k, a, b, init, c);
        i += 1;
    }
}

/// Rows `i0 .. i0 + R` of `C`: per block of [`KC`], an FMA chain from zero for every element,
/// then added to what `C` (or the bias) holds.
#[inline(always)]
fn row_block<const N: usize, const R: usize, const A_T: bool>(
    i0: usize,
    m: usize,
    k: usize,
    a: &[f64],
    b: &[f64],
    init: Init<'_>,
    c: &mut [f64],
) {
    let mut start = 0;
    while start < k {
        let end = (start + KC).min(k);
        let mut acc = [[0.0f64; N]; R];
        for kk in start..end {
            let brow: &[f64; N] = b[kk * N..kk * N + N].try_into().expect("a row of B");
            for (r, acc_r) in acc.iter_mut().enumerate() {
                let x = if A_T { a[kk * m + i0 + r] } else { a[(i0 + r) * k + kk] };
                for j in 0..N {
                    acc_r[j] = x.mul_add(brow[j], acc_r[j]);
                }
            }
        }
        for (r, acc_r) in acc.iter().enumerate() {
            let crow = &mut c[(i0 + r) * N..(i0 + r + 1) * N];
            for j in 0..N {
                add_block(start == 0, init, j, acc_r[j], &mut crow[j]);
            }
        }
        start = end;
    }
}

/// The width of the hidden layers (32), written with AVX-512 intrinsics so that the
/// accumulators of four rows (sixteen registers) stay in registers: the same FMA chains as
/// [`row_block`], element by element.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod wide32 {
    use std::arch::x86_64::*;

    use super::{Init, KC};

    /// Rows of `C` (`m × 32`) per step.
    const R: usize = 4;

    /// [`super::gemm`] for `n = 32`.
    ///
    /// # Safety
    /// The CPU must have AVX-512F, and the slices the lengths [`super::gemm`] asserts.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn rows(m: usize, k: usize, a: &[f64], a_t: bool, b: &[f64], init: Init<'_>, c: &mut [f64]) {
        let mut i = 0;
        while i + R <= m {
            // SAFETY: rows i .. i + R < m of C, columns < 32, k < k; the caller's lengths.
            unsafe { block::<R>(i, m, k, a, a_t, b, init, c) };
            i += R;
        }
        while i < m {
            // SAFETY: as above, one row.
            unsafe { block::<1>(i, m, k, a, a_t, b, init, c) };
            i += 1;
        }
    }

    /// Rows `i0 .. i0 + RR` of `C`.
    ///
    /// # Safety
    /// As [`rows`], with `i0 + RR ≤ m`.
    #[target_feature(enable = "avx512f")]
    #[inline]
    unsafe fn block<const RR: usize>(
        i0: usize,
        m: usize,
        k: usize,
        a: &[f64],
        a_t: bool,
        b: &[f64],
        init: Init<'_>,
        c: &mut [f64],
    ) {
        debug_assert!(i0 + RR <= m && a.len() >= m * k && b.len() >= k * 32 && c.len() >= m * 32);
        let (a, b, c) = (a.as_ptr(), b.as_ptr(), c.as_mut_ptr());
        let mut start = 0;
        while start < k {
            let end = (start + KC).min(k);
            let mut acc = [[_mm512_setzero_pd(); 4]; RR];
            for kk in start..end {
                // SAFETY: row kk < k of B (k × 32).
                let brow = unsafe { [0, 8, 16, 24].map(|o| _mm512_loadu_pd(b.add(kk * 32 + o))) };
                for (r, acc_r) in acc.iter_mut().enumerate() {
                    let at = if a_t { kk * m + i0 + r } else { (i0 + r) * k + kk };
                    // SAFETY: at < m·k.
                    let x = _mm512_set1_pd(unsafe { *a.add(at) });
                    for g in 0..4 {
                        acc_r[g] = _mm512_fmadd_pd(x, brow[g], acc_r[g]);
                    }
                }
            }
            for (r, acc_r) in acc.iter().enumerate() {
                // SAFETY: row i0 + r < m of C (m × 32).
                let crow = unsafe { c.add((i0 + r) * 32) };
                for g in 0..4 {
                    // SAFETY: columns 8g .. 8g + 8 of that row; the bias has 32 values.
                    unsafe {
                        let v = match (start == 0, init) {
                            (true, Init::Zero) => acc_r[g],
                            (true, Init::Bias(bias)) => {
                                _mm512_add_pd(acc_r[g], _mm512_loadu_pd(bias.as_ptr().add(8 * g)))
                            }
                            _ => _mm512_add_pd(acc_r[g], _mm512_loadu_pd(crow.add(8 * g))),
                        };
                        _mm512_storeu_pd(crow.add(8 * g), v);
                    }
                }
            }
            start = end;
        }
    }
}

/// The width of the output layer of the Swimmer's policies (2), with AVX-512 intrinsics: eight
/// rows of `C` in the lanes of a register (a gather of A's column when A is stored by rows; A's
/// contiguous row when it is stored transposed), one register per output column. The same FMA
/// chains as [`row_block`], element by element.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod narrow2 {
    use std::arch::x86_64::*;

    use super::{Init, KC, add_block, row_block};

    /// [`super::gemm`] for `n = 2` (with `a_t`, `m` a multiple of 8).
    ///
    /// # Safety
    /// The CPU must have AVX-512F, and the slices the lengths [`super::gemm`] asserts.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn rows(m: usize, k: usize, a: &[f64], a_t: bool, b: &[f64], init: Init<'_>, c: &mut [f64]) {
        debug_assert!(a.len() >= m * k && b.len() >= k * 2 && c.len() >= m * 2);
        let mut i = 0;
        while i + 8 <= m {
            // SAFETY: rows i .. i + 8 ≤ m of C; the caller's lengths.
            unsafe { block(i, m, k, a, a_t, b, init, c) };
            i += 8;
        }
        // The rows left over (fewer than 8; only when A is stored by rows), one by one.
        while i < m {
            row_block::<2, 1, false>(i, m, k, a, b, init, c);
            i += 1;
        }
    }

    /// Rows `i0 .. i0 + 8` of `C`.
    ///
    /// # Safety
    /// As [`rows`], with `i0 + 8 ≤ m`.
    #[target_feature(enable = "avx512f")]
    unsafe fn block(i0: usize, m: usize, k: usize, a: &[f64], a_t: bool, b: &[f64], init: Init<'_>, c: &mut [f64]) {
        let (ap, bp) = (a.as_ptr(), b.as_ptr());
        // Offsets of A[i0 + r][·] (stored by rows): r·k.
        let stride = _mm512_setr_epi64(
            0,
            k as i64,
            2 * k as i64,
            3 * k as i64,
            4 * k as i64,
            5 * k as i64,
            6 * k as i64,
            7 * k as i64,
        );
        let mut start = 0;
        while start < k {
            let end = (start + KC).min(k);
            let (mut acc0, mut acc1) = (_mm512_setzero_pd(), _mm512_setzero_pd());
            for kk in start..end {
                // SAFETY: A[i0 + r][kk] for r < 8, i0 + 8 ≤ m, kk < k: within m·k either way.
                let x = unsafe {
                    if a_t {
                        _mm512_loadu_pd(ap.add(kk * m + i0))
                    } else {
                        _mm512_i64gather_pd::<8>(stride, ap.add(i0 * k + kk))
                    }
                };
                // SAFETY: row kk < k of B (k × 2).
                let (b0, b1) = unsafe { (_mm512_set1_pd(*bp.add(kk * 2)), _mm512_set1_pd(*bp.add(kk * 2 + 1))) };
                acc0 = _mm512_fmadd_pd(x, b0, acc0);
                acc1 = _mm512_fmadd_pd(x, b1, acc1);
            }
            let (mut col0, mut col1) = ([0.0f64; 8], [0.0f64; 8]);
            // SAFETY: eight doubles each.
            unsafe {
                _mm512_storeu_pd(col0.as_mut_ptr(), acc0);
                _mm512_storeu_pd(col1.as_mut_ptr(), acc1);
            }
            for r in 0..8 {
                let row = &mut c[(i0 + r) * 2..(i0 + r) * 2 + 2];
                for (j, sum) in [col0[r], col1[r]].into_iter().enumerate() {
                    add_block(start == 0, init, j, sum, &mut row[j]);
                }
            }
            start = end;
        }
    }
}
