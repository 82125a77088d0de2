//! The first layer of an SNN over sparse inputs in the forward pass and the JVP, 32 wide, with
//! AVX-512: `y_r = b + Σ_j v_rj · W[c_rj]` for every row `r`, the sum taken entry by entry in
//! stored order, each term rounded and then added (a multiply, then an add: no fused
//! multiply-add), exactly as the portable loop in `mlp.rs` computes it (a test there compares
//! the two bit for bit); here two rows' accumulators stay in registers instead of going through
//! memory after every entry. (The same treatment of the VJP's scattered weight gradient measured
//! no faster: it is bound by its loads and stores either way.)

#![allow(unsafe_code)]

/// Whether this CPU runs [`bias_plus_sparse_times`].
pub(crate) fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `y = b + x · w` for `n` sparse rows of `nnz` entries (`index`, `value`), `w` is `din × 32`,
/// `y` is `n × 32`. The CPU must have AVX-512F ([`available`]).
#[cfg(target_arch = "x86_64")]
pub(crate) fn bias_plus_sparse_times(
    n: usize,
    nnz: usize,
    index: &[u32],
    value: &[f64],
    din: usize,
    b: &[f64],
    w: &[f64],
    y: &mut [f64],
) {
    assert!(available(), "AVX-512F is not available on this CPU");
    assert!(index.len() >= n * nnz && value.len() >= n * nnz && b.len() >= 32 && w.len() >= din * 32);
    assert!(y.len() >= n * 32);
    assert!(index[..n * nnz].iter().all(|&c| (c as usize) < din), "a sparse column outside the input");
    // SAFETY: AVX-512F checked above, and every index the kernel reaches is checked above.
    unsafe { kernel(n, nnz, index, value, b, w, y) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn kernel(n: usize, nnz: usize, index: &[u32], value: &[f64], b: &[f64], w: &[f64], y: &mut [f64]) {
    use std::arch::x86_64::*;
    let (w, y) = (w.as_ptr(), y.as_mut_ptr());
    // SAFETY (all loads and stores below): b has 32 values, W has a row of 32 at every column
    // index (checked by the caller), and y has 32 values per row r < n.
    let bias = unsafe { [0, 8, 16, 24].map(|o| _mm512_loadu_pd(b.as_ptr().add(o))) };
    let mut r = 0;
    while r + 2 <= n {
        let (mut a0, mut a1) = (bias, bias);
        for j in 0..nnz {
            let (e0, e1) = (r * nnz + j, (r + 1) * nnz + j);
            let (w0, w1) = (unsafe { w.add(index[e0] as usize * 32) }, unsafe { w.add(index[e1] as usize * 32) });
            let (v0, v1) = (_mm512_set1_pd(value[e0]), _mm512_set1_pd(value[e1]));
            for g in 0..4 {
                a0[g] = _mm512_add_pd(a0[g], _mm512_mul_pd(v0, unsafe { _mm512_loadu_pd(w0.add(8 * g)) }));
                a1[g] = _mm512_add_pd(a1[g], _mm512_mul_pd(v1, unsafe { _mm512_loadu_pd(w1.add(8 * g)) }));
            }
        }
        for g in 0..4 {
            unsafe {
                _mm512_storeu_pd(y.add(r * 32 + 8 * g), a0[g]);
                _mm512_storeu_pd(y.add((r + 1) * 32 + 8 * g), a1[g]);
            }
        }
        r += 2;
    }
    if r < n {
        let mut a0 = bias;
        for j in 0..nnz {
            let e0 = r * nnz + j;
            let w0 = unsafe { w.add(index[e0] as usize * 32) };
            let v0 = _mm512_set1_pd(value[e0]);
            for g in 0..4 {
                a0[g] = _mm512_add_pd(a0[g], _mm512_mul_pd(v0, unsafe { _mm512_loadu_pd(w0.add(8 * g)) }));
            }
        }
        for g in 0..4 {
            unsafe { _mm512_storeu_pd(y.add(r * 32 + 8 * g), a0[g]) };
        }
    }
}
