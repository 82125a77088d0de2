//! `snn4hrl._native`: the Python face of the library (the `snn4hrl` crate). It only converts
//! types and calls the library's typed functions, the ones the command line calls: the tasks and
//! policies here, the training runs in [`run`]. The Gymnasium classes and the trainers' Python
//! functions are the pure Python package beside it (`python/snn4hrl/`). Bad input raises
//! `ValueError` with the command line's one-line message, other failures `RuntimeError`; arrays
//! are handed to numpy without a copy.

mod run;

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use snn4hrl::api::{BatchStep, Policy, Task, TaskBatch};
use snn4hrl_core::Rng;

/// One environment of a task: `Task(preset, overrides)`, e.g.
/// `Task("swimmer-maze0-trpo", ["cell_size=3"])`; with `skills` (a run directory of skills), the
/// manager's view of it, where an action picks a skill for the switch time.
#[pyclass(name = "Task", module = "snn4hrl._native", unsendable)]
struct PyTask {
    task: Task,
    renderer: Option<snn4hrl_envs::Renderer>,
}

#[pymethods]
impl PyTask {
    #[new]
    #[pyo3(signature = (preset, overrides = Vec::new(), skills = None))]
    fn new(preset: &str, overrides: Vec<String>, skills: Option<std::path::PathBuf>) -> PyResult<Self> {
        let task = match skills {
            None => Task::new(preset, &overrides),
            Some(dir) => Task::with_skills(preset, &overrides, &dir),
        };
        task.map(|task| PyTask { task, renderer: None }).map_err(PyValueError::new_err)
    }

    /// Seconds of simulated time per robot step.
    #[getter]
    fn dt(&mut self) -> f64 {
        self.task.dt()
    }

    /// The current state as an RGB frame, `(height, width, 3)` uint8, by MuJoCo's offscreen
    /// renderer (EGL, headless).
    #[pyo3(signature = (width = 480, height = 480))]
    fn render<'py>(&mut self, py: Python<'py>, width: usize, height: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if self.renderer.as_ref().is_none_or(|r| r.size() != (width, height)) {
            self.renderer = Some(self.task.renderer(width, height).map_err(PyRuntimeError::new_err)?);
        }
        let renderer = self.renderer.as_mut().expect("made above");
        let frame = self.task.frame(renderer).map_err(PyRuntimeError::new_err)?;
        PyArray1::from_vec(py, frame).reshape([height, width, 3])
    }

    /// `(number of skills, switch time, switch_time_max)` over skills (`switch_time_max` 0: T
    /// fixed; otherwise T is drawn per decision from `switch_time..=switch_time_max`), else
    /// `None`.
    #[getter]
    fn skills(&self) -> Option<(usize, usize, usize)> {
        self.task.skills()
    }

    /// Task observations one observation holds, oldest first (over skills with
    /// `manager_network = gru`, the last `switch_time`; else 1).
    #[getter]
    fn window(&self) -> usize {
        self.task.window()
    }

    /// Length of the observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.task.obs_dim()
    }

    /// Length of the action (each entry in [-1, 1]).
    #[getter]
    fn action_dim(&self) -> usize {
        self.task.action_dim()
    }

    /// Robot steps after which a path is cut (truncation).
    #[getter]
    fn max_path_length(&self) -> usize {
        self.task.max_path_length()
    }

    /// Sensor readings at the end of the observation, each in [0, 1].
    #[getter]
    fn sensor_dim(&self) -> usize {
        self.task.sensor_dim()
    }

    /// `pretrain`, `maze` or `gather`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.task.kind()
    }

    /// The robot's centre of mass `(x, y)` in the current state.
    #[getter]
    fn com(&self) -> (f64, f64) {
        let [x, y] = self.task.com();
        (x, y)
    }

    /// Starts an episode and returns its first observation; `seed` starts a fresh stream of
    /// start states, `None` goes on with the current one.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> Bound<'py, PyArray1<f64>> {
        let mut obs = vec![0.0; self.task.obs_dim()];
        self.task.reset(seed, &mut obs);
        PyArray1::from_vec(py, obs)
    }

    /// Applies `action` (float64, length `action_dim`; over skills the largest entry picks the
    /// skill): `(obs, reward, done, com, caught, robot_steps, path_spent)`, with `done` the
    /// task's own end (not the path-length cut), `com` the robot's centre of mass `(x, y)`,
    /// `caught` Gather's `(apples, bombs)` of the episode so far, `robot_steps` the robot steps
    /// taken and `path_spent` whether a random switch time's path has spent its robot steps
    /// (a cut, as at the path length).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool, (f64, f64), (usize, usize), usize, bool)> {
        let action = action.as_slice().map_err(|e| PyValueError::new_err(format!("action: {e}")))?;
        if action.len() != self.task.action_dim() {
            return Err(PyValueError::new_err(format!(
                "action has {} entries, the task takes {}",
                action.len(),
                self.task.action_dim()
            )));
        }
        if let Some(bad) = action.iter().find(|a| !a.is_finite()) {
            return Err(PyValueError::new_err(format!("action entries must be finite, got {bad}")));
        }
        let mut obs = vec![0.0; self.task.obs_dim()];
        let s = self.task.step(action, &mut obs);
        let obs = PyArray1::from_vec(py, obs);
        Ok((obs, s.reward, s.done, (s.com[0], s.com[1]), (s.caught[0], s.caught[1]), s.robot_steps, s.path_spent))
    }
}

/// `n` environments of one task stepped together on native threads, without the GIL:
/// `TaskBatch(preset, overrides, n, threads)`, with next-step autoreset.
#[pyclass(name = "TaskBatch", module = "snn4hrl._native", unsendable)]
struct PyTaskBatch {
    batch: TaskBatch,
    out: BatchStep,
}

/// The outputs of one step: observations, rewards, terminated, truncated, CoMs, caught.
type StepArrays<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<usize>>,
);

#[pymethods]
impl PyTaskBatch {
    #[new]
    #[pyo3(signature = (preset, overrides, n, threads))]
    fn new(preset: &str, overrides: Vec<String>, n: usize, threads: usize) -> PyResult<Self> {
        let batch = TaskBatch::new(preset, &overrides, n, threads).map_err(PyValueError::new_err)?;
        Ok(PyTaskBatch { batch, out: BatchStep::default() })
    }

    /// Number of environments.
    fn __len__(&self) -> usize {
        self.batch.len()
    }

    /// The single environment's observation length, sensor count, action length and path
    /// length.
    #[getter]
    fn dims(&self) -> (usize, usize, usize, usize) {
        let t = self.batch.first();
        (t.obs_dim(), t.sensor_dim(), t.action_dim(), t.max_path_length())
    }

    /// `pretrain`, `maze` or `gather`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.batch.first().kind()
    }

    /// Resets every environment: the `(n, obs_dim)` observations and `(n, 2)` centres of mass.
    /// `seeds` (one per environment) start fresh streams.
    #[pyo3(signature = (seeds = None))]
    #[allow(clippy::type_complexity)]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<u64>>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let (n, d) = (self.batch.len(), self.batch.first().obs_dim());
        if let Some(s) = &seeds
            && s.len() != n
        {
            return Err(PyValueError::new_err(format!("{} seeds for {n} environments", s.len())));
        }
        let (mut obs, mut com) = (vec![0.0; n * d], vec![0.0; n * 2]);
        self.batch.reset(seeds.as_deref(), &mut obs, &mut com);
        Ok((PyArray1::from_vec(py, obs).reshape([n, d])?, PyArray1::from_vec(py, com).reshape([n, 2])?))
    }

    /// Steps every environment with its row of `actions` (`(n, action_dim)` float64), the GIL
    /// released; an environment whose episode ended at the last step is reset instead.
    fn step<'py>(&mut self, py: Python<'py>, actions: PyReadonlyArray2<'py, f64>) -> PyResult<StepArrays<'py>> {
        let (n, d, a) = (self.batch.len(), self.batch.first().obs_dim(), self.batch.first().action_dim());
        if actions.shape() != [n, a] {
            return Err(PyValueError::new_err(format!(
                "actions have shape {:?}, the vector environment takes ({n}, {a})",
                actions.shape()
            )));
        }
        let actions = actions.as_slice().map_err(|e| PyValueError::new_err(format!("actions: {e}")))?;
        if let Some(bad) = actions.iter().find(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!("action entries must be finite, got {bad}")));
        }
        let (batch, out) = (&mut self.batch, &mut self.out);
        py.detach(|| batch.step(actions, out));
        let out = std::mem::take(&mut self.out);
        Ok((
            PyArray1::from_vec(py, out.obs).reshape([n, d])?,
            PyArray1::from_vec(py, out.reward),
            PyArray1::from_vec(py, out.terminated),
            PyArray1::from_vec(py, out.truncated),
            PyArray1::from_vec(py, out.com).reshape([n, 2])?,
            PyArray1::from_vec(py, out.caught).reshape([n, 2])?,
        ))
    }
}

/// A trained Gaussian policy from a `pretrain` or `train` run directory: `Policy(run_dir)`.
#[pyclass(name = "Policy", module = "snn4hrl._native", unsendable)]
struct PyPolicy {
    policy: Policy,
    rng: Rng,
}

#[pymethods]
impl PyPolicy {
    #[new]
    fn new(run_dir: std::path::PathBuf) -> PyResult<Self> {
        let policy = Policy::load(&run_dir).map_err(PyValueError::new_err)?;
        Ok(PyPolicy { policy, rng: Rng::new(0) })
    }

    /// `(obs_dim, action_dim, num_skills)`; `num_skills` is 0 for a flat policy.
    #[getter]
    fn dims(&self) -> (usize, usize, usize) {
        (self.policy.obs_dim(), self.policy.action_dim(), self.policy.num_skills())
    }

    /// The robot it was trained for.
    #[getter]
    fn robot(&self) -> String {
        self.policy.robot().to_string()
    }

    /// The standard deviation of each action entry.
    #[getter]
    fn std<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.policy.std())
    }

    /// The mean action at `obs` under skill `latent`.
    fn mean<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f64>,
        latent: usize,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.action(py, obs, |p, _, obs, out| p.mean(obs, latent, out))
    }

    /// An action drawn as the sampler draws it, from the policy's stream (`seed` restarts it).
    fn sample<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f64>,
        latent: usize,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.action(py, obs, |p, rng, obs, out| p.sample(obs, latent, rng, out))
    }

    /// Restarts the stream `sample` draws from.
    fn seed(&mut self, seed: u64) {
        self.rng = Rng::new(seed);
    }
}

impl PyPolicy {
    /// `act` applied to `obs` into a new action array.
    fn action<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f64>,
        act: impl FnOnce(&mut Policy, &mut Rng, &[f64], &mut [f64]) -> Result<(), String>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let obs = obs.as_slice().map_err(|e| PyValueError::new_err(format!("observation: {e}")))?;
        let mut out = vec![0.0; self.policy.action_dim()];
        act(&mut self.policy, &mut self.rng, obs, &mut out).map_err(PyValueError::new_err)?;
        Ok(PyArray1::from_vec(py, out))
    }
}

/// Films the run or skill set in `run` into `out` (default: RUN/video.mp4), the GIL released:
/// `(path, frames, fps, summary)`. Bad input raises `ValueError`, a renderer or encoder that
/// cannot start `RuntimeError`.
#[pyfunction]
#[pyo3(signature = (run, out = None, latent = None, steps = None, every = None, width = 480, height = 480, seed = 0))]
#[allow(clippy::too_many_arguments)]
fn video(
    py: Python<'_>,
    run: std::path::PathBuf,
    out: Option<std::path::PathBuf>,
    latent: Option<usize>,
    steps: Option<usize>,
    every: Option<usize>,
    width: usize,
    height: usize,
    seed: u64,
) -> PyResult<(std::path::PathBuf, usize, f64, String)> {
    let out = out.unwrap_or_else(|| run.join("video.mp4"));
    let request = snn4hrl::video::Request { latent, steps, every, width, height, seed };
    let v = py.detach(|| snn4hrl::video::record(&run, &request, &out)).map_err(run::py_err)?;
    Ok((v.path.clone(), v.frames, v.fps, v.to_string()))
}

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTask>()?;
    m.add_class::<PyTaskBatch>()?;
    m.add_class::<PyPolicy>()?;
    m.add_class::<run::PyRun>()?;
    m.add_class::<run::PySkillSet>()?;
    m.add_function(wrap_pyfunction!(video, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
