//! A batch of sampled paths, stored as a struct of arrays.
//!
//! Step `t` of the batch has observation `obs[t*obs_dim..(t+1)*obs_dim]`, action
//! `actions[t*action_dim..]`, reward `rewards[t]`, centre of mass `com[t]` and the latent
//! `latents[t]` of its path (0 for policies without a latent). Paths are contiguous; `paths`
//! gives their ranges in order.

/// The range of one path inside a [`Batch`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathSlice {
    /// Index of the first step.
    pub start: usize,
    /// One past the last step.
    pub end: usize,
    /// The episode ended by itself (not cut at the maximum path length).
    pub terminated: bool,
    /// Objects caught during the path (see [`crate::Env::caught`]).
    pub caught: [usize; 2],
}

impl PathSlice {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.end - self.start
    }
    /// True for an empty path.
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// Sampled experience of one iteration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub action_dim: usize,
    /// Observations, row-major `steps × obs_dim`.
    pub obs: Vec<f64>,
    /// Actions as sampled (unclipped), row-major `steps × action_dim`.
    pub actions: Vec<f64>,
    /// Task rewards.
    pub rewards: Vec<f64>,
    /// Robot centre of mass after each step.
    pub com: Vec<[f64; 2]>,
    /// Robot heading after each step (radians, counter-clockwise from +x); with a latent that
    /// switches within a path, as the CoM, from the heading where its stretch began.
    pub heading: Vec<f64>,
    /// Latent (skill) index of the step's path.
    pub latents: Vec<usize>,
    /// Time index of each step within its path.
    pub time: Vec<usize>,
    /// The paths, in order.
    pub paths: Vec<PathSlice>,
    /// Robot steps behind the batch's steps (equal to `len()` unless the env is a hierarchy).
    pub low_level_steps: usize,
}

impl Batch {
    /// An empty batch for the given dimensions.
    pub fn new(obs_dim: usize, action_dim: usize) -> Self {
        Batch { obs_dim, action_dim, ..Default::default() }
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// True when the batch has no steps.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Appends all paths of `other` (same dimensions) after the paths of `self`.
    pub fn append(&mut self, other: &Batch) {
        debug_assert_eq!(self.obs_dim, other.obs_dim);
        debug_assert_eq!(self.action_dim, other.action_dim);
        let offset = self.len();
        self.low_level_steps += other.low_level_steps;
        self.obs.extend_from_slice(&other.obs);
        self.actions.extend_from_slice(&other.actions);
        self.rewards.extend_from_slice(&other.rewards);
        self.com.extend_from_slice(&other.com);
        self.heading.extend_from_slice(&other.heading);
        self.latents.extend_from_slice(&other.latents);
        self.time.extend_from_slice(&other.time);
        self.paths.extend(other.paths.iter().map(|p| PathSlice {
            start: p.start + offset,
            end: p.end + offset,
            terminated: p.terminated,
            caught: p.caught,
        }));
    }

    /// Observation of step `t`.
    pub fn obs_row(&self, t: usize) -> &[f64] {
        &self.obs[t * self.obs_dim..(t + 1) * self.obs_dim]
    }

    /// Action of step `t`.
    pub fn action_row(&self, t: usize) -> &[f64] {
        &self.actions[t * self.action_dim..(t + 1) * self.action_dim]
    }
}
