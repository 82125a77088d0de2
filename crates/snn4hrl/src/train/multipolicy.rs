//! The Multi-policy baseline's skills (paper §6.4): K flat policies trained independently on the
//! pre-training task (seeds S, S + 10, …; S = 10 gives the released code's 10, 20, …, and sets
//! with first seeds 10, 70, 130, … have disjoint seeds), recorded as one skill set
//! (`DIR/skillset.json`) that a hierarchy accepts as its skills. Members already finished are
//! kept; an interrupted member is resumed.
//!
//! A front end opens the set ([`SkillSet::open`]), trains each member that is not finished as a
//! [`Run`] of its own ([`SkillSet::run`]), and writes `skillset.json` when all are
//! ([`SkillSet::finish`]).

use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::checkpoint::Counters;
use crate::config::RunParams;
use crate::error::InputError;
use crate::lock::DirLock;
use crate::presets;
use crate::run_dir::write_atomic;
use crate::skills::{SKILLSET_FORMAT, SkillSetFile};
use crate::train::run::{Kind, Options, Run, Spec};

/// Where a member stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    /// Every iteration done.
    Finished,
    /// Started and stopped: it resumes.
    Partial,
    /// Not started.
    Fresh,
}

/// One of the K policies.
#[derive(Clone, Debug)]
pub struct Member {
    /// `policy0` … `policy{K−1}`, its directory under the set's.
    pub name: String,
    /// Its place i in the set.
    pub index: usize,
    /// Its run directory.
    pub dir: PathBuf,
    /// Its seed: the set's first seed + 10 i.
    pub seed: u64,
    /// Where it stands.
    pub state: State,
}

/// A Multi-policy skill set being trained; holds the set directory's lock.
pub struct SkillSet {
    preset: String,
    robot: String,
    k: usize,
    first_seed: u64,
    overrides: Vec<String>,
    dir: PathBuf,
    _lock: DirLock,
}

/// The first seed of the released code's set (members 10, 20, …).
pub const DEFAULT_FIRST_SEED: u64 = 10;

impl SkillSet {
    /// The set of `k` members of the flat pre-training preset `preset` with `overrides`, member
    /// `i` seeded `first_seed + 10 i`, in `dir` (made if missing). A member already started with
    /// another seed is refused.
    pub fn open(preset: &str, k: usize, first_seed: u64, overrides: &[String], dir: &Path) -> Result<SkillSet> {
        if k == 0 {
            return Err(InputError::new("k (the number of policies) must be ≥ 1").into());
        }
        let found = presets::find(preset)?;
        if found.config.integration != "none" || found.config.task != "pretrain" {
            return Err(InputError::new(format!(
                "{} is not a flat pre-training preset (use e.g. swimmer-trpo)",
                found.name
            ))
            .into());
        }
        Spec::new(&found.name, None, overrides)?;
        std::fs::create_dir_all(dir).map_err(|e| InputError::new(format!("cannot create {}: {e}", dir.display())))?;
        let lock = DirLock::take(dir, "skill-set directory")?;
        let set = SkillSet {
            preset: found.name,
            robot: found.config.robot,
            k,
            first_seed,
            overrides: overrides.to_vec(),
            dir: dir.to_path_buf(),
            _lock: lock,
        };
        for m in set.members().iter().filter(|m| m.state != State::Fresh) {
            let had = RunParams::load(&m.dir)?.config.seed;
            if had != m.seed {
                return Err(InputError::new(format!(
                    "{} was trained with seed {had}, not {}: a set keeps the first seed it was started with ({})",
                    m.dir.display(),
                    m.seed,
                    had.wrapping_sub(10 * m.index as u64)
                ))
                .into());
            }
        }
        Ok(set)
    }

    /// The seed of the first member.
    pub fn first_seed(&self) -> u64 {
        self.first_seed
    }

    /// The preset of every member.
    pub fn preset(&self) -> &str {
        &self.preset
    }

    /// The members, in order, and where each stands.
    pub fn members(&self) -> Vec<Member> {
        (0..self.k)
            .map(|i| {
                let name = format!("policy{i}");
                let dir = self.dir.join(&name);
                let finished = RunParams::load(&dir).ok().and_then(|p| {
                    let c = Counters::read(&dir.join("checkpoint.json")).ok()??;
                    Some(c.iterations_done >= p.config.n_iterations as u64)
                });
                let state = match finished {
                    Some(true) => State::Finished,
                    _ if dir.join("params.json").exists() => State::Partial,
                    _ => State::Fresh,
                };
                Member { name, index: i, dir, seed: self.first_seed + 10 * i as u64, state }
            })
            .collect()
    }

    /// The run of `member`: resumed if it had started, else fresh (a finished member is refused
    /// by the run's first iteration, so skip those).
    pub fn run(&self, member: &Member, options: &Options) -> Result<Run> {
        match member.state {
            State::Partial | State::Finished => Run::resume(Kind::Pretrain, &member.dir, options),
            State::Fresh => {
                let spec = Spec::new(&self.preset, Some(member.seed), &self.overrides)?;
                Run::create(Kind::Pretrain, spec, &member.dir, false, options)
            }
        }
    }

    /// Writes `skillset.json` once every member is finished; returns its path.
    pub fn finish(&self) -> Result<PathBuf> {
        if let Some(m) = self.members().iter().find(|m| m.state != State::Finished) {
            return Err(InputError::new(format!("{} is not trained yet", m.dir.display())).into());
        }
        let runs = (0..self.k).map(|i| format!("policy{i}")).collect();
        let file = SkillSetFile { format: SKILLSET_FORMAT.into(), version: 1, robot: self.robot.clone(), runs };
        let path = self.dir.join("skillset.json");
        write_atomic(&path, serde_json::to_string_pretty(&file)?.as_bytes())?;
        Ok(path)
    }
}
