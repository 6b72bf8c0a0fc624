"""The result of planning: :class:`PlanResult`, built from the core's result dicts
by :func:`plan_result` (for :func:`apapf.plan` and :class:`apapf.AnytimePlanner`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["PlanResult", "json_safe", "plan_result"]


@dataclass
class PlanResult:
    """The outcome of :func:`apapf.plan`.

    Attributes:
        poses: ``(N, 4)`` float64 array of ``[x, y, theta, t]`` rows (m, m, rad, s);
            empty ``(0, 4)`` when the planner produced no plan.
        speeds: ``(N,)`` float64 array, the speed at each pose (m/s): the vehicle's
            speed throughout, or the speed profile among moving obstacles and for a
            timed goal; None where the source gives none.
        status: why the planner stopped, snake_case (``reached``, ``local_minimum``,
            ``collision``, ``step_limit``, ``timeout``, ``no_prior_path``, ``interrupted``
            (a stop token was set: the poses are the best plan so far), ``invalid_start``,
            ``invalid_goal``, ...).
        status_location: ``(x, y)`` where a local minimum or collision happened, else None.
        metrics: the evaluator's scores (``length, min_clearance, mean_clearance,
            smoothness, max_curvature, drivable, safety, cost``); None where undefined.
        planner, seed: what produced it.
        timing: seconds, ``solve_s`` (planning) and ``evaluate_s`` (scoring).
        progress: the planner's named progress values (``generations``, ``collision checks``, ...).
        history: for ``apa-apf``, the anytime curve as a ``(K, 8)`` float64 array with the
            columns :data:`apapf.HISTORY_COLUMNS` (``best_cost`` is inf before the first
            valid plan); None for other planners.
        tree: for the RRT family (``rrt``, ``rrt-star``, ``informed-rrt-star``), the latest
            search tree as an ``(E, 2, 2)`` float64 array of ``[parent, child]`` points
            (m); None for planners without a tree.
        status_detail: why the status holds when the planner knows more (``unreachable``:
            the free-space component sizes; ``blocked_start``: how far the car got); else None.
        priors: the planner's prior paths at the end (``apa-apf``: its bank, shortest
            first, each an ``(M, 2)`` float64 polyline, the one-segment start -> goal
            seed included): what it tried; None for planners without.
        field: the potential field the plan was rolled out in (``apa-apf``'s plans from
            :class:`apapf.AnytimePlanner`: the GA's weights ``{"attractive", "directive",
            "repulsive": {obstacle id: beta}, "default_repulsive"}`` and its ``"prior"``
            path, ``(M, 2)``); pass it to :func:`apapf.sample_field` to draw that field.
            None where the plan has none.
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
    status_detail: str | None = None
    speeds: np.ndarray | None = None
    field: dict[str, Any] | None = None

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
            "metrics": json_safe(self.metrics),
            "timing": json_safe(self.timing),
        }
        if self.status_location is not None:
            doc["status_location"] = list(self.status_location)
        if self.status_detail is not None:
            doc["status_detail"] = self.status_detail
        if self.speeds is not None:
            doc["speeds"] = json_safe(self.speeds.tolist())
        if self.progress:
            doc["progress"] = json_safe(self.progress)
        return doc


def json_safe(v: Any) -> Any:
    """``v`` with every non-finite float (also inside dicts, lists, tuples) as None."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_safe(x) for x in v]
    return v


def plan_result(raw: dict[str, Any], seed: int, metrics: dict[str, Any], timing: dict[str, float]) -> PlanResult:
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
        status_detail=raw.get("status_detail"),
        speeds=raw.get("speeds"),
        field=raw.get("field"),
    )
