//! The statistics that decide the paper's claims: a Wilson interval for a share, a bootstrap
//! interval for a difference of means (or of spreads), and the Mann–Whitney rank test.
//!
//! Everything is exact or seeded, so a summary redrawn from the same runs prints the same
//! numbers:
//! * the Mann–Whitney p-value is the exact permutation p-value of the U statistic (ties get mid
//!   ranks) when the two groups have at most [`EXACT_SPLITS`] ways to be split, and otherwise
//!   the share of [`PERMUTATIONS`] seeded random splits;
//! * the bootstrap resamples each group [`RESAMPLES`] times from a fixed seed.

use snn4hrl_core::Rng;

/// z of a two-sided 95 % interval.
const Z95: f64 = 1.959_963_984_540_054;
/// Bootstrap resamples of each interval.
pub const RESAMPLES: usize = 10_000;
/// The largest number of splits the rank test enumerates exactly (C(20, 10) = 184,756).
pub const EXACT_SPLITS: u64 = 200_000;
/// Random splits of the rank test beyond [`EXACT_SPLITS`].
pub const PERMUTATIONS: usize = 100_000;
/// Seed of the bootstrap's and the random splits' stream.
const SEED: u64 = 2017;

/// A two-sided 95 % interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

impl Interval {
    /// Whether the interval lies wholly above (`Some(true)`) or below (`Some(false)`) zero.
    pub fn side_of_zero(&self) -> Option<bool> {
        if self.low > 0.0 {
            Some(true)
        } else if self.high < 0.0 {
            Some(false)
        } else {
            None
        }
    }
}

/// The Wilson score interval (95 %) of the share `k / n`; `[0, 1]` when `n` is 0.
pub fn wilson(k: usize, n: usize) -> Interval {
    if n == 0 {
        return Interval { low: 0.0, high: 1.0 };
    }
    let (n, p) = (n as f64, k as f64 / n as f64);
    let z2 = Z95 * Z95;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z95 / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Interval { low: (centre - half).max(0.0), high: (centre + half).min(1.0) }
}

/// Mean of `v` (NaN when empty).
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Standard deviation of `v` over `n` (the curves' spread; 0 for one value).
pub fn std(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

/// A percentile-bootstrap 95 % interval of `statistic(a) − statistic(b)`, each group resampled
/// with replacement on its own. Both groups must be non-empty.
pub fn bootstrap_difference(a: &[f64], b: &[f64], statistic: fn(&[f64]) -> f64) -> Interval {
    assert!(!a.is_empty() && !b.is_empty(), "bootstrap of an empty group");
    let mut rng = Rng::new(SEED);
    let (mut ra, mut rb) = (vec![0.0; a.len()], vec![0.0; b.len()]);
    let mut diffs: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            for x in ra.iter_mut() {
                *x = a[rng.below(a.len())];
            }
            for x in rb.iter_mut() {
                *x = b[rng.below(b.len())];
            }
            statistic(&ra) - statistic(&rb)
        })
        .collect();
    diffs.sort_by(f64::total_cmp);
    let at = |q: f64| diffs[((q * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
    Interval { low: at(0.025), high: at(0.975) }
}

/// The Mann–Whitney test of `a` against `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RankTest {
    /// U of `a`: pairs (x in a, y in b) with x > y, ties counted one half.
    pub u: f64,
    /// Two-sided p-value: the chance under exchangeability of a U at least as far from its
    /// mean `n_a n_b / 2` as this one.
    pub p: f64,
    /// Whether `p` was enumerated exactly (else it is from [`PERMUTATIONS`] random splits).
    pub exact: bool,
}

/// Mid ranks (1-based) of `values`.
fn mid_ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    let mut ranks = vec![0.0; values.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && values[order[end]] == values[order[start]] {
            end += 1;
        }
        let rank = (start + end + 1) as f64 / 2.0;
        for &i in &order[start..end] {
            ranks[i] = rank;
        }
        start = end;
    }
    ranks
}

/// Number of ways to choose `k` of `n` (saturating).
fn choose(n: usize, k: usize) -> u64 {
    let k = k.min(n - k);
    (0..k).fold(1u64, |c, i| c.saturating_mul((n - i) as u64) / (i as u64 + 1))
}

/// Calls `f` with every `k`-subset of `0..n`, in lexicographic order.
fn for_each_subset(n: usize, k: usize, mut f: impl FnMut(&[usize])) {
    let mut idx: Vec<usize> = (0..k).collect();
    loop {
        f(&idx);
        let Some(i) = (0..k).rev().find(|&i| idx[i] != i + n - k) else { return };
        idx[i] += 1;
        for j in i + 1..k {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

/// The Mann–Whitney rank test of `a` against `b` (both non-empty).
pub fn mann_whitney(a: &[f64], b: &[f64]) -> RankTest {
    assert!(!a.is_empty() && !b.is_empty(), "rank test of an empty group");
    let all: Vec<f64> = a.iter().chain(b).copied().collect();
    let ranks = mid_ranks(&all);
    let (na, n) = (a.len(), all.len());
    let u_of = |rank_sum: f64| rank_sum - (na * (na + 1)) as f64 / 2.0;
    let u = u_of(ranks[..na].iter().sum());
    let centre = (na * b.len()) as f64 / 2.0;
    // A tolerance for the half ranks' sums, which are exact in binary but summed in any order.
    let far = |v: f64| (u_of(v) - centre).abs() >= (u - centre).abs() - 1e-9;
    let splits = choose(n, na);
    if splits <= EXACT_SPLITS {
        let mut hits = 0u64;
        for_each_subset(n, na, |s| hits += far(s.iter().map(|&i| ranks[i]).sum()) as u64);
        return RankTest { u, p: hits as f64 / splits as f64, exact: true };
    }
    let mut rng = Rng::new(SEED);
    let mut pool: Vec<f64> = ranks.clone();
    let mut hits = 1; // the observed split itself
    for _ in 0..PERMUTATIONS {
        for i in 0..na {
            let j = i + rng.below(n - i);
            pool.swap(i, j);
        }
        hits += far(pool[..na].iter().sum()) as usize;
    }
    RankTest { u, p: hits as f64 / (PERMUTATIONS + 1) as f64, exact: false }
}

/// The Kruskal–Wallis test that `groups` (at least two, none empty) do not all come from one
/// distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupTest {
    /// The H statistic (mid ranks; not corrected for ties, which the permutation p allows for).
    pub h: f64,
    /// The share of [`PERMUTATIONS`] seeded random reassignments of the values to groups of the
    /// same sizes whose H is at least this one (the observed one counted).
    pub p: f64,
}

/// H of the mid ranks `ranks` cut into consecutive groups of `sizes`.
fn kruskal_h(ranks: &[f64], sizes: &[usize]) -> f64 {
    let n = ranks.len() as f64;
    let mut at = 0;
    let mut sum = 0.0;
    for &k in sizes {
        let r: f64 = ranks[at..at + k].iter().sum();
        sum += r * r / k as f64;
        at += k;
    }
    12.0 / (n * (n + 1.0)) * sum - 3.0 * (n + 1.0)
}

/// The Kruskal–Wallis test of `groups`.
pub fn kruskal_wallis(groups: &[Vec<f64>]) -> GroupTest {
    assert!(groups.len() >= 2 && groups.iter().all(|g| !g.is_empty()), "Kruskal–Wallis needs two non-empty groups");
    let all: Vec<f64> = groups.iter().flatten().copied().collect();
    let sizes: Vec<usize> = groups.iter().map(Vec::len).collect();
    let mut ranks = mid_ranks(&all);
    let h = kruskal_h(&ranks, &sizes);
    let mut rng = Rng::new(SEED);
    let mut hits = 1;
    for _ in 0..PERMUTATIONS {
        for i in (1..ranks.len()).rev() {
            ranks.swap(i, rng.below(i + 1));
        }
        hits += (kruskal_h(&ranks, &sizes) >= h - 1e-9) as usize;
    }
    GroupTest { h, p: hits as f64 / (PERMUTATIONS + 1) as f64 }
}

/// Absolute deviations of `v` from its median: the spread a rank test compares (a rank
/// Brown–Forsythe test).
pub fn deviations_from_median(v: &[f64]) -> Vec<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = if s.len() % 2 == 1 { s[s.len() / 2] } else { (s[s.len() / 2 - 1] + s[s.len() / 2]) / 2.0 };
    v.iter().map(|x| (x - m).abs()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_the_textbook_values() {
        // Brown, Cai & DasGupta (2001); e.g. 8 of 10: 0.490 … 0.943.
        let w = wilson(8, 10);
        assert!((w.low - 0.4902).abs() < 1e-4 && (w.high - 0.9433).abs() < 1e-4, "{w:?}");
        let w = wilson(5, 5);
        assert!((w.low - 0.5655).abs() < 1e-4 && w.high == 1.0, "{w:?}");
        let w = wilson(0, 10);
        assert!(w.low == 0.0 && (w.high - 0.2775).abs() < 1e-4, "{w:?}");
    }

    #[test]
    fn rank_test_enumerates_the_known_null_distribution() {
        // Three against three, fully separated: U = 0; 2 of the C(6, 3) = 20 splits are as far.
        let t = mann_whitney(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]);
        assert_eq!((t.u, t.exact), (0.0, true));
        assert!((t.p - 0.1).abs() < 1e-12, "{t:?}");
        // Identical groups: every split is as far as the observed one.
        let t = mann_whitney(&[0.0; 4], &[0.0; 5]);
        assert_eq!((t.u, t.p), (10.0, 1.0));
        // Ties across the groups get mid ranks: a = {1, 2}, b = {2, 3} → U = 0.5 + 0 + … = 0.5.
        let t = mann_whitney(&[1.0, 2.0], &[2.0, 3.0]);
        assert_eq!(t.u, 0.5);
        // 10 against 10, separated: p = 2 / C(20, 10).
        let a: Vec<f64> = (0..10).map(f64::from).collect();
        let b: Vec<f64> = (10..20).map(f64::from).collect();
        let t = mann_whitney(&b, &a);
        assert_eq!(t.u, 100.0);
        assert!((t.p - 2.0 / 184_756.0).abs() < 1e-15, "{t:?}");
    }

    #[test]
    fn rank_test_samples_splits_beyond_the_exact_limit_and_agrees_with_the_exact_p() {
        // 12 against 12 (2.7 million splits), b shifted by 3.5: U = 108, and the exact p
        // (counted by rank sums) is 0.03872.
        let a: Vec<f64> = (0..12).map(|i| i as f64 + 3.5).collect();
        let b: Vec<f64> = (0..12).map(f64::from).collect();
        let t = mann_whitney(&a, &b);
        assert_eq!((t.u, t.exact), (108.0, false));
        // 100,000 splits: the standard error of the estimate is 0.0006.
        assert!((t.p - 0.03872).abs() < 0.003, "{t:?}");
    }

    #[test]
    fn bootstrap_interval_covers_the_difference_and_is_deterministic() {
        let a = [1.0, 1.2, 0.8, 1.1, 0.9];
        let b = [0.0, 0.1, -0.1, 0.05, -0.05];
        let i = bootstrap_difference(&a, &b, mean);
        assert!(i.low > 0.7 && i.high < 1.3 && i.low < 1.0 && i.high > 1.0, "{i:?}");
        assert_eq!(i.side_of_zero(), Some(true));
        assert_eq!(bootstrap_difference(&a, &b, mean), i);
        // Equal groups: an interval around zero.
        let i = bootstrap_difference(&a, &a, mean);
        assert_eq!(i.side_of_zero(), None);
        // Spreads: a has the larger.
        assert_eq!(bootstrap_difference(&a, &[1.0, 1.01, 0.99, 1.0, 1.0], std).side_of_zero(), Some(true));
    }

    #[test]
    fn kruskal_wallis_separates_distinct_groups_and_not_one_group_cut_in_parts() {
        // Five groups of two, fully separated: H = 12/(10·11) Σ R²/2 − 33 with rank sums
        // 3, 7, 11, 15, 19: 8.7273; only the 5! = 120 orderings of the pairs are as extreme
        // among the 10! / 2⁵ = 113,400 assignments, so p = 0.00106 (100,000 random ones: a
        // standard error of 0.0001).
        let groups: Vec<Vec<f64>> = (0..5).map(|g| vec![2.0 * g as f64, 2.0 * g as f64 + 1.0]).collect();
        let t = kruskal_wallis(&groups);
        assert!((t.h - 8.7273).abs() < 1e-4, "{t:?}");
        assert!((t.p - 120.0 / 113_400.0).abs() < 4e-4, "{t:?}");
        // The same values dealt out so every group spans the range: no difference.
        let mixed: Vec<Vec<f64>> = (0..5).map(|g| vec![g as f64, 9.0 - g as f64]).collect();
        let t = kruskal_wallis(&mixed);
        assert!(t.h.abs() < 1e-9 && t.p == 1.0, "{t:?}");
    }

    #[test]
    fn deviations_are_taken_from_the_median() {
        assert_eq!(deviations_from_median(&[1.0, 2.0, 10.0]), vec![1.0, 0.0, 8.0]);
        assert_eq!(deviations_from_median(&[1.0, 3.0]), vec![1.0, 1.0]);
    }
}
