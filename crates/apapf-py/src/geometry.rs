//! Binding of the core's planar geometry helpers that the Python package needs
//! when it builds scenarios from other formats: the convex decomposition of
//! polygons with holes (CommonRoad's off-road area) and the connected components
//! of a boolean grid (the benchmark's task rules).

use apapf::geometry::{convex_parts_with_holes, Pose, Vec2};
use apapf::io::{grid_component_labels, Cell, Connectivity, GridConversion, GridLimits, OccupancyGrid};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::rrt::points_to_array;
use crate::{extract_points, invalid, type_name, without_gil};

/// Convex polygons covering the polygon `outer` ((M, 2) float64) minus the `holes`
/// (a sequence of (K, 2) float64 arrays strictly inside `outer`, disjoint), as a
/// list of (P, 2) float64 arrays in counter-clockwise order. Either ring orientation
/// is accepted. Raises `InvalidInputError` naming `outer` or `holes[i]` for a ring
/// that is not a simple polygon, a hole outside the outer ring, or overlapping rings.
#[pyfunction]
#[pyo3(signature = (outer, holes=None))]
fn convex_parts<'py>(
    py: Python<'py>,
    outer: &Bound<'py, PyAny>,
    holes: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let outer = extract_points("outer", outer)?;
    let mut rings: Vec<Vec<Vec2>> = Vec::new();
    if let Some(holes) = holes.filter(|h| !h.is_none()) {
        let items = holes
            .try_iter()
            .map_err(|_| invalid("holes", format!("must be a sequence of (K, 2) arrays, got {}", type_name(holes))))?;
        for (i, item) in items.enumerate() {
            rings.push(extract_points(&format!("holes[{i}]"), &item?)?);
        }
    }
    let parts = without_gil(py, move || convex_parts_with_holes(&outer, &rings))?;
    let out = PyList::empty(py);
    for part in &parts {
        out.append(points_to_array(py, part)?)?;
    }
    Ok(out)
}

/// Connected components of the true cells of `mask` ((H, W) bool): an (H, W) int64
/// array of labels `0, 1, ...` numbered in row-major order of each component's
/// first cell, `-1` where `mask` is false. `connectivity` 4 joins edge neighbours,
/// 8 also corner neighbours. The core's grid-to-obstacle labelling (`io::grid`).
#[pyfunction]
#[pyo3(signature = (mask, connectivity=8))]
fn grid_components<'py>(
    py: Python<'py>,
    mask: &Bound<'py, PyAny>,
    connectivity: u32,
) -> PyResult<Bound<'py, PyArray2<i64>>> {
    let connectivity = match connectivity {
        4 => Connectivity::Four,
        8 => Connectivity::Eight,
        other => return Err(invalid("connectivity", format!("must be 4 or 8, got {other}"))),
    };
    let untyped = mask
        .cast::<PyUntypedArray>()
        .map_err(|_| invalid("mask", format!("must be a numpy array of shape (H, W), got {}", type_name(mask))))?;
    let shape = untyped.shape().to_vec();
    if shape.len() != 2 {
        return Err(invalid("mask", format!("must have shape (H, W), got {shape:?}")));
    }
    let dtype = untyped.dtype();
    let arr: PyReadonlyArray2<bool> =
        mask.extract().map_err(|_| invalid("mask", format!("must have dtype bool, got {dtype}")))?;
    let (h, w) = (shape[0], shape[1]);
    if h == 0 || w == 0 {
        return Ok(Array2::<i64>::zeros((h, w)).into_pyarray(py));
    }
    GridLimits::default().check(w as u64, h as u64).map_err(|e| invalid("mask", e))?;
    let cells: Vec<Cell> = arr.as_array().iter().map(|&b| if b { Cell::Occupied } else { Cell::Free }).collect();
    let labels = without_gil(py, move || {
        // Row i of the mask is grid row i: the labelling only needs neighbours, not a metric frame.
        let grid = OccupancyGrid::new(w, h, 1.0, Pose::new(0.0, 0.0, 0.0), cells)?;
        let conv = GridConversion { connectivity, ..Default::default() };
        Ok(grid_component_labels(&grid, &conv))
    })?;
    let flat: Vec<i64> = labels.into_iter().map(|l| l.map_or(-1, i64::from)).collect();
    let a = Array2::from_shape_vec((h, w), flat)
        .map_err(|e| PyRuntimeError::new_err(format!("internal error (a bug in apapf): {e}")))?;
    Ok(a.into_pyarray(py))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(convex_parts, m)?)?;
    m.add_function(wrap_pyfunction!(grid_components, m)?)?;
    Ok(())
}
