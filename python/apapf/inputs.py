"""Every input a scenario can come from, behind one function: built-in names
(``trap``, ``paper-city:seed=7``), scenario files (``.toml`` / ``.json``), MovingAI
maps (``.map``, with a ``.scen`` task), ROS map_server maps (``.yaml``) and
CommonRoad scenarios (``.xml``, the ``commonroad`` extra). The command line
(plan, field, sim, batch, ``scenarios --export``) and :func:`apapf.load_scenario`
both go through here, so every command accepts every kind.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import _core, maps
from ._core import InvalidInputError
from .scenario import Scenario

__all__ = ["COMMONROAD_SUFFIXES", "SCENARIO_FILE_SUFFIXES", "build_scenario", "input_kind", "load_scenario"]

SCENARIO_FILE_SUFFIXES = (".toml", ".json")
COMMONROAD_SUFFIXES = (".xml",)


def input_kind(spec: Any) -> str:
    """``"movingai"``, ``"ros"``, ``"commonroad"``, ``"file"`` (scenario file) or
    ``"builtin"`` (anything else: a built-in name, checked when loaded)."""
    if isinstance(spec, (str, os.PathLike)):
        kind = maps.map_kind(spec)
        if kind is not None:
            return kind
        text = os.fspath(spec)
        suffix = Path(text).suffix.lower()
        if suffix in COMMONROAD_SUFFIXES:
            return "commonroad"
        if isinstance(spec, os.PathLike) or suffix in SCENARIO_FILE_SUFFIXES:
            return "file"
        if not _core.is_builtin(text) and (os.sep in text or Path(text).exists()):
            return "file"
    return "builtin"


def load_scenario(spec_or_path: str | os.PathLike[str] | Scenario, **map_options: Any) -> Scenario:
    """Loads a scenario.

    Args:
        spec_or_path: a built-in name with optional parameters (``"trap"``,
            ``"paper-city:seed=7"``; see :func:`apapf.list_scenarios`), the path of a
            ``.toml`` / ``.json`` scenario file, a map (a MovingAI ``.map`` or a ROS map
            ``.yaml``; ``docs/maps.md``) or a CommonRoad ``.xml`` scenario (its lowest
            planning problem; :func:`apapf.commonroad.load` gives more control). A
            :class:`Scenario` is returned as is.
        **map_options: for maps only (see :func:`apapf.maps.map_scenario`):
            ``resolution`` (MovingAI m/cell), ``scen`` + ``task`` (a ``.scen`` file and
            0-based task number), ``start`` ``(x, y, theta)`` + ``goal`` ``(x, y)``
            (required for ROS maps), ``vehicle`` (default ``paper-car`` for MovingAI,
            ``small-robot`` for ROS), ``unknown`` (ROS: ``"blocked"`` default or ``"free"``).
            The map is parsed once per process and reused for further tasks.

    Raises:
        InvalidInputError: unknown name, unreadable or invalid file; the message
            names the file, the field and the reason.
    """
    if isinstance(spec_or_path, Scenario):
        if map_options:
            raise InvalidInputError(f"{', '.join(sorted(map_options))}: only apply to map files (.map, .yaml)")
        return spec_or_path
    if not isinstance(spec_or_path, (str, os.PathLike)):
        raise InvalidInputError(f"scenario: expected a name or a path, got {type(spec_or_path).__name__}")
    kind = input_kind(spec_or_path)
    if kind in ("movingai", "ros"):
        return maps.map_scenario(spec_or_path, **map_options)
    if map_options:
        raise InvalidInputError(
            f"{', '.join(sorted(map_options))}: only apply to map files (.map, .yaml), not to {spec_or_path!r}"
        )
    spec = os.fspath(spec_or_path)
    if kind == "commonroad":
        return _load_commonroad(spec)
    if kind == "file":
        if not Path(spec).exists():
            raise InvalidInputError(f"{spec}: no such scenario file")
        return Scenario(_core.load_scenario_file(spec))
    # A built-in, or neither: the core's message lists the built-in names.
    return Scenario(_core.load_builtin(spec))


def _load_commonroad(path: str) -> Scenario:
    if not Path(path).is_file():
        raise InvalidInputError(f"{path}: no such CommonRoad scenario file")
    try:
        from . import commonroad

        scenario, _info = commonroad.load(path)
    except ImportError:
        raise InvalidInputError(
            f"{path}: CommonRoad scenarios need the 'commonroad' extra: pip install 'apapf[commonroad]'"
        ) from None
    return scenario


def build_scenario(
    spec: str | os.PathLike[str],
    *,
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    goal_tolerance: float | None = None,
    heading_tolerance: float | None = None,
    vehicle: str | None = None,
    resolution: float | None = None,
    scen: str | None = None,
    task: int | None = None,
    unknown: str | None = None,
) -> Scenario:
    """The scenario of any input with the command line's overrides: ``start``
    ``(x, y, theta)``, ``goal`` ``(x, y[, heading])``, the goal's ``goal_tolerance``
    (m) and ``heading_tolerance`` (rad), ``vehicle`` (a preset or a vehicle file),
    and for maps ``resolution``, ``scen`` + ``task``, ``unknown``.

    On a map the vehicle goes in before the task is built (the start heading of a
    ``.scen`` task depends on it).

    Raises:
        InvalidInputError: a bad input or override; map options for a non-map input.
    """
    map_options = {"resolution": resolution, "scen": scen, "task": task, "unknown": unknown}
    given = {k: v for k, v in map_options.items() if v is not None}
    if input_kind(spec) in ("movingai", "ros"):
        position = None if goal is None else tuple(goal[:2])
        scn = maps.map_scenario(spec, start=start, goal=position, vehicle=vehicle, **given)
        start = None
        if goal is not None and len(goal) == 2:
            goal = None
    else:
        if given:
            options = ", ".join(f"--{k}" for k in given)
            raise InvalidInputError(f"{options}: only for map scenarios (.map, .yaml), not {os.fspath(spec)!r}")
        scn = load_scenario(spec)
        if vehicle is not None:
            scn = scn.with_vehicle(vehicle)
    if start is not None or goal is not None or goal_tolerance is not None or heading_tolerance is not None:
        scn = scn.with_task(start=start, goal=goal, tolerance=goal_tolerance, heading_tolerance=heading_tolerance)
    return scn
