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
//! tests compare them with `matrixmultiply` bit for bit on every shape they cover, each FMA set
//! the CPU has.
//!
//! The chains below, compiled for either set, cover every width. The two widths the networks
//! spend their time in, the hidden layers' 32 and the Swimmer's output layer's 2, have kernels
//! in intrinsics that keep more accumulators in registers: `avx512.rs` and `avx2.rs`. Without
//! them an AVX2 CPU ran these products 3.2–7.7× slower (measured on the shapes of
//! a Fisher-vector product's 512-row blocks), the same numbers.

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;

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
        // The portable chains compiled for each set (the modules `avx512` and `avx2` hold the
        // kernels in intrinsics).
        #[target_feature(enable = "avx512f,fma")]
        fn chains_avx512(m: usize, k: usize, n: usize, a: &[f64], a_t: bool, b: &[f64], init: Init<'_>, c: &mut [f64]) {
            by_width(m, k, n, a, a_t, b, init, c)
        }
        #[target_feature(enable = "avx2,fma")]
        fn chains_avx2(m: usize, k: usize, n: usize, a: &[f64], a_t: bool, b: &[f64], init: Init<'_>, c: &mut [f64]) {
            by_width(m, k, n, a, a_t, b, init, c)
        }
        assert!(detect().is_some_and(|d| d == fma || fma == Fma::Avx2), "{fma:?} is not available on this CPU");
        match fma {
            // SAFETY: the assert above: the CPU reports AVX-512F; the lengths are checked above.
            Fma::Avx512 if n == 32 => unsafe { avx512::wide32::rows(m, k, a, a_t, b, init, c) },
            // SAFETY: as above.
            Fma::Avx512 if n == 2 && (!a_t || m.is_multiple_of(8)) => unsafe {
                avx512::narrow2::rows(m, k, a, a_t, b, init, c)
            },
            // SAFETY: the assert above: the CPU reports these instructions.
            Fma::Avx512 => unsafe { chains_avx512(m, k, n, a, a_t, b, init, c) },
            // SAFETY: the assert above: the CPU reports AVX2 and FMA (AVX-512F implies them).
            Fma::Avx2 if n == 32 => unsafe { avx2::wide32::rows(m, k, a, a_t, b, init, c) },
            // SAFETY: as above.
            Fma::Avx2 if n == 2 && a_t => unsafe { avx2::narrow2_transposed::rows(m, k, a, b, init, c) },
            // SAFETY: as above.
            Fma::Avx2 => unsafe { chains_avx2(m, k, n, a, a_t, b, init, c) },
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
pub(crate) fn add_block(first_block: bool, init: Init<'_>, j: usize, sum: f64, c: &mut f64) {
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
pub(crate) fn row_block<const N: usize, const R: usize, const A_T: bool>(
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
