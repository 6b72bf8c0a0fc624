"""Paper Fig. 10: how fast a new valid plan exists after an obstacle lands on the
current plan, APA-APF's reactive replanning vs RRT replanning from scratch.

``apapf experiment fig10 --trials 20 --out DIR`` runs, per trial on ``paper-city``,
APA-APF to its first plan plus ``--warm-generations`` generations, drops a parked car
(4.5 x 2 m) centred on the plan at a random point (20-80 % along it), and measures

- ``apa-apf``: the time until APA-APF has a valid plan again (reactive: still valid,
  best weights at once in the new field, the prior path bent around the car, other
  banked paths, a new RRT prior path — in that order; see ``ApaApf::apply_update``);
- ``rrt``: the time for RRT (elliptic limits, shortcutting) to find a first path in
  the changed world from scratch, in the same run.

Outputs (whole or not at all): ``fig10.csv`` (``trial,method,latency_ms,valid``),
``fig10.png`` (latency distributions), ``fig10.md`` (mean, median, p95 per method
and how APA-APF answered).
"""

from __future__ import annotations

import argparse
import math
from collections import Counter
from collections.abc import Iterator
from typing import Any

import numpy as np

import apapf
from apapf import _core

from .._atomic import write_text_atomic
from ._runs import csv_text, gather, out_dir, progress, report_stop

NAME = "fig10"
HELP = "replanning latency after an obstacle lands on the plan: APA-APF vs RRT (paper Fig. 10)"
CSV_HEADER = ("trial", "method", "latency_ms", "valid")
METHODS = ("apa-apf", "rrt")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--trials", type=int, default=20, help="obstacle drops (default 20)")
    p.add_argument("--scenario", default="paper-city", help="scenario (default paper-city)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--warm-generations", type=int, default=1, help="GA generations before the drop (default 1)")
    p.add_argument("--population", type=int, default=200, help="GA population (default 200)")
    p.add_argument("--threads", type=int, default=1, help="APA-APF worker threads (default 1)")
    p.add_argument("--out", required=True, metavar="DIR")


def stats(values: list[float]) -> dict[str, float]:
    """Mean, median and 95th percentile (linear interpolation) in ms."""
    a = np.asarray(values, dtype=np.float64)
    if a.size == 0:
        return {"mean": math.nan, "median": math.nan, "p95": math.nan}
    return {"mean": float(a.mean()), "median": float(np.median(a)), "p95": float(np.percentile(a, 95))}


def summary_md(rows: list[dict[str, Any]], scenario: str, trials: int) -> str:
    lines = [
        f"# Fig. 10 on {scenario}: {trials} obstacle drops",
        "",
        "| method | valid | mean (ms) | median (ms) | p95 (ms) |",
        "|---|---|---|---|---|",
    ]
    per = {m: stats([r["latency_ms"] for r in rows if r["method"] == m and r["valid"]]) for m in METHODS}
    for m in METHODS:
        n_ok = sum(r["valid"] for r in rows if r["method"] == m)
        s = per[m]
        lines.append(f"| {m} | {n_ok}/{trials} | {s['mean']:.3f} | {s['median']:.3f} | {s['p95']:.3f} |")
    ratio = per["rrt"]["median"] / per["apa-apf"]["median"] if per["apa-apf"]["median"] > 0 else math.nan
    how = Counter(r["how"] for r in rows if r["method"] == "apa-apf")
    lines += [
        "",
        f"Median RRT / APA-APF latency: {ratio:.2f}x (paper: 17.15 / 7.24 = 2.4x on means).",
        "",
        "How APA-APF answered: " + ", ".join(f"{k}: {v}" for k, v in sorted(how.items())) + ".",
    ]
    return "\n".join(lines) + "\n"


def trial_rows(scn: apapf.Scenario, args: argparse.Namespace) -> Iterator[list[dict[str, Any]]]:
    """The rows of each trial (both methods), one trial per core call, so a stop
    loses at most the trial running (a trial's randomness depends on its index alone)."""
    for trial in progress(range(args.trials), "fig10"):
        yield _core.replanning_trials(
            scn._inner,
            trials=1,
            seed=args.seed,
            warm_generations=args.warm_generations,
            threads=args.threads,
            population=args.population,
            first_trial=trial,
        )


def run(args: argparse.Namespace) -> int:
    for name in ("trials", "population", "threads"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name.replace('_', '-')}: must be at least 1, got {getattr(args, name)}")
    if args.seed < 0 or args.warm_generations < 0:
        raise ValueError("--seed and --warm-generations: must be >= 0")
    out = out_dir(args.out)
    scn = apapf.load_scenario(args.scenario)
    trials, stop = gather(trial_rows(scn, args))
    rows = [row for trial in trials for row in trial]
    write_text_atomic(out / "fig10.csv", csv_text(CSV_HEADER, [[r[c] for c in CSV_HEADER] for r in rows]))
    if stop is not None:
        return report_stop(stop, len(trials), args.trials, str(out / "fig10.csv"))
    from .. import plotting_experiments as px

    px.save_fig10(rows, out / "fig10.png")
    md = summary_md(rows, scn.name, args.trials)
    write_text_atomic(out / "fig10.md", md)
    print(md, end="")
    return 0
