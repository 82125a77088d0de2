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
use crate::mlp::{Mlp, MlpScratch, layer_of_one_row};

/// Rows that go through a layer together (four: [`layer`] names each one's accumulator).
const ROWS: usize = 4;

impl Mlp {
    /// [`Self::forward_one`] for each of the `n` rows of `x` (`n × input`), into the rows of
    /// `out` (`n × output`): bitwise the calls row by row, four rows at a time through each
    /// layer.
    pub fn forward_rows(&self, params: &[f64], x: &[f64], n: usize, scratch: &mut MlpScratch, out: &mut [f64]) {
        let (din, dout) = (self.input_dim(), self.output_dim());
        assert!(x.len() >= n * din && out.len() >= n * dout, "forward rows: shapes");
        let mut r = 0;
        while r + ROWS <= n {
            forward_four(self, params, &x[r * din..(r + ROWS) * din], scratch, &mut out[r * dout..(r + ROWS) * dout]);
            r += ROWS;
        }
        for r in r..n {
            self.forward_one(params, &x[r * din..(r + 1) * din], scratch, &mut out[r * dout..(r + 1) * dout]);
        }
    }
}

/// `out` (`ROWS × output`) ← the network at each of the `ROWS` rows of `x` (`ROWS × input`).
#[allow(unsafe_code)]
fn forward_four(mlp: &Mlp, params: &[f64], x: &[f64], scratch: &mut MlpScratch, out: &mut [f64]) {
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

/// [`layer`] for any output width: `forward_one`'s layer, row after row.
#[inline(always)]
fn layer_any(din: usize, dout: usize, stride: usize, x: &[f64], w: &[f64], b: &[f64], y: &mut [f64]) {
    for r in 0..ROWS {
        layer_of_one_row(&x[r * stride..r * stride + din], w, b, &mut y[r * stride..r * stride + dout]);
    }
}

#[cfg(test)]
mod tests {
    use snn4hrl_core::Rng;

    use crate::{Mlp, MlpScratch};

    #[test]
    fn forward_rows_are_bitwise_forward_one_row_by_row() {
        // The SNN's shape (32 hidden, 2 out), the manager's (6 out), a wide one (64, through
        // the any-width loop) and an odd one; rows with zeros, tiny, huge and signed-zero inputs,
        // counts that leave a remainder after the groups of four.
        let shapes: [(usize, &[usize], usize); 4] =
            [(62, &[32, 32], 2), (20, &[32, 32], 6), (14, &[64, 64], 2), (3, &[5], 7)];
        for (din, hidden, dout) in shapes {
            let mlp = Mlp::new(din, hidden, dout);
            let mut rng = Rng::new(din as u64);
            let mut p = vec![0.0; mlp.param_count()];
            mlp.init(&mut rng, &mut p);
            for v in p.iter_mut() {
                *v += 0.3 * rng.normal();
            }
            for n in [1, 4, 7, 13] {
                let x: Vec<f64> = (0..n * din)
                    .map(|i| match i % 9 {
                        0 | 4 => 0.0,
                        5 => -0.0,
                        7 => rng.normal() * 1e-300,
                        8 => rng.normal() * 1e3,
                        _ => rng.normal(),
                    })
                    .collect();
                let mut s = MlpScratch::default();
                let mut rows = vec![0.0; n * dout];
                mlp.forward_rows(&p, &x, n, &mut s, &mut rows);
                let mut one = vec![0.0; n * dout];
                for r in 0..n {
                    mlp.forward_one(&p, &x[r * din..(r + 1) * din], &mut s, &mut one[r * dout..(r + 1) * dout]);
                }
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
                assert_eq!(bits(&rows), bits(&one), "{din} → {hidden:?} → {dout}, {n} rows");
            }
        }
    }
}
