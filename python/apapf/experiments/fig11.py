"""``apapf experiment fig11``: the anytime behaviour of APA-APF (paper Fig. 11) on
``paper-city`` maps (``--seeds``: map seed = planner seed).

(a) the length, safety and smoothness terms (the evaluator's ``objectives[0..2]``)
of APA-APF's best plan over time; (b) the cost (the evaluator's ``cost``, their sum)
of the best valid plan over time for

- ``apa-apf``: one uninterrupted solve of ``--time`` seconds; its progress records
  (``history``) give the best plan's terms at every improvement, read at the sample
  times (a sliced solve would discard the generation cut off by each slice);
- ``naive-apf``: one deterministic rollout, constant over time; if it does not
  reach the goal it has no valid cost and its cells stay empty;
- ``rrt``: RRT with elliptic limits and shortcuts kept running for ``--time``
  (``sample_anytime``), with the 1 m disc margin of APA-APF's prior-path generator;
  at each sample time the plan is the lowest-cost valid one (by the evaluator) of
  the plans RRT returned at this or earlier sample times. RRT paths are polylines
  (not drivable); the evaluator penalises their kinks through the smoothness term.

Every plan is scored by the one evaluator (``apapf.evaluate``). ``fig11.csv`` has a
row per method, seed and sample time; cost/length/safety/smoothness are empty where
the method has no valid plan yet (or, for naive APF, at all).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator
from typing import Any

import numpy as np

import apapf
from apapf import _core

from .._atomic import write_text_atomic
from ..arguments import add_prior_option
from ._runs import csv_text, gather, out_dir, positive, progress, report_stop, seed_list

NAME = "fig11"
HELP = "Fig. 11: APA-APF convergence (a) and best cost over time vs naive APF and repeated RRT (b)"
CSV_HEADER = ("method", "seed", "time_s", "cost", "length", "safety", "smoothness")
METHODS = ("apa-apf", "naive-apf", "rrt")
RRT_MARGIN_M = 1.0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seeds", default="0,1,2", help="paper-city seeds, comma-separated (default 0,1,2)")
    p.add_argument("--time", type=float, default=5.0, help="budget per method and seed in seconds (default 5)")
    p.add_argument("--samples", type=int, default=50, help="sample times, evenly up to --time (default 50)")
    add_prior_option(p, default="rrt")


def sample_times(total: float, count: int) -> list[float]:
    return [total * (k + 1) / count for k in range(count)]


def _terms(metrics: dict[str, Any] | None) -> dict[str, float | None]:
    if metrics is None:
        return {"cost": None, "length": None, "safety": None, "smoothness": None}
    o = metrics["objectives"]
    return {"cost": metrics["cost"], "length": o[0], "safety": o[1], "smoothness": o[2]}


def _valid(metrics: dict[str, Any]) -> bool:
    return bool(metrics.get("collision_free")) and bool(metrics.get("reaches_goal"))


def run_apa(
    scn: apapf.Scenario, seed: int, total: float, times: list[float], prior: str = "rrt"
) -> list[dict[str, Any]]:
    r = apapf.plan(scn, "apa-apf", seed=seed, time=total, prior=prior)
    h = r.history if r.history is not None else np.empty((0, len(apapf.HISTORY_COLUMNS)))
    col = {c: i for i, c in enumerate(apapf.HISTORY_COLUMNS)}
    out = []
    for t in times:
        past = h[h[:, col["time_s"]] <= t] if len(h) else h
        valid = past[np.isfinite(past[:, col["best_cost"]])] if len(past) else past
        if len(valid):
            last = valid[-1]
            terms = {
                "cost": float(last[col["best_cost"]]),
                "length": float(last[col["length"]]),
                "safety": float(last[col["safety"]]),
                "smoothness": float(last[col["smoothness"]]),
            }
        else:
            terms = _terms(None)
        out.append({"method": "apa-apf", "seed": seed, "time_s": t, **terms})
    return out


def run_naive(scn: apapf.Scenario, seed: int, times: list[float]) -> tuple[list[dict[str, Any]], str | None]:
    r = apapf.plan(scn, "naive-apf", seed=seed)
    ok = r.status == "reached" and len(r.poses) > 0 and _valid(r.metrics)
    terms = _terms(r.metrics if ok else None)
    return [{"method": "naive-apf", "seed": seed, "time_s": t, **terms} for t in times], None if ok else r.status


def run_rrt(scn: apapf.Scenario, seed: int, times: list[float]) -> list[dict[str, Any]]:
    samples = _core.sample_anytime(scn._inner, "rrt", times, seed, 1, RRT_MARGIN_M)
    best: dict[str, Any] | None = None
    out = []
    for s in samples:
        if len(s["poses"]):
            m = apapf.evaluate(scn, s["poses"])
            if _valid(m) and (best is None or m["cost"] < best["cost"]):
                best = m
        out.append({"method": "rrt", "seed": seed, "time_s": s["time_s"], **_terms(best)})
    return out


def runs(
    seeds: list[int], total: float, count: int, naive_failed: dict[int, str], prior: str = "rrt"
) -> Iterator[list[dict[str, Any]]]:
    """The rows of one (seed, method) run at a time, computed as they are asked for;
    records in ``naive_failed`` the seeds where naive APF did not reach the goal."""
    times = sample_times(total, count)
    todo = [(seed, m) for seed in seeds for m in METHODS]
    scenarios = {seed: apapf.load_scenario(f"paper-city:seed={seed}") for seed in seeds}
    for seed, method in progress(todo, "fig11"):
        scn = scenarios[seed]
        if method == "apa-apf":
            yield run_apa(scn, seed, total, times, prior)
        elif method == "naive-apf":
            r, failed = run_naive(scn, seed, times)
            if failed:
                naive_failed[seed] = failed
            yield r
        else:
            yield run_rrt(scn, seed, times)


def final_costs(rows: list[dict[str, Any]]) -> dict[tuple[str, int], float | None]:
    last = max(r["time_s"] for r in rows)
    return {(r["method"], r["seed"]): r["cost"] for r in rows if r["time_s"] == last}


def run(args: argparse.Namespace) -> int:
    positive("--time", args.time)
    if args.samples < 1:
        raise ValueError("--samples must be >= 1")
    seeds = seed_list(args.seeds)
    out = out_dir(args.out)
    naive_failed: dict[int, str] = {}
    done, stop = gather(runs(seeds, args.time, args.samples, naive_failed, args.prior))
    rows = [row for run_rows in done for row in run_rows]
    write_text_atomic(out / "fig11.csv", csv_text(CSV_HEADER, [[r[c] for c in CSV_HEADER] for r in rows]))
    if stop is not None:
        return report_stop(stop, len(done), len(seeds) * len(METHODS), str(out / "fig11.csv"))
    failed = (
        {"naive-apf": ", ".join(f"seed {s}: {st.replace('_', ' ')}" for s, st in naive_failed.items())}
        if len(naive_failed) == len(seeds)
        else {}
    )
    from .. import plotting_experiments as px

    px.save_fig11(rows, out / "fig11.png", failed)
    fc = final_costs(rows)
    wins = 0
    for seed in seeds:
        line = ", ".join(f"{m} {fc[(m, seed)]:.3f}" if fc[(m, seed)] is not None else f"{m} n/a" for m in METHODS)
        a, r = fc[("apa-apf", seed)], fc[("rrt", seed)]
        win = a is not None and (r is None or a < r)
        wins += win
        print(
            f"  seed {seed}: final cost {line}"
            + (f"  (naive APF: {naive_failed[seed]})" if seed in naive_failed else "")
        )
    print(f"APA-APF below repeated RRT at {args.time:g} s on {wins} of {len(seeds)} seeds")
    print(f"wrote {out / 'fig11.csv'}, {out / 'fig11.png'}")
    if any(fc[("apa-apf", s)] is None for s in seeds):
        print("fig11: APA-APF found no valid plan on some seed", file=sys.stderr)
        return 1
    return 0
