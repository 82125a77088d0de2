//! TRPO's surrogate objective over one batch, for any [`DiffPolicy`] (Gaussian skills, the
//! categorical manager), evaluated in parallel.
//!
//! With old parameters `θ₀`, network inputs `x_n`, sampled actions `a_n` and advantages `Â_n`:
//! * surrogate loss `L(θ) = −(1/N) Σ_n exp(log π_θ(a_n|x_n) − log π_θ₀(a_n|x_n)) Â_n`
//! * constraint `KL̄(θ) = (1/N) Σ_n KL(π_θ₀(·|x_n) ‖ π_θ(·|x_n))`
//! * gradient at `θ₀`: the policy gives `∂L/∂y_n` per output row (Gaussian:
//!   `−Â_n (a_n − μ_n)/(Nσ²)`, and `−(1/N) Σ_n Â_n (z_n² − 1)` for `log σ`); the
//!   network part by a vector-Jacobian product.
//! * Fisher-vector product (Hessian of `KL̄` at `θ₀`), exactly `Jᵀ M J v`: one Jacobian-vector
//!   product, the policy's `M` per row (Gaussian: `diag(1/σ²)`; categorical:
//!   `diag(p) − ppᵀ`), one vector-Jacobian product; plus the extra block (Gaussian `log σ`: 2I).
//!
//! Rows are cut into chunks of a fixed size ([`CHUNK_ROWS`]) and partial sums are reduced in
//! chunk order, so every number is the same whatever the thread count.

use snn4hrl_nn::{DiffPolicy, Input, Network};

/// Rows per chunk of parallel work (fixed so results do not depend on the thread count).
pub const CHUNK_ROWS: usize = 2048;

/// Rows per block of a chunk's Fisher-vector product: a multiple of the 256-row blocks in
/// which the weight gradients sum, so that blocking leaves every number as it was.
const FISHER_BLOCK_ROWS: usize = 512;

/// A network's forward-pass memory and work buffers.
type CacheOf<P> = <<P as DiffPolicy>::Net as Network>::Cache;
type ScratchOf<P> = <<P as DiffPolicy>::Net as Network>::Scratch;

struct Chunk<N: Network> {
    start: usize,
    end: usize,
    old: N::Cache,
    eval: N::Cache,
    scratch: N::Scratch,
    d_out: Vec<f64>,
    grad: Vec<f64>,
}

/// The working memory of an [`Objective`], kept from one update to the next
/// ([`Objective::new_in`], [`Objective::into_buffers`]): each update's forward passes and
/// products then write into memory the process already holds instead of tens of megabytes of
/// fresh pages, which the kernel would zero first.
pub struct ObjectiveBuffers<N: Network> {
    chunks: Vec<Chunk<N>>,
}

impl<N: Network> Default for ObjectiveBuffers<N> {
    fn default() -> Self {
        ObjectiveBuffers { chunks: Vec::new() }
    }
}

/// The surrogate objective of one TRPO update.
pub struct Objective<'a, P: DiffPolicy> {
    policy: &'a P,
    inputs: Input<'a>,
    actions: &'a [f64],
    advantages: &'a [f64],
    old_params: Vec<f64>,
    old_extra: Vec<f64>,
    old_logp: Vec<f64>,
    chunks: Vec<Chunk<P::Net>>,
    threads: usize,
}

/// The objective of a Gaussian policy (skills, flat baselines).
pub type GaussianObjective<'a> = Objective<'a, snn4hrl_nn::GaussianPolicy>;

impl<'a, P: DiffPolicy> Objective<'a, P> {
    /// Prepares the objective at `old_params` (one forward pass over the batch).
    pub fn new(
        policy: &'a P,
        old_params: &[f64],
        inputs: Input<'a>,
        actions: &'a [f64],
        advantages: &'a [f64],
        threads: usize,
    ) -> Self {
        Self::new_in(ObjectiveBuffers::default(), policy, old_params, inputs, actions, advantages, threads)
    }

    /// [`Self::new`] in the memory of an earlier objective (the numbers do not depend on it).
    pub fn new_in(
        buffers: ObjectiveBuffers<P::Net>,
        policy: &'a P,
        old_params: &[f64],
        inputs: Input<'a>,
        actions: &'a [f64],
        advantages: &'a [f64],
        threads: usize,
    ) -> Self {
        let n = advantages.len();
        let w = policy.net().input_dim();
        let ad = policy.action_width();
        let od = policy.net().output_dim();
        assert_eq!(inputs.len(w), n, "objective input rows");
        assert_eq!(actions.len(), n * ad, "objective actions shape");
        let mut chunks = buffers.chunks;
        chunks.resize_with(n.div_ceil(CHUNK_ROWS), || Chunk {
            start: 0,
            end: 0,
            old: CacheOf::<P>::default(),
            eval: CacheOf::<P>::default(),
            scratch: ScratchOf::<P>::default(),
            d_out: Vec::new(),
            grad: Vec::new(),
        });
        for (c, chunk) in chunks.iter_mut().enumerate() {
            (chunk.start, chunk.end) = (c * CHUNK_ROWS, ((c + 1) * CHUNK_ROWS).min(n));
        }
        let old_extra = policy.extra(old_params);
        let mut obj = Objective {
            policy,
            inputs,
            actions,
            advantages,
            old_params: old_params.to_vec(),
            old_extra,
            old_logp: vec![0.0; n],
            chunks,
            threads: threads.max(1),
        };
        let net = &old_params[..policy.net().param_count()];
        let (inputs, actions, e) = (obj.inputs, obj.actions, obj.old_extra.clone());
        let logps = par_map(&mut obj.chunks, obj.threads, |c| {
            let rows = c.end - c.start;
            policy.net().forward(net, inputs.rows(c.start, c.end, w), rows, &mut c.old);
            let y = P::Net::output(&c.old);
            (0..rows)
                .map(|r| policy.log_likelihood(&y[r * od..][..od], &e, &actions[(c.start + r) * ad..][..ad]))
                .collect::<Vec<f64>>()
        });
        obj.old_logp = logps.concat();
        obj
    }

    /// The memory, for the next update's [`Self::new_in`].
    pub fn into_buffers(self) -> ObjectiveBuffers<P::Net> {
        ObjectiveBuffers { chunks: self.chunks }
    }

    /// Length of the policy's flat parameters.
    pub fn param_count(&self) -> usize {
        self.old_params.len()
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.advantages.len()
    }

    /// Mean entropy of the old policy over the batch.
    pub fn old_entropy(&self) -> f64 {
        let outputs: Vec<f64> = self.chunks.iter().flat_map(|c| P::Net::output(&c.old).iter().copied()).collect();
        self.policy.mean_entropy(&outputs, self.rows(), &self.old_extra)
    }

    /// `L(θ₀)` from the forward pass of [`Objective::new`]: bitwise `loss_and_kl(θ₀).0`, whose
    /// forward pass at `θ₀` would repeat that one exactly (the ratio is `exp(0) = 1` wherever
    /// the log-likelihood is finite), without running the network again.
    pub fn old_loss(&self) -> f64 {
        let (adv, old_logp) = (self.advantages, &self.old_logp);
        let parts = self.chunks.iter().map(|c| {
            let mut loss = 0.0;
            for t in c.start..c.end {
                // exp(logp − logp) is exactly 1 for a finite log-likelihood, NaN otherwise.
                let ratio = if old_logp[t].is_finite() { 1.0 } else { f64::NAN };
                loss -= ratio * adv[t];
            }
            loss
        });
        parts.fold(0.0, |a, l| a + l) / self.rows() as f64
    }

    /// `(L(θ), KL̄(θ))`.
    pub fn loss_and_kl(&mut self, params: &[f64]) -> (f64, f64) {
        let (policy, inputs, actions, adv) = (self.policy, self.inputs, self.actions, self.advantages);
        let (w, ad, od) = (policy.net().input_dim(), policy.action_width(), policy.net().output_dim());
        let net = &params[..policy.net().param_count()];
        let e = policy.extra(params);
        let (old_e, old_logp) = (&self.old_extra, &self.old_logp);
        let parts = par_map(&mut self.chunks, self.threads, |c| {
            let rows = c.end - c.start;
            policy.net().forward(net, inputs.rows(c.start, c.end, w), rows, &mut c.eval);
            let (y, old_y) = (P::Net::output(&c.eval), P::Net::output(&c.old));
            let (mut loss, mut kl) = (0.0, 0.0);
            for r in 0..rows {
                let t = c.start + r;
                let yr = &y[r * od..][..od];
                let logp = policy.log_likelihood(yr, &e, &actions[t * ad..][..ad]);
                loss -= (logp - old_logp[t]).exp() * adv[t];
                kl += policy.kl(&old_y[r * od..][..od], old_e, yr, &e);
            }
            (loss, kl)
        });
        let n = self.rows() as f64;
        let (loss, kl) = parts.iter().fold((0.0, 0.0), |(a, b), (l, k)| (a + l, b + k));
        (loss / n, kl / n)
    }

    /// Sums per-chunk (MLP gradient, extra gradient) pairs in chunk order into one flat vector;
    /// inactive extra parameters get 0.
    fn reduce(&self, parts: Vec<(Vec<f64>, Vec<f64>)>, active: &[bool]) -> Vec<f64> {
        let n_net = self.policy.net().param_count();
        let mut g = vec![0.0; self.policy.param_count()];
        for (g_net, g_e) in parts {
            for (a, b) in g[..n_net].iter_mut().zip(&g_net) {
                *a += b;
            }
            for (a, b) in g[n_net..].iter_mut().zip(&g_e) {
                *a += b;
            }
        }
        for (i, on) in active.iter().enumerate() {
            if !on {
                g[n_net + i] = 0.0;
            }
        }
        g
    }

    /// `∇L(θ₀)`.
    pub fn gradient(&mut self) -> Vec<f64> {
        let (policy, inputs, actions, adv) = (self.policy, self.inputs, self.actions, self.advantages);
        let (w, ad, od) = (policy.net().input_dim(), policy.action_width(), policy.net().output_dim());
        let n = self.rows() as f64;
        let n_net = policy.net().param_count();
        let net = &self.old_params[..n_net];
        let (e, ne) = (&self.old_extra, policy.extra_count());
        let parts = par_map(&mut self.chunks, self.threads, |c| {
            let rows = c.end - c.start;
            let y = P::Net::output(&c.old);
            c.d_out.resize(rows * od, 0.0);
            let mut g_e = vec![0.0; ne];
            for r in 0..rows {
                let t = c.start + r;
                policy.surrogate_grad(
                    &y[r * od..][..od],
                    e,
                    &actions[t * ad..][..ad],
                    adv[t],
                    n,
                    &mut c.d_out[r * od..][..od],
                    &mut g_e,
                );
            }
            c.grad.clear();
            c.grad.resize(n_net, 0.0);
            policy.net().vjp(net, inputs.rows(c.start, c.end, w), &c.old, &c.d_out, &mut c.grad, &mut c.scratch);
            (std::mem::take(&mut c.grad), g_e)
        });
        self.reduce(parts, &policy.extra_active(&self.old_params))
    }

    /// `out = (F + damping·I) v`, `F` the Fisher matrix (Hessian of `KL̄`) at `θ₀`.
    pub fn fisher_vector_product(&mut self, v: &[f64], damping: f64, out: &mut [f64]) {
        let (policy, inputs) = (self.policy, self.inputs);
        let (w, od) = (policy.net().input_dim(), policy.net().output_dim());
        let n = self.rows() as f64;
        let n_net = policy.net().param_count();
        let net = &self.old_params[..n_net];
        let e = &self.old_extra;
        let v_net = &v[..n_net];
        let parts = par_map(&mut self.chunks, self.threads, |c| {
            c.grad.clear();
            c.grad.resize(n_net, 0.0);
            // Block by block, so each block's activations stay in cache from the JVP to the
            // VJP; blocks of 512 rows keep the VJP's sums bitwise those of the whole chunk.
            for start in (0..c.end - c.start).step_by(FISHER_BLOCK_ROWS) {
                let rows = start..(start + FISHER_BLOCK_ROWS).min(c.end - c.start);
                let x = inputs.rows(c.start + rows.start, c.start + rows.end, w);
                c.d_out.resize(rows.len() * od, 0.0);
                policy.net().jvp_rows(net, x, &c.old, rows.clone(), v_net, &mut c.d_out, &mut c.scratch);
                policy.fisher_out_rows(&P::Net::output(&c.old)[rows.start * od..rows.end * od], e, n, &mut c.d_out);
                policy.net().vjp_rows(net, x, &c.old, rows, &c.d_out, &mut c.grad, &mut c.scratch);
            }
            std::mem::take(&mut c.grad)
        });
        out[..n_net].fill(0.0);
        for g in &parts {
            for (a, b) in out[..n_net].iter_mut().zip(g) {
                *a += b;
            }
        }
        policy.fisher_extra(e, &v[n_net..], &mut out[n_net..]);
        for (i, on) in policy.extra_active(&self.old_params).iter().enumerate() {
            if !on {
                out[n_net + i] = 0.0;
            }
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
        let (w, od) = (policy.net().input_dim(), policy.net().output_dim());
        let n = self.rows() as f64;
        let n_net = policy.net().param_count();
        let net = &params[..n_net];
        let e = policy.extra(params);
        let (old_e, ne) = (&self.old_extra, policy.extra_count());
        let parts = par_map(&mut self.chunks, self.threads, |c| {
            let rows = c.end - c.start;
            let x = inputs.rows(c.start, c.end, w);
            policy.net().forward(net, x, rows, &mut c.eval);
            let (y, old_y) = (P::Net::output(&c.eval), P::Net::output(&c.old));
            c.d_out.resize(rows * od, 0.0);
            let mut g_e = vec![0.0; ne];
            for r in 0..rows {
                policy.kl_grad(
                    &old_y[r * od..][..od],
                    old_e,
                    &y[r * od..][..od],
                    &e,
                    n,
                    &mut c.d_out[r * od..][..od],
                    &mut g_e,
                );
            }
            let mut g = vec![0.0; n_net];
            policy.net().vjp(net, x, &c.eval, &c.d_out, &mut g, &mut c.scratch);
            (g, g_e)
        });
        self.reduce(parts, &vec![true; ne])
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
        let handles: Vec<_> =
            chunks.chunks_mut(per).map(|group| s.spawn(move || group.iter_mut().map(f).collect::<Vec<R>>())).collect();
        handles.into_iter().flat_map(|h| h.join().expect("objective worker panicked")).collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn4hrl_core::Rng;
    use snn4hrl_nn::{GaussianPolicy, LatentIntegration, PolicySpec};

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
        let m = policy.net().param_count();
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
    fn categorical_gradient_and_fisher_match_finite_differences() {
        use snn4hrl_nn::CategoricalPolicy;
        // The paper's MLP manager, and a GRU manager over windows of 3 observations of 4.
        for (policy, n) in [(CategoricalPolicy::new(4, &[6, 5], 3), 60), (CategoricalPolicy::recurrent(4, 3, 5, 3), 60)]
        {
            categorical_matches_finite_differences(&policy, n);
        }
    }

    fn categorical_matches_finite_differences(policy: &snn4hrl_nn::CategoricalPolicy, n: usize) {
        let width = policy.input_dim();
        let mut rng = Rng::new(31);
        let mut params = policy.init_params(&mut rng);
        for p in params.iter_mut() {
            *p += 0.3 * rng.normal();
        }
        let inputs: Vec<f64> = (0..n * width).map(|_| rng.normal()).collect();
        let mut actions = vec![0.0; n * 3];
        for t in 0..n {
            actions[t * 3 + rng.below(3)] = 1.0;
        }
        let adv: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mut obj = Objective::new(policy, &params, Input::Dense(&inputs), &actions, &adv, 2);
        let v: Vec<f64> = (0..params.len()).map(|_| rng.normal()).collect();
        let eps = 1e-5;
        let plus: Vec<f64> = params.iter().zip(&v).map(|(a, b)| a + eps * b).collect();
        let minus: Vec<f64> = params.iter().zip(&v).map(|(a, b)| a - eps * b).collect();
        let g = obj.gradient();
        let fd = (obj.loss_and_kl(&plus).0 - obj.loss_and_kl(&minus).0) / (2.0 * eps);
        assert!((fd - dot(&g, &v)).abs() < 1e-8, "fd {fd} vs {}", dot(&g, &v));
        let mut fv = vec![0.0; v.len()];
        obj.fisher_vector_product(&v, 0.0, &mut fv);
        let (gp, gm) = (obj.kl_gradient(&plus), obj.kl_gradient(&minus));
        for i in 0..v.len() {
            let fd = (gp[i] - gm[i]) / (2.0 * eps);
            assert!((fd - fv[i]).abs() < 1e-7, "F v[{i}] = {} vs fd {fd}", fv[i]);
        }
        assert!(dot(&v, &fv) > 0.0);
        // Entropy of the old policy lies in [0, ln 3].
        assert!((0.0..=3f64.ln()).contains(&obj.old_entropy()));
    }

    #[test]
    fn a_gru_managers_numbers_do_not_depend_on_the_thread_count() {
        // 5000 rows = 3 chunks of windows; 1 and 3 threads agree bit for bit.
        let policy = snn4hrl_nn::CategoricalPolicy::recurrent(3, 4, 6, 2);
        let mut rng = Rng::new(5);
        let params = policy.init_params(&mut rng);
        let n = 5000;
        let inputs: Vec<f64> = (0..n * policy.input_dim()).map(|_| rng.normal()).collect();
        let actions: Vec<f64> = (0..n).flat_map(|t| if t % 3 == 0 { [1.0, 0.0] } else { [0.0, 1.0] }).collect();
        let adv: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mut a = Objective::new(&policy, &params, Input::Dense(&inputs), &actions, &adv, 1);
        let mut b = Objective::new(&policy, &params, Input::Dense(&inputs), &actions, &adv, 3);
        let g = a.gradient();
        assert_eq!(g, b.gradient());
        let (mut fa, mut fb) = (vec![0.0; g.len()], vec![0.0; g.len()]);
        a.fisher_vector_product(&g, 1e-5, &mut fa);
        b.fisher_vector_product(&g, 1e-5, &mut fb);
        assert_eq!(fa, fb);
    }

    #[test]
    fn old_loss_is_bitwise_the_loss_at_the_old_parameters() {
        // 5000 rows = 3 chunks, summed in the same order both ways.
        let f = fixture(5000);
        let mut obj = GaussianObjective::new(&f.policy, &f.params, f.inputs.view(), &f.actions, &f.adv, 2);
        assert_eq!(obj.old_loss().to_bits(), obj.loss_and_kl(&f.params).0.to_bits());
        // A non-finite log-likelihood makes both NaN.
        let mut actions = f.actions.clone();
        actions[7] = f64::INFINITY;
        let mut obj = GaussianObjective::new(&f.policy, &f.params, f.inputs.view(), &actions, &f.adv, 2);
        assert!(obj.old_loss().is_nan() && obj.loss_and_kl(&f.params).0.is_nan());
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
