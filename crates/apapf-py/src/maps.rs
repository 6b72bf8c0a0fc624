//! Binding of the map importers (`apapf::io`): MovingAI `.map` / `.scen` and ROS
//! map_server YAML + PGM. A loaded map keeps its grid and its world, so planning many
//! tasks on it converts the grid to obstacles once (`movingai_task_scenario`).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use apapf::geometry::Pose;
use apapf::io::{self, GridConversion, OccupancyGrid, ScenTask, UnknownCells};
use apapf::scenario::{GoalRegion, Scenario, Task};
use apapf::world::World;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{finite, invalid, without_gil, PyScenario};

/// A map loaded once: its occupancy grid and the world built from it (one obstacle per
/// connected component of blocked cells).
#[pyclass(name = "GridMap", module = "apapf._core", frozen)]
pub(crate) struct PyGridMap {
    grid: Arc<OccupancyGrid>,
    world: Arc<World>,
    kind: &'static str,
    path: String,
    unknown: UnknownCells,
    load_s: f64,
    world_s: f64,
}

fn unknown_policy(text: &str) -> PyResult<UnknownCells> {
    match text {
        "blocked" => Ok(UnknownCells::Blocked),
        "free" => Ok(UnknownCells::Free),
        other => Err(invalid("unknown", format!("must be 'blocked' or 'free', got '{other}'"))),
    }
}

fn map_name(path: &str) -> String {
    std::path::Path::new(path).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "map".into())
}

/// Loads the grid with `load`, then converts it to a world, timing both.
fn load_grid_map(
    py: Python<'_>,
    path: PathBuf,
    kind: &'static str,
    unknown: UnknownCells,
    load: impl FnOnce(&std::path::Path) -> apapf::Result<OccupancyGrid> + Send,
) -> PyResult<PyGridMap> {
    let name = path.display().to_string();
    let (grid, world, load_s, world_s) = without_gil(py, move || {
        let t0 = Instant::now();
        let grid = load(&path)?;
        let t1 = Instant::now();
        let conv = GridConversion { unknown, ..Default::default() };
        let world = io::grid_world(&grid, &conv).map_err(|e| e.in_source(path.display().to_string()))?;
        Ok((grid, world, (t1 - t0).as_secs_f64(), t1.elapsed().as_secs_f64()))
    })?;
    Ok(PyGridMap { grid: Arc::new(grid), world: Arc::new(world), kind, path: name, unknown, load_s, world_s })
}

/// Loads a MovingAI `.map` at `resolution` metres per cell (bottom-left origin).
#[pyfunction]
#[pyo3(signature = (path, resolution=io::DEFAULT_MOVINGAI_RESOLUTION))]
fn load_movingai_map(py: Python<'_>, path: PathBuf, resolution: f64) -> PyResult<PyGridMap> {
    finite("resolution", resolution)?;
    load_grid_map(py, path, "movingai", UnknownCells::Blocked, move |p| io::load_movingai_map(p, resolution))
}

/// Loads a ROS map_server map (YAML + PGM); `unknown` is `"blocked"` (default) or `"free"`.
#[pyfunction]
#[pyo3(signature = (path, unknown="blocked"))]
fn load_ros_map(py: Python<'_>, path: PathBuf, unknown: &str) -> PyResult<PyGridMap> {
    let unknown = unknown_policy(unknown)?;
    load_grid_map(py, path, "ros", unknown, io::load_ros_map)
}

fn task_to_dict<'py>(py: Python<'py>, index: usize, t: &ScenTask) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", index)?;
    d.set_item("bucket", t.bucket)?;
    d.set_item("map", &t.map)?;
    d.set_item("width", t.map_width)?;
    d.set_item("height", t.map_height)?;
    d.set_item("start", (t.start[0], t.start[1]))?;
    d.set_item("goal", (t.goal[0], t.goal[1]))?;
    d.set_item("optimal_length", t.optimal_length)?;
    Ok(d)
}

/// Reads a MovingAI `.scen` file: one dict per task, in file order, with keys
/// `index` (0-based), `bucket`, `map`, `width`, `height`, `start` (x, y), `goal` (x, y)
/// (cells, y from the top) and `optimal_length` (cells).
#[pyfunction]
fn load_movingai_scen<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyList>> {
    let tasks = without_gil(py, move || io::load_movingai_scen(&path))?;
    let list = PyList::empty(py);
    for (i, t) in tasks.iter().enumerate() {
        list.append(task_to_dict(py, i, t)?)?;
    }
    Ok(list)
}

fn required<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?.ok_or_else(|| invalid("task", format!("missing key '{key}'")))
}

fn task_from_dict(d: &Bound<'_, PyDict>) -> PyResult<ScenTask> {
    let cell = |key: &str| -> PyResult<[usize; 2]> {
        let (x, y): (usize, usize) = required(d, key)?
            .extract()
            .map_err(|_| invalid("task", format!("'{key}' must be a pair of non-negative integers (x, y)")))?;
        Ok([x, y])
    };
    let int = |key: &str| -> PyResult<usize> {
        required(d, key)?.extract().map_err(|_| invalid("task", format!("'{key}' must be a non-negative integer")))
    };
    Ok(ScenTask {
        bucket: int("bucket")? as u32,
        map: d.get_item("map")?.map(|m| m.extract::<String>()).transpose()?.unwrap_or_default(),
        map_width: int("width")?,
        map_height: int("height")?,
        start: cell("start")?,
        goal: cell("goal")?,
        optimal_length: d.get_item("optimal_length")?.map(|v| v.extract::<f64>()).transpose()?.unwrap_or(0.0),
    })
}

#[pymethods]
impl PyGridMap {
    /// `"movingai"` or `"ros"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind
    }

    #[getter]
    fn path(&self) -> String {
        self.path.clone()
    }

    #[getter]
    fn width(&self) -> usize {
        self.grid.width()
    }

    #[getter]
    fn height(&self) -> usize {
        self.grid.height()
    }

    /// Metres per cell.
    #[getter]
    fn resolution(&self) -> f64 {
        self.grid.resolution()
    }

    /// `(min_x, min_y, max_x, max_y)` of the world (the grid's extent), metres.
    #[getter]
    fn bounds(&self) -> (f64, f64, f64, f64) {
        let b = self.world.bounds();
        (b.min[0], b.min[1], b.max[0], b.max[1])
    }

    /// `"blocked"` or `"free"`: how unknown cells became obstacles.
    #[getter]
    fn unknown(&self) -> &'static str {
        match self.unknown {
            UnknownCells::Blocked => "blocked",
            UnknownCells::Free => "free",
        }
    }

    #[getter]
    fn obstacle_count(&self) -> usize {
        self.world.obstacles().len()
    }

    /// Cell counts `{"free", "occupied", "unknown"}`.
    fn cell_counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("free", self.grid.count(io::Cell::Free))?;
        d.set_item("occupied", self.grid.count(io::Cell::Occupied))?;
        d.set_item("unknown", self.grid.count(io::Cell::Unknown))?;
        Ok(d)
    }

    /// Seconds spent reading + parsing the file (`load_s`) and building the world
    /// (`world_s`: components, shapes, index).
    #[getter]
    fn timing(&self) -> (f64, f64) {
        (self.load_s, self.world_s)
    }

    /// The scenario of one `.scen` task (a dict from `load_movingai_scen`) on this map:
    /// start and goal at cell centres, start heading chosen by the core
    /// (`io::choose_start_heading`), goal tolerance `max(2 cells, length / 2)`.
    #[pyo3(signature = (task, vehicle="paper-car", name=None))]
    fn task_scenario(
        &self,
        py: Python<'_>,
        task: &Bound<'_, PyDict>,
        vehicle: &str,
        name: Option<String>,
    ) -> PyResult<PyScenario> {
        let task = task_from_dict(task)?;
        let vehicle = vehicle.to_string();
        let vehicle = without_gil(py, move || io::load_vehicle(&vehicle))?;
        let name = name.unwrap_or_else(|| {
            format!(
                "{} bucket {} ({},{})->({},{})",
                map_name(&self.path),
                task.bucket,
                task.start[0],
                task.start[1],
                task.goal[0],
                task.goal[1]
            )
        });
        let (grid, world, source) = (Arc::clone(&self.grid), Arc::clone(&self.world), self.path.clone());
        without_gil(py, move || {
            io::movingai_task_scenario(&name, &grid, &world, &task, &vehicle).map_err(|e| e.in_source(source))
        })
        .map(PyScenario::wrap)
    }

    /// A scenario on this map from an explicit start `(x, y, theta)` and goal `(x, y)`
    /// (metres, world frame); `tolerance` defaults to `max(2 cells, length / 2)`.
    #[pyo3(signature = (start, goal, vehicle="small-robot", tolerance=None, name=None))]
    fn scenario(
        &self,
        py: Python<'_>,
        start: (f64, f64, f64),
        goal: (f64, f64),
        vehicle: &str,
        tolerance: Option<f64>,
        name: Option<String>,
    ) -> PyResult<PyScenario> {
        for (field, v) in
            [("start", start.0), ("start", start.1), ("start", start.2), ("goal", goal.0), ("goal", goal.1)]
        {
            finite(field, v)?;
        }
        let vehicle = vehicle.to_string();
        let vehicle = without_gil(py, move || io::load_vehicle(&vehicle))?;
        let tolerance = match tolerance {
            Some(t) if !(t.is_finite() && t > 0.0) => {
                return Err(invalid("tolerance", format!("must be a positive number, got {t}")))
            }
            Some(t) => t,
            None => io::movingai_goal_tolerance(self.grid.resolution(), &vehicle),
        };
        let name = name.unwrap_or_else(|| map_name(&self.path));
        let (world, source) = (Arc::clone(&self.world), self.path.clone());
        without_gil(py, move || {
            let task = Task {
                start: Pose::new(start.0, start.1, start.2),
                goal: GoalRegion::point(goal.0, goal.1, tolerance),
            };
            Scenario::new(name, (*world).clone(), vehicle, task).map_err(|e| e.in_source(source))
        })
        .map(PyScenario::wrap)
    }

    fn __repr__(&self) -> String {
        format!(
            "GridMap({} map {}, {} x {} cells at {} m, {} obstacles)",
            self.kind,
            self.path,
            self.grid.width(),
            self.grid.height(),
            self.grid.resolution(),
            self.world.obstacles().len()
        )
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DEFAULT_MOVINGAI_RESOLUTION", io::DEFAULT_MOVINGAI_RESOLUTION)?;
    m.add_class::<PyGridMap>()?;
    m.add_function(wrap_pyfunction!(load_movingai_map, m)?)?;
    m.add_function(wrap_pyfunction!(load_ros_map, m)?)?;
    m.add_function(wrap_pyfunction!(load_movingai_scen, m)?)?;
    Ok(())
}
