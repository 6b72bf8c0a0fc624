"""Paper Fig. 6 and 7: RRT nodes per iteration with elliptic sampling limits.

``apapf experiment fig7 --runs 50 --iterations 10 --out DIR`` runs ``--runs``
independent sequences of ``--iterations`` RRT iterations on the scenario (default
``paper-city``), for a disc of the vehicle's half-width as the ``rrt`` planner plans
(paper section III): iteration k+1 samples only inside the ellipse whose foci are
start and goal and whose major axis is iteration k's path length. The same runs,
with the same seeds, are repeated as plain restarts (no limit) for comparison.

Outputs (each written whole or not at all):

- ``fig7.csv``: ``run,iteration,nodes,path_length`` for the elliptic limit
  (``iteration`` 1-based, ``path_length`` the iteration's simplified path in metres,
  empty when the iteration found no path);
- ``fig7_restarts.csv``: the same columns for plain restarts;
- ``fig7.png``: mean nodes per iteration with a mean +- std band and quartiles, both curves;
- ``fig6.png``: run 1's trees at iterations 1, 2 and the last, with the ellipse each sampled in;
- ``fig7_summary.md``: the table of means and the paper's claim checked;
- with ``--random-tasks N``: ``fig7_tasks.csv`` (one row per random task of the same
  map, iterations 1-2 of every run: :data:`TASK_COLUMNS`) and a section of the summary
  with the share of tasks where the claim holds.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

import apapf
from apapf import _core
from apapf._atomic import write_text_atomic
from apapf.cli_common import SignalInterrupt, nonneg_int, positive_int
from apapf.experiments import _runs

NAME = "fig7"
HELP = "RRT nodes per iteration with elliptic sampling limits vs plain restarts (paper Fig. 6, 7)"

CSV_COLUMNS = ("run", "iteration", "nodes", "path_length")


def _nonneg_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of metres, got {text!r}") from None
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"expected a non-negative number of metres, got {text!r}")
    return v


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--runs", type=positive_int, default=50, help="independent runs (default 50)")
    parser.add_argument("--iterations", type=positive_int, default=10, help="RRT iterations per run (default 10)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument(
        "--scenario",
        default="paper-city",
        metavar="SCENARIO",
        help="built-in name or scenario file (default paper-city)",
    )
    parser.add_argument("--seed", type=nonneg_int, default=0, help="seed the run seeds are derived from (default 0)")
    parser.add_argument(
        "--limit-length",
        choices=("raw", "simplified"),
        default="raw",
        help="which length of iteration k's path is the next ellipse's major axis: "
        "the tree path (raw, the rrt planner's default) or the shortcut path",
    )
    parser.add_argument(
        "--margin", type=_nonneg_float, default=0.0, help="clearance added to the vehicle's half-width (m, default 0)"
    )
    parser.add_argument(
        "--random-tasks",
        type=nonneg_int,
        default=0,
        metavar="N",
        help="also run iterations 1-2 of every run on N seeded random tasks of the same map "
        "(start and goal where the vehicle fits, >= 100 m apart): fig7_tasks.csv (default 0)",
    )


def run_seed(seed: int, run: int) -> int:
    """The seed of run ``run`` (0-based): independent streams for every ``(seed, run)``
    pair, so runs of different ``--seed`` values never share a seed by accident."""
    return int(np.random.SeedSequence([seed, run]).generate_state(1, dtype=np.uint64)[0])


def simulate(
    scenario: apapf.Scenario,
    *,
    runs: int,
    iterations: int,
    seed: int,
    limit_length: str = "raw",
    margin: float = 0.0,
) -> dict[str, Any]:
    """Runs the experiment and returns ``{"elliptic": rows, "restarts": rows,
    "trees": run 1's elliptic iterations (with trees), "stop": the SignalInterrupt
    that ended it early, or None}``; rows are ``(run, iteration, nodes, path_length,
    best_length, major_axis)`` tuples (1-based counters; lengths None without a path,
    ``major_axis`` None for the whole bounds) of the runs that finished, both kinds."""

    def one_run(r: int) -> dict[str, list[dict[str, Any]]]:
        s = run_seed(seed, r)
        return {
            key: _core.elliptic_rrt_iterations(
                scenario._inner, iterations, s, limited, limit_length, margin, limited and r == 0
            )
            for key, limited in (("elliptic", True), ("restarts", False))
        }

    done, stop = _runs.gather(one_run(r) for r in _runs.progress(range(runs), "fig7"))
    rows: dict[str, list[tuple[Any, ...]]] = {"elliptic": [], "restarts": []}
    for r, kinds in enumerate(done):
        for key, its in kinds.items():
            rows[key].extend(
                (r + 1, it["index"] + 1, int(it["nodes"]), it["path_length"], it["best_length"], it["major_axis"])
                for it in its
            )
    trees = done[0]["elliptic"] if done else []
    return {"elliptic": rows["elliptic"], "restarts": rows["restarts"], "trees": trees, "stop": stop}


#: Smallest start-goal distance of a random task (m).
RANDOM_TASK_MIN_DISTANCE = 100.0

TASK_COLUMNS = (
    "task",
    "start_x",
    "start_y",
    "goal_x",
    "goal_y",
    "distance",
    "mean_first_length",
    "route_ratio",
    "mean_nodes_1",
    "mean_nodes_2",
    "ratio_2_1",
    "restarts_ratio_2_1",
    "runs_with_a_first_path",
)


def random_tasks(
    scenario: apapf.Scenario, n: int, seed: int, min_distance: float = RANDOM_TASK_MIN_DISTANCE
) -> list[apapf.Scenario]:
    """``n`` tasks on ``scenario``'s map, from a generator seeded with ``(seed, 7)``
    alone (never from a planner's result): start and goal drawn uniformly in the
    bounds less 5 m until the vehicle fits at the start (heading 0) and at the goal
    (heading 0 or pi/2), at least ``min_distance`` apart."""
    rng = np.random.default_rng([seed, 7])
    x0, y0, x1, y1 = scenario.bounds
    out: list[apapf.Scenario] = []
    for _ in range(1_000_000):
        if len(out) == n:
            return out
        sx, sy, gx, gy = rng.uniform([x0 + 5, y0 + 5, x0 + 5, y0 + 5], [x1 - 5, y1 - 5, x1 - 5, y1 - 5])
        if math.hypot(gx - sx, gy - sy) < min_distance:
            continue
        try:
            task = scenario.with_task(start=(float(sx), float(sy), 0.0), goal=(float(gx), float(gy)))
        except ValueError:  # the vehicle does not fit at the start, or the goal is in an obstacle
            continue
        # The vehicle must fit at the goal too (heading 0 or pi/2), or no path can end there.
        if any(apapf.evaluate(task, np.array([[gx, gy, th]]))["collision_free"] for th in (0.0, math.pi / 2)):
            out.append(task)
    raise ValueError(f"--random-tasks: found only {len(out)} of {n} tasks at least {min_distance} m apart")


def task_rows(
    tasks: list[apapf.Scenario], *, runs: int, seed: int, limit_length: str, margin: float
) -> tuple[list[dict[str, Any]], SignalInterrupt | None]:
    """Iterations 1 and 2 of ``runs`` runs (the run seeds of the main experiment) on
    each task, elliptic and plain restarts: one row of :data:`TASK_COLUMNS` per task
    that finished, and the SignalInterrupt that ended it early (or None).
    ``route_ratio`` = mean first path length / straight distance."""

    def one_task(k: int, scn: apapf.Scenario) -> dict[str, Any]:
        nodes: dict[str, list[tuple[int, int]]] = {"elliptic": [], "restarts": []}
        first_lengths = []
        for r in range(runs):
            for key, limited in (("elliptic", True), ("restarts", False)):
                its = _core.elliptic_rrt_iterations(
                    scn._inner, 2, run_seed(seed, r), limited, limit_length, margin, False
                )
                if len(its) == 2 and its[0]["path_length"] is not None:
                    nodes[key].append((int(its[0]["nodes"]), int(its[1]["nodes"])))
                    if limited:
                        first_lengths.append(float(its[0]["path_length"]))

        def ratio(pairs):
            m = np.mean(pairs, axis=0) if pairs else None
            return (float(m[0]), float(m[1]), float(m[1] / m[0])) if m is not None and m[0] > 0 else (math.nan,) * 3

        n1, n2, r21 = ratio(nodes["elliptic"])
        sx, sy, _ = scn.start
        gx, gy = scn.goal["x"], scn.goal["y"]
        d = math.hypot(gx - sx, gy - sy)
        mean_len = float(np.mean(first_lengths)) if first_lengths else math.nan
        return {
            "task": k,
            "start_x": sx,
            "start_y": sy,
            "goal_x": gx,
            "goal_y": gy,
            "distance": d,
            "mean_first_length": mean_len,
            "route_ratio": mean_len / d,
            "mean_nodes_1": n1,
            "mean_nodes_2": n2,
            "ratio_2_1": r21,
            "restarts_ratio_2_1": ratio(nodes["restarts"])[2],
            "runs_with_a_first_path": len(first_lengths),
        }

    return _runs.gather(one_task(k, scn) for k, scn in _runs.progress(list(enumerate(tasks)), "fig7 tasks"))


def tasks_markdown(rows: list[dict[str, Any]], runs: int) -> str:
    """The random-task section of fig7_summary.md."""
    ratios = np.array([r["ratio_2_1"] for r in rows], dtype=float)
    ok = ratios[np.isfinite(ratios)]
    lines = [
        "",
        f"Random tasks ({len(rows)}, >= {RANDOM_TASK_MIN_DISTANCE:.0f} m apart, {runs} runs each, iterations 1-2):",
        "",
        "| task | distance (m) | route / distance | mean nodes it. 1 | it. 2 | ratio elliptic | ratio restarts |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['task']} | {r['distance']:.0f} | {r['route_ratio']:.2f} | {r['mean_nodes_1']:.0f} | "
            f"{r['mean_nodes_2']:.0f} | {r['ratio_2_1']:.2f} | {r['restarts_ratio_2_1']:.2f} |"
        )
    if len(ok):
        lines += [
            "",
            f"Tasks where iteration 2 has <= 50 % of iteration 1's nodes: {int(np.sum(ok <= 0.5))}/{len(ok)}; "
            f"median ratio {np.median(ok):.2f} (tasks without a first path: {len(rows) - len(ok)}).",
        ]
    return "\n".join(lines) + "\n"


def csv_text(rows) -> str:
    """``run,iteration,nodes,path_length`` lines; an iteration without a path has an empty length."""
    lines = [",".join(CSV_COLUMNS)]
    for run, iteration, nodes, length, *_ in rows:
        lines.append(f"{run},{iteration},{nodes},{'' if length is None else repr(float(length))}")
    return "\n".join(lines) + "\n"


def node_matrix(rows, runs: int, iterations: int) -> np.ndarray:
    """Nodes as a ``(runs, iterations)`` array."""
    m = np.zeros((runs, iterations))
    for run, iteration, nodes, *_ in rows:
        m[run - 1, iteration - 1] = nodes
    return m


def length_matrix(rows, runs: int, iterations: int, column: int = 3) -> np.ndarray:
    """Path lengths (``column`` 3), best lengths so far (4) or the sampled ellipse's
    major axis (5) as ``(runs, iterations)``, NaN where none."""
    m = np.full((runs, iterations), np.nan)
    for row in rows:
        if row[column] is not None:
            m[row[0] - 1, row[1] - 1] = row[column]
    return m


def ellipse_coverage(scenario: apapf.Scenario, major_axes: np.ndarray, samples: int = 200) -> np.ndarray:
    """Fraction of the bounds' area inside the ellipse with foci start and goal and
    each given major axis (NaN, the whole bounds, counts as 1), on a ``samples`` x
    ``samples`` grid of cell centres."""
    x0, y0, x1, y1 = scenario.bounds
    xs = x0 + (np.arange(samples) + 0.5) * (x1 - x0) / samples
    ys = y0 + (np.arange(samples) + 0.5) * (y1 - y0) / samples
    X, Y = np.meshgrid(xs, ys)
    sx, sy, _ = scenario.start
    gx, gy = scenario.goal["x"], scenario.goal["y"]
    focal_sums = np.sort((np.hypot(X - sx, Y - sy) + np.hypot(X - gx, Y - gy)).ravel())
    axes = np.asarray(major_axes, dtype=float)
    inside = np.searchsorted(focal_sums, np.where(np.isnan(axes), np.inf, axes), side="right")
    return inside / focal_sums.size


def covering_major_axis(scenario: apapf.Scenario) -> float:
    """The smallest major axis whose ellipse (foci start and goal) contains the whole
    bounds: the largest focal-distance sum over the four corners (both are convex)."""
    x0, y0, x1, y1 = scenario.bounds
    sx, sy, _ = scenario.start
    gx, gy = scenario.goal["x"], scenario.goal["y"]
    return max(math.hypot(cx - sx, cy - sy) + math.hypot(cx - gx, cy - gy) for cx in (x0, x1) for cy in (y0, y1))


def summary(
    result: dict[str, Any], runs: int, iterations: int, scenario: apapf.Scenario | None = None
) -> dict[str, Any]:
    """Means per iteration and the paper's Fig. 7 claim checked: mean nodes at iteration
    2 <= 50 % of iteration 1, and path lengths non-increasing over the iterations."""
    out: dict[str, Any] = {}
    for key in ("elliptic", "restarts"):
        nodes = node_matrix(result[key], runs, iterations)
        lengths = length_matrix(result[key], runs, iterations)
        best = length_matrix(result[key], runs, iterations, column=4)
        mean = nodes.mean(axis=0)
        steps = np.diff(lengths, axis=1)
        monotone_runs = int(np.sum(np.all((steps <= 1e-9) | np.isnan(steps), axis=1))) if iterations > 1 else runs
        out[key] = {
            "mean_nodes": mean.tolist(),
            "std_nodes": nodes.std(axis=0).tolist(),
            "mean_length": np.nanmean(lengths, axis=0).tolist()
            if np.any(np.isfinite(lengths))
            else [math.nan] * iterations,
            "mean_best_length": np.nanmean(best, axis=0).tolist()
            if np.any(np.isfinite(best))
            else [math.nan] * iterations,
            "ratio_2_1": float(mean[1] / mean[0]) if iterations > 1 and mean[0] > 0 else math.nan,
            "runs_with_non_increasing_lengths": monotone_runs,
            "failed_iterations": int(np.sum(np.isnan(lengths))),
        }
        if scenario is not None:
            axes = length_matrix(result[key], runs, iterations, column=5)
            out[key]["mean_coverage"] = ellipse_coverage(scenario, axes).mean(axis=0).tolist()
    return out


def summary_markdown(scenario: apapf.Scenario, args: argparse.Namespace, s: dict[str, Any]) -> str:
    it = args.iterations
    e, b = s["elliptic"], s["restarts"]

    def cells(values, fmt="{:.0f}"):
        return " | ".join("-" if not math.isfinite(v) else fmt.format(v) for v in values)

    sx, sy, _ = scenario.start
    distance = math.hypot(scenario.goal["x"] - sx, scenario.goal["y"] - sy)
    lines = [
        f"Scenario `{scenario.name}`, {args.runs} runs x {it} iterations, seed {args.seed}, "
        f"limit length `{args.limit_length}`, margin {args.margin} m; start-goal distance {distance:.1f} m.",
        "",
        "| iteration | " + " | ".join(str(k) for k in range(1, it + 1)) + " |",
        "|---|" + "---|" * it,
        "| mean nodes, elliptic limit | " + cells(e["mean_nodes"]) + " |",
        "| std nodes, elliptic limit | " + cells(e["std_nodes"]) + " |",
        "| mean nodes, plain restarts | " + cells(b["mean_nodes"]) + " |",
        "| mean path length (m), elliptic | " + cells(e["mean_length"], "{:.1f}") + " |",
        "| mean best length so far (m), elliptic | " + cells(e["mean_best_length"], "{:.1f}") + " |",
        "| mean path length (m), restarts | " + cells(b["mean_length"], "{:.1f}") + " |",
        "| sampled share of the map (%), elliptic | " + cells([100 * v for v in e["mean_coverage"]]) + " |",
        "",
        f"An ellipse with these foci contains the whole map once its major axis is >= "
        f"{covering_major_axis(scenario):.1f} m.",
        "",
    ]
    if it > 1:
        holds = e["ratio_2_1"] <= 0.5
        lines += [
            f"Iteration 2 / iteration 1 mean nodes: elliptic {e['ratio_2_1']:.2f}, restarts {b['ratio_2_1']:.2f} "
            f"(claim: <= 0.50 with the elliptic limit: {'holds' if holds else 'does NOT hold'}).",
            f"Runs whose per-iteration path lengths never increase: elliptic {e['runs_with_non_increasing_lengths']}"
            f"/{args.runs}, restarts {b['runs_with_non_increasing_lengths']}/{args.runs} "
            "(the best length so far is non-increasing by construction).",
            f"Iterations without a path: elliptic {e['failed_iterations']}, restarts {b['failed_iterations']}.",
        ]
    return "\n".join(lines) + "\n"


def _fig6_panels(scenario: apapf.Scenario, trees: list[dict[str, Any]]) -> list[dict[str, Any]]:
    picks = sorted({0, 1, len(trees) - 1} & set(range(len(trees))))
    return [
        {
            "iteration": k + 1,
            "tree": trees[k]["tree"],
            "path": trees[k]["path"],
            "nodes": trees[k]["nodes"],
            "major_axis": trees[k]["major_axis"],
            "path_length": trees[k]["path_length"],
            "coverage": float(
                ellipse_coverage(scenario, [np.nan if trees[k]["major_axis"] is None else trees[k]["major_axis"]])[0]
            ),
        }
        for k in picks
    ]


def run(args: argparse.Namespace) -> int:
    scenario = apapf.load_scenario(args.scenario)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OSError(f"--out {args.out}: cannot create the folder: {e.strerror or e}") from None
    result = simulate(
        scenario,
        runs=args.runs,
        iterations=args.iterations,
        seed=args.seed,
        limit_length=args.limit_length,
        margin=args.margin,
    )
    write_text_atomic(out / "fig7.csv", csv_text(result["elliptic"]))
    write_text_atomic(out / "fig7_restarts.csv", csv_text(result["restarts"]))
    if result["stop"] is not None:
        finished = len({row[0] for row in result["elliptic"]})
        return _runs.report_stop(
            result["stop"], finished, args.runs, f"{out / 'fig7.csv'}, {out / 'fig7_restarts.csv'}"
        )
    s = summary(result, args.runs, args.iterations, scenario)
    text = summary_markdown(scenario, args, s)
    if args.random_tasks:
        tasks = random_tasks(scenario, args.random_tasks, args.seed)
        rows, stop = task_rows(
            tasks, runs=args.runs, seed=args.seed, limit_length=args.limit_length, margin=args.margin
        )
        tasks_csv = out / "fig7_tasks.csv"
        write_text_atomic(tasks_csv, _runs.csv_text(TASK_COLUMNS, [[r[c] for c in TASK_COLUMNS] for r in rows]))
        if stop is not None:
            return _runs.report_stop(stop, len(rows), len(tasks), f"{out / 'fig7.csv'}, {tasks_csv}")
        text += tasks_markdown(rows, args.runs)
    write_text_atomic(out / "fig7_summary.md", text)

    from apapf import plotting

    curves = [
        ("elliptic limit", node_matrix(result["elliptic"], args.runs, args.iterations)),
        ("plain restarts", node_matrix(result["restarts"], args.runs, args.iterations)),
    ]
    title = f"{scenario.name}: RRT nodes per iteration, {args.runs} runs (Fig. 7)"
    plotting.save_figure(plotting.nodes_per_iteration_figure(curves, title=title), out / "fig7.png")
    plotting.save_figure(
        plotting.elliptic_trees_figure(scenario, _fig6_panels(scenario, result["trees"])), out / "fig6.png"
    )
    print(text, end="")
    extra = f", {out / 'fig7_tasks.csv'}" if args.random_tasks else ""
    print(f"wrote {out / 'fig7.csv'}, {out / 'fig7_restarts.csv'}, {out / 'fig7.png'}, {out / 'fig6.png'}{extra}")
    return 0
