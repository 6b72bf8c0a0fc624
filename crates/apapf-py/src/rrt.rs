//! Binding of the RRT family's drawing and experiment data: search-tree edges as
//! numpy arrays, and repeated elliptic-limit iterations (paper Fig. 6, 7).

use std::sync::Arc;

use apapf::geometry::Vec2;
use apapf::optimize::bank::PriorPathSource;
use apapf::planner::rrt::{EllipticRrtSource, LimitLength, RrtConfig};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{finite, invalid, PyScenario};

fn shape_error(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(format!("internal error (a bug in apapf): {e}"))
}

/// `(E, 2, 2)` float64 array: edge `e` runs from `[e, 0]` (parent) to `[e, 1]` (child).
pub(crate) fn edges_to_array<'py>(py: Python<'py>, edges: &[[Vec2; 2]]) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let flat: Vec<f64> = edges.iter().flat_map(|[a, b]| [a.x, a.y, b.x, b.y]).collect();
    Ok(Array3::from_shape_vec((edges.len(), 2, 2), flat).map_err(shape_error)?.into_pyarray(py))
}

/// `(M, 2)` float64 array of points.
pub(crate) fn points_to_array<'py>(py: Python<'py>, points: &[Vec2]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y]).collect();
    Ok(Array2::from_shape_vec((points.len(), 2), flat).map_err(shape_error)?.into_pyarray(py))
}

/// What one iteration hands to Python (the core's `RrtIteration` plus the best length so far).
struct IterationRecord {
    index: usize,
    major_axis: Option<f64>,
    nodes: usize,
    samples: u64,
    collision_checks: u64,
    path_length: Option<f64>,
    raw_length: Option<f64>,
    best_length: Option<f64>,
    path: Option<Vec<Vec2>>,
    raw_path: Option<Vec<Vec2>>,
    tree: Option<Vec<[Vec2; 2]>>,
}

/// Runs `iterations` RRT iterations with elliptic sampling limits (paper section III,
/// Fig. 6, 7) on `scenario` for a disc of the vehicle's half-width + `margin`, one seed.
///
/// `elliptic_limit=False` gives plain restarts (the baseline); `limit_length` is
/// `"raw"` (the tree path's length sets the next ellipse, the default) or
/// `"simplified"` (the shortcut path's length).
///
/// Returns one dict per iteration: `index`, `major_axis` (of the ellipse this
/// iteration sampled in; None for the bounds), `nodes`, `samples`, `collision_checks`,
/// `path_length` (simplified; None when no path), `raw_length`, `best_length` (the
/// shortest simplified path so far), `path`/`raw_path` ((M, 2) float64 or None),
/// `tree` ((E, 2, 2) float64 edges, None when `with_trees` is false).
#[pyfunction]
#[pyo3(signature = (scenario, iterations, seed=0, elliptic_limit=true, limit_length="raw", margin=0.0, with_trees=true))]
#[allow(clippy::too_many_arguments)]
fn elliptic_rrt_iterations<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    iterations: usize,
    seed: u64,
    elliptic_limit: bool,
    limit_length: &str,
    margin: f64,
    with_trees: bool,
) -> PyResult<Bound<'py, PyList>> {
    if iterations == 0 {
        return Err(invalid("iterations", "must be at least 1"));
    }
    let limit_length = match limit_length {
        "raw" => LimitLength::Raw,
        "simplified" => LimitLength::Simplified,
        other => return Err(invalid("limit_length", format!("must be 'raw' or 'simplified', got '{other}'"))),
    };
    let margin = finite("margin", margin)?;
    let scn = Arc::clone(&scenario.inner);
    let records = crate::stop::interruptible(py, None, move || {
        let config = RrtConfig { elliptic_limit, limit_length, margin, ..RrtConfig::default() };
        // The built-in prior-path source: one elliptic-limit iteration per call, seeded once.
        let mut source = EllipticRrtSource::for_scenario(&scn, config, seed)?;
        let (start, goal) = (scn.problem.task.start.position(), scn.problem.task.goal.position());
        let mut records = Vec::with_capacity(iterations);
        for _ in 0..iterations {
            source.next_path(&scn.world, start, goal);
            let (Some(it), Some(rrt)) = (source.last_iteration(), source.elliptic_rrt()) else {
                return Err(apapf::Error::argument(
                    "scenario",
                    "the RRT could not be set up for these bounds, start and goal",
                ));
            };
            records.push(IterationRecord {
                index: it.index,
                major_axis: it.major_axis,
                nodes: it.nodes,
                samples: it.samples,
                collision_checks: it.collision_checks,
                path_length: it.length,
                raw_length: it.raw_length,
                best_length: rrt.best_length(),
                tree: with_trees.then(|| it.tree.edges().map(|(a, b)| [a, b]).collect()),
                path: it.path.clone(),
                raw_path: it.raw_path.clone(),
            });
        }
        Ok(records)
    })?;
    let out = PyList::empty(py);
    for r in records {
        let d = PyDict::new(py);
        d.set_item("index", r.index)?;
        d.set_item("major_axis", r.major_axis)?;
        d.set_item("nodes", r.nodes)?;
        d.set_item("samples", r.samples)?;
        d.set_item("collision_checks", r.collision_checks)?;
        d.set_item("path_length", r.path_length)?;
        d.set_item("raw_length", r.raw_length)?;
        d.set_item("best_length", r.best_length)?;
        match &r.path {
            Some(p) => d.set_item("path", points_to_array(py, p)?)?,
            None => d.set_item("path", py.None())?,
        }
        match &r.raw_path {
            Some(p) => d.set_item("raw_path", points_to_array(py, p)?)?,
            None => d.set_item("raw_path", py.None())?,
        }
        match &r.tree {
            Some(t) => d.set_item("tree", edges_to_array(py, t)?)?,
            None => d.set_item("tree", py.None())?,
        }
        out.append(d)?;
    }
    Ok(out)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(elliptic_rrt_iterations, m)?)?;
    Ok(())
}
