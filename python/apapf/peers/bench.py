"""``apapf bench peers``: our planners and OMPL's on the same tasks, with the same
footprint validity check, the same time budget and the same evaluator.

Suites (``--suite``; ``--runs N`` = tasks in the suite; every planner runs once per
task, seeded with the task's position ``0 .. N-1`` in the suite). Map files come
from ``--data`` (default ``$APAPF_DATA``, else ``../shared/data`` next to the
repository). No rule looks at any planner's result.

- ``paper-city``: the built-in map (paper car) with seeds ``0 .. N-1``.
- ``movingai``: the street maps :data:`MOVINGAI_MAPS` at :data:`MOVINGAI_RESOLUTION`
  = 2 m per cell (a 256-cell map is 512 m wide; streets are a few cells wide) with
  the paper car (5 m x 2.5 m). The N tasks are spread over the maps in order
  (:func:`tasks_per_map`: ``N // maps`` each, one more on the first ``N % maps``).
  Per map the fixed sample of ``python/tests/test_real_maps.py`` (docs/benchmarks.md,
  Real maps; :func:`apapf.batch.fixed_sample`): for each of ``n`` evenly spaced
  buckets ``round(i * top / (n - 1))`` (one task: the middle bucket), the first task
  in ``.scen`` file order that qualifies: its scenario builds (the car fits at the
  start at some heading; start and goal cells free) and the car fits somewhere in
  the goal region (:func:`goal_region_fits`). With 10 tasks per map it is the
  test's buildable sample; the goal check changes no sample of Boston and none of
  Paris up to 31 tasks (it drops Paris task 1050, bucket 105). Bucket 0 tasks are
  short (optimal length < 4 cells; the goal tolerance is 4 m).
- ``ros``: the ROS maps :data:`ROS_MAPS` (their own resolution; unknown cells
  blocked) with the small robot (0.5 m x 0.4 m), N spread as above. ROS maps have
  no task files; the rule (:func:`ros_endpoints`, :func:`ros_task`): a lattice of
  points spaced half the robot's width over the map; a point is *passable* when the
  robot's footprint is valid there at one of :data:`TASK_HEADINGS` headings, and an
  *endpoint* when it is valid at all of them (room to turn: clearance ~ the robot's
  circumradius). Passable points form components (4-neighbour); endpoints are
  those of the largest component. Task ``k`` of a map draws start and goal
  uniformly among the endpoints with ``numpy.random.default_rng(k)`` until their
  straight distance is at least ``min(ROS_MIN_DISTANCE_M = 10 m, half the diagonal
  of the endpoints' bounding box)``; the start heading is the checked heading
  nearest to the goal direction; the goal tolerance is the map default
  (``max(2 cells, length / 2)``).

Tasks are :class:`SuiteTask` values (picklable: the executors ship them to
:func:`run_one`, which builds the scenario in the worker; maps are cached per
process by :func:`apapf.maps.load_map`). In ``results.csv`` ``task`` names the
task (``paper-city:seed=3``, ``Boston_0_256.map:task=17`` = 0-based task number
of the ``.scen`` file, ``warehouse.yaml:task=2`` = task ``k`` of the ROS rule),
with ``map``, ``task_index`` and the start and goal in separate columns.

Per run (one row of ``results.csv``):

- ``solved``: the final plan is valid by :func:`apapf.evaluate` -- collision free,
  reaches the goal region, drivable (curvature within the vehicle's limit).
- ``shapely_collision_free``: the independent check of :mod:`apapf.check` on the
  plan densified to 0.25 m (empty if shapely is missing).
- ``first_valid_s``: time of the first plan valid by the evaluator. Ours: APA-APF's
  ``time to first solution`` progress value (its own clock inside ``solve``; it only
  ever takes plans that are valid and drivable by the evaluator; the thread start,
  ~0.1 ms, is not included); the others are polled every ``POLL_S`` through
  :class:`apapf.AnytimePlanner` and each new best plan is scored. OMPL: the time of
  its first exact solution if that solution is valid, else the first fixed time (or
  the end) whose solution is (see :mod:`apapf.peers.ompl_adapter`).
- final ``cost, length, min_clearance, mean_clearance, smoothness, safety,
  max_curvature``, and ``cost_at_<t>s``, ``length_at_<t>s``,
  ``min_clearance_at_<t>s``, ``smoothness_at_<t>s`` of the plan held at each fixed
  time ``t`` of :data:`SNAPSHOT_TIMES` (0.1, 0.5, 1 and 5 s; valid plans only, and
  empty for times past the budget).
- OMPL checks motions every :func:`motion_check_step` (the evaluator's resampling
  step), so it sees what the evaluator sees.
- ``validity_checks``: ours, the planner's ``collision checks`` progress value
  (footprint checks for APA-APF and naive APF; disc and segment checks for the RRT
  family, which plan prior paths for a disc); OMPL, calls of its validity callback.
  ``s_per_check`` = wall time / checks (everything the planner did, per check);
  ``callback_s_per_check`` (OMPL) = time inside the Python callback per call.
- ``cusps``: direction reversals in the plan (Reeds-Shepp may reverse; our
  evaluator scores every pose pair as forward driving, so a reversal reads as a kink).

Outputs in ``--out``: ``results.csv``, ``summary.md`` (per planner: success rate,
median time to first valid plan, median final cost, median cost at 1 s, checks;
then the head-to-head line of :func:`head_to_head`), and ``<suite>.log`` in OMPL's
benchmark log format (one experiment, every planner, one run per task, with
progress blocks), which ``ompl_benchmark_statistics.py`` (shipped in the ``ompl``
wheel as ``ompl.tools.readBenchmarkLog``) loads into SQLite.

Head to head (:func:`head_to_head`, the issue's targets): the *best OMPL planner* of
the run is the OMPL planner with the highest success rate; ties go to the lower
median time to first valid plan (undefined counts as infinite), then the name.
Over the tasks where both it and APA-APF ran, APA-APF *wins* a task when its cost at
1 s is <= that planner's, or it has a valid plan at 1 s and the OMPL planner has
none; it loses otherwise, including when neither has one (counted apart). Also the
ratio of APA-APF's median time to first valid plan to that planner's.
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import platform
import socket
import statistics
import time as _time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

import apapf

from .. import batch, maps
from .._atomic import write_text_atomic
from ..experiments._runs import csv_text, out_dir, positive

NAME = "peers"
HELP = "APA-APF, naive APF, our RRT family and OMPL's planners on the same tasks (results.csv, summary.md, OMPL .log)"

OUR_PLANNERS: tuple[str, ...] = ("apa-apf", "naive-apf", "rrt", "rrt-star", "informed-rrt-star")
SUITES: tuple[str, ...] = ("paper-city", "movingai", "ros")
SNAPSHOT_TIMES: tuple[float, ...] = (0.1, 0.5, 1.0, 5.0)
#: Metrics recorded for the plan held at each of SNAPSHOT_TIMES (empty past the budget).
SNAPSHOT_METRICS: tuple[str, ...] = ("cost", "length", "min_clearance", "smoothness")
#: Polling interval of our planners' best plan (s).
POLL_S = 0.005

#: MovingAI suite: street maps (in ``<data>/movingai``, each with its ``.scen``), scale and vehicle.
MOVINGAI_MAPS: tuple[str, ...] = ("Boston_0_256.map", "Paris_1_256.map")
MOVINGAI_RESOLUTION = 2.0
MOVINGAI_VEHICLE = "paper-car"
#: ROS suite: map_server maps (in ``<data>/rosmaps``) and vehicle.
ROS_MAPS: tuple[str, ...] = ("turtlebot3_world.yaml", "willow-2010-02-18-0.10.yaml", "warehouse.yaml")
ROS_VEHICLE = "small-robot"
#: Headings ``-pi + 2 pi k / TASK_HEADINGS`` at which the task rules check the footprint.
TASK_HEADINGS = 16
#: ROS tasks: wanted straight start-goal distance (m), capped by the map's size.
ROS_MIN_DISTANCE_M = 10.0
#: Draws of a ROS task's start-goal pair before giving up.
ROS_DRAWS = 10_000
#: Random poses tried to find one where the vehicle fits (the probe scenario).
PROBE_TRIES = 100_000
REPO = Path(__file__).resolve().parents[3]

COLUMNS: tuple[str, ...] = (
    "suite",
    "task",
    "map",
    "task_index",
    "seed",
    "planner",
    "library",
    "space",
    "budget_s",
    "solved",
    "collision_free",
    "reaches_goal",
    "drivable",
    "shapely_collision_free",
    "first_valid_s",
    "first_solution_s",
    "wall_s",
    "cost",
    "length",
    "min_clearance",
    "mean_clearance",
    "smoothness",
    "safety",
    "max_curvature",
    *(f"{m}_at_{t:g}s" for t in SNAPSHOT_TIMES for m in SNAPSHOT_METRICS),
    "validity_checks",
    "s_per_check",
    "callback_s_per_check",
    "cusps",
    "poses",
    "status",
    "start_x",
    "start_y",
    "start_theta",
    "goal_x",
    "goal_y",
    "goal_tolerance",
)


def all_planners() -> list[str]:
    from .ompl_adapter import OMPL_PLANNERS, SPACES

    return [*OUR_PLANNERS, *(f"ompl-{p}-{s}" for p in OMPL_PLANNERS for s in SPACES)]


def default_data_dir() -> Path:
    """``$APAPF_DATA``, else ``shared/data`` beside the repository."""
    return Path(os.environ.get("APAPF_DATA") or REPO.parent / "shared" / "data")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--suite",
        default="paper-city",
        choices=SUITES,
        help="task suite: paper-city (seeds 0..runs-1, default), movingai (Boston/Paris street maps, "
        "2 m/cell, paper car), ros (ROS maps, small robot)",
    )
    p.add_argument("--time", type=float, default=2.0, help="budget per run in seconds, every planner (default 2)")
    p.add_argument("--runs", type=int, default=3, help="tasks in the suite, spread over its maps (default 3)")
    p.add_argument(
        "--planners",
        default="all",
        help="comma-separated planners: ours (" + ", ".join(OUR_PLANNERS) + ") and "
        "ompl-<RRTConnect|RRTstar|InformedRRTstar|BITstar>-<reeds-shepp|dubins>; 'all' (default), "
        "'ours' or 'ompl'",
    )
    p.add_argument("--threads", type=int, default=1, help="APA-APF worker threads (default 1: OMPL runs on one)")
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="runs at once with --executor local (default 1: in this process, one after another)",
    )
    p.add_argument(
        "--executor",
        default="local",
        metavar="local|tcp://HOST:PORT",
        help="where runs execute: local (default) or a Dask scheduler address (needs the `dask` extra)",
    )
    p.add_argument(
        "--data",
        default=None,
        metavar="DIR",
        help="map data folder with movingai/ and rosmaps/ (default $APAPF_DATA, else ../shared/data "
        "next to the repository)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")


def parse_planners(text: str) -> list[str]:
    known = all_planners()
    out: list[str] = []
    for item in (s.strip() for s in text.split(",")):
        if not item:
            continue
        if item == "all":
            out += known
        elif item == "ours":
            out += list(OUR_PLANNERS)
        elif item == "ompl":
            out += [p for p in known if p.startswith("ompl-")]
        elif item in known:
            out.append(item)
        else:
            raise ValueError(f"--planners: unknown planner {item!r}; known: {', '.join(known)}")
    if not out:
        raise ValueError("--planners: name at least one planner")
    return list(dict.fromkeys(out))


# --- Suites: the task rules (none looks at a planner's result) ---


@dataclass(frozen=True)
class SuiteTask:
    """One task of a suite. Picklable: the executors ship it to :func:`run_one`,
    which builds the scenario with :meth:`scenario` in the worker."""

    suite: str
    #: ``"paper-city"`` or the map's file name.
    map: str
    #: paper-city: the seed; movingai: the 0-based task number in the ``.scen`` file;
    #: ros: ``k`` of :func:`ros_task` on this map.
    index: int
    #: The planners' seed: the task's position in the suite.
    seed: int
    path: str = ""
    scen: str = ""
    start: tuple[float, float, float] | None = None
    goal: tuple[float, float] | None = None

    @property
    def id(self) -> str:
        """``paper-city:seed=3``, ``Boston_0_256.map:task=17``, ``warehouse.yaml:task=2``."""
        if self.suite == "paper-city":
            return f"paper-city:seed={self.index}"
        return f"{self.map}:task={self.index}"

    def scenario(self) -> apapf.Scenario:
        if self.suite == "paper-city":
            return apapf.load_scenario(self.id)
        if self.suite == "movingai":
            return maps.map_scenario(
                self.path, resolution=MOVINGAI_RESOLUTION, scen=self.scen, task=self.index, vehicle=MOVINGAI_VEHICLE
            )
        return maps.map_scenario(self.path, start=self.start, goal=self.goal, vehicle=ROS_VEHICLE)


def tasks_per_map(runs: int, maps_in_suite: int) -> list[int]:
    """``runs`` tasks over the maps in order: ``runs // maps`` each, one more on the
    first ``runs % maps``."""
    return [runs // maps_in_suite + (i < runs % maps_in_suite) for i in range(maps_in_suite)]


def suite_tasks(suite: str, runs: int, data: str | os.PathLike[str] | None = None) -> list[SuiteTask]:
    """The suite's ``runs`` tasks (rules in the module doc), map by map."""
    if suite not in SUITES:
        raise ValueError(f"--suite: unknown suite {suite!r}; known: {', '.join(SUITES)}")
    if runs < 1:
        raise ValueError(f"--runs: must be at least 1, got {runs}")
    if suite == "paper-city":
        return [SuiteTask("paper-city", "paper-city", i, i) for i in range(runs)]
    folder = Path(data) if data is not None else default_data_dir()
    items = movingai_tasks(folder, runs) if suite == "movingai" else ros_tasks(folder, runs)
    return [SuiteTask(suite=suite, seed=i, **item) for i, item in enumerate(items)]


def _data_file(path: Path) -> str:
    if not path.is_file():
        raise ValueError(f"--data: {path} not found (the suite's map data: set APAPF_DATA or give --data DIR)")
    return str(path.resolve())  # absolute: workers elsewhere (Dask) open it too


def _suite_maps(names: Sequence[str], runs: int, folder: Path) -> list[tuple[str, int, str]]:
    """``(file name, tasks, path)`` of each map that gets tasks (:func:`tasks_per_map`)."""
    return [(n, c, _data_file(folder / n)) for n, c in zip(names, tasks_per_map(runs, len(names))) if c]


def movingai_tasks(data: Path, runs: int) -> list[dict[str, Any]]:
    """The MovingAI suite's tasks (fields of :class:`SuiteTask`), map by map."""
    items: list[dict[str, Any]] = []
    for name, count, path in _suite_maps(MOVINGAI_MAPS, runs, data / "movingai"):
        scen = _data_file(data / "movingai" / f"{name}.scen")
        grid = maps.load_map(path, resolution=MOVINGAI_RESOLUTION)
        tasks = maps.load_scen(scen)
        top = max(t["bucket"] for t in tasks)
        if count > top + 1:
            raise ValueError(f"--runs: {name} would need {count} tasks but its .scen file has {top + 1} buckets")
        sample = batch.fixed_sample(tasks, count, functools.partial(_movingai_qualifies, grid))
        if len(sample) < count:
            raise ValueError(
                f"--runs: only {len(sample)} of the {count} sampled buckets of {name} hold a task the paper car fits"
            )
        items += [{"map": name, "index": t["index"], "path": path, "scen": scen} for t in sample]
    return items


def _movingai_qualifies(grid: maps.GridMap, task: dict[str, Any]) -> bool:
    try:
        scn = grid.task_scenario(task, MOVINGAI_VEHICLE)
    except apapf.InvalidInputError:  # the car fits at the start at no heading, or a blocked cell
        return False
    return goal_region_fits(scn)


def task_headings() -> np.ndarray:
    return -math.pi + 2 * math.pi * np.arange(TASK_HEADINGS) / TASK_HEADINGS


def heading_fits(scn: apapf.Scenario, points: np.ndarray) -> np.ndarray:
    """``(len(points), TASK_HEADINGS)``: is the vehicle's footprint valid at each
    point and heading (the core's check, ``World::collides``; bounds count as walls)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    th = task_headings()
    poses = np.column_stack([np.repeat(points, len(th), axis=0), np.tile(th, len(points))])
    return apapf._core.footprints_valid(scn._inner, poses).reshape(len(points), len(th))


def goal_region_fits(scn: apapf.Scenario, steps: int = 8) -> bool:
    """True when the vehicle fits at some pose of the goal region: a lattice of
    ``2 * steps + 1`` points per axis over the tolerance disc, every checked heading."""
    goal = scn.goal
    r = float(goal["tolerance"])
    offsets = np.linspace(-r, r, 2 * steps + 1)
    dx, dy = np.meshgrid(offsets, offsets)
    inside = dx**2 + dy**2 <= r * r + 1e-12
    points = np.column_stack([dx[inside] + goal["x"], dy[inside] + goal["y"]])
    return bool(heading_fits(scn, points).any())


def _probe_scenario(grid: maps.GridMap, vehicle: str) -> apapf.Scenario:
    """A scenario on the map (its start at the first of seeded random poses where
    the vehicle fits): only its world is used, to run footprint checks."""
    rng = np.random.default_rng(0)
    x0, y0, x1, y1 = grid.bounds
    for _ in range(PROBE_TRIES):
        x, y = (float(v) for v in rng.uniform((x0, y0), (x1, y1)))
        try:
            return grid.scenario((x, y, 0.0), (x, y), vehicle)
        except apapf.InvalidInputError:  # the vehicle does not fit there
            continue
    raise ValueError(f"{grid.path}: the {vehicle} fits at none of {PROBE_TRIES} random poses")


def _components(mask: np.ndarray) -> np.ndarray:
    """4-neighbour connected components of ``mask``: labels ``0, 1, ...`` in
    row-major order of their first cell, ``-1`` outside."""
    labels = np.full(mask.shape, -1, dtype=np.int64)
    rows, cols = mask.shape
    label = 0
    for i, j in zip(*np.nonzero(mask)):
        if labels[i, j] >= 0:
            continue
        labels[i, j] = label
        queue = deque([(i, j)])
        while queue:
            a, b = queue.popleft()
            for u, v in ((a + 1, b), (a - 1, b), (a, b + 1), (a, b - 1)):
                if 0 <= u < rows and 0 <= v < cols and mask[u, v] and labels[u, v] < 0:
                    labels[u, v] = label
                    queue.append((u, v))
        label += 1
    return labels


def ros_endpoints(grid: maps.GridMap, vehicle: str = ROS_VEHICLE) -> tuple[np.ndarray, float]:
    """``(endpoints (K, 2), minimum start-goal distance)`` of the ROS task rule (module doc)."""
    probe = _probe_scenario(grid, vehicle)
    spacing = float(probe.vehicle["width"]) / 2
    x0, y0, x1, y1 = grid.bounds
    # Rounded to the micrometre so tasks print cleanly (checked where they are).
    xs = np.round(x0 + spacing * (0.5 + np.arange(int((x1 - x0) / spacing))), 6)
    ys = np.round(y0 + spacing * (0.5 + np.arange(int((y1 - y0) / spacing))), 6)
    gx, gy = np.meshgrid(xs, ys)
    fits = heading_fits(probe, np.column_stack([gx.ravel(), gy.ravel()])).sum(axis=1).reshape(gx.shape)
    labels = _components(fits > 0)
    if labels.max() < 0:
        raise ValueError(f"{grid.path}: the {vehicle} fits at no lattice point")
    largest = int(np.argmax(np.bincount(labels[labels >= 0])))
    chosen = (fits == TASK_HEADINGS) & (labels == largest)
    points = np.column_stack([gx[chosen], gy[chosen]])
    if len(points) < 2:
        raise ValueError(f"{grid.path}: fewer than 2 points where the {vehicle} fits at every heading")
    diagonal = float(np.hypot(*(points.max(axis=0) - points.min(axis=0))))
    return points, min(ROS_MIN_DISTANCE_M, diagonal / 2)


def ros_task(points: np.ndarray, min_distance: float, k: int) -> tuple[tuple[float, float, float], tuple[float, float]]:
    """Task ``k``: ``(start (x, y, theta), goal (x, y))`` drawn with ``default_rng(k)``."""
    rng = np.random.default_rng(k)
    for _ in range(ROS_DRAWS):
        i, j = (int(v) for v in rng.integers(len(points), size=2))
        dx, dy = points[j] - points[i]
        if math.hypot(dx, dy) >= min_distance:
            step = 2 * math.pi / TASK_HEADINGS
            heading = float(task_headings()[round((math.atan2(dy, dx) + math.pi) / step) % TASK_HEADINGS])
            return (float(points[i, 0]), float(points[i, 1]), heading), (float(points[j, 0]), float(points[j, 1]))
    raise ValueError(f"no start-goal pair {min_distance:g} m apart in {ROS_DRAWS} draws")


def ros_tasks(data: Path, runs: int) -> list[dict[str, Any]]:
    """The ROS suite's tasks (fields of :class:`SuiteTask`), map by map."""
    items: list[dict[str, Any]] = []
    for name, count, path in _suite_maps(ROS_MAPS, runs, data / "rosmaps"):
        points, min_distance = ros_endpoints(maps.load_map(path), ROS_VEHICLE)
        for k in range(count):
            start, goal = ros_task(points, min_distance, k)
            items.append({"map": name, "index": k, "path": path, "start": start, "goal": goal})
    return items


def cusps(poses: np.ndarray) -> int:
    """Direction reversals: sign changes of the motion along the heading."""
    if len(poses) < 3:
        return 0
    d = np.diff(poses[:, :2], axis=0)
    along = np.cos(poses[:-1, 2]) * d[:, 0] + np.sin(poses[:-1, 2]) * d[:, 1]
    sign = np.sign(along[np.abs(along) > 1e-9])
    return int(np.count_nonzero(sign[1:] != sign[:-1]))


def _is_valid(m: dict[str, Any] | None) -> bool:
    return bool(m) and bool(m.get("collision_free")) and bool(m.get("reaches_goal")) and bool(m.get("drivable"))


def _score(scn: apapf.Scenario, poses: np.ndarray | None) -> dict[str, Any] | None:
    return apapf.evaluate(scn, poses) if poses is not None and len(poses) else None


def _shapely_free(scn: apapf.Scenario, poses: np.ndarray) -> bool | None:
    try:
        from ..check import collisions, densify

        return not collisions(scn, densify(poses, 0.25)) if len(poses) else None
    except ImportError:  # shapely (the test extra) is missing
        return None


def run_ours(scn: apapf.Scenario, planner: str, seed: int, budget: float, threads: int) -> dict[str, Any]:
    """One run of our planner through the background planner, its best plan polled."""
    snapshots: dict[float, dict[str, Any] | None] = {}
    first_valid: float | None = None
    first_any: float | None = None
    series: list[tuple[float, float]] = []
    last_key = None
    with apapf.AnytimePlanner(scn, planner=planner, seed=seed, threads=threads) as ap:
        t0 = _time.perf_counter()
        ap.start(time=budget)
        while True:
            running = ap.running
            t = _time.perf_counter() - t0
            best = ap.best()
            if best is not None and len(best.poses):
                key = (len(best.poses), float(best.poses[-1, 0]), float(best.poses[-1, 1]), best.metrics.get("cost"))
                if key != last_key:
                    last_key = key
                    if first_any is None and best.metrics.get("reaches_goal"):
                        first_any = t
                    if _is_valid(best.metrics):
                        first_valid = t if first_valid is None else first_valid
                        series.append((t, float(best.metrics["cost"])))
            for ts in SNAPSHOT_TIMES:
                if ts not in snapshots and (t >= ts or not running):
                    snapshots[ts] = best.metrics if best is not None and _is_valid(best.metrics) else None
            if not running:
                break
            _time.sleep(POLL_S)
        final = ap.join()
        wall = _time.perf_counter() - t0
        progress = ap.progress()
    metrics = final.metrics if final is not None and len(final.poses) else None
    poses = final.poses if final is not None else np.zeros((0, 4))
    if "time to first solution" in progress:
        first_any = float(progress["time to first solution"])
        if planner == "apa-apf":
            # APA-APF's own clock: it only ever takes a plan that is valid and drivable
            # by this evaluator, so its first solution is its first valid plan, timed
            # inside solve as exactly as OMPL's (polling would add up to POLL_S).
            first_valid = first_any if math.isfinite(first_any) else None
            first_any = first_valid
    checks = int(progress.get("collision checks", 0))
    return {
        "library": "apapf",
        "space": "",
        "poses_array": poses,
        "metrics": metrics,
        "first_valid_s": first_valid,
        "first_solution_s": first_any,
        "wall_s": wall,
        "snapshots": snapshots,
        "validity_checks": checks,
        "callback_s_per_check": None,
        "status": final.status if final is not None else "no plan",
        "series": series,
    }


def motion_check_step(scn: apapf.Scenario) -> float:
    """OMPL's motion-check spacing: the evaluator's resampling step, ``min(0.5 m,
    vehicle length / 10)`` (0.5 m for the paper car, 5 cm for the small robot, whose
    maps have 3-10 cm cells)."""
    return min(0.5, float(scn.vehicle["length"]) / 10)


def run_ompl(scn: apapf.Scenario, name: str, seed: int, budget: float) -> dict[str, Any]:
    from . import ompl_adapter

    _, planner, space = name.split("-", 2)
    r = ompl_adapter.solve(
        scn, planner, space, time=budget, seed=seed, snapshot_times=SNAPSHOT_TIMES, resolution_m=motion_check_step(scn)
    )
    metrics = _score(scn, r.poses)
    first_metrics = _score(scn, r.first_poses)
    snap = {ts: _score(scn, p) for ts, p in r.snapshots.items()}
    wall = r.plan_s + r.simplify_s
    first_valid = None
    if r.first_solution_s is not None and _is_valid(first_metrics):
        first_valid = r.first_solution_s
    else:
        for ts in sorted(snap):
            if _is_valid(snap[ts]):
                first_valid = min(ts, wall)  # a time past the run holds the final plan
                break
        if first_valid is None and _is_valid(metrics):
            first_valid = wall
    # Cost over time by our evaluator (OMPL's own progress is its path length): the
    # first valid plan, the plans held at the fixed times, and the final plan.
    series = []
    if first_valid is not None and _is_valid(first_metrics):
        series.append((float(first_valid), float(first_metrics["cost"])))
    series += [(ts, float(m["cost"])) for ts, m in sorted(snap.items()) if ts <= budget and _is_valid(m)]
    if _is_valid(metrics):
        series.append((float(wall), float(metrics["cost"])))
    series = [pt for k, pt in enumerate(series) if all(pt[0] > q[0] for q in series[:k])]
    return {
        "library": "ompl",
        "space": space,
        "poses_array": r.poses,
        "metrics": metrics,
        "first_valid_s": first_valid,
        "first_solution_s": r.first_solution_s,
        "wall_s": wall,
        "snapshots": {ts: (m if _is_valid(m) else None) for ts, m in snap.items()},
        "validity_checks": r.validity_checks,
        "callback_s_per_check": r.validity_s / r.validity_checks if r.validity_checks else None,
        "status": r.status,
        "series": series,
        "settings": r.settings,
    }


def _row(task: SuiteTask, planner: str, budget: float, r: dict[str, Any], scn: apapf.Scenario) -> dict[str, Any]:
    m = r["metrics"] or {}
    poses = r["poses_array"]
    checks = r["validity_checks"]
    goal = scn.goal
    row = {
        "suite": task.suite,
        "task": task.id,
        "map": task.map,
        "task_index": task.index,
        "seed": task.seed,
        "planner": planner,
        "library": r["library"],
        "space": r["space"],
        "budget_s": budget,
        "solved": _is_valid(r["metrics"]),
        "collision_free": m.get("collision_free"),
        "reaches_goal": m.get("reaches_goal"),
        "drivable": m.get("drivable"),
        "shapely_collision_free": _shapely_free(scn, poses),
        "first_valid_s": r["first_valid_s"],
        "first_solution_s": r["first_solution_s"],
        "wall_s": r["wall_s"],
        **{
            k: m.get(k)
            for k in ("cost", "length", "min_clearance", "mean_clearance", "smoothness", "safety", "max_curvature")
        },
        # The plan held at each fixed time; nothing for times past the budget.
        **{
            f"{k}_at_{t:g}s": (r["snapshots"].get(t) or {}).get(k) if t <= budget + 1e-9 else None
            for t in SNAPSHOT_TIMES
            for k in SNAPSHOT_METRICS
        },
        "validity_checks": checks,
        "s_per_check": r["wall_s"] / checks if checks else None,
        "callback_s_per_check": r["callback_s_per_check"],
        "cusps": cusps(poses),
        "poses": len(poses),
        "status": r["status"],
        **dict(zip(("start_x", "start_y", "start_theta"), (float(v) for v in scn.start))),
        "goal_x": float(goal["x"]),
        "goal_y": float(goal["y"]),
        "goal_tolerance": float(goal["tolerance"]),
    }
    row["_series"] = r["series"]
    return row


def run_one(budget: float, threads: int, run: tuple[SuiteTask, str]) -> dict[str, Any]:
    """One ``(task, planner)`` run's results row (module level: executors ship it)."""
    task, planner = run
    scn = task.scenario()
    if planner.startswith("ompl-"):
        r = run_ompl(scn, planner, task.seed, budget)
    else:
        r = run_ours(scn, planner, task.seed, budget, threads)
    return _row(task, planner, budget, r, scn)


def run_bench(
    tasks: Sequence[SuiteTask],
    budget: float,
    planners: Sequence[str],
    threads: int = 1,
    log=None,
    executor: str = "local",
    jobs: int = 1,
) -> tuple[list[dict[str, Any]], float]:
    """Runs every planner on every task (from :func:`suite_tasks`), through
    :func:`apapf.executor.make_executor` (local with one job: in this process);
    returns the rows in task-then-planner order and the total seconds."""
    from ..executor import make_executor

    started = _time.perf_counter()
    todo = [(task, planner) for task in tasks for planner in planners]

    def on_done(row: dict[str, Any]) -> None:
        if log is not None:
            log(
                f"{row['task']} {row['planner']}: solved={row['solved']} first_valid_s={row['first_valid_s']} "
                f"cost={row['cost']}"
            )

    with make_executor(executor, jobs, inline_single=True) as map_runs:
        rows = map_runs(functools.partial(run_one, budget, threads), todo, on_done)
    return rows, _time.perf_counter() - started


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def summary_rows(rows: list[dict[str, Any]], planners: Sequence[str]) -> list[dict[str, Any]]:
    """Per planner: runs, success rate, median time to first valid plan (unsolved runs
    count as never: the median is None when half or more are unsolved), median final
    cost and cost at 1 s over solved runs, median checks and seconds per check."""
    out = []
    for p in planners:
        rs = [r for r in rows if r["planner"] == p]
        if not rs:
            continue
        firsts = sorted(r["first_valid_s"] if r["first_valid_s"] is not None else math.inf for r in rs)
        med_first = statistics.median(firsts)
        out.append(
            {
                "planner": p,
                "runs": len(rs),
                "success": sum(r["solved"] for r in rs) / len(rs),
                "median_first_valid_s": med_first if math.isfinite(med_first) else None,
                "median_cost": _median([r["cost"] for r in rs if r["solved"]]),
                "median_cost_at_1s": _median([r["cost_at_1s"] for r in rs if r["cost_at_1s"] is not None]),
                "median_checks": _median([r["validity_checks"] for r in rs]),
                "median_s_per_check": _median([r["s_per_check"] for r in rs if r["s_per_check"] is not None]),
                "median_callback_s_per_check": _median(
                    [r["callback_s_per_check"] for r in rs if r["callback_s_per_check"] is not None]
                ),
                "shapely_failures": sum(1 for r in rs if r["shapely_collision_free"] is False),
            }
        )
    return out


def _fmt(v: Any, spec: str = ".3g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return format(v, spec)
    return str(v)


def best_ompl_planner(summary: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The OMPL planner with the highest success rate; ties: lower median time to
    first valid plan (undefined = infinite), then the name. None without OMPL rows."""
    ompl = [s for s in summary if s["planner"].startswith("ompl-")]
    if not ompl:
        return None
    return min(
        ompl,
        key=lambda s: (
            -s["success"],
            s["median_first_valid_s"] if s["median_first_valid_s"] is not None else math.inf,
            s["planner"],
        ),
    )


def head_to_head(rows: list[dict[str, Any]], summary: list[dict[str, Any]]) -> dict[str, Any] | None:
    """APA-APF against :func:`best_ompl_planner` on the tasks where both ran: wins
    (APA-APF's cost at 1 s <= the OMPL planner's, or only APA-APF has a valid plan
    at 1 s), ``only_ours`` (of the wins), ``only_theirs`` and ``neither`` (losses
    without an APA-APF plan at 1 s), and the ratio of median times to first valid
    plan (None when either median is undefined). None without both sides."""
    ours = next((s for s in summary if s["planner"] == "apa-apf"), None)
    best = best_ompl_planner(summary)
    if ours is None or best is None:
        return None
    at_1s = {(r["task"], r["planner"]): r["cost_at_1s"] for r in rows}
    tasks = [
        t for t in dict.fromkeys(r["task"] for r in rows) if (t, "apa-apf") in at_1s and (t, best["planner"]) in at_1s
    ]
    wins = only_ours = only_theirs = neither = 0
    for t in tasks:
        a, o = at_1s[(t, "apa-apf")], at_1s[(t, best["planner"])]
        if a is not None and o is not None:
            wins += a <= o
        elif a is not None:
            wins += 1
            only_ours += 1
        elif o is not None:
            only_theirs += 1
        else:
            neither += 1
    ours_first, best_first = ours["median_first_valid_s"], best["median_first_valid_s"]
    return {
        "planner": best["planner"],
        "success": best["success"],
        "median_first_valid_s": best_first,
        "ours_success": ours["success"],
        "ours_median_first_valid_s": ours_first,
        "tasks": len(tasks),
        "wins": wins,
        "only_ours": only_ours,
        "only_theirs": only_theirs,
        "neither": neither,
        "first_valid_ratio": ours_first / best_first if ours_first is not None and best_first else None,
    }


def _head_to_head_lines(h: dict[str, Any] | None, budget: float) -> list[str]:
    if h is None:
        return ["Head to head: needs apa-apf and at least one OMPL planner in --planners."]
    share = f" ({h['wins'] / h['tasks']:.0%})" if h["tasks"] else ""
    if h["first_valid_ratio"] is not None:
        ratio = f"= {h['first_valid_ratio']:.3g} (target <= 1/20 = 0.05)"
    else:
        ratio = "undefined (a median is `-`: solved on fewer than half the tasks)"
    lines = [
        f"Head to head against the best OMPL planner by success rate (ties: median first valid plan): "
        f"**{h['planner']}** (success {h['success']:.0%}; APA-APF {h['ours_success']:.0%}).",
        "",
        f"- Cost at 1 s: APA-APF <= {h['planner']} on **{h['wins']} of {h['tasks']} tasks**{share} where both ran "
        f"(target >= 70 %); of the wins, {h['only_ours']} where only APA-APF had a valid plan at 1 s; "
        f"losses where only {h['planner']} had one: {h['only_theirs']}; where neither had one: {h['neither']}.",
        f"- Median time to first valid plan: APA-APF {_fmt(h['ours_median_first_valid_s'])} s / {h['planner']} "
        f"{_fmt(h['median_first_valid_s'])} s {ratio}.",
    ]
    if budget < 1.0:
        lines.append(f"- The budget ({budget:g} s) is under 1 s: the cost at 1 s is the plan at the end of the run.")
    return lines


def _tasks_line(tasks: Sequence[SuiteTask]) -> str:
    if not tasks or tasks[0].suite == "paper-city":
        return f"Tasks: the built-in paper-city map with seeds 0..{len(tasks) - 1} (paper car)."
    per_map = {t.map: [] for t in tasks}
    for t in tasks:
        per_map[t.map].append(str(t.index))
    if tasks[0].suite == "movingai":
        what = f"MovingAI .scen task numbers at {MOVINGAI_RESOLUTION:g} m/cell, {MOVINGAI_VEHICLE}"
    else:
        what = f"ROS rule task numbers k, {ROS_VEHICLE}"
    return f"Tasks ({what}): " + "; ".join(f"{m}: {', '.join(ks)}" for m, ks in per_map.items()) + "."


def summary_markdown(
    summary: list[dict[str, Any]],
    suite: str,
    budget: float,
    tasks: Sequence[SuiteTask],
    core_check_s: float | None,
    h2h: dict[str, Any] | None = None,
) -> str:
    lines = [
        f"# apapf bench peers: {suite}, {len(tasks)} tasks, {budget:g} s per run",
        "",
        _tasks_line(tasks),
        "",
        "| planner | success | median first valid plan (s) | median final cost | median cost at 1 s "
        "| median checks | s per check (wall / checks) | callback s per check | shapely failures |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        lines.append(
            f"| {s['planner']} | {s['success']:.0%} | {_fmt(s['median_first_valid_s'])} | {_fmt(s['median_cost'], '.4g')} "
            f"| {_fmt(s['median_cost_at_1s'], '.4g')} | {_fmt(s['median_checks'], '.3g')} | {_fmt(s['median_s_per_check'], '.2e')} "
            f"| {_fmt(s['median_callback_s_per_check'], '.2e')} | {s['shapely_failures']} |"
        )
    lines += ["", *_head_to_head_lines(h2h, budget)]
    if core_check_s is not None:
        lines += [
            "",
            f"Core footprint check alone (`footprints_valid`, batch of random poses): {core_check_s:.2e} s per check.",
        ]
    lines += ["", "First valid plan: unsolved runs count as never (median `-` when half or more are unsolved).", ""]
    return "\n".join(lines)


def core_check_cost(scn: apapf.Scenario, n: int = 20000, seed: int = 0) -> float:
    """Seconds per footprint check in the core alone (one batch call, random poses)."""
    x0, y0, x1, y1 = scn.bounds
    poses = np.random.default_rng(seed).uniform([x0, y0, -math.pi], [x1, y1, math.pi], (n, 3))
    t = _time.perf_counter()
    apapf._core.footprints_valid(scn._inner, poses)
    return (_time.perf_counter() - t) / n


# --- OMPL benchmark log (the format ompl_benchmark_statistics.py reads) ---

_STATUS = [
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
    "Infeasible",
]
_LOG_PROPERTIES: tuple[tuple[str, str, str], ...] = (
    # (log property name, type, results key)
    ("time", "REAL", "wall_s"),
    ("solved", "BOOLEAN", "solved"),
    ("status", "ENUM", "status"),
    ("time to first valid plan", "REAL", "first_valid_s"),
    ("time to first solution", "REAL", "first_solution_s"),
    ("best cost", "REAL", "cost"),
    ("solution length", "REAL", "length"),
    ("solution clearance", "REAL", "min_clearance"),
    ("solution smoothness", "REAL", "smoothness"),
    ("collision free", "BOOLEAN", "collision_free"),
    ("reaches goal", "BOOLEAN", "reaches_goal"),
    ("drivable", "BOOLEAN", "drivable"),
    ("shapely collision free", "BOOLEAN", "shapely_collision_free"),
    *(
        (f"{name} at {int(t * 1000)}ms", "REAL", f"{key}_at_{t:g}s")
        for t in SNAPSHOT_TIMES
        for name, key in (
            ("cost", "cost"),
            ("solution length", "length"),
            ("solution clearance", "min_clearance"),
            ("solution smoothness", "smoothness"),
        )
    ),
    ("validity checks", "INTEGER", "validity_checks"),
    ("seconds per validity check", "REAL", "s_per_check"),
    ("task seed", "INTEGER", "seed"),
    ("task map", "ENUM", "map"),
    ("task index", "INTEGER", "task_index"),
)
#: Values of the ``task_map`` enum: every suite's maps, one fixed list, so logs of
#: several suites share one enum table in the database.
_TASK_MAPS = ["paper-city", *MOVINGAI_MAPS, *ROS_MAPS]


def _log_value(v: Any, kind: str, key: str) -> str:
    if v is None:
        return ""
    if kind == "BOOLEAN":
        return "1" if v else "0"
    if kind == "ENUM" and key == "map":
        return str(_TASK_MAPS.index(v))
    if kind == "ENUM":
        return str(_STATUS.index(v)) if v in _STATUS else ("6" if v == "reached" else "4" if v == "timeout" else "0")
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else "inf"
    return str(v)


def ompl_log_text(
    rows: list[dict[str, Any]], planners: Sequence[str], suite: str, budget: float, total_s: float, seed: int = 0
) -> str:
    """One experiment (the suite), each planner one run per task, with a progress block
    of ``time, best cost`` (valid plans as they improved)."""
    from .ompl_adapter import ompl_version

    lines = [
        f"apapf version {apapf.__version__}+ompl-{ompl_version()}",
        f"Experiment {suite}",
        "0 experiment properties",
        f"Running on {socket.gethostname() or 'localhost'}",
        f"Starting at {datetime.now().strftime('%Y-%m-%d %H:%M:%S')}",
        "<<<|",
        f"apapf bench peers --suite {suite} --time {budget:g}: same footprint validity check (World::collides),",
        "same budget, scored by apapf.evaluate; OMPL on Reeds-Shepp / Dubins spaces with the vehicle's turning radius.",
        "|>>>",
        "<<<|",
        f"{platform.processor() or platform.machine()}",
        "|>>>",
        f"{seed} is the random seed",
        f"{budget:g} seconds per run",
        "0 MB per run",
        f"{len({r['task'] for r in rows})} runs per planner",
        f"{total_s:.3f} seconds spent to collect the data",
        "2 enum types",
        "status|" + "|".join(_STATUS),
        "task_map|" + "|".join(_TASK_MAPS),
        f"{len([p for p in planners if any(r['planner'] == p for r in rows)])} planners",
    ]
    for p in planners:
        rs = [r for r in rows if r["planner"] == p]
        if not rs:
            continue
        lines.append(p)
        lines.append("1 common properties")
        lines.append(f"library = {rs[0]['library']}")
        lines.append(f"{len(_LOG_PROPERTIES)} properties for each run")
        lines += [f"{name} {kind}" for name, kind, _ in _LOG_PROPERTIES]
        lines.append(f"{len(rs)} runs")
        for r in rs:
            lines.append("".join(_log_value(r[key], kind, key) + "; " for _, kind, key in _LOG_PROPERTIES))
        lines.append("2 progress properties for each run")
        lines.append("time REAL")
        lines.append("best cost REAL")
        lines.append(f"{len(rs)} runs")
        for r in rs:
            seen: set[float] = set()
            cells = []
            for t, c in r["_series"]:
                t = round(t, 6)
                if t in seen:  # (run, time) is the key of OMPL's progress table
                    continue
                seen.add(t)
                cells.append(f"{t!r},{c!r},;")
            lines.append("".join(cells))
        lines.append(".")
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    budget = positive("--time", float(args.time))
    if args.runs < 1:
        raise ValueError(f"--runs: must be at least 1, got {args.runs}")
    if args.threads < 1:
        raise ValueError(f"--threads: must be at least 1, got {args.threads}")
    if args.jobs < 1:
        raise ValueError(f"--jobs: must be at least 1, got {args.jobs}")
    from ..executor import parse_executor

    executor = parse_executor(args.executor)
    planners = parse_planners(args.planners)
    if any(p.startswith("ompl-") for p in planners):
        from .ompl_adapter import available

        if not available():
            raise ValueError("--planners: OMPL planners need the `ompl` package: pip install 'apapf[peers]'")
    tasks = suite_tasks(args.suite, args.runs, args.data)
    out = out_dir(args.out)
    import sys

    rows, total = run_bench(
        tasks,
        budget,
        planners,
        args.threads,
        log=lambda s: print(s, file=sys.stderr, flush=True),
        executor=executor,
        jobs=args.jobs,
    )
    write_text_atomic(out / "results.csv", csv_text(COLUMNS, ([r[c] for c in COLUMNS] for r in rows)))
    summary = summary_rows(rows, planners)
    core = core_check_cost(tasks[0].scenario())
    text = summary_markdown(summary, args.suite, budget, tasks, core, head_to_head(rows, summary))
    write_text_atomic(out / "summary.md", text)
    log = out / f"{args.suite}.log"
    write_text_atomic(log, ompl_log_text(rows, planners, args.suite, budget, total))
    from .plots import write_figure

    write_figure(log, out / "peers.png")
    print(text)
    print(f"wrote {out / 'results.csv'}, {out / 'summary.md'}, {log}, {out / 'peers.png'}")
    return 0
