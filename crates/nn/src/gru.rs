//! A gated recurrent unit that reads a window of observations, then a linear output layer: the
//! recurrent manager (issue 26, item 4; the paper's Discussion suggests "a recurrent
//! architecture at the Manager level").
//!
//! An input row is a window of `W` observation rows of width `d`, oldest first (`W·d` wide).
//! From `h_0 = 0`, step `s = 1…W` reads `x_s` (GRU of Cho et al. 2014, the reset gate applied
//! before the recurrent product):
//! * `z = σ(x W_z + h U_z + b_z)` (update gate), `r = σ(x W_r + h U_r + b_r)` (reset gate)
//! * `n = tanh(x W_n + (r ⊙ h) U_n + b_n)`
//! * `h' = (1 − z) ⊙ n + z ⊙ h = n + z ⊙ (h − n)`
//!
//! and the output is `y = h_W V + c`. Flat parameters, in order: `W_zr` (`d × 2H`, the columns of
//! `z` then `r`), `W_n` (`d × H`), `U_zr` (`H × 2H`), `U_n` (`H × H`), `b_zr` (`2H`), `b_n` (`H`),
//! `V` (`H × K`), `c` (`K`); all row-major.
//!
//! Derivatives, with `σ' = σ(1 − σ)` and `tanh' = 1 − n²`:
//! * VJP (back-propagation through the window), from `ḡ_h = ḡ_y Vᵀ` at step `W` down:
//!   `ḡ_{a_z} = ḡ_h ⊙ (h − n) ⊙ σ'(z)`, `ḡ_{a_n} = ḡ_h ⊙ (1 − z) ⊙ (1 − n²)`,
//!   `ḡ_{rh} = ḡ_{a_n} U_nᵀ`, `ḡ_{a_r} = ḡ_{rh} ⊙ h ⊙ σ'(r)`, and below
//!   `ḡ_h ← ḡ_h ⊙ z + ḡ_{rh} ⊙ r + [ḡ_{a_z} ḡ_{a_r}] U_zrᵀ`; the weights gather
//!   `xᵀ ḡ_a`, `hᵀ ḡ_{a_zr}`, `(r ⊙ h)ᵀ ḡ_{a_n}` and the biases `Σ ḡ_a`.
//! * JVP in a parameter direction (dotted), from `ḣ_0 = 0`:
//!   `ȧ_zr = x Ẇ_zr + ḃ_zr + ḣ U_zr + h U̇_zr`, `ż = σ'(z) ȧ_z`, `ṙ = σ'(r) ȧ_r`,
//!   `ȧ_n = x Ẇ_n + ḃ_n + (ṙ ⊙ h + r ⊙ ḣ) U_n + (r ⊙ h) U̇_n`, `ṅ = (1 − n²) ȧ_n`,
//!   `ḣ' = ṅ + ż ⊙ (h − n) + z ⊙ (ḣ − ṅ)`, and `ẏ = ḣ_W V + h_W V̇ + ċ`.
//!
//! Batched over rows step by step with the same matrix products as the MLP (`matmul.rs`).

use snn4hrl_core::Rng;

use crate::activation::tanh;
use crate::input::Input;
use crate::matmul::{gemm, gemm_bias};

/// Shape of a windowed GRU with a linear output; parameters are passed in as a flat slice.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Gru {
    /// Width `d` of one observation.
    step_dim: usize,
    /// Observations per input row, `W`.
    steps: usize,
    /// Units `H`.
    hidden: usize,
    /// Outputs `K`.
    output: usize,
}

/// Where each parameter block starts in the flat vector.
struct Offsets {
    w_zr: usize,
    w_n: usize,
    u_zr: usize,
    u_n: usize,
    b_zr: usize,
    b_n: usize,
    v: usize,
    c: usize,
    end: usize,
}

/// The activations of one batched forward pass, step-major (`[s][row][unit]`), kept for the
/// products.
#[derive(Clone, Debug, Default)]
pub struct GruCache {
    n: usize,
    /// `h_0 … h_W`: `(W + 1) × n × H`.
    h: Vec<f64>,
    /// Update gates `z_1 … z_W`: `W × n × H`.
    z: Vec<f64>,
    /// Reset gates: `W × n × H`.
    r: Vec<f64>,
    /// Candidates `n_1 … n_W`: `W × n × H`.
    cand: Vec<f64>,
    /// `n × K`.
    out: Vec<f64>,
}

impl GruCache {
    /// Number of rows of the last forward pass.
    pub fn rows(&self) -> usize {
        self.n
    }
    /// The network output of the last forward pass (`n × K`).
    pub fn output(&self) -> &[f64] {
        &self.out
    }
}

/// Work buffers of the products and of [`Gru::forward_one`].
#[derive(Clone, Debug, Default)]
pub struct GruScratch {
    x: Vec<f64>,
    zr: Vec<f64>,
    cand: Vec<f64>,
    rh: Vec<f64>,
    h: Vec<f64>,
    dh: Vec<f64>,
    below: Vec<f64>,
    tmp: Vec<f64>,
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

fn resized(buf: &mut Vec<f64>, len: usize) -> &mut [f64] {
    buf.resize(len, 0.0);
    &mut buf[..len]
}

impl Gru {
    /// A GRU of `hidden` units over windows of `steps` observations of width `step_dim`, with
    /// `output` linear outputs.
    pub fn new(step_dim: usize, steps: usize, hidden: usize, output: usize) -> Self {
        assert!(step_dim > 0 && steps > 0 && hidden > 0 && output > 0, "a GRU needs non-zero widths");
        Gru { step_dim, steps, hidden, output }
    }

    /// Width of one observation.
    pub fn step_dim(&self) -> usize {
        self.step_dim
    }

    /// Observations per input row.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Units.
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// Input width `W·d`.
    pub fn input_dim(&self) -> usize {
        self.steps * self.step_dim
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        self.output
    }

    fn offsets(&self) -> Offsets {
        let (d, h, k) = (self.step_dim, self.hidden, self.output);
        let w_zr = 0;
        let w_n = w_zr + d * 2 * h;
        let u_zr = w_n + d * h;
        let u_n = u_zr + h * 2 * h;
        let b_zr = u_n + h * h;
        let b_n = b_zr + 2 * h;
        let v = b_n + h;
        let c = v + h * k;
        Offsets { w_zr, w_n, u_zr, u_n, b_zr, b_n, v, c, end: c + k }
    }

    /// Number of parameters.
    pub fn param_count(&self) -> usize {
        self.offsets().end
    }

    /// The output bias `c`, within flat `params`.
    pub fn output_bias_mut<'p>(&self, params: &'p mut [f64]) -> &'p mut [f64] {
        let o = self.offsets();
        &mut params[o.c..o.end]
    }

    /// Glorot-uniform weights per block (`√(6 / (fan in + fan out))` of each gate's matrix),
    /// zero biases.
    pub fn init(&self, rng: &mut Rng, params: &mut [f64]) {
        assert_eq!(params.len(), self.param_count(), "GRU parameter count");
        let (d, h, k) = (self.step_dim, self.hidden, self.output);
        let o = self.offsets();
        let mut fill = |range: std::ops::Range<usize>, fan_in: usize, fan_out: usize| {
            let limit = (6.0 / (fan_in + fan_out) as f64).sqrt();
            for w in &mut params[range] {
                *w = rng.uniform_range(-limit, limit);
            }
        };
        fill(o.w_zr..o.w_n, d, h);
        fill(o.w_n..o.u_zr, d, h);
        fill(o.u_zr..o.u_n, h, h);
        fill(o.u_n..o.b_zr, h, h);
        fill(o.v..o.c, h, k);
        params[o.b_zr..o.v].fill(0.0);
        params[o.c..o.end].fill(0.0);
    }

    /// Observation `s` of rows `rows` of `x` (`n × W·d`), gathered into `out` (`rows × d`).
    fn gather_step(&self, x: &[f64], rows: &std::ops::Range<usize>, s: usize, out: &mut Vec<f64>) {
        let (d, width) = (self.step_dim, self.input_dim());
        out.clear();
        for r in rows.clone() {
            out.extend_from_slice(&x[r * width + s * d..r * width + (s + 1) * d]);
        }
    }

    fn dense<'a>(&self, input: Input<'a>) -> &'a [f64] {
        match input {
            Input::Dense(x) => x,
            Input::Sparse { .. } => panic!("a GRU reads dense observation windows"),
        }
    }

    /// Batched forward pass over `n` rows of `input` (`n × W·d`, dense), activations into
    /// `cache`.
    pub fn forward(&self, params: &[f64], input: Input<'_>, n: usize, cache: &mut GruCache) {
        self.forward_with(params, input, n, cache, &mut GruScratch::default());
    }

    fn forward_with(&self, params: &[f64], input: Input<'_>, n: usize, cache: &mut GruCache, s: &mut GruScratch) {
        assert_eq!(params.len(), self.param_count(), "GRU parameter count");
        let x = self.dense(input);
        assert_eq!(x.len(), n * self.input_dim(), "GRU input rows");
        let (d, h, k, steps) = (self.step_dim, self.hidden, self.output, self.steps);
        let o = self.offsets();
        cache.n = n;
        cache.h.clear();
        cache.h.resize((steps + 1) * n * h, 0.0);
        for buf in [&mut cache.z, &mut cache.r, &mut cache.cand] {
            buf.resize(steps * n * h, 0.0);
        }
        let all = 0..n;
        for step in 0..steps {
            self.gather_step(x, &all, step, &mut s.x);
            let (before, after) = cache.h.split_at_mut((step + 1) * n * h);
            let (prev, next) = (&before[step * n * h..], &mut after[..n * h]);
            let zr = resized(&mut s.zr, n * 2 * h);
            gemm_bias(n, d, 2 * h, &s.x, &params[o.w_zr..o.w_n], &params[o.b_zr..o.b_n], zr);
            gemm(n, h, 2 * h, prev, false, &params[o.u_zr..o.u_n], false, 1.0, zr);
            let (z, r) = (&mut cache.z[step * n * h..][..n * h], &mut cache.r[step * n * h..][..n * h]);
            let rh = resized(&mut s.rh, n * h);
            for row in 0..n {
                for j in 0..h {
                    let i = row * h + j;
                    z[i] = sigmoid(zr[row * 2 * h + j]);
                    r[i] = sigmoid(zr[row * 2 * h + h + j]);
                    rh[i] = r[i] * prev[i];
                }
            }
            let cand = &mut cache.cand[step * n * h..][..n * h];
            gemm_bias(n, d, h, &s.x, &params[o.w_n..o.u_zr], &params[o.b_n..o.v], cand);
            gemm(n, h, h, rh, false, &params[o.u_n..o.b_zr], false, 1.0, cand);
            for i in 0..n * h {
                cand[i] = tanh(cand[i]);
                next[i] = cand[i] + z[i] * (prev[i] - cand[i]);
            }
        }
        cache.out.resize(n * k, 0.0);
        gemm_bias(n, h, k, &cache.h[steps * n * h..], &params[o.v..o.c], &params[o.c..o.end], &mut cache.out);
    }

    /// Step `s`'s rows `rows` of a step-major cache buffer.
    fn at<'c>(buf: &'c [f64], n: usize, h: usize, s: usize, rows: &std::ops::Range<usize>) -> &'c [f64] {
        &buf[(s * n + rows.start) * h..(s * n + rows.end) * h]
    }

    /// Vector-Jacobian product over rows `rows` of the forward pass in `cache`, with `input`
    /// those rows' inputs: accumulates `(∂out/∂θ)ᵀ d_out` into `grad` (`+=`).
    #[allow(clippy::too_many_arguments)]
    pub fn vjp_rows(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &GruCache,
        rows: std::ops::Range<usize>,
        d_out: &[f64],
        grad: &mut [f64],
        s: &mut GruScratch,
    ) {
        let (m, n) = (rows.len(), cache.n);
        let (d, h, k, steps) = (self.step_dim, self.hidden, self.output, self.steps);
        assert!(rows.end <= n, "VJP rows beyond the forward pass");
        assert_eq!(d_out.len(), m * k, "VJP cotangent shape");
        assert_eq!(grad.len(), self.param_count(), "VJP gradient length");
        let x = self.dense(input);
        assert_eq!(x.len(), m * self.input_dim(), "VJP input rows");
        let o = self.offsets();
        let local = 0..m;
        // The output layer.
        let h_last = Self::at(&cache.h, n, h, steps, &rows);
        gemm(h, m, k, h_last, true, d_out, false, 1.0, &mut grad[o.v..o.c]);
        for row in d_out.chunks_exact(k) {
            for (g, v) in grad[o.c..o.end].iter_mut().zip(row) {
                *g += v;
            }
        }
        let dh = resized(&mut s.dh, m * h);
        gemm(m, k, h, d_out, false, &params[o.v..o.c], true, 0.0, dh);
        for step in (0..steps).rev() {
            let prev = Self::at(&cache.h, n, h, step, &rows);
            let (z, r, cand) = (
                Self::at(&cache.z, n, h, step, &rows),
                Self::at(&cache.r, n, h, step, &rows),
                Self::at(&cache.cand, n, h, step, &rows),
            );
            let da_zr = resized(&mut s.zr, m * 2 * h);
            let da_n = resized(&mut s.cand, m * h);
            let rh = resized(&mut s.rh, m * h);
            for row in 0..m {
                for j in 0..h {
                    let i = row * h + j;
                    da_zr[row * 2 * h + j] = s.dh[i] * (prev[i] - cand[i]) * z[i] * (1.0 - z[i]);
                    da_n[i] = s.dh[i] * (1.0 - z[i]) * (1.0 - cand[i] * cand[i]);
                    rh[i] = r[i] * prev[i];
                }
            }
            let d_rh = resized(&mut s.tmp, m * h);
            gemm(m, h, h, da_n, false, &params[o.u_n..o.b_zr], true, 0.0, d_rh);
            for row in 0..m {
                for j in 0..h {
                    let i = row * h + j;
                    da_zr[row * 2 * h + h + j] = d_rh[i] * prev[i] * r[i] * (1.0 - r[i]);
                }
            }
            // The gradient below: through z ⊙ h, through r ⊙ h, through the gates' U h.
            let below = resized(&mut s.below, m * h);
            for i in 0..m * h {
                below[i] = s.dh[i] * z[i] + d_rh[i] * r[i];
            }
            gemm(m, 2 * h, h, da_zr, false, &params[o.u_zr..o.u_n], true, 1.0, below);
            // The weights.
            self.gather_step(x, &local, step, &mut s.x);
            gemm(d, m, 2 * h, &s.x, true, da_zr, false, 1.0, &mut grad[o.w_zr..o.w_n]);
            gemm(d, m, h, &s.x, true, da_n, false, 1.0, &mut grad[o.w_n..o.u_zr]);
            gemm(h, m, 2 * h, prev, true, da_zr, false, 1.0, &mut grad[o.u_zr..o.u_n]);
            gemm(h, m, h, rh, true, da_n, false, 1.0, &mut grad[o.u_n..o.b_zr]);
            for row in 0..m {
                for (g, v) in grad[o.b_zr..o.b_n].iter_mut().zip(&da_zr[row * 2 * h..(row + 1) * 2 * h]) {
                    *g += v;
                }
                for (g, v) in grad[o.b_n..o.v].iter_mut().zip(&da_n[row * h..(row + 1) * h]) {
                    *g += v;
                }
            }
            std::mem::swap(&mut s.dh, &mut s.below);
        }
    }

    /// Jacobian-vector product over rows `rows` of the forward pass in `cache`, with `input`
    /// those rows' inputs: writes `(∂out/∂θ) v` (`rows × K`) into `d_out`.
    #[allow(clippy::too_many_arguments)]
    pub fn jvp_rows(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &GruCache,
        rows: std::ops::Range<usize>,
        v: &[f64],
        d_out: &mut [f64],
        s: &mut GruScratch,
    ) {
        let (m, n) = (rows.len(), cache.n);
        let (d, h, k, steps) = (self.step_dim, self.hidden, self.output, self.steps);
        assert!(rows.end <= n, "JVP rows beyond the forward pass");
        assert_eq!(v.len(), self.param_count(), "JVP direction length");
        assert_eq!(d_out.len(), m * k, "JVP output shape");
        let x = self.dense(input);
        assert_eq!(x.len(), m * self.input_dim(), "JVP input rows");
        let o = self.offsets();
        let local = 0..m;
        // ḣ_0 = 0.
        s.dh.clear();
        s.dh.resize(m * h, 0.0);
        for step in 0..steps {
            let prev = Self::at(&cache.h, n, h, step, &rows);
            let (z, r, cand) = (
                Self::at(&cache.z, n, h, step, &rows),
                Self::at(&cache.r, n, h, step, &rows),
                Self::at(&cache.cand, n, h, step, &rows),
            );
            self.gather_step(x, &local, step, &mut s.x);
            let a_zr = resized(&mut s.zr, m * 2 * h);
            gemm_bias(m, d, 2 * h, &s.x, &v[o.w_zr..o.w_n], &v[o.b_zr..o.b_n], a_zr);
            gemm(m, h, 2 * h, &s.dh, false, &params[o.u_zr..o.u_n], false, 1.0, a_zr);
            gemm(m, h, 2 * h, prev, false, &v[o.u_zr..o.u_n], false, 1.0, a_zr);
            // ż and ṙ in place of ȧ_z, ȧ_r; the tangent of r ⊙ h and r ⊙ h itself.
            let (rh_dot, rh) = (resized(&mut s.tmp, m * h), resized(&mut s.rh, m * h));
            for row in 0..m {
                for j in 0..h {
                    let i = row * h + j;
                    let (zi, ri) = (row * 2 * h + j, row * 2 * h + h + j);
                    a_zr[zi] *= z[i] * (1.0 - z[i]);
                    a_zr[ri] *= r[i] * (1.0 - r[i]);
                    rh_dot[i] = a_zr[ri] * prev[i] + r[i] * s.dh[i];
                    rh[i] = r[i] * prev[i];
                }
            }
            let a_n = resized(&mut s.cand, m * h);
            gemm_bias(m, d, h, &s.x, &v[o.w_n..o.u_zr], &v[o.b_n..o.v], a_n);
            gemm(m, h, h, rh_dot, false, &params[o.u_n..o.b_zr], false, 1.0, a_n);
            gemm(m, h, h, rh, false, &v[o.u_n..o.b_zr], false, 1.0, a_n);
            let next = resized(&mut s.below, m * h);
            for row in 0..m {
                for j in 0..h {
                    let i = row * h + j;
                    let n_dot = (1.0 - cand[i] * cand[i]) * a_n[i];
                    let z_dot = a_zr[row * 2 * h + j];
                    next[i] = n_dot + z_dot * (prev[i] - cand[i]) + z[i] * (s.dh[i] - n_dot);
                }
            }
            std::mem::swap(&mut s.dh, &mut s.below);
        }
        let h_last = Self::at(&cache.h, n, h, steps, &rows);
        gemm_bias(m, h, k, h_last, &v[o.v..o.c], &v[o.c..o.end], d_out);
        gemm(m, h, k, &s.dh, false, &params[o.v..o.c], false, 1.0, d_out);
    }

    /// Forward pass of one input row (sampling), in `scratch`'s memory.
    pub fn forward_one(&self, params: &[f64], x: &[f64], s: &mut GruScratch, out: &mut [f64]) {
        debug_assert_eq!(x.len(), self.input_dim());
        let (d, h, k) = (self.step_dim, self.hidden, self.output);
        let o = self.offsets();
        s.h.clear();
        s.h.resize(h, 0.0);
        for step in 0..self.steps {
            let xs = &x[step * d..(step + 1) * d];
            let zr = resized(&mut s.zr, 2 * h);
            zr.copy_from_slice(&params[o.b_zr..o.b_n]);
            add_row_times(xs, &params[o.w_zr..o.w_n], zr);
            add_row_times(&s.h, &params[o.u_zr..o.u_n], zr);
            let rh = resized(&mut s.rh, h);
            for j in 0..h {
                zr[j] = sigmoid(zr[j]);
                zr[h + j] = sigmoid(zr[h + j]);
                rh[j] = zr[h + j] * s.h[j];
            }
            let cand = resized(&mut s.cand, h);
            cand.copy_from_slice(&params[o.b_n..o.v]);
            add_row_times(xs, &params[o.w_n..o.u_zr], cand);
            add_row_times(rh, &params[o.u_n..o.b_zr], cand);
            for j in 0..h {
                let c = tanh(cand[j]);
                s.h[j] = c + zr[j] * (s.h[j] - c);
            }
        }
        out[..k].copy_from_slice(&params[o.c..o.end]);
        add_row_times(&s.h, &params[o.v..o.c], &mut out[..k]);
    }
}

/// `y += x W` for one row (`W` is `x.len() × y.len()`, row-major).
fn add_row_times(x: &[f64], w: &[f64], y: &mut [f64]) {
    let width = y.len();
    for (i, xi) in x.iter().enumerate() {
        for (yj, wj) in y.iter_mut().zip(&w[i * width..(i + 1) * width]) {
            *yj += xi * wj;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (Gru, Vec<f64>, Vec<f64>, usize) {
        let gru = Gru::new(3, 4, 5, 2);
        let mut rng = Rng::new(3);
        let mut p = vec![0.0; gru.param_count()];
        gru.init(&mut rng, &mut p);
        // Non-zero biases so their derivatives are exercised too.
        for v in p.iter_mut() {
            *v += 0.2 * rng.normal();
        }
        let n = 6;
        let x: Vec<f64> = (0..n * gru.input_dim()).map(|_| rng.normal()).collect();
        (gru, p, x, n)
    }

    fn output(gru: &Gru, p: &[f64], x: &[f64], n: usize) -> Vec<f64> {
        let mut c = GruCache::default();
        gru.forward(p, Input::Dense(x), n, &mut c);
        c.out
    }

    #[test]
    fn one_step_with_zero_recurrent_weights_is_the_gate_formula() {
        // W = 1, d = 1, H = 1, K = 1: h_1 = (1 − z) n with h_0 = 0, so y = V (1 − z) n + c.
        let gru = Gru::new(1, 1, 1, 1);
        // W_zr = [0.5, −1], W_n = 2, U = 0, b_zr = [0.1, 0], b_n = −0.3, V = 1.5, c = 0.25.
        let p = [0.5, -1.0, 2.0, 0.0, 0.0, 0.0, 0.1, 0.0, -0.3, 1.5, 0.25];
        assert_eq!(p.len(), gru.param_count());
        let x = 0.7;
        let z = 1.0 / (1.0 + (-(0.5 * x + 0.1f64)).exp());
        let n = (2.0 * x - 0.3f64).tanh();
        let want = 1.5 * (1.0 - z) * n + 0.25;
        let got = output(&gru, &p, &[x], 1)[0];
        assert!((got - want).abs() < 1e-15, "{got} {want}");
    }

    #[test]
    fn forward_one_matches_the_batched_pass() {
        let (gru, p, x, n) = setup();
        let batched = output(&gru, &p, &x, n);
        let (mut s, mut out) = (GruScratch::default(), vec![0.0; 2]);
        for r in 0..n {
            gru.forward_one(&p, &x[r * gru.input_dim()..(r + 1) * gru.input_dim()], &mut s, &mut out);
            for (a, b) in out.iter().zip(&batched[r * 2..(r + 1) * 2]) {
                assert!((a - b).abs() < 1e-13, "row {r}: {a} {b}");
            }
        }
    }

    #[test]
    fn the_products_match_finite_differences() {
        let (gru, p, x, n) = setup();
        let mut rng = Rng::new(8);
        let v: Vec<f64> = (0..p.len()).map(|_| rng.normal()).collect();
        let g: Vec<f64> = (0..n * 2).map(|_| rng.normal()).collect();
        let mut cache = GruCache::default();
        gru.forward(&p, Input::Dense(&x), n, &mut cache);
        let mut s = GruScratch::default();
        let mut jv = vec![0.0; n * 2];
        gru.jvp_rows(&p, Input::Dense(&x), &cache, 0..n, &v, &mut jv, &mut s);
        // Central differences of the output along v.
        let eps = 1e-6;
        let shifted = |sign: f64| {
            let q: Vec<f64> = p.iter().zip(&v).map(|(a, b)| a + sign * eps * b).collect();
            output(&gru, &q, &x, n)
        };
        let (plus, minus) = (shifted(1.0), shifted(-1.0));
        for i in 0..n * 2 {
            let fd = (plus[i] - minus[i]) / (2.0 * eps);
            assert!((fd - jv[i]).abs() < 1e-7 * (1.0 + fd.abs()), "JVP {i}: {fd} {}", jv[i]);
        }
        // The VJP is the JVP's adjoint: ⟨g, J v⟩ = ⟨Jᵀ g, v⟩; and each coordinate by differences.
        let mut jt = vec![0.0; p.len()];
        gru.vjp_rows(&p, Input::Dense(&x), &cache, 0..n, &g, &mut jt, &mut s);
        let lhs: f64 = g.iter().zip(&jv).map(|(a, b)| a * b).sum();
        let rhs: f64 = jt.iter().zip(&v).map(|(a, b)| a * b).sum();
        assert!((lhs - rhs).abs() < 1e-12 * (1.0 + lhs.abs()), "{lhs} {rhs}");
        let objective = |q: &[f64]| -> f64 { output(&gru, q, &x, n).iter().zip(&g).map(|(a, b)| a * b).sum() };
        for i in 0..p.len() {
            let (mut up, mut down) = (p.clone(), p.clone());
            up[i] += eps;
            down[i] -= eps;
            let fd = (objective(&up) - objective(&down)) / (2.0 * eps);
            assert!((fd - jt[i]).abs() < 1e-7 * (1.0 + fd.abs()), "VJP parameter {i}: {fd} {}", jt[i]);
        }
    }

    #[test]
    fn row_blocks_give_the_rows_of_the_whole_pass() {
        let (gru, p, x, n) = setup();
        let mut rng = Rng::new(9);
        let v: Vec<f64> = (0..p.len()).map(|_| rng.normal()).collect();
        let g: Vec<f64> = (0..n * 2).map(|_| rng.normal()).collect();
        let mut cache = GruCache::default();
        gru.forward(&p, Input::Dense(&x), n, &mut cache);
        let mut s = GruScratch::default();
        let (mut whole, mut blocks) = (vec![0.0; n * 2], vec![0.0; n * 2]);
        gru.jvp_rows(&p, Input::Dense(&x), &cache, 0..n, &v, &mut whole, &mut s);
        let w = gru.input_dim();
        gru.jvp_rows(&p, Input::Dense(&x[..2 * w]), &cache, 0..2, &v, &mut blocks[..4], &mut s);
        gru.jvp_rows(&p, Input::Dense(&x[2 * w..]), &cache, 2..n, &v, &mut blocks[4..], &mut s);
        assert!(whole.iter().zip(&blocks).all(|(a, b)| (a - b).abs() < 1e-14));
        let (mut g_whole, mut g_blocks) = (vec![0.0; p.len()], vec![0.0; p.len()]);
        gru.vjp_rows(&p, Input::Dense(&x), &cache, 0..n, &g, &mut g_whole, &mut s);
        gru.vjp_rows(&p, Input::Dense(&x[..2 * w]), &cache, 0..2, &g[..4], &mut g_blocks, &mut s);
        gru.vjp_rows(&p, Input::Dense(&x[2 * w..]), &cache, 2..n, &g[4..], &mut g_blocks, &mut s);
        assert!(g_whole.iter().zip(&g_blocks).all(|(a, b)| (a - b).abs() < 1e-13));
    }

    #[test]
    fn an_early_observation_reaches_the_output() {
        // What the window's first observation showed changes the output (the memory works).
        let (gru, p, mut x, n) = setup();
        let before = output(&gru, &p, &x, n);
        x[0] += 1.0;
        let after = output(&gru, &p, &x, n);
        assert!((before[0] - after[0]).abs() > 1e-6 && before[2..] == after[2..]);
    }
}
