"""CommonRoad's own reactive planner on every CommonRoad scenario in a folder.

The counterpart of ``scripts/commonroad_criteria.py`` (apapf's side): for each
``*.xml`` it runs ``commonroad-reactive-planner`` (PyPI, the sampling-based Frenet
planner of TUM) with the configuration the package ships (the dataclass defaults of
``ReactivePlannerConfiguration``: BMW 320i = vehicle type 2, dt 0.1 s, 6 s horizon,
replanning every 3 steps, 4 sampling levels), a reference path from
``commonroad-route-planner`` (the package's ``create_initial_ref_path`` and
``create_coordinate_system`` helpers: shortest route, default smoothing), and the re-planning
loop of the package's ``run_planner.py`` until the goal is reached, the planner finds
no trajectory, the goal's time window has passed, or the wall-clock limit expires.
The driven trajectory (shifted from the rear axle to the vehicle centre, as the
package's own ``create_full_solution_trajectory`` does) is written as a CommonRoad
solution (KS, the config's vehicle type, JB1) with ``CommonRoadSolutionWriter``, and
one CSV row per scenario goes to ``OUT/reactive_planner.csv``.

The reactive planner pins commonroad-io < 2025 and its own drivability-checker and
route-planner releases, which differ from apapf's environment, so it lives in its own
venv and this script runs with that interpreter, not ``./dev python``::

    python3.11 -m venv /tmp/rp && /tmp/rp/bin/pip install commonroad-reactive-planner
    /tmp/rp/bin/python scripts/compare_reactive_planner.py \\
        --dir $APAPF_DATA/commonroad --out /tmp/rp-compare/rp

``--single-process`` sets ``debug.multiproc=False``: with the shipped ``True`` a
kinematic-check worker that raises (e.g. a sample leaving the curvilinear projection
domain) never fills its queue, so the planner waits until the wall-clock limit; in one
process the same error surfaces at once and is recorded as the reason.

Judge the written solutions in apapf's environment, e.g.
``./dev apapf check SCENARIO.xml OUT/NAME/solution.xml``.
"""

from __future__ import annotations

import argparse
import csv
import logging
import math
import os
import signal
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

FIELDS = [
    "scenario",
    "status",
    "planning_wall_clock_s",
    "planner_compute_s",
    "steps",
    "duration_s",
    "reason",
]


class WallClockExceeded(Exception):
    """The per-scenario wall-clock limit expired inside a planning call."""


def _alarm(_signum, _frame):
    raise WallClockExceeded


def _imports():
    """The reactive planner's modules, or a clear error when they are missing."""
    try:
        from commonroad.common.file_reader import CommonRoadFileReader
        from commonroad.common.solution import CommonRoadSolutionWriter, Solution
        from commonroad_rp.reactive_planner import ReactivePlanner
        from commonroad_rp.utility.config import ReactivePlannerConfiguration
        from commonroad_rp.utility.evaluation import (
            create_full_solution_trajectory,
            create_planning_problem_solution,
        )
        from commonroad_rp.utility.utils_coordinate_system import (
            create_coordinate_system,
            create_initial_ref_path,
        )
    except ImportError as e:
        sys.exit(
            f"error: {e}. Run this with the interpreter of the venv holding "
            "commonroad-reactive-planner (e.g. /tmp/rp/bin/python), see the docstring."
        )
    return (
        CommonRoadFileReader,
        CommonRoadSolutionWriter,
        create_initial_ref_path,
        create_coordinate_system,
        ReactivePlanner,
        ReactivePlannerConfiguration,
        create_full_solution_trajectory,
        create_planning_problem_solution,
        Solution,
    )


def goal_time_end(planning_problem) -> int | None:
    """Last time step at which any goal state can still be reached."""
    ends = [
        s.time_step.end
        for s in planning_problem.goal.state_list
        if getattr(s, "time_step", None) is not None and hasattr(s.time_step, "end")
    ]
    return max(ends) if ends else None


def plan_problem(scenario, problem, deadline: float, mods, multiproc: bool) -> tuple:
    """The re-planning loop of the package's run_planner.py for one planning problem.

    Returns ``(status, reason, config, recorded states, planner compute seconds)``.
    """
    _, _, initial_ref_path, coordinate_system, reactive_planner, configuration = mods[:6]
    config = configuration()  # the defaults the package ships
    config.debug.show_plots = False
    config.debug.save_plots = False
    config.debug.show_evaluation_plots = False
    config.debug.multiproc = multiproc
    # The shipped default dt (0.1 s) is kept only when it is the scenario's: the
    # solution's time steps are the scenario's, so the planner must step with its dt.
    # The horizon (dt * time_steps_computation = 6 s by default) is kept.
    if not math.isclose(config.planning.dt, scenario.dt):
        horizon = config.planning.dt * config.planning.time_steps_computation
        config.planning.dt = scenario.dt
        config.planning.time_steps_computation = round(horizon / scenario.dt)
        config.planning.planning_horizon = horizon
    config.scenario = scenario
    config.planning_problem = problem
    config.general.name_scenario = str(scenario.scenario_id)
    planner = None
    try:
        # the package's own helpers: route planner -> shortest reference path ->
        # curvilinear frame with its default spline smoothing / adaptive resampling
        reference = initial_ref_path(scenario.lanelet_network, problem)
        planner = reactive_planner(config)
        planner.set_reference_path(coordinate_system=coordinate_system(reference))
        planner.record_state_and_input(planner.x_0)
        t_end = goal_time_end(problem)
        optimal = None
        while True:
            if planner.goal_reached():
                return "solved", "", config, planner.record_state_list, planner
            if time.perf_counter() > deadline:
                return "failed", "wall-clock limit", config, planner.record_state_list, planner
            if t_end is not None and planner.x_0.time_step >= t_end:
                reason = f"goal time window ended (step {t_end}) before the goal"
                return "failed", reason, config, planner.record_state_list, planner
            k = (len(planner.record_state_list) - 1) % config.planning.replanning_frequency
            if k == 0:
                planner.set_desired_velocity(current_speed=planner.x_0.velocity)
                optimal = planner.plan()
                if not optimal:
                    reason = "planner found no feasible, collision-free trajectory"
                    return "failed", reason, config, planner.record_state_list, planner
            planner.record_state_and_input(optimal[0].state_list[1 + k])
            planner.reset(
                initial_state_cart=planner.record_state_list[-1],
                initial_state_curv=(optimal[1][1 + k], optimal[2][1 + k]),
                collision_checker=planner.collision_checker,
                coordinate_system=planner.coordinate_system,
            )
    except WallClockExceeded:
        reason = "wall-clock limit (inside a planner call)"
        states = planner.record_state_list if planner is not None else []
        return "failed", reason, config, states, planner
    except Exception as e:  # the planner's own errors are results, not crashes
        reason = f"{type(e).__name__}: {e}".replace("\n", " ")[:300]
        states = planner.record_state_list if planner is not None else []
        return "error", reason, config, states, planner


def plan_scenario(path: Path, out: Path, limit_s: float, mods, multiproc: bool) -> dict:
    """Plan every planning problem of one scenario; write the solution; a CSV row."""
    reader, writer, *_, full_trajectory, make_solution, solution_cls = mods
    row = dict.fromkeys(FIELDS, "")
    row["scenario"] = path.stem
    t0 = time.perf_counter()
    deadline = t0 + limit_s
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, limit_s + 5.0)
    try:
        scenario, problems = reader(str(path)).open()
        results = []
        for problem in problems.planning_problem_dict.values():
            results.append((problem, *plan_problem(scenario, problem, deadline, mods, multiproc)))
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    row["planning_wall_clock_s"] = f"{time.perf_counter() - t0:.3f}"
    statuses = [r[1] for r in results]
    row["status"] = "solved" if all(s == "solved" for s in statuses) else statuses[-1]
    if len(results) > 1:
        solved = sum(s == "solved" for s in statuses)
        row["status"] = f"{row['status']} ({solved}/{len(results)} problems solved)"
    reasons = [f"problem {p.planning_problem_id}: {r}" if len(results) > 1 else r for p, _, r, *_ in results if r]
    row["reason"] = "; ".join(reasons)
    steps, durations, compute, pps = [], [], 0.0, []
    for problem, _, _, config, states, planner in results:
        if planner is not None:
            compute += sum(planner.planning_times)
        if not states:
            continue
        steps.append(len(states) - 1)
        durations.append((states[-1].time_step - states[0].time_step) * scenario.dt)
        trajectory = full_trajectory(config, states)
        solution = make_solution(config, trajectory, scenario, problem)
        pps.extend(solution.planning_problem_solutions)
    row["steps"] = "+".join(map(str, steps)) if steps else 0
    row["duration_s"] = "+".join(f"{d:.2f}" for d in durations)
    row["planner_compute_s"] = f"{compute:.3f}"
    if pps:
        (out / path.stem).mkdir(parents=True, exist_ok=True)
        writer(solution_cls(scenario.scenario_id, pps)).write_to_file(
            output_path=str(out / path.stem), filename="solution.xml", overwrite=True
        )
    return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_dir = Path(os.environ.get("APAPF_DATA", "")) / "commonroad"
    parser.add_argument("--dir", type=Path, default=default_dir, help="folder of *.xml")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--limit", type=float, default=60.0, help="wall-clock limit per scenario (s)")
    parser.add_argument(
        "--single-process",
        action="store_true",
        help="set debug.multiproc=False (the shipped default is True: kinematic checks "
        "in 6 worker processes; a worker that raises leaves the planner waiting forever)",
    )
    args = parser.parse_args()
    if not args.dir.is_dir():
        parser.error(f"--dir {args.dir} is not a directory (set APAPF_DATA or pass --dir)")
    files = sorted(args.dir.glob("*.xml"))
    if not files:
        parser.error(f"--dir {args.dir} holds no *.xml scenario")
    if not (args.limit > 0 and math.isfinite(args.limit)):
        parser.error("--limit must be a positive number of seconds")
    mods = _imports()
    warnings.filterwarnings("ignore")
    logging.getLogger("RP_LOGGER").setLevel(logging.ERROR)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for path in files:
        row = plan_scenario(path, args.out, args.limit, mods, not args.single_process)
        rows.append(row)
        print(
            f"{row['scenario']}: {row['status']} in {row['planning_wall_clock_s']} s, "
            f"{row['steps']} steps {row['reason']}",
            flush=True,
        )
    with (args.out / "reactive_planner.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {args.out / 'reactive_planner.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
