//! Every experiment of the paper (SPEC §7), as jobs and figures.
//!
//! Choices where the paper is silent (also in the README):
//! * pre-training runs the code's 500 iterations with seeds 10, 20, 30, 40, 50;
//! * every SNN or Multi-policy learning curve has 10 runs: 5 pre-trained SNNs or 5 Multi-policy
//!   sets × manager seeds 1, 2 (paper §7: "2 random seeds for 5 different" pre-trained sets); the
//!   sets' six policies have disjoint seeds (10…60, the six-policies figure's, then 70…120, …);
//!   the CoM baseline has seeds 1…5 (the seed-impact appendix);
//! * each Figure 5 panel (Mazes 0–3, Gather) has two SNN curves, over the bilinear SNNs
//!   pre-trained with α_H = 0.01 and with α_H = 0 (the skill-claim's ten), which the paper's text
//!   compares; the Gather benchmark of Appendix B has the first only;
//! * the switch-time appendix uses T ∈ {10, 50, 100} for Gather and {100, 500, 1000} for Maze 0,
//!   one manager seed per pre-trained SNN;
//! * Mazes 2 + 3 aggregate 5 SNNs (or sets) × 1 seed on each maze (10 runs per curve);
//! * the span of skills (`skill-span`, issue 24) pre-trains ten seeds (10…100) of each setting,
//!   so a share of SNNs has an interval narrower than five seeds give;
//! * each learning-curve experiment names the paper's claims about its curves, which the
//!   summary decides over the runs ([`super::claims`]);
//! * the MLP posterior (`mi-posterior`, issue 26) pre-trains the bilinear SNN at Figure 4's
//!   α_H = 0.01 with the MLP posterior over the ten seeds of `skill-span`, and reads it beside
//!   that experiment's grid-posterior SNNs of the same seeds, which it shares (same job ids);
//! * the cell-size experiments (issue 24) train the SNNs that `snn4hrl skill-search` cannot take
//!   to a maze's goal at s = 2 again at the released code's s = 3, with its paths of 10,000.

use super::{Claim, Experiment, Figure, Job, JobKind, Relation, SpanSetting, Variant};

/// Labels of the Figure 5 curves, which the claims name.
const SNN_WITH_BONUS: &str = "SNN hierarchy (α_H = 0.01)";
const SNN_WITHOUT_BONUS: &str = "SNN hierarchy (α_H = 0)";
const MULTI_POLICY: &str = "Multi-policy hierarchy";
const COM_BASELINE: &str = "CoM baseline (flat TRPO + CoM reward)";

/// Pre-training seeds (the released code's 10, 20, …).
const SNN_SEEDS: [u64; 5] = [10, 20, 30, 40, 50];
/// The exploration rollout's length and switch time (paper Figure 4).
const EXPLORE_STEPS: usize = 1_000_000;
/// The Swimmer's maximum path length in the mazes (5,000 · s with s = 2): the exploration's paths.
const SWIMMER_MAZE_PATH: usize = 10_000;

/// An SNN pre-training job.
fn snn(robot: &str, integration: &str, alpha: f64, seed: u64) -> Job {
    let paper_alpha = crate::presets::paper_alpha(robot);
    let (preset, sets) = match integration {
        "bilinear" if alpha == 0.0 => (format!("{robot}-snn-bilinear"), vec![]),
        "bilinear" if alpha == paper_alpha => (format!("{robot}-snn-bilinear-mi"), vec![]),
        "bilinear" => (format!("{robot}-snn-bilinear-mi"), vec![format!("mi_bonus_coef={alpha}")]),
        _ if alpha == 0.0 => (format!("{robot}-snn-{integration}"), vec![]),
        _ => (format!("{robot}-snn-{integration}"), vec![format!("mi_bonus_coef={alpha}")]),
    };
    Job {
        id: format!("pretrain/{robot}-snn-{integration}-a{alpha}-s{seed}"),
        kind: JobKind::Pretrain,
        preset,
        seed,
        sets,
    }
}

/// An SNN pre-training job of the released code's configuration (bilinear, α_H 0.05, mesh 5,
/// 64×64).
fn released_snn(robot: &str, seed: u64) -> Job {
    Job {
        id: format!("pretrain/{robot}-snn-bilinear-code-s{seed}"),
        kind: JobKind::Pretrain,
        preset: format!("{robot}-snn-bilinear-mi-code"),
        seed,
        sets: vec![],
    }
}

/// A bilinear SNN pre-training job with the MLP posterior in the MI bonus (issue 26), its
/// classifier reading the CoM.
fn mlp_posterior_snn(robot: &str, seed: u64) -> Job {
    mlp_snn(robot, seed, "")
}

/// [`mlp_posterior_snn`] with the classifier reading the robot's heading beside its CoM
/// (`mi_posterior_input = com-heading`).
fn mlp_heading_posterior_snn(robot: &str, seed: u64) -> Job {
    mlp_snn(robot, seed, "-heading")
}

/// The MLP-posterior SNN of the preset `ROBOT-snn-bilinear-mi-mlpREADS` at the paper's α_H.
fn mlp_snn(robot: &str, seed: u64, reads: &str) -> Job {
    let paper_alpha = crate::presets::paper_alpha(robot);
    Job {
        id: format!("pretrain/{robot}-snn-bilinear-mlp{reads}-a{paper_alpha}-s{seed}"),
        kind: JobKind::Pretrain,
        preset: format!("{robot}-snn-bilinear-mi-mlp{reads}"),
        seed,
        sets: vec![],
    }
}

/// The six independently trained flat policies of a robot (one skill set), seeds 10…60.
fn multipolicy(robot: &str) -> Job {
    multipolicy_set(robot, MULTIPOLICY_FIRST_SEEDS[0])
}

/// First seeds of the five Multi-policy sets of a curve: six policies each, disjoint seeds
/// (10…60, 70…120, …).
const MULTIPOLICY_FIRST_SEEDS: [u64; 5] = [10, 70, 130, 190, 250];

/// The Multi-policy set whose policies have seeds `first`, `first + 10`, …: the first one keeps
/// the name it was shipped under.
fn multipolicy_set(robot: &str, first: u64) -> Job {
    let id = if first == MULTIPOLICY_FIRST_SEEDS[0] {
        format!("pretrain/{robot}-multipolicy")
    } else {
        format!("pretrain/{robot}-multipolicy-s{first}")
    };
    Job { id, kind: JobKind::Multipolicy { k: 6 }, preset: format!("{robot}-trpo"), seed: first, sets: vec![] }
}

/// One downstream setting: where its runs go, its presets and overrides.
#[derive(Clone)]
struct Setting {
    /// Directory under runs/ (e.g. `swimmer-maze0`).
    key: String,
    robot: &'static str,
    /// The task's preset stem (e.g. `maze0`, `gather`, `gather-benchmark`).
    task: &'static str,
    sets: Vec<String>,
}

impl Setting {
    fn hier(&self, skills: &Job, label: &str, seed: u64) -> Job {
        Job {
            id: format!("{}/{label}-seed{seed}", self.key),
            kind: JobKind::Hier { skills: skills.id.clone() },
            preset: format!("{}-{}-hier", self.robot, self.task),
            seed,
            sets: self.sets.clone(),
        }
    }

    fn flat(&self, kind: &str, seed: u64) -> Job {
        Job {
            id: format!("{}/{kind}-seed{seed}", self.key),
            kind: JobKind::Train,
            preset: format!("{}-{}-{kind}", self.robot, self.task),
            seed,
            sets: self.sets.clone(),
        }
    }

    /// The SNN hierarchy over `snns` with `seeds` each: jobs (the SNNs included) and its curve.
    fn snn_curve(&self, snns: &[Job], seeds: &[u64], jobs: &mut Vec<Job>) -> Variant {
        self.labelled_snn_curve("SNN hierarchy", "", snns, seeds, jobs)
    }

    /// [`Self::snn_curve`] under `label`, its runs named `snnSEED{tag}-seedM`.
    fn labelled_snn_curve(&self, label: &str, tag: &str, snns: &[Job], seeds: &[u64], jobs: &mut Vec<Job>) -> Variant {
        let mut runs = Vec::new();
        for s in snns {
            jobs.push(s.clone());
            for &seed in seeds {
                let j = self.hier(s, &format!("snn{}{tag}", s.seed), seed);
                runs.push(j.id.clone());
                jobs.push(j);
            }
        }
        Variant { label: label.into(), runs }
    }

    /// The two SNN curves of a Figure 5 panel: bilinear SNNs pre-trained with the MI bonus
    /// (α_H = 0.01, runs `snnSEED-seedM`) and without it (α_H = 0, runs `snnSEED-a0-seedM`).
    fn snn_curves(&self, seeds: &[u64], jobs: &mut Vec<Job>) -> [Variant; 2] {
        [
            self.labelled_snn_curve(SNN_WITH_BONUS, "", &swimmer_snns(), seeds, jobs),
            self.labelled_snn_curve(SNN_WITHOUT_BONUS, "-a0", &swimmer_snns_without_bonus(), seeds, jobs),
        ]
    }

    /// The Multi-policy hierarchy as the paper built its curves: the five sets with `seeds`
    /// each, runs `multiFIRST-seedM`.
    fn multi_curve(&self, seeds: &[u64], jobs: &mut Vec<Job>) -> Variant {
        let mut runs = Vec::new();
        for first in MULTIPOLICY_FIRST_SEEDS {
            let set = multipolicy_set(self.robot, first);
            jobs.push(set.clone());
            for &seed in seeds {
                let j = self.hier(&set, &format!("multi{first}"), seed);
                runs.push(j.id.clone());
                jobs.push(j);
            }
        }
        Variant { label: MULTI_POLICY.into(), runs }
    }

    fn flat_curve(&self, kind: &str, label: &str, seeds: &[u64], jobs: &mut Vec<Job>) -> Variant {
        let runs = seeds.iter().map(|&s| self.flat(kind, s)).inspect(|j| jobs.push(j.clone())).map(|j| j.id).collect();
        Variant { label: label.into(), runs }
    }
}

fn swimmer_snns() -> Vec<Job> {
    SNN_SEEDS.iter().map(|&s| snn("swimmer", "bilinear", 0.01, s)).collect()
}

/// The bilinear Swimmer SNNs pre-trained without the MI bonus (the skill-claim's α_H = 0).
fn swimmer_snns_without_bonus() -> Vec<Job> {
    SNN_SEEDS.iter().map(|&s| snn("swimmer", "bilinear", 0.0, s)).collect()
}

fn snake_snns() -> Vec<Job> {
    SNN_SEEDS.iter().map(|&s| snn("snake", "bilinear", 0.05, s)).collect()
}

fn seeds(n: u64) -> Vec<u64> {
    (1..=n).collect()
}

/// Which curves a [`comparison`] draws besides the SNN (α_H = 0.01), Multi-policy and CoM ones.
#[derive(Clone, Copy, PartialEq)]
enum Panel {
    /// A panel of the paper's Figure 5: also the SNN hierarchy over SNNs pre-trained without the
    /// MI bonus, which the paper's text compares with it.
    Figure5,
    /// Appendix B's Gather benchmark: also flat TRPO.
    Benchmark,
}

/// The paper's learning-curve comparison on one task: SNN and Multi-policy hierarchies against
/// the CoM baseline, with the extra curves of `panel`.
fn comparison(setting: &Setting, key: &str, panel: Panel, figures_name: &str) -> (Vec<Job>, Vec<Figure>) {
    let mut jobs = Vec::new();
    let mut variants = match panel {
        Panel::Figure5 => setting.snn_curves(&[1, 2], &mut jobs).into(),
        Panel::Benchmark => vec![setting.snn_curve(&swimmer_snns(), &[1, 2], &mut jobs)],
    };
    variants.push(setting.multi_curve(&[1, 2], &mut jobs));
    variants.push(setting.flat_curve("com", COM_BASELINE, &seeds(5), &mut jobs));
    if panel == Panel::Benchmark {
        variants.push(setting.flat_curve("trpo", "flat TRPO", &seeds(5), &mut jobs));
    }
    let mut figures = vec![Figure::Curves { name: figures_name.into(), key: key.into(), variants: variants.clone() }];
    if setting.task.starts_with("gather") {
        for k in ["AverageApples", "AverageBombs"] {
            figures.push(Figure::Curves {
                name: format!("{figures_name}-{k}"),
                key: k.into(),
                variants: variants.clone(),
            });
        }
    }
    (jobs, figures)
}

fn claim(text: &'static str, figure: &str, a: &str, b: &str, relation: Relation) -> Claim {
    Claim { text, figure: figure.into(), curves: vec![a.into(), b.into()], relation: Some(relation) }
}

/// The claims of a Figure 5 panel (§7.3): the hierarchies learn faster than the CoM baseline;
/// on the mazes the bilinear SNNs' hierarchy does better than the Multi-policy one; on Gather
/// the MI bonus raises the return and lowers the spread across SNNs.
fn figure5_claims(figure: &str, gather: bool) -> Vec<Claim> {
    let faster = "the hierarchies learn much faster than the CoM baseline";
    let mut out = vec![
        claim(faster, figure, SNN_WITH_BONUS, COM_BASELINE, Relation::Higher),
        claim(faster, figure, SNN_WITHOUT_BONUS, COM_BASELINE, Relation::Higher),
        claim(faster, figure, MULTI_POLICY, COM_BASELINE, Relation::Higher),
    ];
    if gather {
        out.push(claim(
            "in Gather the average return increases with the MI bonus",
            figure,
            SNN_WITH_BONUS,
            SNN_WITHOUT_BONUS,
            Relation::Higher,
        ));
        out.push(claim(
            "in Gather the variance is lower with the MI bonus",
            figure,
            SNN_WITH_BONUS,
            SNN_WITHOUT_BONUS,
            Relation::LowerSpread,
        ));
    } else {
        let clear = "the benefit of SNNs with bilinear integration in the hierarchy is clear over most mazes";
        out.push(claim(clear, figure, SNN_WITH_BONUS, MULTI_POLICY, Relation::Higher));
        out.push(claim(clear, figure, SNN_WITHOUT_BONUS, MULTI_POLICY, Relation::Higher));
    }
    out
}

fn swimmer(task: &'static str) -> Setting {
    Setting { key: format!("swimmer-{task}"), robot: "swimmer", task, sets: vec![] }
}

/// Every experiment, in the order of SPEC §7.
pub fn all() -> Vec<Experiment> {
    let mut out = Vec::new();

    // Pre-training visitation grid: concatenation vs bilinear × α_H.
    let mut jobs = Vec::new();
    let mut figures = Vec::new();
    for integration in ["concat", "bilinear"] {
        for alpha in [0.0, 0.001, 0.01, 0.1] {
            let j = snn("swimmer", integration, alpha, 10);
            figures.push(Figure::Visit { name: format!("visit-{integration}-a{alpha}"), run: j.id.clone() });
            jobs.push(j);
        }
    }
    out.push(Experiment {
        name: "pretrain-grid",
        paper: "Fig. “Span of skills” (c)–(d): Swimmer SNN visitation, concatenation vs bilinear × α_H ∈ {0, 0.001, 0.01, 0.1}",
        jobs,
        figures,
        claim: Some("bilinear integration gives more diverse skills than concatenation; the MI bonus spreads them further"),
        claims: vec![],
    });

    // The 80 % / 100 % claim: five seeds of the bilinear SNN without and with the bonus.
    let mut jobs = Vec::new();
    let mut figures = Vec::new();
    for alpha in [0.0, 0.01] {
        for s in SNN_SEEDS {
            let j = snn("swimmer", "bilinear", alpha, s);
            figures.push(Figure::Visit { name: format!("visit-bilinear-a{alpha}-s{s}"), run: j.id.clone() });
            jobs.push(j);
        }
    }
    out.push(Experiment {
        name: "skill-claim",
        paper: "§7.1 claim: share of bilinear SNNs (5 seeds) with both a forward and a backward skill, α_H = 0 vs 0.01",
        jobs,
        figures,
        claim: Some("80 % of bilinear SNNs learn forward and backward skills; 100 % with the MI bonus"),
        claims: vec![],
    });

    out.push(skill_span());
    out.push(mlp_posterior());

    let set = multipolicy("swimmer");
    out.push(Experiment {
        name: "six-policies",
        paper: "Fig. “Span of skills” (a)–(b): 6 flat policies trained independently on the proxy reward, superposed (50 rollouts each)",
        figures: vec![Figure::Visit { name: "visit-six-policies".into(), run: set.id.clone() }],
        jobs: vec![set],
        claim: Some("without an extra incentive the visitation concentrates on the direction the robot starts in (forward/backward)"),
        claims: vec![],
    });

    // Exploration: 1M steps per source, in paths of the Swimmer maze's length (10,000) that
    // each restart at the origin, and as one unbroken rollout.
    let sources = [
        ("gaussian", None),
        ("multi-policy", Some(multipolicy("swimmer"))),
        ("snn-a0", Some(snn("swimmer", "bilinear", 0.0, 10))),
        ("snn-a0.01", Some(snn("swimmer", "bilinear", 0.01, 10))),
    ];
    let mut jobs = Vec::new();
    let mut figures = Vec::new();
    for (label, skills) in sources {
        let skills_id = skills.as_ref().map(|s| s.id.clone());
        jobs.extend(skills);
        for (suffix, path_length) in [("", Some(SWIMMER_MAZE_PATH)), ("-unbroken", None)] {
            let e = Job {
                id: format!("explore/swimmer-{label}{suffix}"),
                kind: JobKind::Explore {
                    skills: skills_id.clone(),
                    robot: "swimmer".into(),
                    steps: EXPLORE_STEPS,
                    switch_time: 500,
                    path_length,
                },
                preset: String::new(),
                seed: 1,
                sets: vec![],
            };
            figures.push(Figure::Explore { run: e.id.clone() });
            jobs.push(e);
        }
    }
    out.push(Experiment {
        name: "exploration",
        paper: "Fig. “Visitation plots … one rollout of 1M steps”: Gaussian actions vs a random manager (T = 500) over Multi-policy, Bil-SNN α_H = 0, 0.01; paths of 10,000 steps from the origin and one unbroken rollout",
        jobs,
        figures,
        claim: Some("Gaussian exploration stays within [−2, 2]²; random managers over skills cover a far larger area"),
        claims: vec![],
    });

    for (name, maze, paper) in [
        (
            "maze0",
            "maze0",
            "Fig. “Faster learning of the hierarchical architectures” (a): Swimmer Maze 0 (success rate)",
        ),
        (
            "maze1",
            "maze1",
            "Fig. “Faster learning of the hierarchical architectures” (b): Swimmer Maze 1 (success rate)",
        ),
    ] {
        let (jobs, figures) = comparison(&swimmer(maze), "SuccessRate", Panel::Figure5, &format!("{name}-success"));
        let claim = "the SNN and Multi-policy hierarchies learn to reach the goal; the CoM baseline does not";
        let claims = figure5_claims(&format!("{name}-success"), false);
        out.push(Experiment { name, paper, jobs, figures, claim: Some(claim), claims });
    }

    // Mazes 2 + 3: both mazes in every curve.
    let mut jobs = Vec::new();
    let mut variants = vec![
        Variant { label: SNN_WITH_BONUS.into(), runs: vec![] },
        Variant { label: SNN_WITHOUT_BONUS.into(), runs: vec![] },
        Variant { label: MULTI_POLICY.into(), runs: vec![] },
        Variant { label: COM_BASELINE.into(), runs: vec![] },
    ];
    for maze in ["maze2", "maze3"] {
        let s = swimmer(maze);
        let [with_bonus, without] = s.snn_curves(&[1], &mut jobs);
        let v = [with_bonus, without, s.multi_curve(&[1], &mut jobs), s.flat_curve("com", "", &seeds(5), &mut jobs)];
        for (all, one) in variants.iter_mut().zip(v) {
            all.runs.extend(one.runs);
        }
    }
    out.push(Experiment {
        name: "maze2-3",
        paper: "Fig. “Faster learning of the hierarchical architectures” (c): Mazes 2 and 3 aggregated",
        jobs,
        figures: vec![Figure::Curves { name: "maze2-3-success".into(), key: "SuccessRate".into(), variants }],
        claim: Some("the hierarchies solve both goals of the X-maze; the CoM baseline does not"),
        claims: figure5_claims("maze2-3-success", false),
    });

    let (jobs, figures) = comparison(&swimmer("gather"), "TrueAverageReturn", Panel::Figure5, "gather-return");
    out.push(Experiment {
        name: "gather",
        paper: "Fig. “Faster learning of the hierarchical architectures” (d): Swimmer Gather, T = 10 (return)",
        jobs,
        figures,
        claim: Some("the hierarchies collect more apples than the CoM baseline"),
        claims: figure5_claims("gather-return", true),
    });

    let (jobs, figures) =
        comparison(&swimmer("gather-benchmark"), "TrueAverageReturn", Panel::Benchmark, "gather-benchmark-return");
    out.push(Experiment {
        name: "gather-benchmark",
        paper: "Appendix B: Gather in the benchmark setting (path 500, batch 50k, sensor span π)",
        jobs,
        figures,
        claim: Some("the SNN hierarchy beats flat TRPO (benchmark ≈ 0); the CoM baseline is strong at path 500"),
        claims: vec![claim(
            "the SNN hierarchy outperforms flat TRPO in the benchmark setting",
            "gather-benchmark-return",
            "SNN hierarchy",
            "flat TRPO",
            Relation::Higher,
        )],
    });

    // The SNNs without a sequence to the goal at s = 2 (`snn4hrl skill-search`, beam 16).
    for (name, maze, failing, paper) in [
        (
            "cell-size-maze0",
            "maze0",
            CELL_SIZE_MAZE0_FAILING,
            "§6.1 and the released code: Swimmer Maze 0 at s = 2 and s = 3 over the SNNs the skill search says cannot reach the goal at s = 2",
        ),
        (
            "cell-size-maze1",
            "maze1",
            CELL_SIZE_MAZE1_FAILING,
            "§6.1 and the released code: Swimmer Maze 1 at s = 2 and s = 3 over the SNNs the skill search says cannot reach the goal at s = 2",
        ),
    ] {
        out.push(cell_size(name, maze, &failing, paper));
    }
    let failing = [("maze0", CELL_SIZE_MAZE0_FAILING), ("maze1", CELL_SIZE_MAZE1_FAILING)];
    out.push(snake());
    out.push(switch_time());
    out.push(random_switch());
    out.push(learned_switch());
    out.push(gru_manager());
    out.push(fine_tune());
    out.push(straight_through());
    out.push(fine_tune_rescue(&failing));
    out.push(fine_tune_maze2_3());
    out.push(seed_impact());
    out.push(ant());
    out.push(ant_switching());
    out.push(ant_transition_start());
    out
}

/// The span of skills at full budget over ten seeds per setting: bilinear at the paper's four
/// α_H, the released configuration, and concatenation without and with the largest bonus.
fn skill_span() -> Experiment {
    let seeds: Vec<u64> = (1..=10).map(|i| 10 * i).collect();
    let bilinear0 = "bilinear, α_H = 0";
    let concat0 = "concatenation, α_H = 0";
    // §7.1: "80 % of bilinear SNNs" learn forward and backward motion, "100 % by increasing α_H".
    let (eighty, hundred) = ("80 % of bilinear SNNs learn forward and backward skills", "100 % by increasing α_H");
    let mut settings = Vec::new();
    for alpha in [0.0, 0.001, 0.01, 0.1] {
        settings.push(SpanSetting {
            label: format!("bilinear, α_H = {alpha}"),
            runs: seeds.iter().map(|&s| snn("swimmer", "bilinear", alpha, s).id).collect(),
            reference: (alpha > 0.0).then(|| bilinear0.to_string()),
            claim: Some(if alpha > 0.0 { (hundred, 1.0) } else { (eighty, 0.8) }),
        });
    }
    settings.push(SpanSetting {
        label: "bilinear, released code (α_H = 0.05, mesh 5, 64×64)".into(),
        runs: seeds.iter().map(|&s| released_snn("swimmer", s).id).collect(),
        reference: None,
        claim: Some((hundred, 1.0)),
    });
    for alpha in [0.0, 0.1] {
        settings.push(SpanSetting {
            label: format!("concatenation, α_H = {alpha}"),
            runs: seeds.iter().map(|&s| snn("swimmer", "concat", alpha, s).id).collect(),
            reference: (alpha > 0.0).then(|| concat0.to_string()),
            claim: None,
        });
    }
    // Figure 5's SNN with the bonus: the most diverse bilinear setting with one, else Figure 4's.
    let candidates =
        settings.iter().filter(|s| s.reference.as_deref() == Some(bilinear0) || s.label.contains("released"));
    let choice = Some((candidates.map(|s| s.label.clone()).collect(), "bilinear, α_H = 0.01".to_string()));
    // "Bilinear integration gives more diverse skills than concatenation", at the same α_H.
    let contrasts = [0.0, 0.1].map(|a| (format!("bilinear, α_H = {a}"), format!("concatenation, α_H = {a}"))).into();
    let mut jobs = Vec::new();
    for &s in &seeds {
        for alpha in [0.0, 0.001, 0.01, 0.1] {
            jobs.push(snn("swimmer", "bilinear", alpha, s));
        }
        jobs.push(released_snn("swimmer", s));
        for alpha in [0.0, 0.1] {
            jobs.push(snn("swimmer", "concat", alpha, s));
        }
    }
    Experiment {
        name: "skill-span",
        paper: "§7.1 and Fig. “Span of skills”: Swimmer SNNs at full budget, 10 seeds per setting (bilinear × α_H ∈ {0, 0.001, 0.01, 0.1}, the released configuration, concatenation × α_H ∈ {0, 0.1})",
        jobs,
        figures: vec![Figure::Span { settings, contrasts, choice }],
        claim: Some("80 % of bilinear SNNs learn forward and backward skills; 100 % by increasing α_H"),
        claims: vec![],
    }
}

/// Issue 26's first item: the span of skills with the MI bonus's posterior from an MLP
/// classifier instead of the grid, over the ten seeds of `skill-span`, at Figure 4's α_H = 0.01
/// (the catalogue's Figure 5 SNNs); the grid's SNNs and those without the bonus are
/// `skill-span`'s own jobs, so a shared root trains only the MLP ones.
fn mlp_posterior() -> Experiment {
    let seeds: Vec<u64> = (1..=10).map(|i| 10 * i).collect();
    let without = "bilinear, α_H = 0";
    let grid = "bilinear, α_H = 0.01, grid posterior (the paper's)";
    let mlp = "bilinear, α_H = 0.01, MLP posterior";
    let heading = "bilinear, α_H = 0.01, MLP posterior on the CoM and heading";
    let settings = vec![
        SpanSetting {
            label: without.into(),
            runs: seeds.iter().map(|&s| snn("swimmer", "bilinear", 0.0, s).id).collect(),
            reference: None,
            claim: None,
        },
        SpanSetting {
            label: grid.into(),
            runs: seeds.iter().map(|&s| snn("swimmer", "bilinear", 0.01, s).id).collect(),
            reference: Some(without.into()),
            claim: None,
        },
        SpanSetting {
            label: mlp.into(),
            runs: seeds.iter().map(|&s| mlp_posterior_snn("swimmer", s).id).collect(),
            reference: Some(without.into()),
            claim: None,
        },
        SpanSetting {
            label: heading.into(),
            runs: seeds.iter().map(|&s| mlp_heading_posterior_snn("swimmer", s).id).collect(),
            reference: Some(without.into()),
            claim: None,
        },
    ];
    let mut jobs = Vec::new();
    for &s in &seeds {
        jobs.push(snn("swimmer", "bilinear", 0.0, s));
        jobs.push(snn("swimmer", "bilinear", 0.01, s));
        jobs.push(mlp_posterior_snn("swimmer", s));
    }
    // After every CoM-only run, so that a root that has those runs goes on where it stopped.
    jobs.extend(seeds.iter().map(|&s| mlp_heading_posterior_snn("swimmer", s)));
    Experiment {
        name: "mi-posterior",
        paper: "§4.3's alternative posterior (beyond the paper's experiments): Swimmer bilinear SNNs at α_H = 0.01 with the MI bonus's p̂(z | c) from an MLP classifier fitted by maximum likelihood, on the CoM and on the CoM and heading, against the grid's, 10 seeds each",
        jobs,
        figures: vec![Figure::Span {
            settings,
            contrasts: vec![(mlp.into(), grid.into()), (heading.into(), grid.into()), (heading.into(), mlp.into())],
            choice: None,
        }],
        // The paper names the option and does not run it: the question is this project's.
        claim: None,
        claims: vec![],
    }
}

/// The released code's Swimmer maze: cell size 3 with paths of 10,000 robot steps (SPEC §6.1).
fn swimmer_maze_of_the_released_code(maze: &'static str) -> Setting {
    Setting {
        key: format!("swimmer-{maze}-s3"),
        robot: "swimmer",
        task: maze,
        sets: vec!["cell_size=3".into(), format!("max_path_length={SWIMMER_MAZE_PATH}")],
    }
}

/// Issue 24's item 6: the bilinear SNNs (`(α_H, seed)`) for which `snn4hrl skill-search` finds no
/// sequence to the goal of `maze` at the paper's s = 2 (beam 16; docs/RESULTS.md), trained on at
/// s = 2 — the runs of the Figure 5 panel, shared in one root — and at the released code's s = 3
/// with paths of 10,000, where the search finds one for each. If the hierarchy learns at s = 3
/// and not at s = 2, the cell size decides, not the skills.
fn cell_size(name: &'static str, maze: &'static str, failing: &[(f64, u64)], paper: &'static str) -> Experiment {
    let mut jobs = Vec::new();
    let at_paper = swimmer(maze);
    let at_code = swimmer_maze_of_the_released_code(maze);
    let (at_2, at_3) = ("s = 2, paths of 10,000 (the paper's)", "s = 3, paths of 10,000 (the released code's)");
    let mut variants = [Variant { label: at_2.into(), runs: vec![] }, Variant { label: at_3.into(), runs: vec![] }];
    for &(alpha, seed) in failing {
        let snn = snn("swimmer", "bilinear", alpha, seed);
        // The Figure 5 panel's run names: `snnSEED-seedM` with the bonus, `snnSEED-a0-seedM` without.
        let tag = if alpha == 0.0 { "-a0" } else { "" };
        for (setting, variant) in [&at_paper, &at_code].into_iter().zip(variants.iter_mut()) {
            let v = setting.labelled_snn_curve("", tag, std::slice::from_ref(&snn), &[1, 2], &mut jobs);
            variant.runs.extend(v.runs);
        }
    }
    let figure = format!("{name}-success");
    Experiment {
        name,
        paper,
        jobs,
        figures: vec![Figure::Curves { name: figure.clone(), key: "SuccessRate".into(), variants: variants.into() }],
        // No claim of the paper: the question is this project's (issue 24), decided by `claims` below.
        claim: None,
        claims: vec![claim(
            "the hierarchy does better at s = 3 than at s = 2 (the cell size decides, not the skills)",
            &figure,
            at_3,
            at_2,
            Relation::Higher,
        )],
    }
}

/// Snake Maze 0 (s = 7, T = 500): the SNN curve and the CoM curve.
fn snake_maze(cell: u32, t: usize) -> Setting {
    let mut sets = Vec::new();
    if cell != 7 {
        sets.extend([format!("cell_size={cell}"), format!("max_path_length={}", 5000 * cell)]);
    }
    if t != 500 {
        sets.push(format!("switch_time={t}"));
    }
    Setting { key: format!("snake-maze0-s{cell}-T{t}"), robot: "snake", task: "maze0", sets }
}

/// Snake Gather (R = 10, T = 10).
fn snake_gather(range: u32, t: usize) -> Setting {
    let mut sets = Vec::new();
    if range != 10 {
        // The paper scales the path with the size; 5000 at R = 10.
        sets.extend([format!("activity_range={range}"), format!("max_path_length={}", 500 * range)]);
    }
    if t != 10 {
        sets.push(format!("switch_time={t}"));
    }
    Setting { key: format!("snake-gather-r{range}-T{t}"), robot: "snake", task: "gather", sets }
}

fn snake() -> Experiment {
    let mut jobs = Vec::new();
    let mut figures: Vec<Figure> = snake_snns()
        .iter()
        .map(|j| Figure::Visit { name: format!("visit-snake-s{}", j.seed), run: j.id.clone() })
        .collect();
    for (setting, key, name) in [
        (snake_maze(7, 500), "SuccessRate", "snake-maze0-success"),
        (snake_gather(10, 10), "TrueAverageReturn", "snake-gather-return"),
    ] {
        let variants = vec![
            setting.snn_curve(&snake_snns(), &[1, 2], &mut jobs),
            setting.flat_curve("com", COM_BASELINE, &seeds(5), &mut jobs),
        ];
        figures.push(Figure::Curves { name: name.into(), key: key.into(), variants });
    }
    Experiment {
        name: "snake",
        paper: "Appendix C: Snake — SNN pre-training (α_H = 0.05, seeds 10…50), Maze 0 (s = 7) and Gather (R = 10)",
        jobs,
        figures,
        claim: Some(
            "the Snake learns a span of skills as consistently as the Swimmer; the hierarchy solves Maze 0 and Gather",
        ),
        claims: ["snake-maze0-success", "snake-gather-return"]
            .map(|f| {
                claim(
                    "the Snake's hierarchy solves Maze 0 and Gather, the CoM baseline does not",
                    f,
                    "SNN hierarchy",
                    COM_BASELINE,
                    Relation::Higher,
                )
            })
            .into(),
    }
}

fn switch_time() -> Experiment {
    let mut jobs = Vec::new();
    let mut figures = Vec::new();
    let blocks: [(&str, &str, Vec<Setting>); 4] = [
        ("switch-gather-r10", "TrueAverageReturn", [10, 50, 100].map(|t| snake_gather(10, t)).into()),
        ("switch-gather-r15", "TrueAverageReturn", [10, 50, 100].map(|t| snake_gather(15, t)).into()),
        ("switch-maze0-s7", "SuccessRate", [100, 500, 1000].map(|t| snake_maze(7, t)).into()),
        ("switch-maze0-s9", "SuccessRate", [100, 500, 1000].map(|t| snake_maze(9, t)).into()),
    ];
    for (name, key, settings) in blocks {
        let variants = settings
            .iter()
            .map(|s| {
                let mut v = s.snn_curve(&snake_snns(), &[1], &mut jobs);
                v.label = format!("T = {}", s.key.rsplit("-T").next().unwrap_or(""));
                v
            })
            .collect();
        figures.push(Figure::Curves { name: name.into(), key: key.into(), variants });
    }
    Experiment {
        name: "switch-time",
        paper: "Appendix C.1: switch time T on Snake Gather (R = 10, 15) and Maze 0 (s = 7, 9)",
        jobs,
        figures,
        claim: Some("T has a mild effect: important but not critical"),
        claims: vec![],
    }
}

/// `setting` with each decision's T drawn uniformly from `min..=max` instead (runs under
/// `KEY-random`, e.g. `snake-maze0-s7-T500-random`).
fn random_t(setting: &Setting, min: usize, max: usize) -> Setting {
    let mut sets: Vec<String> = setting.sets.iter().filter(|s| !s.starts_with("switch_time=")).cloned().collect();
    sets.extend([format!("switch_time={min}"), format!("switch_time_max={max}")]);
    Setting { key: format!("{}-random", setting.key), sets, ..*setting }
}

/// Snake Maze 0 (s = 7) when `key` is the success rate, else Snake Gather (R = 10), at switch
/// time `t`.
fn snake_switch_setting(key: &str, t: usize) -> Setting {
    if key == "SuccessRate" { snake_maze(7, t) } else { snake_gather(10, t) }
}

/// One figure of a switch-time comparison and its claim: the `tried` curves (label, setting; 5
/// SNNs × 2 manager seeds each), the first of them against the paper's fixed `paper_t` (5 × 2,
/// right after it), and Appendix C.1's `others` (5 SNNs × seed 1). The tried runs come first in
/// the jobs, in turn run by run (a runner stopped part way has some of each), since the fixed-T
/// ones may be finished in a shared root already.
fn switch_comparison(
    (name, key, paper_t, others): (&str, &str, usize, [usize; 2]),
    tried: Vec<(String, Setting)>,
    text: &'static str,
    jobs: &mut Vec<Job>,
) -> (Figure, Claim) {
    let curve = |label: String, setting: &Setting, seeds: &[u64], jobs: &mut Vec<Job>| {
        let mut v = setting.snn_curve(&snake_snns(), seeds, jobs);
        v.label = label;
        v
    };
    let mut tried_jobs: Vec<Vec<Job>> = Vec::new();
    let mut tried: Vec<Variant> = tried
        .into_iter()
        .map(|(label, setting)| {
            let mut own = Vec::new();
            let v = curve(label, &setting, &[1, 2], &mut own);
            tried_jobs.push(own);
            v
        })
        .collect();
    // Every tried curve has the same SNNs and seeds, so its jobs line up with the others'.
    for i in 0..tried_jobs[0].len() {
        jobs.extend(tried_jobs.iter().map(|own| own[i].clone()));
    }
    let fixed_label = format!("T = {paper_t} (the paper's)");
    let first = tried.remove(0);
    let first_label = first.label.clone();
    let mut variants = vec![first, curve(fixed_label.clone(), &snake_switch_setting(key, paper_t), &[1, 2], jobs)];
    variants.extend(tried);
    for t in others {
        variants.push(curve(format!("T = {t}"), &snake_switch_setting(key, t), &[1], jobs));
    }
    let figure = Figure::Curves { name: name.into(), key: key.into(), variants };
    (figure, claim(text, name, &first_label, &fixed_label, Relation::Higher))
}

/// The Snake comparisons of a switch time that is not fixed: Maze 0 (s = 7) and Gather (R = 10),
/// each with the paper's T and Appendix C.1's other two; `name_prefix` names the figures.
fn switch_blocks(name_prefix: &str) -> [(String, &'static str, usize, [usize; 2]); 2] {
    [
        (format!("{name_prefix}-maze0-s7"), "SuccessRate", 500, [100, 1000]),
        (format!("{name_prefix}-gather-r10"), "TrueAverageReturn", 10, [50, 100]),
    ]
}

/// The random-T curve of a comparison: T uniform in [T/2, 3T/2] around the paper's `paper_t`.
fn random_curve(key: &str, paper_t: usize) -> (String, Setting) {
    let (min, max) = crate::presets::random_switch_range(paper_t);
    (format!("T uniform in {min}…{max}"), random_t(&snake_switch_setting(key, paper_t), min, max))
}

/// Issue 26 item 3: a random T per decision, uniform in [T/2, 3T/2] around the paper's, against
/// the paper's fixed T (the `snake` experiment's runs: 5 SNNs × 2 manager seeds) and Appendix
/// C.1's other fixed T (the `switch-time` experiment's runs: 5 SNNs × 1 seed), on Snake Maze 0
/// (s = 7) and Gather (R = 10).
fn random_switch() -> Experiment {
    let (mut jobs, mut figures, mut claims) = (Vec::new(), Vec::new(), Vec::new());
    for (name, key, paper_t, others) in switch_blocks("random-switch") {
        let (figure, claim) = switch_comparison(
            (&name, key, paper_t, others),
            vec![random_curve(key, paper_t)],
            "a random T around the paper's does better than the paper's fixed T (HiPPO's random time commitment)",
            &mut jobs,
        );
        figures.push(figure);
        claims.push(claim);
    }
    Experiment {
        name: "random-switch",
        paper: "the Discussion's fixed switch time (beyond the paper's experiments): a random T per decision, uniform in [T/2, 3T/2], against Appendix C.1's fixed T on Snake Maze 0 (s = 7) and Gather (R = 10)",
        jobs,
        figures,
        // The paper names the limit and does not try this: the question is this project's.
        claim: None,
        claims,
    }
}

/// `setting` with a learned termination instead: the fresh manager's mean skill duration the
/// setting's T, and [`crate::presets::learned_switch_cost`] over the setting's path (runs under
/// `KEY-learned`, e.g. `snake-maze0-s7-T500-learned`); with `per_decision`, `max_kl / T` per
/// robot step (runs under `KEY-learned-kl`).
fn learned_t(setting: &Setting, per_decision: bool) -> Setting {
    let config = crate::presets::configured(&format!("{}-{}-hier", setting.robot, setting.task), &setting.sets)
        .expect("the catalogue's settings configure");
    let mut sets = setting.sets.clone();
    let cost = crate::presets::learned_switch_cost(config.switch_time, config.max_path_length);
    sets.extend(["termination=learned".to_string(), format!("switch_cost={cost}")]);
    let mut key = format!("{}-learned", setting.key);
    if per_decision {
        sets.push("max_kl_per=decision".into());
        key.push_str("-kl");
    }
    Setting { key, sets, ..*setting }
}

/// The learned termination's curve whose trust region is the paper's manager's per path
/// (`max_kl_per = decision`).
const PER_DECISION_KL: &str = "learned termination, δ / T per step";

/// Issue 26 item 3, second half: a learned termination (the manager decides at every robot step
/// whether the running skill goes on, with a cost per switch) against the paper's fixed T (the
/// `snake` experiment's runs) and the random T of `random-switch`, each 5 SNNs × 2 manager
/// seeds, with Appendix C.1's other fixed T (5 SNNs × 1 seed), on Snake Maze 0 (s = 7) and
/// Gather (R = 10).
fn learned_switch() -> Experiment {
    let (mut jobs, mut figures, mut claims) = (Vec::new(), Vec::new(), Vec::new());
    // Gather first: its runs are the cheaper ones.
    for (name, key, paper_t, others) in switch_blocks("learned-switch").into_iter().rev() {
        let setting = snake_switch_setting(key, paper_t);
        let learned = ("learned termination".to_string(), learned_t(&setting, false));
        let per_decision = (PER_DECISION_KL.to_string(), learned_t(&setting, true));
        let (figure, claim) = switch_comparison(
            (&name, key, paper_t, others),
            vec![learned, random_curve(key, paper_t), per_decision],
            "a learned termination does better than the paper's fixed T (the Discussion's termination policy)",
            &mut jobs,
        );
        let mut second = claim.clone();
        second.text = "with the trust region of the paper's manager per path, a learned termination does better than the paper's fixed T";
        second.curves[0] = PER_DECISION_KL.to_string();
        figures.push(figure);
        claims.extend([claim, second]);
    }
    Experiment {
        name: "learned-switch",
        paper: "the Discussion's fixed switch time (beyond the paper's experiments): a learned termination, the manager deciding at every robot step with a cost per switch, against the paper's fixed T, a random T and Appendix C.1's fixed T on Snake Maze 0 (s = 7) and Gather (R = 10)",
        jobs,
        figures,
        // The paper suggests a termination policy and does not try one: the question is this
        // project's.
        claim: None,
        claims,
    }
}

/// The GRU manager's curve: the paper's, and its SNN curve's label.
const GRU_CURVE: &str = "GRU manager over the last skill's 10 observations";

/// Issue 26 item 4: a recurrent manager (a GRU of 32 units over the task observations after each
/// robot step of the skill that just ran) against the paper's MLP manager (the `snake`
/// experiment's runs) over the same 5 SNNs × 2 manager seeds, on Snake Gather (R = 10, T = 10),
/// where what the sensors saw during a skill may matter.
fn gru_manager() -> Experiment {
    let mut jobs = Vec::new();
    let paper = snake_gather(10, 10);
    let mut sets = paper.sets.clone();
    sets.extend(["manager_network=gru".to_string(), "hidden_sizes=[32]".to_string()]);
    let gru = Setting { key: format!("{}-gru", paper.key), sets, ..paper };
    let mut tried = gru.snn_curve(&snake_snns(), &[1, 2], &mut jobs);
    tried.label = GRU_CURVE.into();
    let mut fixed = paper.snn_curve(&snake_snns(), &[1, 2], &mut jobs);
    let mlp = "MLP manager (the paper's)";
    fixed.label = mlp.into();
    let name = "gru-manager-gather-r10";
    Experiment {
        name: "gru-manager",
        paper: "the Discussion's feed-forward manager (beyond the paper's experiments): a GRU manager reading the observations of the last skill against the paper's MLP manager on Snake Gather (R = 10, T = 10)",
        jobs,
        figures: vec![Figure::Curves {
            name: name.into(),
            key: "TrueAverageReturn".into(),
            variants: vec![tried, fixed],
        }],
        // The paper suggests a recurrent manager and does not try one: the question is this
        // project's.
        claim: None,
        claims: vec![claim(
            "a GRU manager that reads what the last skill saw does better on Gather than the paper's MLP manager",
            name,
            GRU_CURVE,
            mlp,
            Relation::Higher,
        )],
    }
}

/// The Swimmer SNNs (α_H, seed) without a sequence of skills to the goal of Maze 0 at s = 2
/// (`snn4hrl skill-search`, beam 16).
const CELL_SIZE_MAZE0_FAILING: [(f64, u64); 3] = [(0.0, 40), (0.01, 40), (0.01, 50)];
/// The same for Maze 1.
const CELL_SIZE_MAZE1_FAILING: [(f64, u64); 3] = [(0.0, 50), (0.01, 30), (0.01, 50)];

/// The fine-tuned hierarchy's curve, against the paper's frozen skills.
const FINE_TUNED_CURVE: &str = "SNN skills fine-tuned with the manager";

/// Issue 26 item 2: the manager and its SNN skills trained together (one TRPO update of both)
/// against the paper's manager over the same skills frozen (the `snake` experiment's runs),
/// over the same 5 SNNs × 2 manager seeds, on Snake Gather (R = 10) and Maze 0 (s = 7).
fn fine_tune() -> Experiment {
    let (mut jobs, mut figures, mut claims) = (Vec::new(), Vec::new(), Vec::new());
    // Gather first: its runs are the cheaper ones.
    for (paper, key, name) in [
        (snake_gather(10, 10), "TrueAverageReturn", "fine-tune-gather-r10"),
        (snake_maze(7, 500), "SuccessRate", "fine-tune-maze0-s7"),
    ] {
        let mut sets = paper.sets.clone();
        sets.push("fine_tune=joint".into());
        let tuned = Setting { key: format!("{}-fine-tuned", paper.key), sets, ..paper };
        let mut fine_tuned = tuned.snn_curve(&snake_snns(), &[1, 2], &mut jobs);
        fine_tuned.label = FINE_TUNED_CURVE.into();
        let mut frozen = paper.snn_curve(&snake_snns(), &[1, 2], &mut jobs);
        let label = "frozen skills (the paper's)";
        frozen.label = label.into();
        figures.push(Figure::Curves { name: name.into(), key: key.into(), variants: vec![fine_tuned, frozen] });
        claims.push(claim(
            "skills fine-tuned with the manager do better than the paper's frozen skills",
            name,
            FINE_TUNED_CURVE,
            label,
            Relation::Higher,
        ));
    }
    Experiment {
        name: "fine-tune",
        paper: "the Discussion's fixed sub-policies (beyond the paper's experiments): the SNN's skills fine-tuned with the manager, one TRPO update of both, against the paper's frozen skills on Snake Gather (R = 10) and Maze 0 (s = 7)",
        jobs,
        figures,
        // The paper suggests end-to-end training and does not try it: the question is this
        // project's.
        claim: None,
        claims,
    }
}

/// The straight-through manager's curve.
const STRAIGHT_THROUGH_CURVE: &str = "SNN skills fine-tuned, the manager's gradient straight through them";

/// Issue 26 item 2, the paper's own suggestion: the skills fine-tuned with a manager whose
/// gradient is the straight-through Gumbel-softmax estimator through the skills, against the
/// score-function fine-tuner and the paper's frozen skills (the `fine-tune` and `snake`
/// experiments' runs, shared by job name), over the same 5 SNNs × 2 manager seeds, on Snake
/// Gather (R = 10) and Maze 0 (s = 7).
fn straight_through() -> Experiment {
    let (mut jobs, mut figures, mut claims) = (Vec::new(), Vec::new(), Vec::new());
    for (paper, key, name) in [
        (snake_gather(10, 10), "TrueAverageReturn", "straight-through-gather-r10"),
        (snake_maze(7, 500), "SuccessRate", "straight-through-maze0-s7"),
    ] {
        let mut tuned_sets = paper.sets.clone();
        tuned_sets.push("fine_tune=joint".into());
        let mut straight_sets = tuned_sets.clone();
        straight_sets.push("manager_gradient=straight_through".into());
        let straight = Setting { key: format!("{}-straight-through", paper.key), sets: straight_sets, ..paper.clone() };
        let tuned = Setting { key: format!("{}-fine-tuned", paper.key), sets: tuned_sets, ..paper.clone() };
        let mut variants = Vec::new();
        for (setting, label) in
            [(&straight, STRAIGHT_THROUGH_CURVE), (&tuned, FINE_TUNED_CURVE), (&paper, "frozen skills (the paper's)")]
        {
            let mut v = setting.snn_curve(&snake_snns(), &[1, 2], &mut jobs);
            v.label = label.into();
            variants.push(v);
        }
        figures.push(Figure::Curves { name: name.into(), key: key.into(), variants });
        for (text, against) in [
            (
                "a straight-through manager's fine-tuned skills do better than the paper's frozen skills",
                "frozen skills (the paper's)",
            ),
            (
                "a straight-through manager's fine-tuned skills do better than the score-function manager's",
                FINE_TUNED_CURVE,
            ),
        ] {
            claims.push(claim(text, name, STRAIGHT_THROUGH_CURVE, against, Relation::Higher));
        }
    }
    Experiment {
        name: "straight-through",
        paper: "the Discussion's \"straight-through gradient estimators\" (beyond the paper's experiments): the SNN's skills fine-tuned with a manager whose gradient reaches it through the skills (straight-through Gumbel-softmax), against the score-function fine-tuner and the paper's frozen skills on Snake Gather (R = 10) and Maze 0 (s = 7)",
        jobs,
        figures,
        // The paper suggests it and does not try it: the question is this project's.
        claim: None,
        claims,
    }
}

/// Issue 26 item 2's question for the one-directional SNNs: the Swimmer SNNs for which the skill
/// search finds no sequence to the goal of Maze 0 or Maze 1 at s = 2 (`failing`, (α_H, seed) per
/// maze), 2 manager seeds each, their skills fine-tuned against the same SNNs frozen (the Figure 5
/// panels' runs, shared by job name with `maze0`, `maze1` and the cell-size experiments).
fn fine_tune_rescue(failing: &[(&'static str, [(f64, u64); 3])]) -> Experiment {
    let (mut jobs, mut figures, mut claims) = (Vec::new(), Vec::new(), Vec::new());
    for &(maze, snns) in failing {
        let frozen_setting = swimmer(maze);
        let mut sets = frozen_setting.sets.clone();
        sets.push("fine_tune=joint".into());
        let tuned_setting = Setting { key: format!("{}-fine-tuned", frozen_setting.key), sets, ..swimmer(maze) };
        let label = "frozen skills (the paper's)";
        let mut variants =
            [Variant { label: FINE_TUNED_CURVE.into(), runs: vec![] }, Variant { label: label.into(), runs: vec![] }];
        for &(alpha, seed) in &snns {
            let snn = snn("swimmer", "bilinear", alpha, seed);
            // The Figure 5 panel's run names: `snnSEED-seedM` with the bonus, `snnSEED-a0-seedM` without.
            let tag = if alpha == 0.0 { "-a0" } else { "" };
            for (setting, variant) in [&tuned_setting, &frozen_setting].into_iter().zip(variants.iter_mut()) {
                let v = setting.labelled_snn_curve("", tag, std::slice::from_ref(&snn), &[1, 2], &mut jobs);
                variant.runs.extend(v.runs);
            }
        }
        let name = format!("fine-tune-rescue-{maze}");
        figures.push(Figure::Curves { name: name.clone(), key: "SuccessRate".into(), variants: variants.into() });
        claims.push(claim(
            "fine-tuned skills take an SNN that cannot reach the goal frozen there (a higher success than frozen)",
            &name,
            FINE_TUNED_CURVE,
            label,
            Relation::Higher,
        ));
    }
    Experiment {
        name: "fine-tune-rescue",
        paper: "the Discussion's fixed sub-policies (beyond the paper's experiments): Swimmer Maze 0 and Maze 1 over the SNNs the skill search says cannot reach the goal at s = 2, their skills fine-tuned with the manager against the same SNNs frozen",
        jobs,
        figures,
        // The paper suggests end-to-end training and does not try it: the question is this
        // project's.
        claim: None,
        claims,
    }
}

/// Issue 26 item 2 on Mazes 2 and 3: the `maze2-3` panel's SNN hierarchies with the bonus (the
/// five Swimmer SNNs of α_H = 0.01, manager seed 1, on each maze), their skills fine-tuned with
/// the manager, against the panel's frozen runs (the same job names); both mazes in each curve,
/// as in the panel.
fn fine_tune_maze2_3() -> Experiment {
    let name = "fine-tune-maze2-3-success";
    let label = "frozen skills (the paper's)";
    let (mut jobs, mut tuned_runs, mut frozen_runs) = (Vec::new(), Vec::new(), Vec::new());
    for maze in ["maze2", "maze3"] {
        let frozen = swimmer(maze);
        let mut sets = frozen.sets.clone();
        sets.push("fine_tune=joint".into());
        let tuned = Setting { key: format!("{}-fine-tuned", frozen.key), sets, ..swimmer(maze) };
        tuned_runs.extend(tuned.labelled_snn_curve("", "", &swimmer_snns(), &[1], &mut jobs).runs);
        frozen_runs.extend(frozen.labelled_snn_curve("", "", &swimmer_snns(), &[1], &mut jobs).runs);
    }
    let variants = vec![
        Variant { label: FINE_TUNED_CURVE.into(), runs: tuned_runs },
        Variant { label: label.into(), runs: frozen_runs },
    ];
    Experiment {
        name: "fine-tune-maze2-3",
        paper: "the Discussion's fixed sub-policies (beyond the paper's experiments): Swimmer Mazes 2 and 3 over the panel's SNNs with the bonus, their skills fine-tuned with the manager against the same SNNs frozen",
        jobs,
        figures: vec![Figure::Curves { name: name.into(), key: "SuccessRate".into(), variants }],
        // The paper suggests end-to-end training and does not try it: the question is this
        // project's.
        claim: None,
        claims: vec![claim(
            "skills fine-tuned with the manager reach the goals of the X-maze more than the paper's frozen skills",
            name,
            FINE_TUNED_CURVE,
            label,
            Relation::Higher,
        )],
    }
}

fn seed_impact() -> Experiment {
    let mut jobs = Vec::new();
    let setting = snake_maze(7, 500);
    let per_snn: Vec<Variant> = snake_snns()
        .iter()
        .map(|s| {
            let mut v = setting.snn_curve(std::slice::from_ref(s), &[1, 2], &mut jobs);
            v.label = format!("SNN pre-trained with seed {}", s.seed);
            v
        })
        .collect();
    let per_snn_labels = per_snn.iter().map(|v| v.label.clone()).collect();
    let per_seed: Vec<Variant> = seeds(5)
        .iter()
        .map(|&s| {
            let mut v = setting.flat_curve("com", "", &[s], &mut jobs);
            v.label = format!("CoM baseline, seed {s}");
            v
        })
        .collect();
    Experiment {
        name: "seed-impact",
        paper: "Appendix C.2: per pre-trained SNN curves on Snake Maze 0 (s = 7), and flat TRPO + CoM over 5 seeds",
        jobs,
        figures: vec![
            Figure::Curves { name: "seed-impact-snn".into(), key: "SuccessRate".into(), variants: per_snn },
            Figure::Curves { name: "seed-impact-com".into(), key: "SuccessRate".into(), variants: per_seed },
        ],
        claim: Some(
            "on Maze 0 the result depends strongly on the pre-trained SNN (one with a weak backward skill fails)",
        ),
        claims: vec![Claim {
            text: "on Maze 0 the result depends strongly on the pre-trained SNN",
            figure: "seed-impact-snn".into(),
            curves: per_snn_labels,
            relation: None,
        }],
    }
}

fn ant() -> Experiment {
    let mut jobs = Vec::new();
    let mut figures = Vec::new();
    for alpha in [0.0, 0.01, 0.05] {
        let j = snn("ant", "bilinear", alpha, 10);
        figures.push(Figure::Visit { name: format!("visit-ant-a{alpha}"), run: j.id.clone() });
        jobs.push(j);
    }
    let skills = snn("ant", "bilinear", 0.05, 10);
    let h = Job {
        id: "ant-gather/snn10-seed1".into(),
        kind: JobKind::Hier { skills: skills.id },
        preset: "ant-gather-hier".into(),
        seed: 1,
        sets: vec![],
    };
    figures.push(Figure::Rollouts { run: h.id.clone() });
    jobs.push(h);
    Experiment {
        name: "ant",
        paper: "Appendix D: Ant — SNN visitation for several α_H; hierarchical rollouts that end by falling",
        jobs,
        figures,
        claim: Some(
            "the Ant learns well differentiated skills, but switching between them makes it fall within a few switches",
        ),
        claims: vec![],
    }
}

/// The manager seeds of each Ant Gather curve beyond the paper (`ant-switching`,
/// `ant-transition-start`). Five a side, the fewest with which the rank test can decide even
/// if one run is lost: its smallest two-sided p is 0.33 with two runs a side, 0.10 with three,
/// 0.029 with four, 0.008 with five (0.016 with four against five).
const ANT_MANAGER_SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

/// The Ant hierarchy on Gather with manager seed `seed` over `skills`: the `ant` experiment's SNN
/// (α_H = 0.05, seed 10), one pre-trained the same way but with a fresh latent every 100 steps
/// of a rollout, or a transition job over the first.
fn ant_gather_hier(label: &str, skills: &Job, seed: u64) -> Job {
    Job {
        id: format!("ant-gather/{label}-seed{seed}"),
        kind: JobKind::Hier { skills: skills.id.clone() },
        preset: "ant-gather-hier".into(),
        seed,
        sets: vec![],
    }
}

/// Issue 26 item 5, an Ant that survives its switches, both ways against the paper's Ant
/// hierarchy (the `ant` experiment's SNN and its hierarchy, the same jobs): switching during
/// pre-training (the released code's `switch_lat_every`), and a transition policy trained over
/// the paper's SNN; [`ANT_MANAGER_SEEDS`] each.
fn ant_switching() -> Experiment {
    let once = snn("ant", "bilinear", 0.05, 10);
    let switching = Job {
        id: "pretrain/ant-snn-bilinear-switching-a0.05-s10".into(),
        kind: JobKind::Pretrain,
        preset: "ant-snn-bilinear-mi-switching".into(),
        seed: 10,
        sets: vec![],
    };
    let transition = Job {
        id: "pretrain/ant-transition-snn10".into(),
        kind: JobKind::Transition { skills: once.id.clone() },
        preset: "ant-transition".into(),
        seed: 1,
        sets: vec![],
    };
    let seeds = ANT_MANAGER_SEEDS;
    let hiers = |label: &str, skills: &Job| seeds.map(|seed| ant_gather_hier(label, skills, seed));
    let (h_once, h_switching, h_transition) =
        (hiers("snn10", &once), hiers("snn10-switching", &switching), hiers("snn10-transition", &transition));
    let (paper, switched, carried) = (
        "SNN with one latent a rollout (the paper's)",
        "SNN with a fresh latent every 100 steps",
        "SNN with a transition policy after each switch",
    );
    let ids = |h: &[Job]| h.iter().map(|j| j.id.clone()).collect::<Vec<_>>();
    let variants = vec![
        Variant { label: paper.into(), runs: ids(&h_once) },
        Variant { label: switched.into(), runs: ids(&h_switching) },
        Variant { label: carried.into(), runs: ids(&h_transition) },
    ];
    let (figure, paths) = ("ant-switching-gather-return", "ant-switching-paths");
    let mut figures = vec![
        Figure::Visit { name: "visit-ant-switching".into(), run: switching.id.clone() },
        Figure::Curves { name: figure.into(), key: "TrueAverageReturn".into(), variants: variants.clone() },
        // Paths in a batch of a fixed number of robot steps: the more, the sooner the Ant falls.
        Figure::Curves { name: paths.into(), key: "NumTrajs".into(), variants },
        Figure::Rollouts { run: transition.id.clone() },
    ];
    figures.extend(
        [&h_once, &h_switching, &h_transition]
            .iter()
            .flat_map(|h| h.iter())
            .map(|j| Figure::Rollouts { run: j.id.clone() }),
    );
    // Seed 1 of every variant first, so that a root cut short has one run of each.
    let mut jobs = vec![once, switching, transition];
    jobs.extend((0..seeds.len()).flat_map(|i| [h_once[i].clone(), h_switching[i].clone(), h_transition[i].clone()]));
    let higher = "an Ant that survives its switches gathers more than the paper's (beyond the paper)";
    let sooner = "the paper's Ant falls sooner: more paths in a batch of 100,000 robot steps (beyond the paper)";
    Experiment {
        name: "ant-switching",
        paper: "Appendix D's suggestions (beyond the paper's experiments): the Ant's Gather hierarchy over an SNN pre-trained with a fresh latent every 100 steps of a rollout (the released code's switch_lat_every), and over the paper's SNN with a transition policy after each switch, against the paper's; how many switches the Ant survives, and the return",
        jobs,
        figures,
        // The paper suggests these and does not run them: the questions are this project's.
        claim: None,
        claims: vec![
            claim(higher, figure, switched, paper, Relation::Higher),
            claim(higher, figure, carried, paper, Relation::Higher),
            claim(sooner, paths, paper, switched, Relation::Higher),
            claim(sooner, paths, paper, carried, Relation::Higher),
        ],
    }
}

/// Issue 26 item 5, the transition that starts as the skills alone (`transition_start =
/// next-skill`), chosen after the fresh transition fell more often than the skills alone in its
/// own practice: its Ant Gather hierarchy against the paper's and against the fresh
/// transition's (`ant-switching`'s jobs, the same names), [`ANT_MANAGER_SEEDS`] each.
fn ant_transition_start() -> Experiment {
    let once = snn("ant", "bilinear", 0.05, 10);
    let transition = |name: &str, preset: &str| Job {
        id: format!("pretrain/{name}"),
        kind: JobKind::Transition { skills: once.id.clone() },
        preset: preset.into(),
        seed: 1,
        sets: vec![],
    };
    let (fresh, corrected) = (
        transition("ant-transition-snn10", "ant-transition"),
        transition("ant-transition-next-skill-snn10", "ant-transition-next-skill"),
    );
    let seeds = ANT_MANAGER_SEEDS;
    let hiers = |label: &str, skills: &Job| seeds.map(|seed| ant_gather_hier(label, skills, seed));
    let (h_once, h_fresh, h_corrected) =
        (hiers("snn10", &once), hiers("snn10-transition", &fresh), hiers("snn10-transition-next-skill", &corrected));
    let (paper, started_fresh, started_as_skills) = (
        "SNN with one latent a rollout (the paper's)",
        "SNN with a fresh transition policy",
        "SNN with a transition that starts as the skills",
    );
    let ids = |h: &[Job]| h.iter().map(|j| j.id.clone()).collect::<Vec<_>>();
    let variants = vec![
        Variant { label: paper.into(), runs: ids(&h_once) },
        Variant { label: started_fresh.into(), runs: ids(&h_fresh) },
        Variant { label: started_as_skills.into(), runs: ids(&h_corrected) },
    ];
    let (figure, paths) = ("ant-transition-start-gather-return", "ant-transition-start-paths");
    let mut figures = vec![
        Figure::Curves { name: figure.into(), key: "TrueAverageReturn".into(), variants: variants.clone() },
        Figure::Curves { name: paths.into(), key: "NumTrajs".into(), variants },
        Figure::Rollouts { run: corrected.id.clone() },
    ];
    figures.extend(h_corrected.iter().map(|j| Figure::Rollouts { run: j.id.clone() }));
    let mut jobs = vec![once, fresh, corrected];
    jobs.extend((0..seeds.len()).flat_map(|i| [h_once[i].clone(), h_fresh[i].clone(), h_corrected[i].clone()]));
    let higher = "a transition that starts as the skills gathers more (beyond the paper)";
    let sooner = "the other Ant falls sooner: more paths in a batch of 100,000 robot steps (beyond the paper)";
    Experiment {
        name: "ant-transition-start",
        paper: "Appendix D's transition policy (beyond the paper's experiments), started as the skills alone: its action a correction to the next skill's mean action, zero at the start; the Ant's Gather hierarchy over it against the paper's and against a fresh transition's",
        jobs,
        figures,
        claim: None,
        claims: vec![
            claim(higher, figure, started_as_skills, paper, Relation::Higher),
            claim(higher, figure, started_as_skills, started_fresh, Relation::Higher),
            claim(sooner, paths, paper, started_as_skills, Relation::Higher),
            claim(sooner, paths, started_fresh, started_as_skills, Relation::Higher),
        ],
    }
}

/// The experiment called `name`.
pub fn find(name: &str) -> Option<Experiment> {
    all().into_iter().find(|e| e.name == name)
}

#[cfg(test)]
mod tests {
    use std::collections::{BTreeMap, BTreeSet};

    use super::*;
    use crate::presets;

    fn curves(e: &Experiment) -> Vec<(&str, &Vec<Variant>)> {
        e.figures
            .iter()
            .filter_map(|f| match f {
                Figure::Curves { name, variants, .. } => Some((name.as_str(), variants)),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn figure5_builds_the_multipolicy_curve_from_five_sets_with_disjoint_seeds() {
        for name in ["maze0", "maze1", "maze2-3", "gather", "gather-benchmark"] {
            let e = find(name).unwrap();
            let jobs: BTreeMap<&str, &Job> = e.jobs.iter().map(|j| (j.id.as_str(), j)).collect();
            let (_, variants) = curves(&e)[0];
            let multi = variants.iter().find(|v| v.label == MULTI_POLICY).unwrap();
            assert_eq!(multi.runs.len(), 10, "{name}: 10 runs, as the paper's curves");
            let sets: BTreeSet<&str> = multi
                .runs
                .iter()
                .map(|r| match &jobs[r.as_str()].kind {
                    JobKind::Hier { skills } => skills.as_str(),
                    other => panic!("{r} is {other:?}"),
                })
                .collect();
            assert_eq!(sets.len(), 5, "{name}: five sets: {sets:?}");
            let mut seeds = BTreeSet::new();
            for set in &sets {
                let j = jobs[set];
                let JobKind::Multipolicy { k } = j.kind else { panic!("{set} is not a Multi-policy set") };
                for i in 0..k as u64 {
                    assert!(seeds.insert(j.seed + 10 * i), "{name}: {set}'s seed {} repeats", j.seed + 10 * i);
                }
            }
            assert_eq!(seeds.len(), 30);
            // The first set is the one shipped (and drawn by six-policies and exploration).
            assert!(sets.contains("pretrain/swimmer-multipolicy"), "{sets:?}");
        }
        assert!(find("six-policies").unwrap().jobs.iter().any(|j| j.id == "pretrain/swimmer-multipolicy"));
    }

    #[test]
    fn every_claim_names_two_curves_of_its_figure() {
        let mut decided = 0;
        for e in all() {
            for c in &e.claims {
                let (_, variants) = curves(&e)
                    .into_iter()
                    .find(|(name, _)| *name == c.figure)
                    .unwrap_or_else(|| panic!("{}: no figure {}", e.name, c.figure));
                for label in &c.curves {
                    assert!(variants.iter().any(|v| &v.label == label), "{}: no curve {label} in {}", e.name, c.figure);
                }
                let distinct: BTreeSet<&String> = c.curves.iter().collect();
                assert_eq!(distinct.len(), c.curves.len(), "{}: {:?}", e.name, c.curves);
                assert!(if c.relation.is_some() { c.curves.len() == 2 } else { c.curves.len() >= 2 });
                decided += 1;
            }
        }
        // Figure 5: 5 claims on each of the three maze panels and on Gather; the benchmark; the
        // Snake's two; the seed impact's one (its five per-SNN curves differ).
        // The cell size's two (issue 24's question, not the paper's); the random switch time's
        // two, the learned termination's four, the GRU manager's one, the fine-tuned skills'
        // two, the straight-through manager's four, the rescue's two, Mazes 2–3 fine-tuned's
        // one, the Ant's four, two per way of surviving switches, and the transition that
        // starts as the skills' four (issue 26's).
        assert_eq!(decided, 4 * 5 + 1 + 2 + 1 + 2 + 2 + 4 + 1 + 2 + 4 + 2 + 1 + 4 + 4);
        let seed_impact = find("seed-impact").unwrap();
        assert_eq!(seed_impact.claims[0].curves.len(), 5);
    }

    #[test]
    fn the_cell_size_runs_share_the_figure5_panels_runs_at_s2_and_run_the_released_codes_maze_at_s3() {
        for maze in ["maze0", "maze1"] {
            let e = find(&format!("cell-size-{maze}")).unwrap();
            assert_eq!(e.claim, None, "the paper makes no claim on the cell size");
            let panel: BTreeMap<String, Job> =
                find(maze).unwrap().jobs.into_iter().map(|j| (j.id.clone(), j)).collect();
            let jobs: BTreeMap<&str, &Job> = e.jobs.iter().map(|j| (j.id.as_str(), j)).collect();
            let [(_, variants)] = curves(&e)[..] else { panic!("one figure") };
            let [paper, code] = &variants[..] else { panic!("two curves") };
            assert_eq!((paper.runs.len(), code.runs.len()), (6, 6), "three SNNs × manager seeds 1, 2");
            for (at_2, at_3) in paper.runs.iter().zip(&code.runs) {
                assert_eq!(Some(jobs[at_2.as_str()]), panel.get(at_2), "{at_2} is the Figure 5 panel's job");
                let (a, b) = (jobs[at_2.as_str()], jobs[at_3.as_str()]);
                assert_eq!(
                    (&a.kind, &a.preset, a.seed),
                    (&b.kind, &b.preset, b.seed),
                    "{at_3}: the same skills and seed"
                );
                assert_eq!(b.sets, ["cell_size=3", "max_path_length=10000"]);
                let JobKind::Hier { skills } = &b.kind else { panic!("{at_3} is a hierarchy") };
                assert!(jobs.contains_key(skills.as_str()), "{skills}");
            }
        }
    }

    #[test]
    fn the_span_of_skills_has_ten_seeds_of_every_setting_each_against_its_integration_without_the_bonus() {
        let e = find("skill-span").unwrap();
        let [Figure::Span { settings, contrasts, choice: Some((candidates, default)) }] = e.figures.as_slice() else {
            panic!("one span figure, with a choice")
        };
        assert_eq!(candidates.len(), 4, "bilinear α_H 0.001, 0.01, 0.1 and the released configuration: {candidates:?}");
        assert!(candidates.contains(default));
        for (a, b) in contrasts {
            assert!(settings.iter().any(|s| &s.label == a) && settings.iter().any(|s| &s.label == b), "{a} / {b}");
        }
        assert_eq!(settings.len(), 7);
        let ids: BTreeSet<&str> = e.jobs.iter().map(|j| j.id.as_str()).collect();
        assert_eq!(ids.len(), 70);
        for s in settings {
            assert_eq!(s.runs.len(), 10, "{}", s.label);
            assert!(s.runs.iter().all(|r| ids.contains(r.as_str())));
            if let Some(r) = &s.reference {
                let base = settings.iter().find(|b| &b.label == r).unwrap();
                assert!(base.reference.is_none() && base.label.ends_with("α_H = 0"), "{}", s.label);
                assert_eq!(s.label.split(',').next(), base.label.split(',').next(), "same integration");
            }
        }
        // The shipped SNNs are among its runs, under the names they were shipped with.
        for id in ["pretrain/swimmer-snn-bilinear-a0-s10", "pretrain/swimmer-snn-bilinear-a0.01-s50"] {
            assert!(ids.contains(id), "{id}");
        }
        let code = e.jobs.iter().find(|j| j.id == "pretrain/swimmer-snn-bilinear-code-s30").unwrap();
        assert_eq!((code.preset.as_str(), code.seed), ("swimmer-snn-bilinear-mi-code", 30));
    }

    #[test]
    fn the_mlp_posterior_is_set_against_skill_spans_grid_snns_of_the_same_seeds() {
        let e = find("mi-posterior").unwrap();
        let span: BTreeMap<String, Job> =
            find("skill-span").unwrap().jobs.into_iter().map(|j| (j.id.clone(), j)).collect();
        let [Figure::Span { settings, contrasts, choice: None }] = e.figures.as_slice() else {
            panic!("one span figure, no choice")
        };
        let [without, grid, mlp, heading] = &settings[..] else { panic!("four settings") };
        let own_preset = [(mlp, "swimmer-snn-bilinear-mi-mlp"), (heading, "swimmer-snn-bilinear-mi-mlp-heading")];
        for (set, preset) in [(without, None), (grid, None)].into_iter().chain(own_preset.map(|(s, p)| (s, Some(p)))) {
            assert_eq!(set.runs.len(), 10, "{}", set.label);
            for (run, seed) in set.runs.iter().zip((1..=10).map(|i| 10 * i)) {
                let job = e.jobs.iter().find(|j| &j.id == run).unwrap();
                assert_eq!(job.seed, seed, "{run}");
                // The grid's SNNs are skill-span's jobs (one root trains them once); the MLP's
                // differ from the grid's only in the preset that sets the posterior.
                assert_eq!(span.get(run) == Some(job), preset.is_none(), "{run}");
                if let Some(preset) = preset {
                    assert_eq!((job.preset.as_str(), job.sets.len()), (preset, 0));
                }
            }
        }
        // The two MLP presets differ from each other in what the classifier reads, only.
        let config = |p: &str| presets::find(p).unwrap().config;
        assert_eq!(
            config(own_preset[1].1).overrides_from(&config(own_preset[0].1)),
            ["mi_posterior_input=com-heading"]
        );
        for set in [grid, mlp, heading] {
            assert_eq!(set.reference.as_deref(), Some(without.label.as_str()));
        }
        let pair = |a: &SpanSetting, b: &SpanSetting| (a.label.clone(), b.label.clone());
        assert_eq!(contrasts, &[pair(mlp, grid), pair(heading, grid), pair(heading, mlp)]);
        // The CoM-only runs first, as before the heading's were added.
        assert_eq!(e.jobs.len(), 40);
        assert!(e.jobs[30..].iter().all(|j| j.preset == own_preset[1].1));
    }

    /// The jobs of the experiments `names`, by id.
    fn jobs_by_id(names: &[&str]) -> BTreeMap<String, Job> {
        names.iter().flat_map(|n| find(n).unwrap().jobs).map(|j| (j.id.clone(), j)).collect()
    }

    #[test]
    fn the_random_switch_time_is_set_against_the_snake_and_switch_time_runs_of_the_same_snns() {
        let e = find("random-switch").unwrap();
        let shared = jobs_by_id(&["snake", "switch-time"]);
        let by_id: BTreeMap<&str, &Job> = e.jobs.iter().map(|j| (j.id.as_str(), j)).collect();
        let figures = curves(&e);
        assert_eq!(figures.len(), 2);
        for ((name, variants), (paper_t, others)) in figures.into_iter().zip([(500, [100, 1000]), (10, [50, 100])]) {
            let [random, fixed, first, second] = &variants[..] else { panic!("{name}: four curves") };
            assert_eq!(fixed.label, format!("T = {paper_t} (the paper's)"));
            assert_eq!(
                (first.label.clone(), second.label.clone()),
                (format!("T = {}", others[0]), format!("T = {}", others[1]))
            );
            // Every fixed-T run is another experiment's, so one root trains it once.
            for v in [fixed, first, second] {
                assert!(v.runs.iter().all(|r| shared.get(r) == by_id.get(r.as_str()).copied()), "{name}: {}", v.label);
            }
            assert_eq!((random.runs.len(), fixed.runs.len(), first.runs.len()), (10, 10, 5), "{name}");
            // The random runs are the fixed ones' jobs (the same SNNs, seeds and preset) with T
            // drawn from [T/2, 3T/2].
            for (r, f) in random.runs.iter().zip(&fixed.runs) {
                let (r, f) = (by_id[r.as_str()], by_id[f.as_str()]);
                assert!(!shared.contains_key(&r.id), "{}", r.id);
                assert_eq!((&r.kind, &r.preset, r.seed), (&f.kind, &f.preset, f.seed));
                let mut config = presets::find(&r.preset).unwrap().config;
                for set in &r.sets {
                    config.set(set).unwrap();
                }
                assert_eq!((config.switch_time, config.switch_time_max), (paper_t / 2, 3 * paper_t / 2), "{}", r.id);
                assert_eq!(config.mean_switch_time(), paper_t as f64);
                config.resolve().unwrap();
            }
            let [c] = &e.claims.iter().filter(|c| c.figure == name).collect::<Vec<_>>()[..] else {
                panic!("one claim")
            };
            assert_eq!(c.curves, [random.label.clone(), fixed.label.clone()]);
        }
    }

    #[test]
    fn the_gru_manager_is_set_against_the_papers_mlp_manager_over_the_same_snns_and_seeds() {
        let e = find("gru-manager").unwrap();
        let shared = jobs_by_id(&["snake"]);
        let by_id: BTreeMap<&str, &Job> = e.jobs.iter().map(|j| (j.id.as_str(), j)).collect();
        let [(name, variants)] = &curves(&e)[..] else { panic!("one figure") };
        let [gru, mlp] = &variants[..] else { panic!("{name}: two curves") };
        assert_eq!((gru.runs.len(), mlp.runs.len()), (10, 10));
        // The MLP curve is the `snake` experiment's Gather runs, so one root trains them once.
        assert!(mlp.runs.iter().all(|r| shared.get(r) == by_id.get(r.as_str()).copied()));
        for (g, m) in gru.runs.iter().zip(&mlp.runs) {
            let (g, m) = (by_id[g.as_str()], by_id[m.as_str()]);
            assert!(!shared.contains_key(&g.id) && g.id.contains("-gru/"), "{}", g.id);
            assert_eq!((&g.kind, &g.preset, g.seed), (&m.kind, &m.preset, m.seed));
            let mut config = presets::find(&g.preset).unwrap().config;
            for set in &g.sets {
                config.set(set).unwrap();
            }
            assert_eq!(
                (config.manager_network.as_str(), config.hidden_sizes.clone(), config.manager_window()),
                ("gru", vec![32], 10)
            );
            config.resolve().unwrap();
        }
        assert_eq!(e.claims[0].curves, [gru.label.clone(), mlp.label.clone()]);
    }

    #[test]
    fn fine_tuned_skills_are_set_against_the_same_snns_frozen_with_the_same_seeds() {
        let e = find("fine-tune").unwrap();
        let shared = jobs_by_id(&["snake"]);
        let by_id: BTreeMap<&str, &Job> = e.jobs.iter().map(|j| (j.id.as_str(), j)).collect();
        let figures = curves(&e);
        assert_eq!(figures.len(), 2, "Gather and Maze 0");
        for (claim, (name, variants)) in e.claims.iter().zip(&figures) {
            let [tuned, frozen] = &variants[..] else { panic!("{name}: two curves") };
            assert_eq!((tuned.runs.len(), frozen.runs.len()), (10, 10));
            // The frozen curve is the `snake` experiment's runs, so one root trains them once.
            assert!(frozen.runs.iter().all(|r| shared.get(r) == by_id.get(r.as_str()).copied()));
            for (t, f) in tuned.runs.iter().zip(&frozen.runs) {
                let (t, f) = (by_id[t.as_str()], by_id[f.as_str()]);
                assert!(!shared.contains_key(&t.id) && t.id.contains("-fine-tuned/"), "{}", t.id);
                assert_eq!((&t.kind, &t.preset, t.seed), (&f.kind, &f.preset, f.seed));
                assert_eq!(t.sets.iter().filter(|s| !f.sets.contains(s)).collect::<Vec<_>>(), ["fine_tune=joint"]);
            }
            assert_eq!(claim.curves, [tuned.label.clone(), frozen.label.clone()]);
        }
    }

    #[test]
    fn the_straight_through_manager_is_set_against_the_fine_tune_experiments_runs_and_the_frozen_ones() {
        let e = find("straight-through").unwrap();
        let shared = jobs_by_id(&["snake", "fine-tune"]);
        let by_id: BTreeMap<&str, &Job> = e.jobs.iter().map(|j| (j.id.as_str(), j)).collect();
        let figures = curves(&e);
        assert_eq!(figures.len(), 2, "Gather and Maze 0");
        for (name, variants) in &figures {
            let [straight, tuned, frozen] = &variants[..] else { panic!("{name}: three curves") };
            assert_eq!((straight.runs.len(), tuned.runs.len(), frozen.runs.len()), (10, 10, 10));
            // The score-function and frozen curves are the `fine-tune` and `snake` experiments'
            // runs, so one root trains them once.
            for r in tuned.runs.iter().chain(&frozen.runs) {
                assert_eq!(shared.get(r), by_id.get(r.as_str()).copied(), "{r}");
            }
            for ((s, t), f) in straight.runs.iter().zip(&tuned.runs).zip(&frozen.runs) {
                let (s, t, f) = (by_id[s.as_str()], by_id[t.as_str()], by_id[f.as_str()]);
                assert!(!shared.contains_key(&s.id) && s.id.contains("-straight-through/"), "{}", s.id);
                assert_eq!((&s.kind, &s.preset, s.seed), (&f.kind, &f.preset, f.seed));
                let extra =
                    |a: &Job, b: &Job| a.sets.iter().filter(|x| !b.sets.contains(x)).cloned().collect::<Vec<_>>();
                assert_eq!(extra(s, t), ["manager_gradient=straight_through"]);
                assert_eq!(extra(s, f), ["fine_tune=joint", "manager_gradient=straight_through"]);
            }
        }
        let pairs: Vec<_> = e.claims.iter().map(|c| (c.figure.as_str(), c.curves[1].as_str())).collect();
        assert_eq!(
            pairs,
            [
                ("straight-through-gather-r10", "frozen skills (the paper's)"),
                ("straight-through-gather-r10", FINE_TUNED_CURVE),
                ("straight-through-maze0-s7", "frozen skills (the paper's)"),
                ("straight-through-maze0-s7", FINE_TUNED_CURVE),
            ]
        );
        assert!(e.claims.iter().all(|c| c.curves[0] == STRAIGHT_THROUGH_CURVE));
    }

    #[test]
    fn mazes_2_and_3_fine_tune_the_panels_bonus_snns_against_its_own_frozen_runs() {
        let e = find("fine-tune-maze2-3").unwrap();
        let by_id: BTreeMap<&str, &Job> = e.jobs.iter().map(|j| (j.id.as_str(), j)).collect();
        let [(name, variants)] = &curves(&e)[..] else { panic!("one figure") };
        assert_eq!(*name, "fine-tune-maze2-3-success");
        let [tuned, frozen] = &variants[..] else { panic!("{name}: two curves") };
        // The frozen curve is the panel's SNN curve with the bonus, job for job.
        let panel = find("maze2-3").unwrap();
        let [(_, panel_variants)] = &curves(&panel)[..] else { panic!("one figure") };
        assert_eq!(frozen.runs, panel_variants[0].runs);
        assert_eq!(panel_variants[0].label, SNN_WITH_BONUS);
        let shared = jobs_by_id(&["maze2-3"]);
        assert!(frozen.runs.iter().all(|r| shared.get(r) == by_id.get(r.as_str()).copied()));
        assert_eq!(tuned.runs.len(), 10);
        for (t, f) in tuned.runs.iter().zip(&frozen.runs) {
            let (t, f) = (by_id[t.as_str()], by_id[f.as_str()]);
            let maze = f.id.split('/').next().unwrap();
            assert_eq!(t.id, f.id.replacen(maze, &format!("{maze}-fine-tuned"), 1));
            assert_eq!((&t.kind, &t.preset, t.seed), (&f.kind, &f.preset, f.seed));
            assert_eq!(t.sets.iter().filter(|s| !f.sets.contains(s)).collect::<Vec<_>>(), ["fine_tune=joint"]);
        }
        let [claim] = &e.claims[..] else { panic!("one claim") };
        assert_eq!((claim.figure.as_str(), &claim.relation), (*name, &Some(Relation::Higher)));
        assert_eq!(claim.curves, [tuned.label.as_str(), frozen.label.as_str()]);
        assert_eq!(tuned.label, FINE_TUNED_CURVE);
    }

    #[test]
    fn the_rescue_fine_tunes_the_snns_the_cell_size_experiments_find_cannot_reach_the_goal() {
        let e = find("fine-tune-rescue").unwrap();
        let by_id: BTreeMap<&str, &Job> = e.jobs.iter().map(|j| (j.id.as_str(), j)).collect();
        for ((maze, (name, variants)), cell_size) in
            ["maze0", "maze1"].iter().zip(curves(&e)).zip(["cell-size-maze0", "cell-size-maze1"])
        {
            assert_eq!(name, format!("fine-tune-rescue-{maze}"));
            let [tuned, frozen] = &variants[..] else { panic!("{name}: two curves") };
            // The frozen runs are the cell-size experiment's at s = 2: the Figure 5 panel's.
            let shared = jobs_by_id(&[cell_size, maze]);
            let cell = find(cell_size).unwrap();
            let [(_, cell_variants)] = &curves(&cell)[..] else { panic!("one figure") };
            assert_eq!(frozen.runs, cell_variants[0].runs, "{name}");
            assert!(frozen.runs.iter().all(|r| shared.get(r) == by_id.get(r.as_str()).copied()));
            assert_eq!(tuned.runs.len(), 6);
            for (t, f) in tuned.runs.iter().zip(&frozen.runs) {
                let (t, f) = (by_id[t.as_str()], by_id[f.as_str()]);
                assert!(t.id.starts_with(&format!("swimmer-{maze}-fine-tuned/")), "{}", t.id);
                assert_eq!((&t.kind, &t.preset, t.seed), (&f.kind, &f.preset, f.seed));
                assert_eq!(t.sets.iter().filter(|s| !f.sets.contains(s)).collect::<Vec<_>>(), ["fine_tune=joint"]);
            }
        }
    }

    #[test]
    fn the_learned_termination_is_set_against_the_fixed_and_random_t_runs_of_the_same_snns() {
        let e = find("learned-switch").unwrap();
        let shared = jobs_by_id(&["snake", "switch-time", "random-switch"]);
        let by_id: BTreeMap<&str, &Job> = e.jobs.iter().map(|j| (j.id.as_str(), j)).collect();
        let figures = curves(&e);
        for ((name, variants), (paper_t, path)) in figures.into_iter().zip([(10, 5000), (500, 35_000)]) {
            let [learned, fixed, random, per_decision, _, _] = &variants[..] else { panic!("{name}: six curves") };
            assert_eq!(
                (learned.label.as_str(), fixed.label.clone()),
                ("learned termination", format!("T = {paper_t} (the paper's)"))
            );
            // Every other curve is another experiment's runs, so one root trains them once.
            for v in [&variants[1], &variants[2], &variants[4], &variants[5]] {
                assert!(v.runs.iter().all(|r| shared.get(r) == by_id.get(r.as_str()).copied()), "{name}: {}", v.label);
            }
            assert_eq!((learned.runs.len(), random.runs.len()), (10, 10), "{name}");
            // The learned runs are the fixed ones' jobs with a learned termination that starts at
            // the paper's T and pays 0.1 T / path per switch; the per-decision ones bound the
            // KL by max_kl / T per step.
            let both =
                learned.runs.iter().map(|r| (r, "step")).chain(per_decision.runs.iter().map(|r| (r, "decision")));
            for ((l, kl_per), f) in both.zip(fixed.runs.iter().chain(&fixed.runs)) {
                let (l, f) = (by_id[l.as_str()], by_id[f.as_str()]);
                let suffix = if kl_per == "step" { "-learned/" } else { "-learned-kl/" };
                assert!(!shared.contains_key(&l.id) && l.id.contains(suffix), "{}", l.id);
                assert_eq!((&l.kind, &l.preset, l.seed), (&f.kind, &f.preset, f.seed));
                let mut config = presets::find(&l.preset).unwrap().config;
                for set in &l.sets {
                    config.set(set).unwrap();
                }
                assert_eq!(
                    (config.termination.as_str(), config.switch_time, config.max_path_length),
                    ("learned", paper_t, path)
                );
                assert_eq!(config.switch_cost, presets::learned_switch_cost(paper_t, path), "{}", l.id);
                assert_eq!(config.max_kl_per, kl_per, "{}", l.id);
                config.resolve().unwrap();
            }
            let [c, d] = &e.claims.iter().filter(|c| c.figure == name).collect::<Vec<_>>()[..] else {
                panic!("two claims")
            };
            assert_eq!(c.curves, [learned.label.clone(), fixed.label.clone()]);
            assert_eq!(d.curves, [per_decision.label.clone(), fixed.label.clone()]);
            assert_eq!(per_decision.runs.len(), 10);
        }
    }

    #[test]
    fn the_transition_that_starts_as_the_skills_is_set_against_the_papers_and_the_fresh_ones_jobs() {
        let e = find("ant-transition-start").unwrap();
        let shared: BTreeMap<String, Job> =
            find("ant-switching").unwrap().jobs.into_iter().map(|j| (j.id.clone(), j)).collect();
        let [once, fresh, corrected, hiers @ ..] = &e.jobs[..] else { panic!("three skill jobs first") };
        // Seed 1 of each variant (the paper's, the fresh transition's, the corrected one's), then
        // seed 2, and so on: five manager seeds.
        assert_eq!(hiers.len(), 3 * 5);
        let (mut h_once, mut h_fresh, mut h_corrected) = (Vec::new(), Vec::new(), Vec::new());
        for (i, group) in hiers.chunks(3).enumerate() {
            let seed = i as u64 + 1;
            let [o, f, c] = group else { unreachable!() };
            // The paper's SNN and hierarchies and the fresh transition's are `ant-switching`'s jobs.
            for j in [o, f] {
                assert_eq!(shared.get(&j.id), Some(j), "{}", j.id);
            }
            assert_eq!(c.kind, JobKind::Hier { skills: corrected.id.clone() });
            assert_eq!((&c.preset, c.seed, &c.sets), (&o.preset, seed, &o.sets));
            assert_eq!((o.seed, f.seed), (seed, seed));
            h_once.push(o.id.clone());
            h_fresh.push(f.id.clone());
            h_corrected.push(c.id.clone());
        }
        for j in [once, fresh] {
            assert_eq!(shared.get(&j.id), Some(j), "{}", j.id);
        }
        // The new transition differs from the fresh one only in its start.
        assert_eq!((corrected.seed, &corrected.sets, &corrected.kind), (fresh.seed, &fresh.sets, &fresh.kind));
        let config = |j: &Job| presets::find(&j.preset).unwrap().config;
        assert_eq!(config(corrected).overrides_from(&config(fresh)), ["transition_start=next-skill"]);
        let [(_, variants), (_, same)] = curves(&e)[..] else { panic!("two curve figures") };
        assert_eq!(variants, same);
        let runs: Vec<&Vec<String>> = variants.iter().map(|v| &v.runs).collect();
        assert_eq!(runs, [&h_once, &h_fresh, &h_corrected]);
        let against: Vec<(&str, &str)> =
            e.claims.iter().map(|c| (c.curves[0].as_str(), c.curves[1].as_str())).collect();
        let label = |i: usize| variants[i].label.as_str();
        assert_eq!(against, [(label(2), label(0)), (label(2), label(1)), (label(0), label(2)), (label(1), label(2))]);
    }

    #[test]
    fn the_switching_and_the_carried_ant_are_set_against_the_ant_experiments_snn_and_hierarchy() {
        let e = find("ant-switching").unwrap();
        let ant: BTreeMap<String, Job> = find("ant").unwrap().jobs.into_iter().map(|j| (j.id.clone(), j)).collect();
        let [once, switching, transition, hiers @ ..] = &e.jobs[..] else { panic!("three skill jobs first") };
        // The paper's SNN and its first hierarchy are the `ant` experiment's own jobs.
        for j in [once, &hiers[0]] {
            assert_eq!(ant.get(&j.id), Some(j), "{}", j.id);
        }
        // The switching SNN differs from it only in its preset, which only switches the latent.
        assert_eq!((switching.seed, &switching.sets, &switching.kind), (once.seed, &once.sets, &once.kind));
        let config = presets::find(&switching.preset).unwrap().config;
        assert_eq!(config.overrides_from(&presets::find(&once.preset).unwrap().config), ["switch_latent_every=100"]);
        // The transition is trained over the paper's SNN, for the hierarchy's T.
        assert_eq!(transition.kind, JobKind::Transition { skills: once.id.clone() });
        let t = presets::find(&transition.preset).unwrap().config;
        assert_eq!(t.transition_every, presets::find(&hiers[0].preset).unwrap().config.switch_time);
        // Seed 1 of each variant, then seed 2, and so on: five manager seeds, the same hierarchy.
        assert_eq!(hiers.len(), 3 * 5);
        let mut runs = vec![Vec::new(), Vec::new(), Vec::new()];
        for (i, group) in hiers.chunks(3).enumerate() {
            for ((h, skills), runs) in group.iter().zip([once, switching, transition]).zip(&mut runs) {
                assert_eq!(h.kind, JobKind::Hier { skills: skills.id.clone() });
                assert_eq!((&h.preset, h.seed, &h.sets), (&hiers[0].preset, i as u64 + 1, &hiers[0].sets));
                runs.push(h.id.clone());
            }
        }
        let [(_, variants), (_, same)] = curves(&e)[..] else { panic!("two curve figures") };
        assert_eq!(variants, same, "the return and the paths per batch of the same runs");
        assert_eq!(variants.iter().map(|v| v.runs.clone()).collect::<Vec<_>>(), runs);
        // Both ways are set against the paper's curve: a higher return, fewer paths (falls).
        let against: Vec<(&str, &str, &str)> =
            e.claims.iter().map(|c| (c.figure.as_str(), c.curves[0].as_str(), c.curves[1].as_str())).collect();
        let label = |i: usize| variants[i].label.as_str();
        assert_eq!(
            against,
            [
                ("ant-switching-gather-return", label(1), label(0)),
                ("ant-switching-gather-return", label(2), label(0)),
                ("ant-switching-paths", label(0), label(1)),
                ("ant-switching-paths", label(0), label(2)),
            ]
        );
    }
}
