//! Binding of the background planner (`apapf::planner::background`): any planner
//! solving on its own Rust thread, without the GIL, while Python reads the best plan
//! and progress whenever it likes, stops it, waits for it, and resumes it.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use apapf::io::{parse_world_update_str, ScenarioFormat};
use apapf::optimize::{evaluate_in, EvaluatorConfig, Metrics};
use apapf::planner::background::{BackgroundHandle, BackgroundPlanner};
use apapf::planner::prior::PriorKind;
use apapf::planner::registry::{self, PlannerOptions};
use apapf::planner::{Plan, Planner, Termination};
use apapf::scenario::Scenario;
use apapf::world::World;
use apapf::world::WorldUpdateSender;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::stop::SIGNAL_POLL;
use crate::{invalid, rows_to_array, to_python, without_gil, PyScenario};

/// What the Python object owns; locked only for moves and clones, never while
/// solving or waiting.
struct State {
    /// The planner while no worker runs (before the first start, after a join).
    idle: Option<Box<dyn Planner>>,
    worker: Option<BackgroundPlanner>,
    /// View of the latest run; kept after the join so its result stays readable.
    handle: Option<BackgroundHandle>,
    /// Metrics of the best plan last scored (and the world version they are for), so
    /// polling does not re-evaluate it.
    scored: Option<(Plan, u64, Arc<Metrics>, f64)>,
    /// The world with every update sent so far: the planner's once it has applied
    /// them (updates are validated here first, so both see the same sequence).
    world: Arc<World>,
    /// Count of updates sent, to tell which world metrics were computed in.
    world_version: u64,
}

/// A planner running in the background: `start(time)` returns at once, `best()` and
/// `progress()` read the latest state at any moment, `stop()` ends it early,
/// `wait()` / `join()` wait for the end. Solving continues across runs (resumable).
#[pyclass(name = "AnytimePlanner", module = "apapf._core", frozen)]
pub(crate) struct PyAnytimePlanner {
    scenario: Arc<Scenario>,
    planner: String,
    seed: u64,
    /// Where world updates go while the planner runs (APA-APF only).
    sender: Option<WorldUpdateSender>,
    state: Mutex<State>,
}

impl PyAnytimePlanner {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn handle(&self) -> Option<BackgroundHandle> {
        self.lock().handle.clone()
    }

    /// Waits (GIL released, Ctrl-C checked every 10 ms) until the run ends or
    /// `timeout` passes; true if it ended.
    fn wait_for_end(&self, py: Python<'_>, timeout: Option<Duration>) -> PyResult<bool> {
        let Some(handle) = self.handle() else { return Ok(true) };
        // A timeout beyond what the clock can represent is no timeout.
        let deadline = timeout.and_then(|t| Instant::now().checked_add(t));
        loop {
            let chunk = deadline.map_or(SIGNAL_POLL, |d| d.saturating_duration_since(Instant::now()).min(SIGNAL_POLL));
            let h = handle.clone();
            if without_gil(py, move || Ok(h.wait(chunk)))? {
                return Ok(true);
            }
            py.check_signals()?;
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Ok(false);
            }
        }
    }

    /// Joins a finished worker (GIL released) and keeps its planner for the next run.
    fn reclaim(&self, py: Python<'_>) -> PyResult<()> {
        let Some(worker) = self.lock().worker.take() else { return Ok(()) };
        let planner = without_gil(py, move || worker.join())?;
        self.lock().idle = Some(planner);
        Ok(())
    }

    /// Metrics of `plan` from the shared evaluator in the current world (with every
    /// update sent so far), cached per plan and world.
    fn metrics_of(&self, py: Python<'_>, plan: &Plan) -> PyResult<(Arc<Metrics>, f64)> {
        let (world, version) = {
            let state = self.lock();
            if let Some((p, v, m, s)) = state.scored.as_ref() {
                if p == plan && *v == state.world_version {
                    return Ok((Arc::clone(m), *s));
                }
            }
            (Arc::clone(&state.world), state.world_version)
        };
        let (scn, poses) = (Arc::clone(&self.scenario), plan.poses.clone());
        let (metrics, evaluate_s) = without_gil(py, move || {
            let started = Instant::now();
            let m = evaluate_in(&world, &scn.problem, &poses, &EvaluatorConfig::default());
            Ok((Arc::new(m), started.elapsed().as_secs_f64()))
        })?;
        self.lock().scored = Some((plan.clone(), version, Arc::clone(&metrics), evaluate_s));
        Ok((metrics, evaluate_s))
    }
}

fn progress_dict<'py>(py: Python<'py>, progress: &BTreeMap<String, f64>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in progress {
        d.set_item(k, v)?;
    }
    Ok(d)
}

#[pymethods]
impl PyAnytimePlanner {
    #[new]
    #[pyo3(signature = (scenario, planner="apa-apf", seed=0, threads=1, prior="auto"))]
    fn new(
        py: Python<'_>,
        scenario: PyRef<'_, PyScenario>,
        planner: &str,
        seed: u64,
        threads: usize,
        prior: &str,
    ) -> PyResult<Self> {
        if threads == 0 {
            return Err(invalid("threads", "must be at least 1"));
        }
        let prior: PriorKind = prior.parse().map_err(crate::to_py_err)?;
        let scn = Arc::clone(&scenario.inner);
        let name = planner.to_string();
        let options = PlannerOptions { seed, threads, prior };
        let built = {
            let (scn, name) = (Arc::clone(&scn), name.clone());
            without_gil(py, move || registry::create(&name, &scn, &options))?
        };
        let sender = built.update_sender();
        let world = Arc::new(scn.world.clone());
        Ok(PyAnytimePlanner {
            scenario: scn,
            planner: name,
            seed,
            sender,
            state: Mutex::new(State {
                idle: Some(built),
                worker: None,
                handle: None,
                scored: None,
                world,
                world_version: 0,
            }),
        })
    }

    /// Name of the planner (`apa-apf`, `rrt`, ...).
    #[getter]
    fn planner(&self) -> String {
        self.planner.clone()
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// Starts solving on a background thread for `time` seconds (None: until `stop()`)
    /// and returns at once. A second start after the end continues the same search.
    #[pyo3(signature = (time=None))]
    fn start(&self, py: Python<'_>, time: Option<f64>) -> PyResult<()> {
        let budget = match time {
            Some(t) => Termination::time_secs(crate::budget_secs("time", t)?),
            // Any-of nothing never holds: only stop() ends the run.
            None => Termination::AnyOf(Vec::new()),
        };
        if self.handle().is_some_and(|h| h.is_running()) {
            return Err(PyRuntimeError::new_err("start: already running; call stop() or join() first"));
        }
        self.reclaim(py)?;
        let mut state = self.lock();
        if state.worker.is_some() {
            return Err(PyRuntimeError::new_err("start: another thread started it meanwhile"));
        }
        let Some(planner) = state.idle.take() else {
            return Err(PyRuntimeError::new_err("start: the previous run is still being joined by another thread"));
        };
        let bg = BackgroundPlanner::spawn(planner, budget).map_err(crate::to_py_err)?;
        state.handle = Some(bg.handle());
        state.worker = Some(bg);
        Ok(())
    }

    /// The best plan so far as a dict (`planner, status, status_location, poses ((N, 4)
    /// float64), metrics, progress, solve_s, evaluate_s, running, field` (the weights and
    /// prior path it was made with, None for planners without a field)), or None before
    /// the first plan. Never waits for the solver.
    fn best<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(handle) = self.handle() else { return Ok(None) };
        let snap = handle.snapshot();
        let Some(plan) = snap.best.as_ref() else { return Ok(None) };
        let (metrics, evaluate_s) = self.metrics_of(py, plan)?;
        let d = PyDict::new(py);
        d.set_item("planner", &plan.planner)?;
        d.set_item("status", plan.status.as_str())?;
        d.set_item("status_location", plan.status.location())?;
        d.set_item("poses", rows_to_array(py, &plan.rows())?)?;
        d.set_item("speeds", numpy::PyArray1::from_slice(py, &plan.speeds))?;
        d.set_item("metrics", to_python(py, metrics.as_ref())?)?;
        d.set_item("progress", progress_dict(py, &snap.progress)?)?;
        d.set_item("solve_s", snap.elapsed_s)?;
        d.set_item("evaluate_s", evaluate_s)?;
        d.set_item("running", snap.running)?;
        let field = plan.field.as_deref().map(|f| crate::plan_field_dict(py, f)).transpose()?;
        d.set_item("field", field)?;
        Ok(Some(d))
    }

    /// The planner's named progress values (`best cost`, `generations`, ...) after its
    /// latest slice.
    fn progress<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let values = match self.handle() {
            Some(h) => h.progress(),
            None => self.lock().idle.as_ref().map(|p| p.progress()).unwrap_or_default(),
        };
        progress_dict(py, &values)
    }

    /// The planner's prior paths after its latest slice (APA-APF: the bank, shortest
    /// first), each an (M, 2) float64 array; empty before a start or without priors.
    fn priors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        if let Some(h) = self.handle() {
            for points in h.snapshot().priors.iter() {
                list.append(crate::rrt::points_to_array(py, points)?)?;
            }
        }
        Ok(list)
    }

    /// True while the background thread is solving.
    #[getter]
    fn running(&self) -> bool {
        self.handle().is_some_and(|h| h.is_running())
    }

    /// Status of the latest slice (snake_case), None before the first start.
    #[getter]
    fn status(&self) -> Option<&'static str> {
        self.handle().map(|h| h.status().as_str())
    }

    /// Seconds since the latest start (as of the latest slice).
    #[getter]
    fn elapsed(&self) -> f64 {
        self.handle().map_or(0.0, |h| h.snapshot().elapsed_s)
    }

    /// The message of a panic in the planner (a bug in apapf), else None.
    #[getter]
    fn error(&self) -> Option<String> {
        self.handle().and_then(|h| h.error())
    }

    /// Sends a world change (`event`: a scenario-file event table without `time`, as
    /// JSON text) to the planner, running or not; it replans at its next check (paper
    /// section V). Raises ValueError for a malformed update or one the world rejects
    /// (unknown id on move/remove, id taken on add); nothing changes then.
    fn update(&self, event: &str) -> PyResult<()> {
        let Some(sender) = &self.sender else {
            return Err(invalid(
                "update",
                format!("the {} planner does not react to world updates (apa-apf does)", self.planner),
            ));
        };
        let update = parse_world_update_str(event, ScenarioFormat::Json, "update").map_err(crate::to_py_err)?;
        let mut state = self.lock();
        // An update either applies whole or leaves the world as it was; the copy is
        // made only while a metrics computation still reads the previous world.
        update.apply(Arc::make_mut(&mut state.world)).map_err(|e| crate::to_py_err(e.in_field("update")))?;
        state.world_version += 1;
        // Sent under the lock, so the planner gets updates in the order they were checked.
        sender.send(update);
        Ok(())
    }

    /// Obstacles of the current world (with every update sent so far), as dicts like
    /// `Scenario.obstacles`.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let world = Arc::clone(&self.lock().world);
        to_python(py, &world.obstacles())
    }

    /// Asks the background thread to finish after its current iteration; returns at once.
    fn stop(&self) {
        if let Some(h) = self.handle() {
            h.stop();
        }
    }

    /// Waits until the run ends or `timeout` seconds pass (None: no limit), without the
    /// GIL; True if it has ended.
    #[pyo3(signature = (timeout=None))]
    fn wait(&self, py: Python<'_>, timeout: Option<f64>) -> PyResult<bool> {
        let timeout = match timeout {
            Some(t) if t.is_finite() && t >= 0.0 => Duration::try_from_secs_f64(t).ok(),
            Some(t) => {
                return Err(invalid("timeout", format!("must be a non-negative number of seconds or None, got {t}")))
            }
            None => None,
        };
        self.wait_for_end(py, timeout)
    }

    /// Waits for the end of the run (the budget, or `stop()`), then returns `best()`.
    /// Raises RuntimeError if the planner failed with an internal error.
    fn join<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.wait_for_end(py, None)?;
        self.reclaim(py)?;
        if let Some(message) = self.error() {
            return Err(PyRuntimeError::new_err(format!(
                "internal error (a bug in apapf): the planner panicked: {message}"
            )));
        }
        self.best(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "AnytimePlanner(scenario={:?}, planner={:?}, seed={}, running={})",
            self.scenario.name,
            self.planner,
            self.seed,
            self.running()
        )
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyAnytimePlanner>()
}
