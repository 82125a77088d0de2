//! The kernels of [`crate::fma_gemm`] written with AVX-512 intrinsics, for the two widths the
//! networks spend their time in: the hidden layers' 32 and the Swimmer's output layer's 2.
#![allow(unsafe_code)]

/// The width of the hidden layers (32), written with AVX-512 intrinsics so that the
/// accumulators of four rows (sixteen registers) stay in registers: the same FMA chains as
/// [`crate::fma_gemm::row_block`], element by element.
pub(super) mod wide32 {
    use std::arch::x86_64::*;

    use crate::fma_gemm::{Init, KC};

    /// Rows of `C` (`m × 32`) per step.
    const R: usize = 4;

    /// [`crate::fma_gemm::gemm`] for `n = 32`.
    ///
    /// # Safety
    /// The CPU must have AVX-512F, and the slices the lengths [`crate::fma_gemm::gemm`] asserts.
    #[target_feature(enable = "avx512f")]
    pub(in crate::fma_gemm) unsafe fn rows(
        m: usize,
        k: usize,
        a: &[f64],
        a_t: bool,
        b: &[f64],
        init: Init<'_>,
        c: &mut [f64],
    ) {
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
/// chains as [`crate::fma_gemm::row_block`], element by element.
pub(super) mod narrow2 {
    use std::arch::x86_64::*;

    use crate::fma_gemm::{Init, KC, add_block, row_block};

    /// [`crate::fma_gemm::gemm`] for `n = 2` (with `a_t`, `m` a multiple of 8).
    ///
    /// # Safety
    /// The CPU must have AVX-512F, and the slices the lengths [`crate::fma_gemm::gemm`] asserts.
    #[target_feature(enable = "avx512f")]
    pub(in crate::fma_gemm) unsafe fn rows(
        m: usize,
        k: usize,
        a: &[f64],
        a_t: bool,
        b: &[f64],
        init: Init<'_>,
        c: &mut [f64],
    ) {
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
