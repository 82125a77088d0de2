//! The kernels of [`crate::fma_gemm`] written with AVX2 intrinsics (four doubles a register, and
//! sixteen registers), for the widths the networks spend their time in: the hidden layers' 32
//! and the Swimmer's output layer's 2 (its weight gradient). Each element is the same FMA chain
//! as [`crate::fma_gemm::row_block`]'s; only which elements share the registers differs.
#![allow(unsafe_code)]

/// `n = 32`: the rows of `C` three at a time (the one or two left over together), and each row
/// in two halves of 16 columns, so that a step of the inner dimension holds twelve accumulators,
/// three broadcasts of `A` and one row piece of `B` in the sixteen registers.
pub(super) mod wide32 {
    use std::arch::x86_64::*;

    use crate::fma_gemm::{Init, KC};

    /// Rows of `C` per step.
    const R: usize = 3;
    /// Registers of four columns per row and half.
    const G: usize = 4;

    /// [`crate::fma_gemm::gemm`] for `n = 32`.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA, and the slices the lengths [`crate::fma_gemm::gemm`]
    /// asserts.
    #[target_feature(enable = "avx2,fma")]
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
            // SAFETY: rows i .. i + R ≤ m of C; the caller's lengths.
            unsafe { block::<R>(i, m, k, a, a_t, b, init, c) };
            i += R;
        }
        // The one or two rows left over, together.
        match m - i {
            // SAFETY: as above, the last two rows.
            2 => unsafe { block::<2>(i, m, k, a, a_t, b, init, c) },
            // SAFETY: as above, the last row.
            1 => unsafe { block::<1>(i, m, k, a, a_t, b, init, c) },
            _ => {}
        }
    }

    /// Rows `i0 .. i0 + RR` of `C`, one half of the columns after the other.
    ///
    /// # Safety
    /// As [`rows`], with `i0 + RR ≤ m`.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    #[allow(clippy::too_many_arguments)]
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
        for half in (0..32).step_by(4 * G) {
            let mut start = 0;
            while start < k {
                let end = (start + KC).min(k);
                let mut acc = [[_mm256_setzero_pd(); G]; RR];
                for kk in start..end {
                    // SAFETY: A[i0 + r][kk] for r < RR, within m·k in either layout.
                    let x: [__m256d; RR] = std::array::from_fn(|r| {
                        let at = if a_t { kk * m + i0 + r } else { (i0 + r) * k + kk };
                        unsafe { _mm256_broadcast_sd(&*a.add(at)) }
                    });
                    for g in 0..G {
                        // SAFETY: columns half + 4g .. + 4 of row kk < k of B (k × 32).
                        let bv = unsafe { _mm256_loadu_pd(b.add(kk * 32 + half + 4 * g)) };
                        for r in 0..RR {
                            acc[r][g] = _mm256_fmadd_pd(x[r], bv, acc[r][g]);
                        }
                    }
                }
                for (r, acc_r) in acc.iter().enumerate() {
                    // SAFETY: row i0 + r < m of C (m × 32), columns half .. half + 16.
                    let crow = unsafe { c.add((i0 + r) * 32 + half) };
                    for (g, sum) in acc_r.iter().enumerate() {
                        // SAFETY: columns 4g .. 4g + 4 of that half; the bias has 32 values.
                        unsafe {
                            let v = match (start == 0, init) {
                                (true, Init::Zero) => *sum,
                                (true, Init::Bias(bias)) => {
                                    _mm256_add_pd(*sum, _mm256_loadu_pd(bias.as_ptr().add(half + 4 * g)))
                                }
                                _ => _mm256_add_pd(*sum, _mm256_loadu_pd(crow.add(4 * g))),
                            };
                            _mm256_storeu_pd(crow.add(4 * g), v);
                        }
                    }
                }
                start = end;
            }
        }
    }
}

/// `n = 2` with A stored transposed (the output layer's weight gradient, `Hᵀ·δ`): eight rows
/// of `C` in the lanes of two registers, loaded from A's contiguous row, one register per output
/// column and four rows, so that four FMA chains run side by side. (With A stored by rows, its
/// column would be a gather, which on this width measured slower than the portable chains.)
pub(super) mod narrow2_transposed {
    use std::arch::x86_64::*;

    use crate::fma_gemm::{Init, KC, add_block, row_block};

    /// Rows of `C` per step: two registers of four.
    const R: usize = 8;

    /// [`crate::fma_gemm::gemm`] for `n = 2`, `A` stored `k × m`.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA, and the slices the lengths [`crate::fma_gemm::gemm`]
    /// asserts.
    #[target_feature(enable = "avx2,fma")]
    pub(in crate::fma_gemm) unsafe fn rows(m: usize, k: usize, a: &[f64], b: &[f64], init: Init<'_>, c: &mut [f64]) {
        debug_assert!(a.len() >= m * k && b.len() >= k * 2 && c.len() >= m * 2);
        let mut i = 0;
        while i + R <= m {
            // SAFETY: rows i .. i + R ≤ m of C; the caller's lengths.
            unsafe { block(i, m, k, a, b, init, c) };
            i += R;
        }
        // The rows left over (fewer than R), one by one.
        while i < m {
            row_block::<2, 1, true>(i, m, k, a, b, init, c);
            i += 1;
        }
    }

    /// Rows `i0 .. i0 + R` of `C`.
    ///
    /// # Safety
    /// As [`rows`], with `i0 + R ≤ m`.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn block(i0: usize, m: usize, k: usize, a: &[f64], b: &[f64], init: Init<'_>, c: &mut [f64]) {
        let (ap, bp) = (a.as_ptr(), b.as_ptr());
        let mut start = 0;
        while start < k {
            let end = (start + KC).min(k);
            // acc[h][j]: column j of rows i0 + 4h .. i0 + 4h + 4.
            let mut acc = [[_mm256_setzero_pd(); 2]; 2];
            for kk in start..end {
                // SAFETY: row kk < k of B (k × 2).
                let bj = unsafe { [_mm256_broadcast_sd(&*bp.add(kk * 2)), _mm256_broadcast_sd(&*bp.add(kk * 2 + 1))] };
                for (h, acc_h) in acc.iter_mut().enumerate() {
                    // SAFETY: A[kk][i0 + 4h + r] for r < 4 (A stored k × m), i0 + R ≤ m, kk < k.
                    let x = unsafe { _mm256_loadu_pd(ap.add(kk * m + i0 + 4 * h)) };
                    for (acc_hj, bj) in acc_h.iter_mut().zip(bj) {
                        *acc_hj = _mm256_fmadd_pd(x, bj, *acc_hj);
                    }
                }
            }
            for (h, acc_h) in acc.iter().enumerate() {
                let mut cols = [[0.0f64; 4]; 2];
                for (col, sum) in cols.iter_mut().zip(acc_h) {
                    // SAFETY: four doubles.
                    unsafe { _mm256_storeu_pd(col.as_mut_ptr(), *sum) };
                }
                for r in 0..4 {
                    let row = &mut c[(i0 + 4 * h + r) * 2..][..2];
                    for (j, col) in cols.iter().enumerate() {
                        add_block(start == 0, init, j, col[r], &mut row[j]);
                    }
                }
            }
            start = end;
        }
    }
}
