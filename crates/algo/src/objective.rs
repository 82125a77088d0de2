//! TRPO's surrogate objective for a Gaussian policy over one batch, evaluated in parallel.
//!
//! With old parameters `θ₀`, MLP inputs `x_n`, sampled actions `a_n` and advantages `Â_n`:
//! * surrogate loss `L(θ) = −(1/N) Σ_n exp(log π_θ(a_n|x_n) − log π_θ₀(a_n|x_n)) Â_n`
//! * constraint `KL̄(θ) = (1/N) Σ_n KL(π_θ₀(·|x_n) ‖ π_θ(·|x_n))`
//! * gradient at `θ₀`: `∂L/∂μ_n = −Â_n (a_n − μ_n)/(Nσ²)`, `∂L/∂log σ = −(1/N) Σ_n Â_n (z_n² − 1)`
//!   with `z = (a − μ)/σ`; the MLP part by a vector-Jacobian product.
//! * Fisher-vector product (Hessian of `KL̄` at `θ₀`), exactly `Jᵀ M J v`: the mean block is
//!   `(1/N) Σ_n J_nᵀ diag(1/σ²) J_n`, the log-std block is `2I`, no cross terms.
//!
//! Rows are cut into chunks of a fixed size ([`CHUNK_ROWS`]) and partial sums are reduced in
//! chunk order, so every number is the same whatever the thread count.

use snn4hrl_nn::{GaussianPolicy, Input, MIN_LOG_STD, MlpCache, MlpScratch, gaussian};

/// Rows per chunk of parallel work (fixed so results do not depend on the thread count).
pub const CHUNK_ROWS: usize = 2048;

struct Chunk {
    start: usize,
    end: usize,
    old: MlpCache,
    eval: MlpCache,
    scratch: MlpScratch,
    d_out: Vec<f64>,
    grad: Vec<f64>,
}

/// The surrogate objective of one TRPO update.
pub struct GaussianObjective<'a> {
    policy: &'a GaussianPolicy,
    inputs: Input<'a>,
    actions: &'a [f64],
    advantages: &'a [f64],
    old_params: Vec<f64>,
    old_log_std: Vec<f64>,
    old_logp: Vec<f64>,
    chunks: Vec<Chunk>,
    threads: usize,
}

impl<'a> GaussianObjective<'a> {
    /// Prepares the objective at `old_params` (one forward pass over the batch).
    pub fn new(
        policy: &'a GaussianPolicy,
        old_params: &[f64],
        inputs: Input<'a>,
        actions: &'a [f64],
        advantages: &'a [f64],
        threads: usize,
    ) -> Self {
        let n = advantages.len();
        let w = policy.spec().input_dim();
        let ad = policy.spec().action_dim;
        assert_eq!(inputs.len(w), n, "objective input rows");
        assert_eq!(actions.len(), n * ad, "objective actions shape");
        let chunks = (0..n.div_ceil(CHUNK_ROWS))
            .map(|c| Chunk {
                start: c * CHUNK_ROWS,
                end: ((c + 1) * CHUNK_ROWS).min(n),
                old: MlpCache::default(),
                eval: MlpCache::default(),
                scratch: MlpScratch::default(),
                d_out: Vec::new(),
                grad: Vec::new(),
            })
            .collect();
        let mut old_log_std = vec![0.0; ad];
        policy.log_std(old_params, &mut old_log_std);
        let mut obj = GaussianObjective {
            policy,
            inputs,
            actions,
            advantages,
            old_params: old_params.to_vec(),
            old_log_std,
            old_logp: vec![0.0; n],
            chunks,
            threads: threads.max(1),
        };
        let (net, _) = policy.split(old_params);
        let (inputs, actions, ls) = (obj.inputs, obj.actions, obj.old_log_std.clone());
        let logps = par_map(&mut obj.chunks, obj.threads, |c| {
            let rows = c.end - c.start;
            policy.mlp().forward(net, inputs.rows(c.start, c.end, w), rows, &mut c.old);
            let mean = c.old.output();
            (0..rows)
                .map(|r| gaussian::log_likelihood(&actions[(c.start + r) * ad..][..ad], &mean[r * ad..][..ad], &ls))
                .collect::<Vec<f64>>()
        });
        obj.old_logp = logps.concat();
        obj
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.advantages.len()
    }

    /// Entropy of the old policy (state-independent for this family).
    pub fn old_entropy(&self) -> f64 {
        gaussian::entropy(&self.old_log_std)
    }

    /// `(L(θ), KL̄(θ))`.
    pub fn loss_and_kl(&mut self, params: &[f64]) -> (f64, f64) {
        let (policy, inputs, actions, adv) = (self.policy, self.inputs, self.actions, self.advantages);
        let (w, ad) = (policy.spec().input_dim(), policy.spec().action_dim);
        let (net, _) = policy.split(params);
        let mut ls = vec![0.0; ad];
        policy.log_std(params, &mut ls);
        let (old_ls, old_logp) = (&self.old_log_std, &self.old_logp);
        let parts = par_map(&mut self.chunks, self.threads, |c| {
            let rows = c.end - c.start;
            policy.mlp().forward(net, inputs.rows(c.start, c.end, w), rows, &mut c.eval);
            let (mean, old_mean) = (c.eval.output(), c.old.output());
            let (mut loss, mut kl) = (0.0, 0.0);
            for r in 0..rows {
                let t = c.start + r;
                let m = &mean[r * ad..][..ad];
                let logp = gaussian::log_likelihood(&actions[t * ad..][..ad], m, &ls);
                loss -= (logp - old_logp[t]).exp() * adv[t];
                kl += gaussian::kl(&old_mean[r * ad..][..ad], old_ls, m, &ls);
            }
            (loss, kl)
        });
        let n = self.rows() as f64;
        let (loss, kl) = parts.iter().fold((0.0, 0.0), |(a, b), (l, k)| (a + l, b + k));
        (loss / n, kl / n)
    }

    /// `∇L(θ₀)`.
    pub fn gradient(&mut self) -> Vec<f64> {
        let (policy, inputs, actions, adv) = (self.policy, self.inputs, self.actions, self.advantages);
        let (w, ad) = (policy.spec().input_dim(), policy.spec().action_dim);
        let n = self.rows() as f64;
        let (net, raw_ls) = policy.split(&self.old_params);
        let ls = &self.old_log_std;
        let inv_var: Vec<f64> = ls.iter().map(|l| (-2.0 * l).exp()).collect();
        let n_net = policy.mlp().param_count();
        let parts = par_map(&mut self.chunks, self.threads, |c| {
            let rows = c.end - c.start;
            let mean = c.old.output();
            c.d_out.resize(rows * ad, 0.0);
            let mut g_ls = vec![0.0; ad];
            for r in 0..rows {
                let t = c.start + r;
                for i in 0..ad {
                    let diff = actions[t * ad + i] - mean[r * ad + i];
                    c.d_out[r * ad + i] = -adv[t] * diff * inv_var[i] / n;
                    g_ls[i] -= adv[t] * (diff * diff * inv_var[i] - 1.0) / n;
                }
            }
            c.grad.clear();
            c.grad.resize(n_net, 0.0);
            policy.mlp().vjp(net, inputs.rows(c.start, c.end, w), &c.old, &c.d_out, &mut c.grad, &mut c.scratch);
            (std::mem::take(&mut c.grad), g_ls)
        });
        let mut g = vec![0.0; n_net + ad];
        for (g_net, g_ls) in parts {
            for (a, b) in g[..n_net].iter_mut().zip(&g_net) {
                *a += b;
            }
            for (a, b) in g[n_net..].iter_mut().zip(&g_ls) {
                *a += b;
            }
        }
        for i in 0..ad {
            if raw_ls[i] < MIN_LOG_STD {
                g[n_net + i] = 0.0;
            }
        }
        g
    }

    /// `out = (F + damping·I) v`, `F` the Fisher matrix (Hessian of `KL̄`) at `θ₀`.
    pub fn fisher_vector_product(&mut self, v: &[f64], damping: f64, out: &mut [f64]) {
        let (policy, inputs) = (self.policy, self.inputs);
        let (w, ad) = (policy.spec().input_dim(), policy.spec().action_dim);
        let n = self.rows() as f64;
        let n_net = policy.mlp().param_count();
        let (net, raw_ls) = policy.split(&self.old_params);
        let inv_var: Vec<f64> = self.old_log_std.iter().map(|l| (-2.0 * l).exp()).collect();
        let v_net = &v[..n_net];
        let parts = par_map(&mut self.chunks, self.threads, |c| {
            let rows = c.end - c.start;
            let x = inputs.rows(c.start, c.end, w);
            c.d_out.resize(rows * ad, 0.0);
            policy.mlp().jvp(net, x, &c.old, v_net, &mut c.d_out, &mut c.scratch);
            for r in 0..rows {
                for i in 0..ad {
                    c.d_out[r * ad + i] *= inv_var[i] / n;
                }
            }
            c.grad.clear();
            c.grad.resize(n_net, 0.0);
            policy.mlp().vjp(net, x, &c.old, &c.d_out, &mut c.grad, &mut c.scratch);
            std::mem::take(&mut c.grad)
        });
        out[..n_net].fill(0.0);
        for g in &parts {
            for (a, b) in out[..n_net].iter_mut().zip(g) {
                *a += b;
            }
        }
        for i in 0..ad {
            out[n_net + i] = if raw_ls[i] < MIN_LOG_STD { 0.0 } else { 2.0 * v[n_net + i] };
        }
        for (o, vi) in out.iter_mut().zip(v) {
            *o += damping * vi;
        }
        // Give the buffers back to the chunks for the next call.
        for (c, g) in self.chunks.iter_mut().zip(parts) {
            c.grad = g;
        }
    }

    /// `∇_θ KL̄(θ)` at any `θ` (used to check the Fisher-vector product by finite differences).
    pub fn kl_gradient(&mut self, params: &[f64]) -> Vec<f64> {
        let (policy, inputs) = (self.policy, self.inputs);
        let (w, ad) = (policy.spec().input_dim(), policy.spec().action_dim);
        let n = self.rows() as f64;
        let n_net = policy.mlp().param_count();
        let (net, _) = policy.split(params);
        let mut ls = vec![0.0; ad];
        policy.log_std(params, &mut ls);
        let old_ls = &self.old_log_std;
        let parts = par_map(&mut self.chunks, self.threads, |c| {
            let rows = c.end - c.start;
            let x = inputs.rows(c.start, c.end, w);
            policy.mlp().forward(net, x, rows, &mut c.eval);
            let (mean, old_mean) = (c.eval.output(), c.old.output());
            c.d_out.resize(rows * ad, 0.0);
            let mut g_ls = vec![0.0; ad];
            for r in 0..rows {
                for i in 0..ad {
                    // KL term: ls1 − ls0 + (σ0² + (μ0 − μ1)²)/(2σ1²) − ½.
                    let dm = mean[r * ad + i] - old_mean[r * ad + i];
                    let var1 = (2.0 * ls[i]).exp();
                    let var0 = (2.0 * old_ls[i]).exp();
                    c.d_out[r * ad + i] = dm / var1 / n;
                    g_ls[i] += (1.0 - (var0 + dm * dm) / var1) / n;
                }
            }
            let mut g = vec![0.0; n_net];
            policy.mlp().vjp(net, x, &c.eval, &c.d_out, &mut g, &mut c.scratch);
            (g, g_ls)
        });
        let mut g = vec![0.0; n_net + ad];
        for (g_net, g_ls) in parts {
            for (a, b) in g[..n_net].iter_mut().zip(&g_net) {
                *a += b;
            }
            for (a, b) in g[n_net..].iter_mut().zip(&g_ls) {
                *a += b;
            }
        }
        g
    }
}

/// Applies `f` to every chunk on up to `threads` threads (contiguous groups); results in chunk order.
fn par_map<C: Send, R: Send>(chunks: &mut [C], threads: usize, f: impl Fn(&mut C) -> R + Sync) -> Vec<R> {
    if threads <= 1 || chunks.len() <= 1 {
        return chunks.iter_mut().map(f).collect();
    }
    let per = chunks.len().div_ceil(threads);
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = chunks
            .chunks_mut(per)
            .map(|group| s.spawn(move || group.iter_mut().map(f).collect::<Vec<R>>()))
            .collect();
        handles.into_iter().flat_map(|h| h.join().expect("objective worker panicked")).collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn4hrl_core::Rng;
    use snn4hrl_nn::{LatentIntegration, PolicySpec};

    struct Fixture {
        policy: GaussianPolicy,
        params: Vec<f64>,
        inputs: snn4hrl_nn::SparseRows,
        actions: Vec<f64>,
        adv: Vec<f64>,
    }

    fn fixture(n: usize) -> Fixture {
        let policy = GaussianPolicy::new(PolicySpec {
            obs_dim: 3,
            action_dim: 2,
            hidden: vec![6, 5],
            latent_dim: 2,
            integration: LatentIntegration::Bilinear,
        });
        let mut rng = Rng::new(21);
        let mut params = policy.init_params(&mut rng);
        let m = policy.mlp().param_count();
        params[m] = -0.3;
        params[m + 1] = 0.2;
        let obs: Vec<f64> = (0..n * 3).map(|_| rng.normal()).collect();
        let lat: Vec<usize> = (0..n).map(|_| rng.below(2)).collect();
        let mut inputs = snn4hrl_nn::SparseRows::default();
        policy.build_sparse_inputs(&obs, &lat, &mut inputs);
        let actions: Vec<f64> = (0..n * 2).map(|_| rng.normal()).collect();
        let adv: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        Fixture { policy, params, inputs, actions, adv }
    }

    fn dot(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    }

    #[test]
    fn gradient_matches_finite_differences_of_the_loss() {
        let f = fixture(50);
        let mut obj = GaussianObjective::new(&f.policy, &f.params, f.inputs.view(), &f.actions, &f.adv, 1);
        let g = obj.gradient();
        let mut rng = Rng::new(3);
        let v: Vec<f64> = (0..g.len()).map(|_| rng.normal()).collect();
        let eps = 1e-6;
        let plus: Vec<f64> = f.params.iter().zip(&v).map(|(a, b)| a + eps * b).collect();
        let minus: Vec<f64> = f.params.iter().zip(&v).map(|(a, b)| a - eps * b).collect();
        let fd = (obj.loss_and_kl(&plus).0 - obj.loss_and_kl(&minus).0) / (2.0 * eps);
        assert!((fd - dot(&g, &v)).abs() < 1e-7, "fd {fd} vs {}", dot(&g, &v));
        // At θ₀ the ratio is 1: L = −mean(Â), KL = 0.
        let (l0, k0) = obj.loss_and_kl(&f.params);
        assert!((l0 + f.adv.iter().sum::<f64>() / 50.0).abs() < 1e-14 && k0.abs() < 1e-15);
    }

    #[test]
    fn fisher_vector_product_matches_finite_differences_of_kl_gradient() {
        let f = fixture(40);
        let mut obj = GaussianObjective::new(&f.policy, &f.params, f.inputs.view(), &f.actions, &f.adv, 1);
        let mut rng = Rng::new(4);
        let v: Vec<f64> = (0..f.params.len()).map(|_| rng.normal()).collect();
        let mut fv = vec![0.0; v.len()];
        obj.fisher_vector_product(&v, 0.0, &mut fv);
        let eps = 1e-5;
        let plus: Vec<f64> = f.params.iter().zip(&v).map(|(a, b)| a + eps * b).collect();
        let minus: Vec<f64> = f.params.iter().zip(&v).map(|(a, b)| a - eps * b).collect();
        let (gp, gm) = (obj.kl_gradient(&plus), obj.kl_gradient(&minus));
        for i in 0..v.len() {
            let fd = (gp[i] - gm[i]) / (2.0 * eps);
            assert!((fd - fv[i]).abs() < 1e-7, "F v[{i}] = {} vs fd {fd}", fv[i]);
        }
        // Symmetry u·Fv = v·Fu and positive semi-definiteness v·Fv ≥ 0.
        let u: Vec<f64> = (0..v.len()).map(|_| rng.normal()).collect();
        let mut fu = vec![0.0; u.len()];
        obj.fisher_vector_product(&u, 0.0, &mut fu);
        assert!((dot(&u, &fv) - dot(&v, &fu)).abs() < 1e-10);
        assert!(dot(&v, &fv) > 0.0);
        // Damping adds damping·v.
        let mut fvd = vec![0.0; v.len()];
        obj.fisher_vector_product(&v, 0.5, &mut fvd);
        for i in 0..v.len() {
            assert!((fvd[i] - fv[i] - 0.5 * v[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn thread_count_does_not_change_any_number() {
        // 5000 rows = 3 chunks; 1 and 3 threads must agree bit for bit.
        let f = fixture(5000);
        let mut a = GaussianObjective::new(&f.policy, &f.params, f.inputs.view(), &f.actions, &f.adv, 1);
        let mut b = GaussianObjective::new(&f.policy, &f.params, f.inputs.view(), &f.actions, &f.adv, 3);
        assert_eq!(a.gradient(), b.gradient());
        let v = a.gradient();
        let (mut fa, mut fb) = (vec![0.0; v.len()], vec![0.0; v.len()]);
        a.fisher_vector_product(&v, 1e-5, &mut fa);
        b.fisher_vector_product(&v, 1e-5, &mut fb);
        assert_eq!(fa, fb);
        let q: Vec<f64> = f.params.iter().zip(&v).map(|(p, g)| p - 0.01 * g).collect();
        assert_eq!(a.loss_and_kl(&q), b.loss_and_kl(&q));
    }
}
