//! `apapf._core`: the thin PyO3 binding of the apapf core crate.
//!
//! Every function does the same three things and nothing else: extract and check
//! the Python arguments, release the GIL around the call into the core, and map
//! core errors to Python exceptions (`apapf::Error::Invalid` / `Io` ->
//! `InvalidInputError(ValueError)`, `Internal` -> `RuntimeError`). No algorithm
//! lives here, and nothing panics across the boundary.
//!
//! Feature areas live in their own files (declared below), each with a
//! `register(m)` called from `_core`; the shared helpers here are `pub(crate)`.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use std::time::Instant;

use apapf::field::{sample_field as core_sample_field, PlanField, Weights};
use apapf::geometry::{Pose, Vec2};
use apapf::io::{self, ScenarioFormat};
use apapf::optimize::{evaluate as core_evaluate, EvaluatorConfig};
use apapf::planner::prior::PriorKind;
use apapf::planner::registry::{self, PlannerOptions, PLANNERS};
use apapf::planner::{ProgressRecord, Termination};
use apapf::problem::validity::evaluate_timed;
use apapf::scenario::{builtin, GoalRegion, Scenario};
use apapf::vehicle::{Vehicle, PRESETS};
use apapf::world::ObstacleId;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Serialize;

mod background;
mod dynamic;
mod experiments;
mod geometry;
mod maps;
mod rrt;
mod sim;
mod stop;
mod validity;

create_exception!(
    apapf,
    InvalidInputError,
    PyValueError,
    "Invalid input: a bad file, argument or value. The message names the file or argument, the field and the reason."
);

/// Maps a core error to the matching Python exception.
pub(crate) fn to_py_err(e: apapf::Error) -> PyErr {
    match e {
        apapf::Error::Internal(_) => PyRuntimeError::new_err(e.to_string()),
        _ => InvalidInputError::new_err(e.to_string()),
    }
}

/// Runs `f` without the GIL; a panic in the core becomes a `RuntimeError` instead of
/// crossing into Python.
pub(crate) fn without_gil<T: Send, F: FnOnce() -> apapf::Result<T> + Send>(py: Python<'_>, f: F) -> PyResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(r) => r.map_err(to_py_err),
        Err(panic) => Err(panic_error(panic)),
    }
}

/// The `RuntimeError` for a panic payload caught at the boundary.
pub(crate) fn panic_error(panic: Box<dyn std::any::Any + Send>) -> PyErr {
    let msg = panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into());
    PyRuntimeError::new_err(format!("internal error (a bug in apapf): {msg}"))
}

/// The largest time budget any call accepts (s), about 11.6 days: far beyond any
/// planning run, and far from where clock arithmetic overflows.
pub(crate) const MAX_TIME_S: f64 = 1e6;

/// A time budget in seconds: positive, finite and at most [`MAX_TIME_S`].
pub(crate) fn budget_secs(field: &str, v: f64) -> PyResult<f64> {
    if !(v.is_finite() && v > 0.0) {
        return Err(invalid(field, format!("must be a positive number of seconds, got {v}")));
    }
    if v > MAX_TIME_S {
        return Err(invalid(field, format!("at most {MAX_TIME_S:e} seconds, got {v:e}")));
    }
    Ok(v)
}

pub(crate) fn invalid(field: &str, reason: impl std::fmt::Display) -> PyErr {
    InvalidInputError::new_err(format!("{field}: {reason}"))
}

/// Converts any serde-serialisable core value to plain Python objects (dict, list,
/// float, int, str, bool, None).
pub(crate) fn to_python<'py, T: Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(value)
        .map_err(|e| PyRuntimeError::new_err(format!("internal error (a bug in apapf): {e}")))?;
    json_to_python(py, &v)
}

pub(crate) fn json_to_python<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(f)) => f.into_pyobject(py)?.into_any(),
            _ => return Err(PyRuntimeError::new_err(format!("internal error (a bug in apapf): number {n}"))),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let list = PyList::empty(py);
            for x in a {
                list.append(json_to_python(py, x)?)?;
            }
            list.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_python(py, x)?)?;
            }
            d.into_any()
        }
    })
}

pub(crate) fn finite(field: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be a finite number, got {v}")))
    }
}

/// A planning problem: world (bounds, obstacles), vehicle and task. Immutable;
/// `with_task` / `with_vehicle` return new scenarios.
#[pyclass(name = "Scenario", module = "apapf._core", frozen)]
pub(crate) struct PyScenario {
    pub(crate) inner: Arc<Scenario>,
}

impl PyScenario {
    pub(crate) fn wrap(s: Scenario) -> Self {
        PyScenario { inner: Arc::new(s) }
    }
}

#[pymethods]
impl PyScenario {
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// `(min_x, min_y, max_x, max_y)` in metres.
    #[getter]
    fn bounds(&self) -> (f64, f64, f64, f64) {
        let b = self.inner.world.bounds();
        (b.min[0], b.min[1], b.max[0], b.max[1])
    }

    /// Obstacles as dicts: `{"id": int, "type": "circle"|"rectangle"|"polygon"|"compound", ...}`.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.world.obstacles())
    }

    /// The moving obstacles that exist at time `t` (s), placed where they are then, as
    /// obstacle dicts.
    fn moving_at<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyAny>> {
        let t = finite("t", t)?;
        to_python(py, &self.inner.world.moving_at(t))
    }

    /// Number of moving obstacles.
    #[getter]
    fn moving_count(&self) -> usize {
        self.inner.world.moving().len()
    }

    #[getter]
    fn vehicle<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.problem.vehicle)
    }

    /// Start pose `(x, y, theta)`.
    #[getter]
    fn start(&self) -> (f64, f64, f64) {
        let s = &self.inner.problem.task.start;
        (s.x, s.y, s.theta)
    }

    /// Goal region as a dict `{"x", "y", "tolerance", "heading"?, "heading_tolerance"}`.
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.problem.task.goal)
    }

    /// Same scenario with another start `(x, y, theta)` and/or goal `(x, y)`; the goal
    /// region keeps its other fields unless `heading` (rad), `tolerance` (m) or
    /// `heading_tolerance` (rad) replace them.
    #[pyo3(signature = (start=None, goal=None, heading=None, tolerance=None, heading_tolerance=None))]
    fn with_task(
        &self,
        py: Python<'_>,
        start: Option<&Bound<'_, PyAny>>,
        goal: Option<&Bound<'_, PyAny>>,
        heading: Option<f64>,
        tolerance: Option<f64>,
        heading_tolerance: Option<f64>,
    ) -> PyResult<Self> {
        let start = optional_tuple::<(f64, f64, f64)>("start", "(x, y, theta)", start)?;
        let goal = optional_tuple::<(f64, f64)>("goal", "(x, y)", goal)?;
        let start = match start {
            Some((x, y, t)) => Some(Pose::new(finite("start.x", x)?, finite("start.y", y)?, finite("start.theta", t)?)),
            None => None,
        };
        let goal = match goal {
            Some((x, y)) => Some(Vec2::new(finite("goal.x", x)?, finite("goal.y", y)?)),
            None => None,
        };
        let heading = heading.map(|h| finite("goal.heading", h)).transpose()?;
        let tolerance = tolerance.map(|t| finite("goal.tolerance", t)).transpose()?;
        let heading_tolerance = heading_tolerance.map(|t| finite("goal.heading_tolerance", t)).transpose()?;
        let inner = Arc::clone(&self.inner);
        without_gil(py, move || {
            let moved = inner.with_task(start, goal)?;
            if heading.is_none() && tolerance.is_none() && heading_tolerance.is_none() {
                return Ok(moved);
            }
            let old = &moved.problem.task.goal;
            let region = GoalRegion {
                heading: heading.or(old.heading),
                tolerance: tolerance.unwrap_or(old.tolerance),
                heading_tolerance: heading_tolerance.unwrap_or(old.heading_tolerance),
                ..old.clone()
            };
            moved.with_goal(region)
        })
        .map(Self::wrap)
    }

    /// Same scenario with the vehicle `spec`: a preset name (see `list_vehicles()`) or
    /// a `.toml` / `.json` file with a vehicle table as in scenario files.
    fn with_vehicle(&self, py: Python<'_>, spec: String) -> PyResult<Self> {
        let inner = Arc::clone(&self.inner);
        without_gil(py, move || inner.with_vehicle(io::load_vehicle(&spec)?)).map(Self::wrap)
    }

    /// The scenario as a TOML scenario file.
    fn to_toml(&self) -> String {
        io::scenario_to_toml(&self.inner)
    }

    /// The scenario as a JSON scenario file.
    fn to_json(&self) -> String {
        io::scenario_to_json(&self.inner)
    }

    /// Writes the scenario to `path` (`.toml` or `.json`), whole or not at all.
    fn save(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        let inner = Arc::clone(&self.inner);
        without_gil(py, move || io::save_scenario_file(&inner, &path))
    }

    fn __repr__(&self) -> String {
        let b = self.inner.world.bounds();
        format!(
            "Scenario(name={:?}, bounds=({}, {}, {}, {}), obstacles={}, vehicle={:?})",
            self.inner.name,
            b.min[0],
            b.min[1],
            b.max[0],
            b.max[1],
            self.inner.world.obstacles().len(),
            self.inner.problem.vehicle.name
        )
    }
}

/// Reads an optional tuple argument; a wrong length or type is an `InvalidInputError`
/// naming the argument and the expected form.
fn optional_tuple<'py, T: for<'a> FromPyObject<'a, 'py>>(
    arg: &str,
    form: &str,
    obj: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<T>> {
    match obj {
        Some(o) if !o.is_none() => o.extract().map(Some).map_err(|_| {
            let got = o.repr().map(|r| r.to_string()).unwrap_or_else(|_| type_name(o));
            invalid(arg, format!("expected {form} of numbers, got {got}"))
        }),
        _ => Ok(None),
    }
}

/// Built-in scenarios as `(name, description)` pairs.
#[pyfunction]
fn list_scenarios() -> Vec<(String, String)> {
    builtin::list().into_iter().map(|(n, d)| (n.to_string(), d.to_string())).collect()
}

/// True if `spec` names a built-in scenario (`trap`, `paper-city:seed=7`, ...).
#[pyfunction]
fn is_builtin(spec: &str) -> bool {
    builtin::is_builtin(spec)
}

/// Loads the built-in scenario `spec` (`name[:key=value,...]`).
#[pyfunction]
fn load_builtin(py: Python<'_>, spec: String) -> PyResult<PyScenario> {
    without_gil(py, move || builtin::load(&spec)).map(PyScenario::wrap)
}

/// Loads a `.toml` / `.json` scenario file.
#[pyfunction]
fn load_scenario_file(py: Python<'_>, path: std::path::PathBuf) -> PyResult<PyScenario> {
    without_gil(py, move || io::load_scenario_file(&path)).map(PyScenario::wrap)
}

/// Parses scenario-file text; `format` is `"toml"` or `"json"`, `origin` names the
/// source in error messages.
#[pyfunction]
#[pyo3(signature = (text, format, origin="<string>"))]
fn parse_scenario(py: Python<'_>, text: String, format: &str, origin: &str) -> PyResult<PyScenario> {
    let format = match format {
        "toml" => ScenarioFormat::Toml,
        "json" => ScenarioFormat::Json,
        other => return Err(invalid("format", format!("must be 'toml' or 'json', got '{other}'"))),
    };
    let origin = origin.to_string();
    without_gil(py, move || io::parse_scenario_str(&text, format, &origin)).map(PyScenario::wrap)
}

/// Vehicle presets as `(name, description)` pairs.
#[pyfunction]
fn list_vehicles() -> Vec<(String, String)> {
    PRESETS.iter().map(|(n, d)| (n.to_string(), d.to_string())).collect()
}

/// The parameters of vehicle preset `name` as a dict.
#[pyfunction]
fn vehicle_preset<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    let v = Vehicle::preset(name).map_err(to_py_err)?;
    to_python(py, &v)
}

/// The parameters of vehicle `spec` (a preset name or a vehicle file) as a dict.
#[pyfunction]
fn load_vehicle<'py>(py: Python<'py>, spec: String) -> PyResult<Bound<'py, PyAny>> {
    let v = without_gil(py, move || io::load_vehicle(&spec))?;
    to_python(py, &v)
}

/// Reads `poses` as a finite float64 array of shape (N, 3) `[x, y, theta]` or
/// (N, 4) `[x, y, theta, t]`; errors name the argument.
pub(crate) fn extract_poses(arg: &str, obj: &Bound<'_, PyAny>) -> PyResult<(Vec<Pose>, Option<Vec<f64>>)> {
    let untyped = obj.cast::<PyUntypedArray>().map_err(|_| {
        invalid(arg, format!("must be a numpy array of shape (N, 3) or (N, 4), got {}", type_name(obj)))
    })?;
    let dtype = untyped.dtype();
    let shape = untyped.shape().to_vec();
    if shape.len() != 2 || !(shape[1] == 3 || shape[1] == 4) {
        return Err(invalid(arg, format!("must have shape (N, 3) or (N, 4), got {shape:?}")));
    }
    let arr: PyReadonlyArray2<f64> =
        obj.extract().map_err(|_| invalid(arg, format!("must have dtype float64, got {dtype}")))?;
    let a = arr.as_array();
    let mut poses = Vec::with_capacity(shape[0]);
    let mut times = if shape[1] == 4 { Some(Vec::with_capacity(shape[0])) } else { None };
    for (i, row) in a.outer_iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(invalid(arg, format!("row {i}, column {j} is {v}; every value must be finite")));
            }
        }
        poses.push(Pose::new(row[0], row[1], row[2]));
        if let Some(t) = times.as_mut() {
            t.push(row[3]);
        }
    }
    Ok((poses, times))
}

pub(crate) fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "an object".into())
}

/// `(N, 4)` float64 array of `[x, y, theta, t]` rows.
pub(crate) fn rows_to_array<'py>(py: Python<'py>, rows: &[[f64; 4]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let a = Array2::from_shape_vec((rows.len(), 4), flat)
        .map_err(|e| PyRuntimeError::new_err(format!("internal error (a bug in apapf): {e}")))?;
    Ok(a.into_pyarray(py))
}

/// Planner names as `(name, description)` pairs.
#[pyfunction]
fn list_planners() -> Vec<(String, String)> {
    PLANNERS.iter().map(|(n, d)| (n.to_string(), d.to_string())).collect()
}

/// Runs planner `planner` on `scenario` for at most `time` seconds, or until `stop`
/// (a `StopToken`) is set or a signal handler raises (Ctrl-C: KeyboardInterrupt,
/// raised once the planner has returned, within milliseconds).
///
/// Returns `{"planner", "status", "status_location" (tuple or None), "poses" ((N, 4)
/// float64 `[x, y, theta, t]`, empty when there is no plan), "progress" (dict),
/// "metrics" (the planner's own scoring, None without a plan), "solve_s", "history"
/// ((K, 8) float64 in `HISTORY_COLUMNS` order, None for planners without an anytime
/// curve), "tree" ((E, 2, 2) float64 search-tree edges, None without a tree),
/// "priors" (the planner's prior paths, e.g. APA-APF's bank, shortest first, each
/// (M, 2) float64; None for planners without)}`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (scenario, planner, seed=0, time=1.0, threads=1, stop=None, prior="auto", stop_at_first=false, target_cost=None))]
fn plan<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    planner: &str,
    seed: u64,
    time: f64,
    threads: usize,
    stop: Option<PyRef<'py, stop::PyStopToken>>,
    prior: &str,
    stop_at_first: bool,
    target_cost: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let time = budget_secs("time", time)?;
    if threads == 0 {
        return Err(invalid("threads", "must be at least 1"));
    }
    let prior: PriorKind = prior.parse().map_err(to_py_err)?;
    let scn = Arc::clone(&scenario.inner);
    let name = planner.to_string();
    let flag = stop::flag_of(stop).unwrap_or_default();
    let mut termination = Termination::time_secs(time).or(Termination::Flag(flag.clone()));
    if stop_at_first {
        termination = termination.or(Termination::FirstSolution);
    }
    if let Some(c) = target_cost {
        termination = termination.or(Termination::TargetCost(finite("target_cost", c)?));
    }
    let (status, best, progress, solve_s, planner_name, history, tree, priors, detail) =
        stop::interruptible(py, Some(&flag), move || {
            let options = PlannerOptions { seed, threads, prior };
            let mut p = registry::create(&name, &scn, &options)?;
            let started = Instant::now();
            let status = p.solve(&termination);
            let solve_s = started.elapsed().as_secs_f64();
            let (best, progress, planner_name, tree) = (p.best(), p.progress(), p.name().to_string(), p.tree_edges());
            let history = Some(history_rows(p.history())).filter(|h| !h.is_empty());
            let priors = Some(p.prior_paths()).filter(|v| !v.is_empty());
            Ok((status, best, progress, solve_s, planner_name, history, tree, priors, p.status_detail()))
        })?;
    let rows = best.as_ref().map(|b| b.rows()).unwrap_or_default();
    let d = PyDict::new(py);
    // The planner scored its plan; Python reports these metrics instead of scoring again.
    let metrics = best.as_ref().and_then(|b| b.metrics.as_ref());
    d.set_item("metrics", metrics.map(|m| to_python(py, m)).transpose()?)?;
    d.set_item("planner", planner_name)?;
    d.set_item("status", status.as_str())?;
    d.set_item("status_location", status.location())?;
    d.set_item("status_detail", detail)?;
    d.set_item("poses", rows_to_array(py, &rows)?)?;
    d.set_item("speeds", PyArray1::from_slice(py, best.as_ref().map_or(&[][..], |b| &b.speeds[..])))?;
    d.set_item("progress", progress.into_iter().collect::<Vec<_>>().into_pyobject(py)?.into_any())?;
    d.set_item("solve_s", solve_s)?;
    d.set_item(
        "tree",
        if tree.is_empty() { py.None().into_bound(py) } else { rrt::edges_to_array(py, &tree)?.into_any() },
    )?;
    match priors {
        Some(paths) => {
            let list = PyList::empty(py);
            for points in &paths {
                list.append(rrt::points_to_array(py, points)?)?;
            }
            d.set_item("priors", list)?;
        }
        None => d.set_item("priors", py.None())?,
    }
    match history {
        Some(h) => {
            let flat: Vec<f64> = h.iter().flatten().copied().collect();
            let a = Array2::from_shape_vec((h.len(), HISTORY_COLUMNS.len()), flat)
                .map_err(|e| PyRuntimeError::new_err(format!("internal error (a bug in apapf): {e}")))?;
            d.set_item("history", a.into_pyarray(py))?;
        }
        None => d.set_item("history", py.None())?,
    }
    Ok(d)
}

/// Column names of the `history` array returned by `plan` for apa-apf.
const HISTORY_COLUMNS: [&str; 8] =
    ["time_s", "generation", "evaluations", "best_cost", "length", "safety", "smoothness", "bank_size"];

/// One row per [`ProgressRecord`], in [`HISTORY_COLUMNS`] order.
fn history_rows(records: &[ProgressRecord]) -> Vec<[f64; 8]> {
    records
        .iter()
        .map(|r| {
            [
                r.time_s,
                r.generation as f64,
                r.evaluations as f64,
                r.best_cost,
                r.objectives[0],
                r.objectives[1],
                r.objectives[2],
                r.bank_size as f64,
            ]
        })
        .collect()
}

/// Scores `poses` ((N, 3) or (N, 4) float64, finite) with the shared evaluator; with a
/// time column, also against the moving obstacles at those times.
/// Returns `{"metrics": dict, "evaluate_s": float}`.
#[pyfunction]
fn evaluate<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    poses: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let (poses, times) = extract_poses("poses", poses)?;
    let scn = Arc::clone(&scenario.inner);
    let (metrics, evaluate_s) = without_gil(py, move || {
        let started = Instant::now();
        let m = match &times {
            Some(t) => evaluate_timed(&scn.world, &scn.problem, &poses, t, &EvaluatorConfig::default()),
            None => core_evaluate(&scn, &poses),
        };
        Ok((m, started.elapsed().as_secs_f64()))
    })?;
    let d = PyDict::new(py);
    d.set_item("metrics", to_python(py, &metrics)?)?;
    d.set_item("evaluate_s", evaluate_s)?;
    Ok(d)
}

/// A plan's field as a dict: `{"attractive", "directive", "repulsive": {id: beta},
/// "default_repulsive", "prior": (M, 2) float64}`.
pub(crate) fn plan_field_dict<'py>(py: Python<'py>, field: &PlanField) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("attractive", field.attractive)?;
    d.set_item("directive", field.directive)?;
    let repulsive = PyDict::new(py);
    for (id, beta) in &field.repulsive {
        repulsive.set_item(id.0, beta)?;
    }
    d.set_item("repulsive", repulsive)?;
    d.set_item("default_repulsive", field.default_repulsive)?;
    d.set_item("prior", crate::rrt::points_to_array(py, &field.prior)?)?;
    Ok(d)
}

/// Reads the weights of a field dict (see [`plan_field_dict`]; its `prior` is not read).
fn extract_field_weights(d: &Bound<'_, PyDict>) -> PyResult<PlanField> {
    let number = |key: &str| -> PyResult<f64> {
        let v = d.get_item(key)?.ok_or_else(|| invalid(&format!("weights.{key}"), "missing"))?;
        v.extract::<f64>().map_err(|_| invalid(&format!("weights.{key}"), format!("expected a number, got {v}")))
    };
    let table = d.get_item("repulsive")?.ok_or_else(|| invalid("weights.repulsive", "missing"))?;
    let table =
        table.cast::<PyDict>().map_err(|_| invalid("weights.repulsive", "expected a dict {obstacle id: beta}"))?;
    let mut repulsive = Vec::with_capacity(table.len());
    for (k, v) in table.iter() {
        let id =
            k.extract::<u64>().map_err(|_| invalid("weights.repulsive", format!("expected obstacle ids, got {k}")))?;
        let beta = v.extract::<f64>().map_err(|_| invalid(&format!("weights.repulsive[{id}]"), "expected a number"))?;
        repulsive.push((ObstacleId(id), beta));
    }
    Ok(PlanField {
        attractive: number("attractive")?,
        directive: number("directive")?,
        repulsive,
        default_repulsive: number("default_repulsive")?,
        prior: Vec::new(),
    })
}

/// Samples the force components on an `nx` x `ny` grid (paper Fig. 8a, 8b, 8e) with
/// `weights` (a plan's field, as `AnytimePlanner.best()["field"]`) or else the
/// naive-APF default weights, or the APA-APF defaults when a `prior` path ((M, 2)
/// float64, finite, M >= 2) is given.
///
/// Returns `{"xs": (nx,), "ys": (ny,), "attractive", "repulsive", "directive":
/// (ny, nx, 2) float64, "free": (ny, nx) bool}`.
#[pyfunction]
#[pyo3(signature = (scenario, nx=40, ny=40, prior=None, weights=None))]
fn sample_field<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    nx: usize,
    ny: usize,
    prior: Option<&Bound<'py, PyAny>>,
    weights: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    if nx < 2 || ny < 2 || nx > 2000 || ny > 2000 {
        return Err(invalid("nx, ny", format!("grid size must be within 2..=2000, got {nx} x {ny}")));
    }
    let prior = match prior {
        Some(obj) if !obj.is_none() => Some(extract_points("prior", obj)?),
        _ => None,
    };
    let field = weights.map(extract_field_weights).transpose()?;
    let scn = Arc::clone(&scenario.inner);
    let samples = without_gil(py, move || {
        let n = scn.world.obstacles().len();
        let weights = match &field {
            Some(f) => f.weights_in(&scn.world),
            None if prior.is_some() => Weights::apa_default(n),
            None => Weights::naive_default(n),
        };
        weights.validate()?;
        Ok(core_sample_field(&scn, &weights, prior.as_deref(), nx, ny))
    })?;
    let (sx, sy) = (samples.xs.len(), samples.ys.len());
    let grid = |v: &[[f64; 2]]| -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<f64> = v.iter().flatten().copied().collect();
        let a = Array3::from_shape_vec((sy, sx, 2), flat)
            .map_err(|e| PyRuntimeError::new_err(format!("internal error (a bug in apapf): {e}")))?;
        Ok(a.into_pyarray(py).into_any())
    };
    let d = PyDict::new(py);
    d.set_item("xs", samples.xs.clone().into_pyarray(py))?;
    d.set_item("ys", samples.ys.clone().into_pyarray(py))?;
    d.set_item("attractive", grid(&samples.attractive)?)?;
    d.set_item("repulsive", grid(&samples.repulsive)?)?;
    d.set_item("directive", grid(&samples.directive)?)?;
    let free = Array2::from_shape_vec((sy, sx), samples.free.clone())
        .map_err(|e| PyRuntimeError::new_err(format!("internal error (a bug in apapf): {e}")))?;
    d.set_item("free", free.into_pyarray(py))?;
    Ok(d)
}

/// Reads a finite float64 (M, 2) array of points, M >= 2.
pub(crate) fn extract_points(arg: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<Vec2>> {
    let untyped = obj
        .cast::<PyUntypedArray>()
        .map_err(|_| invalid(arg, format!("must be a numpy array of shape (M, 2), got {}", type_name(obj))))?;
    let shape = untyped.shape().to_vec();
    if shape.len() != 2 || shape[1] != 2 || shape[0] < 2 {
        return Err(invalid(arg, format!("must have shape (M, 2) with M >= 2, got {shape:?}")));
    }
    let dtype = untyped.dtype();
    let arr: PyReadonlyArray2<f64> =
        obj.extract().map_err(|_| invalid(arg, format!("must have dtype float64, got {dtype}")))?;
    let mut out = Vec::with_capacity(shape[0]);
    for (i, row) in arr.as_array().outer_iter().enumerate() {
        if !(row[0].is_finite() && row[1].is_finite()) {
            return Err(invalid(arg, format!("row {i} is [{}, {}]; every value must be finite", row[0], row[1])));
        }
        out.push(Vec2::new(row[0], row[1]));
    }
    Ok(out)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InvalidInputError", m.py().get_type::<InvalidInputError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("HISTORY_COLUMNS", HISTORY_COLUMNS.to_vec())?;
    m.add("STATUS_NAMES", apapf::planner::STATUS_NAMES.to_vec())?;
    m.add("PRIOR_KINDS", PriorKind::NAMES.to_vec())?;
    m.add("MAX_TIME_S", MAX_TIME_S)?;
    // Load numpy's C API now: loaded lazily on first use, a pending KeyboardInterrupt
    // would make that import fail and the numpy crate panic.
    numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(list_vehicles, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle_preset, m)?)?;
    m.add_function(wrap_pyfunction!(load_vehicle, m)?)?;
    m.add_function(wrap_pyfunction!(list_planners, m)?)?;
    m.add_function(wrap_pyfunction!(list_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(is_builtin, m)?)?;
    m.add_function(wrap_pyfunction!(load_builtin, m)?)?;
    m.add_function(wrap_pyfunction!(load_scenario_file, m)?)?;
    m.add_function(wrap_pyfunction!(parse_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(sample_field, m)?)?;
    // Feature modules register their own functions and classes below, one line each.
    dynamic::register(m)?;
    background::register(m)?;
    rrt::register(m)?;
    experiments::register(m)?;
    maps::register(m)?;
    validity::register(m)?;
    sim::register(m)?;
    geometry::register(m)?;
    stop::register(m)?;
    Ok(())
}
