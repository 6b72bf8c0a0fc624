//! Binding of what the paper's experiments (Figs. 8, 9, 11) need beyond `plan`:
//! anytime sampling of any planner, time to the first solution, one RRT prior path
//! (raw and simplified) and APA-APF's best plan with the prior path it followed.

use std::sync::Arc;
use std::time::{Duration, Instant};

use apapf::geometry::{polyline_length, Vec2};
use apapf::optimize::bank::PriorPathSource;
use apapf::planner::anytime::sample_anytime as core_sample_anytime;
use apapf::planner::apa_apf::{ApaApf, ApaApfConfig};
use apapf::planner::prior::PriorKind;
use apapf::planner::registry::{self, PlannerOptions};
use apapf::planner::rrt::{EllipticRrtSource, RrtConfig, RrtPlanner};
use apapf::planner::{Plan, Planner, Progress, Termination};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{finite, invalid, rows_to_array, to_python, PyScenario};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sample_anytime, m)?)?;
    m.add_function(wrap_pyfunction!(time_to_first_solution, m)?)?;
    m.add_function(wrap_pyfunction!(rrt_prior_path, m)?)?;
    m.add_function(wrap_pyfunction!(apa_apf_result, m)?)?;
    Ok(())
}

/// `(M, 2)` float64 array of points.
fn points_to_array<'py>(py: Python<'py>, points: &[Vec2]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y]).collect();
    let a = Array2::from_shape_vec((points.len(), 2), flat)
        .map_err(|e| PyRuntimeError::new_err(format!("internal error (a bug in apapf): {e}")))?;
    Ok(a.into_pyarray(py))
}

fn plan_rows(plan: &Option<Plan>) -> Vec<[f64; 4]> {
    plan.as_ref().map(|p| p.rows()).unwrap_or_default()
}

fn progress_dict<'py>(py: Python<'py>, progress: Progress) -> PyResult<Bound<'py, PyAny>> {
    Ok(progress.into_iter().collect::<Vec<_>>().into_pyobject(py)?.into_any())
}

fn check_threads(threads: usize) -> PyResult<()> {
    if threads == 0 {
        return Err(invalid("threads", "must be at least 1"));
    }
    Ok(())
}

/// `margin` (m, `rrt` only) widens the RRT's disc beyond the half-width, as
/// APA-APF's prior-path generator does (1 m); `None` is the registry's planner.
fn check_margin(planner: &str, margin: Option<f64>) -> PyResult<()> {
    if let Some(m) = margin {
        finite("margin", m)?;
        if planner != "rrt" {
            return Err(invalid("margin", format!("applies to the 'rrt' planner only, not '{planner}'")));
        }
    }
    Ok(())
}

fn create_planner(
    name: &str,
    scenario: &apapf::scenario::Scenario,
    seed: u64,
    threads: usize,
    margin: Option<f64>,
    prior: PriorKind,
) -> apapf::Result<Box<dyn Planner>> {
    match margin {
        Some(margin) => Ok(Box::new(RrtPlanner::new(scenario, seed, RrtConfig { margin, ..RrtConfig::default() })?)),
        None => registry::create(name, scenario, &PlannerOptions { seed, threads, prior }),
    }
}

/// Runs `planner` once, reading its best plan at each of `times` (seconds since the
/// start, non-decreasing). `margin` (m, only for `rrt`) widens the RRT's disc beyond
/// the half-width, as APA-APF's prior-path generator does (1 m). Returns one dict per time: `{"time_s", "elapsed_s",
/// "status", "poses" ((N, 4) float64, empty without a plan), "progress"}`.
#[pyfunction]
#[pyo3(signature = (scenario, planner, times, seed=0, threads=1, margin=None))]
fn sample_anytime<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    planner: &str,
    times: Vec<f64>,
    seed: u64,
    threads: usize,
    margin: Option<f64>,
) -> PyResult<Bound<'py, PyList>> {
    check_threads(threads)?;
    check_margin(planner, margin)?;
    let scn = Arc::clone(&scenario.inner);
    let name = planner.to_string();
    let samples = crate::stop::interruptible(py, None, move || {
        let mut p = create_planner(&name, &scn, seed, threads, margin, PriorKind::Rrt)?;
        core_sample_anytime(p.as_mut(), &times)
    })?;
    let out = PyList::empty(py);
    for s in samples {
        let d = PyDict::new(py);
        d.set_item("time_s", s.time_s)?;
        d.set_item("elapsed_s", s.elapsed_s)?;
        d.set_item("status", s.status.as_str())?;
        d.set_item("poses", rows_to_array(py, &plan_rows(&s.plan))?)?;
        d.set_item("progress", progress_dict(py, s.progress)?)?;
        out.append(d)?;
    }
    Ok(out)
}

/// Solves until the first valid plan or `max_time` seconds (paper Fig. 9); `margin`
/// as for `sample_anytime`; `prior` is APA-APF's prior-path generator (default the
/// paper's RRT).
/// Returns `{"status", "solved" (bool), "solve_s", "poses", "progress"}`.
#[pyfunction]
#[pyo3(signature = (scenario, planner, seed=0, max_time=10.0, threads=1, margin=None, prior="rrt"))]
#[allow(clippy::too_many_arguments)]
fn time_to_first_solution<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    planner: &str,
    seed: u64,
    max_time: f64,
    threads: usize,
    margin: Option<f64>,
    prior: &str,
) -> PyResult<Bound<'py, PyDict>> {
    check_threads(threads)?;
    check_margin(planner, margin)?;
    let prior: PriorKind = prior.parse().map_err(crate::to_py_err)?;
    if !(max_time.is_finite() && max_time > 0.0) {
        return Err(invalid("max_time", format!("must be a positive number of seconds, got {max_time}")));
    }
    let scn = Arc::clone(&scenario.inner);
    let name = planner.to_string();
    let (status, solve_s, best, progress) = crate::stop::interruptible(py, None, move || {
        let mut p = create_planner(&name, &scn, seed, threads, margin, prior)?;
        let started = Instant::now();
        let status = p.solve(&Termination::FirstSolution.or(Termination::Time(Duration::from_secs_f64(max_time))));
        Ok((status, started.elapsed().as_secs_f64(), p.best(), p.progress()))
    })?;
    let d = PyDict::new(py);
    d.set_item("status", status.as_str())?;
    // A plan exists (for the RRT family a geometric path, whose status says whether a car can drive it).
    d.set_item("solved", best.is_some())?;
    d.set_item("solve_s", solve_s)?;
    d.set_item("poses", rows_to_array(py, &plan_rows(&best))?)?;
    d.set_item("progress", progress_dict(py, progress)?)?;
    Ok(d)
}

/// One iteration of RRT with elliptic limits, as APA-APF's prior-path generator runs
/// it (a disc of half-width + `margin`): the raw tree path (Fig. 8d) and its
/// simplification (Fig. 8e). Returns `{"raw_path", "path" ((K, 2) float64 or None),
/// "raw_length", "length" (m or None), "nodes", "samples"}`.
#[pyfunction]
#[pyo3(signature = (scenario, seed=0, margin=1.0))]
fn rrt_prior_path<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    seed: u64,
    margin: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let margin = finite("margin", margin)?;
    let scn = Arc::clone(&scenario.inner);
    let it = crate::stop::interruptible(py, None, move || {
        let mut source = EllipticRrtSource::for_scenario(&scn, RrtConfig { margin, ..RrtConfig::default() }, seed)?;
        source.next_path(&scn.world, scn.problem.task.start.position(), scn.problem.task.goal.position());
        source.last_iteration().cloned().ok_or_else(|| {
            apapf::Error::argument("scenario", "the RRT could not start (invalid start, goal or bounds)")
        })
    })?;
    let d = PyDict::new(py);
    let opt_points = |p: &Option<Vec<Vec2>>| -> PyResult<Bound<'py, PyAny>> {
        match p {
            Some(p) => Ok(points_to_array(py, p)?.into_any()),
            None => Ok(py.None().into_bound(py)),
        }
    };
    d.set_item("raw_path", opt_points(&it.raw_path)?)?;
    d.set_item("path", opt_points(&it.path)?)?;
    d.set_item("raw_length", it.raw_length)?;
    d.set_item("length", it.length)?;
    d.set_item("nodes", it.nodes)?;
    d.set_item("samples", it.samples)?;
    Ok(d)
}

/// Runs APA-APF for `time` seconds and returns its best plan with what produced it
/// (Fig. 8f). With `prior_seed`, the prior-path generator is seeded with it, so its
/// first bank path is the path `rrt_prior_path(scenario, prior_seed, 1.0)` returns.
/// Returns `{"status", "poses", "prior" ((M, 2) or None), "weights" (dict or None),
/// "metrics" (dict or None), "progress"}`.
#[pyfunction]
#[pyo3(signature = (scenario, seed=0, time=1.0, threads=1, prior_seed=None))]
fn apa_apf_result<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    seed: u64,
    time: f64,
    threads: usize,
    prior_seed: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    check_threads(threads)?;
    if !(time.is_finite() && time > 0.0) {
        return Err(invalid("time", format!("must be a positive number of seconds, got {time}")));
    }
    let scn = Arc::clone(&scenario.inner);
    let (status, best, progress) = crate::stop::interruptible(py, None, move || {
        let config = ApaApfConfig { threads, ..ApaApfConfig::for_vehicle(&scn.problem.vehicle) };
        let rrt = config.rrt.clone();
        let mut apa = ApaApf::new(&scn, seed, config)?;
        if let Some(s) = prior_seed {
            apa = apa.with_source(Box::new(EllipticRrtSource::for_scenario(&scn, rrt, s)?));
        }
        let status = apa.solve(&Termination::Time(Duration::from_secs_f64(time)));
        Ok((status, apa.best_plan().cloned(), apa.progress()))
    })?;
    let d = PyDict::new(py);
    d.set_item("status", status.as_str())?;
    match &best {
        Some(b) => {
            d.set_item("poses", rows_to_array(py, &b.plan.rows())?)?;
            d.set_item("prior", points_to_array(py, &b.prior)?)?;
            d.set_item("prior_length", polyline_length(&b.prior))?;
            d.set_item("weights", to_python(py, &b.weights)?)?;
            d.set_item("metrics", to_python(py, &b.metrics)?)?;
        }
        None => {
            d.set_item("poses", rows_to_array(py, &[])?)?;
            for k in ["prior", "prior_length", "weights", "metrics"] {
                d.set_item(k, py.None())?;
            }
        }
    }
    d.set_item("progress", progress_dict(py, progress)?)?;
    Ok(d)
}
