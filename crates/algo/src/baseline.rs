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
        let mut gram = vec![0.0; m * m];
        let mut rhs = vec![0.0; m];
        let mut f = vec![0.0; m];
        for (t, &ti) in time.iter().enumerate() {
            self.features(&obs[t * self.obs_dim..(t + 1) * self.obs_dim], ti, &mut f);
            for i in 0..m {
                rhs[i] += f[i] * returns[t];
                let fi = f[i];
                // Upper triangle only; mirrored below.
                for j in i..m {
                    gram[i * m + j] += fi * f[j];
                }
            }
        }
        for i in 0..m {
            for j in 0..i {
                gram[i * m + j] = gram[j * m + i];
            }
        }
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
    fn cholesky_known_system() {
        // A = [[4, 2], [2, 3]], b = [2, 1] → x = [0.5, 0].
        let mut a = vec![4.0, 2.0, 2.0, 3.0];
        let x = cholesky_solve(&mut a, &[2.0, 1.0], 2).unwrap();
        assert!((x[0] - 0.5).abs() < 1e-15 && x[1].abs() < 1e-15);
        let mut not_pd = vec![1.0, 2.0, 2.0, 1.0];
        assert!(cholesky_solve(&mut not_pd, &[1.0, 1.0], 2).is_none());
    }
}
