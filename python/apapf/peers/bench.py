"""``apapf bench peers``: our planners and OMPL's on the same tasks, with the same
footprint validity check, the same time budget and the same evaluator.

The suites, the per-run measurements, the outputs and the head-to-head rule are
specified in docs/benchmarks.md ("Peer benchmark"); the code is split along them:
:mod:`apapf.peers.suites` (task rules), :mod:`apapf.peers.runner` (one run, the
results rows) and :mod:`apapf.peers.report` (summary.md and the OMPL log).
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import time
from pathlib import Path

from .._atomic import write_text_atomic
from ..arguments import add_prior_option
from ..cli_common import SignalInterrupt
from ..experiments import csv_text, out_dir, positive
from .report import core_check_cost, head_to_head, ompl_log_text, summary_markdown, summary_rows
from .runner import COLUMNS, OUR_PLANNERS, finished, interrupted_row, parse_planners, run_bench, runs_of
from .suites import MAPS_RESOLUTION, MAPS_SUITE, SUITES, map_suite_tasks, suite_tasks

NAME = "peers"
HELP = "APA-APF, naive APF, our RRT family and OMPL's planners on the same tasks (results.csv, summary.md, OMPL .log)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--suite",
        default=None,
        choices=SUITES,
        help="task suite: paper-city (seeds 0..runs-1, default), movingai (Boston/Paris street maps, "
        "2 m/cell, paper car), rooms (Dragon Age rooms and a maze, 4 m/cell, paper car), ros (ROS maps, small robot)",
    )
    p.add_argument(
        "--maps",
        metavar="PATH[,PATH...]",
        help="a suite of your own maps instead: MovingAI .map files (the .scen beside each; the movingai task rule) "
        "and ROS map .yaml files (the ros task rule)",
    )
    p.add_argument(
        "--resolution",
        type=float,
        metavar="M",
        help=f"with --maps: metres per cell of the MovingAI maps (default {MAPS_RESOLUTION:g})",
    )
    p.add_argument(
        "--vehicle",
        metavar="V",
        help="with --maps: vehicle preset or TOML file (default: paper-car on MovingAI maps, small-robot on ROS maps)",
    )
    p.add_argument("--time", type=float, default=2.0, help="budget per run in seconds, every planner (default 2)")
    p.add_argument("--runs", type=int, default=3, help="tasks in the suite, spread over its maps (default 3)")
    p.add_argument(
        "--planners",
        default="all",
        help="comma-separated planners: ours (" + ", ".join(OUR_PLANNERS) + ") and "
        "ompl-<RRTConnect|RRTstar|InformedRRTstar|BITstar>-<reeds-shepp|dubins>; 'all' (default), "
        "'ours' or 'ompl'",
    )
    p.add_argument("--threads", type=int, default=1, help="APA-APF worker threads (default 1: OMPL runs on one)")
    add_prior_option(p)
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="runs at once with --executor local (default 1: in this process, one after another)",
    )
    p.add_argument(
        "--executor",
        default="local",
        metavar="local|tcp://HOST:PORT",
        help="where runs execute: local (default) or a Dask scheduler address (needs the `dask` extra)",
    )
    p.add_argument(
        "--data",
        default=None,
        metavar="DIR",
        help="map data folder with movingai/ and rosmaps/ (default $APAPF_DATA, else ../shared/data "
        "next to the repository)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")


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
    if args.maps is not None:
        if args.suite is not None:
            raise ValueError("--maps: a suite of your own maps replaces --suite; give one of them")
        if args.resolution is not None and not (math.isfinite(args.resolution) and args.resolution > 0):
            raise ValueError(f"--resolution: must be a positive number of metres, got {args.resolution}")
        paths = [Path(p.strip()) for p in args.maps.split(",") if p.strip()]
        tasks = map_suite_tasks(paths, args.runs, args.resolution, args.vehicle)
        args.suite = MAPS_SUITE
    else:
        given = [o for o, v in (("--resolution", args.resolution), ("--vehicle", args.vehicle)) if v is not None]
        if given:
            raise ValueError(f"{', '.join(given)}: only with --maps (the built-in suites fix scale and vehicle)")
        args.suite = args.suite or "paper-city"
        tasks = suite_tasks(args.suite, args.runs, args.data)
    out = out_dir(args.out)
    done: dict[tuple[str, str], dict] = {}
    started = time.perf_counter()
    try:
        rows, total = run_bench(
            tasks,
            budget,
            planners,
            args.threads,
            log=lambda s: print(s, file=sys.stderr, flush=True),
            executor=executor,
            jobs=args.jobs,
            on_row=lambda row: done.setdefault((row["task"], row["planner"]), row),
            prior=args.prior,
        )
    except SignalInterrupt as stop:
        # What finished is written; the other runs are listed as interrupted.
        rows = [done.get((t.id, p)) or interrupted_row(t, p, budget) for t, p in runs_of(tasks, planners)]
        _write_results(out, rows, planners, args.suite, budget, tasks, time.perf_counter() - started, None, args.prior)
        print(f"wrote {out / 'results.csv'}, {out / 'summary.md'} ({len(done)} of {len(rows)} runs finished)")
        print(f"apapf: interrupted by {signal.Signals(stop.signum).name}", file=sys.stderr)
        return stop.exit_code
    text, log = _write_results(out, rows, planners, args.suite, budget, tasks, total, tasks[0].scenario(), args.prior)
    from .plots import write_figure

    write_figure(log, out / "peers.png")
    print(text)
    print(f"wrote {out / 'results.csv'}, {out / 'summary.md'}, {log}, {out / 'peers.png'}")
    return 0


def _write_results(out, rows, planners, suite, budget, tasks, total, core, prior) -> tuple[str, Path]:
    """results.csv (every row), summary.md and the OMPL log (runs that finished);
    ``core``: the scenario whose footprint check is timed for the summary, or None."""
    write_text_atomic(out / "results.csv", csv_text(COLUMNS, ([r[c] for c in COLUMNS] for r in rows)))
    ran = finished(rows)
    summary = summary_rows(ran, planners)
    text = summary_markdown(
        summary, suite, budget, tasks, core_check_cost(core) if core is not None else None, head_to_head(ran, summary)
    )
    if "apa-apf" in planners:
        text += f"\nAPA-APF's prior paths: `--prior {prior}`.\n"
    if len(ran) < len(rows):
        text += f"\nInterrupted by a signal: {len(ran)} of {len(rows)} runs finished; the others are not counted.\n"
    write_text_atomic(out / "summary.md", text)
    log = out / f"{suite}.log"
    write_text_atomic(log, ompl_log_text(ran, planners, suite, budget, total))
    return text, log
