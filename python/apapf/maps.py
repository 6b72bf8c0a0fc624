"""Real maps as scenarios: MovingAI ``.map`` + ``.scen`` tasks and ROS map_server
YAML + PGM (format rules in ``docs/maps.md``).

A map is parsed and turned into obstacles once (:func:`load_map`, cached by path,
modification time and options); each task then only builds a scenario on it, so
planning many tasks of one map does not re-read the map.

Example:
    >>> import apapf.maps as maps                                    # doctest: +SKIP
    >>> m = maps.load_map("Boston_0_256.map", resolution=2.0)        # doctest: +SKIP
    >>> tasks = maps.load_scen("Boston_0_256.map.scen")              # doctest: +SKIP
    >>> scn = m.task_scenario(tasks[10])                             # doctest: +SKIP
"""

from __future__ import annotations

import functools
import math
import os
from pathlib import Path
from typing import Any

from . import _core
from ._core import InvalidInputError
from .scenario import Scenario

#: Metres per cell of a MovingAI map when none is given (the core's default).
DEFAULT_RESOLUTION: float = float(_core.DEFAULT_MOVINGAI_RESOLUTION)
MOVINGAI_SUFFIXES = (".map",)
ROS_SUFFIXES = (".yaml", ".yml")
#: Vehicle preset per map kind when none is given: city grids are for cars, ROS
#: maps (indoor, 5 cm pixels) for the small robot.
DEFAULT_VEHICLE = {"movingai": "paper-car", "ros": "small-robot"}
UNKNOWN_POLICIES = ("blocked", "free")


def map_kind(path: str | os.PathLike[str]) -> str | None:
    """``"movingai"`` for a ``.map`` path, ``"ros"`` for ``.yaml`` / ``.yml``, else None."""
    suffix = Path(os.fspath(path)).suffix.lower()
    if suffix in MOVINGAI_SUFFIXES:
        return "movingai"
    if suffix in ROS_SUFFIXES:
        return "ros"
    return None


def is_map_path(path: Any) -> bool:
    """True when ``path`` names a MovingAI or ROS map (by its suffix)."""
    return isinstance(path, (str, os.PathLike)) and map_kind(path) is not None


class GridMap:
    """A loaded map: grid size, resolution, world bounds and obstacles (one per
    connected component of blocked cells). Build scenarios with
    :meth:`task_scenario` (MovingAI ``.scen`` task) or :meth:`scenario` (explicit
    start and goal)."""

    __slots__ = ("_inner",)

    def __init__(self, inner: _core.GridMap):
        self._inner = inner

    kind = property(lambda self: self._inner.kind, doc='``"movingai"`` or ``"ros"``.')
    path = property(lambda self: self._inner.path)
    width = property(lambda self: self._inner.width, doc="Cells per row.")
    height = property(lambda self: self._inner.height, doc="Rows.")
    resolution = property(lambda self: self._inner.resolution, doc="Metres per cell.")
    bounds = property(lambda self: self._inner.bounds, doc="``(min_x, min_y, max_x, max_y)`` in metres.")
    unknown = property(
        lambda self: self._inner.unknown, doc='How unknown cells were treated: ``"blocked"`` or ``"free"``.'
    )
    obstacle_count = property(lambda self: self._inner.obstacle_count)

    @property
    def timing(self) -> dict[str, float]:
        """``{"load_s": parse time, "world_s": grid-to-obstacles time}`` in seconds."""
        load_s, world_s = self._inner.timing
        return {"load_s": load_s, "world_s": world_s}

    def cell_counts(self) -> dict[str, int]:
        """``{"free", "occupied", "unknown"}`` cell counts."""
        return dict(self._inner.cell_counts())

    @property
    def default_vehicle(self) -> str:
        return DEFAULT_VEHICLE[self.kind]

    def task_scenario(self, task: dict[str, Any], vehicle: str | None = None):
        """The :class:`apapf.Scenario` of one ``.scen`` task (a dict from :func:`load_scen`).

        Start and goal are cell centres; the core chooses the start heading (the
        collision-free heading toward the goal with the longest straight run) and a
        goal tolerance of ``max(2 cells, vehicle length / 2)``.

        Raises:
            InvalidInputError: the task is for another map size, its start or goal
                cell is blocked, or the vehicle fits at the start at no heading.
        """
        if self.kind != "movingai":
            raise InvalidInputError(f"{self.path}: .scen tasks apply to MovingAI .map files, not ROS maps")
        return Scenario(self._inner.task_scenario(dict(task), vehicle or self.default_vehicle))

    def scenario(self, start, goal, vehicle: str | None = None, tolerance: float | None = None):
        """An :class:`apapf.Scenario` from a start pose ``(x, y, theta)`` and goal
        ``(x, y)`` in the map frame (metres, radians); ``tolerance`` defaults to
        ``max(2 cells, vehicle length / 2)``."""
        start = _numbers("start", start, 3, "(x, y, theta)")
        goal = _numbers("goal", goal, 2, "(x, y)")
        return Scenario(self._inner.scenario(start, goal, vehicle or self.default_vehicle, tolerance))

    def __repr__(self) -> str:
        return repr(self._inner)


def _numbers(name: str, value: Any, n: int, what: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}: expected {what} numbers, got {value!r}") from None
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise InvalidInputError(f"{name}: expected {n} finite numbers {what}, got {value!r}")
    return values


def _file_key(path: str | os.PathLike[str]) -> tuple[str, int, int]:
    p = Path(os.fspath(path))
    try:
        st = p.stat()
    except OSError as e:
        raise InvalidInputError(f"{p}: cannot read the map: {e.strerror or e}") from None
    return str(p.resolve()), st.st_mtime_ns, st.st_size


@functools.lru_cache(maxsize=8)
def _load_cached(key: tuple[str, int, int], shown: str, kind: str, resolution: float, unknown: str) -> GridMap:
    if kind == "movingai":
        return GridMap(_core.load_movingai_map(shown, resolution))
    return GridMap(_core.load_ros_map(shown, unknown))


def load_map(
    path: str | os.PathLike[str], resolution: float | None = None, unknown: str | None = None, cache: bool = True
) -> GridMap:
    """Loads a MovingAI ``.map`` (at ``resolution`` m/cell, default
    :data:`DEFAULT_RESOLUTION`) or a ROS map YAML (its resolution is in the YAML;
    ``unknown`` ``"blocked"`` (default) or ``"free"``).

    With ``cache`` (default) the same file with the same options is parsed once per
    process (the cache key includes the file's modification time and size).

    Raises:
        InvalidInputError: unknown suffix, bad option, or an invalid file (the message
            names the file, the field and the reason).
    """
    shown = os.fspath(path)
    kind = map_kind(shown)
    if kind is None:
        raise InvalidInputError(f"{shown}: not a map (expected a MovingAI .map or a ROS map .yaml)")
    if unknown is not None and unknown not in UNKNOWN_POLICIES:
        raise InvalidInputError(f"unknown: must be 'blocked' or 'free', got {unknown!r}")
    if kind == "ros":
        if resolution is not None:
            raise InvalidInputError(f"{shown}: resolution: a ROS map's resolution is in its YAML; do not pass one")
        res = 0.0
    else:
        res = DEFAULT_RESOLUTION if resolution is None else _positive("resolution", resolution)
    unknown = unknown or "blocked"
    if not cache:
        return _load_cached.__wrapped__(None, shown, kind, res, unknown)
    return _load_cached(_file_key(shown), shown, kind, res, unknown)


def _positive(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}: must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise InvalidInputError(f"{name}: must be a positive number of metres per cell, got {value!r}")
    return v


@functools.lru_cache(maxsize=8)
def _scen_cached(key: tuple[str, int, int], shown: str) -> tuple[dict[str, Any], ...]:
    return tuple(_core.load_movingai_scen(shown))


def load_scen(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The tasks of a MovingAI ``.scen`` file, in file order: dicts with ``index``
    (0-based, what ``--task K`` selects), ``bucket``, ``map``, ``width``, ``height``,
    ``start`` / ``goal`` (cell ``(x, y)``, y from the top) and ``optimal_length``."""
    shown = os.fspath(path)
    if not Path(shown).is_file():
        raise InvalidInputError(f"{shown}: no such .scen file")
    return [dict(t) for t in _scen_cached(_file_key(shown), shown)]


def select_task(tasks: list[dict[str, Any]], task: Any, scen: str = "scen") -> dict[str, Any]:
    """Task number ``task`` (0-based index in file order) of ``tasks``."""
    if isinstance(task, bool) or not isinstance(task, int):
        try:
            task = int(task)
        except (TypeError, ValueError):
            raise InvalidInputError(f"task: must be a task number, got {task!r}") from None
    if not 0 <= task < len(tasks):
        raise InvalidInputError(f"{scen}: task {task} does not exist: the file has tasks 0 to {len(tasks) - 1}")
    return tasks[task]


def parse_buckets(text: str) -> tuple[int, int]:
    """``"A-B"`` (inclusive) or ``"A"`` -> ``(A, B)``."""
    parts = str(text).split("-")
    try:
        lo, hi = (int(parts[0]), int(parts[-1])) if len(parts) in (1, 2) else (None, None)
    except ValueError:
        lo = hi = None
    if lo is None or hi is None or lo < 0 or hi < lo:
        raise InvalidInputError(f"buckets: expected A-B with 0 <= A <= B (or one bucket A), got {text!r}")
    return lo, hi


def map_scenario(
    path: str | os.PathLike[str],
    *,
    resolution: float | None = None,
    scen: str | os.PathLike[str] | None = None,
    task: int | None = None,
    start=None,
    goal=None,
    vehicle: str | None = None,
    unknown: str | None = None,
):
    """A scenario on a map file: a ``.scen`` task (MovingAI: ``scen`` + ``task``) or
    an explicit ``start`` ``(x, y, theta)`` + ``goal`` ``(x, y)`` (required for ROS
    maps). The vehicle defaults to ``paper-car`` on MovingAI maps and
    ``small-robot`` on ROS maps."""
    shown = os.fspath(path)
    kind = map_kind(shown)
    if kind == "ros" and (scen is not None or task is not None):
        raise InvalidInputError(
            f"{shown}: --scen/--task apply to MovingAI .map files; give --start and --goal for a ROS map"
        )
    if kind == "movingai" and unknown is not None:
        raise InvalidInputError(f"{shown}: --unknown applies to ROS maps (MovingAI maps have no unknown cells)")
    grid = load_map(shown, resolution=resolution, unknown=unknown)
    if scen is not None:
        if task is None:
            raise InvalidInputError(f"{os.fspath(scen)}: give --task K (0-based task number) with --scen")
        if start is not None or goal is not None:
            raise InvalidInputError("--start/--goal: the .scen task gives start and goal; give one or the other")
        tasks = load_scen(scen)
        return grid.task_scenario(select_task(tasks, task, os.fspath(scen)), vehicle)
    if task is not None:
        raise InvalidInputError(f"{shown}: --task needs --scen FILE (the MovingAI scenario file)")
    if start is None or goal is None:
        if kind == "ros":
            raise InvalidInputError(
                f"{shown}: a ROS map has no task: give --start x,y,theta and --goal x,y (metres, map frame)"
            )
        raise InvalidInputError(
            f"{shown}: a MovingAI map has no task: give --scen FILE --task K "
            "(e.g. --scen MAP.scen --task 0), or --start x,y,theta and --goal x,y in metres"
        )
    return grid.scenario(start, goal, vehicle)
