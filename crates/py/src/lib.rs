//! `snn4hrl._native`: the Python face of the tasks. It only converts types and calls
//! `snn4hrl_cli::api`, the code the command line runs; the Gymnasium classes are the pure
//! Python package beside it (`python/snn4hrl/`). Errors are `ValueError`s carrying the command
//! line's one-line messages; observations are handed to numpy without a copy.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use snn4hrl_cli::api::Task;

/// One environment of a task: `Task(preset, overrides)`, e.g.
/// `Task("swimmer-maze0-trpo", ["cell_size=3"])`.
#[pyclass(name = "Task", module = "snn4hrl._native", unsendable)]
struct PyTask {
    task: Task,
}

#[pymethods]
impl PyTask {
    #[new]
    #[pyo3(signature = (preset, overrides = Vec::new()))]
    fn new(preset: &str, overrides: Vec<String>) -> PyResult<Self> {
        Task::new(preset, &overrides).map(|task| PyTask { task }).map_err(PyValueError::new_err)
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

    /// Applies `action` (float64, length `action_dim`): `(obs, reward, done, com, caught)`, with
    /// `done` the task's own end (not the path-length cut), `com` the robot's centre of mass
    /// `(x, y)` and `caught` Gather's `(apples, bombs)` of the episode so far.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool, (f64, f64), (usize, usize))> {
        let action = action.as_slice().map_err(|e| PyValueError::new_err(format!("action: {e}")))?;
        if action.len() != self.task.action_dim() {
            return Err(PyValueError::new_err(format!(
                "action has {} entries, the robot has {} actuators",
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
        Ok((obs, s.reward, s.done, (s.com[0], s.com[1]), (s.caught[0], s.caught[1])))
    }
}

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTask>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
