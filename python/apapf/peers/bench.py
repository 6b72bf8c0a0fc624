"""``apapf bench peers``: our planners and OMPL's on the same tasks, with the same
footprint validity check, the same time budget and the same evaluator.

Suites: ``paper-city`` = the built-in map with seeds ``0 .. runs-1`` (one task per
seed, each planner once per task). MovingAI and ROS-map suites are not wired yet.

Per run (one row of ``results.csv``):

- ``solved``: the final plan is valid by :func:`apapf.evaluate` -- collision free,
  reaches the goal region, drivable (curvature within the vehicle's limit).
- ``shapely_collision_free``: the independent check of :mod:`apapf.check` on the
  plan densified to 0.25 m (empty if shapely is missing).
- ``first_valid_s``: time of the first plan valid by the evaluator. Ours: APA-APF's
  history (the first finite best cost: its genetic algorithm admits only valid,
  drivable plans); the others are polled every ``POLL_S`` through
  :class:`apapf.AnytimePlanner` and each new best plan is scored. OMPL: the time of
  its first exact solution if that solution is valid, else the first fixed time (or
  the end) whose solution is (see :mod:`apapf.peers.ompl_adapter`).
- final ``cost, length, min_clearance, mean_clearance, smoothness, safety,
  max_curvature``, and ``cost_at_<t>`` of the plan held at the fixed times
  (valid plans only; empty otherwise).
- ``validity_checks``: ours, the planner's ``collision checks`` progress value
  (footprint checks for APA-APF and naive APF; disc and segment checks for the RRT
  family, which plan prior paths for a disc); OMPL, calls of its validity callback.
  ``s_per_check`` = wall time / checks (everything the planner did, per check);
  ``callback_s_per_check`` (OMPL) = time inside the Python callback per call.
- ``cusps``: direction reversals in the plan (Reeds-Shepp may reverse; our
  evaluator scores every pose pair as forward driving, so a reversal reads as a kink).

Outputs in ``--out``: ``results.csv``, ``summary.md`` (per planner: success rate,
median time to first valid plan, median final cost, median cost at 1 s, checks),
and ``<suite>.log`` in OMPL's benchmark log format (one experiment, every planner,
one run per task, with progress blocks), which ``ompl_benchmark_statistics.py``
(shipped in the ``ompl`` wheel as ``ompl.tools.readBenchmarkLog``) loads into SQLite.
"""

from __future__ import annotations

import argparse
import functools
import math
import platform
import socket
import statistics
import time as _time
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

import apapf

from .._atomic import write_text_atomic
from ..experiments._runs import csv_text, out_dir, positive

NAME = "peers"
HELP = "APA-APF, naive APF, our RRT family and OMPL's planners on the same tasks (results.csv, summary.md, OMPL .log)"

OUR_PLANNERS: tuple[str, ...] = ("apa-apf", "naive-apf", "rrt", "rrt-star", "informed-rrt-star")
SUITES: tuple[str, ...] = ("paper-city",)
SNAPSHOT_TIMES: tuple[float, ...] = (0.1, 0.5, 1.0)
#: Polling interval of our planners' best plan (s).
POLL_S = 0.005

COLUMNS: tuple[str, ...] = (
    "suite", "task", "seed", "planner", "library", "space", "budget_s", "solved", "collision_free", "reaches_goal",
    "drivable", "shapely_collision_free", "first_valid_s", "first_solution_s", "wall_s", "cost", "length",
    "min_clearance", "mean_clearance", "smoothness", "safety", "max_curvature",
    *(f"cost_at_{t:g}s" for t in SNAPSHOT_TIMES),
    "validity_checks", "s_per_check", "callback_s_per_check", "cusps", "poses", "status",
)


def all_planners() -> list[str]:
    from .ompl_adapter import OMPL_PLANNERS, SPACES

    return [*OUR_PLANNERS, *(f"ompl-{p}-{s}" for p in OMPL_PLANNERS for s in SPACES)]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--suite", default="paper-city", choices=SUITES, help="task suite (default paper-city: seeds 0..runs-1)")
    p.add_argument("--time", type=float, default=2.0, help="budget per run in seconds, every planner (default 2)")
    p.add_argument("--runs", type=int, default=3, help="tasks in the suite (paper-city seeds 0..runs-1; default 3)")
    p.add_argument("--planners", default="all",
                   help="comma-separated planners: ours (" + ", ".join(OUR_PLANNERS) + ") and "
                        "ompl-<RRTConnect|RRTstar|InformedRRTstar|BITstar>-<reeds-shepp|dubins>; 'all' (default), "
                        "'ours' or 'ompl'")
    p.add_argument("--threads", type=int, default=1, help="APA-APF worker threads (default 1: OMPL runs on one)")
    p.add_argument("--jobs", type=int, default=1,
                   help="runs at once with --executor local (default 1: in this process, one after another)")
    p.add_argument("--executor", default="local", metavar="local|tcp://HOST:PORT",
                   help="where runs execute: local (default) or a Dask scheduler address (needs the `dask` extra)")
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


def suite_tasks(suite: str, runs: int) -> list[tuple[str, int]]:
    """``(scenario spec, seed)`` of each task."""
    if suite == "paper-city":
        return [(f"paper-city:seed={i}", i) for i in range(runs)]
    raise ValueError(f"--suite: unknown suite {suite!r}; known: {', '.join(SUITES)}")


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
    if planner == "apa-apf" and final is not None and final.history is not None:
        h = final.history
        finite = np.isfinite(h[:, 3])
        if finite.any():
            first_valid = float(h[np.argmax(finite), 0])
    if "time to first solution" in progress:
        first_any = float(progress["time to first solution"])
    checks = int(progress.get("collision checks", 0))
    return {
        "library": "apapf", "space": "", "poses_array": poses, "metrics": metrics, "first_valid_s": first_valid,
        "first_solution_s": first_any, "wall_s": wall, "snapshots": snapshots, "validity_checks": checks,
        "callback_s_per_check": None, "status": final.status if final is not None else "no plan", "series": series,
    }


def run_ompl(scn: apapf.Scenario, name: str, seed: int, budget: float) -> dict[str, Any]:
    from . import ompl_adapter

    _, planner, space = name.split("-", 2)
    r = ompl_adapter.solve(scn, planner, space, time=budget, seed=seed, snapshot_times=SNAPSHOT_TIMES)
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
                first_valid = ts
                break
        if first_valid is None and _is_valid(metrics):
            first_valid = wall
    series = [(t, c) for t, c in r.progress if math.isfinite(c)]
    return {
        "library": "ompl", "space": space, "poses_array": r.poses, "metrics": metrics, "first_valid_s": first_valid,
        "first_solution_s": r.first_solution_s, "wall_s": wall,
        "snapshots": {ts: (m if _is_valid(m) else None) for ts, m in snap.items()},
        "validity_checks": r.validity_checks,
        "callback_s_per_check": r.validity_s / r.validity_checks if r.validity_checks else None,
        "status": r.status, "series": series, "settings": r.settings,
    }


def _row(suite: str, task: str, seed: int, planner: str, budget: float, r: dict[str, Any], scn) -> dict[str, Any]:
    m = r["metrics"] or {}
    poses = r["poses_array"]
    checks = r["validity_checks"]
    row = {
        "suite": suite, "task": task, "seed": seed, "planner": planner, "library": r["library"], "space": r["space"],
        "budget_s": budget, "solved": _is_valid(r["metrics"]), "collision_free": m.get("collision_free"),
        "reaches_goal": m.get("reaches_goal"), "drivable": m.get("drivable"),
        "shapely_collision_free": _shapely_free(scn, poses), "first_valid_s": r["first_valid_s"],
        "first_solution_s": r["first_solution_s"], "wall_s": r["wall_s"],
        **{k: m.get(k) for k in ("cost", "length", "min_clearance", "mean_clearance", "smoothness", "safety", "max_curvature")},
        **{f"cost_at_{t:g}s": (r["snapshots"].get(t) or {}).get("cost") for t in SNAPSHOT_TIMES},
        "validity_checks": checks, "s_per_check": r["wall_s"] / checks if checks else None,
        "callback_s_per_check": r["callback_s_per_check"], "cusps": cusps(poses), "poses": len(poses),
        "status": r["status"],
    }
    row["_series"] = r["series"]
    return row


def run_one(suite: str, budget: float, threads: int, run: tuple[str, int, str]) -> dict[str, Any]:
    """One ``(task, seed, planner)`` run's results row (module level: executors ship it)."""
    task, seed, planner = run
    scn = apapf.load_scenario(task)
    if planner.startswith("ompl-"):
        r = run_ompl(scn, planner, seed, budget)
    else:
        r = run_ours(scn, planner, seed, budget, threads)
    return _row(suite, task, seed, planner, budget, r, scn)


def run_bench(suite: str, budget: float, runs: int, planners: Sequence[str], threads: int = 1,
              log=None, executor: str = "local", jobs: int = 1) -> tuple[list[dict[str, Any]], float]:
    """Runs every planner on every task, through :func:`apapf.executor.make_executor`
    (local with one job: in this process); returns the rows in task-then-planner
    order and the total seconds."""
    from ..executor import make_executor

    started = _time.perf_counter()
    todo = [(task, seed, planner) for task, seed in suite_tasks(suite, runs) for planner in planners]

    def on_done(row: dict[str, Any]) -> None:
        if log is not None:
            log(f"{row['task']} {row['planner']}: solved={row['solved']} first_valid_s={row['first_valid_s']} "
                f"cost={row['cost']}")

    with make_executor(executor, jobs, inline_single=True) as map_runs:
        rows = map_runs(functools.partial(run_one, suite, budget, threads), todo, on_done)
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
        out.append({
            "planner": p, "runs": len(rs), "success": sum(r["solved"] for r in rs) / len(rs),
            "median_first_valid_s": med_first if math.isfinite(med_first) else None,
            "median_cost": _median([r["cost"] for r in rs if r["solved"]]),
            "median_cost_at_1s": _median([r["cost_at_1s"] for r in rs if r["cost_at_1s"] is not None]),
            "median_checks": _median([r["validity_checks"] for r in rs]),
            "median_s_per_check": _median([r["s_per_check"] for r in rs if r["s_per_check"] is not None]),
            "median_callback_s_per_check": _median([r["callback_s_per_check"] for r in rs if r["callback_s_per_check"] is not None]),
            "shapely_failures": sum(1 for r in rs if r["shapely_collision_free"] is False),
        })
    return out


def _fmt(v: Any, spec: str = ".3g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return format(v, spec)
    return str(v)


def summary_markdown(summary: list[dict[str, Any]], suite: str, budget: float, runs: int, core_check_s: float | None) -> str:
    lines = [
        f"# apapf bench peers: {suite}, {runs} tasks, {budget:g} s per run",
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
    if core_check_s is not None:
        lines += ["", f"Core footprint check alone (`footprints_valid`, batch of random poses): {core_check_s:.2e} s per check."]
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

_STATUS = ["Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type", "Timeout",
           "Approximate solution", "Exact solution", "Crash", "Abort", "Infeasible"]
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
    *((f"cost at {int(t * 1000)}ms", "REAL", f"cost_at_{t:g}s") for t in SNAPSHOT_TIMES),
    ("validity checks", "INTEGER", "validity_checks"),
    ("seconds per validity check", "REAL", "s_per_check"),
    ("task seed", "INTEGER", "seed"),
)


def _log_value(v: Any, kind: str) -> str:
    if v is None:
        return ""
    if kind == "BOOLEAN":
        return "1" if v else "0"
    if kind == "ENUM":
        return str(_STATUS.index(v)) if v in _STATUS else ("6" if v == "reached" else "4" if v == "timeout" else "0")
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else "inf"
    return str(v)


def ompl_log_text(rows: list[dict[str, Any]], planners: Sequence[str], suite: str, budget: float, total_s: float,
                  seed: int = 0) -> str:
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
        "1 enum type",
        "status|" + "|".join(_STATUS),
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
            lines.append("".join(_log_value(r[key], kind) + "; " for _, kind, key in _LOG_PROPERTIES))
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
    out = out_dir(args.out)
    import sys

    rows, total = run_bench(args.suite, budget, args.runs, planners, args.threads,
                            log=lambda s: print(s, file=sys.stderr, flush=True), executor=executor, jobs=args.jobs)
    write_text_atomic(out / "results.csv", csv_text(COLUMNS, ([r[c] for c in COLUMNS] for r in rows)))
    summary = summary_rows(rows, planners)
    core = core_check_cost(apapf.load_scenario(suite_tasks(args.suite, 1)[0][0]))
    text = summary_markdown(summary, args.suite, budget, args.runs, core)
    write_text_atomic(out / "summary.md", text)
    write_text_atomic(out / f"{args.suite}.log", ompl_log_text(rows, planners, args.suite, budget, total))
    print(text)
    print(f"wrote {out / 'results.csv'}, {out / 'summary.md'}, {out / (args.suite + '.log')}")
    return 0
