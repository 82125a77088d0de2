//! Policy checkpoints: a versioned JSON document (`checkpoint.json` in a run directory).
//!
//! ```text
//! { "format": "snn4hrl-checkpoint", "version": 1,
//!   "robot": "swimmer", "obs_dim": 8, "action_dim": 2,
//!   "policy": { "kind": "gaussian", "hidden": [32, 32], "num_skills": 6, "integration": "bilinear" },
//!   "iterations_done": 12, "env_steps": 600000, "nonfinite_updates": 0,
//!   "params": [...],            // gaussian: MLP layers then log_std; categorical (manager): MLP layers;
//!                               // categorical-gru: the GRU's (snn4hrl_nn::Gru)
//!   "baseline": [...] | null,   // linear feature baseline weights
//!   "posterior": [...] }        // only with mi_posterior = mlp: the classifier's parameters
//! ```
//! Floats are written with shortest round-trip formatting and parsed exactly, so a loaded policy
//! is bit-identical to the saved one.

use std::path::Path;

use anyhow::Result;
use serde::{Deserialize, Serialize};
use snn4hrl_nn::PolicySpec;

use crate::error::InputError;
use crate::run_dir::write_atomic;

/// Magic string of the format.
pub const FORMAT: &str = "snn4hrl-checkpoint";
/// Current version.
pub const VERSION: u32 = 1;

/// Policy architecture as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyHeader {
    /// `gaussian` (skills, flat policies), `categorical` (the manager), `categorical-gru` (a
    /// GRU manager) or `fine-tuned` (a manager and its SNN skills, `[manager… | skills…]`; the
    /// header's hidden widths are the manager's, K and the integration the SNN's); absent in
    /// the first checkpoints, which were all Gaussian.
    #[serde(default = "gaussian_kind")]
    pub kind: String,
    /// Hidden widths.
    pub hidden: Vec<usize>,
    /// K (0 for flat policies).
    pub num_skills: usize,
    /// `none`, `concat` or `bilinear`.
    pub integration: String,
}

fn gaussian_kind() -> String {
    "gaussian".into()
}

/// What a checkpoint must match: the policy header and the dimensions.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// Architecture.
    pub header: PolicyHeader,
    /// Observation length.
    pub obs_dim: usize,
    /// Action length (the manager: K).
    pub action_dim: usize,
}

impl From<&PolicySpec> for Shape {
    fn from(spec: &PolicySpec) -> Self {
        Shape {
            header: PolicyHeader {
                kind: "gaussian".into(),
                hidden: spec.hidden.clone(),
                num_skills: spec.latent_dim,
                integration: spec.integration.to_string(),
            },
            obs_dim: spec.obs_dim,
            action_dim: spec.action_dim,
        }
    }
}

impl Shape {
    /// The manager over `k` skills, its network `mlp` (kind `categorical`) or `gru` (kind
    /// `categorical-gru`).
    pub fn manager(obs_dim: usize, k: usize, hidden: &[usize], network: &str) -> Self {
        Shape {
            header: PolicyHeader {
                kind: if network == "gru" { "categorical-gru".into() } else { "categorical".into() },
                hidden: hidden.to_vec(),
                num_skills: k,
                integration: "none".into(),
            },
            obs_dim,
            action_dim: k,
        }
    }
}

impl Shape {
    /// A manager over the task observation (`obs_dim`, hidden widths `hidden`) and its SNN
    /// skills `skills` fine-tuned together; the action is the robot's.
    pub fn fine_tuned(obs_dim: usize, hidden: &[usize], skills: &PolicySpec) -> Self {
        Shape {
            header: PolicyHeader {
                kind: "fine-tuned".into(),
                hidden: hidden.to_vec(),
                num_skills: skills.latent_dim,
                integration: skills.integration.to_string(),
            },
            obs_dim,
            action_dim: skills.action_dim,
        }
    }
}

/// A saved policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    /// Always [`FORMAT`].
    pub format: String,
    /// Format version.
    pub version: u32,
    /// Robot name.
    pub robot: String,
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub action_dim: usize,
    /// Architecture.
    pub policy: PolicyHeader,
    /// Iterations completed when saved.
    pub iterations_done: u64,
    /// Environment steps when saved.
    pub env_steps: u64,
    /// Updates rejected for non-finite values when saved (absent in the first checkpoints: 0).
    #[serde(default)]
    pub nonfinite_updates: u64,
    /// Flat policy parameters.
    pub params: Vec<f64>,
    /// Baseline weights.
    pub baseline: Option<Vec<f64>>,
    /// The MLP posterior's parameters, the start of the next iteration's fit (absent with the
    /// grid posterior, so those checkpoints are as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub posterior: Option<Vec<f64>>,
}

/// A checkpoint's counters, read without checking (or keeping) its parameters: how far a run
/// got, for readers of a run directory (plans, `progress.csv` readers, `multipolicy`).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
pub struct Counters {
    /// Iterations completed.
    pub iterations_done: u64,
    /// Environment steps (0 if absent).
    #[serde(default)]
    pub env_steps: u64,
}

impl Counters {
    /// The counters of the checkpoint at `path`; `None` if there is none yet.
    pub fn read(path: &Path) -> Result<Option<Self>, InputError> {
        let bytes = match std::fs::read(path) {
            Ok(bytes) => bytes,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(InputError::new(format!("cannot read {}: {e}", path.display()))),
        };
        serde_json::from_slice(&bytes)
            .map(Some)
            .map_err(|e| InputError::new(format!("checkpoint {} is corrupt or not a checkpoint: {e}", path.display())))
    }
}

impl Checkpoint {
    /// A checkpoint of `params` for `spec`.
    pub fn new(
        robot: &str,
        shape: &Shape,
        iterations_done: u64,
        env_steps: u64,
        nonfinite_updates: u64,
        params: &[f64],
        baseline: Option<&[f64]>,
    ) -> Self {
        Checkpoint {
            format: FORMAT.into(),
            version: VERSION,
            robot: robot.into(),
            obs_dim: shape.obs_dim,
            action_dim: shape.action_dim,
            policy: shape.header.clone(),
            iterations_done,
            env_steps,
            nonfinite_updates,
            params: params.to_vec(),
            baseline: baseline.map(|b| b.to_vec()),
            posterior: None,
        }
    }

    /// The same checkpoint holding an MLP posterior's parameters too (none if `posterior` is
    /// empty).
    pub fn with_posterior(mut self, posterior: &[f64]) -> Self {
        self.posterior = (!posterior.is_empty()).then(|| posterior.to_vec());
        self
    }

    /// Writes atomically. Refuses non-finite parameters (the previous checkpoint stays).
    pub fn save(&self, path: &Path) -> Result<()> {
        if let Some(i) = self.params.iter().chain(self.posterior.iter().flatten()).position(|p| !p.is_finite()) {
            anyhow::bail!("refusing to write a checkpoint with a non-finite parameter (index {i})");
        }
        write_atomic(path, serde_json::to_string(self)?.as_bytes())
    }

    /// Reads and checks a checkpoint against the expected policy shape.
    pub fn load(path: &Path, robot: &str, shape: &Shape, param_count: usize) -> Result<Self, InputError> {
        let bytes = std::fs::read(path)
            .map_err(|e| InputError::new(format!("cannot read checkpoint {}: {e}", path.display())))?;
        Self::parse(&bytes, path, robot, shape, param_count)
    }

    /// Parses and checks the bytes of a checkpoint (`path` only names it in messages).
    pub fn parse(
        bytes: &[u8],
        path: &Path,
        robot: &str,
        shape: &Shape,
        param_count: usize,
    ) -> Result<Self, InputError> {
        let ck: Checkpoint = serde_json::from_slice(bytes).map_err(|e| {
            InputError::new(format!("checkpoint {} is corrupt or not a checkpoint: {e}", path.display()))
        })?;
        let fail = |why: String| Err(InputError::new(format!("checkpoint {}: {why}", path.display())));
        if ck.format != FORMAT {
            return fail(format!("format `{}` is not `{FORMAT}`", ck.format));
        }
        if ck.version != VERSION {
            return fail(format!(
                "format version {} is not supported (this build reads version {VERSION})",
                ck.version
            ));
        }
        if ck.robot != robot {
            return fail(format!("saved for robot `{}`, the run is for `{robot}`", ck.robot));
        }
        if ck.obs_dim != shape.obs_dim || ck.action_dim != shape.action_dim {
            return fail(format!(
                "dimensions obs {} / action {} do not match the run's obs {} / action {}",
                ck.obs_dim, ck.action_dim, shape.obs_dim, shape.action_dim
            ));
        }
        if ck.policy != shape.header {
            return fail(format!("architecture {:?} does not match the run's {:?}", ck.policy, shape.header));
        }
        if ck.params.len() != param_count {
            return fail(format!("holds {} parameters, the architecture needs {param_count}", ck.params.len()));
        }
        if ck.params.iter().chain(ck.posterior.iter().flatten()).any(|p| !p.is_finite()) {
            return fail("holds a non-finite parameter".into());
        }
        if let Some(b) = &ck.baseline
            && (b.len() != 2 * shape.obs_dim + 4 || b.iter().any(|w| !w.is_finite()))
        {
            return fail(format!(
                "baseline has {} weights (needs {}) or a non-finite one",
                b.len(),
                2 * shape.obs_dim + 4
            ));
        }
        Ok(ck)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use snn4hrl_nn::{GaussianPolicy, LatentIntegration};

    fn pspec() -> PolicySpec {
        PolicySpec {
            obs_dim: 8,
            action_dim: 2,
            hidden: vec![4],
            latent_dim: 2,
            integration: LatentIntegration::Bilinear,
        }
    }

    fn spec() -> Shape {
        Shape::from(&pspec())
    }

    fn valid() -> (Vec<u8>, usize) {
        let policy = GaussianPolicy::new(pspec());
        let params = policy.init_params(&mut snn4hrl_core::Rng::new(1));
        let ck = Checkpoint::new("swimmer", &spec(), 3, 300, 0, &params, Some(&[0.5; 20]));
        (serde_json::to_vec(&ck).unwrap(), policy.param_count())
    }

    #[test]
    fn round_trip_is_exact() {
        let (bytes, n) = valid();
        let ck = Checkpoint::parse(&bytes, Path::new("c"), "swimmer", &spec(), n).unwrap();
        assert_eq!(serde_json::to_vec(&ck).unwrap(), bytes);
    }

    #[test]
    fn mismatches_are_named() {
        let (bytes, n) = valid();
        let e = Checkpoint::parse(&bytes, Path::new("c"), "snake", &spec(), n).unwrap_err().to_string();
        assert!(e.contains("saved for robot `swimmer`"), "{e}");
        let other = Shape::from(&PolicySpec { hidden: vec![5], ..pspec() });
        let e = Checkpoint::parse(&bytes, Path::new("c"), "swimmer", &other, n).unwrap_err().to_string();
        assert!(e.contains("architecture"), "{e}");
        let manager = Shape::manager(8, 2, &[4], "mlp");
        let e = Checkpoint::parse(&bytes, Path::new("c"), "swimmer", &manager, n).unwrap_err().to_string();
        assert!(e.contains("architecture"), "a skill checkpoint is not a manager's: {e}");
        let text = String::from_utf8(bytes).unwrap().replace("\"version\":1", "\"version\":7");
        let e = Checkpoint::parse(text.as_bytes(), Path::new("c"), "swimmer", &spec(), n).unwrap_err().to_string();
        assert!(e.contains("version 7 is not supported"), "{e}");
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let _ = Checkpoint::parse(&bytes, Path::new("c"), "swimmer", &spec(), 10);
        }

        #[test]
        fn mutated_checkpoints_never_panic(cut in 0usize..2000, pos in 0usize..2000, byte in any::<u8>()) {
            let (mut bytes, n) = valid();
            let p = pos % bytes.len();
            bytes[p] = byte;
            bytes.truncate(cut.max(p + 1).min(bytes.len()));
            match Checkpoint::parse(&bytes, Path::new("c"), "swimmer", &spec(), n) {
                Ok(ck) => prop_assert!(ck.params.iter().all(|x| x.is_finite()) && ck.params.len() == n),
                Err(e) => prop_assert!(!e.to_string().is_empty()),
            }
        }
    }
}
