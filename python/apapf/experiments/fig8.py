"""``apapf experiment fig8``: the six panels of the paper's Fig. 8 on ``trap``.

(a) attractive and (b) repulsive force (naive-APF default weights), (c) the naive
APF rollout (caught by the trap's local minimum), (d) the raw tree path of one RRT
iteration of APA-APF's prior-path generator (disc of half-width + 1 m), (e) its
simplification with the directive field along it (APA-APF default weights), (f)
APA-APF's best plan after ``--time`` seconds, whose generator is seeded like (d), so
(e) is its first bank path; the prior path the best plan followed is drawn dashed
(it may be a later, shorter bank path).

Outputs: ``fig8.png`` (all panels), ``fig8a.png`` ... ``fig8f.png`` and ``fig8.csv``
(one row per panel with a result: c, d, e, f; the RRT polylines are scored as
plans with headings along their segments).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import apapf
from apapf import _core

from .._atomic import write_text_atomic
from ..cli_common import SignalInterrupt
from ._runs import csv_text, out_dir, polyline_poses, positive, progress, report_stop

NAME = "fig8"
HELP = "Fig. 8 on trap: attractive, repulsive, naive APF, RRT path, simplified path with directive field, APA-APF"
SCENARIO = "trap"
CSV_HEADER = ("panel", "status", "length", "min_clearance", "smoothness", "cost")
PANELS = ("a", "b", "c", "d", "e", "f")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=0, help="seed of the RRT and of APA-APF (default 0)")
    p.add_argument("--time", type=float, default=1.0, help="APA-APF budget in seconds (default 1)")
    p.add_argument("--grid", type=int, default=40, help="field samples per axis (default 40)")
    p.add_argument("--threads", type=int, default=1, help="APA-APF worker threads (default 1)")


def _row(panel: str, status: str, metrics: dict[str, Any] | None) -> tuple[Any, ...]:
    m = metrics or {}
    return (panel, status, m.get("length"), m.get("min_clearance"), m.get("smoothness"), m.get("cost"))


def compute(seed: int, time_s: float, grid: int, threads: int) -> tuple[dict[str, Any], SignalInterrupt | None]:
    """Everything the panels show, computed with the core, step by step; the steps
    done and the SignalInterrupt that ended the work early (or None)."""
    scn = apapf.load_scenario(SCENARIO)
    steps = ["fields", "naive", "rrt", "directive", "apa-apf"]
    res: dict[str, Any] = {"scenario": scn}
    th = scn.start[2]
    try:
        for step in progress(steps, "fig8"):
            if step == "fields":
                res["fields"] = apapf.sample_field(scn, grid, grid)
            elif step == "naive":
                res["naive"] = apapf.plan(scn, "naive-apf", seed=seed)
            elif step == "rrt":
                rrt = _core.rrt_prior_path(scn._inner, seed, 1.0)
                if rrt["path"] is None:
                    raise RuntimeError(f"fig8: the RRT found no path on {SCENARIO} (seed {seed})")
                res["raw_metrics"] = apapf.evaluate(scn, polyline_poses(rrt["raw_path"], th))
                res["simplified_metrics"] = apapf.evaluate(scn, polyline_poses(rrt["path"], th))
                res["rrt"] = rrt
            elif step == "directive":
                res["directive"] = apapf.sample_field(scn, grid, grid, prior=res["rrt"]["path"])
            else:
                res["apa"] = _core.apa_apf_result(scn._inner, seed, time_s, threads, seed)
    except SignalInterrupt as stop:
        return res, stop
    return res, None


def rows(res: dict[str, Any]) -> list[tuple[Any, ...]]:
    """The CSV rows of the panels with a result (those computed before a stop)."""
    out = []
    if "naive" in res:
        out.append(_row("c", res["naive"].status, res["naive"].metrics))
    if "rrt" in res:
        out.append(_row("d", "reached", res["raw_metrics"]))
        out.append(_row("e", "reached", res["simplified_metrics"]))
    if "apa" in res:
        out.append(_row("f", res["apa"]["status"], res["apa"]["metrics"]))
    return out


def run(args: argparse.Namespace) -> int:
    positive("--time", args.time)
    if args.grid < 2 or args.threads < 1 or args.seed < 0:
        raise ValueError("--grid must be >= 2, --threads >= 1, --seed >= 0")
    out = out_dir(args.out)
    res, stop = compute(args.seed, args.time, args.grid, args.threads)
    table = rows(res)
    write_text_atomic(out / "fig8.csv", csv_text(CSV_HEADER, table))
    if stop is not None:
        return report_stop(stop, len(table), len(PANELS) - 2, str(out / "fig8.csv"))
    from .. import plotting_experiments as px

    px.save_fig8(res, out / "fig8.png", {p: out / f"fig8{p}.png" for p in PANELS})
    naive, apa = res["naive"], res["apa"]
    print(
        f"fig8: naive APF {naive.status}; RRT raw {res['rrt']['raw_length']:.1f} m -> simplified "
        f"{res['rrt']['length']:.1f} m; APA-APF {apa['status']}"
        + (f", cost {apa['metrics']['cost']:.3f}" if apa["metrics"] else "")
    )
    print(f"wrote {out / 'fig8.png'}, fig8a-f.png, {out / 'fig8.csv'}")
    ok = apa["status"] == "reached"
    if not ok:
        print("fig8: APA-APF found no valid plan in the budget", file=sys.stderr)
    return 0 if ok else 1
