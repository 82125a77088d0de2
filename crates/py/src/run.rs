//! The training runs from Python: `_native.Run` over [`snn4hrl::train::Run`] and `_native.SkillSet`
//! over [`snn4hrl::train::multipolicy::SkillSet`], the typed calls the command line makes.
//!
//! Every long call (an iteration, the final plot) runs on a thread of its own with the GIL
//! released, while this thread watches for Ctrl-C: a `KeyboardInterrupt` pressed meanwhile lets
//! the iteration under way finish and save, then raises `KeyboardInterrupt` saying where the run
//! stopped and how to continue it. Bad input raises `ValueError`, other failures `RuntimeError`.

use std::path::PathBuf;
use std::sync::{Mutex, mpsc};
use std::time::Duration;

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use snn4hrl::error::InputError;
use snn4hrl::stop::{SIGINT, Stopped};
use snn4hrl::train::multipolicy::{DEFAULT_FIRST_SEED, SkillSet, State};
use snn4hrl::train::{Kind, Options, Run, Spec};

/// The Python exception of a library error: `ValueError` for bad input, `KeyboardInterrupt` for
/// a stop, `RuntimeError` for the rest; the message is the command line's.
pub(crate) fn py_err(e: anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    if e.downcast_ref::<InputError>().is_some() {
        PyValueError::new_err(message)
    } else if e.downcast_ref::<Stopped>().is_some() {
        PyKeyboardInterrupt::new_err(message)
    } else {
        PyRuntimeError::new_err(message)
    }
}

fn kind_named(name: &str) -> PyResult<Kind> {
    match name {
        "pretrain" => Ok(Kind::Pretrain),
        "train" => Ok(Kind::Train),
        "hier" => Ok(Kind::Hier),
        "transition" => Ok(Kind::Transition),
        other => Err(PyValueError::new_err(format!("kind must be pretrain, train, hier or transition, not {other:?}"))),
    }
}

/// A run's options from Python's arguments; what continues a run of `kind` in `dir` is, unless
/// `resume_hint` says otherwise, the Python call `snn4hrl.KIND(resume="DIR")`.
fn options(
    threads: Option<usize>,
    visit_rollouts: Option<usize>,
    resume_hint: Option<String>,
    kind: Kind,
    dir: &std::path::Path,
) -> Options {
    let python = || format!("snn4hrl.{}(resume={:?})", kind.name(), dir.display().to_string());
    Options { threads, visit_rollouts, resume_hint: Some(resume_hint.unwrap_or_else(python)) }
}

/// A training run: `Run.create(...)` or `Run.resume(dir)`, then `iterate()` until `done`, then
/// `finish()`; `close()` releases the run directory.
#[pyclass(name = "Run", module = "snn4hrl._native")]
pub struct PyRun {
    /// The run; `None` once closed, or while a call runs it on its own thread.
    run: Mutex<Option<Run>>,
    dir: PathBuf,
    kind: Kind,
}

impl PyRun {
    fn new(run: Run) -> PyRun {
        PyRun { dir: run.dir().to_path_buf(), kind: run.kind(), run: Mutex::new(Some(run)) }
    }

    /// The run's slot, locked.
    fn slot(&self) -> PyResult<std::sync::MutexGuard<'_, Option<Run>>> {
        self.run.lock().map_err(|_| PyRuntimeError::new_err("the run's lock is poisoned"))
    }

    /// Calls `f` on the open run, holding it.
    fn with<T>(&self, f: impl FnOnce(&Run) -> T) -> PyResult<T> {
        let slot = self.slot()?;
        slot.as_ref()
            .map(f)
            .ok_or_else(|| PyValueError::new_err(format!("the run in {} is closed", self.dir.display())))
    }

    /// Runs `work` on the run on a thread of its own, the GIL released (see the module).
    fn off_thread<T: Send + 'static>(
        &self,
        py: Python<'_>,
        work: impl FnOnce(&mut Run) -> anyhow::Result<T> + Send + 'static,
    ) -> PyResult<T> {
        let taken = self.slot()?.take();
        let mut run =
            taken.ok_or_else(|| PyValueError::new_err(format!("the run in {} is closed", self.dir.display())))?;
        let (done, mut outcome) = mpsc::channel();
        std::thread::spawn(move || {
            let result = work(&mut run);
            let _ = done.send((run, result));
        });
        let mut interrupted: Option<PyErr> = None;
        let (run, result) = loop {
            let (received, back) = py.detach(move || (outcome.recv_timeout(Duration::from_millis(100)), outcome));
            outcome = back;
            match received {
                Ok(finished) => break finished,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if interrupted.is_none()
                        && let Err(e) = py.check_signals()
                    {
                        interrupted = Some(e);
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(PyRuntimeError::new_err("the run's thread ended without a result"));
                }
            }
        };
        let stopped = run.stopped(SIGINT).to_string();
        *self.slot()? = Some(run);
        let value = result.map_err(py_err)?;
        match interrupted {
            Some(e) if e.is_instance_of::<PyKeyboardInterrupt>(py) => Err(PyKeyboardInterrupt::new_err(stopped)),
            Some(e) => Err(e),
            None => Ok(value),
        }
    }
}

#[pymethods]
impl PyRun {
    /// A fresh run of `preset` (after `seed` and `overrides`, `key=value`) in `out`.
    #[staticmethod]
    #[pyo3(signature = (kind, preset, out, overrides, seed = None, skills = None, force = false, threads = None, visit_rollouts = None, resume_hint = None))]
    #[allow(clippy::too_many_arguments)]
    fn create(
        py: Python<'_>,
        kind: &str,
        preset: &str,
        out: PathBuf,
        overrides: Vec<String>,
        seed: Option<u64>,
        skills: Option<PathBuf>,
        force: bool,
        threads: Option<usize>,
        visit_rollouts: Option<usize>,
        resume_hint: Option<String>,
    ) -> PyResult<PyRun> {
        let kind = kind_named(kind)?;
        let preset = preset.to_string();
        let run = py.detach(move || {
            let spec = Spec::new(&preset, seed, &overrides)?;
            let spec = match &skills {
                Some(dir) => spec.with_skills(dir),
                None => spec,
            };
            Run::create(kind, spec, &out, force, &options(threads, visit_rollouts, resume_hint, kind, &out))
        });
        run.map(PyRun::new).map_err(py_err)
    }

    /// The run in `dir`, continued from its checkpoint; `kind` (default: what its configuration
    /// trains) is checked against it.
    #[staticmethod]
    #[pyo3(signature = (dir, kind = None, threads = None, visit_rollouts = None, resume_hint = None))]
    fn resume(
        py: Python<'_>,
        dir: PathBuf,
        kind: Option<&str>,
        threads: Option<usize>,
        visit_rollouts: Option<usize>,
        resume_hint: Option<String>,
    ) -> PyResult<PyRun> {
        let kind = kind.map(kind_named).transpose()?;
        let run = py.detach(move || {
            let kind = match kind {
                Some(k) => k,
                None => Kind::of(&snn4hrl::config::RunParams::load(&dir)?.config),
            };
            Run::resume(kind, &dir, &options(threads, visit_rollouts, resume_hint, kind, &dir))
        });
        run.map(PyRun::new).map_err(py_err)
    }

    /// Runs one iteration and saves it: `(row, summary line, warning or None)`, the row as
    /// `[(column, value)]` in `progress.csv`'s order.
    #[allow(clippy::type_complexity)]
    fn iterate(&self, py: Python<'_>) -> PyResult<(Vec<(String, f64)>, String, Option<String>)> {
        self.off_thread(py, |run| {
            let it = run.iterate()?;
            let row = it.row.iter().map(|(k, v)| (k.to_string(), v)).collect();
            Ok((row, run.summary_line(&it), it.warning))
        })
    }

    /// Draws the final plot (`visitation.png`) from the policy as it is; returns the summary
    /// the command line prints.
    fn finish(&self, py: Python<'_>) -> PyResult<String> {
        self.off_thread(py, |run| Ok(run.finish()?.to_string()))
    }

    /// Releases the run directory (its lock); the object can do nothing more.
    fn close(&self) -> PyResult<()> {
        self.slot()?.take();
        Ok(())
    }

    /// The message of a stop after the last saved iteration: where, and how to continue.
    fn stopped_message(&self) -> PyResult<String> {
        self.with(|run| run.stopped(SIGINT).to_string())
    }

    /// The run directory.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.dir.clone()
    }

    /// `pretrain`, `train` or `hier`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind.name()
    }

    /// Iterations done.
    #[getter]
    fn iteration(&self) -> PyResult<u64> {
        self.with(Run::iteration)
    }

    /// Iterations in all.
    #[getter]
    fn n_iterations(&self) -> PyResult<u64> {
        self.with(Run::n_iterations)
    }

    /// Whether every iteration is done.
    #[getter]
    fn done(&self) -> PyResult<bool> {
        self.with(Run::is_done)
    }

    /// Whether it continues an earlier session.
    #[getter]
    fn resumed(&self) -> PyResult<bool> {
        self.with(Run::resumed)
    }

    /// For a hierarchy, what it runs over; else `None`.
    #[getter]
    fn setup(&self) -> PyResult<Option<String>> {
        self.with(|run| run.setup().map(str::to_string))
    }

    /// The columns of `progress.csv`.
    #[getter]
    fn header(&self) -> PyResult<Vec<String>> {
        self.with(|run| run.header().to_vec())
    }
}

/// A Multi-policy skill set being trained: `SkillSet(preset, k, overrides, out, first_seed=10)`.
#[pyclass(name = "SkillSet", module = "snn4hrl._native")]
pub struct PySkillSet {
    set: Mutex<Option<SkillSet>>,
}

impl PySkillSet {
    /// The skill set's slot, locked.
    fn slot(&self) -> PyResult<std::sync::MutexGuard<'_, Option<SkillSet>>> {
        self.set.lock().map_err(|_| PyRuntimeError::new_err("the skill set's lock is poisoned"))
    }

    fn with<T>(&self, f: impl FnOnce(&SkillSet) -> anyhow::Result<T>) -> PyResult<T> {
        let slot = self.slot()?;
        let set = slot.as_ref().ok_or_else(|| PyValueError::new_err("the skill set is closed"))?;
        f(set).map_err(py_err)
    }
}

#[pymethods]
impl PySkillSet {
    #[new]
    #[pyo3(signature = (preset, k, overrides, out, first_seed = DEFAULT_FIRST_SEED))]
    fn new(preset: &str, k: usize, overrides: Vec<String>, out: PathBuf, first_seed: u64) -> PyResult<PySkillSet> {
        let set = SkillSet::open(preset, k, first_seed, &overrides, &out).map_err(py_err)?;
        Ok(PySkillSet { set: Mutex::new(Some(set)) })
    }

    /// `[(name, dir, seed, state)]`, state `finished`, `partial` or `fresh`.
    fn members(&self) -> PyResult<Vec<(String, PathBuf, u64, &'static str)>> {
        self.with(|set| {
            Ok(set
                .members()
                .into_iter()
                .map(|m| {
                    let state = match m.state {
                        State::Finished => "finished",
                        State::Partial => "partial",
                        State::Fresh => "fresh",
                    };
                    (m.name, m.dir, m.seed, state)
                })
                .collect())
        })
    }

    /// The run of member `index`: resumed if it had started, else fresh.
    #[pyo3(signature = (index, threads = None, visit_rollouts = None, resume_hint = None))]
    fn run(
        &self,
        py: Python<'_>,
        index: usize,
        threads: Option<usize>,
        visit_rollouts: Option<usize>,
        resume_hint: Option<String>,
    ) -> PyResult<PyRun> {
        let run = self.with(|set| {
            let members = set.members();
            let member =
                members.get(index).ok_or_else(|| InputError::new(format!("no member {index} of {}", members.len())))?;
            let options = options(threads, visit_rollouts, resume_hint, Kind::Pretrain, &member.dir);
            py.detach(|| set.run(member, &options))
        })?;
        Ok(PyRun::new(run))
    }

    /// Writes `skillset.json` once every member is finished; returns its path.
    fn finish(&self) -> PyResult<PathBuf> {
        self.with(SkillSet::finish)
    }

    /// Releases the skill set's directory (its lock).
    fn close(&self) -> PyResult<()> {
        self.slot()?.take();
        Ok(())
    }
}
