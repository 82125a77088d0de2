//! Named experiments (SPEC §7): each is a set of jobs — training runs, Multi-policy skill sets,
//! exploration rollouts — and the figures and headline numbers drawn from them.
//!
//! * [`catalog`]: which experiments exist and what each runs and draws.
//! * [`plan`]: one experiment's jobs made concrete under an output root — scaled settings, run
//!   directories, what is finished, how long the rest should take.
//! * [`runner`]: runs the unfinished jobs as subprocesses of the `snn4hrl` command line,
//!   `--jobs` at a time, in dependency order.
//! * [`slurm`]: submits them to Slurm instead, one batch job each.
//! * [`throughput`]: how fast this machine runs each kind of job, measured now, for the plan's
//!   expected times.
//! * [`figures`]: renders the figures, the headline numbers and the HTML report.
//! * [`claims`]: decides the paper's claims about the learning curves over the runs.
//!
//! Layout under the output root: `runs/ID/` one directory per job (shared between experiments,
//! so the SNNs pre-trained for Maze 0 are reused by Maze 1, Gather, …), `logs/ID.log` the job's
//! output, and `NAME/` the experiment's figures, `summary.md` and `report.html`.

pub mod catalog;
pub mod claims;
pub mod figures;
pub mod plan;
pub mod runner;
pub mod slurm;
pub mod throughput;

pub use crate::decide::Relation;

/// What a job runs.
#[derive(Clone, Debug, PartialEq)]
pub enum JobKind {
    /// `snn4hrl pretrain` (skills or a flat policy on the proxy reward).
    Pretrain,
    /// `snn4hrl train` (flat TRPO on a downstream task).
    Train,
    /// `snn4hrl hier --skills runs/SKILLS`.
    Hier {
        /// Job id of the skills (an SNN, a Multi-policy set, or a transition job over one).
        skills: String,
    },
    /// `snn4hrl transition --skills runs/SKILLS`: a transition policy between the skills.
    Transition {
        /// Job id of the skills.
        skills: String,
    },
    /// `snn4hrl multipolicy --k K --seed S` (members policy0 … policy{K−1}, seeds S, S + 10, …;
    /// the job's seed is S).
    Multipolicy {
        /// Number of policies.
        k: usize,
    },
    /// `snn4hrl explore`: `skills: None` is the Gaussian rollout.
    Explore {
        /// Job id of the skills, or None for Gaussian actions.
        skills: Option<String>,
        /// Robot of the Gaussian rollout.
        robot: String,
        /// Rollout length (robot steps) at scale 1.
        steps: usize,
        /// Steps between skill choices.
        switch_time: usize,
        /// Paths of this many steps, each from the origin (`None`: one unbroken rollout).
        path_length: Option<usize>,
    },
}

/// One job of an experiment: a preset with a seed and overrides (training jobs), or an
/// exploration rollout.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// Unique id; also its directory under `ROOT/runs`.
    pub id: String,
    /// What it runs.
    pub kind: JobKind,
    /// Preset (training jobs; empty for `Explore`).
    pub preset: String,
    /// Seed (training jobs).
    pub seed: u64,
    /// `key=value` overrides, before scaling.
    pub sets: Vec<String>,
}

impl Job {
    /// Job ids this job needs finished first.
    pub fn deps(&self) -> Vec<&str> {
        match &self.kind {
            JobKind::Hier { skills } | JobKind::Transition { skills } => vec![skills.as_str()],
            JobKind::Explore { skills: Some(s), .. } => vec![s.as_str()],
            _ => Vec::new(),
        }
    }
}

/// A curve of a learning-curve figure: a legend label and the runs averaged into it.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// Legend label.
    pub label: String,
    /// Job ids of its runs.
    pub runs: Vec<String>,
}

/// A figure of an experiment.
#[derive(Clone, Debug, PartialEq)]
pub enum Figure {
    /// Visitation plot and per-skill table of a pre-trained policy or skill set.
    Visit {
        /// File stem under `NAME/`.
        name: String,
        /// Job id.
        run: String,
    },
    /// Learning curves, mean ± std over the runs of each variant.
    Curves {
        /// File stem under `NAME/`.
        name: String,
        /// progress.csv column.
        key: String,
        /// The curves.
        variants: Vec<Variant>,
    },
    /// An exploration rollout's plot and bounding box.
    Explore {
        /// Job id.
        run: String,
    },
    /// The span-of-skills tables ([`crate::span`]) over the SNNs of several pre-training settings.
    Span {
        /// The settings.
        settings: Vec<SpanSetting>,
        /// Pairs of setting labels (first, second) besides each setting's reference, with the
        /// claim that the first gives more diverse skills.
        contrasts: Vec<(String, String)>,
        /// The settings Figure 5's "SNN with the MI bonus" is chosen among and the one that
        /// stays when the sweep cannot tell ([`crate::span::choose`]).
        choice: Option<(Vec<String>, String)>,
    },
    /// The final manager rollouts of a hierarchy run (plot and rollouts.csv).
    Rollouts {
        /// Job id.
        run: String,
    },
}

/// One setting of a [`Figure::Span`]: its SNNs, and the setting it is set against.
#[derive(Clone, Debug, PartialEq)]
pub struct SpanSetting {
    /// How the tables name it.
    pub label: String,
    /// Job ids of its SNNs.
    pub runs: Vec<String>,
    /// Label of the setting it is set against (its integration without the bonus), if any.
    pub reference: Option<String>,
    /// The paper's claim about its share of SNNs with a forward and a backward skill, and that
    /// share.
    pub claim: Option<(&'static str, f64)>,
}

/// A claim of the paper about the curves of one learning-curve figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Claim {
    /// The claim, in the paper's words or near them.
    pub text: &'static str,
    /// The [`Figure::Curves`] it is about (its name).
    pub figure: String,
    /// Labels of its curves: two with a relation, two or more without.
    pub curves: Vec<String>,
    /// What it says of the first curve against the second; `None`: that the curves differ
    /// (their runs do not all come from one distribution).
    pub relation: Option<Relation>,
}

/// A named experiment.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// Name used on the command line.
    pub name: &'static str,
    /// Which figure or claim of the paper it reproduces.
    pub paper: &'static str,
    /// The jobs.
    pub jobs: Vec<Job>,
    /// The figures.
    pub figures: Vec<Figure>,
    /// The paper's claim the headline is compared with; `None` where the paper makes none and the
    /// question is this project's (its [`Claim`]s below state it).
    pub claim: Option<&'static str>,
    /// The paper's claims about its learning curves, decided over the runs ([`claims`]).
    pub claims: Vec<Claim>,
}
