//! Binding of the footprint validity check (`World::collides` with the scenario
//! vehicle's footprint) for peer planners: OMPL's state validity callback calls it
//! once per state, so planners compared in `apapf bench peers` share one collision
//! model with ours.
//!
//! The per-state functions keep the GIL: a check costs about a microsecond, less
//! than releasing and re-taking the GIL would. The batch function releases it.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use apapf::geometry::{Footprint, Pose};
use apapf::scenario::Scenario;
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use crate::{extract_poses, without_gil, PyScenario};

/// Checks made by `footprint_valid` and `footprints_valid` since the last reset.
static CHECKS: AtomicU64 = AtomicU64::new(0);

/// True if the footprint at the pose is inside the bounds and overlaps no obstacle;
/// a non-finite pose is invalid. A panic in the core becomes a `RuntimeError`.
fn valid(scenario: &Scenario, footprint: &Footprint, x: f64, y: f64, theta: f64) -> PyResult<bool> {
    catch_unwind(AssertUnwindSafe(|| !scenario.world.collides(footprint, &Pose::new(x, y, theta))))
        .map_err(|_| PyRuntimeError::new_err("internal error (a bug in apapf): footprint check panicked"))
}

/// True if the vehicle's footprint at rear-axle pose `(x, y, theta)` is inside the
/// bounds and overlaps no obstacle (the core's `World::collides`, the model every
/// planner here uses). Counts one check (see `footprint_checks`).
#[pyfunction]
fn footprint_valid(scenario: PyRef<'_, PyScenario>, x: f64, y: f64, theta: f64) -> PyResult<bool> {
    CHECKS.fetch_add(1, Ordering::Relaxed);
    let s = &scenario.inner;
    valid(s, &s.problem.vehicle.footprint(), x, y, theta)
}

/// `footprint_valid` for each row of `poses` ((N, 3) or (N, 4) float64, finite);
/// returns an (N,) bool array. Counts N checks. Releases the GIL.
#[pyfunction]
fn footprints_valid<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    poses: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<bool>>> {
    let (poses, _times) = extract_poses("poses", poses)?;
    CHECKS.fetch_add(poses.len() as u64, Ordering::Relaxed);
    let s = Arc::clone(&scenario.inner);
    let out = without_gil(py, move || {
        let fp = s.problem.vehicle.footprint();
        Ok(poses.iter().map(|p| !s.world.collides(&fp, p)).collect::<Vec<bool>>())
    })?;
    Ok(Array1::from_vec(out).into_pyarray(py))
}

/// Number of checks made by `footprint_valid` / `footprints_valid` since the last
/// `reset_footprint_checks` (process-wide).
#[pyfunction]
fn footprint_checks() -> u64 {
    CHECKS.load(Ordering::Relaxed)
}

/// Sets the process-wide check count to 0; returns the count before.
#[pyfunction]
fn reset_footprint_checks() -> u64 {
    CHECKS.swap(0, Ordering::Relaxed)
}

/// A footprint validity check bound to one scenario, with its own check count: the
/// callable to hand to OMPL's `setStateValidityChecker` (through a small lambda).
#[pyclass(name = "FootprintChecker", module = "apapf._core", frozen)]
struct PyFootprintChecker {
    scenario: Arc<Scenario>,
    footprint: Footprint,
    checks: AtomicU64,
}

#[pymethods]
impl PyFootprintChecker {
    #[new]
    fn new(scenario: PyRef<'_, PyScenario>) -> Self {
        let scenario = Arc::clone(&scenario.inner);
        let footprint = scenario.problem.vehicle.footprint();
        PyFootprintChecker { scenario, footprint, checks: AtomicU64::new(0) }
    }

    /// True if the footprint at `(x, y, theta)` is valid (as `footprint_valid`); counts one check.
    fn is_valid(&self, x: f64, y: f64, theta: f64) -> PyResult<bool> {
        self.checks.fetch_add(1, Ordering::Relaxed);
        valid(&self.scenario, &self.footprint, x, y, theta)
    }

    /// Checks made by this checker.
    #[getter]
    fn checks(&self) -> u64 {
        self.checks.load(Ordering::Relaxed)
    }

    /// Sets this checker's count to 0; returns the count before.
    fn reset(&self) -> u64 {
        self.checks.swap(0, Ordering::Relaxed)
    }

    fn __repr__(&self) -> String {
        format!("FootprintChecker(scenario={:?}, checks={})", self.scenario.name, self.checks())
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(footprint_valid, m)?)?;
    m.add_function(wrap_pyfunction!(footprints_valid, m)?)?;
    m.add_function(wrap_pyfunction!(footprint_checks, m)?)?;
    m.add_function(wrap_pyfunction!(reset_footprint_checks, m)?)?;
    m.add_class::<PyFootprintChecker>()?;
    Ok(())
}
