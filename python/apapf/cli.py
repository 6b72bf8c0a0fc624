"""The ``apapf`` command line (every command, option, status and exit code:
docs/cli.md).

Exit codes: 0 success, 2 planning failed (the status says why; plan.json and
plan.png are still written), 1 bad input (one line on stderr, no traceback),
130 / 143 stopped by SIGINT / SIGTERM (the best result so far is written where
the command can, with status ``interrupted``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

import apapf
from apapf.prior_file import read_prior_path

from ._atomic import write_text_atomic
from .arguments import add_prior_option, available_cores
from .cli_common import (
    EXIT_BAD_INPUT,
    EXIT_OK,
    EXIT_PLANNING_FAILED,
    INPUT_OPTIONS,
    Interruption,
    SignalInterrupt,
    UsageError,
    interruption_of,
    nonneg_int,
    out_dir,
    positive_int,
    scenario_from_args,
    signal_exit_code,
)

#: Options whose value may start with a minus sign (``--start -3,4,0``).
_NUMBER_LIST_OPTIONS = ("--start", "--goal")
_NEGATIVE_NUMBER = re.compile(r"-(\d|\.\d|inf|nan)", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """argparse that reports errors as one ``apapf: error: ...`` line with exit 1
    (argparse's own exit 2 would read as "planning failed")."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def _floats(text: str, n: int, what: str) -> tuple[float, ...]:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != n:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what} (numbers), got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return values


def _start(text: str) -> tuple[float, ...]:
    return _floats(text, 3, "x,y,theta (metres, metres, radians)")


def _goal(text: str) -> tuple[float, ...]:
    n = len(text.split(","))
    return _floats(text, 3 if n == 3 else 2, "x,y or x,y,theta (metres, metres, radians)")


def _budget(text: str) -> float:
    """A time budget in seconds: positive and at most apapf.MAX_TIME_S."""
    v = _positive_float(text)
    if v > apapf.MAX_TIME_S:
        raise argparse.ArgumentTypeError(f"at most {apapf.MAX_TIME_S:g} seconds (the documented maximum), got {text!r}")
    return v


def _positive(unit: str):
    """An argparse type: a positive finite number of ``unit``."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number of {unit}, got {text!r}") from None
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"must be a positive number of {unit}, got {text!r}")
        return v

    return parse


_positive_float = _positive("seconds")
_positive_metres = _positive("metres")
_positive_radians = _positive("radians")
_metres_per_cell = _positive("metres per cell")


SCENARIO_HELP = (
    "built-in name (e.g. paper-city:seed=7), scenario file (.toml/.json), MovingAI map (.map), "
    "ROS map (.yaml) or CommonRoad scenario (.xml)"
)
TIME_HELP = f"time budget in seconds (default 1, at most {apapf.MAX_TIME_S:g})"


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="apapf", description="APA-APF motion planning for car-like robots.")
    p.add_argument("--version", action="version", version=f"apapf {apapf.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    s = sub.add_parser("scenarios", help="list built-in scenarios, or export any scenario to a file")
    s.add_argument(
        "--export",
        nargs=2,
        metavar=("SCENARIO", "FILE"),
        help="write SCENARIO (any input kind, with the options below) to FILE (.toml or .json)",
    )
    _add_input_options(s)

    sub.add_parser("planners", help="list planners")
    sub.add_parser("vehicles", help="list vehicle presets")

    pl = sub.add_parser("plan", help="plan a path; writes DIR/plan.json and DIR/plan.png")
    pl.add_argument("scenario", metavar="SCENARIO", help=SCENARIO_HELP)
    pl.add_argument("--planner", default="apa-apf", help="planner name (see `apapf planners`; default apa-apf)")
    pl.add_argument("--seed", type=nonneg_int, default=0, help="random seed (default 0)")
    pl.add_argument("--time", type=_budget, default=1.0, help=TIME_HELP)
    pl.add_argument(
        "--threads",
        type=positive_int,
        default=None,
        help=f"worker threads (default: one per core this process may use, {available_cores()} here)",
    )
    add_prior_option(pl)
    pl.add_argument("--stop-at-first", action="store_true", help="stop at the first valid plan")
    pl.add_argument(
        "--target-cost", type=_finite_float, metavar="C", help="stop as soon as a valid plan costs at most C"
    )
    pl.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    pl.add_argument("--no-png", action="store_true", help="skip plan.png")
    pl.add_argument(
        "--export",
        type=_export_formats,
        metavar="csv,path,mcap,commonroad",
        help="also write DIR/plan.csv (x,y,theta,t), DIR/path.json (nav_msgs/Path shape), DIR/plan.mcap (ROS 2), "
        "DIR/solution.xml (CommonRoad solution; a CommonRoad scenario only)",
    )
    pl.add_argument("--frame", default="map", help="frame_id of path.json (default map)")
    _add_input_options(pl)

    ck = sub.add_parser(
        "check", help="judge a CommonRoad solution criterion by criterion, as CommonRoad's valid_solution; its cost"
    )
    ck.add_argument("scenario", metavar="SCENARIO.xml", help="the CommonRoad scenario")
    ck.add_argument("solution", metavar="SOLUTION.xml", help="the CommonRoad solution (e.g. plan --export commonroad)")
    ck.add_argument("--json", metavar="FILE", help="also write the verdict as JSON to FILE")

    d = sub.add_parser("demo", help="naive APF vs RRT vs APA-APF on paper-city; figures, summary.md, index.html")
    d.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    d.add_argument(
        "--budget", type=_positive_float, default=10.0, help="APA-APF optimisation budget in seconds (default 10)"
    )
    d.add_argument("--seed", type=nonneg_int, default=0, help="random seed of RRT and APA-APF (default 0)")
    d.add_argument("--threads", type=positive_int, default=2, help="APA-APF worker threads (default 2)")

    f = sub.add_parser("field", help="draw the attractive and repulsive force fields (paper Fig. 8a, 8b)")
    f.add_argument("scenario", metavar="SCENARIO", help=SCENARIO_HELP)
    f.add_argument("--grid", type=positive_int, default=30, help="samples per axis (default 30)")
    f.add_argument(
        "--prior",
        metavar="rrt|FILE",
        help="also draw the directive field (Fig. 8e) of a prior path into directive.png: "
        "'rrt' plans one with RRT, FILE is a CSV (x,y per line, optional header) or "
        "JSON ([[x, y], ...]) of points",
    )
    f.add_argument("--seed", type=nonneg_int, default=0, help="seed of the --prior rrt path (default 0)")
    f.add_argument("--out", required=True, metavar="DIR")
    _add_input_options(f)

    _add_batch_parser(sub)

    sm = sub.add_parser("sim", help="closed-loop driving simulation; writes DIR/sim.json and DIR/sim.gif")
    sm.add_argument(
        "scenario",
        metavar="SCENARIO",
        help="scripted built-in (street-drive, city-drive[:seed=N]), a scenario file with [[events]] and [[hidden]], "
        "or any other input (built-in, map, CommonRoad XML; no events)",
    )
    sm.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    sm.add_argument("--seed", type=nonneg_int, default=0, help="planner seed (default 0)")
    budget = sm.add_mutually_exclusive_group()
    budget.add_argument(
        "--cycles-generations",
        type=positive_int,
        default=2,
        metavar="N",
        help="GA generations per cycle: deterministic (default 2)",
    )
    budget.add_argument("--wall-clock", type=_budget, metavar="S", help="seconds of planning per cycle instead")
    sm.add_argument(
        "--cycle", type=_positive_float, default=0.2, help="planning/control cycle in seconds (default 0.2)"
    )
    sm.add_argument(
        "--max-time", type=_positive_float, default=300.0, help="simulated time limit in seconds (default 300)"
    )
    sm.add_argument("--sensor-range", type=_positive_float, default=25.0, help="sensor range in metres (default 25)")
    sm.add_argument(
        "--sensor-fov", type=_positive_float, default=2.1, help="sensor field of view in radians (default 2.1)"
    )
    sm.add_argument(
        "--no-occlusion",
        action="store_true",
        help="let the sensor see through obstacles (default: they hide what is behind)",
    )
    sm.add_argument("--population", type=positive_int, default=40, help="GA population (default 40)")
    add_prior_option(sm)
    sm.add_argument("--frames", type=positive_int, default=120, help="animation frames at most (default 120)")
    sm.add_argument(
        "--no-timing",
        action="store_true",
        help="write latency_ms as null, so deterministic runs give identical sim.json",
    )
    sm.add_argument("--no-animation", action="store_true", help="skip sim.gif")
    sm.add_argument("--mp4", action="store_true", help="also write sim.mp4 (when ffmpeg is on PATH)")
    sm.add_argument("--export", choices=["mcap"], help="also write DIR/sim.mcap (ROS 2 messages, the mcap extra)")
    _add_input_options(sm)

    from apapf import experiments

    ex = sub.add_parser("experiment", help="reproduce a figure of the paper (CSV + PNG)")
    ex_sub = ex.add_subparsers(dest="experiment", metavar="NAME", parser_class=_Parser)
    for module in experiments.load():
        e = ex_sub.add_parser(module.NAME, help=module.HELP)
        module.add_arguments(e)
        e.set_defaults(experiment_run=module.run)

    # Peer benchmarks (apapf.peers; OMPL is imported only when an OMPL planner runs).
    from apapf.peers import bench as peers_bench

    bn = sub.add_parser("bench", help="benchmarks against peer planners (OMPL)")
    bn_sub = bn.add_subparsers(dest="bench", metavar="NAME", parser_class=_Parser)
    bp = bn_sub.add_parser(peers_bench.NAME, help=peers_bench.HELP)
    peers_bench.add_arguments(bp)
    bp.set_defaults(bench_run=peers_bench.run)
    from apapf.peers import plots as peers_plots

    bq = bn_sub.add_parser(peers_plots.NAME, help=peers_plots.HELP)
    peers_plots.add_arguments(bq)
    bq.set_defaults(bench_run=peers_plots.run)
    from apapf.serve import command as serve_command

    sv = sub.add_parser(serve_command.NAME, help=serve_command.HELP)
    serve_command.add_arguments(sv)
    _add_input_options(sv)
    return p


def cmd_bench(args: argparse.Namespace) -> int:
    run = getattr(args, "bench_run", None)
    if run is None:
        raise UsageError("bench: name a benchmark (see `apapf bench --help`)")
    return run(args)


def cmd_experiment(args: argparse.Namespace) -> int:
    run = getattr(args, "experiment_run", None)
    if run is None:
        raise UsageError("experiment: name one of the experiments (see `apapf experiment --help`)")
    return run(args)


def cmd_scenarios(args: argparse.Namespace) -> int:
    if args.export:
        spec, file = args.export
        scenario_from_args(args, spec).export(file)
        print(f"wrote {file}")
        return EXIT_OK
    given = [f"--{k.replace('_', '-')}" for k in INPUT_OPTIONS if getattr(args, k, None) is not None]
    if given:
        raise UsageError(f"{', '.join(given)}: only with --export SCENARIO FILE")
    for name, description in apapf.list_scenarios():
        print(f"{name:<14} {description}")
    return EXIT_OK


def _finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def cmd_planners(args: argparse.Namespace) -> int:
    for name, description in apapf.list_planners():
        print(f"{name:<14} {description}")
    return EXIT_OK


def cmd_vehicles(args: argparse.Namespace) -> int:
    for name, description in apapf.list_vehicles():
        print(f"{name:<14} {description}")
    return EXIT_OK


def cmd_plan(args: argparse.Namespace) -> int:
    interruption = interruption_of(args)
    stop = interruption.graceful()
    if args.export and "commonroad" in args.export:
        from . import inputs

        if inputs.input_kind(args.scenario) != "commonroad":
            raise UsageError(f"--export commonroad: {args.scenario} is not a CommonRoad scenario (.xml)")
    scn = scenario_from_args(args)
    out = out_dir(args.out)
    result = _plan_with_progress(scn, args, stop)
    if interruption.signum is not None:
        # Also when the signal came before the solve started: the plan is what exists.
        result.status = "interrupted"
    doc = result.to_json_dict()
    doc["scenario"] = scn.name
    write_text_atomic(out / "plan.json", plan_json_text(doc))
    if result.history is not None:
        write_text_atomic(out / "progress.csv", progress_csv_text(result.history))
    if args.export:
        from .export import write_exports

        write_exports(result, out, [f for f in args.export if f not in ("mcap", "commonroad")], frame=args.frame)
        if "commonroad" in args.export:
            _write_commonroad_solution(args.scenario, scn, result, out / "solution.xml")
        if "mcap" in args.export:
            from .mcap_export import write_plan_mcap

            write_plan_mcap(out / "plan.mcap", scn, result, frame=args.frame)
    if interruption.exit_code is not None:
        # The figure takes longer than the 0.2 s a stopped command may take.
        print(f"{scn.name}: {result.planner} interrupted, best plan so far in {out / 'plan.json'}")
        return interruption.exit_code
    interruption.immediate()
    if not args.no_png:
        _save_plan_png(args.scenario, scn, result, out / "plan.png")
    m = result.metrics
    length = m.get("length")
    summary = f"{scn.name}: {result.planner} {result.status}"
    if result.status_location is not None:
        summary += f" at ({result.status_location[0]:.1f}, {result.status_location[1]:.1f})"
    if isinstance(length, (int, float)):
        summary += f", length {length:.1f} m"
    summary += f", {len(result.poses)} poses, solved in {result.timing['solve_s'] * 1e3:.2f} ms -> {out}"
    print(summary)
    if result.status_detail:
        print(f"  {result.status_detail}")
    return EXIT_OK if result.reached else EXIT_PLANNING_FAILED


def _write_commonroad_solution(spec: str, scn: apapf.Scenario, result: apapf.PlanResult, path: Path) -> None:
    """DIR/solution.xml: the plan as a CommonRoad solution of the scenario's planning problem."""
    from . import commonroad

    if len(result.poses) < 2:
        print(f"  no {path.name}: the plan has {len(result.poses)} pose(s), a CommonRoad trajectory needs two")
        return
    _, info = commonroad.load(spec)
    trajectory = commonroad.to_trajectory(
        result, info["dt"], initial_time_step=info["initial_time_step"], vehicle=scn.vehicle
    )
    commonroad.write_solution(
        path, spec, trajectory, info["planning_problem_id"], computation_time=result.timing.get("solve_s")
    )


def cmd_check(args: argparse.Namespace) -> int:
    from . import commonroad

    verdict = commonroad.check(args.scenario, args.solution)
    print(f"{args.solution} for {args.scenario}:")
    print(commonroad.format_report(verdict))
    if args.json:
        write_text_atomic(args.json, json.dumps(verdict, indent=1, default=_json_default) + "\n")
    return EXIT_OK if verdict["valid"] else EXIT_PLANNING_FAILED


def _json_default(value):
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _save_plan_png(spec: str, scn: apapf.Scenario, result: apapf.PlanResult, path: Path) -> None:
    """plan.png: a CommonRoad input is drawn as roads with its traffic over time."""
    from . import inputs

    if inputs.input_kind(spec) == "commonroad":
        from . import commonroad, plotting_commonroad

        _, info = commonroad.load(spec)
        plotting_commonroad.save_commonroad_png(scn, result, info, path)
    else:
        from . import plotting

        plotting.save_plan_png(scn, result, path)


def _plan_with_progress(scn: apapf.Scenario, args: argparse.Namespace, stop: apapf.StopToken) -> apapf.PlanResult:
    """Runs the plan; for budgets of half a second or more on a terminal, shows a
    time bar (the core releases the GIL, so it plans in a worker thread meanwhile,
    and signal handlers run in this one)."""
    kwargs = {
        "planner": args.planner,
        "seed": args.seed,
        "time": args.time,
        "threads": args.threads,
        "stop": stop,
        "prior": args.prior,
        "stop_at_first": args.stop_at_first,
        "target_cost": args.target_cost,
    }
    try:
        from tqdm import tqdm
    except ImportError:  # the `progress` extra is not installed
        tqdm = None
    if tqdm is None or args.time < 0.5 or not sys.stderr.isatty():
        return apapf.plan(scn, **kwargs)
    import threading
    import time

    outcome: dict[str, object] = {}

    def work() -> None:
        try:
            outcome["result"] = apapf.plan(scn, **kwargs)
        except BaseException as e:  # re-raised in the main thread
            outcome["error"] = e

    worker = threading.Thread(target=work, name="apapf-plan", daemon=True)
    started = time.monotonic()
    worker.start()
    with tqdm(
        total=args.time, unit="s", desc=f"{args.planner}", leave=False, bar_format="{desc}: {bar} {n:.1f}/{total:.1f} s"
    ) as bar:
        while worker.is_alive():
            worker.join(0.1)
            bar.n = min(time.monotonic() - started, args.time)
            bar.refresh()
    if "error" in outcome:
        raise outcome["error"]  # type: ignore[misc]
    return outcome["result"]  # type: ignore[return-value]


def progress_csv_text(history) -> str:
    """progress.csv: one row per APA-APF progress record (the anytime curve, paper
    Fig. 11); ``best_cost`` and the objectives are ``inf`` before the first valid plan."""
    integer = {"generation", "evaluations", "bank_size"}
    lines = [",".join(apapf.HISTORY_COLUMNS)]
    for row in history:
        cells = [str(int(v)) if name in integer else repr(float(v)) for name, v in zip(apapf.HISTORY_COLUMNS, row)]
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def cmd_demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    out = out_dir(args.out)
    results = run_demo(out, budget=args.budget, seed=args.seed, threads=args.threads, progress=sys.stderr.isatty())
    for key, run in results["runs"].items():
        length = run["length"]
        extra = f", length {length:.1f} m" if isinstance(length, (int, float)) else ""
        print(f"{key}: {run['planner']} {run['status']}{extra}, solved in {run['solve_s']:.3f} s")
    print(f"wrote {out / 'index.html'} and {out / 'summary.md'}")
    return EXIT_OK


def plan_json_text(doc: dict) -> str:
    """plan.json text: indented, one pose per line (readable and diff-friendly)."""
    rest = {k: v for k, v in doc.items() if k != "poses"}
    text = json.dumps(rest, indent=1, allow_nan=False)
    rows = ",\n".join("  " + json.dumps(row, allow_nan=False) for row in doc["poses"])
    poses = '"poses": [\n' + rows + "\n ]" if rows else '"poses": []'
    # Insert the poses after "seed" so the document reads status, planner, seed, poses, metrics...
    head, sep, tail = text.partition('\n "metrics"')
    return head + "\n " + poses + "," + sep + tail + "\n"


def cmd_field(args: argparse.Namespace) -> int:
    scn = scenario_from_args(args)
    # Read the prior path before writing anything, so a bad one leaves no half output.
    prior = read_prior_path(scn, args.prior, args.seed) if args.prior else None
    out = out_dir(args.out)
    samples = apapf.sample_field(scn, nx=args.grid, ny=args.grid)
    from . import plotting

    plotting.save_field_png(scn, samples, out / "field.png")
    print(f"wrote {out / 'field.png'}")
    if prior is not None:
        guided = apapf.sample_field(scn, nx=args.grid, ny=args.grid, prior=prior)
        plotting.save_directive_png(scn, guided, prior, out / "directive.png")
        print(f"wrote {out / 'directive.png'} (prior path of {len(prior)} points)")
    return EXIT_OK


def cmd_sim(args: argparse.Namespace) -> int:
    from .sim import run_sim_command

    return run_sim_command(args)


COMMANDS = {
    "scenarios": cmd_scenarios,
    "planners": cmd_planners,
    "vehicles": cmd_vehicles,
    "plan": cmd_plan,
    "field": cmd_field,
    "demo": cmd_demo,
    "experiment": cmd_experiment,
    "sim": cmd_sim,
    "bench": cmd_bench,
    "check": cmd_check,
}


# --- Real maps (MovingAI, ROS map_server), export and batch runs ---


def _export_formats(text: str) -> list[str]:
    from .export import parse_formats

    try:
        return parse_formats(text)
    except apapf.InvalidInputError as e:
        raise argparse.ArgumentTypeError(str(e).removeprefix("export: ")) from None


def _add_input_options(p: argparse.ArgumentParser) -> None:
    """The options that change a scenario (cli_common.INPUT_OPTIONS), for every
    command that reads one."""
    g = p.add_argument_group("task and vehicle (replace the scenario's)")
    g.add_argument(
        "--vehicle",
        metavar="NAME|FILE",
        help="vehicle preset (see `apapf vehicles`) or a .toml/.json file with a vehicle table as in scenario files",
    )
    g.add_argument(
        "--start", type=_start, metavar="X,Y,THETA", help="start pose (m, m, rad); negative values work: --start -3,4,0"
    )
    g.add_argument(
        "--goal", type=_goal, metavar="X,Y[,THETA]", help="goal position (m); with THETA also the goal heading (rad)"
    )
    g.add_argument("--goal-tolerance", type=_positive_metres, metavar="M", help="goal radius in metres")
    g.add_argument(
        "--heading-tolerance",
        type=_positive_radians,
        metavar="RAD",
        help="allowed heading error at the goal in radians (default pi/4)",
    )
    _add_map_options(p)


def _add_map_options(p: argparse.ArgumentParser) -> None:
    from .maps import DEFAULT_RESOLUTION

    g = p.add_argument_group("maps (SCENARIO is a MovingAI .map or a ROS map .yaml; see docs/maps.md)")
    g.add_argument(
        "--resolution",
        type=_metres_per_cell,
        metavar="M",
        help=f"MovingAI metres per cell (default {DEFAULT_RESOLUTION:g})",
    )
    g.add_argument("--scen", metavar="FILE", help="MovingAI .scen file of the task (with --task)")
    g.add_argument("--task", type=nonneg_int, metavar="K", help="task number in --scen, 0-based in file order")
    g.add_argument(
        "--unknown", choices=("blocked", "free"), help="ROS maps: unknown cells are blocked (default) or free"
    )


def _add_batch_parser(sub) -> None:
    b = sub.add_parser(
        "batch",
        help="plan every task of a MovingAI .scen bucket range, or each of several scenarios; results.csv + summary",
    )
    b.add_argument(
        "scenarios",
        nargs="+",
        metavar="SCENARIO",
        help="a MovingAI .map with --scen (every task of the file), or scenarios of any kind, one task each",
    )
    b.add_argument("--buckets", metavar="A-B", help="with --scen: inclusive bucket range (default: all)")
    b.add_argument(
        "--limit", type=positive_int, metavar="N", help="with --scen: at most N tasks (the first N in file order)"
    )
    b.add_argument("--planner", default="apa-apf", help="planner name (default apa-apf)")
    add_prior_option(b)
    b.add_argument("--time", type=_budget, default=1.0, help="time budget per task in seconds (default 1)")
    b.add_argument("--seed", type=nonneg_int, default=0, help="random seed of every task (default 0)")
    b.add_argument("--jobs", type=positive_int, default=1, help="worker processes (default 1)")
    b.add_argument(
        "--executor",
        default="local",
        metavar="local|tcp://HOST:PORT",
        help="where tasks run: local worker processes (default) or a Dask scheduler address "
        "(needs the `dask` extra; with --scen every worker must read MAP)",
    )
    b.add_argument("--out", required=True, metavar="DIR", help="output folder for results.csv")
    _add_input_options(b)


def cmd_batch(args: argparse.Namespace) -> int:
    from . import batch, maps

    if args.planner not in {name for name, _ in apapf.list_planners()}:
        raise UsageError(f"--planner: unknown planner {args.planner!r} (see `apapf planners`)")
    if args.vehicle is not None:
        apapf._core.load_vehicle(args.vehicle)  # an unknown preset or bad file fails here, not in every task
    common = {"planner": args.planner, "time": args.time, "seed": args.seed, "jobs": args.jobs, "prior": args.prior}
    common["executor"] = args.executor
    if args.scen is not None and args.task is None:
        if len(args.scenarios) != 1 or maps.map_kind(args.scenarios[0]) != "movingai":
            raise UsageError(f"--scen: the tasks of a .scen file run on one MovingAI .map, got {args.scenarios}")
        given = [f"--{k}" for k in ("start", "goal", "goal_tolerance", "heading_tolerance") if getattr(args, k)]
        if given:
            raise UsageError(f"{', '.join(given)}: the .scen tasks give start and goal; leave them out")
        (map_path,) = args.scenarios
        buckets = maps.parse_buckets(args.buckets) if args.buckets else None
        tasks = batch.select_tasks(maps.load_scen(args.scen), buckets, args.limit)
        if not tasks:
            raise UsageError(f"--buckets {args.buckets}: no task of {args.scen} is in that range")
        desc = f"{Path(map_path).stem} {args.planner}"
        keys = [(t["index"], t["bucket"], None) for t in tasks]

        def run(on_done):
            return batch.run_batch(
                map_path, tasks, resolution=args.resolution, vehicle=args.vehicle, on_done=on_done, **common
            )
    else:
        if args.buckets is not None or args.limit is not None:
            raise UsageError("--buckets, --limit: only with --scen FILE (the tasks of a MovingAI .scen file)")
        scenarios = [scenario_from_args(args, spec) for spec in args.scenarios]
        desc = f"{len(scenarios)} scenarios {args.planner}"
        keys = [(i, None, s.name) for i, s in enumerate(scenarios)]

        def run(on_done):
            return batch.run_scenarios(scenarios, on_done=on_done, **common)

    out = out_dir(args.out)
    finished: dict[int, dict] = {}
    show, close = batch.progress_callback(len(keys), desc)

    def on_done(row: dict) -> None:
        finished[row["task"]] = row
        show(row)

    interruption = interruption_of(args)
    try:
        rows = run(on_done)
    except SignalInterrupt:
        # Write what finished; the rest is marked, so results.csv still lists every task.
        rows = [finished.get(task) or batch.interrupted_row(task, bucket, name) for task, bucket, name in keys]
    finally:
        close()
    path = batch.write_results(rows, out)
    print(batch.summary_table(rows))
    print(f"wrote {path}")
    if interruption.exit_code is not None:
        done = f"{len(finished)} of {len(keys)} tasks finished"
        print(f"apapf: interrupted by {_signal_name(interruption.signum)}: {done}", file=sys.stderr)
        return interruption.exit_code
    return EXIT_OK


COMMANDS["batch"] = cmd_batch


def cmd_serve(args: argparse.Namespace) -> int:
    from .serve.command import run

    return run(args)


COMMANDS["serve"] = cmd_serve


def _one_line(message: object) -> str:
    return " ".join(str(message).split())


def number_lists_joined(argv: Sequence[str]) -> list[str]:
    """``argv`` with ``--start -3,4,0`` turned into ``--start=-3,4,0``: argparse
    would take a value starting with a minus sign for an option."""
    out: list[str] = []
    pending = False
    for arg in argv:
        if pending and _NEGATIVE_NUMBER.match(arg):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
        pending = arg in _NUMBER_LIST_OPTIONS
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``apapf`` console script; returns the exit code."""
    parser = build_parser()
    with Interruption() as interruption:
        try:
            args = parser.parse_args(number_lists_joined(sys.argv[1:] if argv is None else argv))
            if args.command is None:
                parser.print_help(sys.stderr)
                return EXIT_BAD_INPUT
            args.interruption = interruption
            return COMMANDS[args.command](args)
        except (UsageError, apapf.InvalidInputError, ValueError, OSError) as e:
            if interruption.exit_code is not None:
                # An error caused by the stop (e.g. a worker pool torn down) is not bad input.
                print(f"apapf: interrupted by {_signal_name(interruption.signum)}", file=sys.stderr)
                return interruption.exit_code
            if isinstance(e, OSError) and e.filename is not None and e.strerror:
                message = f"{e.filename}: {e.strerror}"
            else:
                message = str(e)
            print(f"apapf: error: {_one_line(message)}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except KeyboardInterrupt as e:
            signum = e.signum if isinstance(e, SignalInterrupt) else interruption.signum or signal.SIGINT
            print(f"apapf: interrupted by {_signal_name(signum)}", file=sys.stderr)
            return signal_exit_code(signum)


def _signal_name(signum: int | None) -> str:
    return signal.Signals(signum).name if signum is not None else "a signal"


def console_main() -> NoReturn:
    """The ``apapf`` console script: :func:`main`, then exit with its code. After
    SIGINT / SIGTERM, once every output is written and the streams are flushed, the
    process ends at once: tearing down the interpreter (numpy, the loaded modules)
    can take longer than the 0.2 s a stopped command has."""
    code = main()
    if code in (signal_exit_code(signal.SIGINT), signal_exit_code(signal.SIGTERM)):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    console_main()
