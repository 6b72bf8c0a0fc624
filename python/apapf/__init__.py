"""apapf: motion planning for car-like robots with artificial potential fields
using a prior path (APA-APF, Amiryan & Jamzad).

The planning runs in the Rust core (``apapf._core``); this package gives it a
Python face: scenarios in, numpy arrays and dicts out, plus the ``apapf`` command
line and matplotlib figures (:mod:`apapf.plotting`).

Example:
    >>> import apapf
    >>> scn = apapf.load_scenario("open")
    >>> result = apapf.plan(scn, planner="naive-apf", seed=0, time=1.0)
    >>> result.poses.shape[1], result.poses.dtype.name
    (4, 'float64')
    >>> result.status, result.metrics["drivable"]
    ('reached', True)
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._core import InvalidInputError

__version__: str = _core.__version__
#: Columns of :attr:`PlanResult.history` (one row per progress record of APA-APF).
HISTORY_COLUMNS: tuple[str, ...] = tuple(_core.HISTORY_COLUMNS)

__all__ = [
    "HISTORY_COLUMNS",
    "InvalidInputError",
    "PlanResult",
    "Scenario",
    "__version__",
    "evaluate",
    "list_planners",
    "list_scenarios",
    "list_vehicles",
    "load_scenario",
    "plan",
    "sample_field",
]

_SCENARIO_FILE_SUFFIXES = (".toml", ".json")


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
        self, start: tuple[float, float, float] | None = None, goal: tuple[float, float] | None = None
    ) -> Scenario:
        """The same scenario with another start ``(x, y, theta)`` and/or goal ``(x, y)``."""
        return Scenario(self._inner.with_task(_tuple_or_none(start), _tuple_or_none(goal)))

    def with_vehicle(self, name: str) -> Scenario:
        """The same scenario with the vehicle preset ``name`` (see :func:`list_vehicles`)."""
        return Scenario(self._inner.with_vehicle(name))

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


def _tuple_or_none(v):
    # The binding checks the length and the numbers and names the argument.
    return tuple(v) if isinstance(v, (list, tuple, np.ndarray)) else v


def list_scenarios() -> list[tuple[str, str]]:
    """Built-in scenarios as ``(name, description)`` pairs."""
    return list(_core.list_scenarios())


def list_planners() -> list[tuple[str, str]]:
    """Planners as ``(name, description)`` pairs (names as in ``plan(planner=...)``)."""
    return list(_core.list_planners())


def list_vehicles() -> list[tuple[str, str]]:
    """Vehicle presets as ``(name, description)`` pairs."""
    return list(_core.list_vehicles())


def load_scenario(spec_or_path: str | os.PathLike[str] | Scenario, **map_options: Any) -> Scenario:
    """Loads a scenario.

    Args:
        spec_or_path: a built-in name with optional parameters (``"trap"``,
            ``"paper-city:seed=7"``; see :func:`list_scenarios`), the path of a
            ``.toml`` / ``.json`` scenario file, or a map: a MovingAI ``.map`` or a
            ROS map ``.yaml`` (``docs/maps.md``). A :class:`Scenario` is returned as is.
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
    from . import maps

    if maps.is_map_path(spec_or_path):
        return maps.map_scenario(spec_or_path, **map_options)
    if map_options:
        raise InvalidInputError(
            f"{', '.join(sorted(map_options))}: only apply to map files (.map, .yaml), not to {spec_or_path!r}"
        )
    if isinstance(spec_or_path, Scenario):
        return spec_or_path
    if isinstance(spec_or_path, os.PathLike):
        return _load_file(os.fspath(spec_or_path))
    if not isinstance(spec_or_path, str):
        raise InvalidInputError(f"scenario: expected a name or a path, got {type(spec_or_path).__name__}")
    spec = spec_or_path
    if _core.is_builtin(spec):
        return Scenario(_core.load_builtin(spec))
    path = Path(spec)
    if path.suffix.lower() in _SCENARIO_FILE_SUFFIXES or os.sep in spec or path.exists():
        return _load_file(spec)
    # Neither a built-in nor a file: the core's message lists the built-in names.
    return Scenario(_core.load_builtin(spec))


def _load_file(path: str) -> Scenario:
    if not Path(path).exists():
        raise InvalidInputError(f"{path}: no such scenario file")
    return Scenario(_core.load_scenario_file(path))


@dataclass
class PlanResult:
    """The outcome of :func:`plan`.

    Attributes:
        poses: ``(N, 4)`` float64 array of ``[x, y, theta, t]`` rows (m, m, rad, s);
            empty ``(0, 4)`` when the planner produced no plan.
        status: why the planner stopped, snake_case (``reached``, ``local_minimum``,
            ``collision``, ``step_limit``, ``timeout``, ``no_prior_path``, ``invalid_start``,
            ``invalid_goal``).
        status_location: ``(x, y)`` where a local minimum or collision happened, else None.
        metrics: the evaluator's scores (``length, min_clearance, mean_clearance,
            smoothness, max_curvature, drivable, safety, cost``); None where undefined.
        planner, seed: what produced it.
        timing: seconds: ``solve_s`` (planning, which includes scoring the plan); for
            :class:`AnytimePlanner` results also ``evaluate_s`` (scoring in the current world).
        progress: the planner's named progress values (``generations``, ``collision checks``, ...).
        history: for ``apa-apf``, the anytime curve as a ``(K, 8)`` float64 array with the
            columns :data:`HISTORY_COLUMNS` (``best_cost`` is inf before the first valid
            plan); None for other planners.
        tree: for the RRT family (``rrt``, ``rrt-star``, ``informed-rrt-star``), the latest
            search tree as an ``(E, 2, 2)`` float64 array of ``[parent, child]`` points
            (m); None for planners without a tree.
        priors: for ``apa-apf``, the prior paths in its bank at the end (shortest first,
            each an ``(M, 2)`` float64 polyline, the one-segment start -> goal seed
            included): what it tried; None for other planners.
    """

    poses: np.ndarray
    status: str
    status_location: tuple[float, float] | None
    metrics: dict[str, Any]
    planner: str
    seed: int
    timing: dict[str, float]
    progress: dict[str, float] = field(default_factory=dict)
    history: np.ndarray | None = None
    tree: np.ndarray | None = None
    priors: list[np.ndarray] | None = None

    @property
    def reached(self) -> bool:
        """True when the plan reaches the goal region."""
        return self.status == "reached"

    def to_json_dict(self) -> dict[str, Any]:
        """The plan.json document (non-finite numbers become null)."""
        doc: dict[str, Any] = {
            "status": self.status,
            "planner": self.planner,
            "seed": self.seed,
            "poses": self.poses.tolist(),
            "metrics": _json_safe(self.metrics),
            "timing": _json_safe(self.timing),
        }
        if self.status_location is not None:
            doc["status_location"] = list(self.status_location)
        if self.progress:
            doc["progress"] = _json_safe(self.progress)
        return doc


def _json_safe(v: Any) -> Any:
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    return v


def _check_number(name: str, value: Any, *, positive: bool = False) -> float:
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}: must be a number, got {value!r}") from None
    if not math.isfinite(f) or (positive and f <= 0):
        raise InvalidInputError(f"{name}: must be a {'positive' if positive else 'finite'} number, got {value!r}")
    return f


def _check_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < minimum:
        raise InvalidInputError(f"{name}: must be an integer >= {minimum}, got {value!r}")
    return int(value)


def plan(
    scenario: Scenario | str,
    planner: str = "naive-apf",
    seed: int = 0,
    time: float = 1.0,
    threads: int = 1,
) -> PlanResult:
    """Plans a path for the scenario's vehicle from its start to its goal.

    Args:
        scenario: a :class:`Scenario` or anything :func:`load_scenario` accepts.
        planner: planner name (see :func:`list_planners`).
        seed: seed of every random choice; one seed and one thread give identical plans.
        time: wall-clock budget of the solve in seconds (anytime planners use all of it).
        threads: worker threads for planners that parallelise (e.g. the genetic algorithm).

    Returns:
        A :class:`PlanResult`. Failing to reach the goal is not an exception: read ``status``.

    Raises:
        InvalidInputError: unknown planner, bad seed/time/threads or scenario.
    """
    scn = load_scenario(scenario)
    seed = _check_int("seed", seed, 0)
    time = _check_number("time", time, positive=True)
    threads = _check_int("threads", threads, 1)
    raw = _core.plan(scn._inner, str(planner), seed, time, threads)
    # The planner scored its plan with the one evaluator inside the solve.
    metrics = dict(raw["metrics"]) if raw["metrics"] is not None else _evaluate_raw(scn, raw["poses"])[0]
    return _plan_result(raw, seed, metrics, {"solve_s": raw["solve_s"]})


def _plan_result(raw: dict[str, Any], seed: int, metrics: dict[str, Any], timing: dict[str, float]) -> PlanResult:
    """A :class:`PlanResult` from a core result dict (``plan``, ``AnytimePlanner.best``)."""
    loc = raw.get("status_location")
    return PlanResult(
        poses=raw["poses"],
        status=raw["status"],
        status_location=None if loc is None else (float(loc[0]), float(loc[1])),
        metrics=metrics,
        planner=raw["planner"],
        seed=seed,
        timing=timing,
        progress=dict(raw.get("progress", {})),
        history=raw.get("history"),
        tree=raw.get("tree"),
        priors=raw.get("priors"),
    )


def _evaluate_raw(scn: Scenario, poses: np.ndarray) -> tuple[dict[str, Any], float]:
    raw = _core.evaluate(scn._inner, poses)
    if len(poses) == 0:
        # Nothing to score: every metric the core defines is undefined.
        return {k: None for k in raw["metrics"]}, 0.0
    return dict(raw["metrics"]), float(raw["evaluate_s"])


def evaluate(scenario: Scenario | str, poses: Any) -> dict[str, Any]:
    """Scores a plan with the evaluator every planner shares (fixed arc-length resampling).

    Args:
        scenario: the scenario the plan belongs to.
        poses: float64 array of shape ``(N, 3)`` ``[x, y, theta]`` or ``(N, 4)``
            ``[x, y, theta, t]``, every value finite; lists are converted.

    Returns:
        ``{"length", "min_clearance", "mean_clearance", "smoothness", "max_curvature",
        "drivable", "safety", "cost", ...}``.

    Raises:
        ValueError (InvalidInputError): ``poses`` has the wrong shape, dtype or a
            non-finite value; the message names ``poses``.
    """
    scn = load_scenario(scenario)
    if not isinstance(poses, np.ndarray):
        try:
            poses = np.asarray(poses, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise InvalidInputError(f"poses: cannot be read as a float64 array: {e}") from None
    return dict(_core.evaluate(scn._inner, poses)["metrics"])


def sample_field(scenario: Scenario | str, nx: int = 40, ny: int = 40, prior: Any = None) -> dict[str, np.ndarray]:
    """Samples the force field on an ``nx`` x ``ny`` grid over the scenario's bounds.

    Returns ``{"xs": (nx,), "ys": (ny,), "attractive": (ny, nx, 2), "repulsive": (ny, nx, 2),
    "directive": (ny, nx, 2)}`` (paper eq. 2-5, default weights); ``prior`` is an optional
    ``(M, 2)`` prior path for the directive force.
    """
    scn = load_scenario(scenario)
    nx = _check_int("nx", nx, 2)
    ny = _check_int("ny", ny, 2)
    if prior is not None and not isinstance(prior, np.ndarray):
        prior = np.asarray(prior, dtype=np.float64)
    return dict(_core.sample_field(scn._inner, nx, ny, prior))


# Background planning builds on the helpers above, so it is imported last.
from .anytime import AnytimePlanner  # noqa: E402

__all__ += ["AnytimePlanner"]
