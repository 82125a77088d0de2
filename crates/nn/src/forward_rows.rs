//! The sampler's forward pass for the rows of several environments at once, bitwise
//! [`Mlp::forward_one`] on each row.
//!
//! Row by row, a layer's output is `y = b`, then `y += x_i · W_i` for each input `i` in order
//! whose value is not zero (a multiply, then an add: no fused multiply-add). A single row's sums
//! wait on each other, input after input. Here four rows go through each layer together, their
//! accumulators in registers for the widths these networks have (32 hidden, 2 or 6 out), so the
//! four chains overlap; each element still takes its terms in its row's order. The loops are
//! compiled for AVX2 where the CPU has it: wider registers, the same operations. (An AVX-512
//! compilation was slower: 554 against 504 ns per row of the SNN, four rows at a time.)

use crate::activation::tanh;
use crate::mlp::{Mlp, MlpScratch};

/// Rows that go through a layer together (four: [`layer`] names each one's accumulator).
pub(crate) const ROWS: usize = 4;

/// `out` (`ROWS × output`) ← the network at each of the `ROWS` rows of `x` (`ROWS × input`).
#[allow(unsafe_code)]
pub(crate) fn forward_four(mlp: &Mlp, params: &[f64], x: &[f64], scratch: &mut MlpScratch, out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU reports AVX2.
            return unsafe { forward_four_avx2(mlp, params, x, scratch, out) };
        }
    }
    forward_four_portable(mlp, params, x, scratch, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn forward_four_avx2(mlp: &Mlp, params: &[f64], x: &[f64], scratch: &mut MlpScratch, out: &mut [f64]) {
    forward_four_portable(mlp, params, x, scratch, out)
}

#[inline(always)]
fn forward_four_portable(mlp: &Mlp, params: &[f64], x: &[f64], scratch: &mut MlpScratch, out: &mut [f64]) {
    let sizes = mlp.sizes();
    let (din, dout) = (mlp.input_dim(), mlp.output_dim());
    assert_eq!(params.len(), mlp.param_count(), "MLP parameter count");
    assert!(x.len() == ROWS * din && out.len() == ROWS * dout, "forward rows: shapes");
    let stride = *sizes.iter().max().expect("non-empty");
    let (cur, next) = scratch.pair();
    cur.resize(ROWS * stride, 0.0);
    next.resize(ROWS * stride, 0.0);
    for r in 0..ROWS {
        cur[r * stride..r * stride + din].copy_from_slice(&x[r * din..(r + 1) * din]);
    }
    let layers = sizes.len() - 1;
    for l in 0..layers {
        let (w, b) = mlp.layer(params, l);
        let (i, o) = (sizes[l], sizes[l + 1]);
        match o {
            32 => layer::<32>(i, stride, cur, w, b, next),
            2 => layer::<2>(i, stride, cur, w, b, next),
            6 => layer::<6>(i, stride, cur, w, b, next),
            _ => layer_any(i, o, stride, cur, w, b, next),
        }
        if l + 1 < layers {
            for r in 0..ROWS {
                for v in &mut next[r * stride..r * stride + o] {
                    *v = tanh(*v);
                }
            }
        }
        std::mem::swap(cur, next);
    }
    for r in 0..ROWS {
        out[r * dout..(r + 1) * dout].copy_from_slice(&cur[r * stride..r * stride + dout]);
    }
}

/// One layer of output width `O` for the rows of `x` (row `r` at `r · stride`), into `y`. Each
/// row's accumulator is its own variable, so that all four stay in registers.
#[inline(always)]
fn layer<const O: usize>(din: usize, stride: usize, x: &[f64], w: &[f64], b: &[f64], y: &mut [f64]) {
    #[inline(always)]
    fn add<const O: usize>(acc: &mut [f64; O], xi: f64, wi: &[f64; O]) {
        if xi != 0.0 {
            for j in 0..O {
                acc[j] += xi * wi[j];
            }
        }
    }
    let b: &[f64; O] = b.try_into().expect("a bias of the layer's width");
    let (mut a0, mut a1, mut a2, mut a3) = (*b, *b, *b, *b);
    let (x0, x1, x2, x3) =
        (&x[..din], &x[stride..stride + din], &x[2 * stride..2 * stride + din], &x[3 * stride..3 * stride + din]);
    for i in 0..din {
        let wi: &[f64; O] = w[i * O..(i + 1) * O].try_into().expect("a row of the weights");
        add(&mut a0, x0[i], wi);
        add(&mut a1, x1[i], wi);
        add(&mut a2, x2[i], wi);
        add(&mut a3, x3[i], wi);
    }
    for (r, acc) in [a0, a1, a2, a3].iter().enumerate() {
        y[r * stride..r * stride + O].copy_from_slice(acc);
    }
}

/// [`layer`] for any output width, row after row.
#[inline(always)]
fn layer_any(din: usize, dout: usize, stride: usize, x: &[f64], w: &[f64], b: &[f64], y: &mut [f64]) {
    for r in 0..ROWS {
        let yr = &mut y[r * stride..r * stride + dout];
        yr.copy_from_slice(b);
        for i in 0..din {
            let xi = x[r * stride + i];
            if xi != 0.0 {
                for (yj, wj) in yr.iter_mut().zip(&w[i * dout..(i + 1) * dout]) {
                    *yj += xi * wj;
                }
            }
        }
    }
}
