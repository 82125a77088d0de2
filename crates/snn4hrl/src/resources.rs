//! Checks made before any work starts: a thread count the machine can carry, and the memory a
//! run's batch needs against the memory the machine has.
//!
//! The memory estimate counts what grows with the settings: per policy step of a batch (an
//! iteration's batch plus one path per worker, the most a worker can run past the batch size)
//! the stored observation, action, reward and CoM, the network's activations, kept for the
//! gradient (`32·Σ hidden` bytes), and the MI grid's counts (`8·K`); per parameter the ~24
//! parameter-sized vectors of TRPO (gradient, conjugate-gradient vectors, line search, worker
//! scratch). Calibrated on this project's machines with `/usr/bin/time -v` (maximum resident
//! size), it errs high by about a third for the paper's settings (docs/RESULTS.md): a run it
//! accepts fits, and one it refuses would not have fitted, or only just.

use crate::error::InputError;

/// Worker threads allowed per core. Results are bitwise the same for any thread count, so
/// threads beyond the cores only cost memory (one environment and scratch each).
pub const THREADS_PER_CORE: usize = 4;

/// Cores this process may use.
pub fn cores() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// Worker threads: `requested` (1 to [`THREADS_PER_CORE`] × cores), or every core.
pub fn threads(requested: Option<usize>) -> Result<usize, InputError> {
    let cores = cores();
    let max = THREADS_PER_CORE * cores;
    match requested {
        Some(0) => Err(InputError::new("--threads must be ≥ 1")),
        Some(n) if n > max => Err(InputError::new(format!(
            "--threads {n} is more than {THREADS_PER_CORE} per core ({max} on this machine's {cores} cores); results are \
             the same for any thread count, so use --threads {cores}"
        ))),
        Some(n) => Ok(n),
        None => Ok(cores),
    }
}

/// What a run's memory estimate is made of.
#[derive(Clone, Debug)]
pub struct BatchShape<'a> {
    /// Policy steps per batch (robot steps, or manager decisions for a hierarchy).
    pub batch_steps: usize,
    /// Longest path in policy steps.
    pub max_path: usize,
    /// Worker threads.
    pub threads: usize,
    /// Paths each worker runs at once (its lanes, [`snn4hrl_envs::TaskConfig::lanes`]).
    pub lanes: usize,
    /// Observation length.
    pub obs_dim: usize,
    /// Hidden widths.
    pub hidden: &'a [usize],
    /// Latent categories K (0: none).
    pub latents: usize,
    /// Policy parameters.
    pub params: usize,
    /// Policy steps of the visitation rollouts drawn after training (0: none).
    pub visit_steps: usize,
}

/// Fixed cost of a process: binary, MuJoCo models, buffers (measured: about 10 MB).
const BASE_BYTES: f64 = 16e6;

impl BatchShape<'_> {
    /// Policy steps held at once: the batch plus one path per lane of every worker, or the
    /// visitation rollouts if they are more.
    pub fn steps_held(&self) -> f64 {
        let in_flight = (self.threads * self.lanes.max(1)) as f64 * self.max_path as f64;
        (self.batch_steps as f64 + in_flight).max(self.visit_steps as f64)
    }

    /// Bytes per policy step held.
    pub fn bytes_per_step(&self) -> f64 {
        400.0 + 16.0 * self.obs_dim as f64 + 32.0 * self.hidden.iter().sum::<usize>() as f64 + 8.0 * self.latents as f64
    }

    /// Estimated peak memory of an iteration in bytes.
    pub fn bytes(&self) -> f64 {
        BASE_BYTES + self.steps_held() * self.bytes_per_step() + 24.0 * 8.0 * self.params as f64
    }

    /// Refuses the run if its estimate exceeds the memory available now.
    pub fn check(&self) -> Result<(), InputError> {
        let Some(available) = available_memory() else { return Ok(()) };
        let need = self.bytes();
        if need <= available as f64 {
            return Ok(());
        }
        let gib = |b: f64| b / (1u64 << 30) as f64;
        Err(InputError::new(format!(
            "this run needs about {:.1} GiB of memory ({:.3e} steps held per iteration × {:.0} bytes, for batch_size, \
             max_path_length, --threads and the visitation rollouts; {:.3e} parameters, for hidden_sizes), more than the {:.1} GiB available; \
             lower batch_size, max_path_length or hidden_sizes",
            gib(need),
            self.steps_held(),
            self.bytes_per_step(),
            self.params as f64,
            gib(available as f64)
        )))
    }
}

/// Memory available to this process in bytes: the kernel's `MemAvailable`, or less if a cgroup
/// limit says so. `None` when neither can be read (the check is then skipped).
pub fn available_memory() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok().and_then(|text| {
        let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024)
    });
    let cgroup = (|| {
        let max: u64 = std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok()?.trim().parse().ok()?;
        let current: u64 = std::fs::read_to_string("/sys/fs/cgroup/memory.current").ok()?.trim().parse().ok()?;
        Some(max.saturating_sub(current))
    })();
    match (meminfo, cgroup) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_of_the_papers_pretraining_batch_is_the_calibrated_size() {
        // Paper settings, one thread: measured 114 MB maximum resident size (docs/RESULTS.md).
        let hidden = [32, 32];
        let shape = BatchShape {
            batch_steps: 50_000,
            max_path: 500,
            threads: 1,
            lanes: 1,
            obs_dim: 8,
            hidden: &hidden,
            latents: 6,
            params: 1_700,
            visit_steps: 50_000,
        };
        let mb = shape.bytes() / 1e6;
        assert!((114.0..=1.5 * 114.0).contains(&mb), "{mb} MB");
    }

    #[test]
    fn too_many_threads_are_refused_with_the_bound() {
        let err = threads(Some(100_000)).unwrap_err().to_string();
        assert!(err.contains("--threads 100000 is more than"), "{err}");
        assert_eq!(threads(Some(1)).unwrap(), 1);
        assert!(threads(Some(0)).is_err());
    }
}
