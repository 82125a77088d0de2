//! The paper's visitation plot (Figures 2–3) of a trained policy, and a table per latent.
//!
//! Rollouts start at the origin (the usual reset noise), rollout `r` runs latent `r mod K`, and
//! actions are sampled from the policy. The table gives, per latent, the mean final CoM
//! displacement (distance of the mean final position and its direction, and the mean distance),
//! the mean true return, and two estimates of I(Z; C) over all rollouts (max ln K): the grid's
//! and the bound of an MLP posterior fitted to them (paper §4.3's two ways).

use std::fmt;
use std::path::{Path, PathBuf};

use anyhow::Result;
use snn4hrl_algo::mi_bonus::VisitationGrid;
use snn4hrl_algo::mlp_posterior;
use snn4hrl_algo::sampler::{BatchCount, GaussianActor, LatentChoice, SampleRequest, Sampler};
use snn4hrl_envs::{MazeLayout, TaskConfig};
use snn4hrl_nn::GaussianPolicy;

use crate::checkpoint::{Checkpoint, Shape};
use crate::config::RunParams;
use crate::error::InputError;
use crate::lock::DirLock;
use crate::plot::{self, Arena, ColouredPath};
use crate::{setup, skills};

/// Per-latent summary.
pub struct LatentRow {
    /// Latent index.
    pub latent: usize,
    /// Rollouts of this latent.
    pub rollouts: usize,
    /// Mean final CoM (x, y).
    pub mean_final: [f64; 2],
    /// Mean distance of the final CoM from the start.
    pub mean_distance: f64,
    /// Mean length of the CoM's path, read every [`PATH_STRIDE`] steps (so the strokes' wiggle
    /// is not counted): what tells a skill that turns in place from one that stays still.
    pub mean_path_length: f64,
    /// Mean true return.
    pub mean_return: f64,
}

/// Steps between the CoM readings of [`LatentRow::mean_path_length`].
pub const PATH_STRIDE: usize = 25;

/// What `visit` found.
pub struct VisitReport {
    /// One row per latent (one row for flat policies).
    pub rows: Vec<LatentRow>,
    /// Grid estimate of I(Z; C), nats.
    pub mutual_information: f64,
    /// The bound `H(Z) + mean log q(z | c)` on I(Z; C) of an MLP posterior fitted to the
    /// rollouts' CoM, nats (`None` with one latent).
    pub posterior_information: Option<f64>,
    /// Number of latents K.
    pub num_skills: usize,
    /// Mesh density of the grid.
    pub mesh_density: f64,
}

/// The table, one line per latent, then the I(Z; C) estimate when there are several latents.
impl fmt::Display for VisitReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "latent  rollouts  final CoM (mean)       distance  direction  mean |final|  true return  CoM path"
        )?;
        for r in &self.rows {
            let d = (r.mean_final[0].powi(2) + r.mean_final[1].powi(2)).sqrt();
            let dir = r.mean_final[1].atan2(r.mean_final[0]).to_degrees();
            writeln!(
                f,
                "{:>6}  {:>8}  ({:>8.3}, {:>8.3})  {:>8.3}  {:>8.1}°  {:>12.3}  {:>11.3}  {:>8.3}",
                r.latent,
                r.rollouts,
                r.mean_final[0],
                r.mean_final[1],
                d,
                dir,
                r.mean_distance,
                r.mean_return,
                r.mean_path_length
            )?;
        }
        if self.num_skills > 1 {
            writeln!(
                f,
                "I(Z; C) grid estimate (mesh {}): {:.3} nats (max ln {} = {:.3})",
                self.mesh_density,
                self.mutual_information,
                self.num_skills,
                (self.num_skills as f64).ln()
            )?;
        }
        if let Some(mlp) = self.posterior_information {
            writeln!(
                f,
                "I(Z; C) bound of an MLP posterior fitted to these rollouts (2×32, {} L-BFGS steps): {mlp:.3} nats",
                mlp_posterior::FRESH_FIT_STEPS
            )?;
        }
        Ok(())
    }
}

/// What `dir` is, as the lock's message names it: a run directory or a skill set; `None` for
/// anything else (which [`analyse`] refuses, and which gets no lock file).
fn directory_kind(dir: &Path) -> Option<&'static str> {
    if dir.join("skillset.json").is_file() {
        Some("skill-set directory")
    } else if dir.join("params.json").is_file() {
        Some("run directory")
    } else {
        None
    }
}

/// The lock of the run or skill set in `dir` while a file of a reader (`visit`'s plot, a
/// video) goes to `out` inside it, as every writer of such a directory holds it; none when
/// `out` goes elsewhere or `dir` is neither.
pub fn lock_for_output(dir: &Path, out: &Path) -> Result<Option<DirLock>, InputError> {
    match directory_kind(dir) {
        Some(what) if writes_into(out, dir) => DirLock::take(dir, what).map(Some),
        _ => Ok(None),
    }
}

/// Whether the file `out` goes into the directory `dir` itself.
fn writes_into(out: &Path, dir: &Path) -> bool {
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    match (std::fs::canonicalize(parent), std::fs::canonicalize(dir)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// What a task's plot shows under the paths: a maze's walls and goal; nothing elsewhere.
pub fn task_arena(task: &TaskConfig) -> Arena {
    match task {
        TaskConfig::Maze(c) => {
            let layout = MazeLayout::new(c.maze, c.cell_size);
            Arena { walls: layout.walls(), goal: Some(layout.goal()) }
        }
        _ => Arena::default(),
    }
}

/// Rollouts of one trained policy: its parameters, the batch and the checkpoint's iteration.
struct Sampled {
    params: RunParams,
    task: TaskConfig,
    batch: snn4hrl_core::Batch,
    iterations_done: u64,
}

/// Samples `rollouts` paths of `steps` steps from the policy of `run_dir`, rollout `r` with latent
/// `r mod K`, on streams training never uses (iteration u64::MAX − 1).
fn sample(run_dir: &Path, rollouts: usize, steps: usize, threads: usize) -> Result<Sampled> {
    let params = RunParams::load(run_dir)?;
    crate::skills::not_a_transition_run(run_dir, &params)?;
    let resolved = params.config.resolve()?;
    let policy = GaussianPolicy::new(resolved.policy.clone());
    let ck = Checkpoint::load(
        &run_dir.join("checkpoint.json"),
        &params.config.robot,
        &Shape::from(policy.spec()),
        policy.param_count(),
    )?;
    let mut sampler = Sampler::with_workers(setup::workers(resolved.task, threads)?);
    let actor = GaussianActor { policy: &policy, params: &ck.params, latents: LatentChoice::RoundRobin };
    let req = SampleRequest {
        seed: params.config.seed,
        iteration: u64::MAX - 1,
        batch_size: rollouts * steps,
        max_path_length: steps,
        count: BatchCount::Steps,
    };
    let batch = sampler.sample(&actor, req);
    Ok(Sampled { params, task: resolved.task, batch, iterations_done: ck.iterations_done })
}

/// Per-skill rows of a batch whose step `t` belongs to skill `skill[t]`.
fn rows(batch: &snn4hrl_core::Batch, skill: &[usize], k: usize) -> Vec<LatentRow> {
    (0..k.max(1))
        .map(|z| {
            let mine: Vec<_> = batch.paths.iter().filter(|p| skill[p.start] == z).collect();
            let n = mine.len().max(1) as f64;
            let mut mean_final = [0.0; 2];
            let (mut dist, mut length, mut ret) = (0.0, 0.0, 0.0);
            for p in &mine {
                let c = batch.com[p.end - 1];
                mean_final[0] += c[0] / n;
                mean_final[1] += c[1] / n;
                dist += (c[0] * c[0] + c[1] * c[1]).sqrt() / n;
                length += path_length(&batch.com[p.start..p.end]) / n;
                ret += batch.rewards[p.start..p.end].iter().sum::<f64>() / n;
            }
            LatentRow {
                latent: z,
                rollouts: mine.len(),
                mean_final,
                mean_distance: dist,
                mean_path_length: length,
                mean_return: ret,
            }
        })
        .collect()
}

/// Length of the polyline through every [`PATH_STRIDE`]-th point of `com` and its last.
fn path_length(com: &[[f64; 2]]) -> f64 {
    let Some(last) = com.last() else { return 0.0 };
    let mut points: Vec<&[f64; 2]> = com.iter().step_by(PATH_STRIDE).collect();
    if com.len() % PATH_STRIDE != 1 {
        points.push(last);
    }
    points.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum()
}

/// Rolls out the policy of `run_dir` — or, for a Multi-policy skill set, `rollouts / K` rollouts
/// of each member, coloured by member — draws `out_png` and returns the table.
pub fn analyse(run_dir: &Path, rollouts: usize, steps: usize, threads: usize, out_png: &Path) -> Result<VisitReport> {
    if let Some(members) = skills::members(run_dir)? {
        return analyse_set(run_dir, &members, rollouts, steps, threads, out_png);
    }
    let Sampled { params, task, batch, iterations_done } = sample(run_dir, rollouts, steps, threads)?;
    let k = params.config.num_skills;
    let report = report_of(&batch, &params);
    let paths: Vec<ColouredPath> = batch
        .paths
        .iter()
        .map(|p| ColouredPath { latent: batch.latents[p.start], points: batch.com[p.start..p.end].to_vec() })
        .collect();
    let bonus = if k > 0 {
        format!(" (α_H = {}, seed {})", params.config.mi_bonus_coef, params.config.seed)
    } else {
        format!(" (seed {})", params.config.seed)
    };
    let title = format!(
        "{}{bonus} — {} rollouts × {} steps, after {} iterations",
        params.preset, rollouts, steps, iterations_done
    );
    plot::visitation_png(out_png, &title, &paths, k, &task_arena(&task), "latent")?;
    Ok(report)
}

/// [`analyse`]'s table of one trained policy (not a skill set) without its plot.
pub fn table(run_dir: &Path, rollouts: usize, steps: usize, threads: usize) -> Result<VisitReport> {
    let Sampled { params, batch, .. } = sample(run_dir, rollouts, steps, threads)?;
    Ok(report_of(&batch, &params))
}

/// The table of a policy's rollouts `batch`.
fn report_of(batch: &snn4hrl_core::Batch, params: &RunParams) -> VisitReport {
    let k = params.config.num_skills;
    let grid = VisitationGrid::new(&batch.com, &batch.latents, k.max(1), params.config.mesh_density);
    VisitReport {
        rows: rows(batch, &batch.latents, k),
        mutual_information: grid.mutual_information(),
        posterior_information: posterior_information(&batch.com, &batch.latents, k),
        num_skills: k,
        mesh_density: params.config.mesh_density,
    }
}

/// The MLP posterior's bound on I(Z; C) over the CoM `com` of latents `latents` (of `k`), for
/// several latents.
fn posterior_information(com: &[[f64; 2]], latents: &[usize], k: usize) -> Option<f64> {
    let features: Vec<f64> = com.iter().flatten().copied().collect();
    (k > 1 && !latents.is_empty()).then(|| mlp_posterior::fitted_information(2, k, &features, latents))
}

/// [`analyse`] for a Multi-policy skill set: the members' rollouts superposed, member `i` as
/// skill `i` (the paper's Figure of six independently trained policies).
fn analyse_set(
    dir: &Path,
    members: &[PathBuf],
    rollouts: usize,
    steps: usize,
    threads: usize,
    out_png: &Path,
) -> Result<VisitReport> {
    let k = members.len();
    let each = rollouts.div_ceil(k.max(1));
    let mut all = snn4hrl_core::Batch::new(0, 0);
    let mut skill = Vec::new();
    let mut mesh = 10.0;
    for (i, member) in members.iter().enumerate() {
        let s = sample(member, each, steps, threads)?;
        mesh = s.params.config.mesh_density;
        skill.extend(std::iter::repeat_n(i, s.batch.len()));
        let mut b = s.batch;
        // Only the CoM, rewards and path ranges are used; drop the rest before merging.
        (b.obs, b.actions, b.obs_dim, b.action_dim) = (Vec::new(), Vec::new(), 0, 0);
        all.append(&b);
    }
    let paths: Vec<ColouredPath> = all
        .paths
        .iter()
        .map(|p| ColouredPath { latent: skill[p.start], points: all.com[p.start..p.end].to_vec() })
        .collect();
    let grid = VisitationGrid::new(&all.com, &skill, k.max(1), mesh);
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let title = format!("{name}: {k} independent policies, {each} rollouts × {steps} steps each");
    plot::visitation_png(out_png, &title, &paths, k, &Arena::default(), "policy")?;
    Ok(VisitReport {
        rows: rows(&all, &skill, k),
        mutual_information: grid.mutual_information(),
        posterior_information: posterior_information(&all.com, &skill, k),
        num_skills: k,
        mesh_density: mesh,
    })
}

#[cfg(test)]
mod tests {
    use snn4hrl_envs::{MazeConfig, MazeId, PretrainConfig, Rect, Robot};

    use super::*;

    #[test]
    fn a_maze_plot_shows_its_walls_and_goal_and_pretraining_shows_nothing() {
        let arena = task_arena(&TaskConfig::Maze(MazeConfig::paper(Robot::Swimmer, MazeId::Maze0)));
        assert_eq!(arena.walls.len(), 18);
        assert_eq!(arena.goal, Some(Rect { x0: -1.0, x1: 1.0, y0: 3.0, y1: 5.0 }));
        let arena = task_arena(&TaskConfig::Pretrain(PretrainConfig::new(Robot::Swimmer)));
        assert!(arena.walls.is_empty() && arena.goal.is_none());
    }
}
