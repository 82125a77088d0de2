//! The span of skills (paper §7.1, Figure 2): what each latent of a pre-trained SNN does, and
//! over the SNNs of one setting, the share with both a forward and a backward skill.
//!
//! A latent's motion is read from its [`visit`](crate::visit) row, against the reach of the
//! SNN's farthest latent (`far`, the largest distance of a latent's mean final CoM from the
//! start):
//! * it has a direction when its mean final CoM lies at least [`MIN_RELATIVE_DISTANCE`] · `far`
//!   away: **forward** within [`DIRECTION_TOLERANCE_DEG`] of the +x axis (the robot's initial
//!   heading), **backward** within as much of −x, **sideways** between;
//! * otherwise it **turns** when its CoM path is still that long (it moves but comes back, or
//!   its rollouts scatter), and it is **still** (a dead skill) when it is not.

use std::fmt::Write as _;

use crate::decide::{Relation, decide, p_text};
use crate::stats::{self, Interval};
use crate::visit::VisitReport;

/// A skill "goes forward" (backward) when its mean final CoM lies within this many degrees of
/// the +x (−x) axis…
pub const DIRECTION_TOLERANCE_DEG: f64 = 45.0;
/// … and at least this fraction of the farthest skill's distance away (a skill that barely moves
/// has no direction).
pub const MIN_RELATIVE_DISTANCE: f64 = 0.25;

/// What one latent does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// Ends along +x.
    Forward,
    /// Ends along −x.
    Backward,
    /// Ends away from the start, off both axes.
    Sideways,
    /// Moves, but its mean final CoM stays near the start.
    Turning,
    /// Barely moves.
    Still,
}

impl Motion {
    /// Its name in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Motion::Forward => "forward",
            Motion::Backward => "backward",
            Motion::Sideways => "sideways",
            Motion::Turning => "turning",
            Motion::Still => "still",
        }
    }
}

/// The motion of every latent of `report`, in latent order.
pub fn motions(report: &VisitReport) -> Vec<Motion> {
    let dist = |r: &crate::visit::LatentRow| r.mean_final[0].hypot(r.mean_final[1]);
    let far = report.rows.iter().map(dist).fold(0.0, f64::max);
    report
        .rows
        .iter()
        .map(|r| {
            if r.rollouts == 0 || far == 0.0 {
                return Motion::Still;
            }
            if dist(r) >= MIN_RELATIVE_DISTANCE * far {
                let angle = r.mean_final[1].atan2(r.mean_final[0]).to_degrees().abs();
                if angle <= DIRECTION_TOLERANCE_DEG {
                    Motion::Forward
                } else if angle >= 180.0 - DIRECTION_TOLERANCE_DEG {
                    Motion::Backward
                } else {
                    Motion::Sideways
                }
            } else if r.mean_path_length >= MIN_RELATIVE_DISTANCE * far {
                Motion::Turning
            } else {
                Motion::Still
            }
        })
        .collect()
}

/// (forward, backward) skills of a visitation table.
pub fn directions(report: &VisitReport) -> (usize, usize) {
    let m = motions(report);
    let count = |x: Motion| m.iter().filter(|&&y| y == x).count();
    (count(Motion::Forward), count(Motion::Backward))
}

/// One pre-trained SNN of a setting.
#[derive(Clone, Debug)]
pub struct Snn {
    /// Its pre-training seed.
    pub seed: u64,
    /// Each latent's motion.
    pub motions: Vec<Motion>,
    /// Its grid estimate of I(Z; C), nats.
    pub mutual_information: f64,
    /// The bound on I(Z; C) of an MLP posterior fitted to its rollouts, nats.
    pub posterior_information: Option<f64>,
}

impl Snn {
    /// The SNN of `seed` whose visitation table is `report`.
    pub fn new(seed: u64, report: &VisitReport) -> Snn {
        Snn {
            seed,
            motions: motions(report),
            mutual_information: report.mutual_information,
            posterior_information: report.posterior_information,
        }
    }

    fn has(&self, wanted: &[Motion]) -> bool {
        self.motions.iter().any(|m| wanted.contains(m))
    }

    /// Whether it has both a forward and a backward skill (the paper's claim).
    pub fn forward_and_backward(&self) -> bool {
        self.has(&[Motion::Forward]) && self.has(&[Motion::Backward])
    }

    /// Whether it has a sideways or a turning skill.
    pub fn sideways_or_turning(&self) -> bool {
        self.has(&[Motion::Sideways, Motion::Turning])
    }

    /// Its dead (still) skills.
    pub fn still(&self) -> usize {
        self.motions.iter().filter(|&&m| m == Motion::Still).count()
    }
}

/// The SNNs of one pre-training setting.
#[derive(Clone, Debug)]
pub struct Setting {
    /// How the tables name it (e.g. `bilinear, α_H = 0.01`).
    pub label: String,
    /// Its finished SNNs, by seed.
    pub snns: Vec<Snn>,
    /// Of how many planned.
    pub planned: usize,
    /// The setting it is set against (index into the same list): its integration without the
    /// bonus, the same seeds starting from the same networks.
    pub reference: Option<usize>,
    /// The paper's claim about its share with a forward and a backward skill, and that share.
    pub claim: Option<(&'static str, f64)>,
}

impl Setting {
    /// (SNNs with both a forward and a backward skill, SNNs).
    fn both(&self) -> (usize, usize) {
        (self.snns.iter().filter(|x| x.forward_and_backward()).count(), self.snns.len())
    }

    fn indicator(&self, f: fn(&Snn) -> bool) -> Vec<f64> {
        self.snns.iter().map(|s| f(s) as u8 as f64).collect()
    }

    fn information(&self) -> Vec<f64> {
        self.snns.iter().map(|s| s.mutual_information).collect()
    }

    /// The MLP posterior's bounds, of the SNNs that have one.
    fn posterior_information(&self) -> Vec<f64> {
        self.snns.iter().filter_map(|s| s.posterior_information).collect()
    }
}

fn percent(x: f64) -> String {
    format!("{:.0} %", 100.0 * x)
}

fn interval_percent(i: Interval) -> String {
    format!("{:.0}–{:.0} %", 100.0 * i.low, 100.0 * i.high)
}

/// The claim that `a` is higher than `b`, decided ([`crate::decide`]), for the tables.
fn difference(a: &[f64], b: &[f64], as_percent: bool) -> String {
    if a.len() < 2 || b.len() < 2 {
        return "too few SNNs yet".into();
    }
    let d = decide(Relation::Higher, a, b);
    let (i, p, v) = (d.interval, p_text(d.p), d.verdict.name());
    if as_percent {
        format!("{:+.0} pts [{:+.0}, {:+.0}], p {p}, **{v}**", 100.0 * d.difference, 100.0 * i.low, 100.0 * i.high)
    } else {
        format!("{:+.3} [{:+.3}, {:+.3}], p {p}, **{v}**", d.difference, i.low, i.high)
    }
}

/// Whether a measured share `k` of `n` agrees with the paper's `share`: contradicted when its
/// Wilson interval leaves the paper's share out, consistent when it holds it.
pub fn share_verdict(k: usize, n: usize, share: f64) -> &'static str {
    let i = stats::wilson(k, n);
    if share < i.low - 1e-12 || share > i.high + 1e-12 { "contradicted" } else { "consistent" }
}

/// The share of each setting's SNNs with a forward and a backward skill, with its Wilson
/// interval, as the rows of a [`crate::plot::shares_png`] figure (settings with no SNN yet left
/// out).
pub fn shares(settings: &[Setting]) -> Vec<crate::plot::Share> {
    settings
        .iter()
        .filter(|s| !s.snns.is_empty())
        .map(|s| {
            let (k, n) = s.both();
            let i = stats::wilson(k, n);
            crate::plot::Share { label: s.label.clone(), share: k as f64 / n as f64, low: i.low, high: i.high, n }
        })
        .collect()
}

/// The rule that picks Figure 5's "SNN with the MI bonus" from the sweep, fixed before its
/// results: among the `candidates` (indices into `settings`: the settings with a bonus), the
/// most diverse is the one with the highest share of SNNs with both a forward and a backward
/// skill, then the highest mean I(Z; C); it is chosen when that share beats the `default`'s
/// (the paper's Figure 4 value) as a claim over SNNs is reproduced ([`crate::decide`]), and
/// otherwise the sweep cannot tell and the default stays. Returns the chosen index and why, in
/// a sentence; `None` while a candidate has fewer than two SNNs.
pub fn choose(settings: &[Setting], candidates: &[usize], default: usize) -> Option<(usize, String)> {
    if candidates.iter().chain([&default]).any(|&i| settings.get(i).is_none_or(|s| s.snns.len() < 2)) {
        return None;
    }
    let share = |i: usize| stats::mean(&settings[i].indicator(Snn::forward_and_backward));
    let info = |i: usize| stats::mean(&settings[i].information());
    let best = *candidates.iter().max_by(|&&a, &&b| share(a).total_cmp(&share(b)).then(info(a).total_cmp(&info(b))))?;
    let (b, d) = (&settings[best], &settings[default]);
    if best == default {
        return Some((
            default,
            format!("{} has the highest share of SNNs with both directions ({:.0} %)", d.label, 100.0 * share(default)),
        ));
    }
    let verdict =
        decide(Relation::Higher, &b.indicator(Snn::forward_and_backward), &d.indicator(Snn::forward_and_backward));
    let numbers = format!(
        "{} has the highest share ({:.0} %) against {:.0} % for {}: {:+.0} pts [{:+.0}, {:+.0}], p {}",
        b.label,
        100.0 * share(best),
        100.0 * share(default),
        d.label,
        100.0 * verdict.difference,
        100.0 * verdict.interval.low,
        100.0 * verdict.interval.high,
        p_text(verdict.p)
    );
    Some(if verdict.verdict == crate::decide::Verdict::Reproduced {
        (best, format!("{numbers}, reproduced: the sweep chooses it"))
    } else {
        (default, format!("{numbers}, {}: the sweep cannot tell, so the paper's value stays", verdict.verdict.name()))
    })
}

/// The span-of-skills tables of `settings`, in markdown: one row per setting; the paper's
/// shares against the measured ones; each setting against its reference and each pair of
/// `contrasts` (first, second: the claim that the first is higher), decided; and the latents
/// whose motion changed against the reference's.
pub fn tables(settings: &[Setting], contrasts: &[(usize, usize)]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| setting | SNNs | forward and backward | 95 % Wilson interval | sideways or turning | I(Z; C), grid, nats (mean ± std) | I(Z; C), MLP bound | still skills |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for set in settings {
        let n = set.snns.len();
        if n == 0 {
            let _ = writeln!(s, "| {} | 0 of {} | — | — | — | — | — | — |", set.label, set.planned);
            continue;
        }
        let (both, _) = set.both();
        let side = set.snns.iter().filter(|x| x.sideways_or_turning()).count();
        let info = set.information();
        let bound = set.posterior_information();
        let bound = if bound.is_empty() {
            "—".to_string()
        } else {
            format!("{:.3} ± {:.3}", stats::mean(&bound), stats::std(&bound))
        };
        let still: usize = set.snns.iter().map(Snn::still).sum();
        let skills: usize = set.snns.iter().map(|x| x.motions.len()).sum();
        let _ = writeln!(
            s,
            "| {} | {n}{} | {both} ({}) | {} | {side} ({}) | {:.3} ± {:.3} | {bound} | {still} of {skills} |",
            set.label,
            if n < set.planned { format!(" of {}", set.planned) } else { String::new() },
            percent(both as f64 / n as f64),
            interval_percent(stats::wilson(both, n)),
            percent(side as f64 / n as f64),
            stats::mean(&info),
            stats::std(&info),
        );
    }
    let claimed: Vec<&Setting> = settings.iter().filter(|x| x.claim.is_some() && !x.snns.is_empty()).collect();
    if !claimed.is_empty() {
        let _ = writeln!(
            s,
            "\nThe paper's shares: consistent when the 95 % Wilson interval holds the paper's share, contradicted when it leaves it out.\n"
        );
        let _ = writeln!(s, "| claim | setting | measured | 95 % interval | verdict |");
        let _ = writeln!(s, "|---|---|---|---|---|");
        for set in claimed {
            let Some((text, share)) = set.claim else { continue };
            let (k, n) = set.both();
            let _ = writeln!(
                s,
                "| {text} | {} | {k} of {n} | {} | **{}** |",
                set.label,
                interval_percent(stats::wilson(k, n)),
                share_verdict(k, n, share)
            );
        }
    }
    let against: Vec<(&Setting, &Setting)> =
        settings.iter().filter_map(|set| Some((set, settings.get(set.reference?)?))).collect();
    let versus: Vec<(&Setting, &Setting)> =
        contrasts.iter().filter_map(|&(a, b)| Some((settings.get(a)?, settings.get(b)?))).collect();
    if !against.is_empty() || !versus.is_empty() {
        let _ = writeln!(
            s,
            "\nThe claim that the first setting is higher than the second: the difference of means over SNNs [bootstrap 95 % interval], the Mann–Whitney p, the verdict (reproduced when the interval lies above zero and p < 0.05, contradicted when below and p < 0.05, undecided otherwise):\n"
        );
        let _ = writeln!(s, "| setting | against | forward and backward | I(Z; C), grid | I(Z; C), MLP bound |");
        let _ = writeln!(s, "|---|---|---|---|---|");
        for (set, base) in against.iter().chain(&versus) {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} |",
                set.label,
                base.label,
                difference(&set.indicator(Snn::forward_and_backward), &base.indicator(Snn::forward_and_backward), true),
                difference(&set.information(), &base.information(), false),
                difference(&set.posterior_information(), &base.posterior_information(), false),
            );
        }
        let _ = writeln!(
            s,
            "\nLatents whose motion changed against the setting without the bonus (same seed, same initial network):\n"
        );
        for (set, base) in &against {
            let mut per_seed = Vec::new();
            for snn in &set.snns {
                let Some(b) = base.snns.iter().find(|b| b.seed == snn.seed) else { continue };
                let changed: Vec<String> = snn
                    .motions
                    .iter()
                    .zip(&b.motions)
                    .enumerate()
                    .filter(|(_, (m, o))| m != o)
                    .map(|(z, (m, o))| format!("z{z} {}→{}", o.name(), m.name()))
                    .collect();
                let what = if changed.is_empty() { "none".to_string() } else { changed.join(", ") };
                per_seed.push(format!("s{}: {what}", snn.seed));
            }
            let _ = writeln!(
                s,
                "- {}: {}",
                set.label,
                if per_seed.is_empty() { "no common seeds".into() } else { per_seed.join("; ") }
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::visit::LatentRow;

    fn row(latent: usize, x: f64, y: f64, path: f64) -> LatentRow {
        let d = x.hypot(y);
        LatentRow {
            latent,
            rollouts: 10,
            mean_final: [x, y],
            mean_distance: d,
            mean_path_length: path,
            mean_return: 0.0,
        }
    }

    fn report(rows: Vec<LatentRow>, mi: f64) -> VisitReport {
        VisitReport {
            num_skills: rows.len(),
            rows,
            mutual_information: mi,
            posterior_information: Some(mi / 2.0),
            mesh_density: 10.0,
        }
    }

    #[test]
    fn each_motion_is_read_against_the_farthest_latent() {
        let r = report(
            vec![
                row(0, 4.0, 0.5, 4.2),   // forward
                row(1, -3.0, -1.0, 3.3), // backward
                row(2, 0.2, 2.0, 2.1),   // sideways (84°)
                row(3, 0.3, 0.1, 3.0),   // comes back: turning
                row(4, 0.1, 0.0, 0.2),   // still
                row(5, 2.0, 2.0, 3.0),   // 45°: forward, on the edge
            ],
            1.0,
        );
        use Motion::*;
        assert_eq!(motions(&r), vec![Forward, Backward, Sideways, Turning, Still, Forward]);
        assert_eq!(directions(&r), (2, 1));
        let snn = Snn::new(10, &r);
        assert!(snn.forward_and_backward() && snn.sideways_or_turning());
        assert_eq!(snn.still(), 1);
        // A policy that never moves has only still skills.
        assert_eq!(motions(&report(vec![row(0, 0.0, 0.0, 0.0)], 0.0)), vec![Still]);
    }

    #[test]
    fn the_tables_count_shares_with_intervals_and_list_changed_latents() {
        use Motion::*;
        let snn = |seed, motions: Vec<Motion>, mi| Snn {
            seed,
            motions,
            mutual_information: mi,
            posterior_information: Some(mi - 0.1),
        };
        let base = Setting {
            label: "bilinear, α_H = 0".into(),
            snns: vec![snn(10, vec![Forward, Forward], 0.5), snn(20, vec![Forward, Backward], 0.7)],
            planned: 2,
            reference: None,
            claim: Some(("80 % learn both", 0.8)),
        };
        let bonus = Setting {
            label: "bilinear, α_H = 0.1".into(),
            snns: vec![snn(10, vec![Forward, Backward], 1.5), snn(20, vec![Forward, Backward], 1.3)],
            planned: 3,
            reference: Some(0),
            claim: None,
        };
        let concat = Setting {
            label: "concatenation, α_H = 0".into(),
            snns: vec![snn(10, vec![Forward, Sideways], 0.1), snn(20, vec![Still, Forward], 0.2)],
            planned: 2,
            reference: None,
            claim: None,
        };
        let t = tables(&[base.clone(), bonus.clone(), concat.clone()], &[(0, 2)]);
        assert!(
            t.contains(
                "| bilinear, α_H = 0 | 2 | 1 (50 %) | 9–91 % | 0 (0 %) | 0.600 ± 0.100 | 0.500 ± 0.100 | 0 of 4 |"
            ),
            "{t}"
        );
        assert!(t.contains("| bilinear, α_H = 0.1 | 2 of 3 | 2 (100 %) | 34–100 % |"), "{t}");
        assert!(t.contains("| 80 % learn both | bilinear, α_H = 0 | 1 of 2 | 9–91 % | **consistent** |"), "{t}");
        // Two SNNs against two cannot decide anything (the smallest p is 1/3; with the ties of a
        // share, 1).
        assert!(
            t.contains("| bilinear, α_H = 0.1 | bilinear, α_H = 0 | +50 pts [+0, +100], p 1.0000, **undecided** | +0.800 [+0.600, +1.000], p 0.3333, **undecided** | +0.800 [+0.600, +1.000], p 0.3333, **undecided** |"),
            "{t}"
        );
        assert!(t.contains("| bilinear, α_H = 0 | concatenation, α_H = 0 | +50 pts"), "the contrast: {t}");
        assert!(t.contains("- bilinear, α_H = 0.1: s10: z1 forward→backward; s20: none"), "{t}");
        assert!(!t.contains("- bilinear, α_H = 0: "), "a contrast lists no changed latents: {t}");
        // Two SNNs a setting cannot decide a choice: the default stays.
        let all = [base.clone(), bonus.clone(), concat.clone()];
        let (chosen, why) = choose(&all, &[1], 0).unwrap();
        assert_eq!(chosen, 0, "{why}");
        assert!(why.contains("the sweep cannot tell"), "{why}");
        // Ten SNNs with both directions against ten with one: chosen.
        let many = |both: bool| Setting {
            snns: (0..10)
                .map(|i| snn(10 * i, if both { vec![Forward, Backward] } else { vec![Forward, Forward] }, 1.0))
                .collect(),
            planned: 10,
            ..base.clone()
        };
        let (chosen, why) = choose(&[many(false), many(true)], &[1], 0).unwrap();
        assert_eq!(chosen, 1, "{why}");
        assert!(why.ends_with("reproduced: the sweep chooses it"), "{why}");
        assert!(choose(&[many(false), Setting { snns: vec![], ..base.clone() }], &[1], 0).is_none());
        assert_eq!(share_verdict(3, 10, 0.8), "contradicted");
        assert_eq!(share_verdict(10, 10, 1.0), "consistent");
        assert_eq!(share_verdict(9, 10, 1.0), "contradicted");
    }
}
