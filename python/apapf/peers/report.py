"""What ``apapf bench peers`` writes from its rows: the per-planner summary, the
head-to-head line against the best OMPL planner (``summary.md``) and the OMPL
benchmark log (``<suite>.log``, read by ``ompl_benchmark_statistics.py``)."""

from __future__ import annotations

import math
import platform
import socket
import statistics
import time as _time
from collections.abc import Sequence
from datetime import datetime
from typing import Any

import numpy as np

import apapf

from .runner import SNAPSHOT_TIMES
from .suites import MOVINGAI_MAPS, ROOMS_MAPS, ROS_MAPS, SuiteTask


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

    def what(t: SuiteTask) -> str:
        if t.scen:
            return f"MovingAI .scen task numbers at {t.resolution:g} m/cell, {t.vehicle}"
        return f"ROS rule task numbers k, {t.vehicle}"

    first = {}
    for t in tasks:
        first.setdefault(t.map, t)
    return "Tasks: " + "; ".join(f"{m} ({what(first[m])}): {', '.join(ks)}" for m, ks in per_map.items()) + "."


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
#: Values of the ``task_map`` enum: every built-in suite's maps, one fixed list, so
#: logs of several suites share one enum table in the database; a log of user maps
#: (``--maps``) appends its own.
_TASK_MAPS = ["paper-city", *MOVINGAI_MAPS, *ROOMS_MAPS, *ROS_MAPS]


def _task_maps(rows: list[dict[str, Any]]) -> list[str]:
    extra = [m for m in dict.fromkeys(r["map"] for r in rows) if m not in _TASK_MAPS]
    return [*_TASK_MAPS, *extra]


def _log_value(v: Any, kind: str, key: str, task_maps: list[str]) -> str:
    if v is None:
        return ""
    if kind == "BOOLEAN":
        return "1" if v else "0"
    if kind == "ENUM" and key == "map":
        return str(task_maps.index(v))
    if kind == "ENUM":
        return str(_STATUS.index(v)) if v in _STATUS else ("6" if v == "reached" else "4" if v == "timeout" else "0")
    return number_text(v) if isinstance(v, (float, np.floating, int, np.integer)) else str(v)


def number_text(v: float | int) -> str:
    """A number as the log's readers parse it: plain Python digits (``9.1e-05``, never
    numpy's ``np.float64(9.1e-05)``), ``inf`` for a non-finite value."""
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    f = float(v)
    return repr(f) if math.isfinite(f) else "inf"


def ompl_log_text(
    rows: list[dict[str, Any]], planners: Sequence[str], suite: str, budget: float, total_s: float, seed: int = 0
) -> str:
    """One experiment (the suite), each planner one run per task, with a progress block
    of ``time, best cost`` (valid plans as they improved)."""
    from .ompl_adapter import ompl_version

    task_maps = _task_maps(rows)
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
        "task_map|" + "|".join(task_maps),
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
            lines.append("".join(_log_value(r[key], kind, key, task_maps) + "; " for _, kind, key in _LOG_PROPERTIES))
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
                cells.append(f"{number_text(t)},{number_text(c)},;")
            lines.append("".join(cells))
        lines.append(".")
    return "\n".join(lines) + "\n"
