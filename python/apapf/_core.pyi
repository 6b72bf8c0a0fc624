"""Type stubs of the compiled binding ``apapf._core`` (crates/apapf-py).

python/tests/test_stubs.py checks that every name here exists in the binary
module and vice versa."""

from collections.abc import Sequence
from os import PathLike
from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str
HISTORY_COLUMNS: list[str]
STATUS_NAMES: list[str]
PRIOR_KINDS: list[str]
MAX_TIME_S: float

class StopToken:
    def __init__(self) -> None: ...
    def stop(self) -> None: ...
    def reset(self) -> None: ...
    @property
    def is_set(self) -> bool: ...

class InvalidInputError(ValueError):
    """Invalid input: the message names the file or argument, the field and the reason."""

class Scenario:
    @property
    def name(self) -> str: ...
    @property
    def bounds(self) -> tuple[float, float, float, float]: ...
    @property
    def obstacles(self) -> list[dict[str, Any]]: ...
    @property
    def moving_count(self) -> int: ...
    def moving_at(self, t: float) -> list[dict[str, Any]]: ...
    @property
    def vehicle(self) -> dict[str, Any]: ...
    @property
    def start(self) -> tuple[float, float, float]: ...
    @property
    def goal(self) -> dict[str, Any]: ...
    def with_task(
        self,
        start: tuple[float, float, float] | None = None,
        goal: tuple[float, float] | None = None,
        heading: float | None = None,
        tolerance: float | None = None,
        heading_tolerance: float | None = None,
    ) -> Scenario: ...
    def with_vehicle(self, spec: str) -> Scenario: ...
    def to_toml(self) -> str: ...
    def to_json(self) -> str: ...
    def save(self, path: str | PathLike[str]) -> None: ...

def list_scenarios() -> list[tuple[str, str]]: ...
def is_builtin(spec: str) -> bool: ...
def load_builtin(spec: str) -> Scenario: ...
def load_scenario_file(path: str | PathLike[str]) -> Scenario: ...
def parse_scenario(text: str, format: str, origin: str = "<string>") -> Scenario: ...
def list_vehicles() -> list[tuple[str, str]]: ...
def vehicle_preset(name: str) -> dict[str, Any]: ...
def load_vehicle(spec: str) -> dict[str, Any]: ...
def list_planners() -> list[tuple[str, str]]: ...
def plan(
    scenario: Scenario,
    planner: str,
    seed: int = 0,
    time: float = 1.0,
    threads: int = 1,
    stop: StopToken | None = None,
    prior: str = "auto",
    stop_at_first: bool = False,
    target_cost: float | None = None,
) -> dict[str, Any]:
    """Keys: planner, status, status_location, status_detail (str or None), poses ((N, 4) float64), metrics (dict of the
    planner's own scoring, None without a plan), progress, solve_s,
    history ((K, 8) float64 in HISTORY_COLUMNS order for planners with an anytime curve, else None),
    tree ((E, 2, 2) float64 search-tree edges for the RRT family, else None),
    priors (the planner's prior paths, e.g. apa-apf's bank, each (M, 2) float64, shortest first; else None)."""

def evaluate(scenario: Scenario, poses: npt.NDArray[np.float64]) -> dict[str, Any]:
    """Keys: metrics (dict), evaluate_s."""

def sample_field(
    scenario: Scenario, nx: int = 40, ny: int = 40, prior: npt.NDArray[np.float64] | None = None
) -> dict[str, npt.NDArray[Any]]:
    """Keys: xs, ys, attractive, repulsive, directive ((ny, nx, 2)), free ((ny, nx) bool)."""

# --- rrt ---
def elliptic_rrt_iterations(
    scenario: Scenario,
    iterations: int,
    seed: int = 0,
    elliptic_limit: bool = True,
    limit_length: str = "raw",
    margin: float = 0.0,
    with_trees: bool = True,
) -> list[dict[str, Any]]:
    """One dict per iteration: index, major_axis (None: whole bounds), nodes, samples, collision_checks,
    path_length, raw_length, best_length (None without a path), path / raw_path ((M, 2) float64 or None),
    tree ((E, 2, 2) float64 edges, or None without with_trees)."""

# --- experiments ---
def sample_anytime(
    scenario: Scenario,
    planner: str,
    times: list[float],
    seed: int = 0,
    threads: int = 1,
    margin: float | None = None,
) -> list[dict[str, Any]]:
    """One dict per time: time_s, elapsed_s, status, poses ((N, 4) float64), progress."""

def time_to_first_solution(
    scenario: Scenario,
    planner: str,
    seed: int = 0,
    max_time: float = 10.0,
    threads: int = 1,
    margin: float | None = None,
    prior: str = "rrt",
) -> dict[str, Any]:
    """Keys: status, solved, solve_s, poses ((N, 4) float64), progress."""

def rrt_prior_path(scenario: Scenario, seed: int = 0, margin: float = 1.0) -> dict[str, Any]:
    """Keys: raw_path, path ((K, 2) float64 or None), raw_length, length, nodes, samples."""

def apa_apf_result(
    scenario: Scenario, seed: int = 0, time: float = 1.0, threads: int = 1, prior_seed: int | None = None
) -> dict[str, Any]:
    """Keys: status, poses ((N, 4) float64), prior ((M, 2) or None), prior_length, weights, metrics, progress."""

# --- background ---
class AnytimePlanner:
    def __init__(
        self, scenario: Scenario, planner: str = "apa-apf", seed: int = 0, threads: int = 1, prior: str = "auto"
    ) -> None: ...
    @property
    def planner(self) -> str: ...
    @property
    def seed(self) -> int: ...
    def start(self, time: float | None = None) -> None: ...
    def best(self) -> dict[str, Any] | None:
        """Keys: planner, status, status_location, poses ((N, 4) float64), metrics, progress,
        solve_s, evaluate_s, running. None before the first plan."""
    def progress(self) -> dict[str, float]: ...
    def priors(self) -> list[npt.NDArray[np.float64]]:
        """The prior paths after the latest slice (apa-apf's bank, shortest first), each (M, 2) float64."""
    @property
    def running(self) -> bool: ...
    @property
    def status(self) -> str | None: ...
    @property
    def elapsed(self) -> float: ...
    @property
    def error(self) -> str | None: ...
    def update(self, event: str) -> None: ...
    @property
    def obstacles(self) -> list[dict[str, Any]]: ...
    def stop(self) -> None: ...
    def wait(self, timeout: float | None = None) -> bool: ...
    def join(self) -> dict[str, Any] | None: ...

# --- dynamic ---
def replanning_trials(
    scenario: Scenario,
    trials: int = 20,
    seed: int = 0,
    warm_generations: int = 1,
    threads: int = 1,
    population: int = 200,
    first_trial: int = 0,
) -> list[dict[str, Any]]: ...

# --- maps ---
DEFAULT_MOVINGAI_RESOLUTION: float

class GridMap:
    @property
    def kind(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def resolution(self) -> float: ...
    @property
    def bounds(self) -> tuple[float, float, float, float]: ...
    @property
    def unknown(self) -> str: ...
    @property
    def obstacle_count(self) -> int: ...
    def cell_counts(self) -> dict[str, int]: ...
    @property
    def timing(self) -> tuple[float, float]:
        """(load_s, world_s): parse time and grid-to-world time in seconds."""
    def task_scenario(self, task: dict[str, Any], vehicle: str = "paper-car", name: str | None = None) -> Scenario: ...
    def scenario(
        self,
        start: tuple[float, float, float],
        goal: tuple[float, float],
        vehicle: str = "small-robot",
        tolerance: float | None = None,
        name: str | None = None,
    ) -> Scenario: ...

def load_movingai_map(path: str | PathLike[str], resolution: float = 2.0) -> GridMap: ...
def load_ros_map(path: str | PathLike[str], unknown: str = "blocked") -> GridMap: ...
def load_movingai_scen(path: str | PathLike[str]) -> list[dict[str, Any]]:
    """Keys: index, bucket, map, width, height, start (x, y), goal (x, y), optimal_length."""

# --- validity ---
def footprint_valid(scenario: Scenario, x: float, y: float, theta: float) -> bool: ...
def footprints_valid(scenario: Scenario, poses: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]: ...
def footprint_checks() -> int: ...
def convex_parts(
    outer: npt.NDArray[np.float64], holes: Sequence[npt.NDArray[np.float64]] | None = None
) -> list[npt.NDArray[np.float64]]:
    """Convex (P, 2) polygons (counter-clockwise) covering ``outer`` minus the ``holes``."""

def grid_components(mask: npt.NDArray[np.bool_], connectivity: int = 8) -> npt.NDArray[np.int64]:
    """(H, W) labels of the connected true cells (row-major first-cell order), -1 elsewhere."""

def reset_footprint_checks() -> int: ...

class FootprintChecker:
    def __init__(self, scenario: Scenario) -> None: ...
    def is_valid(self, x: float, y: float, theta: float) -> bool: ...
    @property
    def checks(self) -> int: ...
    def reset(self) -> int: ...

# --- sim ---
def simulate(
    scenario: str | Scenario,
    seed: int = 0,
    cycle_s: float = 0.2,
    generations: int = 2,
    wall_clock: float | None = None,
    sensor_range: float = 25.0,
    sensor_fov: float = 2.1,
    sensor_occlusion: bool = True,
    max_time: float = 300.0,
    stuck_cycles: int = 25,
    population: int = 40,
    record_timing: bool = True,
    plan_spacing: float = 2.0,
    script: str | None = None,
    stop: StopToken | None = None,
    prior: str = "auto",
) -> str:
    """The SimLog (sim.json) as JSON text."""

def list_sim_scenarios() -> list[tuple[str, str]]: ...
