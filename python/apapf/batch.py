"""Batch runs: one planner over every task of a MovingAI ``.scen`` bucket range
(:func:`run_batch`), or over a list of scenarios of any kind (:func:`run_scenarios`),
in local worker processes or on a Dask cluster (:mod:`apapf.executor`), with a
results CSV and a summary table.

Each worker process loads the map once (:func:`apapf.maps.load_map` caches it) and
then builds one scenario per task on it. A task whose scenario cannot be built (the vehicle
fits at the start at no heading, a start or goal cell is blocked) is recorded with
status ``no_scenario`` and the reason in ``note``; it counts as a failure in the
success rate over all tasks, and is left out of the rate over buildable tasks.

``valid`` is the shared evaluator's verdict (``metrics["valid"]``: collision-free
along the swept motion, in the goal region, drivable); a planner's ``reached``
always agrees with it.
"""

from __future__ import annotations

import csv
import functools
import io
import math
import os
import statistics
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from ._atomic import write_text_atomic
from ._core import InvalidInputError

#: Columns of results.csv, in order.
RESULT_COLUMNS = (
    "task",
    "bucket",
    "status",
    "solve_s",
    "first_solution_s",
    "length",
    "cost",
    "min_clearance",
    "drivable",
    "valid",
    "note",
    "scenario",
)


def select_tasks(tasks: list[dict[str, Any]], buckets: tuple[int, int] | None = None, limit: int | None = None):
    """The tasks whose bucket is in the inclusive range ``buckets``, in file order,
    the first ``limit`` of them."""
    chosen = [t for t in tasks if buckets is None or buckets[0] <= t["bucket"] <= buckets[1]]
    if limit is not None:
        chosen = chosen[:limit]
    return chosen


def spaced_buckets(top: int, count: int) -> list[int]:
    """``count`` evenly spaced buckets of ``0 .. top``: ``round(i * top / (count - 1))``
    for ``i = 0 .. count - 1`` (one bucket: the middle one, ``round(top / 2)``),
    ascending -- the fixed-sample rule of docs/benchmarks.md (Real maps).

    Raises:
        InvalidInputError: ``count`` < 1 or more than the ``top + 1`` buckets.
    """
    if count < 1 or count > top + 1:
        raise InvalidInputError(f"count: must be 1 to {top + 1} (the buckets 0..{top}), got {count}")
    if count == 1:
        return [round(top / 2)]
    return sorted({round(i * top / (count - 1)) for i in range(count)})


def fixed_sample(tasks: list[dict[str, Any]], count: int, qualifies: Callable[[dict[str, Any]], bool]):
    """For each of ``count`` evenly spaced buckets (:func:`spaced_buckets` of the
    file's highest bucket), the first task in file order for which
    ``qualifies(task)`` holds (e.g. its scenario builds); a bucket where none
    qualifies contributes nothing. Planner-independent and deterministic."""
    if not tasks:
        return []
    chosen = []
    for bucket in spaced_buckets(max(t["bucket"] for t in tasks), count):
        first = next((t for t in select_tasks(tasks, (bucket, bucket)) if qualifies(t)), None)
        if first is not None:
            chosen.append(first)
    return chosen


def _first_solution_s(result) -> float | None:
    if result.history is not None:
        for row in result.history:
            if math.isfinite(row[3]):  # best_cost: inf before the first valid plan
                return float(row[0])
        return None
    return result.timing["solve_s"] if result.reached else None


def run_task(map_path: str, resolution: float | None, opts: dict[str, Any], task: dict[str, Any]) -> dict[str, Any]:
    """Plans one task on the map (loaded once per worker process: ``load_map``
    caches it); returns its results row. Runs in a worker, so it takes everything as
    arguments (a ``functools.partial`` of it is what the executor ships)."""
    import apapf

    from . import maps

    row = _empty_row(task["index"], task["bucket"])
    grid = maps.load_map(map_path, resolution=resolution)
    try:
        scn = grid.task_scenario(task, opts.get("vehicle"))
    except apapf.InvalidInputError as e:
        row.update(status="no_scenario", valid=False, note=str(e).split(": ", 1)[-1])
        return row
    return _plan_row(scn, opts, row)


def run_scenario(opts: dict[str, Any], item: dict[str, Any]) -> dict[str, Any]:
    """Plans one scenario shipped as scenario-file JSON (``{"index", "name", "json"}``,
    see :func:`run_scenarios`); returns its results row. Runs in a worker."""
    from ._core import parse_scenario
    from .scenario import Scenario

    scn = Scenario(parse_scenario(item["json"], "json", item["name"]))
    return _plan_row(scn, opts, _empty_row(item["index"], None))


def _empty_row(task: int, bucket: int | None) -> dict[str, Any]:
    row: dict[str, Any] = {k: None for k in RESULT_COLUMNS}
    row.update(task=task, bucket=bucket, note="")
    return row


def _plan_row(scn, opts: dict[str, Any], row: dict[str, Any]) -> dict[str, Any]:
    """``row`` filled with the plan of ``scn`` and its scores."""
    import apapf

    result = apapf.plan(
        scn, planner=opts["planner"], seed=opts["seed"], time=opts["time"], threads=1, prior=opts["prior"]
    )
    m = result.metrics
    clearance = m.get("min_clearance")
    valid = m.get("valid") is True
    row.update(
        status=result.status,
        solve_s=result.timing["solve_s"],
        first_solution_s=_first_solution_s(result),
        length=m.get("length"),
        cost=m.get("cost"),
        min_clearance=clearance,
        drivable=m.get("drivable"),
        valid=valid,
        scenario=scn.name,
    )
    if opts.get("keep_poses"):
        row["poses"] = result.poses
    return row


def interrupted_row(task: int, bucket: int | None, scenario: str | None = None) -> dict[str, Any]:
    """The results row of a task a stop request kept from finishing."""
    row = _empty_row(task, bucket)
    row.update(status="interrupted", valid=False, note="stopped by a signal before it finished", scenario=scenario)
    return row


def run_batch(
    map_path: str | os.PathLike[str],
    tasks: list[dict[str, Any]],
    *,
    planner: str = "apa-apf",
    time: float = 1.0,
    seed: int = 0,
    prior: str = "auto",
    resolution: float | None = None,
    vehicle: str | None = None,
    jobs: int = 1,
    executor: str = "local",
    on_done: Callable[[dict[str, Any]], None] | None = None,
    keep_poses: bool = False,
) -> list[dict[str, Any]]:
    """Plans every task in ``tasks`` (dicts from :func:`apapf.maps.load_scen`) on the
    map, in ``jobs`` local processes (``executor="local"``: spawned, so no thread
    state is inherited) or on the Dask scheduler ``executor="tcp://host:port"``
    (every worker must be able to read ``map_path``); see :mod:`apapf.executor`.
    Each run plans with one thread. Returns the rows in task order;
    ``on_done`` is called with each row as it finishes (progress bars); with
    ``keep_poses`` each planned row also holds its ``(N, 4)`` ``poses``.

    The workers are spawned, so a script calling this must guard its entry point
    with ``if __name__ == "__main__":`` (standard ``multiprocessing`` rule)."""
    from . import maps
    from .executor import make_executor, parse_executor

    parse_executor(executor)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InvalidInputError(f"jobs: must be an integer >= 1, got {jobs!r}")
    map_path = os.fspath(map_path)
    maps.load_map(map_path, resolution=resolution)  # fail here, once, on a bad map
    options = {
        "planner": planner,
        "time": float(time),
        "seed": int(seed),
        "prior": prior,
        "vehicle": vehicle,
        "keep_poses": keep_poses,
    }
    with make_executor(executor, jobs) as map_runs:
        return map_runs(functools.partial(run_task, map_path, resolution, options), tasks, on_done)


def run_scenarios(
    scenarios: list[Any],
    *,
    planner: str = "apa-apf",
    time: float = 1.0,
    seed: int = 0,
    prior: str = "auto",
    jobs: int = 1,
    executor: str = "local",
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Plans each of ``scenarios`` (:class:`apapf.Scenario`, built by the caller from
    any input: a built-in, a scenario file, a map task, CommonRoad) like
    :func:`run_batch`; row ``task`` is the scenario's index in the list. Each
    scenario travels to its worker as scenario-file JSON."""
    from .executor import make_executor, parse_executor

    parse_executor(executor)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InvalidInputError(f"jobs: must be an integer >= 1, got {jobs!r}")
    options = {"planner": planner, "time": float(time), "seed": int(seed), "prior": prior}
    items = [{"index": i, "name": s.name, "json": s.to_json()} for i, s in enumerate(scenarios)]
    with make_executor(executor, jobs) as map_runs:
        return map_runs(functools.partial(run_scenario, options), items, on_done)


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return str(v)


def results_csv(rows: Iterable[dict[str, Any]]) -> str:
    """results.csv text, columns :data:`RESULT_COLUMNS`; empty cells where undefined."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(RESULT_COLUMNS)
    for r in rows:
        w.writerow([_cell(r.get(k)) for k in RESULT_COLUMNS])
    return buf.getvalue()


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def summarize(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts and medians: ``tasks``, ``built`` (scenario buildable), ``reached``,
    ``valid``, ``success_rate`` (valid / tasks), ``success_rate_built`` (valid / built),
    medians of ``solve_s``, ``first_solution_s``, ``length`` and ``cost`` over valid plans."""
    built = [r for r in rows if r["status"] != "no_scenario"]
    valid = [r for r in rows if r["valid"]]

    def med(key: str) -> float | None:
        return _median([r[key] for r in valid if r[key] is not None])

    return {
        "tasks": len(rows),
        "built": len(built),
        "reached": sum(r["status"] == "reached" for r in rows),
        "valid": len(valid),
        "success_rate": len(valid) / len(rows) if rows else None,
        "success_rate_built": len(valid) / len(built) if built else None,
        "median_solve_s": med("solve_s"),
        "median_first_solution_s": med("first_solution_s"),
        "median_length": med("length"),
        "median_cost": med("cost"),
        "statuses": {s: sum(r["status"] == s for r in rows) for s in sorted({r["status"] for r in rows})},
    }


def _fmt(v: Any, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def summary_table(rows: list[dict[str, Any]]) -> str:
    """A plain-text table: one line per bucket and a total line."""
    header = f"{'bucket':>8} {'tasks':>5} {'built':>5} {'valid':>5} {'success':>8} {'first s':>8} {'length m':>9} {'cost':>7}"
    lines = [header]
    groups: dict[int, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(r["bucket"], []).append(r)
    for bucket, group in sorted(groups.items(), key=lambda g: (g[0] is None, g[0] or 0)) + [("all", rows)]:
        s = summarize(group)
        lines.append(
            f"{('-' if bucket is None else bucket)!s:>8} {s['tasks']:>5} {s['built']:>5} {s['valid']:>5} {_fmt(s['success_rate'], '8.1%')} "
            f"{_fmt(s['median_first_solution_s'], '8.3f')} {_fmt(s['median_length'], '9.1f')} {_fmt(s['median_cost'], '7.3f')}"
        )
    total = summarize(rows)
    lines.append(
        f"success {total['valid']}/{total['tasks']} ({_fmt(total['success_rate'], '.1%')}); "
        f"over buildable tasks {total['valid']}/{total['built']} ({_fmt(total['success_rate_built'], '.1%')}); "
        f"statuses {', '.join(f'{k} {v}' for k, v in total['statuses'].items())}; medians over valid plans"
    )
    return "\n".join(lines)


def write_results(rows: list[dict[str, Any]], out: str | os.PathLike[str]) -> Path:
    """Writes ``out/results.csv`` whole or not at all."""
    path = Path(out) / "results.csv"
    write_text_atomic(path, results_csv(rows))
    return path


def progress_callback(total: int, desc: str) -> tuple[Callable[[dict[str, Any]], None], Callable[[], None]]:
    """``(on_done, close)`` driving a tqdm bar on a terminal (nothing otherwise)."""
    try:
        from tqdm import tqdm
    except ImportError:  # the `progress` extra is not installed
        tqdm = None
    if tqdm is None or not sys.stderr.isatty():
        return (lambda row: None), (lambda: None)
    bar = tqdm(total=total, desc=desc, unit="task", leave=False)
    state = {"valid": 0}

    def on_done(row: dict[str, Any]) -> None:
        state["valid"] += bool(row["valid"])
        bar.set_postfix(valid=state["valid"], refresh=False)
        bar.update(1)

    return on_done, bar.close
