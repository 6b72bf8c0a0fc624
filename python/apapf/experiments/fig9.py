"""``apapf experiment fig9``: time to the first valid plan against start-goal
distance (paper Fig. 9): RRT alone (green) and the whole APA-APF (red: prior path +
field rollout).

Scenarios: one map (``--scenario``, default ``paper-city``), its start, and goals at
street points of increasing distance. The street points lie on one RRT prior path
from the start to the map's own goal (``rrt_prior_path``, seed 0, disc of half-width
+ 1 m, so every point is at least 2.25 m from any building): for each target
distance ``d_k`` (``--distances`` values evenly from 50 m to the map's start-goal
distance) the goal is the first point along that path (0.5 m steps) whose
straight-line distance from the start reaches ``d_k``; the last is the map's goal.
``distance_m`` is the straight-line start-goal distance.

Times are the wall time of one ``solve(FirstSolution or Time(--max-time))`` call
(``time_to_first_solution``). The RRT baseline uses the same 1 m margin as APA-APF's
prior-path generator (``--rrt-margin``), so the difference is the field's share.
A run without a plan in ``--max-time`` leaves its cell empty.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterator
from typing import Any

import numpy as np

import apapf
from apapf import _core

from .._atomic import write_text_atomic
from ..arguments import add_prior_option
from ._runs import csv_text, gather, out_dir, positive, progress, report_stop

NAME = "fig9"
HELP = "Fig. 9: APA-APF total time vs RRT time to a first plan over goals of increasing distance"
CSV_HEADER = ("scenario", "distance_m", "rrt_ms", "apa_apf_ms")
MIN_DISTANCE_M = 50.0
PATH_SEED = 0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seeds", type=int, default=5, help="planner seeds 0..N-1 per scenario (default 5)")
    p.add_argument("--distances", type=int, default=8, help="number of goal distances (default 8)")
    p.add_argument("--scenario", default="paper-city", help="the map (default paper-city)")
    p.add_argument("--max-time", type=float, default=10.0, help="budget per run in seconds (default 10)")
    p.add_argument("--rrt-margin", type=float, default=1.0, help="RRT disc margin beyond the half-width (m, default 1)")
    add_prior_option(p, default="rrt")


def goal_points(scn: apapf.Scenario, count: int) -> list[tuple[float, float]]:
    """Street points at increasing straight-line distance from the start (see the
    module docstring)."""
    rrt = _core.rrt_prior_path(scn._inner, PATH_SEED, 1.0)
    if rrt["path"] is None:
        raise RuntimeError(f"fig9: no RRT path from start to goal on {scn.name}")
    path = rrt["path"]
    dense = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(math.ceil(np.hypot(*(b - a)) / 0.5)))
        dense.extend(a + (b - a) * (i / n) for i in range(1, n + 1))
    pts = np.array(dense)
    start = np.array(scn.start[:2])
    dist = np.hypot(*(pts - start).T)
    far = float(dist[-1])
    targets = [far] if count == 1 else list(np.linspace(min(MIN_DISTANCE_M, far), far, count))
    goals = []
    for d in targets[:-1]:
        i = int(np.argmax(dist >= d - 1e-9))
        goals.append((float(pts[i, 0]), float(pts[i, 1])))
    goals.append((float(pts[-1, 0]), float(pts[-1, 1])))
    return goals


def run_count(seeds: int, distances: int) -> int:
    return seeds * distances


def runs(
    spec: str, seeds: int, distances: int, max_time: float, margin: float, prior: str = "rrt"
) -> Iterator[dict[str, Any]]:
    """One row per (goal, seed), computed as it is asked for."""
    base = apapf.load_scenario(spec)
    scenarios = []
    for k, g in enumerate(goal_points(base, distances)):
        scenarios.append((f"{base.name}-goal{k + 1}", base.with_task(goal=g), math.dist(base.start[:2], g)))
    todo = [(name, scn, d, seed) for name, scn, d in scenarios for seed in range(seeds)]
    for name, scn, d, seed in progress(todo, "fig9"):
        rrt = _core.time_to_first_solution(scn._inner, "rrt", seed, max_time, 1, margin)
        apa = _core.time_to_first_solution(scn._inner, "apa-apf", seed, max_time, 1, prior=prior)
        yield {
            "scenario": name,
            "distance_m": d,
            "seed": seed,
            "rrt_ms": 1e3 * rrt["solve_s"] if rrt["solved"] else None,
            "apa_apf_ms": 1e3 * apa["solve_s"] if apa["solved"] else None,
        }


def run(args: argparse.Namespace) -> int:
    positive("--max-time", args.max_time)
    if args.seeds < 1 or args.distances < 1:
        raise ValueError("--seeds and --distances must be >= 1")
    if not (math.isfinite(args.rrt_margin) and args.rrt_margin >= 0):
        raise ValueError(f"--rrt-margin: must be >= 0, got {args.rrt_margin}")
    out = out_dir(args.out)
    rows, stop = gather(runs(args.scenario, args.seeds, args.distances, args.max_time, args.rrt_margin, args.prior))
    write_text_atomic(out / "fig9.csv", csv_text(CSV_HEADER, [[r[c] for c in CSV_HEADER] for r in rows]))
    if stop is not None:
        return report_stop(stop, len(rows), run_count(args.seeds, args.distances), str(out / "fig9.csv"))
    from .. import plotting_experiments as px

    px.save_fig9(rows, out / "fig9.png")
    missing = sum(r["rrt_ms"] is None or r["apa_apf_ms"] is None for r in rows)
    for d in sorted({r["distance_m"] for r in rows}):
        sel = [r for r in rows if r["distance_m"] == d]
        print(
            f"  {d:6.1f} m: RRT median {_median(sel, 'rrt_ms'):7.2f} ms, APA-APF median {_median(sel, 'apa_apf_ms'):7.2f} ms"
        )
    print(f"wrote {out / 'fig9.csv'}, {out / 'fig9.png'} ({len(rows)} runs)")
    if missing:
        print(f"fig9: {missing} run(s) found no plan within --max-time", file=sys.stderr)
        return 1
    return 0


def _median(rows: list[dict], key: str) -> float:
    """Median of ``key`` over the rows that have it (NaN when none has)."""
    values = [r[key] for r in rows if r[key] is not None]
    return float(np.median(values)) if values else math.nan
