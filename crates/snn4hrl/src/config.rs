//! The experiment configuration: one serde struct, written to `params.json`, with `--set`
//! overrides and validation.

use serde::{Deserialize, Serialize};
use snn4hrl_algo::fine_tune::ManagerGradient;
use snn4hrl_algo::hierarchy::SwitchTime;
use snn4hrl_algo::mlp_posterior::{MlpPosteriorConfig, PosteriorInput};
use snn4hrl_algo::sampler::BatchCount;
use snn4hrl_algo::{MiPosterior, TrainerConfig, TrpoConfig};
use snn4hrl_envs::{GatherConfig, MazeConfig, MazeId, ObservationKind, Physics, PretrainConfig, Robot, TaskConfig};
use snn4hrl_nn::{LatentIntegration, PolicySpec};

use crate::error::InputError;

/// Largest accepted hidden width (bounds memory; the paper uses 32, the code 64).
const MAX_WIDTH: usize = 4096;
/// Largest accepted number of hidden layers.
const MAX_LAYERS: usize = 16;
/// Largest accepted number of skills.
const MAX_SKILLS: usize = 1024;
/// Largest accepted batch size or path length.
const MAX_STEPS: usize = 100_000_000;
/// Largest accepted number of iterations.
const MAX_ITERATIONS: usize = 10_000_000;

/// Everything that defines a pre-training run. Defaults are the paper's (SPEC §3–§5, §7).
/// Keys missing from a `params.json` take these defaults (so run directories written before a
/// key existed still load); unknown keys are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentConfig {
    /// Robot: `swimmer` or `snake`.
    pub robot: String,
    /// Task: `pretrain` (CoM-speed proxy reward), `maze0` … `maze3`, or `gather`.
    pub task: String,
    /// Physics: `planar` (the planar solver, MuJoCo's trajectories several times faster;
    /// Swimmer and Snake; the default of new runs) or `mujoco` (every substep in MuJoCo; the
    /// Ant's only choice). A `params.json` written before this key existed means `mujoco`.
    #[serde(default = "physics_before_the_key")]
    pub physics: String,
    /// Maze cell size s (`null`: the paper's, Swimmer 2, Snake 7; code: Swimmer 3). Range (0, 100].
    #[serde(alias = "maze_size_scaling")]
    pub cell_size: Option<f64>,
    /// Gather activity range R (`null`: Swimmer 6, Snake 10); also the Gather sensor range.
    /// Range (0, 1000].
    pub activity_range: Option<f64>,
    /// Gather sensor span in radians (`null`: 2π; the benchmark setting uses π). Range (0, 2π].
    pub sensor_span: Option<f64>,
    /// Maze goal reward (1, so the average return is the success rate; the code's CoM baseline
    /// uses 1e6). Range [−1e9, 1e9].
    pub goal_reward: f64,
    /// Weight of the CoM pre-training reward added to the downstream reward (0; the CoM
    /// baseline of §6.4 adds it). Range [0, 1000].
    pub coef_inner_rew: f64,
    /// Switch time T of the hierarchy: robot steps per manager decision (0: no hierarchy;
    /// paper: 500 for mazes, 10 for Gather). With T > 0, `batch_size` and `max_path_length` still
    /// count robot steps. Range 0 to `max_path_length`. With `switch_time_max`, T_min.
    pub switch_time: usize,
    /// With a hierarchy, 0 (the paper's fixed T) or T_max: each decision's T is then drawn
    /// uniformly from `switch_time..=switch_time_max` (HiPPO's random time commitment), a batch
    /// counts robot steps, and a path is cut after `max_path_length` robot steps however many
    /// decisions it took. Range 0, or `switch_time` to `max_path_length`.
    pub switch_time_max: usize,
    /// How a hierarchy's skills end: `fixed` (after `switch_time` robot steps, or a random
    /// number with `switch_time_max`; the paper's) or `learned` (beyond the paper, the
    /// option-critic formulation): the manager decides at every robot step whether the running
    /// skill goes on or which skill starts, and sees which one runs. `switch_time` is then the
    /// mean skill duration of the fresh manager, and the reference that turns `discount` and
    /// `gae_lambda`, per decision of T robot steps, into per-step values (γ^(1/T), λ^(1/T)); a
    /// path is `max_path_length` manager steps. Needs `switch_time` ≥ 2 and no `switch_time_max`.
    pub termination: String,
    /// With `termination = learned`, the cost taken from the manager's reward at each switch (a
    /// step that picks a skill instead of letting the running one go on; the option-critic's
    /// deliberation cost). Not in `TrueAverageReturn`. Range [0, 1000]; 0 without a learned
    /// termination.
    pub switch_cost: f64,
    /// A hierarchy's manager network: `mlp` (the paper's: `hidden_sizes` tanh layers over the
    /// observation at the decision) or `gru` (beyond the paper, its Discussion's "recurrent
    /// architecture at the Manager level"): a GRU of `hidden_sizes` units (one width) reads the
    /// task observations after each of the last `switch_time` robot steps, oldest first (at a
    /// decision with a fixed T: those of the skill that just ran), and a linear layer gives the
    /// logits. Not with a learned termination.
    pub manager_network: String,
    /// A hierarchy's skills: `none` (the paper's: frozen) or `joint` (beyond the paper, its
    /// Discussion's "end-to-end training"; HiPPO's joint update): the SNN's parameters train
    /// with the manager's, one TRPO update of both under one trust region (the manager's mean KL
    /// per decision plus the skills' per robot step ≤ `max_kl`), over paths of robot steps with
    /// the discount and GAE λ per decision taken per robot step as `γ^(1/T)`, `λ^(1/T)`. Needs
    /// SNN skills, a fixed T, the MLP manager and a fixed termination.
    pub fine_tune: String,
    /// With `fine_tune = joint`, how the manager's parameters get their gradient: `score` (the
    /// likelihood ratio of its choices, as the paper's manager) or `straight_through` (beyond
    /// the paper, its Discussion's "straight-through gradient estimators"): through the skills'
    /// log-likelihood of the actions taken, by the straight-through Gumbel-softmax estimator
    /// (forward the manager's choice, backward its relaxation `softmax((l + g)/τ)`), under the
    /// same trust region.
    pub manager_gradient: String,
    /// τ of the straight-through manager's relaxation (1; no source gives one for this use).
    /// Range (0, 100]; only with `manager_gradient = straight_through`.
    pub gumbel_temperature: f64,
    /// Observation: `ego` (`qpos[2:], qvel`; default) or `full` (`qpos, qvel, com`).
    pub observation: String,
    /// Latent integration: `none` (flat Gaussian policy), `concat` or `bilinear`.
    pub integration: String,
    /// Number of skills K (paper: 6; 0 for a flat policy). Range 0 to 1024.
    #[serde(alias = "latent_dim")]
    pub num_skills: usize,
    /// Hidden layer widths (paper: [32, 32]; code: [64, 64]). 1 to 16 layers of 1 to 4096.
    pub hidden_sizes: Vec<usize>,
    /// Minimum environment steps per iteration (paper: 50,000). Range 1 to 10⁸, and what fits in
    /// memory (checked before the run starts).
    pub batch_size: usize,
    /// Maximum path length (paper: 500). Range 1 to 10⁸, and what fits in memory.
    pub max_path_length: usize,
    /// TRPO iterations (code: 500). Range 0 to 10⁷.
    pub n_iterations: usize,
    /// Discount γ (0.99). Range [0, 1].
    pub discount: f64,
    /// GAE λ (1.0, rllab default). Range [0, 1].
    pub gae_lambda: f64,
    /// KL trust region δ (0.01). Range (0, 1].
    #[serde(alias = "step_size")]
    pub max_kl: f64,
    /// What `max_kl` bounds: `step` (the mean KL per policy step, as in every TRPO run; for a
    /// hierarchy with a fixed or random T, per decision) or `decision`, with a learned
    /// termination only: `max_kl / switch_time` per manager step, which is a robot step, so that
    /// an update may change a path as much as it may change the paper's manager, which decides
    /// every T robot steps (the KL of a path is the sum of its steps').
    pub max_kl_per: String,
    /// Conjugate-gradient iterations (10). Range 1 to 1000.
    pub cg_iters: usize,
    /// Fisher damping (1e-5). Range [0, 1e6].
    pub cg_damping: f64,
    /// Line-search backtracking factor (0.8). Range (0, 1].
    pub backtrack_ratio: f64,
    /// Line-search steps (15). Range 1 to 1000.
    pub max_backtracks: usize,
    /// MI bonus coefficient α_H (0 = no bonus). Range [0, 1000].
    #[serde(alias = "snn_H_bonus")]
    pub mi_bonus_coef: f64,
    /// Bonus grid cells per unit length (paper: 10; code: 5). Range (0, 1000].
    pub mesh_density: f64,
    /// The bonus's posterior `p̂(z | c)`: `grid` (visitation counts, the paper's) or `mlp` (a
    /// 2×32 classifier over the CoM fitted by maximum likelihood each iteration, the paper's
    /// §4.3 alternative; its bound on I(Z; C) is logged as `PosteriorMutualInformation`).
    pub mi_posterior: String,
    /// What the MLP posterior reads of each step, its `c`: `com` (the CoM (x, y), the grid's `c`)
    /// or `com-heading` (the CoM and the robot's heading θ, as (x, y, cos θ, sin θ); §4.3's MLP
    /// is for a `c` a grid cannot cover). Only with `mi_posterior = mlp`.
    pub mi_posterior_input: String,
    /// Pre-training: 0 (one latent a path, the paper's) or N, a fresh latent drawn every N steps
    /// within a path (the released code's `switch_lat_every`, with its virtual reset: the MI
    /// bonus sees each stretch's CoM from where the robot was, and faced, when it began). Needs
    /// a latent. Range 0 to `max_path_length`.
    #[serde(alias = "switch_lat_every")]
    pub switch_latent_every: usize,
    /// 0, or N ≥ 1 for a transition policy's run (`snn4hrl transition --skills DIR`, beyond the
    /// paper; its Appendix D's "learning a transition policy"): a flat policy over the robot's
    /// observation and a one-hot of the next skill that drives the first N robot steps after a
    /// switch, trained on the pre-training task while the frozen skills switch every
    /// `transition_every` robot steps. A hierarchy over the run (`hier --skills` it) uses it
    /// after each switch, with the same N. Needs the pre-training task, a flat policy and no MI
    /// bonus.
    pub transition_steps: usize,
    /// With `transition_steps`, T: the robot steps from one switch to the next in the practice,
    /// the transition's among them (the hierarchy's switch time it is trained for). Range
    /// `transition_steps + 1` to `max_path_length`; 0 otherwise.
    pub transition_every: usize,
    /// With `transition_steps`, where the transition policy starts: `fresh` (a fresh Gaussian
    /// policy, its action the robot's) or `next-skill` (beyond the paper: its action is a
    /// correction added to the next skill's mean action, its output layer zero and its log-std
    /// the skills' at the start, so that it starts as an SNN's skills alone; over a Multi-policy
    /// set its σ starts at the members' mean log-std).
    pub transition_start: String,
    /// Control cost coefficient (0.005). Range [0, 1000].
    pub ctrl_cost_coef: f64,
    /// Run seed (any 64-bit unsigned integer).
    pub seed: u64,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        ExperimentConfig {
            robot: "swimmer".into(),
            task: "pretrain".into(),
            physics: "planar".into(),
            cell_size: None,
            activity_range: None,
            sensor_span: None,
            goal_reward: 1.0,
            coef_inner_rew: 0.0,
            switch_time: 0,
            switch_time_max: 0,
            termination: "fixed".into(),
            switch_cost: 0.0,
            manager_network: "mlp".into(),
            fine_tune: "none".into(),
            manager_gradient: "score".into(),
            gumbel_temperature: 1.0,
            observation: "ego".into(),
            integration: "bilinear".into(),
            num_skills: 6,
            hidden_sizes: vec![32, 32],
            batch_size: 50_000,
            max_path_length: 500,
            n_iterations: 500,
            discount: 0.99,
            gae_lambda: 1.0,
            max_kl: 0.01,
            max_kl_per: "step".into(),
            cg_iters: 10,
            cg_damping: 1e-5,
            backtrack_ratio: 0.8,
            max_backtracks: 15,
            mi_bonus_coef: 0.0,
            mesh_density: 10.0,
            mi_posterior: "grid".into(),
            mi_posterior_input: "com".into(),
            switch_latent_every: 0,
            transition_steps: 0,
            transition_every: 0,
            transition_start: "fresh".into(),
            ctrl_cost_coef: 0.005,
            seed: 1,
        }
    }
}

/// `x` for a message: plain, or in exponent form when very large or very small (`1e300`).
fn number(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e6).contains(&x.abs()) { format!("{x:e}") } else { format!("{x}") }
}

/// What a `params.json` without the `physics` key ran on.
fn physics_before_the_key() -> String {
    "mujoco".into()
}

/// The default physics of new runs of `robot`: planar for the Swimmer and Snake, MuJoCo for the
/// Ant (which the planar solver does not cover).
pub fn default_physics(robot: &str) -> String {
    if robot == "ant" { "mujoco".into() } else { "planar".into() }
}

/// The typed pieces a run is built from.
pub struct Resolved {
    /// Robot.
    pub robot: Robot,
    /// Task settings.
    pub task: TaskConfig,
    /// Policy shape.
    pub policy: PolicySpec,
    /// Trainer settings.
    pub trainer: TrainerConfig,
}

impl ExperimentConfig {
    /// Whether a transition run's action is a correction to the next skill's mean action
    /// (`transition_start = next-skill`), the one place its trainer and its users read it.
    pub fn transition_corrects_the_next_skill(&self) -> bool {
        self.transition_start == "next-skill"
    }

    /// Applies one `key=value` override. The value is read as JSON when it parses as JSON
    /// (`3`, `0.01`, `[64,64]`, `true`), otherwise as a string (`robot=snake`).
    pub fn set(&mut self, assignment: &str) -> Result<(), InputError> {
        let (key, value) = assignment
            .split_once('=')
            .ok_or_else(|| InputError::new(format!("--set `{assignment}`: expected key=value")))?;
        let key = key.trim();
        let mut json = serde_json::to_value(&*self).expect("config serialises");
        let map = json.as_object_mut().expect("config is an object");
        let canonical = match key {
            "latent_dim" => "num_skills",
            "step_size" => "max_kl",
            "snn_H_bonus" => "mi_bonus_coef",
            "switch_lat_every" => "switch_latent_every",
            k => k,
        };
        if !map.contains_key(canonical) {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            let keys: Vec<&str> = keys.iter().map(|s| s.as_str()).collect();
            return Err(InputError::new(format!("--set: unknown key `{key}` (known: {})", keys.join(", "))));
        }
        let parsed =
            serde_json::from_str(value.trim()).unwrap_or_else(|_| serde_json::Value::String(value.trim().to_string()));
        map.insert(canonical.to_string(), parsed);
        *self = serde_json::from_value(json).map_err(|e| InputError::new(format!("--set {key}={value}: {e}")))?;
        Ok(())
    }

    /// The `key=value` overrides that [`Self::set`] applies to `base` to give this configuration,
    /// in key order, `seed` left out (it has its own flag). Strings are written bare.
    pub fn overrides_from(&self, base: &ExperimentConfig) -> Vec<String> {
        let object = |c: &ExperimentConfig| match serde_json::to_value(c).expect("config serialises") {
            serde_json::Value::Object(map) => map,
            _ => unreachable!("config is an object"),
        };
        let (mine, theirs) = (object(self), object(base));
        let mut keys: Vec<&String> = mine.keys().filter(|k| k.as_str() != "seed" && mine[*k] != theirs[*k]).collect();
        keys.sort();
        keys.into_iter()
            .map(|k| match &mine[k] {
                serde_json::Value::String(s) => format!("{k}={s}"),
                v => format!("{k}={v}"),
            })
            .collect()
    }

    /// How long a hierarchy's skills run: the fixed `switch_time`, with `switch_time_max` a T
    /// drawn per decision in a path of `max_path_length` robot steps, or until a learned
    /// termination ends them.
    pub fn switch(&self) -> SwitchTime {
        match (self.termination.as_str(), self.switch_time_max) {
            ("learned", _) => SwitchTime::Learned,
            (_, 0) => SwitchTime::Fixed(self.switch_time),
            (_, max) => SwitchTime::Uniform { min: self.switch_time, max, path_length: self.max_path_length },
        }
    }

    /// Robot steps per manager step on average (T, or (T_min + T_max) / 2); 1 without a
    /// hierarchy, and with a learned termination, whose manager decides at every robot step.
    pub fn mean_switch_time(&self) -> f64 {
        match self.switch() {
            SwitchTime::Fixed(t) => t.max(1) as f64,
            SwitchTime::Uniform { min, max, .. } => (min + max) as f64 / 2.0,
            SwitchTime::Learned => 1.0,
        }
    }

    /// Rows of the TRPO update per robot step: 1 / T for a hierarchy over frozen skills (its
    /// manager's decisions), 1 for a policy that acts at every robot step (flat policies, SNNs,
    /// a learned termination, skills fine-tuned with their manager).
    pub fn update_rows_per_robot_step(&self) -> f64 {
        if self.fine_tune == "joint" { 1.0 } else { 1.0 / self.mean_switch_time() }
    }

    /// How a hierarchy's skills end, as a suffix for a reader (the plan's kinds of job): empty
    /// for the paper's fixed T (and without a hierarchy), `, T random` or `, learned
    /// termination`.
    pub fn switching_label(&self) -> &'static str {
        match self.switch() {
            SwitchTime::Fixed(_) => "",
            SwitchTime::Uniform { .. } => ", T random",
            SwitchTime::Learned => ", learned termination",
        }
    }

    /// Task observations a hierarchy's manager sees at a decision: `switch_time` for a GRU
    /// manager (those after each robot step of the last T), else 1 (the current one).
    pub fn manager_window(&self) -> usize {
        if self.manager_network == "gru" { self.switch_time.max(1) } else { 1 }
    }

    /// A hierarchy's manager network and whether its skills train, as a suffix for a reader (the
    /// plan's kinds of job): empty for the paper's MLP over frozen skills, `, GRU manager` or
    /// `, skills fine-tuned`.
    pub fn manager_label(&self) -> &'static str {
        match (self.manager_network.as_str(), self.fine_tune.as_str()) {
            ("gru", _) => ", GRU manager",
            (_, "joint") if self.manager_gradient == "straight_through" => ", skills fine-tuned, straight-through",
            (_, "joint") => ", skills fine-tuned",
            _ => "",
        }
    }

    /// How a fine-tuned manager's gradient is taken (`manager_gradient`, `gumbel_temperature`;
    /// after [`Self::resolve`] has checked them).
    pub fn manager_gradient(&self) -> ManagerGradient {
        match self.manager_gradient.as_str() {
            "straight_through" => ManagerGradient::StraightThrough { temperature: self.gumbel_temperature },
            _ => ManagerGradient::Score,
        }
    }

    /// The most manager steps a hierarchy's path takes: `⌈max_path_length / T⌉` decisions
    /// (with a random T, `⌈max_path_length / T_min⌉`, though the path is cut at
    /// `max_path_length` robot steps first), or `max_path_length` with a learned termination.
    pub fn manager_path_length(&self) -> usize {
        match self.switch() {
            SwitchTime::Fixed(t) => self.max_path_length.div_ceil(t.max(1)),
            SwitchTime::Uniform { min, .. } => self.max_path_length.div_ceil(min),
            SwitchTime::Learned => self.max_path_length,
        }
    }

    /// Checks every value and builds the typed pieces.
    pub fn resolve(&self) -> Result<Resolved, InputError> {
        let bad = |msg: String| Err(InputError::new(msg));
        let robot: Robot = self.robot.parse().map_err(|e: snn4hrl_envs::EnvError| InputError::new(e.to_string()))?;
        let observation: ObservationKind = self.observation.parse().map_err(InputError::new)?;
        let physics: Physics = self.physics.parse().map_err(InputError::new)?;
        if physics == Physics::Planar && robot == Robot::Ant {
            return bad("physics = planar covers the Swimmer and the Snake, not the Ant: set physics=mujoco".into());
        }
        let integration: LatentIntegration = self.integration.parse().map_err(InputError::new)?;
        if integration == LatentIntegration::None && self.num_skills != 0 {
            return bad(format!("integration `none` is a flat policy: num_skills must be 0, not {}", self.num_skills));
        }
        if integration != LatentIntegration::None && self.num_skills == 0 {
            return bad(format!("integration `{integration}` needs num_skills ≥ 1 (paper: 6)"));
        }
        if self.hidden_sizes.is_empty()
            || self.hidden_sizes.len() > MAX_LAYERS
            || self.hidden_sizes.iter().any(|&h| h == 0 || h > MAX_WIDTH)
        {
            return bad(format!(
                "hidden_sizes must be 1 to {MAX_LAYERS} widths in 1..={MAX_WIDTH}, got {:?}",
                self.hidden_sizes
            ));
        }
        if self.num_skills > MAX_SKILLS {
            return bad(format!("num_skills must be ≤ {MAX_SKILLS}, got {}", self.num_skills));
        }
        if self.batch_size == 0 || self.batch_size > MAX_STEPS {
            return bad(format!("batch_size must be in 1..={MAX_STEPS}, got {}", self.batch_size));
        }
        if self.max_path_length == 0 || self.max_path_length > MAX_STEPS {
            return bad(format!("max_path_length must be in 1..={MAX_STEPS}, got {}", self.max_path_length));
        }
        let unit = |name: &str, v: f64, lo_open: bool| -> Result<(), InputError> {
            let ok = v.is_finite() && if lo_open { v > 0.0 } else { v >= 0.0 } && v <= 1.0;
            if ok {
                Ok(())
            } else {
                Err(InputError::new(format!("{name} must be in {}0, 1], got {v}", if lo_open { "(" } else { "[" })))
            }
        };
        unit("discount", self.discount, false)?;
        unit("gae_lambda", self.gae_lambda, false)?;
        unit("backtrack_ratio", self.backtrack_ratio, true)?;
        // Every other number in a finite range, so that no single setting makes a return or a
        // loss infinite (the largest return is then bounded by path length × bounded rewards).
        let within = |name: &str, v: f64, lo: f64, lo_open: bool, hi: f64| -> Result<(), InputError> {
            let ok = v.is_finite() && if lo_open { v > lo } else { v >= lo } && v <= hi;
            if ok {
                Ok(())
            } else {
                let (lo, hi, v) = (number(lo), number(hi), number(v));
                Err(InputError::new(format!(
                    "{name} must be in {}{lo}, {hi}], got {v}",
                    if lo_open { "(" } else { "[" }
                )))
            }
        };
        within("max_kl", self.max_kl, 0.0, true, 1.0)?;
        within("cg_damping", self.cg_damping, 0.0, false, 1e6)?;
        within("mi_bonus_coef", self.mi_bonus_coef, 0.0, false, 1e3)?;
        within("mesh_density", self.mesh_density, 0.0, true, 1e3)?;
        within("ctrl_cost_coef", self.ctrl_cost_coef, 0.0, false, 1e3)?;
        within("goal_reward", self.goal_reward, -1e9, false, 1e9)?;
        within("coef_inner_rew", self.coef_inner_rew, 0.0, false, 1e3)?;
        let optional = |name: &str, v: Option<f64>, hi: f64| v.map_or(Ok(()), |x| within(name, x, 0.0, true, hi));
        optional("cell_size", self.cell_size, 100.0)?;
        optional("activity_range", self.activity_range, 1e3)?;
        optional("sensor_span", self.sensor_span, std::f64::consts::TAU)?;
        if !(1..=1000).contains(&self.cg_iters) || !(1..=1000).contains(&self.max_backtracks) {
            return bad(format!(
                "cg_iters and max_backtracks must be in 1..=1000, got {} and {}",
                self.cg_iters, self.max_backtracks
            ));
        }
        if !(1..=MAX_ITERATIONS).contains(&self.n_iterations) {
            return bad(format!("n_iterations must be in 1..={MAX_ITERATIONS}, got {}", self.n_iterations));
        }
        if self.switch_time > self.max_path_length {
            return bad(format!(
                "switch_time must be in 0..=max_path_length ({}), got {}",
                self.max_path_length, self.switch_time
            ));
        }
        if self.switch_time_max != 0
            && (self.switch_time == 0 || !(self.switch_time..=self.max_path_length).contains(&self.switch_time_max))
        {
            return bad(format!(
                "switch_time_max must be 0 or in switch_time..=max_path_length ({}..={}) with switch_time ≥ 1, got {}",
                self.switch_time, self.max_path_length, self.switch_time_max
            ));
        }
        match self.termination.as_str() {
            "fixed" if self.switch_cost != 0.0 => {
                return bad(format!(
                    "switch_cost is the cost of a learned termination's switch: set termination=learned, or switch_cost=0 (got {})",
                    number(self.switch_cost)
                ));
            }
            "fixed" => {}
            "learned" if self.switch_time < 2 || self.switch_time_max != 0 => {
                return bad(format!(
                    "termination = learned needs switch_time ≥ 2 (the fresh manager's mean skill duration) and switch_time_max = 0, got {} and {}",
                    self.switch_time, self.switch_time_max
                ));
            }
            "learned" => within("switch_cost", self.switch_cost, 0.0, false, 1e3)?,
            other => return bad(format!("termination must be `fixed` or `learned`, got `{other}`")),
        }
        match self.manager_network.as_str() {
            "mlp" => {}
            "gru" if self.switch_time == 0 || self.termination == "learned" => {
                return bad("manager_network = gru reads the last switch_time robot steps of a hierarchy with a fixed or random T (switch_time ≥ 1, termination = fixed)".into());
            }
            "gru" if self.hidden_sizes.len() != 1 => {
                return bad(format!(
                    "manager_network = gru takes one hidden width, the GRU's units (e.g. hidden_sizes=[32]), got {:?}",
                    self.hidden_sizes
                ));
            }
            "gru" => {}
            other => return bad(format!("manager_network must be `mlp` or `gru`, got `{other}`")),
        }
        match self.fine_tune.as_str() {
            "none" => {}
            "joint"
                if self.switch_time == 0
                    || self.switch_time_max != 0
                    || self.termination != "fixed"
                    || self.manager_network != "mlp" =>
            {
                return bad("fine_tune = joint trains the skills of a hierarchy with a fixed T (switch_time ≥ 1, switch_time_max = 0, termination = fixed) and the MLP manager".into());
            }
            "joint" => {}
            other => return bad(format!("fine_tune must be `none` or `joint`, got `{other}`")),
        }
        match self.manager_gradient.as_str() {
            "score" => {}
            "straight_through" if self.fine_tune != "joint" => {
                return bad("manager_gradient = straight_through takes the manager's gradient through the skills' actions: it needs fine_tune = joint".into());
            }
            "straight_through" => {}
            other => return bad(format!("manager_gradient must be `score` or `straight_through`, got `{other}`")),
        }
        if !(self.gumbel_temperature > 0.0 && self.gumbel_temperature <= 100.0) {
            return bad(format!("gumbel_temperature must be in (0, 100], got {}", number(self.gumbel_temperature)));
        }
        if self.gumbel_temperature != 1.0 && self.manager_gradient != "straight_through" {
            return bad(
                "gumbel_temperature is the straight-through manager's: set manager_gradient = straight_through too"
                    .into(),
            );
        }
        match self.max_kl_per.as_str() {
            "step" => {}
            "decision" if self.termination == "learned" => {}
            "decision" => {
                return bad("max_kl_per = decision is for a learned termination (termination=learned); a fixed or random T's manager step is its decision".into());
            }
            other => return bad(format!("max_kl_per must be `step` or `decision`, got `{other}`")),
        }
        let mi_posterior = match self.mi_posterior.as_str() {
            "grid" => MiPosterior::Grid,
            "mlp" if self.num_skills == 0 => {
                return bad("mi_posterior = mlp needs a latent (num_skills ≥ 1)".into());
            }
            "mlp" => MiPosterior::Mlp(MlpPosteriorConfig::default()),
            other => return bad(format!("mi_posterior must be `grid` or `mlp`, got `{other}`")),
        };
        let mi_posterior = match (self.mi_posterior_input.as_str(), mi_posterior) {
            ("com", posterior) => posterior,
            ("com-heading", MiPosterior::Mlp(c)) => {
                MiPosterior::Mlp(MlpPosteriorConfig { input: PosteriorInput::ComHeading, ..c })
            }
            ("com-heading", MiPosterior::Grid) => {
                return bad("mi_posterior_input = com-heading is the MLP posterior's input (mi_posterior = mlp)".into());
            }
            (other, _) => return bad(format!("mi_posterior_input must be `com` or `com-heading`, got `{other}`")),
        };
        if self.switch_latent_every > self.max_path_length {
            return bad(format!(
                "switch_latent_every must be in 0..=max_path_length ({}), got {}",
                self.max_path_length, self.switch_latent_every
            ));
        }
        if self.switch_latent_every > 0 && (self.num_skills == 0 || self.switch_time > 0) {
            return bad(
                "switch_latent_every > 0 needs a latent (num_skills ≥ 1) and no hierarchy (switch_time = 0)".into()
            );
        }
        if self.transition_steps == 0 && self.transition_every != 0 {
            return bad(format!(
                "transition_every = {} is a transition run's switch time: set transition_steps ≥ 1 too, or transition_every = 0",
                self.transition_every
            ));
        }
        match self.transition_start.as_str() {
            "fresh" => {}
            "next-skill" if self.transition_steps > 0 => {}
            "next-skill" => {
                return bad(
                    "transition_start = next-skill is a transition run's start: set transition_steps ≥ 1 too".into()
                );
            }
            other => return bad(format!("transition_start must be `fresh` or `next-skill`, got `{other}`")),
        }
        if self.transition_steps > 0 {
            if self.task != "pretrain" || self.num_skills != 0 || self.switch_time != 0 || self.mi_bonus_coef != 0.0 {
                return bad("transition_steps > 0 trains a transition policy: the pre-training task (task = pretrain), a flat policy (integration none, num_skills 0), no hierarchy (switch_time 0) and no MI bonus".into());
            }
            if !(self.transition_steps + 1..=self.max_path_length).contains(&self.transition_every) {
                return bad(format!(
                    "transition_every must be in transition_steps + 1..=max_path_length ({}..={}), got {}",
                    self.transition_steps + 1,
                    self.max_path_length,
                    self.transition_every
                ));
            }
        }
        if self.mi_bonus_coef > 0.0 && self.num_skills == 0 {
            return bad("mi_bonus_coef > 0 needs a latent (num_skills ≥ 1)".into());
        }
        let task = match self.task.as_str() {
            "pretrain" => {
                let mut c = PretrainConfig::new(robot);
                c.observation = observation;
                c.ctrl_cost_coef = self.ctrl_cost_coef;
                c.physics = physics;
                TaskConfig::Pretrain(c)
            }
            "gather" => {
                let mut c = GatherConfig::paper(robot);
                if let Some(r) = self.activity_range {
                    c.activity_range = r;
                    c.sensor_range = r;
                }
                if let Some(span) = self.sensor_span {
                    c.sensor_span = span;
                }
                c.coef_inner_rew = self.coef_inner_rew;
                c.ctrl_cost_coef = self.ctrl_cost_coef;
                c.physics = physics;
                TaskConfig::Gather(c)
            }
            name => {
                let maze: MazeId = name.parse().map_err(|_| {
                    InputError::new(format!(
                        "unknown task `{name}` (known: pretrain, maze0, maze1, maze2, maze3, gather)"
                    ))
                })?;
                let mut c = MazeConfig::paper(robot, maze);
                if let Some(s) = self.cell_size {
                    c.cell_size = s;
                }
                c.goal_reward = self.goal_reward;
                c.coef_inner_rew = self.coef_inner_rew;
                c.ctrl_cost_coef = self.ctrl_cost_coef;
                c.physics = physics;
                TaskConfig::Maze(c)
            }
        };
        if self.task != "pretrain" && observation != ObservationKind::Ego {
            return bad("downstream tasks observe `[ego obs, sensors]`; observation must be `ego`".into());
        }
        let policy = PolicySpec {
            obs_dim: task.obs_dim(),
            action_dim: robot.nu(),
            hidden: self.hidden_sizes.clone(),
            latent_dim: self.num_skills,
            integration,
        };
        let trainer = TrainerConfig {
            seed: self.seed,
            batch_size: self.batch_size,
            max_path_length: self.max_path_length,
            batch_count: BatchCount::Steps,
            discount: self.discount,
            gae_lambda: self.gae_lambda,
            trpo: TrpoConfig {
                max_kl: self.max_kl,
                cg_iters: self.cg_iters,
                cg_damping: self.cg_damping,
                cg_residual_tol: 1e-10,
                backtrack_ratio: self.backtrack_ratio,
                max_backtracks: self.max_backtracks,
            },
            mi_bonus_coef: self.mi_bonus_coef,
            mesh_density: self.mesh_density,
            mi_posterior,
            switch_latent_every: self.switch_latent_every,
            switch_cost: None,
        };
        Ok(Resolved { robot, task, policy, trainer })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_parses_json_and_strings_and_aliases() {
        let mut c = ExperimentConfig::default();
        c.set("batch_size=1000").unwrap();
        c.set("robot=snake").unwrap();
        c.set("hidden_sizes=[64,64]").unwrap();
        c.set("snn_H_bonus=0.05").unwrap();
        assert_eq!((c.batch_size, c.robot.as_str(), c.mi_bonus_coef), (1000, "snake", 0.05));
        assert_eq!(c.hidden_sizes, vec![64, 64]);
    }

    #[test]
    fn overrides_from_a_base_rebuild_the_configuration() {
        let base = ExperimentConfig::default();
        assert!(base.overrides_from(&base).is_empty());
        let mut run = base.clone();
        for o in ["mi_bonus_coef=0.1", "robot=snake", "hidden_sizes=[64,64]", "cell_size=3", "seed=70"] {
            run.set(o).unwrap();
        }
        let overrides = run.overrides_from(&base);
        assert_eq!(overrides, ["cell_size=3.0", "hidden_sizes=[64,64]", "mi_bonus_coef=0.1", "robot=snake"]);
        let mut rebuilt = base.clone();
        for o in &overrides {
            rebuilt.set(o).unwrap();
        }
        rebuilt.seed = run.seed;
        assert_eq!(rebuilt, run);
        // Back to the default: a value removed is written as null.
        assert_eq!(base.overrides_from(&rebuilt)[0], "cell_size=null");
    }

    #[test]
    fn set_rejects_unknown_keys_and_wrong_types() {
        let mut c = ExperimentConfig::default();
        let e = c.set("batch=3").unwrap_err().to_string();
        assert!(e.contains("unknown key `batch`"), "{e}");
        let e = c.set("batch_size=many").unwrap_err().to_string();
        assert!(e.contains("batch_size"), "{e}");
        assert!(c.set("no_equals_sign").is_err());
        assert_eq!(c, ExperimentConfig::default(), "a failed --set changes nothing");
    }

    #[test]
    fn resolve_rejects_out_of_range_values() {
        for (k, v) in [
            ("batch_size", "0"),
            ("num_skills", "0"),
            ("max_kl", "0"),
            ("mesh_density", "-1"),
            ("max_path_length", "0"),
            ("discount", "1.5"),
            ("robot", "\"octopus\""),
            ("integration", "\"sideways\""),
        ] {
            let mut c = ExperimentConfig::default();
            c.set(&format!("{k}={v}")).unwrap();
            assert!(c.resolve().is_err(), "{k}={v} must be rejected");
        }
        assert!(ExperimentConfig::default().resolve().is_ok());
    }

    #[test]
    fn a_learned_termination_needs_a_hierarchy_and_a_fixed_start_and_its_cost_needs_it() {
        let maze = |sets: &[&str]| {
            let mut c = ExperimentConfig { task: "maze0".into(), max_path_length: 1000, ..ExperimentConfig::default() };
            for s in ["switch_time=50"].iter().chain(sets) {
                c.set(s).unwrap();
            }
            c
        };
        let learned = maze(&["termination=learned", "switch_cost=0.01"]);
        assert!(learned.resolve().is_ok());
        assert!(maze(&["termination=learned", "max_kl_per=decision"]).resolve().is_ok());
        assert_eq!(
            (learned.switch(), learned.mean_switch_time(), learned.manager_path_length()),
            (SwitchTime::Learned, 1.0, 1000)
        );
        let fixed = maze(&[]);
        assert_eq!((fixed.switch(), fixed.manager_path_length()), (SwitchTime::Fixed(50), 20));
        for (sets, message) in [
            (&["termination=sometimes"][..], "termination must be `fixed` or `learned`, got `sometimes`"),
            (&["switch_cost=0.01"][..], "switch_cost is the cost of a learned termination's switch"),
            (&["termination=learned", "switch_time=1"][..], "termination = learned needs switch_time ≥ 2"),
            (&["termination=learned", "switch_time=0"][..], "termination = learned needs switch_time ≥ 2"),
            (&["termination=learned", "switch_time_max=80"][..], "and switch_time_max = 0, got 50 and 80"),
            (&["termination=learned", "switch_cost=-1"][..], "switch_cost must be in [0, 1000], got -1"),
            (&["max_kl_per=decision"][..], "max_kl_per = decision is for a learned termination"),
            (&["termination=learned", "max_kl_per=path"][..], "max_kl_per must be `step` or `decision`, got `path`"),
        ] {
            let e = maze(sets).resolve().err().unwrap_or_else(|| panic!("{sets:?} must be refused")).to_string();
            assert!(e.contains(message), "{sets:?}: {e}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 400, ..Default::default() })]

        #[test]
        fn random_params_bytes_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300)) {
            let _ = RunParams::parse(&bytes, std::path::Path::new("p"));
        }

        #[test]
        fn mutated_params_never_panic(pos in 0usize..4000, byte in proptest::prelude::any::<u8>(), cut in 0usize..4000) {
            let valid = RunParams { preset: "x".into(), snn4hrl_version: "0".into(), config: ExperimentConfig::default(), skills: None };
            let mut bytes = serde_json::to_vec_pretty(&valid).unwrap();
            let p = pos % bytes.len();
            bytes[p] = byte;
            bytes.truncate(cut.max(p + 1).min(bytes.len()));
            let _ = RunParams::parse(&bytes, std::path::Path::new("p"));
        }

        #[test]
        fn any_set_string_never_panics(s in "\\PC{0,40}") {
            let mut c = ExperimentConfig::default();
            if c.set(&s).is_ok() {
                let _ = c.resolve();
            }
        }
    }

    #[test]
    fn params_written_before_a_key_existed_still_load() {
        // A params.json of the first release had no `task` (or any downstream key).
        let old = r#"{"preset":"swimmer-trpo","snn4hrl_version":"0.1.0","config":{"robot":"swimmer","integration":"none","num_skills":0,"seed":3}}"#;
        let p = RunParams::parse(old.as_bytes(), std::path::Path::new("p")).unwrap();
        assert_eq!((p.config.task.as_str(), p.config.seed, p.config.switch_time), ("pretrain", 3, 0));
        // … nor `physics`: such a run was stepped by MuJoCo and resumes on it.
        assert_eq!(p.config.physics, "mujoco");
        assert_eq!(p.config.resolve().unwrap().task, {
            let mut c = PretrainConfig::new(Robot::Swimmer);
            c.physics = Physics::MuJoCo;
            TaskConfig::Pretrain(c)
        });
    }

    #[test]
    fn new_runs_of_the_swimmer_and_snake_default_to_the_planar_solver_and_the_ant_to_mujoco() {
        for (preset, physics) in [
            ("swimmer-snn-bilinear-mi", "planar"),
            ("snake-trpo-code", "planar"),
            ("swimmer-maze0-hier", "planar"),
            ("ant-snn-bilinear", "mujoco"),
            ("ant-gather-hier", "mujoco"),
        ] {
            let c = crate::presets::find(preset).unwrap().config;
            assert_eq!(c.physics, physics, "{preset}");
            c.resolve().unwrap();
        }
        let mut c = ExperimentConfig::default();
        c.set("physics=mujoco").unwrap();
        assert_eq!(c.resolve().unwrap().task.robot(), Robot::Swimmer);
        c.set("robot=ant").unwrap();
        c.set("physics=planar").unwrap();
        let e = c.resolve().err().unwrap().to_string();
        assert!(e.contains("not the Ant") && e.contains("physics=mujoco"), "{e}");
        c.set("physics=bullet").unwrap();
        let e = c.resolve().err().unwrap().to_string();
        assert!(e.contains("unknown physics `bullet` (known: planar, mujoco)"), "{e}");
    }

    #[test]
    fn unknown_fields_in_json_are_rejected() {
        let e = serde_json::from_str::<ExperimentConfig>(r#"{"robot":"swimmer","bogus":1}"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `bogus`"), "{e}");
    }
}

/// What `params.json` holds: the preset a run started from and the resolved configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunParams {
    /// Preset name.
    pub preset: String,
    /// Version of snn4hrl that wrote the run.
    pub snn4hrl_version: String,
    /// The configuration after `--seed` and `--set`.
    pub config: ExperimentConfig,
    /// For a hierarchy: the skill directory (an SNN run or a Multi-policy skill set).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skills: Option<String>,
}

impl RunParams {
    /// Reads `DIR/params.json` and checks that its configuration resolves.
    pub fn load(dir: &std::path::Path) -> Result<Self, InputError> {
        let path = dir.join("params.json");
        let bytes = std::fs::read(&path).map_err(|e| {
            InputError::new(format!("{} is not a run directory: cannot read {}: {e}", dir.display(), path.display()))
        })?;
        Self::parse(&bytes, &path)
    }

    /// Parses the bytes of a `params.json` (`path` only names it in messages).
    pub fn parse(bytes: &[u8], path: &std::path::Path) -> Result<Self, InputError> {
        let params: RunParams = serde_json::from_slice(bytes)
            .map_err(|e| InputError::new(format!("{} is malformed: {e}", path.display())))?;
        params.config.resolve().map_err(|e| InputError::new(format!("{}: {e}", path.display())))?;
        Ok(params)
    }
}
