//! `n` environments of one task stepped together on native threads: the Python package's vector
//! environment, with Gymnasium's next-step autoreset.
//!
//! Environment `i` is a [`Task`] of its own; a step hands contiguous groups of environments to
//! `threads` scoped threads, each writing its rows of the outputs, so every number is the same
//! whatever the thread count. When an episode ends (the task's end, or the path-length cut), the
//! next step resets that environment instead of stepping it: its action is ignored, its row gets
//! the reset's observation, reward 0 and neither flag (Gymnasium's `AutoresetMode.NEXT_STEP`).
//! A reset without a seed goes on with the environment's stream of start states.

use super::Task;

/// The outputs of one [`TaskBatch::step`], one row per environment.
#[derive(Clone, Debug, Default)]
pub struct BatchStep {
    /// `n × obs_dim` observations.
    pub obs: Vec<f64>,
    /// Rewards.
    pub reward: Vec<f64>,
    /// The task's own end.
    pub terminated: Vec<bool>,
    /// The path-length cut (never together with `terminated`).
    pub truncated: Vec<bool>,
    /// `n × 2` centres of mass.
    pub com: Vec<f64>,
    /// `n × 2` apples and bombs caught so far in the episode (Gather; 0 elsewhere).
    pub caught: Vec<usize>,
}

/// Per environment: the task, its path's length so far, and whether its episode has ended.
struct Slot {
    task: Task,
    steps: usize,
    ended: bool,
}

/// `n` environments of one task, stepped on `threads` threads.
pub struct TaskBatch {
    slots: Vec<Slot>,
    threads: usize,
}

/// One row's outputs, borrowed from a [`BatchStep`].
struct Row<'a> {
    obs: &'a mut [f64],
    reward: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
    com: &'a mut [f64],
    caught: &'a mut [usize],
}

impl TaskBatch {
    /// `n ≥ 1` environments of `preset` after `overrides` (as [`Task::new`]), sharing one compiled
    /// model; `threads` ≥ 1 (more than `n` are not used).
    pub fn new(preset: &str, overrides: &[String], n: usize, threads: usize) -> Result<TaskBatch, String> {
        if n == 0 {
            return Err("a vector environment needs at least one environment".into());
        }
        if threads == 0 {
            return Err("threads must be at least 1".into());
        }
        let tasks = Task::several(preset, overrides, None, n)?;
        let slots = tasks.into_iter().map(|task| Slot { task, steps: 0, ended: false }).collect();
        Ok(TaskBatch { slots, threads: threads.min(n) })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Always false: a batch has at least one environment.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The first environment (the spaces and settings all share).
    pub fn first(&self) -> &Task {
        &self.slots[0].task
    }

    /// Resets every environment into `obs` (`n × obs_dim`) and its centre of mass into `com`
    /// (`n × 2`); with `seeds` (one per environment) each starts a fresh stream.
    pub fn reset(&mut self, seeds: Option<&[u64]>, obs: &mut [f64], com: &mut [f64]) {
        let d = self.first().obs_dim();
        let rows = obs.chunks_exact_mut(d).zip(com.chunks_exact_mut(2));
        for (i, (slot, (row, c))) in self.slots.iter_mut().zip(rows).enumerate() {
            slot.task.reset(seeds.map(|s| s[i]), row);
            c.copy_from_slice(&slot.task.com());
            (slot.steps, slot.ended) = (0, false);
        }
    }

    /// Steps every environment with its row of `actions` (`n × action_dim`), or resets the ones
    /// whose episode ended at the last step; the outputs go into `out`.
    pub fn step(&mut self, actions: &[f64], out: &mut BatchStep) {
        let (n, d, a) = (self.len(), self.first().obs_dim(), self.first().action_dim());
        out.obs.resize(n * d, 0.0);
        out.reward.resize(n, 0.0);
        out.terminated.resize(n, false);
        out.truncated.resize(n, false);
        out.com.resize(2 * n, 0.0);
        out.caught.resize(2 * n, 0);
        let rows: Vec<Row<'_>> = out
            .obs
            .chunks_exact_mut(d)
            .zip(&mut out.reward)
            .zip(&mut out.terminated)
            .zip(&mut out.truncated)
            .zip(out.com.chunks_exact_mut(2))
            .zip(out.caught.chunks_exact_mut(2))
            .map(|(((((obs, reward), terminated), truncated), com), caught)| Row {
                obs,
                reward,
                terminated,
                truncated,
                com,
                caught,
            })
            .collect();
        let per = n.div_ceil(self.threads);
        let mut work: Vec<(&mut [Slot], Vec<Row<'_>>, &[f64])> = Vec::new();
        let mut rows = rows.into_iter();
        for (g, group) in self.slots.chunks_mut(per).enumerate() {
            let k = group.len();
            work.push((group, rows.by_ref().take(k).collect(), &actions[g * per * a..(g * per + k) * a]));
        }
        let run = move |(group, rows, actions): (&mut [Slot], Vec<Row<'_>>, &[f64])| {
            for ((slot, row), action) in group.iter_mut().zip(rows).zip(actions.chunks_exact(a)) {
                step_one(slot, action, row);
            }
        };
        // The first group runs on the calling thread (with one thread, nothing is spawned).
        let mut work = work.into_iter();
        let first = work.next();
        std::thread::scope(|s| {
            for w in work {
                s.spawn(move || run(w));
            }
            if let Some(w) = first {
                run(w);
            }
        });
    }
}

fn step_one(slot: &mut Slot, action: &[f64], row: Row<'_>) {
    if slot.ended {
        slot.task.reset(None, row.obs);
        (slot.steps, slot.ended) = (0, false);
        (*row.reward, *row.terminated, *row.truncated) = (0.0, false, false);
        row.com.copy_from_slice(&slot.task.com());
        row.caught.copy_from_slice(&[0, 0]);
        return;
    }
    let s = slot.task.step(action, row.obs);
    slot.steps += 1;
    let truncated = !s.done && slot.steps >= slot.task.max_path_length();
    slot.ended = s.done || truncated;
    (*row.reward, *row.terminated, *row.truncated) = (s.reward, s.done, truncated);
    row.com.copy_from_slice(&s.com);
    row.caught.copy_from_slice(&s.caught);
}
