//! `n` environments of one task stepped together on native threads: the Python package's vector
//! environment, with Gymnasium's next-step autoreset.
//!
//! The environments are cut into `threads` contiguous groups. The first group lives on the
//! calling thread; each other group lives on a worker thread of its own for the batch's whole
//! life, which steps it on a message and sends its rows back (a thread started per step costs
//! more than a Swimmer's step; waiting, both sides spin for up to [`SPIN`] before they sleep, since
//! waking a sleeping thread can take longer than a step too). Environment `i` is a [`Task`] of its own, so every number is the
//! same whatever the thread count. When an episode ends (the task's end, or the path-length cut),
//! the next step resets that environment instead of stepping it: its action is ignored, its row
//! gets the reset's observation, reward 0 and neither flag (Gymnasium's `AutoresetMode.NEXT_STEP`).
//! A reset without a seed goes on with the environment's stream of start states.

use std::sync::mpsc::{Receiver, RecvError, Sender, TryRecvError, channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::Task;

/// How long a waiting side spins before it sleeps: longer than the caller's work between two
/// steps usually takes, so consecutive steps never sleep.
const SPIN: Duration = Duration::from_micros(300);

/// `rx.recv()`, spinning for up to [`SPIN`] first.
fn receive<T>(rx: &Receiver<T>) -> Result<T, RecvError> {
    let start = Instant::now();
    loop {
        match rx.try_recv() {
            Ok(v) => return Ok(v),
            Err(TryRecvError::Disconnected) => return Err(RecvError),
            Err(TryRecvError::Empty) if start.elapsed() < SPIN => std::hint::spin_loop(),
            Err(TryRecvError::Empty) => return rx.recv(),
        }
    }
}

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

impl BatchStep {
    fn clear(&mut self) {
        self.obs.clear();
        self.reward.clear();
        self.terminated.clear();
        self.truncated.clear();
        self.com.clear();
        self.caught.clear();
    }

    fn append(&mut self, other: &BatchStep) {
        self.obs.extend_from_slice(&other.obs);
        self.reward.extend_from_slice(&other.reward);
        self.terminated.extend_from_slice(&other.terminated);
        self.truncated.extend_from_slice(&other.truncated);
        self.com.extend_from_slice(&other.com);
        self.caught.extend_from_slice(&other.caught);
    }
}

/// Per environment: the task, its path's length so far, and whether its episode has ended.
struct Slot {
    task: Task,
    steps: usize,
    ended: bool,
}

/// A group of environments and what it does on a message.
struct Group(Vec<Slot>);

/// A message to a worker: step its group with these action rows, or reset it.
enum Job {
    Step(Vec<f64>),
    Reset(Option<Vec<u64>>),
}

/// A worker thread, its group inside it.
struct Worker {
    jobs: Option<Sender<Job>>,
    rows: Receiver<BatchStep>,
    handle: Option<JoinHandle<()>>,
    len: usize,
}

/// `n` environments of one task, stepped on `threads` threads.
pub struct TaskBatch {
    local: Group,
    workers: Vec<Worker>,
    n: usize,
}

impl Group {
    /// Steps (or autoresets) every environment with its row of `actions`, appending the rows.
    fn step(&mut self, actions: &[f64], out: &mut BatchStep) {
        let (d, a) = (self.0[0].task.obs_dim(), self.0[0].task.action_dim());
        let mut obs = vec![0.0; d];
        for (slot, action) in self.0.iter_mut().zip(actions.chunks_exact(a)) {
            let (reward, terminated, truncated, com, caught) = if slot.ended {
                slot.task.reset(None, &mut obs);
                (slot.steps, slot.ended) = (0, false);
                (0.0, false, false, slot.task.com(), [0, 0])
            } else {
                let s = slot.task.step(action, &mut obs);
                slot.steps += 1;
                let truncated = !s.done && (slot.steps >= slot.task.max_path_length() || s.path_spent);
                slot.ended = s.done || truncated;
                (s.reward, s.done, truncated, s.com, s.caught)
            };
            out.obs.extend_from_slice(&obs);
            out.reward.push(reward);
            out.terminated.push(terminated);
            out.truncated.push(truncated);
            out.com.extend_from_slice(&com);
            out.caught.extend_from_slice(&caught);
        }
    }

    /// Resets every environment (with its seed, if given), appending observations and CoMs.
    fn reset(&mut self, seeds: Option<&[u64]>, out: &mut BatchStep) {
        let mut obs = vec![0.0; self.0[0].task.obs_dim()];
        for (i, slot) in self.0.iter_mut().enumerate() {
            slot.task.reset(seeds.map(|s| s[i]), &mut obs);
            (slot.steps, slot.ended) = (0, false);
            out.obs.extend_from_slice(&obs);
            out.com.extend_from_slice(&slot.task.com());
        }
    }
}

impl Worker {
    fn start(mut group: Group) -> Worker {
        let (jobs, inbox) = channel::<Job>();
        let (outbox, rows) = channel();
        let len = group.0.len();
        let handle = std::thread::spawn(move || {
            while let Ok(job) = receive(&inbox) {
                let mut out = BatchStep::default();
                match job {
                    Job::Step(actions) => group.step(&actions, &mut out),
                    Job::Reset(seeds) => group.reset(seeds.as_deref(), &mut out),
                }
                if outbox.send(out).is_err() {
                    break;
                }
            }
        });
        Worker { jobs: Some(jobs), rows, handle: Some(handle), len }
    }

    fn send(&self, job: Job) {
        self.jobs.as_ref().expect("open until drop").send(job).expect("a worker lives as long as its batch");
    }

    fn receive(&self) -> BatchStep {
        receive(&self.rows).expect("a worker answers every job")
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // Closing the channel ends the worker's loop.
        self.jobs.take();
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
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
        let per = n.div_ceil(threads.min(n));
        let mut slots = Task::several(preset, overrides, None, n)?
            .into_iter()
            .map(|task| Slot { task, steps: 0, ended: false })
            .collect::<Vec<_>>()
            .into_iter();
        let local = Group(slots.by_ref().take(per).collect());
        let mut workers = Vec::new();
        loop {
            let group: Vec<Slot> = slots.by_ref().take(per).collect();
            if group.is_empty() {
                break;
            }
            workers.push(Worker::start(Group(group)));
        }
        Ok(TaskBatch { local, workers, n })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: a batch has at least one environment.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The first environment (the spaces and settings all share).
    pub fn first(&self) -> &Task {
        &self.local.0[0].task
    }

    /// Resets every environment into `obs` (`n × obs_dim`) and its centre of mass into `com`
    /// (`n × 2`); with `seeds` (one per environment) each starts a fresh stream.
    pub fn reset(&mut self, seeds: Option<&[u64]>, obs: &mut [f64], com: &mut [f64]) {
        let mut start = self.local.0.len();
        for w in &self.workers {
            w.send(Job::Reset(seeds.map(|s| s[start..start + w.len].to_vec())));
            start += w.len;
        }
        let mut all = BatchStep::default();
        self.local.reset(seeds, &mut all);
        for w in &self.workers {
            all.append(&w.receive());
        }
        obs.copy_from_slice(&all.obs);
        com.copy_from_slice(&all.com);
    }

    /// Steps every environment with its row of `actions` (`n × action_dim`), or resets the ones
    /// whose episode ended at the last step; the outputs go into `out`.
    pub fn step(&mut self, actions: &[f64], out: &mut BatchStep) {
        let a = self.first().action_dim();
        let mut start = self.local.0.len();
        for w in &self.workers {
            w.send(Job::Step(actions[start * a..(start + w.len) * a].to_vec()));
            start += w.len;
        }
        out.clear();
        self.local.step(&actions[..self.local.0.len() * a], out);
        for w in &self.workers {
            out.append(&w.receive());
        }
    }
}
