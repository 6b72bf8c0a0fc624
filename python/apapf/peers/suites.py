"""The task suites of ``apapf bench peers`` (rules in docs/benchmarks.md, "Peer
benchmark"): paper-city seeds, MovingAI street-map tasks, MovingAI room and maze
tasks, ROS-map tasks, and the same rules on any maps a user names (``--maps``). No
rule looks at any planner's result."""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import apapf

from .. import batch, maps

SUITES: tuple[str, ...] = ("paper-city", "movingai", "rooms", "ros")
#: The suite of ``--maps`` (user maps under the MovingAI and ROS rules).
MAPS_SUITE = "maps"
#: MovingAI suite: street maps (in ``<data>/movingai``, each with its ``.scen``), scale and vehicle.
MOVINGAI_MAPS: tuple[str, ...] = ("Boston_0_256.map", "Paris_1_256.map")
MOVINGAI_RESOLUTION = 2.0
MOVINGAI_VEHICLE = "paper-car"
#: Rooms suite: MovingAI room and maze maps (Dragon Age rooms joined by one-cell doors,
#: a maze of winding corridors) at 4 m per cell with the paper car, under the MovingAI rule.
ROOMS_MAPS: tuple[str, ...] = ("den312d.map", "arena.map", "maze512-32-9.map")
ROOMS_RESOLUTION = 4.0
#: ``--maps``: MovingAI maps at this scale unless ``--resolution`` says otherwise.
MAPS_RESOLUTION = 1.0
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


def default_data_dir() -> Path:
    """``$APAPF_DATA``, else ``shared/data`` beside the repository."""
    return Path(os.environ.get("APAPF_DATA") or REPO.parent / "shared" / "data")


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
    #: MovingAI maps: metres per cell (ROS maps carry their own).
    resolution: float | None = None
    vehicle: str = ""

    @property
    def id(self) -> str:
        """``paper-city:seed=3``, ``Boston_0_256.map:task=17``, ``warehouse.yaml:task=2``."""
        if self.suite == "paper-city":
            return f"paper-city:seed={self.index}"
        return f"{self.map}:task={self.index}"

    def scenario(self) -> apapf.Scenario:
        if self.suite == "paper-city":
            return apapf.load_scenario(self.id)
        if self.scen:
            return maps.map_scenario(
                self.path, resolution=self.resolution, scen=self.scen, task=self.index, vehicle=self.vehicle
            )
        return maps.map_scenario(self.path, start=self.start, goal=self.goal, vehicle=self.vehicle)


def tasks_per_map(runs: int, maps_in_suite: int) -> list[int]:
    """``runs`` tasks over the maps in order: ``runs // maps`` each, one more on the
    first ``runs % maps``."""
    return [runs // maps_in_suite + (i < runs % maps_in_suite) for i in range(maps_in_suite)]


def suite_tasks(suite: str, runs: int, data: str | os.PathLike[str] | None = None) -> list[SuiteTask]:
    """The suite's ``runs`` tasks (rules in docs/benchmarks.md), map by map."""
    if suite not in SUITES:
        raise ValueError(f"--suite: unknown suite {suite!r}; known: {', '.join(SUITES)}")
    if runs < 1:
        raise ValueError(f"--runs: must be at least 1, got {runs}")
    if suite == "paper-city":
        return [SuiteTask("paper-city", "paper-city", i, i) for i in range(runs)]
    folder = Path(data) if data is not None else default_data_dir()
    if suite == "movingai":
        paths = [folder / "movingai" / n for n in MOVINGAI_MAPS]
        items = movingai_tasks(paths, runs, MOVINGAI_RESOLUTION, MOVINGAI_VEHICLE, "--data")
    elif suite == "rooms":
        paths = [folder / "movingai" / n for n in ROOMS_MAPS]
        items = movingai_tasks(paths, runs, ROOMS_RESOLUTION, MOVINGAI_VEHICLE, "--data")
    else:
        items = ros_tasks([folder / "rosmaps" / n for n in ROS_MAPS], runs, ROS_VEHICLE, "--data")
    return [SuiteTask(suite=suite, seed=i, **item) for i, item in enumerate(items)]


def map_suite_tasks(
    paths: Sequence[str | os.PathLike[str]], runs: int, resolution: float | None = None, vehicle: str | None = None
) -> list[SuiteTask]:
    """``--maps``: the ``runs`` tasks of a suite of the user's maps, spread over them
    in order. MovingAI maps (``.map`` with the ``.scen`` beside it) take the MovingAI
    rule at ``resolution`` (default :data:`MAPS_RESOLUTION`) with ``vehicle``
    (default the paper car); ROS maps the ROS rule with ``vehicle`` (default the
    small robot)."""
    if runs < 1:
        raise ValueError(f"--runs: must be at least 1, got {runs}")
    if not paths:
        raise ValueError("--maps: name at least one map")
    items: list[dict[str, Any]] = []
    for path, count in zip(paths, tasks_per_map(runs, len(paths))):
        if not count:
            continue
        path = Path(path)
        kind = maps.map_kind(str(path))
        if kind == "movingai":
            items += movingai_tasks([path], count, resolution or MAPS_RESOLUTION, vehicle or MOVINGAI_VEHICLE, "--maps")
        elif kind == "ros":
            if resolution is not None:
                raise ValueError(f"--resolution: {path} is a ROS map, whose YAML gives its resolution")
            items += ros_tasks([path], count, vehicle or ROS_VEHICLE, "--maps")
        else:
            raise ValueError(f"--maps: {path}: not a MovingAI .map or a ROS map .yaml")
    return [SuiteTask(suite=MAPS_SUITE, seed=i, **item) for i, item in enumerate(items)]


def _data_file(path: Path, option: str) -> str:
    if not path.is_file():
        hint = " (the suite's map data: set APAPF_DATA or give --data DIR)" if option == "--data" else ""
        raise ValueError(f"{option}: {path} not found{hint}")
    return str(path.resolve())  # absolute: workers elsewhere (Dask) open it too


def movingai_tasks(
    paths: Sequence[Path], runs: int, resolution: float, vehicle: str, option: str
) -> list[dict[str, Any]]:
    """Tasks (fields of :class:`SuiteTask`) of the MovingAI rule on ``paths`` (each
    with its ``.scen`` beside it), ``runs`` spread over them in order."""
    items: list[dict[str, Any]] = []
    for path, count in zip(paths, tasks_per_map(runs, len(paths))):
        if not count:
            continue
        name, file = path.name, _data_file(path, option)
        scen = _data_file(path.with_name(f"{name}.scen"), option)
        grid = maps.load_map(file, resolution=resolution)
        tasks = maps.load_scen(scen)
        top = max(t["bucket"] for t in tasks)
        if count > top + 1:
            raise ValueError(f"--runs: {name} would need {count} tasks but its .scen file has {top + 1} buckets")
        sample = batch.fixed_sample(tasks, count, functools.partial(_movingai_qualifies, grid, vehicle))
        if len(sample) < count:
            raise ValueError(
                f"--runs: only {len(sample)} of the {count} sampled buckets of {name} hold a task the {vehicle} fits"
            )
        common = {"map": name, "path": file, "scen": scen, "resolution": resolution, "vehicle": vehicle}
        items += [{"index": t["index"], **common} for t in sample]
    return items


def _movingai_qualifies(grid: maps.GridMap, vehicle: str, task: dict[str, Any]) -> bool:
    try:
        scn = grid.task_scenario(task, vehicle)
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


def ros_endpoints(grid: maps.GridMap, vehicle: str = ROS_VEHICLE) -> tuple[np.ndarray, float]:
    """``(endpoints (K, 2), minimum start-goal distance)`` of the ROS task rule (docs/benchmarks.md)."""
    probe = _probe_scenario(grid, vehicle)
    spacing = float(probe.vehicle["width"]) / 2
    x0, y0, x1, y1 = grid.bounds
    # Rounded to the micrometre so tasks print cleanly (checked where they are).
    xs = np.round(x0 + spacing * (0.5 + np.arange(int((x1 - x0) / spacing))), 6)
    ys = np.round(y0 + spacing * (0.5 + np.arange(int((y1 - y0) / spacing))), 6)
    gx, gy = np.meshgrid(xs, ys)
    fits = heading_fits(probe, np.column_stack([gx.ravel(), gy.ravel()])).sum(axis=1).reshape(gx.shape)
    labels = apapf._core.grid_components(fits > 0, connectivity=4)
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


def ros_tasks(paths: Sequence[Path], runs: int, vehicle: str, option: str) -> list[dict[str, Any]]:
    """Tasks (fields of :class:`SuiteTask`) of the ROS rule on ``paths``, ``runs``
    spread over them in order."""
    items: list[dict[str, Any]] = []
    for path, count in zip(paths, tasks_per_map(runs, len(paths))):
        if not count:
            continue
        file = _data_file(path, option)
        points, min_distance = ros_endpoints(maps.load_map(file), vehicle)
        for k in range(count):
            start, goal = ros_task(points, min_distance, k)
            items.append({"map": path.name, "index": k, "path": file, "start": start, "goal": goal, "vehicle": vehicle})
    return items
