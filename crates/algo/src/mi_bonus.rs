//! The mutual-information bonus of paper §4.3 (Algorithm 1) and the grid estimate of `I(Z; C)`.
//!
//! The CoM plane is cut into square cells of side `1 / mesh_density`. From the current batch
//! only (no memory across iterations), `m_c(z)` counts the steps of latent `z` whose CoM fell in
//! cell `c`, and `p̂(z | c) = m_c(z) / Σ_z' m_c(z')`. Each step's reward is changed to
//! `r_t + α_H · log p̂(z_n | c_t)` (≤ 0; a step counts itself, so `p̂ > 0`).
//!
//! `I(Z; C) = H(Z) − H(Z | C)`, both from the same counts, is at most `ln K` nats.

use std::collections::BTreeMap;

/// Visitation counts per grid cell and latent.
#[derive(Clone, Debug)]
pub struct VisitationGrid {
    latent_dim: usize,
    mesh_density: f64,
    counts: BTreeMap<(i64, i64), Vec<u32>>,
    total: usize,
}

impl VisitationGrid {
    /// Counts the steps with centres of mass `com` and latents `latents`.
    pub fn new(com: &[[f64; 2]], latents: &[usize], latent_dim: usize, mesh_density: f64) -> Self {
        assert!(latent_dim > 0 && mesh_density > 0.0);
        let mut g = VisitationGrid { latent_dim, mesh_density, counts: BTreeMap::new(), total: 0 };
        for (c, &z) in com.iter().zip(latents) {
            g.counts.entry(g.cell(*c)).or_insert_with(|| vec![0; latent_dim])[z] += 1;
            g.total += 1;
        }
        g
    }

    /// The cell holding point `c`.
    pub fn cell(&self, c: [f64; 2]) -> (i64, i64) {
        ((c[0] * self.mesh_density).floor() as i64, (c[1] * self.mesh_density).floor() as i64)
    }

    /// Number of distinct cells visited.
    pub fn visited_cells(&self) -> usize {
        self.counts.len()
    }

    /// `log p̂(z | cell of c)`; `-∞` for a point that was never counted under `z`.
    pub fn log_posterior(&self, c: [f64; 2], z: usize) -> f64 {
        match self.counts.get(&self.cell(c)) {
            Some(m) => (m[z] as f64 / m.iter().map(|&v| v as f64).sum::<f64>()).ln(),
            None => f64::NEG_INFINITY,
        }
    }

    /// Grid estimate of `I(Z; C)` in nats.
    pub fn mutual_information(&self) -> f64 {
        let n = self.total as f64;
        let mut pz = vec![0.0; self.latent_dim];
        let mut h_z_given_c = 0.0;
        for m in self.counts.values() {
            let mc: f64 = m.iter().map(|&v| v as f64).sum();
            for (z, &v) in m.iter().enumerate() {
                if v > 0 {
                    let v = v as f64;
                    pz[z] += v;
                    h_z_given_c -= (v / n) * (v / mc).ln();
                }
            }
        }
        entropy_of_counts(&pz, n) - h_z_given_c
    }
}

/// Entropy, nats, of the frequencies `counts` of `n` draws (a zero count adds nothing): `H(Z)`
/// of the grid's estimate and of the MLP posterior's bound.
pub(crate) fn entropy_of_counts(counts: &[f64], n: f64) -> f64 {
    counts.iter().filter(|&&v| v > 0.0).map(|&v| -(v / n) * (v / n).ln()).sum()
}

/// Adds `coef · log p̂(z_t | c_t)` to every reward (paper Algorithm 1); returns the grid.
pub fn add_mi_bonus(
    rewards: &mut [f64],
    com: &[[f64; 2]],
    latents: &[usize],
    latent_dim: usize,
    mesh_density: f64,
    coef: f64,
) -> VisitationGrid {
    let grid = VisitationGrid::new(com, latents, latent_dim, mesh_density);
    if coef != 0.0 {
        for t in 0..rewards.len() {
            rewards[t] += coef * grid.log_posterior(com[t], latents[t]);
        }
    }
    grid
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bonus_on_a_hand_built_batch() {
        // mesh_density 10 → cells of side 0.1. Steps:
        //   (0.05, 0.05) z=0, (0.02, 0.09) z=0, (0.07, 0.01) z=1  → cell (0,0): m = [2, 1]
        //   (−0.05, 0.0) z=1                                        → cell (−1,0): m = [0, 1]
        // p̂(0|c₀) = 2/3, p̂(1|c₀) = 1/3, p̂(1|c₋₁) = 1. With α = 0.1 and zero rewards the bonus is
        // [0.1·ln(2/3), 0.1·ln(2/3), 0.1·ln(1/3), 0].
        let com = [[0.05, 0.05], [0.02, 0.09], [0.07, 0.01], [-0.05, 0.0]];
        let z = [0, 0, 1, 1];
        let mut r = [0.0; 4];
        let g = add_mi_bonus(&mut r, &com, &z, 2, 10.0, 0.1);
        let want = [0.1 * (2.0f64 / 3.0).ln(), 0.1 * (2.0f64 / 3.0).ln(), 0.1 * (1.0f64 / 3.0).ln(), 0.0];
        for (a, b) in r.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{r:?}");
        }
        assert_eq!(g.visited_cells(), 2);
        // I(Z;C): p(z) = [1/2, 1/2] → H(Z) = ln 2. H(Z|C) = ¾·H(2/3, 1/3) + ¼·0.
        let h = -(2.0f64 / 3.0) * (2.0f64 / 3.0).ln() - (1.0f64 / 3.0) * (1.0f64 / 3.0).ln();
        let want_mi = std::f64::consts::LN_2 - 0.75 * h;
        assert!((g.mutual_information() - want_mi).abs() < 1e-15);
    }

    #[test]
    fn mutual_information_extremes() {
        // Each latent in its own cell: I = H(Z) = ln 3. All latents in one cell equally: I = 0.
        let com = [[0.0, 0.0], [5.0, 0.0], [0.0, 5.0]];
        let g = VisitationGrid::new(&com, &[0, 1, 2], 3, 1.0);
        assert!((g.mutual_information() - 3.0f64.ln()).abs() < 1e-15);
        let g = VisitationGrid::new(&[[0.1, 0.1]; 3], &[0, 1, 2], 3, 1.0);
        assert!(g.mutual_information().abs() < 1e-15);
    }

    #[test]
    fn zero_coefficient_leaves_rewards() {
        let mut r = [1.5, -2.0];
        add_mi_bonus(&mut r, &[[0.0, 0.0], [0.0, 0.0]], &[0, 1], 2, 10.0, 0.0);
        assert_eq!(r, [1.5, -2.0]);
    }
}
