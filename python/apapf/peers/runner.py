"""One run of ``apapf bench peers``: our planners through the background planner,
OMPL's through :mod:`apapf.peers.ompl_adapter`, every plan scored by
:func:`apapf.evaluate`; :func:`run_bench` runs a suite on an executor."""

from __future__ import annotations

import functools
import math
import time as _time
from collections.abc import Sequence
from typing import Any

import numpy as np

import apapf

from .suites import SuiteTask

OUR_PLANNERS: tuple[str, ...] = ("apa-apf", "naive-apf", "rrt", "rrt-star", "informed-rrt-star")
SNAPSHOT_TIMES: tuple[float, ...] = (0.1, 0.5, 1.0, 5.0)
#: Metrics recorded for the plan held at each of SNAPSHOT_TIMES (empty past the budget).
SNAPSHOT_METRICS: tuple[str, ...] = ("cost", "length", "min_clearance", "smoothness")
#: Polling interval of our planners' best plan (s).
POLL_S = 0.005

COLUMNS: tuple[str, ...] = (
    "suite",
    "task",
    "map",
    "task_index",
    "seed",
    "planner",
    "prior",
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


def _is_valid(m: dict[str, Any] | None) -> bool:
    # The core's one validity definition (collision-free, in the goal region, drivable).
    return bool(m) and m.get("valid") is True


def _score(scn: apapf.Scenario, poses: np.ndarray | None) -> dict[str, Any] | None:
    return apapf.evaluate(scn, poses) if poses is not None and len(poses) else None


def _shapely_free(scn: apapf.Scenario, poses: np.ndarray) -> bool | None:
    try:
        from ..check import collisions, densify

        return not collisions(scn, densify(poses, 0.25)) if len(poses) else None
    except ImportError:  # shapely (the test extra) is missing
        return None


def run_ours(
    scn: apapf.Scenario, planner: str, seed: int, budget: float, threads: int, prior: str = "auto"
) -> dict[str, Any]:
    """One run of our planner through the background planner, its best plan polled;
    ``prior`` is APA-APF's prior-path generator."""
    snapshots: dict[float, dict[str, Any] | None] = {}
    first_valid: float | None = None
    first_any: float | None = None
    series: list[tuple[float, float]] = []
    last_key = None
    with apapf.AnytimePlanner(scn, planner=planner, seed=seed, threads=threads, prior=prior) as ap:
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
    timed = float(progress.get("time to first solution", math.inf))
    if math.isfinite(timed):
        first_any = timed
        if planner == "apa-apf":
            # APA-APF's own clock: it only ever takes a plan that is valid and drivable
            # by this evaluator, so its first solution is its first valid plan, timed
            # inside solve as exactly as OMPL's (polling would add up to POLL_S). A
            # known answer (start in the goal region) has no such time: the poll's stays.
            first_valid = first_any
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


def _row(
    task: SuiteTask, planner: str, budget: float, r: dict[str, Any], scn: apapf.Scenario, prior: str
) -> dict[str, Any]:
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
        "prior": prior if planner == "apa-apf" else "",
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
        "cusps": m.get("cusps"),
        "poses": len(poses),
        "status": r["status"],
        **dict(zip(("start_x", "start_y", "start_theta"), (float(v) for v in scn.start))),
        "goal_x": float(goal["x"]),
        "goal_y": float(goal["y"]),
        "goal_tolerance": float(goal["tolerance"]),
    }
    row["_series"] = r["series"]
    return row


def runs_of(tasks: Sequence[SuiteTask], planners: Sequence[str]) -> list[tuple[SuiteTask, str]]:
    """The ``(task, planner)`` runs of a benchmark, in the order of its rows."""
    return [(task, planner) for task in tasks for planner in planners]


def interrupted_row(task: SuiteTask, planner: str, budget: float) -> dict[str, Any]:
    """The row of a run that a signal stopped before it finished: identified, status
    ``interrupted``, no measurement (summaries leave it out)."""
    row: dict[str, Any] = dict.fromkeys(COLUMNS)
    row.update(
        suite=task.suite,
        task=task.id,
        map=task.map,
        task_index=task.index,
        seed=task.seed,
        planner=planner,
        prior="",
        library="ompl" if planner.startswith("ompl-") else "apapf",
        budget_s=budget,
        solved=False,
        status="interrupted",
        _series=[],
    )
    return row


def finished(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows of runs that ran to their end (not stopped by a signal)."""
    return [r for r in rows if r["status"] != "interrupted"]


def run_one(budget: float, threads: int, prior: str, run: tuple[SuiteTask, str]) -> dict[str, Any]:
    """One ``(task, planner)`` run's results row (module level: executors ship it)."""
    task, planner = run
    scn = task.scenario()
    if planner.startswith("ompl-"):
        r = run_ompl(scn, planner, task.seed, budget)
    else:
        r = run_ours(scn, planner, task.seed, budget, threads, prior)
    return _row(task, planner, budget, r, scn, prior)


def run_bench(
    tasks: Sequence[SuiteTask],
    budget: float,
    planners: Sequence[str],
    threads: int = 1,
    log=None,
    executor: str = "local",
    jobs: int = 1,
    on_row=None,
    prior: str = "auto",
) -> tuple[list[dict[str, Any]], float]:
    """Runs every planner on every task (from :func:`suite_tasks`), through
    :func:`apapf.executor.make_executor` (local with one job: in this process);
    returns the rows in task-then-planner order and the total seconds. ``on_row``
    gets each row as its run finishes (what a stopped benchmark still has)."""
    from ..executor import make_executor

    started = _time.perf_counter()
    todo = runs_of(tasks, planners)

    def on_done(row: dict[str, Any]) -> None:
        if on_row is not None:
            on_row(row)
        if log is not None:
            log(
                f"{row['task']} {row['planner']}: solved={row['solved']} first_valid_s={row['first_valid_s']} "
                f"cost={row['cost']}"
            )

    with make_executor(executor, jobs, inline_single=True) as map_runs:
        rows = map_runs(functools.partial(run_one, budget, threads, prior), todo, on_done)
    return rows, _time.perf_counter() - started
