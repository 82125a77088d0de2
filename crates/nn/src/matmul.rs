//! Row-major matrix products: `matrixmultiply::dgemm`'s numbers, from the kernels of
//! [`crate::fma_gemm`] where they reproduce them (an FMA CPU, a covered width), else from
//! `matrixmultiply` itself.
#![allow(unsafe_code)]

use crate::fma_gemm::{self, Init};

/// `C ← A·B + beta·C` where `A` is `m × k`, `B` is `k × n`, `C` is `m × n`, all row-major.
/// `a_t` / `b_t` say that the stored matrix is the transpose (`k × m` / `n × k`).
pub(crate) fn gemm(m: usize, k: usize, n: usize, a: &[f64], a_t: bool, b: &[f64], b_t: bool, beta: f64, c: &mut [f64]) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n, "gemm: buffer too small");
    if m == 0 || n == 0 {
        return;
    }
    if let Some(fma) = fma_gemm::detect()
        && k > 0
        && (beta == 0.0 || beta == 1.0)
        && !(a_t && b_t)
        && fma_gemm::covers(n)
    {
        let init = if beta == 0.0 { Init::Zero } else { Init::Keep };
        let covered = if b_t {
            // B stored n × k: its transpose, once (n·k values; the products are m·n·k).
            let mut bt = vec![0.0; k * n];
            for (j, row) in b[..n * k].chunks_exact(k).enumerate() {
                for (kk, v) in row.iter().enumerate() {
                    bt[kk * n + j] = *v;
                }
            }
            fma_gemm::gemm(fma, m, k, n, a, a_t, &bt, init, c)
        } else {
            fma_gemm::gemm(fma, m, k, n, a, a_t, b, init, c)
        };
        if covered {
            return;
        }
    }
    mm_gemm(m, k, n, a, a_t, b, b_t, beta, c);
}

/// `C ← A·B + 1·biasᵀ` (the bias row added to every row of the product): bitwise what copying
/// the bias into every row of `C` and then [`gemm`] with `beta = 1` gives.
pub(crate) fn gemm_bias(m: usize, k: usize, n: usize, a: &[f64], b: &[f64], bias: &[f64], c: &mut [f64]) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n && bias.len() >= n, "gemm: buffer too small");
    if m == 0 || n == 0 {
        return;
    }
    if let Some(fma) = fma_gemm::detect()
        && k > 0
        && fma_gemm::gemm(fma, m, k, n, a, false, b, Init::Bias(&bias[..n]), c)
    {
        return;
    }
    for row in c[..m * n].chunks_exact_mut(n) {
        row.copy_from_slice(&bias[..n]);
    }
    gemm(m, k, n, a, false, b, false, 1.0, c);
}

/// [`gemm`] by `matrixmultiply` alone.
fn mm_gemm(m: usize, k: usize, n: usize, a: &[f64], a_t: bool, b: &[f64], b_t: bool, beta: f64, c: &mut [f64]) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n, "gemm: buffer too small");
    if m == 0 || n == 0 {
        return;
    }
    let (rsa, csa) = if a_t { (1, m as isize) } else { (k as isize, 1) };
    let (rsb, csb) = if b_t { (1, k as isize) } else { (n as isize, 1) };
    // SAFETY: the assert above guarantees every index the strides reach is in bounds:
    // A spans m·k elements in either layout, B spans k·n, C spans m·n with rsc = n, csc = 1.
    unsafe {
        matrixmultiply::dgemm(
            m,
            k,
            n,
            1.0,
            a.as_ptr(),
            rsa,
            csa,
            b.as_ptr(),
            rsb,
            csb,
            beta,
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fma_gemm::Fma;

    /// Values over many magnitudes and signs, with exact zeros, so that any change in the order
    /// or rounding of a sum shows in the bits.
    fn awkward(len: usize, seed: u64) -> Vec<f64> {
        let mut rng = snn4hrl_core::Rng::new(seed);
        (0..len).map(|i| if i % 11 == 3 { 0.0 } else { rng.normal() * 10f64.powi(rng.below(9) as i32 - 4) }).collect()
    }

    #[test]
    fn the_kernels_give_bitwise_matrixmultiply_numbers() {
        // Every covered width and one that is not; rows that do and do not fill a block of
        // rows; inner dimensions below, at and above KC (partial sums added into C); both
        // layouts of A and of B; beta 0 and 1; and the bias start.
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        for n in [1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 32, 64] {
            for (m, k) in [(1, 1), (7, 32), (33, 13), (9, 256), (5, 600), (32, 300), (16, 5)] {
                for (a_t, b_t) in [(false, false), (true, false), (false, true)] {
                    let (a, b) = (awkward(m * k, (m * k + n) as u64), awkward(k * n, (k + 7 * n) as u64));
                    let c0 = awkward(m * n, (m + n) as u64);
                    for beta in [0.0, 1.0] {
                        let (mut ours, mut theirs) = (c0.clone(), c0.clone());
                        gemm(m, k, n, &a, a_t, &b, b_t, beta, &mut ours);
                        mm_gemm(m, k, n, &a, a_t, &b, b_t, beta, &mut theirs);
                        assert_eq!(bits(&ours), bits(&theirs), "m {m} k {k} n {n} a_t {a_t} b_t {b_t} beta {beta}");
                    }
                    if !a_t && !b_t {
                        let bias = awkward(n, 99);
                        let mut ours = c0.clone();
                        gemm_bias(m, k, n, &a, &b, &bias, &mut ours);
                        let mut theirs: Vec<f64> = (0..m * n).map(|i| bias[i % n]).collect();
                        mm_gemm(m, k, n, &a, false, &b, false, 1.0, &mut theirs);
                        assert_eq!(bits(&ours), bits(&theirs), "bias: m {m} k {k} n {n}");
                    }
                }
            }
        }
    }

    #[test]
    fn every_fma_set_of_this_cpu_gives_bitwise_matrixmultiply_numbers() {
        // The test above runs the best set of the CPU; this one runs every set it has, so that a
        // CPU with AVX-512 checks the AVX2 kernels too. The widths with kernels of their own (2
        // and 32), row counts that fill their blocks of rows and leave one, two or more over,
        // inner dimensions below, at and above KC, both layouts of A, and every start of C.
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        let sets = match fma_gemm::detect() {
            Some(Fma::Avx512) => vec![Fma::Avx512, Fma::Avx2],
            Some(Fma::Avx2) => vec![Fma::Avx2],
            None => Vec::new(),
        };
        for fma in sets {
            for n in [2, 32] {
                for (m, k) in [(1, 3), (2, 32), (3, 2), (8, 256), (11, 300), (32, 512), (35, 33), (512, 32)] {
                    for a_t in [false, true] {
                        let (a, b) = (awkward(m * k, (m * k + n) as u64), awkward(k * n, (k + 7 * n) as u64));
                        let (c0, bias) = (awkward(m * n, (m + n) as u64), awkward(n, 99));
                        for start in 0..3 {
                            let (mut ours, mut theirs) = (c0.clone(), c0.clone());
                            let init = match start {
                                0 => Init::Zero,
                                1 => Init::Keep,
                                _ => {
                                    theirs = (0..m * n).map(|i| bias[i % n]).collect();
                                    Init::Bias(&bias)
                                }
                            };
                            assert!(fma_gemm::gemm(fma, m, k, n, &a, a_t, &b, init, &mut ours));
                            let beta = if start == 0 { 0.0 } else { 1.0 };
                            mm_gemm(m, k, n, &a, a_t, &b, false, beta, &mut theirs);
                            let case = format!("{fma:?} m {m} k {k} n {n} a_t {a_t} start {start}");
                            assert_eq!(bits(&ours), bits(&theirs), "{case}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn known_products() {
        // A = [[1,2],[3,4]], B = [[5,6],[7,8]]: AB = [[19,22],[43,50]], AᵀB = [[26,30],[38,44]],
        // ABᵀ = [[17,23],[39,53]].
        let a = [1.0, 2.0, 3.0, 4.0];
        let b = [5.0, 6.0, 7.0, 8.0];
        let mut c = [0.0; 4];
        gemm(2, 2, 2, &a, false, &b, false, 0.0, &mut c);
        assert_eq!(c, [19.0, 22.0, 43.0, 50.0]);
        gemm(2, 2, 2, &a, true, &b, false, 0.0, &mut c);
        assert_eq!(c, [26.0, 30.0, 38.0, 44.0]);
        gemm(2, 2, 2, &a, false, &b, true, 0.0, &mut c);
        assert_eq!(c, [17.0, 23.0, 39.0, 53.0]);
        // beta = 1 accumulates.
        gemm(2, 2, 2, &a, false, &b, true, 1.0, &mut c);
        assert_eq!(c, [34.0, 46.0, 78.0, 106.0]);
    }
}
