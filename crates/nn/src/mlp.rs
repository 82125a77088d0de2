//! Multi-layer perceptron with tanh hidden layers and a linear output layer.
//!
//! Layer `l` maps `x_l (n × d_l)` to `x_{l+1} = f_l(x_l · W_l + b_l)` with `f = tanh` for hidden
//! layers and the identity for the output. Parameter layout in the flat vector, layer by layer:
//! `W_l` row-major `d_l × d_{l+1}`, then `b_l` (`d_{l+1}`).
//!
//! Derivatives (`y = x W + b`, `h = tanh(y)`, `dh/dy = 1 − h²`):
//! * VJP, given `ḡ = ∂L/∂out`: `δ_L = ḡ`; for each layer from the top, `∂L/∂W = xᵀ δ`,
//!   `∂L/∂b = Σ_rows δ`, `δ_below = (δ Wᵀ) ⊙ (1 − x²)`.
//! * JVP in parameter direction `v = (dW_l, db_l)`: `ẋ_0 = 0`,
//!   `ẏ = ẋ W + x dW + db`, `ẋ_{l+1} = ẏ ⊙ (1 − x_{l+1}²)` (identity on the output).
//!
//! The first layer also takes [`Input::Sparse`] rows, multiplied entry by entry (32 wide, by the
//! kernels of `sparse32.rs` where the CPU has them: AVX-512, or AVX2);
//! every other product is a dense GEMM with `matrixmultiply`'s numbers (`matmul.rs`). Every path
//! gives bitwise the same results. The batched passes are compiled twice, the second time with
//! AVX2 for the CPUs that have it: the same operations in the same order (Rust fuses no multiply
//! and add on its own), four doubles at a time instead of two.

use snn4hrl_core::Rng;

use crate::activation::tanh;
use crate::input::Input;
use crate::matmul::{gemm, gemm_bias};

/// `pub fn $name(&self, args)` that runs `$portable`, the body, compiled with AVX2 where the CPU
/// has it (`$avx2`, the same operations four doubles at a time: Rust fuses no multiply and add
/// on its own, so the numbers are bitwise the same), else as it is. `$portable` must be
/// `#[inline(always)]`, so that each caller compiles the body in.
macro_rules! compiled_twice {
    ($(#[$doc:meta])* pub fn $name:ident / $avx2:ident / $portable:ident ($($arg:ident: $ty:ty),* $(,)?)) => {
        $(#[$doc])*
        #[allow(clippy::too_many_arguments)]
        pub fn $name(&self, $($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU reports AVX2.
                #[allow(unsafe_code)]
                return unsafe { self.$avx2($($arg),*) };
            }
            self.$portable($($arg),*)
        }

        /// The body compiled with AVX2.
        ///
        /// # Safety
        /// The CPU must have AVX2.
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        #[allow(unsafe_code, clippy::too_many_arguments)]
        unsafe fn $avx2(&self, $($arg: $ty),*) {
            self.$portable($($arg),*)
        }
    };
}

/// Shape of an MLP; parameters are passed in as a flat slice.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mlp {
    sizes: Vec<usize>,
    /// Offset of `W_l` in the flat parameters; `b_l` follows it.
    offsets: Vec<usize>,
    n_params: usize,
}

/// Activations of one batched forward pass, kept for [`Mlp::vjp`] and [`Mlp::jvp`].
#[derive(Clone, Debug, Default)]
pub struct MlpCache {
    n: usize,
    /// `acts[l]` is the output of layer `l` (`n × d_{l+1}`); the last is the network output.
    acts: Vec<Vec<f64>>,
}

impl MlpCache {
    /// Number of rows of the last forward pass.
    pub fn rows(&self) -> usize {
        self.n
    }
    /// The network output of the last forward pass (`n × d_out`).
    pub fn output(&self) -> &[f64] {
        self.acts.last().map(|a| a.as_slice()).unwrap_or(&[])
    }

    /// Rows `rows` of layer `l`'s output.
    fn act(&self, l: usize, rows: &std::ops::Range<usize>) -> &[f64] {
        let width = self.acts[l].len() / self.n.max(1);
        &self.acts[l][rows.start * width..rows.end * width]
    }
}

/// Work buffers for [`Mlp::vjp`], [`Mlp::jvp`] and [`Mlp::forward_one`], reused across calls.
#[derive(Clone, Debug, Default)]
pub struct MlpScratch {
    a: Vec<f64>,
    b: Vec<f64>,
}

impl MlpScratch {
    /// Both buffers.
    pub(crate) fn pair(&mut self) -> (&mut Vec<f64>, &mut Vec<f64>) {
        (&mut self.a, &mut self.b)
    }
}

impl Mlp {
    /// An MLP `input → hidden[0] → … → output`.
    pub fn new(input: usize, hidden: &[usize], output: usize) -> Self {
        let mut sizes = vec![input];
        sizes.extend_from_slice(hidden);
        sizes.push(output);
        let mut offsets = Vec::with_capacity(sizes.len() - 1);
        let mut n = 0;
        for w in sizes.windows(2) {
            offsets.push(n);
            n += w[0] * w[1] + w[1];
        }
        Mlp { sizes, offsets, n_params: n }
    }

    /// Layer widths, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        *self.sizes.last().expect("an MLP has an output layer")
    }

    /// Number of parameters.
    pub fn param_count(&self) -> usize {
        self.n_params
    }

    fn layers(&self) -> usize {
        self.sizes.len() - 1
    }

    fn max_width(&self) -> usize {
        *self.sizes.iter().max().expect("non-empty")
    }

    /// `(W_l, b_l)` views of the flat parameters.
    /// Layer `l`'s weights (`d_l × d_{l+1}`, row-major) and bias.
    pub(crate) fn layer<'p>(&self, params: &'p [f64], l: usize) -> (&'p [f64], &'p [f64]) {
        let (din, dout) = (self.sizes[l], self.sizes[l + 1]);
        let o = self.offsets[l];
        (&params[o..o + din * dout], &params[o + din * dout..o + din * dout + dout])
    }

    /// The output layer's bias, within flat `params`.
    pub fn output_bias_mut<'p>(&self, params: &'p mut [f64]) -> &'p mut [f64] {
        let l = self.layers() - 1;
        let (din, dout) = (self.sizes[l], self.sizes[l + 1]);
        let o = self.offsets[l] + din * dout;
        &mut params[o..o + dout]
    }

    /// The output layer's weights and bias, within flat `params`.
    pub fn output_layer_mut<'p>(&self, params: &'p mut [f64]) -> &'p mut [f64] {
        let o = self.offsets[self.layers() - 1];
        &mut params[o..self.n_params]
    }

    /// Glorot-uniform weights `U(±√(6/(fan_in+fan_out)))`, zero biases (SPEC §3).
    pub fn init(&self, rng: &mut Rng, params: &mut [f64]) {
        assert_eq!(params.len(), self.n_params);
        for l in 0..self.layers() {
            let (din, dout) = (self.sizes[l], self.sizes[l + 1]);
            let limit = (6.0 / (din + dout) as f64).sqrt();
            let o = self.offsets[l];
            for w in &mut params[o..o + din * dout] {
                *w = rng.uniform_range(-limit, limit);
            }
            params[o + din * dout..o + din * dout + dout].fill(0.0);
        }
    }

    compiled_twice! {
        /// Batched forward pass over `n` rows of `input` (`n × d_in`), activations into `cache`.
        pub fn forward / forward_avx2 / forward_portable
            (params: &[f64], input: Input<'_>, n: usize, cache: &mut MlpCache)
    }

    #[inline(always)]
    fn forward_portable(&self, params: &[f64], input: Input<'_>, n: usize, cache: &mut MlpCache) {
        assert_eq!(params.len(), self.n_params, "MLP parameter count");
        assert_eq!(input.len(self.input_dim()), n, "MLP input rows");
        cache.n = n;
        cache.acts.resize_with(self.layers(), Vec::new);
        for l in 0..self.layers() {
            let (din, dout) = (self.sizes[l], self.sizes[l + 1]);
            let (w, b) = self.layer(params, l);
            let (below, rest) = cache.acts.split_at_mut(l);
            let y = &mut rest[0];
            y.resize(n * dout, 0.0);
            let x = if l == 0 { input } else { Input::Dense(&below[l - 1]) };
            bias_plus_times_weights(x, n, din, dout, b, w, y);
            if l + 1 < self.layers() {
                for v in y.iter_mut() {
                    *v = tanh(*v);
                }
            }
        }
    }

    /// Vector-Jacobian product: accumulates `(∂out/∂θ)ᵀ d_out` into `grad` (`+=`).
    /// `input` and `cache` must be those of the forward pass at `params`.
    pub fn vjp(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &MlpCache,
        d_out: &[f64],
        grad: &mut [f64],
        scratch: &mut MlpScratch,
    ) {
        self.vjp_rows(params, input, cache, 0..cache.n, d_out, grad, scratch);
    }

    compiled_twice! {
        /// [`Mlp::vjp`] over rows `rows` of the forward pass in `cache` only, with `input` those
        /// rows' inputs. Blocks of rows taken in order, each a multiple of 256 rows long but the last,
        /// accumulate bitwise as one call over all of them: the weight gradients sum the rows in
        /// blocks of 256 from the first (`matrixmultiply`'s inner blocks, and the kernels that
        /// reproduce them), and the rest row by row.
        pub fn vjp_rows / vjp_rows_avx2 / vjp_rows_portable
            (
            params: &[f64],
            input: Input<'_>,
            cache: &MlpCache,
            rows: std::ops::Range<usize>,
            d_out: &[f64],
            grad: &mut [f64],
            scratch: &mut MlpScratch,
            )
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn vjp_rows_portable(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &MlpCache,
        rows: std::ops::Range<usize>,
        d_out: &[f64],
        grad: &mut [f64],
        scratch: &mut MlpScratch,
    ) {
        let n = rows.len();
        assert!(rows.end <= cache.n, "VJP rows beyond the forward pass");
        assert_eq!(d_out.len(), n * self.output_dim(), "VJP cotangent shape");
        assert_eq!(grad.len(), self.n_params, "VJP gradient length");
        let MlpScratch { a: delta, b: below_delta } = scratch;
        delta.clear();
        delta.extend_from_slice(d_out);
        for l in (0..self.layers()).rev() {
            let (din, dout) = (self.sizes[l], self.sizes[l + 1]);
            let o = self.offsets[l];
            let (gw, gb) = grad[o..o + din * dout + dout].split_at_mut(din * dout);
            let x = if l == 0 { input } else { Input::Dense(cache.act(l - 1, &rows)) };
            match x {
                #[cfg(target_arch = "x86_64")]
                Input::Sparse { nnz, index, value } if dout == 32 && crate::sparse32::available() => {
                    crate::sparse32::add_sparse_transposed_times(n, nnz, index, value, din, delta, gw)
                }
                x => add_transposed_times(x, n, din, dout, delta, gw),
            }
            for row in delta.chunks_exact(dout) {
                for (g, d) in gb.iter_mut().zip(row) {
                    *g += d;
                }
            }
            if l > 0 {
                let (w, _) = self.layer(params, l);
                below_delta.resize(n * din, 0.0);
                gemm(n, dout, din, delta, false, w, true, 0.0, below_delta);
                for (d, h) in below_delta.iter_mut().zip(cache.act(l - 1, &rows)) {
                    *d *= 1.0 - h * h;
                }
                std::mem::swap(delta, below_delta);
            }
        }
    }

    /// Jacobian-vector product: writes `(∂out/∂θ) v` (`n × d_out`) into `d_out`.
    /// `input` and `cache` must be those of the forward pass at `params`.
    pub fn jvp(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &MlpCache,
        v: &[f64],
        d_out: &mut [f64],
        scratch: &mut MlpScratch,
    ) {
        self.jvp_rows(params, input, cache, 0..cache.n, v, d_out, scratch);
    }

    compiled_twice! {
        /// [`Mlp::jvp`] over rows `rows` of the forward pass in `cache` only, with `input` those
        /// rows' inputs; each row's tangent is its own, so blocks give bitwise one call's rows.
        pub fn jvp_rows / jvp_rows_avx2 / jvp_rows_portable
            (
            params: &[f64],
            input: Input<'_>,
            cache: &MlpCache,
            rows: std::ops::Range<usize>,
            v: &[f64],
            d_out: &mut [f64],
            scratch: &mut MlpScratch,
            )
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn jvp_rows_portable(
        &self,
        params: &[f64],
        input: Input<'_>,
        cache: &MlpCache,
        rows: std::ops::Range<usize>,
        v: &[f64],
        d_out: &mut [f64],
        scratch: &mut MlpScratch,
    ) {
        let n = rows.len();
        assert!(rows.end <= cache.n, "JVP rows beyond the forward pass");
        assert_eq!(v.len(), self.n_params, "JVP direction length");
        assert_eq!(d_out.len(), n * self.output_dim(), "JVP output shape");
        let MlpScratch { a: tangent, b: next } = scratch;
        for l in 0..self.layers() {
            let (din, dout) = (self.sizes[l], self.sizes[l + 1]);
            let (w, _) = self.layer(params, l);
            let (dw, db) = self.layer(v, l);
            next.resize(n * dout, 0.0);
            let x = if l == 0 { input } else { Input::Dense(cache.act(l - 1, &rows)) };
            bias_plus_times_weights(x, n, din, dout, db, dw, next);
            if l > 0 {
                gemm(n, din, dout, tangent, false, w, false, 1.0, next);
            }
            if l + 1 < self.layers() {
                for (t, h) in next.iter_mut().zip(cache.act(l, &rows)) {
                    *t *= 1.0 - h * h;
                }
            }
            std::mem::swap(tangent, next);
        }
        d_out.copy_from_slice(&tangent[..n * self.output_dim()]);
    }

    /// Vector-Jacobian product in the input: writes `(∂out/∂x)ᵀ d_out` (`n × d_in`) into
    /// `d_input`, back-propagating as [`Mlp::vjp`] does and then through the first layer's
    /// weights, `δ_0 W_0ᵀ`. `cache` must be the forward pass at `params`.
    pub fn input_vjp(
        &self,
        params: &[f64],
        cache: &MlpCache,
        d_out: &[f64],
        d_input: &mut [f64],
        scratch: &mut MlpScratch,
    ) {
        let n = cache.n;
        assert_eq!(d_out.len(), n * self.output_dim(), "VJP cotangent shape");
        assert_eq!(d_input.len(), n * self.input_dim(), "input cotangent shape");
        let MlpScratch { a: delta, b: below_delta } = scratch;
        delta.clear();
        delta.extend_from_slice(d_out);
        for l in (1..self.layers()).rev() {
            let (din, dout) = (self.sizes[l], self.sizes[l + 1]);
            let (w, _) = self.layer(params, l);
            below_delta.resize(n * din, 0.0);
            gemm(n, dout, din, delta, false, w, true, 0.0, below_delta);
            for (d, h) in below_delta.iter_mut().zip(cache.act(l - 1, &(0..n))) {
                *d *= 1.0 - h * h;
            }
            std::mem::swap(delta, below_delta);
        }
        let (w, _) = self.layer(params, 0);
        gemm(n, self.sizes[1], self.sizes[0], delta, false, w, true, 0.0, d_input);
    }

    /// Forward pass of one input row without allocation (sampling hot path).
    pub fn forward_one(&self, params: &[f64], x: &[f64], scratch: &mut MlpScratch, out: &mut [f64]) {
        debug_assert_eq!(x.len(), self.input_dim());
        let width = self.max_width();
        let MlpScratch { a: cur, b: next } = scratch;
        cur.resize(width, 0.0);
        next.resize(width, 0.0);
        cur[..x.len()].copy_from_slice(x);
        for l in 0..self.layers() {
            let (din, dout) = (self.sizes[l], self.sizes[l + 1]);
            let (w, b) = self.layer(params, l);
            let y = &mut next[..dout];
            layer_of_one_row(&cur[..din], w, b, y);
            if l + 1 < self.layers() {
                for v in y.iter_mut() {
                    *v = tanh(*v);
                }
            }
            std::mem::swap(cur, next);
        }
        out.copy_from_slice(&cur[..self.output_dim()]);
    }
}

/// One layer of [`Mlp::forward_one`]: `y = b`, then `y += x_i · W_i` for each input `i` in
/// order whose value is not zero (`W` is `x.len() × y.len()`, row-major).
#[inline(always)]
pub(crate) fn layer_of_one_row(x: &[f64], w: &[f64], b: &[f64], y: &mut [f64]) {
    let dout = y.len();
    y.copy_from_slice(b);
    for (i, &xi) in x.iter().enumerate() {
        // Most of an SNN's input is zeros (the bilinear block of the other latents); a zero
        // adds nothing (at most the sign of an exact zero sum).
        if xi == 0.0 {
            continue;
        }
        for (yj, wj) in y.iter_mut().zip(&w[i * dout..(i + 1) * dout]) {
            *yj += xi * wj;
        }
    }
}

/// `y = b + x · w` for `n` input rows (`b` in every row, `w` is `din × dout`): bitwise `b`
/// copied into every row, then [`times_weights`].
#[inline(always)]
fn bias_plus_times_weights(x: Input<'_>, n: usize, din: usize, dout: usize, b: &[f64], w: &[f64], y: &mut [f64]) {
    match x {
        Input::Dense(x) => gemm_bias(n, din, dout, x, w, b, y),
        #[cfg(target_arch = "x86_64")]
        Input::Sparse { nnz, index, value } if dout == 32 && crate::sparse32::available() => {
            crate::sparse32::bias_plus_sparse_times(n, nnz, index, value, din, b, w, y)
        }
        sparse => {
            for row in y.chunks_exact_mut(dout) {
                row.copy_from_slice(b);
            }
            times_weights(sparse, n, din, dout, w, y);
        }
    }
}

/// `y += x · w` for `n` input rows (`w` is `din × dout`).
#[inline(always)]
fn times_weights(x: Input<'_>, n: usize, din: usize, dout: usize, w: &[f64], y: &mut [f64]) {
    match x {
        Input::Dense(x) => gemm(n, din, dout, x, false, w, false, 1.0, y),
        Input::Sparse { nnz, index, value } => {
            for r in 0..n {
                let yr = &mut y[r * dout..(r + 1) * dout];
                for j in r * nnz..(r + 1) * nnz {
                    let (c, v) = (index[j] as usize, value[j]);
                    for (yk, wk) in yr.iter_mut().zip(&w[c * dout..(c + 1) * dout]) {
                        *yk += v * wk;
                    }
                }
            }
        }
    }
}

/// `g += xᵀ · delta` for `n` input rows (`g` is `din × dout`).
#[inline(always)]
fn add_transposed_times(x: Input<'_>, n: usize, din: usize, dout: usize, delta: &[f64], g: &mut [f64]) {
    match x {
        Input::Dense(x) => gemm(din, n, dout, x, true, delta, false, 1.0, g),
        Input::Sparse { nnz, index, value } => {
            for r in 0..n {
                let dr = &delta[r * dout..(r + 1) * dout];
                for j in r * nnz..(r + 1) * nnz {
                    let (c, v) = (index[j] as usize, value[j]);
                    for (gk, dk) in g[c * dout..(c + 1) * dout].iter_mut().zip(dr) {
                        *gk += v * dk;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (Mlp, Vec<f64>, Vec<f64>, usize) {
        let mlp = Mlp::new(4, &[5, 3], 2);
        let mut rng = Rng::new(1);
        let mut p = vec![0.0; mlp.param_count()];
        mlp.init(&mut rng, &mut p);
        // Non-zero biases so their derivatives are exercised too.
        for v in p.iter_mut() {
            *v += 0.1 * rng.normal();
        }
        let n = 7;
        let x: Vec<f64> = (0..n * 4).map(|_| rng.normal()).collect();
        (mlp, p, x, n)
    }

    #[test]
    fn sparse_input_matches_dense() {
        // Rows stored with 3 entries each, one column repeated (entries add): the dense row is
        // the sum of the stored entries at their columns.
        let (mlp, p, _, _) = setup();
        let n = 5;
        let nnz = 3;
        let mut rng = Rng::new(6);
        let index: Vec<u32> = (0..n * nnz).map(|j| [0u32, 2, 2, 3, 1][j % 5]).collect();
        let value: Vec<f64> = (0..n * nnz).map(|_| rng.normal()).collect();
        let mut dense = vec![0.0; n * 4];
        for r in 0..n {
            for j in 0..nnz {
                dense[r * 4 + index[r * nnz + j] as usize] += value[r * nnz + j];
            }
        }
        let sparse = Input::Sparse { nnz, index: &index, value: &value };
        let (mut cd, mut cs) = (MlpCache::default(), MlpCache::default());
        mlp.forward(&p, Input::Dense(&dense), n, &mut cd);
        mlp.forward(&p, sparse, n, &mut cs);
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-13);
        assert!(close(cd.output(), cs.output()));
        let g: Vec<f64> = (0..n * 2).map(|_| rng.normal()).collect();
        let v: Vec<f64> = (0..p.len()).map(|_| rng.normal()).collect();
        let mut s = MlpScratch::default();
        let (mut gd, mut gs) = (vec![0.0; p.len()], vec![0.0; p.len()]);
        mlp.vjp(&p, Input::Dense(&dense), &cd, &g, &mut gd, &mut s);
        mlp.vjp(&p, sparse, &cs, &g, &mut gs, &mut s);
        assert!(close(&gd, &gs));
        let (mut jd, mut js) = (vec![0.0; n * 2], vec![0.0; n * 2]);
        mlp.jvp(&p, Input::Dense(&dense), &cd, &v, &mut jd, &mut s);
        mlp.jvp(&p, sparse, &cs, &v, &mut js, &mut s);
        assert!(close(&jd, &js));
    }

    #[test]
    fn the_sparse_kernels_give_bitwise_the_portable_numbers() {
        // The bilinear Swimmer input (62 wide, 17 entries a row) into 32 units, an odd number of
        // rows (the kernel takes two at a time), values over many magnitudes with exact zeros.
        let policy = crate::GaussianPolicy::new(crate::PolicySpec {
            obs_dim: 8,
            action_dim: 2,
            hidden: vec![32, 32],
            latent_dim: 6,
            integration: crate::LatentIntegration::Bilinear,
        });
        let mut rng = Rng::new(23);
        let mut awkward = |len: usize| -> Vec<f64> {
            (0..len)
                .map(|i| if i % 7 == 2 { 0.0 } else { rng.normal() * 10f64.powi(rng.below(9) as i32 - 4) })
                .collect()
        };
        let n = 257;
        let obs = awkward(n * 8);
        let (w, b) = (awkward(62 * 32), awkward(32));
        let latents: Vec<usize> = (0..n).map(|r| (r * 5 + r / 3) % 6).collect();
        let mut rows = crate::SparseRows::default();
        policy.build_sparse_inputs(&obs, &latents, &mut rows);
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        // Forward / JVP: the kernel (taken for 32 wide on this CPU) against bias rows + the loop.
        let mut ours = vec![0.0; n * 32];
        bias_plus_times_weights(rows.view(), n, 62, 32, &b, &w, &mut ours);
        let mut portable: Vec<f64> = (0..n * 32).map(|i| b[i % 32]).collect();
        times_weights(rows.view(), n, 62, 32, &w, &mut portable);
        assert_eq!(bits(&ours), bits(&portable));
        // The AVX2 forward kernel, which a CPU with AVX-512 does not take on its own.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            let Input::Sparse { nnz, index, value } = rows.view() else { unreachable!() };
            let mut avx2 = vec![0.0; n * 32];
            crate::sparse32::bias_plus_sparse_times_avx2(n, nnz, index, value, 62, &b, &w, &mut avx2);
            assert_eq!(bits(&avx2), bits(&portable));
        }
        // VJP: the weight gradient accumulated onto a non-zero start, by the kernel this CPU
        // takes and by the AVX2 one, which a CPU with AVX-512 does not take on its own.
        #[cfg(target_arch = "x86_64")]
        {
            type Kernel = fn(usize, usize, &[u32], &[f64], usize, &[f64], &mut [f64]);
            let mut kernels: Vec<(&str, Kernel)> = Vec::new();
            if crate::sparse32::available() {
                kernels.push(("this CPU's", crate::sparse32::add_sparse_transposed_times));
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                kernels.push(("AVX2", crate::sparse32::add_sparse_transposed_times_avx2));
            }
            let Input::Sparse { nnz, index, value } = rows.view() else { unreachable!() };
            // Rows that break the observation-first layout, among rows that keep it: an entry
            // back at a leading column, a leading column out of place, a repeated column.
            let mut broken = index.to_vec();
            for (r, row) in broken.chunks_exact_mut(nnz).enumerate() {
                match r % 5 {
                    1 => row[nnz - 1] = 3,
                    2 => row.swap(0, 1),
                    3 => row[4] = row[9],
                    _ => {}
                }
            }
            // A flat policy's rows (every entry at its own column, 48 of them: the Maze 0 CoM
            // baseline's width), and the same with one late entry back at column 40 in one row.
            let flat = crate::GaussianPolicy::new(crate::PolicySpec {
                obs_dim: 48,
                action_dim: 2,
                hidden: vec![32, 32],
                latent_dim: 0,
                integration: crate::LatentIntegration::None,
            });
            let mut flat_rows = crate::SparseRows::default();
            flat.build_sparse_inputs(&awkward(n * 48), &vec![0; n], &mut flat_rows);
            let mut flat_cut = flat_rows.index.clone();
            flat_cut[100 * 48 + 45] = 40;
            // (name, columns, values, entries per row, input width)
            type Case<'a> = (&'a str, &'a [u32], &'a [f64], usize, usize);
            let cases: [Case; 4] = [
                ("bilinear", index, value, nnz, 62),
                ("broken", &broken, value, nnz, 62),
                ("flat", &flat_rows.index, &flat_rows.value, 48, 48),
                ("flat, cut", &flat_cut, &flat_rows.value, 48, 48),
            ];
            let delta = awkward(n * 32);
            for (name, kernel) in &kernels {
                for &(case, index, value, nnz, din) in &cases {
                    let g0 = awkward(din * 32);
                    let (mut ours, mut portable) = (g0.clone(), g0.clone());
                    kernel(n, nnz, index, value, din, &delta, &mut ours);
                    add_transposed_times(Input::Sparse { nnz, index, value }, n, din, 32, &delta, &mut portable);
                    assert_eq!(bits(&ours), bits(&portable), "{name} kernel, {case} rows");
                    assert_ne!(bits(&ours), bits(&g0), "the gradient moved");
                }
            }
        }
    }

    #[test]
    fn products_over_blocks_of_rows_are_bitwise_the_whole_batch() {
        // The bilinear SNN (sparse input) and a dense net the width of the Maze 0 CoM baseline,
        // 1,500 rows: the VJP accumulated block by block (512 rows, the last shorter) and the
        // JVP block by block against one call over all rows. Blocks of 300 rows, which cut the
        // 256-row sums elsewhere, do change the dense net's weight gradient.
        let snn = crate::GaussianPolicy::new(crate::PolicySpec {
            obs_dim: 8,
            action_dim: 2,
            hidden: vec![32, 32],
            latent_dim: 6,
            integration: crate::LatentIntegration::Bilinear,
        });
        let mut rng = Rng::new(31);
        let n = 1500;
        let obs: Vec<f64> = (0..n * 8).map(|_| rng.normal()).collect();
        let latents: Vec<usize> = (0..n).map(|r| r % 6).collect();
        let mut sparse = crate::SparseRows::default();
        snn.build_sparse_inputs(&obs, &latents, &mut sparse);
        let dense_net = Mlp::new(48, &[32, 32], 2);
        let dense: Vec<f64> = (0..n * 48).map(|_| rng.normal()).collect();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        for (mlp, input, width) in [(snn.mlp(), sparse.view(), 62), (&dense_net, Input::Dense(&dense), 48)] {
            let mut p = vec![0.0; mlp.param_count()];
            mlp.init(&mut rng, &mut p);
            p.iter_mut().for_each(|x| *x += 0.1 * rng.normal());
            let mut cache = MlpCache::default();
            mlp.forward(&p, input, n, &mut cache);
            let d_out: Vec<f64> = (0..n * 2).map(|_| rng.normal()).collect();
            let v: Vec<f64> = (0..p.len()).map(|_| rng.normal()).collect();
            let mut s = MlpScratch::default();
            let (mut whole, mut tangent) = (vec![0.0; p.len()], vec![0.0; n * 2]);
            mlp.vjp(&p, input, &cache, &d_out, &mut whole, &mut s);
            mlp.jvp(&p, input, &cache, &v, &mut tangent, &mut s);
            let blocked = |block: usize, s: &mut MlpScratch| {
                let (mut grad, mut tangents) = (vec![0.0; p.len()], Vec::new());
                for start in (0..n).step_by(block) {
                    let rows = start..(start + block).min(n);
                    let x = input.rows(rows.start, rows.end, width);
                    let mut t = vec![0.0; rows.len() * 2];
                    mlp.jvp_rows(&p, x, &cache, rows.clone(), &v, &mut t, s);
                    tangents.extend(t);
                    mlp.vjp_rows(&p, x, &cache, rows.clone(), &d_out[rows.start * 2..rows.end * 2], &mut grad, s);
                }
                (grad, tangents)
            };
            let (grad, tangents) = blocked(512, &mut s);
            assert_eq!(bits(&grad), bits(&whole), "VJP over blocks of 512 rows ({width} wide input)");
            assert_eq!(bits(&tangents), bits(&tangent), "JVP over blocks of 512 rows ({width} wide input)");
            if width == 48 {
                assert_ne!(bits(&blocked(300, &mut s).0), bits(&whole), "blocks of 300 rows cut the sums");
            }
        }
    }

    #[test]
    fn param_count_and_init() {
        // (4·5+5) + (5·3+3) + (3·2+2) = 25 + 18 + 8 = 51.
        let mlp = Mlp::new(4, &[5, 3], 2);
        assert_eq!(mlp.param_count(), 51);
        let mut p = vec![1.0; 51];
        mlp.init(&mut Rng::new(0), &mut p);
        let limit0 = (6.0f64 / 9.0).sqrt();
        assert!(p[..20].iter().all(|w| w.abs() <= limit0));
        assert!(p[20..25].iter().all(|b| *b == 0.0));
    }

    #[test]
    fn forward_one_matches_batched() {
        let (mlp, p, x, n) = setup();
        let mut cache = MlpCache::default();
        mlp.forward(&p, Input::Dense(&x), n, &mut cache);
        let mut s = MlpScratch::default();
        for r in 0..n {
            let mut out = [0.0; 2];
            mlp.forward_one(&p, &x[r * 4..(r + 1) * 4], &mut s, &mut out);
            for j in 0..2 {
                assert!((out[j] - cache.output()[r * 2 + j]).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn vjp_and_jvp_match_finite_differences() {
        let (mlp, p, x, n) = setup();
        let mut rng = Rng::new(2);
        let g: Vec<f64> = (0..n * 2).map(|_| rng.normal()).collect();
        let v: Vec<f64> = (0..p.len()).map(|_| rng.normal()).collect();
        let mut cache = MlpCache::default();
        let mut s = MlpScratch::default();
        mlp.forward(&p, Input::Dense(&x), n, &mut cache);
        let mut grad = vec![0.0; p.len()];
        mlp.vjp(&p, Input::Dense(&x), &cache, &g, &mut grad, &mut s);
        let mut jv = vec![0.0; n * 2];
        mlp.jvp(&p, Input::Dense(&x), &cache, &v, &mut jv, &mut s);
        // Central differences of out(p + εv): (out₊ − out₋)/2ε ≈ J v, and gᵀ(J v) ≈ gradᵀ v.
        let eps = 1e-6;
        let out_at = |q: &[f64]| {
            let mut c = MlpCache::default();
            mlp.forward(q, Input::Dense(&x), n, &mut c);
            c.output().to_vec()
        };
        let plus: Vec<f64> = p.iter().zip(&v).map(|(a, b)| a + eps * b).collect();
        let minus: Vec<f64> = p.iter().zip(&v).map(|(a, b)| a - eps * b).collect();
        let (op, om) = (out_at(&plus), out_at(&minus));
        for i in 0..n * 2 {
            let fd = (op[i] - om[i]) / (2.0 * eps);
            assert!((fd - jv[i]).abs() < 1e-7, "jvp[{i}] {} vs fd {fd}", jv[i]);
        }
        let gjv: f64 = g.iter().zip(&jv).map(|(a, b)| a * b).sum();
        let gradv: f64 = grad.iter().zip(&v).map(|(a, b)| a * b).sum();
        assert!((gjv - gradv).abs() < 1e-10 * gjv.abs().max(1.0), "{gjv} vs {gradv}");
        // Per-coordinate check of the VJP on a few parameters.
        for k in [0, 7, 24, 30, 50] {
            let mut e = vec![0.0; p.len()];
            e[k] = 1.0;
            let pp: Vec<f64> = p.iter().zip(&e).map(|(a, b)| a + eps * b).collect();
            let pm: Vec<f64> = p.iter().zip(&e).map(|(a, b)| a - eps * b).collect();
            let (op, om) = (out_at(&pp), out_at(&pm));
            let fd: f64 = (0..n * 2).map(|i| g[i] * (op[i] - om[i]) / (2.0 * eps)).sum();
            assert!((fd - grad[k]).abs() < 1e-7, "grad[{k}] {} vs fd {fd}", grad[k]);
        }
    }

    #[test]
    fn the_input_vjp_matches_finite_differences() {
        let (mlp, p, x, n) = setup();
        let mut rng = Rng::new(3);
        let g: Vec<f64> = (0..n * 2).map(|_| rng.normal()).collect();
        let mut cache = MlpCache::default();
        mlp.forward(&p, Input::Dense(&x), n, &mut cache);
        let mut d_input = vec![0.0; n * 4];
        mlp.input_vjp(&p, &cache, &g, &mut d_input, &mut MlpScratch::default());
        let eps = 1e-6;
        let weighted = |x: &[f64]| {
            let mut c = MlpCache::default();
            mlp.forward(&p, Input::Dense(x), n, &mut c);
            c.output().iter().zip(&g).map(|(o, g)| o * g).sum::<f64>()
        };
        for i in 0..n * 4 {
            let (mut plus, mut minus) = (x.clone(), x.clone());
            plus[i] += eps;
            minus[i] -= eps;
            let fd = (weighted(&plus) - weighted(&minus)) / (2.0 * eps);
            assert!((fd - d_input[i]).abs() < 1e-8, "d_input[{i}] {} vs fd {fd}", d_input[i]);
        }
    }
}
