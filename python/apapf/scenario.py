"""The planning problem: :class:`Scenario` (world, vehicle, task), built from a
built-in, a scenario file or a dict (maps and CommonRoad scenarios come through
:func:`apapf.load_scenario`)."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _core
from ._core import InvalidInputError

__all__ = ["Scenario"]


class Scenario:
    """A planning problem: world (bounds, obstacles with stable ids), vehicle and
    task (start pose, goal region). Immutable: ``with_task`` and ``with_vehicle``
    return new scenarios.

    Units are metres and radians; poses are the rear-axle centre.
    """

    __slots__ = ("_inner",)

    def __init__(self, inner: _core.Scenario):
        if not isinstance(inner, _core.Scenario):
            raise TypeError("Scenario wraps an apapf._core.Scenario; use apapf.load_scenario() or Scenario.from_dict()")
        self._inner = inner

    @classmethod
    def from_dict(cls, data: dict[str, Any], origin: str = "<dict>") -> Scenario:
        """Builds a scenario from a dict in the scenario-file schema (``docs/scenario-format.md``):
        ``bounds`` ``{"min": [x, y], "max": [x, y]}``, ``start`` ``{"x", "y", "theta"}``,
        ``goal`` ``{"x", "y", "tolerance"?, ...}``, optional ``name``, ``vehicle``
        (``{"preset": "paper-car", ...overrides}`` or all fields) and ``obstacles``
        (``[{"type": "circle", "center": [x, y], "radius": r}, ...]``).

        Shorthands: ``start`` may be ``[x, y, theta]``, ``goal`` ``[x, y]`` and
        ``vehicle`` a preset name. Errors name ``origin`` and the field.
        """
        if not isinstance(data, dict):
            raise InvalidInputError(f"{origin}: expected a dict, got {type(data).__name__}")
        doc = dict(data)
        start, goal, vehicle = doc.get("start"), doc.get("goal"), doc.get("vehicle")
        if isinstance(start, (list, tuple)):
            if len(start) != 3:
                raise InvalidInputError(f"{origin}: start: expected [x, y, theta], got {start!r}")
            doc["start"] = {"x": start[0], "y": start[1], "theta": start[2]}
        if isinstance(goal, (list, tuple)):
            if len(goal) != 2:
                raise InvalidInputError(f"{origin}: goal: expected [x, y], got {goal!r}")
            doc["goal"] = {"x": goal[0], "y": goal[1]}
        if isinstance(vehicle, str):
            doc["vehicle"] = {"preset": vehicle}
        try:
            text = json.dumps(doc, allow_nan=True)
        except (TypeError, ValueError) as e:
            raise InvalidInputError(f"{origin}: {e}") from None
        return cls(_core.parse_scenario(text, "json", origin))

    @classmethod
    def from_toml(cls, text: str, origin: str = "<string>") -> Scenario:
        """Parses the text of a TOML scenario file."""
        return cls(_core.parse_scenario(text, "toml", origin))

    @property
    def name(self) -> str:
        return self._inner.name

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(min_x, min_y, max_x, max_y)`` in metres."""
        return self._inner.bounds

    @property
    def obstacles(self) -> list[dict[str, Any]]:
        """Obstacles as dicts ``{"id": int, "type": "circle" | "rectangle" | "polygon" | "compound", ...}``."""
        return self._inner.obstacles

    @property
    def moving_count(self) -> int:
        """Number of moving obstacles (``[[moving]]``, CommonRoad's dynamic obstacles)."""
        return self._inner.moving_count

    def moving_at(self, t: float) -> list[dict[str, Any]]:
        """The moving obstacles that exist at time ``t`` (s), placed where they are
        then, as obstacle dicts like :attr:`obstacles`."""
        return self._inner.moving_at(t)

    @property
    def vehicle(self) -> dict[str, Any]:
        """Vehicle parameters (``name, length, width, wheelbase, rear_overhang, max_steer, ...``)."""
        return self._inner.vehicle

    @property
    def start(self) -> tuple[float, float, float]:
        """Start pose ``(x, y, theta)``."""
        return self._inner.start

    @property
    def goal(self) -> dict[str, Any]:
        """Goal region ``{"x", "y", "tolerance", "heading"?, "heading_tolerance"}``."""
        return self._inner.goal

    def with_task(
        self,
        start: Sequence[float] | None = None,
        goal: Sequence[float] | None = None,
        *,
        tolerance: float | None = None,
        heading_tolerance: float | None = None,
    ) -> Scenario:
        """The same scenario with another start ``(x, y, theta)`` and/or goal ``(x, y)``
        or ``(x, y, heading)`` (the goal then also requires that heading, within
        ``heading_tolerance`` radians). ``tolerance`` (m) and ``heading_tolerance``
        (rad) replace the goal region's; whatever is not given is kept."""
        if _is_sequence(start) and len(start) != 3:
            raise InvalidInputError(f"start: expected (x, y, theta), got {start!r}")
        heading = None
        if _is_sequence(goal):
            if len(goal) not in (2, 3):
                raise InvalidInputError(f"goal: expected (x, y) or (x, y, heading), got {goal!r}")
            heading = float(goal[2]) if len(goal) == 3 else None
            goal = goal[:2]
        return Scenario(
            self._inner.with_task(
                _tuple_or_none(start),
                _tuple_or_none(goal),
                heading,
                None if tolerance is None else float(tolerance),
                None if heading_tolerance is None else float(heading_tolerance),
            )
        )

    def with_vehicle(self, spec: str | os.PathLike[str]) -> Scenario:
        """The same scenario with another vehicle: a preset name (see
        :func:`apapf.list_vehicles`) or a ``.toml`` / ``.json`` file holding a vehicle
        table as in scenario files (``[vehicle]``, or its fields at the top level)."""
        return Scenario(self._inner.with_vehicle(os.fspath(spec)))

    def to_toml(self) -> str:
        """The scenario as a TOML scenario file (loadable by :func:`load_scenario`)."""
        return self._inner.to_toml()

    def to_json(self) -> str:
        """The scenario as a JSON scenario file."""
        return self._inner.to_json()

    def to_dict(self) -> dict[str, Any]:
        """The scenario as a dict in the scenario-file schema (``Scenario.from_dict`` inverts it)."""
        return json.loads(self._inner.to_json())

    def export(self, path: str | os.PathLike[str]) -> None:
        """Writes the scenario to ``path`` (``.toml`` or ``.json``), whole or not at all."""
        self._inner.save(os.fspath(path))

    def __repr__(self) -> str:
        return repr(self._inner)


def _is_sequence(v: Any) -> bool:
    return isinstance(v, (list, tuple, np.ndarray))


def _tuple_or_none(v):
    # The binding checks the numbers (and anything that is not a sequence) and names the argument.
    return tuple(v) if _is_sequence(v) else v
