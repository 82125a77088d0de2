//! Gaussian MLP policies, flat or as a Stochastic Neural Network (paper §4.1, SPEC §3).
//!
//! `π(a | o, z) = N(μ_θ(x), diag(exp(log_std)²))` where the MLP input `x` is built from the
//! observation `o` and the one-hot latent `z ∈ {0,1}^K`:
//!
//! | integration | input `x` | width |
//! |---|---|---|
//! | [`LatentIntegration::None`] | `o` | `d` |
//! | [`LatentIntegration::Concat`] | `[o, z]` | `d + K` |
//! | [`LatentIntegration::Bilinear`] | `[o, z, vec(o ⊗ z)]`, `vec[i·K + j] = o_i z_j` | `d + K + dK` |
//!
//! The latent is part of the input, so TRPO sees a plain Gaussian policy. Flat parameter layout:
//! `[MLP parameters…, log_std (action_dim)]`; `log_std` starts at 0 (σ = 1) and is floored at
//! [`MIN_LOG_STD`] = ln 10⁻⁶ wherever it is used.

use std::fmt;
use std::str::FromStr;

use snn4hrl_core::Rng;

use crate::{DiffPolicy, Mlp, MlpScratch, SparseRows, gaussian};

/// Floor of the log standard deviation, `ln(1e-6)` (SPEC §3).
pub const MIN_LOG_STD: f64 = -13.815_510_557_964_274;

/// How the latent enters the network.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LatentIntegration {
    /// No latent: a flat Gaussian policy.
    None,
    /// `[o, z]`.
    Concat,
    /// `[o, z, vec(o ⊗ z)]`.
    Bilinear,
}

impl FromStr for LatentIntegration {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => Ok(LatentIntegration::None),
            "concat" => Ok(LatentIntegration::Concat),
            "bilinear" => Ok(LatentIntegration::Bilinear),
            _ => Err(format!("unknown latent integration `{s}` (known: none, concat, bilinear)")),
        }
    }
}

impl fmt::Display for LatentIntegration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            LatentIntegration::None => "none",
            LatentIntegration::Concat => "concat",
            LatentIntegration::Bilinear => "bilinear",
        })
    }
}

/// Everything that fixes a policy's shape.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PolicySpec {
    /// Observation length `d`.
    pub obs_dim: usize,
    /// Action length.
    pub action_dim: usize,
    /// Hidden layer widths (paper: `[32, 32]`).
    pub hidden: Vec<usize>,
    /// Number of latent categories `K` (0 for a flat policy).
    pub latent_dim: usize,
    /// How the latent enters (`None` iff `latent_dim == 0`).
    pub integration: LatentIntegration,
}

impl PolicySpec {
    /// Width of the MLP input.
    pub fn input_dim(&self) -> usize {
        let (d, k) = (self.obs_dim, self.latent_dim);
        match self.integration {
            LatentIntegration::None => d,
            LatentIntegration::Concat => d + k,
            LatentIntegration::Bilinear => d + k + d * k,
        }
    }
}

/// A Gaussian MLP policy with a state-independent `log_std`.
#[derive(Clone, Debug)]
pub struct GaussianPolicy {
    spec: PolicySpec,
    mlp: Mlp,
}

impl GaussianPolicy {
    /// The policy of `spec`.
    pub fn new(spec: PolicySpec) -> Self {
        assert_eq!(
            spec.latent_dim == 0,
            spec.integration == LatentIntegration::None,
            "a latent needs an integration and an integration needs a latent"
        );
        let mlp = Mlp::new(spec.input_dim(), &spec.hidden, spec.action_dim);
        GaussianPolicy { spec, mlp }
    }

    /// The shape.
    pub fn spec(&self) -> &PolicySpec {
        &self.spec
    }

    /// The mean network.
    pub fn mlp(&self) -> &Mlp {
        &self.mlp
    }

    /// Total number of parameters (MLP + log_std).
    pub fn param_count(&self) -> usize {
        self.mlp.param_count() + self.spec.action_dim
    }

    /// Fresh parameters: Glorot MLP, `log_std = 0`.
    pub fn init_params(&self, rng: &mut Rng) -> Vec<f64> {
        let mut p = vec![0.0; self.param_count()];
        let m = self.mlp.param_count();
        self.mlp.init(rng, &mut p[..m]);
        p
    }

    /// Splits flat parameters into (MLP, raw log_std).
    pub fn split<'p>(&self, params: &'p [f64]) -> (&'p [f64], &'p [f64]) {
        params.split_at(self.mlp.param_count())
    }

    /// The log_std in use (floored at [`MIN_LOG_STD`]) written into `out`.
    pub fn log_std(&self, params: &[f64], out: &mut [f64]) {
        let (_, raw) = self.split(params);
        for (o, r) in out.iter_mut().zip(raw) {
            *o = r.max(MIN_LOG_STD);
        }
    }

    /// Writes the MLP input for observation `obs` and latent `latent` (ignored for flat policies).
    pub fn build_input(&self, obs: &[f64], latent: usize, out: &mut [f64]) {
        let (d, k) = (self.spec.obs_dim, self.spec.latent_dim);
        out[..d].copy_from_slice(obs);
        if self.spec.integration == LatentIntegration::None {
            return;
        }
        debug_assert!(latent < k);
        let z = &mut out[d..d + k];
        z.fill(0.0);
        z[latent] = 1.0;
        if self.spec.integration == LatentIntegration::Bilinear {
            let outer = &mut out[d + k..d + k + d * k];
            outer.fill(0.0);
            for i in 0..d {
                outer[i * k + latent] = obs[i];
            }
        }
    }

    /// Writes the MLP input for observation `obs` and a latent vector `z` of any K values (a
    /// relaxed one-hot: the straight-through manager's): `[o, z]` or `[o, z, vec(o ⊗ z)]`. A
    /// one-hot `z` gives [`Self::build_input`]'s row.
    ///
    /// # Panics
    /// For a flat policy.
    pub fn build_input_with_latent_vector(&self, obs: &[f64], z: &[f64], out: &mut [f64]) {
        let (d, k) = (self.spec.obs_dim, self.spec.latent_dim);
        assert!(k > 0 && z.len() == k, "a latent vector of the SNN's K = {k} values");
        out[..d].copy_from_slice(obs);
        out[d..d + k].copy_from_slice(z);
        if self.spec.integration == LatentIntegration::Bilinear {
            for (i, &o) in obs.iter().enumerate() {
                for (x, &zj) in out[d + k + i * k..d + k + (i + 1) * k].iter_mut().zip(z) {
                    *x = o * zj;
                }
            }
        }
    }

    /// The cotangent of the latent vector from that of an input row built by
    /// [`Self::build_input_with_latent_vector`] from `obs`: `d_z_j = d_x[d + j]` (+
    /// `Σ_i o_i d_x[d + K + i·K + j]` when bilinear), added into `d_z`.
    pub fn add_latent_cotangent(&self, obs: &[f64], d_input: &[f64], d_z: &mut [f64]) {
        let (d, k) = (self.spec.obs_dim, self.spec.latent_dim);
        for (g, x) in d_z.iter_mut().zip(&d_input[d..d + k]) {
            *g += x;
        }
        if self.spec.integration == LatentIntegration::Bilinear {
            for (i, &o) in obs.iter().enumerate() {
                for (g, x) in d_z.iter_mut().zip(&d_input[d + k + i * k..d + k + (i + 1) * k]) {
                    *g += o * x;
                }
            }
        }
    }

    /// MLP inputs for `n` rows of observations and their latents (`n × input_dim`).
    pub fn build_inputs(&self, obs: &[f64], latents: &[usize], out: &mut Vec<f64>) {
        let (d, w) = (self.spec.obs_dim, self.spec.input_dim());
        let n = latents.len();
        out.resize(n * w, 0.0);
        for t in 0..n {
            self.build_input(&obs[t * d..(t + 1) * d], latents[t], &mut out[t * w..(t + 1) * w]);
        }
    }

    /// The MLP inputs of `n` rows as sparse rows: flat `d` entries (the observation), concat
    /// `d + 1` (observation, the latent's one), bilinear `2d + 1` (observation, the latent's one,
    /// `o_i` at column `d + K + i·K + z`). Same values as [`GaussianPolicy::build_inputs`].
    pub fn build_sparse_inputs(&self, obs: &[f64], latents: &[usize], out: &mut SparseRows) {
        let (d, k) = (self.spec.obs_dim, self.spec.latent_dim);
        let nnz = match self.spec.integration {
            LatentIntegration::None => d,
            LatentIntegration::Concat => d + 1,
            LatentIntegration::Bilinear => 2 * d + 1,
        };
        out.nnz = nnz;
        out.index.clear();
        out.value.clear();
        for (t, &z) in latents.iter().enumerate() {
            let o = &obs[t * d..(t + 1) * d];
            out.index.extend(0..d as u32);
            out.value.extend_from_slice(o);
            if self.spec.integration != LatentIntegration::None {
                out.index.push((d + z) as u32);
                out.value.push(1.0);
            }
            if self.spec.integration == LatentIntegration::Bilinear {
                out.index.extend((0..d).map(|i| (d + k + i * k + z) as u32));
                out.value.extend_from_slice(o);
            }
        }
    }

    /// Mean action for one MLP input.
    pub fn mean_one(&self, params: &[f64], input: &[f64], scratch: &mut MlpScratch, mean: &mut [f64]) {
        let (net, _) = self.split(params);
        self.mlp.forward_one(net, input, scratch, mean);
    }

    /// Samples `a = μ + σ ⊙ ε`, `ε ~ N(0, I)`, for one MLP input; also returns the mean in `mean`.
    pub fn sample(
        &self,
        params: &[f64],
        input: &[f64],
        rng: &mut Rng,
        scratch: &mut MlpScratch,
        mean: &mut [f64],
        action: &mut [f64],
    ) {
        self.mean_one(params, input, scratch, mean);
        self.add_noise(params, mean, rng, action);
    }

    /// [`Self::sample`] for each of the `n` rows of `inputs`, row `j` drawing from `rngs[j]`:
    /// bitwise the calls row by row, with the means of all rows from one
    /// [`Mlp::forward_rows`].
    pub fn sample_rows(
        &self,
        params: &[f64],
        inputs: &[f64],
        rngs: &mut [&mut Rng],
        scratch: &mut MlpScratch,
        means: &mut [f64],
        actions: &mut [f64],
    ) {
        let (n, ad) = (rngs.len(), self.spec.action_dim);
        let (net, _) = self.split(params);
        self.mlp.forward_rows(net, inputs, n, scratch, means);
        for (j, rng) in rngs.iter_mut().enumerate() {
            self.add_noise(params, &means[j * ad..(j + 1) * ad], rng, &mut actions[j * ad..(j + 1) * ad]);
        }
    }

    /// `a = μ + σ ⊙ ε`, `ε ~ N(0, I)` drawn in order.
    fn add_noise(&self, params: &[f64], mean: &[f64], rng: &mut Rng, action: &mut [f64]) {
        let (_, raw) = self.split(params);
        for i in 0..action.len() {
            action[i] = mean[i] + raw[i].max(MIN_LOG_STD).exp() * rng.normal();
        }
    }
}

impl DiffPolicy for GaussianPolicy {
    type Net = Mlp;
    fn net(&self) -> &Mlp {
        &self.mlp
    }
    fn action_width(&self) -> usize {
        self.spec.action_dim
    }
    fn extra_count(&self) -> usize {
        self.spec.action_dim
    }
    fn extra(&self, params: &[f64]) -> Vec<f64> {
        let mut ls = vec![0.0; self.spec.action_dim];
        self.log_std(params, &mut ls);
        ls
    }
    fn extra_active(&self, params: &[f64]) -> Vec<bool> {
        self.split(params).1.iter().map(|r| *r >= MIN_LOG_STD).collect()
    }
    fn log_likelihood(&self, y: &[f64], e: &[f64], a: &[f64]) -> f64 {
        gaussian::log_likelihood(a, y, e)
    }
    fn kl(&self, y0: &[f64], e0: &[f64], y1: &[f64], e1: &[f64]) -> f64 {
        gaussian::kl(y0, e0, y1, e1)
    }
    fn mean_entropy(&self, _ys: &[f64], _rows: usize, e: &[f64]) -> f64 {
        // State-independent: the same for every row.
        gaussian::entropy(e)
    }
    fn surrogate_grad(&self, y: &[f64], e: &[f64], a: &[f64], adv: f64, n: f64, d_y: &mut [f64], g_e: &mut [f64]) {
        // ∂ log p/∂μ = (a − μ)/σ², ∂ log p/∂ log σ = (a − μ)²/σ² − 1.
        for i in 0..a.len() {
            let inv_var = (-2.0 * e[i]).exp();
            let diff = a[i] - y[i];
            d_y[i] = -adv * diff * inv_var / n;
            g_e[i] -= adv * (diff * diff * inv_var - 1.0) / n;
        }
    }
    fn fisher_out(&self, _y: &[f64], e: &[f64], n: f64, u: &mut [f64]) {
        // Mean block of the KL Hessian: diag(1/σ²).
        for i in 0..u.len() {
            u[i] *= (-2.0 * e[i]).exp() / n;
        }
    }
    fn fisher_out_rows(&self, _ys: &[f64], e: &[f64], n: f64, us: &mut [f64]) {
        // The same factor in every row: each computed once, as `fisher_out` computes it.
        let factor: Vec<f64> = e.iter().map(|e| (-2.0 * e).exp() / n).collect();
        for u in us.chunks_exact_mut(factor.len()) {
            for (u, f) in u.iter_mut().zip(&factor) {
                *u *= f;
            }
        }
    }
    fn fisher_extra(&self, _e: &[f64], v: &[f64], out: &mut [f64]) {
        // log σ block: ∂²/∂s² [s + σ₀² e^{−2s}/2] = 2 at s = log σ₀.
        for i in 0..v.len() {
            out[i] = 2.0 * v[i];
        }
    }
    fn kl_grad(&self, y0: &[f64], e0: &[f64], y1: &[f64], e1: &[f64], n: f64, d_y: &mut [f64], g_e: &mut [f64]) {
        // KL term: ls1 − ls0 + (σ0² + (μ0 − μ1)²)/(2σ1²) − ½.
        for i in 0..y0.len() {
            let dm = y1[i] - y0[i];
            let var1 = (2.0 * e1[i]).exp();
            let var0 = (2.0 * e0[i]).exp();
            d_y[i] = dm / var1 / n;
            g_e[i] += (1.0 - (var0 + dm * dm) / var1) / n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(integration: LatentIntegration, k: usize) -> PolicySpec {
        PolicySpec { obs_dim: 8, action_dim: 2, hidden: vec![32, 32], latent_dim: k, integration }
    }

    #[test]
    fn input_widths() {
        // Swimmer ego obs 8, K = 6: flat 8, concat 14, bilinear 8 + 6 + 48 = 62 (SPEC §3).
        assert_eq!(spec(LatentIntegration::None, 0).input_dim(), 8);
        assert_eq!(spec(LatentIntegration::Concat, 6).input_dim(), 14);
        assert_eq!(spec(LatentIntegration::Bilinear, 6).input_dim(), 62);
    }

    #[test]
    fn bilinear_input_is_o_z_outer() {
        let p = GaussianPolicy::new(PolicySpec {
            obs_dim: 2,
            action_dim: 1,
            hidden: vec![4],
            latent_dim: 3,
            integration: LatentIntegration::Bilinear,
        });
        let mut x = vec![9.0; p.spec().input_dim()];
        p.build_input(&[2.0, -3.0], 1, &mut x);
        // [o, z, vec(o ⊗ z)] with vec[i·K + j] = o_i z_j:
        assert_eq!(x, vec![2.0, -3.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0, -3.0, 0.0]);
    }

    #[test]
    fn a_latent_vector_builds_the_one_hot_row_and_its_cotangent_is_the_transpose() {
        for integration in [LatentIntegration::Concat, LatentIntegration::Bilinear] {
            let p = GaussianPolicy::new(PolicySpec {
                obs_dim: 2,
                action_dim: 1,
                hidden: vec![4],
                latent_dim: 3,
                integration,
            });
            let (obs, w) = ([2.0, -3.0], p.spec().input_dim());
            let (mut one_hot, mut from_vector) = (vec![9.0; w], vec![7.0; w]);
            p.build_input(&obs, 2, &mut one_hot);
            p.build_input_with_latent_vector(&obs, &[0.0, 0.0, 1.0], &mut from_vector);
            assert_eq!(one_hot, from_vector, "{integration}");
            // The row is linear in z, so ⟨d_x, x(z)⟩ − ⟨d_x, x(0)⟩ = ⟨d_z, z⟩ for every z.
            let mut rng = Rng::new(5);
            let d_x: Vec<f64> = (0..w).map(|_| rng.normal()).collect();
            let z: Vec<f64> = (0..3).map(|_| rng.normal()).collect();
            let mut d_z = vec![0.5; 3];
            p.add_latent_cotangent(&obs, &d_x, &mut d_z);
            let (mut at_z, mut at_0) = (vec![0.0; w], vec![0.0; w]);
            p.build_input_with_latent_vector(&obs, &z, &mut at_z);
            p.build_input_with_latent_vector(&obs, &[0.0; 3], &mut at_0);
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            let want = dot(&d_x, &at_z) - dot(&d_x, &at_0);
            let got = dot(&d_z, &z) - 0.5 * z.iter().sum::<f64>();
            assert!((want - got).abs() < 1e-12, "{integration}: {want} vs {got}");
        }
    }

    #[test]
    fn sparse_inputs_equal_dense_inputs() {
        for (integration, k) in
            [(LatentIntegration::None, 0), (LatentIntegration::Concat, 3), (LatentIntegration::Bilinear, 3)]
        {
            let p = GaussianPolicy::new(PolicySpec {
                obs_dim: 2,
                action_dim: 1,
                hidden: vec![4],
                latent_dim: k,
                integration,
            });
            let obs = [1.0, -2.0, 0.5, 3.0];
            let lat = [2, 0];
            let mut dense = Vec::new();
            p.build_inputs(&obs, if k > 0 { &lat } else { &[0, 0] }, &mut dense);
            let mut sparse = SparseRows::default();
            p.build_sparse_inputs(&obs, if k > 0 { &lat } else { &[0, 0] }, &mut sparse);
            let w = p.spec().input_dim();
            let mut rebuilt = vec![0.0; 2 * w];
            for r in 0..2 {
                for j in 0..sparse.nnz {
                    rebuilt[r * w + sparse.index[r * sparse.nnz + j] as usize] += sparse.value[r * sparse.nnz + j];
                }
            }
            assert_eq!(rebuilt, dense, "{integration}");
        }
    }

    #[test]
    fn the_fisher_factor_over_rows_is_bitwise_the_row_by_row_one() {
        let policy = GaussianPolicy::new(spec(LatentIntegration::Bilinear, 6));
        let e = [-0.37, 0.81];
        let ys: Vec<f64> = (0..14).map(|i| i as f64 * 0.3 - 2.0).collect();
        let us: Vec<f64> = (0..14).map(|i| (i as f64 * 1.7).sin() * 10f64.powi(i % 5 - 2)).collect();
        let mut by_rows = us.clone();
        policy.fisher_out_rows(&ys, &e, 50_000.0, &mut by_rows);
        let mut one_by_one = us.clone();
        for (y, u) in ys.chunks_exact(2).zip(one_by_one.chunks_exact_mut(2)) {
            policy.fisher_out(y, &e, 50_000.0, u);
        }
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        assert_eq!(bits(&by_rows), bits(&one_by_one));
        assert_ne!(bits(&by_rows), bits(&us));
    }

    #[test]
    fn samples_have_the_policy_std() {
        let p = GaussianPolicy::new(spec(LatentIntegration::Concat, 6));
        let mut rng = Rng::new(4);
        let mut params = p.init_params(&mut rng);
        let m = p.mlp().param_count();
        params[m] = (0.5f64).ln(); // σ₀ = 0.5
        params[m + 1] = -100.0; // below the floor: σ₁ = 1e-6
        let mut x = vec![0.0; p.spec().input_dim()];
        p.build_input(&[0.1; 8], 2, &mut x);
        let (mut mean, mut a) = ([0.0; 2], [0.0; 2]);
        let mut s = MlpScratch::default();
        let mut sq = [0.0; 2];
        let n = 20_000;
        for _ in 0..n {
            p.sample(&params, &x, &mut rng, &mut s, &mut mean, &mut a);
            for i in 0..2 {
                sq[i] += (a[i] - mean[i]).powi(2);
            }
        }
        let sd0 = (sq[0] / n as f64).sqrt();
        let sd1 = (sq[1] / n as f64).sqrt();
        assert!((sd0 - 0.5).abs() < 0.01, "{sd0}");
        assert!((sd1 - 1e-6).abs() < 3e-8, "{sd1}");
    }
}
