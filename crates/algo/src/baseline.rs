//! rllab's linear feature baseline.
//!
//! Features of step `t` with observation `o`: `[clip(o, ±10), clip(o, ±10)², t/100, (t/100)²,
//! (t/100)³, 1]`. Fit by ridge regression on the discounted returns:
//! `w = (FᵀF + ρI)⁻¹ Fᵀ R`, `ρ = 1e-5`, retried with `ρ × 10` (up to 5 times) when the
//! factorisation fails or the solution is not finite. The baseline of iteration `k` is the fit of
//! iteration `k − 1` (the first iteration predicts 0; SPEC §5).

/// Linear baseline over hand-made features.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearFeatureBaseline {
    obs_dim: usize,
    /// `None` until the first fit: predicts 0.
    weights: Option<Vec<f64>>,
}

const INITIAL_RIDGE: f64 = 1e-5;
const RIDGE_RETRIES: usize = 5;
/// Steps whose features are added to the normal equations together.
const STEPS_PER_BLOCK: usize = 8;
/// Entries of a row of `FᵀF` computed together (four registers of four with AVX2).
const GROUP: usize = 16;

impl LinearFeatureBaseline {
    /// An unfitted baseline (predicts 0).
    pub fn new(obs_dim: usize) -> Self {
        LinearFeatureBaseline { obs_dim, weights: None }
    }

    /// A baseline with the given weights (checkpoints).
    pub fn with_weights(obs_dim: usize, weights: Option<Vec<f64>>) -> Self {
        LinearFeatureBaseline { obs_dim, weights }
    }

    /// The fitted weights, if any.
    pub fn weights(&self) -> Option<&[f64]> {
        self.weights.as_deref()
    }

    /// Number of features, `2·obs_dim + 4`.
    pub fn feature_dim(&self) -> usize {
        2 * self.obs_dim + 4
    }

    fn features(&self, o: &[f64], t: usize, out: &mut [f64]) {
        let d = self.obs_dim;
        for i in 0..d {
            let c = o[i].clamp(-10.0, 10.0);
            out[i] = c;
            out[d + i] = c * c;
        }
        let s = t as f64 / 100.0;
        out[2 * d] = s;
        out[2 * d + 1] = s * s;
        out[2 * d + 2] = s * s * s;
        out[2 * d + 3] = 1.0;
    }

    /// `FᵀF` (all of it, symmetric) into `gram` and `FᵀR` into `rhs`, both zeroed by the
    /// caller: each entry the sum of its products over the steps in their order, a multiply and
    /// then an add.
    ///
    /// The steps are taken [`STEPS_PER_BLOCK`] at a time, so that an entry stays in a register
    /// over a block instead of going through memory once per step, and the entries sixteen at a
    /// time, in four independent chains. To keep every row in whole groups of sixteen, the
    /// features are padded with zeros to a multiple of sixteen, and each row's first group
    /// starts at or below the diagonal: the entries computed below it and in the padding are
    /// dropped. Each kept entry's sum is the same, term by term, as a step-by-step one.
    fn normal_equations(&self, obs: &[f64], time: &[usize], returns: &[f64], gram: &mut [f64], rhs: &mut [f64]) {
        let m = self.feature_dim();
        let padded = m.next_multiple_of(GROUP);
        let mut block = vec![0.0; STEPS_PER_BLOCK * padded];
        let mut upper = vec![0.0; m * padded];
        for (start, times) in (0..time.len()).step_by(STEPS_PER_BLOCK).zip(time.chunks(STEPS_PER_BLOCK)) {
            for (k, &ti) in times.iter().enumerate() {
                let t = start + k;
                let features = &mut block[k * padded..k * padded + m];
                self.features(&obs[t * self.obs_dim..(t + 1) * self.obs_dim], ti, features);
            }
            let rows = &block[..times.len() * padded];
            add_block(rows, &returns[start..start + times.len()], m, padded, &mut upper, rhs);
        }
        for i in 0..m {
            for j in i..m {
                gram[i * m + j] = upper[i * padded + j];
                gram[j * m + i] = upper[i * padded + j];
            }
        }
    }

    /// Predictions for `n` steps (`obs` row-major, `time` per step).
    pub fn predict(&self, obs: &[f64], time: &[usize], out: &mut Vec<f64>) {
        out.clear();
        let Some(w) = &self.weights else {
            out.resize(time.len(), 0.0);
            return;
        };
        let mut f = vec![0.0; self.feature_dim()];
        for (t, &ti) in time.iter().enumerate() {
            self.features(&obs[t * self.obs_dim..(t + 1) * self.obs_dim], ti, &mut f);
            out.push(f.iter().zip(w).map(|(a, b)| a * b).sum());
        }
    }

    /// Fits the weights to `returns`. Keeps the old weights if every ridge level fails.
    pub fn fit(&mut self, obs: &[f64], time: &[usize], returns: &[f64]) {
        let m = self.feature_dim();
        let (mut gram, mut rhs) = (vec![0.0; m * m], vec![0.0; m]);
        self.normal_equations(obs, time, returns, &mut gram, &mut rhs);
        let mut ridge = INITIAL_RIDGE;
        for _ in 0..RIDGE_RETRIES {
            let mut a = gram.clone();
            for i in 0..m {
                a[i * m + i] += ridge;
            }
            if let Some(w) = cholesky_solve(&mut a, &rhs, m)
                && w.iter().all(|x| x.is_finite())
            {
                self.weights = Some(w);
                return;
            }
            ridge *= 10.0;
        }
    }
}

/// Adds one block of steps to `upper` (rows of `padded` entries) and to `rhs`: `rows` holds the
/// steps' features (`padded` each, zero past `m`), `returns` their returns. With AVX2 where the
/// CPU has it (four entries in a register, the same operations).
fn add_block(rows: &[f64], returns: &[f64], m: usize, padded: usize, upper: &mut [f64], rhs: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2.
        #[allow(unsafe_code)]
        unsafe {
            return add_block_avx2(rows, returns, m, padded, upper, rhs);
        }
    }
    add_block_portable(rows, returns, m, padded, upper, rhs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn add_block_avx2(rows: &[f64], returns: &[f64], m: usize, padded: usize, upper: &mut [f64], rhs: &mut [f64]) {
    add_block_portable(rows, returns, m, padded, upper, rhs)
}

/// [`add_block`]'s operations: for each row `i < m`, entries `j` from the group of sixteen that
/// holds the diagonal to the padding's end get `f_k[i] · f_k[j]` added for each step `k` of the
/// block in order.
#[inline(always)]
fn add_block_portable(rows: &[f64], returns: &[f64], m: usize, padded: usize, upper: &mut [f64], rhs: &mut [f64]) {
    let steps = returns.len();
    for i in 0..m {
        for k in 0..steps {
            rhs[i] += rows[k * padded + i] * returns[k];
        }
        let row = &mut upper[i * padded..(i + 1) * padded];
        for j in (i / GROUP * GROUP..padded).step_by(GROUP) {
            let mut acc: [f64; GROUP] = std::array::from_fn(|l| row[j + l]);
            for k in 0..steps {
                let (fi, f) = (rows[k * padded + i], &rows[k * padded + j..k * padded + j + GROUP]);
                for l in 0..GROUP {
                    acc[l] += fi * f[l];
                }
            }
            row[j..j + GROUP].copy_from_slice(&acc);
        }
    }
}

/// Solves `A x = b` for symmetric positive-definite `A` (`m × m`, overwritten by its Cholesky
/// factor). `None` if `A` is not positive definite.
fn cholesky_solve(a: &mut [f64], b: &[f64], m: usize) -> Option<Vec<f64>> {
    if !snn4hrl_core::cholesky_factor(a, m) {
        return None;
    }
    let mut y = b.to_vec();
    snn4hrl_core::cholesky_solve(a, m, &mut y);
    Some(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unfitted_predicts_zero() {
        let b = LinearFeatureBaseline::new(2);
        let mut out = Vec::new();
        b.predict(&[1.0, 2.0, 3.0, 4.0], &[0, 1], &mut out);
        assert_eq!(out, vec![0.0, 0.0]);
    }

    #[test]
    fn recovers_a_function_in_its_span() {
        // Returns generated exactly by R = 2·o − 0.5·o² + 3·(t/100) + 1 lie in the feature span,
        // so the ridge fit reproduces them; ρ = 1e-5 shrinks the weakly excited cubic time terms a
        // little (t/100 < 0.5), so the weights match to 1e-2 and the predictions to 1e-4.
        let n = 200;
        let obs: Vec<f64> = (0..n).map(|i| ((i * 37) % 23) as f64 / 7.0 - 1.5).collect();
        let time: Vec<usize> = (0..n).map(|i| i % 50).collect();
        let ret: Vec<f64> =
            (0..n).map(|i| 2.0 * obs[i] - 0.5 * obs[i] * obs[i] + 3.0 * time[i] as f64 / 100.0 + 1.0).collect();
        let mut b = LinearFeatureBaseline::new(1);
        b.fit(&obs, &time, &ret);
        let w = b.weights().unwrap();
        let want = [2.0, -0.5, 3.0, 0.0, 0.0, 1.0];
        for (x, y) in w.iter().zip(want) {
            assert!((x - y).abs() < 1e-2, "{w:?}");
        }
        let mut pred = Vec::new();
        b.predict(&obs, &time, &mut pred);
        for i in 0..n {
            assert!((pred[i] - ret[i]).abs() < 1e-4, "{} vs {}", pred[i], ret[i]);
        }
    }

    #[test]
    fn observations_are_clipped_at_ten() {
        // o = 50 is clipped to 10: features [10, 100, 0, 0, 0, 1].
        let b = LinearFeatureBaseline::with_weights(1, Some(vec![1.0, 1.0, 0.0, 0.0, 0.0, 1.0]));
        let mut out = Vec::new();
        b.predict(&[50.0], &[0], &mut out);
        assert_eq!(out, vec![111.0]);
    }

    #[test]
    fn the_blocked_normal_equations_are_the_step_by_step_sums_bit_for_bit() {
        // Step counts that fill the blocks and leave 1 and 7 over; feature counts below one
        // group of sixteen, at it, between and above (obs_dim 1, 2, 3, 4, 6, 13, 50 gives m = 6,
        // 8, 10, 12, 16, 30, 104): every entry of FᵀF and FᵀR equal to the sum taken one step at
        // a time, as the fit did before.
        let mut rng = snn4hrl_core::Rng::new(2);
        for obs_dim in [1, 2, 3, 4, 6, 13, 50] {
            for n in [1, 7, 8, 9, 15, 64, 201] {
                let b = LinearFeatureBaseline::new(obs_dim);
                let m = b.feature_dim();
                let obs: Vec<f64> = (0..n * obs_dim).map(|_| 12.0 * rng.normal()).collect();
                let time: Vec<usize> = (0..n).map(|_| rng.below(500)).collect();
                let returns: Vec<f64> = (0..n).map(|_| 100.0 * rng.normal()).collect();
                let (mut gram, mut rhs) = (vec![0.0; m * m], vec![0.0; m]);
                b.normal_equations(&obs, &time, &returns, &mut gram, &mut rhs);
                let (mut want_gram, mut want_rhs, mut f) = (vec![0.0; m * m], vec![0.0; m], vec![0.0; m]);
                for t in 0..n {
                    b.features(&obs[t * obs_dim..(t + 1) * obs_dim], time[t], &mut f);
                    for i in 0..m {
                        want_rhs[i] += f[i] * returns[t];
                        for j in i..m {
                            want_gram[i * m + j] += f[i] * f[j];
                        }
                    }
                }
                for i in 0..m {
                    for j in 0..i {
                        want_gram[i * m + j] = want_gram[j * m + i];
                    }
                }
                let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&gram), bits(&want_gram), "FᵀF, obs_dim {obs_dim}, {n} steps");
                assert_eq!(bits(&rhs), bits(&want_rhs), "FᵀR, obs_dim {obs_dim}, {n} steps");
            }
        }
    }

    #[test]
    fn cholesky_known_system() {
        // A = [[4, 2], [2, 3]], b = [2, 1] → x = [0.5, 0].
        let mut a = vec![4.0, 2.0, 2.0, 3.0];
        let x = cholesky_solve(&mut a, &[2.0, 1.0], 2).unwrap();
        assert!((x[0] - 0.5).abs() < 1e-15 && x[1].abs() < 1e-15);
        let mut not_pd = vec![1.0, 2.0, 2.0, 1.0];
        assert!(cholesky_solve(&mut not_pd, &[1.0, 1.0], 2).is_none());
    }
}
