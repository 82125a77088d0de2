//! Loading frozen skills for a hierarchy.
//!
//! A skill directory is either
//! * an SNN pre-training run (`params.json` + `checkpoint.json` with `num_skills ≥ 1`): skill `k`
//!   is the SNN with latent `k`; or
//! * a Multi-policy skill set: `skillset.json` listing K flat pre-training runs
//!   (`{"format": "snn4hrl-skillset", "version": 1, "robot": "swimmer", "runs": ["policy0", …]}`,
//!   paths relative to the skill directory), written by `snn4hrl multipolicy`; or
//! * a transition run (`snn4hrl transition --skills DIR`): the skills it recorded, with its
//!   transition policy for the robot steps after each switch.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use snn4hrl_algo::hierarchy::SkillSet;
use snn4hrl_algo::transition::Transition;
use snn4hrl_nn::{GaussianPolicy, PolicySpec};

use crate::checkpoint::{Checkpoint, Shape};
use crate::config::RunParams;
use crate::error::InputError;

/// Magic string of `skillset.json`.
pub const SKILLSET_FORMAT: &str = "snn4hrl-skillset";

/// The `skillset.json` of a Multi-policy skill set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkillSetFile {
    /// Always [`SKILLSET_FORMAT`].
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// Robot of every member.
    pub robot: String,
    /// Member run directories, relative to the skill directory.
    pub runs: Vec<String>,
}

/// Loaded skills and where they come from.
pub struct LoadedSkills {
    /// The skills.
    pub set: SkillSet,
    /// Their robot.
    pub robot: String,
    /// `snn` or `multi-policy`.
    pub kind: &'static str,
    /// From a transition run: its policy for the robot steps after each switch.
    pub transition: Option<Arc<Transition>>,
}

/// One trained Gaussian policy from a run directory.
fn load_policy(dir: &Path) -> Result<(String, GaussianPolicy, Vec<f64>), InputError> {
    let (params, policy, weights) = load_gaussian(dir)?;
    if params.config.task != "pretrain" || params.config.observation != "ego" {
        return Err(InputError::new(format!(
            "{}: skills must be pre-trained on the pre-training task with the ego observation (task `{}`, observation `{}`)",
            dir.display(),
            params.config.task,
            params.config.observation
        )));
    }
    Ok((params.config.robot, policy, weights))
}

/// The Gaussian policy of any `pretrain` or `train` run directory: its settings, the policy and
/// the checkpoint's parameters.
pub fn load_gaussian(dir: &Path) -> Result<(RunParams, GaussianPolicy, Vec<f64>), InputError> {
    let params = RunParams::load(dir)?;
    not_a_transition_run(dir, &params)?;
    let resolved = params.config.resolve()?;
    let policy = GaussianPolicy::new(resolved.policy);
    let weights = checkpoint_params(dir, &params, &policy)?;
    Ok((params, policy, weights))
}

/// The parameters of `policy` in the checkpoint of the run in `dir` (with `params`).
fn checkpoint_params(dir: &Path, params: &RunParams, policy: &GaussianPolicy) -> Result<Vec<f64>, InputError> {
    let shape = Shape::from(policy.spec());
    Ok(Checkpoint::load(&dir.join("checkpoint.json"), &params.config.robot, &shape, policy.param_count())?.params)
}

/// Refuses the transition run in `dir` (with `params`) where a policy of its own is wanted:
/// its policy acts only between the skills it recorded.
pub fn not_a_transition_run(dir: &Path, params: &RunParams) -> Result<(), InputError> {
    if params.config.transition_steps == 0 {
        return Ok(());
    }
    Err(InputError::new(format!(
        "{} is a transition run: its policy acts only between the skills it recorded; give those skills, or run a hierarchy over it (hier --skills {})",
        dir.display(),
        dir.display()
    )))
}

/// The `skillset.json` of `dir`, if it has one.
fn read_skillset(dir: &Path) -> Result<Option<SkillSetFile>, InputError> {
    let list = dir.join("skillset.json");
    if !list.exists() {
        return Ok(None);
    }
    let bytes = std::fs::read(&list).map_err(|e| InputError::new(format!("cannot read {}: {e}", list.display())))?;
    let file: SkillSetFile =
        serde_json::from_slice(&bytes).map_err(|e| InputError::new(format!("{} is corrupt: {e}", list.display())))?;
    if file.format != SKILLSET_FORMAT || file.version != 1 {
        return Err(InputError::new(format!("{}: not a version-1 {SKILLSET_FORMAT} file", list.display())));
    }
    Ok(Some(file))
}

/// The member run directories of the Multi-policy skill set in `dir`; `None` if `dir` is not one.
pub fn members(dir: &Path) -> Result<Option<Vec<PathBuf>>, InputError> {
    Ok(read_skillset(dir)?.map(|f| f.runs.iter().map(|r| dir.join(r)).collect()))
}

/// A transition policy's shape: the flat policy of `resolved` over the robot's observation
/// and a one-hot of `num_skills` skills.
pub fn transition_spec(resolved: &crate::config::Resolved, num_skills: usize) -> PolicySpec {
    PolicySpec { obs_dim: resolved.policy.obs_dim + num_skills, ..resolved.policy.clone() }
}

/// Loads the skills in `dir` (see the module docs).
pub fn load(dir: &Path) -> Result<LoadedSkills, InputError> {
    if dir.join("params.json").exists() {
        let params = RunParams::load(dir)?;
        if params.config.transition_steps > 0 {
            return load_with_transition(dir, &params);
        }
    }
    load_skills(dir)
}

/// The skills of the transition run in `dir` (with `params`, its params.json) and its policy.
fn load_with_transition(dir: &Path, params: &RunParams) -> Result<LoadedSkills, InputError> {
    let recorded = params
        .skills
        .as_deref()
        .ok_or_else(|| InputError::new(format!("{}: a transition run without its skills recorded", dir.display())))?;
    let mut loaded = load_skills(&resolve_recorded(dir, recorded))?;
    let resolved = params.config.resolve()?;
    let k = loaded.set.num_skills();
    let policy = GaussianPolicy::new(transition_spec(&resolved, k));
    let weights = checkpoint_params(dir, params, &policy)?;
    let mut transition = Transition::new(policy, weights, params.config.transition_steps, k, loaded.set.obs_dim())
        .map_err(|e| InputError::new(format!("{}: {e}", dir.display())))?;
    if params.config.transition_corrects_the_next_skill() {
        transition = transition.correcting_the_next_skill();
    }
    loaded.transition = Some(Arc::new(transition));
    Ok(loaded)
}

/// The frozen skills in `dir` for a command that runs skills alone (`explore`, `skill-search`,
/// `bench`): a transition run is refused, as its transition would be left out.
pub fn load_frozen(dir: &Path, command: &str) -> Result<LoadedSkills, InputError> {
    let loaded = load(dir)?;
    if loaded.transition.is_some() {
        return Err(InputError::new(format!(
            "{command} runs frozen skills alone, and {} is a transition run: give the skills it was trained over",
            dir.display()
        )));
    }
    Ok(loaded)
}

/// Loads the SNN or the Multi-policy skill set in `dir`.
fn load_skills(dir: &Path) -> Result<LoadedSkills, InputError> {
    let list = dir.join("skillset.json");
    if let Some(file) = read_skillset(dir)? {
        let mut members = Vec::new();
        for run in &file.runs {
            let (robot, policy, params) = load_policy(&dir.join(run))?;
            if robot != file.robot {
                return Err(InputError::new(format!(
                    "{}: skill {run} is for robot `{robot}`, the set for `{}`",
                    list.display(),
                    file.robot
                )));
            }
            members.push((policy, params));
        }
        let set = SkillSet::Multi(members);
        set.validate().map_err(|e| InputError::new(format!("{}: {e}", list.display())))?;
        return Ok(LoadedSkills { set, robot: file.robot, kind: "multi-policy", transition: None });
    }
    if !dir.join("params.json").exists() {
        return Err(InputError::new(format!(
            "{} holds no skills: expected an SNN pre-training run (params.json) or a Multi-policy skillset.json",
            dir.display()
        )));
    }
    let (robot, policy, params) = load_policy(dir)?;
    if policy.spec().latent_dim == 0 {
        return Err(InputError::new(format!(
            "{} holds a flat policy; use an SNN run, or a Multi-policy skill set from `snn4hrl multipolicy`",
            dir.display()
        )));
    }
    Ok(LoadedSkills { set: SkillSet::Snn { policy, params }, robot, kind: "snn", transition: None })
}

/// Absolute form of `dir`.
pub fn absolute(dir: &Path) -> PathBuf {
    std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf())
}

/// How a hierarchy run in `run_dir` records its skills `skills_dir` in params.json: relative to
/// the run directory when they share a parent (a run and its skills in one experiment root, or
/// in one repository clone: the pair can move together), else absolute.
pub fn recorded(run_dir: &Path, skills_dir: &Path) -> String {
    let (from, to) = (lexical_absolute(run_dir), absolute(skills_dir));
    let (a, b): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common <= 1 {
        return to.display().to_string();
    }
    let mut rel = PathBuf::new();
    for _ in common..a.len() {
        rel.push("..");
    }
    for c in &b[common..] {
        rel.push(c);
    }
    rel.display().to_string()
}

/// The skills directory a run in `run_dir` recorded (relative to the run, or absolute).
pub fn resolve_recorded(run_dir: &Path, recorded: &str) -> PathBuf {
    let p = Path::new(recorded);
    if p.is_absolute() { p.to_path_buf() } else { run_dir.join(p) }
}

/// `path` made absolute against the working directory, with `.` and `..` removed, without
/// touching the file system (the run directory may not exist yet).
fn lexical_absolute(path: &Path) -> PathBuf {
    let joined = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().map(|d| d.join(path)).unwrap_or_else(|_| path.to_path_buf())
    };
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    // The run directory's existing ancestors in their canonical form, so that symbolic links
    // on either side agree.
    let mut existing = out.clone();
    let mut rest = Vec::new();
    while !existing.exists() {
        match existing.file_name() {
            Some(n) => rest.push(n.to_os_string()),
            None => break,
        }
        existing.pop();
    }
    let mut canonical = absolute(&existing);
    for n in rest.iter().rev() {
        canonical.push(n);
    }
    canonical
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skills_are_recorded_relative_to_the_run_when_they_share_a_parent() {
        let root = std::env::temp_dir().join(format!("snn4hrl-recorded-{}", std::process::id()));
        let skills = root.join("pretrained/swimmer-snn");
        std::fs::create_dir_all(&skills).unwrap();
        let run = root.join("results/maze0/runs/hier/x");
        let rec = recorded(&run, &skills);
        assert_eq!(rec, "../../../../../pretrained/swimmer-snn");
        std::fs::create_dir_all(&run).unwrap();
        assert_eq!(absolute(&resolve_recorded(&run, &rec)), absolute(&skills));
        // Only the root in common: absolute.
        assert!(Path::new(&recorded(Path::new("/nonexistent-a/run"), &skills)).is_absolute());
        let _ = std::fs::remove_dir_all(&root);
    }
}
