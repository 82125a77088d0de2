//! A policy network's first layer over sparse inputs (an SNN's, and a flat policy's, whose rows
//! store every column), 32 wide, with AVX-512 or AVX2, computed as the portable loops in `mlp.rs`
//! compute it, bit for bit (the tests there compare them):
//!
//! * forward and JVP, `y_r = b + Σ_j v_rj · W[c_rj]` for every row `r`: the sum taken entry by
//!   entry in stored order, each term rounded and then added (a multiply, then an add: no fused
//!   multiply-add); here the accumulators of two rows (AVX-512) or one (AVX2, eight registers)
//!   stay in registers instead of going through memory after every entry;
//! * VJP, `G[c_rj] += v_rj · δ_r` for rows in order and entries in stored order, eight doubles
//!   (AVX-512) or four (AVX2) at a time with `δ_r` loaded once per row (the portable loop runs two
//!   at a time); the rows of `G` at the observation's columns stay in registers from one input
//!   row to the next. Each element of `G` takes its terms in the portable loop's order: the rows
//!   of `G` are disjoint sums, so they may be taken in any order, each over the rows in order.

#![allow(unsafe_code)]

/// Whether this CPU runs the kernels of this module: with AVX-512F, or with AVX2.
pub(crate) fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        avx512() || std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether this CPU runs the AVX-512 kernels.
#[cfg(target_arch = "x86_64")]
fn avx512() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
}

/// `y = b + x · w` for `n` sparse rows of `nnz` entries (`index`, `value`), `w` is `din × 32`,
/// `y` is `n × 32`, with AVX-512F where the CPU has it, else with AVX2 ([`available`]).
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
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
    if !avx512() {
        return bias_plus_sparse_times_avx2(n, nnz, index, value, din, b, w, y);
    }
    check_forward(n, nnz, index, value, din, b, w, y);
    // SAFETY: AVX-512F checked above, the lengths by `check_forward`, and the kernel checks each
    // column against `din` before it reads that row of `w`.
    unsafe { kernel(n, nnz, index, value, din, b, w, y) }
}

/// [`bias_plus_sparse_times`] with AVX2 whatever else the CPU has. The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
pub(crate) fn bias_plus_sparse_times_avx2(
    n: usize,
    nnz: usize,
    index: &[u32],
    value: &[f64],
    din: usize,
    b: &[f64],
    w: &[f64],
    y: &mut [f64],
) {
    assert!(std::arch::is_x86_feature_detected!("avx2"), "AVX2 is not available on this CPU");
    check_forward(n, nnz, index, value, din, b, w, y);
    // SAFETY: AVX2 checked above, the lengths by `check_forward`, and the kernel checks each
    // column against `din` before it reads that row of `w`.
    unsafe { kernel_avx2(n, nnz, index, value, din, b, w, y) }
}

/// The lengths the forward kernels read and write.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
fn check_forward(n: usize, nnz: usize, index: &[u32], value: &[f64], din: usize, b: &[f64], w: &[f64], y: &[f64]) {
    assert!(index.len() >= n * nnz && value.len() >= n * nnz && b.len() >= 32 && w.len() >= din * 32);
    assert!(y.len() >= n * 32);
}

/// The forward kernel with AVX2: one row at a time, its 32 sums in eight registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn kernel_avx2(
    n: usize,
    nnz: usize,
    index: &[u32],
    value: &[f64],
    din: usize,
    b: &[f64],
    w: &[f64],
    y: &mut [f64],
) {
    use std::arch::x86_64::*;
    let (w, y) = (w.as_ptr(), y.as_mut_ptr());
    // SAFETY (all loads and stores below): b has 32 values, W has a row of 32 at every column
    // index below din (checked by [`column`]), and y has 32 values per row r < n.
    let bias: [__m256d; 8] = std::array::from_fn(|g| unsafe { _mm256_loadu_pd(b.as_ptr().add(4 * g)) });
    for r in 0..n {
        let mut acc = bias;
        for e in r * nnz..(r + 1) * nnz {
            let row = unsafe { w.add(column(index[e], din) * 32) };
            let v = _mm256_set1_pd(value[e]);
            for (g, a) in acc.iter_mut().enumerate() {
                *a = _mm256_add_pd(*a, _mm256_mul_pd(v, unsafe { _mm256_loadu_pd(row.add(4 * g)) }));
            }
        }
        for (g, a) in acc.iter().enumerate() {
            unsafe { _mm256_storeu_pd(y.add(r * 32 + 4 * g), *a) };
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn kernel(n: usize, nnz: usize, index: &[u32], value: &[f64], din: usize, b: &[f64], w: &[f64], y: &mut [f64]) {
    use std::arch::x86_64::*;
    let (w, y) = (w.as_ptr(), y.as_mut_ptr());
    // SAFETY (all loads and stores below): b has 32 values, W has a row of 32 at every column
    // index below din (checked by [`column`]), and y has 32 values per row r < n.
    let bias = unsafe { [0, 8, 16, 24].map(|o| _mm512_loadu_pd(b.as_ptr().add(o))) };
    let mut r = 0;
    while r + 2 <= n {
        let (mut a0, mut a1) = (bias, bias);
        for j in 0..nnz {
            let (e0, e1) = (r * nnz + j, (r + 1) * nnz + j);
            let (c0, c1) = (column(index[e0], din), column(index[e1], din));
            let (w0, w1) = (unsafe { w.add(c0 * 32) }, unsafe { w.add(c1 * 32) });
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
            let w0 = unsafe { w.add(column(index[e0], din) * 32) };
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

/// `g += xᵀ · delta` for `n` sparse rows of `nnz` entries, `delta` `n × 32`, `g` `din × 32`, with
/// AVX-512F where the CPU has it, else with AVX2 ([`available`]).
#[cfg(target_arch = "x86_64")]
pub(crate) fn add_sparse_transposed_times(
    n: usize,
    nnz: usize,
    index: &[u32],
    value: &[f64],
    din: usize,
    delta: &[f64],
    g: &mut [f64],
) {
    if !avx512() {
        return add_sparse_transposed_times_avx2(n, nnz, index, value, din, delta, g);
    }
    check_transposed(n, nnz, index, value, din, delta, g);
    // SAFETY: AVX-512F checked above, the lengths by `check_transposed`, and the kernel checks
    // each column against `din` before it touches that row of `g`.
    unsafe { transposed_kernel(n, nnz, index, value, din, delta, g) }
}

/// [`add_sparse_transposed_times`] with AVX2 whatever else the CPU has. The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
pub(crate) fn add_sparse_transposed_times_avx2(
    n: usize,
    nnz: usize,
    index: &[u32],
    value: &[f64],
    din: usize,
    delta: &[f64],
    g: &mut [f64],
) {
    assert!(std::arch::is_x86_feature_detected!("avx2"), "AVX2 is not available on this CPU");
    check_transposed(n, nnz, index, value, din, delta, g);
    let held = own_columns(n, nnz, index);
    assert!(held <= din, "a sparse column outside the input");
    // SAFETY: AVX2 checked above, the lengths by `check_transposed`, the held rows of `g` lie
    // below `din`, and the kernel checks every other column against `din` before it touches
    // that row of `g`.
    unsafe { transposed_kernel_avx2(n, nnz, held, index, value, din, delta, g) }
}

/// The lengths the transposed kernels read and write.
#[cfg(target_arch = "x86_64")]
fn check_transposed(n: usize, nnz: usize, index: &[u32], value: &[f64], din: usize, delta: &[f64], g: &[f64]) {
    assert!(index.len() >= n * nnz && value.len() >= n * nnz && delta.len() >= n * 32 && g.len() >= din * 32);
}

/// How many leading entries every one of the `n` rows stores at its own column (entry `j` at
/// column `j`) while no later entry of any row falls among those columns: rows `0 … held − 1`
/// of `G` then take their terms from entry `j` of each row alone. A flat policy's rows are all
/// such entries; an SNN's, the observation's `d`.
#[cfg(target_arch = "x86_64")]
fn own_columns(n: usize, nnz: usize, index: &[u32]) -> usize {
    if n == 0 || nnz == 0 {
        return 0;
    }
    let rows = index[..n * nnz].chunks_exact(nnz);
    // Each row is compared whole with `0, 1, …` (a `memcmp`), entry by entry only where it differs.
    let own: Vec<u32> = (0..nnz as u32).collect();
    let mut prefix = nnz;
    for row in rows.clone() {
        if row[..prefix] != own[..prefix] {
            prefix = row.iter().zip(&own).take_while(|(c, j)| c == j).count();
        }
    }
    let lowest_later = rows.flat_map(|row| &row[prefix..]).map(|&c| c as usize).min();
    prefix.min(lowest_later.unwrap_or(prefix))
}

/// Columns of `G` one register tile of the AVX2 VJP holds: six times two registers of
/// accumulators, two of `δ_r` and one broadcast value fill fifteen of the sixteen.
const TILE: usize = 6;

/// The AVX2 VJP: rows `0 … held − 1` of `g` ([`own_columns`]) in register tiles over all the
/// rows, then every other entry through memory, row by row and entry by entry.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn transposed_kernel_avx2(
    n: usize,
    nnz: usize,
    held: usize,
    index: &[u32],
    value: &[f64],
    din: usize,
    delta: &[f64],
    g: &mut [f64],
) {
    use std::arch::x86_64::*;
    let mut first = 0;
    while first < held {
        let cols = (held - first).min(TILE);
        // SAFETY: columns first … first + cols − 1 lie below held ≤ din.
        unsafe {
            match cols {
                6 => held_tile::<6>(n, nnz, first, value, delta, g),
                5 => held_tile::<5>(n, nnz, first, value, delta, g),
                4 => held_tile::<4>(n, nnz, first, value, delta, g),
                3 => held_tile::<3>(n, nnz, first, value, delta, g),
                2 => held_tile::<2>(n, nnz, first, value, delta, g),
                _ => held_tile::<1>(n, nnz, first, value, delta, g),
            }
        }
        first += cols;
    }
    if held == nnz {
        return;
    }
    let (d, g) = (delta.as_ptr(), g.as_mut_ptr());
    for r in 0..n {
        // SAFETY: row r < n of delta.
        let dr: [__m256d; 8] = std::array::from_fn(|q| unsafe { _mm256_loadu_pd(d.add(r * 32 + 4 * q)) });
        for e in r * nnz + held..(r + 1) * nnz {
            // SAFETY: a row below din of g ([`column`]).
            let row = unsafe { g.add(column(index[e], din) * 32) };
            let v = _mm256_set1_pd(value[e]);
            for (q, dq) in dr.iter().enumerate() {
                unsafe {
                    let sum = _mm256_add_pd(_mm256_loadu_pd(row.add(4 * q)), _mm256_mul_pd(v, *dq));
                    _mm256_storeu_pd(row.add(4 * q), sum);
                }
            }
        }
    }
}

/// Rows `first … first + C − 1` of `g` += entries `first …` of every row times `δ_r`, eight of
/// the 32 columns at a time, the `C × 8` sums in registers over all `n` rows. The caller
/// guarantees that those rows of `g` exist and that entry `first + c` of each row is at column
/// `first + c` ([`own_columns`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn held_tile<const C: usize>(n: usize, nnz: usize, first: usize, value: &[f64], delta: &[f64], g: &mut [f64]) {
    use std::arch::x86_64::*;
    let (d, g) = (delta.as_ptr(), g.as_mut_ptr());
    for eighth in [0, 8, 16, 24] {
        // SAFETY (loads and stores of g): rows first … first + C − 1 of g, by the caller.
        let at = |c: usize, q: usize| unsafe { g.add((first + c) * 32 + eighth + 4 * q) };
        let mut acc: [[__m256d; 2]; C] = std::array::from_fn(|c| [0, 1].map(|q| unsafe { _mm256_loadu_pd(at(c, q)) }));
        for r in 0..n {
            // SAFETY: row r < n of delta.
            let dr = [0, 4].map(|o| unsafe { _mm256_loadu_pd(d.add(r * 32 + eighth + o)) });
            let values = &value[r * nnz + first..r * nnz + first + C];
            for (a, &x) in acc.iter_mut().zip(values) {
                let v = _mm256_set1_pd(x);
                a[0] = _mm256_add_pd(a[0], _mm256_mul_pd(v, dr[0]));
                a[1] = _mm256_add_pd(a[1], _mm256_mul_pd(v, dr[1]));
            }
        }
        for (c, a) in acc.iter().enumerate() {
            for (q, x) in a.iter().enumerate() {
                unsafe { _mm256_storeu_pd(at(c, q), *x) };
            }
        }
    }
}

/// The leading columns whose rows of `g` the AVX-512 VJP keeps in registers: an SNN row stores the
/// observation first, at columns `0, 1, …` (the Swimmer's has 8 entries, the Snake's more).
const HELD: usize = 8;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn transposed_kernel(
    n: usize,
    nnz: usize,
    index: &[u32],
    value: &[f64],
    din: usize,
    delta: &[f64],
    g: &mut [f64],
) {
    use std::arch::x86_64::*;
    let (d, g) = (delta.as_ptr(), g.as_mut_ptr());
    // Half a row of `g` (16 columns, two registers) at a time: `acc[c]` holds that half of row
    // `c < HELD` while the rows whose first `HELD` entries are the columns `0 … HELD − 1` (and
    // whose other entries lie beyond them) go by; any other row finds `g` in memory as the
    // plain loop leaves it. Every element of `g` takes its terms in the same order either way.
    let held = nnz >= HELD && din >= HELD;
    for half in [0, 16] {
        // SAFETY (all loads and stores): rows c < HELD ≤ din of g; columns half .. half + 16.
        let load = |c: usize| unsafe { [0, 8].map(|o| _mm512_loadu_pd(g.add(c * 32 + half + o))) };
        let store = |acc: &[[__m512d; 2]; HELD]| {
            for (c, a) in acc.iter().enumerate() {
                unsafe { [0, 8].iter().zip(a).for_each(|(o, x)| _mm512_storeu_pd(g.add(c * 32 + half + o), *x)) };
            }
        };
        let mut acc = if held { std::array::from_fn(load) } else { [[_mm512_setzero_pd(); 2]; HELD] };
        for r in 0..n {
            let entries = &index[r * nnz..(r + 1) * nnz];
            // SAFETY: row r < n of delta, columns half .. half + 16.
            let dr = unsafe { [0, 8].map(|o| _mm512_loadu_pd(d.add(r * 32 + half + o))) };
            let fits = held
                && entries[..HELD].iter().enumerate().all(|(j, &c)| c as usize == j)
                && entries[HELD..].iter().all(|&c| c as usize >= HELD);
            let first = if fits {
                for (j, a) in acc.iter_mut().enumerate() {
                    let v = _mm512_set1_pd(value[r * nnz + j]);
                    for q in 0..2 {
                        a[q] = _mm512_add_pd(a[q], _mm512_mul_pd(v, dr[q]));
                    }
                }
                HELD
            } else {
                if held {
                    store(&acc);
                }
                0
            };
            for j in first..nnz {
                let e = r * nnz + j;
                // SAFETY: a row below din of g ([`column`]), columns half .. half + 16.
                let row = unsafe { g.add(column(index[e], din) * 32 + half) };
                let v = _mm512_set1_pd(value[e]);
                for (q, dq) in dr.iter().enumerate() {
                    unsafe {
                        let sum = _mm512_add_pd(_mm512_loadu_pd(row.add(8 * q)), _mm512_mul_pd(v, *dq));
                        _mm512_storeu_pd(row.add(8 * q), sum);
                    }
                }
            }
            if held && !fits {
                acc = std::array::from_fn(load);
            }
        }
        if held {
            store(&acc);
        }
    }
}

/// A stored column, checked to lie inside the input (the kernels read and write that row).
#[inline(always)]
fn column(index: u32, din: usize) -> usize {
    let c = index as usize;
    assert!(c < din, "a sparse column outside the input");
    c
}
