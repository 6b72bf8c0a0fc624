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

from typing import Any

import numpy as np

from . import _core
from ._core import InvalidInputError, StopToken
from .anytime import AnytimePlanner
from .arguments import MAX_TIME_S, check_budget, check_int, check_number, check_threads
from .inputs import load_scenario
from .result import PlanResult, plan_result
from .scenario import Scenario

__version__: str = _core.__version__
#: Columns of :attr:`PlanResult.history` (one row per progress record of APA-APF).
HISTORY_COLUMNS: tuple[str, ...] = tuple(_core.HISTORY_COLUMNS)
#: Every plan status, snake_case (``reached`` only for a plan the validity checker accepts).
STATUS_NAMES: tuple[str, ...] = tuple(_core.STATUS_NAMES)
#: APA-APF's prior-path generators (``prior=`` of :func:`plan`, ``--prior``).
PRIOR_KINDS: tuple[str, ...] = tuple(_core.PRIOR_KINDS)

__all__ = [
    "HISTORY_COLUMNS",
    "MAX_TIME_S",
    "PRIOR_KINDS",
    "STATUS_NAMES",
    "AnytimePlanner",
    "InvalidInputError",
    "PlanResult",
    "Scenario",
    "StopToken",
    "__version__",
    "evaluate",
    "list_planners",
    "list_scenarios",
    "list_vehicles",
    "load_scenario",
    "plan",
    "sample_field",
]


def list_scenarios() -> list[tuple[str, str]]:
    """Built-in scenarios as ``(name, description)`` pairs."""
    return list(_core.list_scenarios())


def list_planners() -> list[tuple[str, str]]:
    """Planners as ``(name, description)`` pairs (names as in ``plan(planner=...)``)."""
    return list(_core.list_planners())


def list_vehicles() -> list[tuple[str, str]]:
    """Vehicle presets as ``(name, description)`` pairs."""
    return list(_core.list_vehicles())


def plan(
    scenario: Scenario | str,
    planner: str = "naive-apf",
    seed: int = 0,
    time: float = 1.0,
    threads: int | None = None,
    stop: StopToken | None = None,
    prior: str = "auto",
    stop_at_first: bool = False,
    target_cost: float | None = None,
) -> PlanResult:
    """Plans a path for the scenario's vehicle from its start to its goal.

    Args:
        scenario: a :class:`Scenario` or anything :func:`load_scenario` accepts.
        planner: planner name (see :func:`list_planners`).
        seed: seed of every random choice; one seed and one thread give identical plans.
        time: wall-clock budget of the solve in seconds, at most :data:`MAX_TIME_S`
            (anytime planners use all of it).
        threads: worker threads for planners that parallelise (e.g. the genetic
            algorithm); None (default): one per core this process may use. The plan
            does not depend on it.
        stop: a :class:`StopToken`; setting it (from another thread or a signal
            handler) ends the solve within milliseconds with the best plan so far and
            status ``interrupted``.
        prior: APA-APF's prior-path generator, one of :data:`PRIOR_KINDS`: ``auto``
            (default: ``grid`` when the clearance map keeps cells of at most half a
            vehicle width within its memory budget, else ``rrt-connect``), ``grid``
            (routes on the clearance map), ``rrt`` (the paper's RRT with elliptic
            limits), ``rrt-connect``.
        stop_at_first: stop at the first valid plan.
        target_cost: stop as soon as a valid plan costs at most this.

    Returns:
        A :class:`PlanResult`. Failing to reach the goal is not an exception: read ``status``.

    Raises:
        InvalidInputError: unknown planner, bad seed/time/threads or scenario.
        KeyboardInterrupt: Ctrl-C while planning (the planner stops within
            milliseconds, and so does this call).
    """
    scn = load_scenario(scenario)
    seed = check_int("seed", seed, 0)
    time = check_budget("time", time)
    threads = check_threads("threads", threads)
    if stop is not None and not isinstance(stop, StopToken):
        raise InvalidInputError(f"stop: must be an apapf.StopToken or None, got {type(stop).__name__}")
    if prior not in PRIOR_KINDS:
        raise InvalidInputError(f"prior: unknown prior-path generator {prior!r} (known: {', '.join(PRIOR_KINDS)})")
    if not isinstance(stop_at_first, bool):
        raise InvalidInputError(f"stop_at_first: expected True or False, got {stop_at_first!r}")
    if target_cost is not None:
        target_cost = check_number("target_cost", target_cost)
    raw = _core.plan(scn._inner, str(planner), seed, time, threads, stop, prior, stop_at_first, target_cost)
    # The planner scored its plan with the one evaluator inside the solve.
    metrics = dict(raw["metrics"]) if raw["metrics"] is not None else _evaluate_raw(scn, raw["poses"])[0]
    return plan_result(raw, seed, metrics, {"solve_s": raw["solve_s"]})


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
        "drivable", "safety", "cost", ...}``. With a time column and moving obstacles
        in the scenario, ``collision_free`` (and ``valid``) also say whether any pose
        meets a moving obstacle at its time (``collision_at`` where it first does);
        only the given instants are checked.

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


def sample_field(
    scenario: Scenario | str, nx: int = 40, ny: int = 40, prior: Any = None, field: dict[str, Any] | None = None
) -> dict[str, np.ndarray]:
    """Samples the force field on an ``nx`` x ``ny`` grid over the scenario's bounds.

    Returns ``{"xs": (nx,), "ys": (ny,), "attractive": (ny, nx, 2), "repulsive": (ny, nx, 2),
    "directive": (ny, nx, 2), "free": (ny, nx)}`` (paper eq. 2-5); ``prior`` is an optional
    ``(M, 2)`` prior path for the directive force. With ``field`` (a plan's
    :attr:`PlanResult.field`) the weights and prior path are that plan's (obstacles it did
    not know get its default beta); else the default weights.
    """
    scn = load_scenario(scenario)
    nx = check_int("nx", nx, 2)
    ny = check_int("ny", ny, 2)
    weights = None
    if field is not None:
        if not isinstance(field, dict):
            raise InvalidInputError(f"field: expected a plan's field dict (PlanResult.field), got {field!r:.60}")
        weights = field
        if prior is None and len(field.get("prior", ())) >= 2:
            prior = field["prior"]
    if prior is not None and not isinstance(prior, np.ndarray):
        prior = np.asarray(prior, dtype=np.float64)
    return dict(_core.sample_field(scn._inner, nx, ny, prior, weights))
