"""Plots of a peer benchmark from its OMPL benchmark log (``<suite>.log`` of
``apapf bench peers``): success rate, time to first valid plan and cost over time
per planner, the three views OMPL's Planner Arena gives.

The log is read the way OMPL reads it: ``ompl.tools.readBenchmarkLog`` (the
function behind ``ompl_benchmark_statistics.py``) turns it into an SQLite database,
and the figure is drawn from that database's ``runs`` and ``progress`` tables, so
any log in OMPL's format (ours or OMPL's own ``Benchmark`` output with the same
properties) can be plotted. ``apapf bench plot LOG --out PNG`` redraws a recorded run.
"""

from __future__ import annotations

import argparse
import os
import sqlite3
import tempfile
from pathlib import Path
from typing import Any

NAME = "plot"
HELP = "draw success rate, time to first valid plan and cost over time from a bench peers log (OMPL format)"


def load_log(path: str | os.PathLike[str]) -> dict[str, Any]:
    """``{"experiment", "time_limit", "planners": {name: {"solved": [bool], "first_valid":
    [s or None], "progress": [[(t, cost), ...] per run]}}}`` from an OMPL benchmark log;
    ``progress`` is the evaluator's cost of the plan held at each fixed time of the log
    (``cost at 100ms``, ...) and of the final plan at the run's end."""
    from ompl.tools import readBenchmarkLog

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such log file")
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "bench.db"
        try:
            readBenchmarkLog(str(db), [str(path)], False)
        except Exception as e:  # noqa: BLE001 - OMPL's reader raises bare exceptions
            raise ValueError(f"{path}: not an OMPL benchmark log: {e}") from None
        con = sqlite3.connect(db)
        try:
            name, limit = con.execute("SELECT name, timelimit FROM experiments").fetchone()
            cols = {r[1] for r in con.execute("PRAGMA table_info(runs)")}
            # OMPL's reader turns spaces in property names into underscores.
            first = "time_to_first_valid_plan" if "time_to_first_valid_plan" in cols else "time"
            # The plan held at each fixed time ("cost at 100ms", ...) and the final plan,
            # all scored by the same evaluator: the same points for every planner.
            fixed = sorted(
                (int(c[len("cost_at_") : -2]) / 1000.0, c)
                for c in cols
                if c.startswith("cost_at_") and c.endswith("ms")
            )
            select = ", ".join(
                ["p.name", "r.solved", f"r.{first}", "r.time", "r.best_cost", *(f"r.{c}" for _, c in fixed)]
            )
            planners: dict[str, Any] = {}
            for pname, solved, t_first, wall, final, *at in con.execute(
                f"SELECT {select} FROM runs r JOIN plannerConfigs p ON p.id = r.plannerid ORDER BY p.id, r.id"
            ):
                d = planners.setdefault(pname, {"solved": [], "first_valid": [], "progress": []})
                d["solved"].append(bool(solved))
                d["first_valid"].append(float(t_first) if solved and t_first is not None else None)
                series = [(t, float(c)) for (t, _), c in zip(fixed, at) if c is not None and t <= limit + 1e-9]
                if solved and final is not None and wall is not None:
                    series.append((max(float(wall), series[-1][0] if series else 0.0), float(final)))
                d["progress"].append(series)
        finally:
            con.close()
    return {"experiment": name, "time_limit": float(limit), "planners": planners}


def write_figure(log: str | os.PathLike[str], png: str | os.PathLike[str]) -> None:
    """Draws :func:`apapf.plotting_peers.peers_figure` of ``log`` into ``png`` (whole or not at all)."""
    from .. import plotting
    from ..plotting_peers import peers_figure

    plotting.save_figure(peers_figure(load_log(log)), png)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", metavar="LOG", help="an OMPL benchmark log, e.g. paper-city.log from apapf bench peers")
    p.add_argument("--out", required=True, metavar="PNG", help="the figure to write")


def run(args: argparse.Namespace) -> int:
    write_figure(args.log, args.out)
    print(f"wrote {args.out}")
    return 0
