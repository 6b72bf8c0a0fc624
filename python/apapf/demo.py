"""``apapf demo``: the README's main job on the paper's city map.

Runs, on ``paper-city`` (seed 0), naive APF (paper eq. 2; expected to be caught
by a local minimum or to collide), an RRT prior path (a geometric polyline) and
APA-APF (a short budget for its first valid plan, then a longer anytime run), then
a short simulated drive (``city-drive``: paper-city seed 1 with a car that appears
on the plan), and writes figures, ``results.json`` (the raw numbers),
``summary.md`` and ``index.html`` stating what happened with the numbers of this run.
"""

from __future__ import annotations

import html
import json
import math
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import apapf

from ._atomic import write_text_atomic
from .arguments import check_budget
from .result import json_safe

SCENARIO = "paper-city:seed=0"
DEFAULT_BUDGET_S = 10.0
FIRST_PLAN_BUDGET_S = 0.05
RRT_BUDGET_S = 0.2
DRIVE_SCENARIO = "city-drive"
DRIVE_SECONDS = 20.0
#: The demo shows the paper's method: APA-APF on prior paths of the RRT with elliptic limits.
PAPER_PRIOR = "rrt"

#: Runs shown in the summary table, in order: (key in results.json, label).
RUNS = (
    ("naive", "naive APF"),
    ("rrt", "RRT prior path"),
    ("apa_apf_first", "APA-APF (short budget)"),
    ("apa_apf", "APA-APF"),
)

#: Table columns: (key in a run's results, header).
COLUMNS = (
    ("status", "status"),
    ("length", "length (m)"),
    ("min_clearance", "min clearance (m)"),
    ("smoothness", "smoothness"),
    ("cost", "cost"),
    ("drivable", "drivable"),
    ("solve_s", "solve time (s)"),
)

FIGURES = ("overview.png", "naive.png", "rrt.png", "apa_apf.png", "convergence.png", "drive.png", "drive.gif")


def format_value(v: Any) -> str:
    """How a number appears in summary.md and index.html (the tests parse it back)."""
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else "n/a"
    return str(v)


def _run_record(result: apapf.PlanResult, budget_s: float) -> dict[str, Any]:
    m = result.metrics
    rec: dict[str, Any] = {
        "planner": result.planner,
        "seed": result.seed,
        "budget_s": budget_s,
        "status": result.status,
        "status_location": None if result.status_location is None else list(result.status_location),
        "poses": len(result.poses),
        "length": m.get("length"),
        "min_clearance": m.get("min_clearance"),
        "smoothness": m.get("smoothness"),
        "cost": m.get("cost"),
        "drivable": m.get("drivable"),
        "solve_s": result.timing["solve_s"],
    }
    first = result.progress.get("time to first solution")
    if first is not None:
        rec["first_valid_plan_s"] = first if math.isfinite(first) else None
    return json_safe(rec)


@contextmanager
def _stages(total: int, enabled: bool) -> Iterator[Callable[[str], None]]:
    """A progress bar over the demo's stages (tqdm, from the ``progress`` extra);
    without tqdm the stages are silent."""
    bar = None
    if enabled:
        try:
            from tqdm import tqdm
        except ImportError:
            tqdm = None
        if tqdm is not None:
            bar = tqdm(total=total, desc="demo", unit="stage", leave=False)
    first = True

    def advance(name: str) -> None:
        nonlocal first
        if bar is None:
            return
        if not first:
            bar.update(1)
        first = False
        bar.set_description(f"demo: {name}")

    try:
        yield advance
    finally:
        if bar is not None:
            bar.update(bar.total - bar.n)
            bar.close()


def run_demo(
    out: str | os.PathLike[str],
    *,
    budget: float = DEFAULT_BUDGET_S,
    seed: int = 0,
    threads: int = 2,
    progress: bool = True,
) -> dict[str, Any]:
    """Runs the demo into folder ``out`` and returns the results.json document.

    ``budget`` is the APA-APF anytime budget in seconds; ``seed`` seeds RRT and APA-APF.
    """
    from . import plotting

    budget = check_budget("budget", budget)
    out = Path(out)
    scn = apapf.load_scenario(SCENARIO)
    results: dict[str, Any] = {"scenario": scn.name, "seed": seed, "threads": threads, "runs": {}}
    plans: dict[str, apapf.PlanResult] = {}
    with _stages(9, progress) as stage:
        stage("naive APF")
        plans["naive"] = apapf.plan(scn, "naive-apf", seed=seed, time=1.0)
        stage("RRT prior path")
        plans["rrt"] = apapf.plan(scn, "rrt", seed=seed, time=RRT_BUDGET_S)
        stage("APA-APF first plan")
        plans["apa_apf_first"] = apapf.plan(
            scn, "apa-apf", seed=seed, time=FIRST_PLAN_BUDGET_S, threads=threads, prior=PAPER_PRIOR
        )
        stage(f"APA-APF ({budget:g} s)")
        plans["apa_apf"] = apapf.plan(scn, "apa-apf", seed=seed, time=budget, threads=threads, prior=PAPER_PRIOR)
        budgets = {"naive": 1.0, "rrt": RRT_BUDGET_S, "apa_apf_first": FIRST_PLAN_BUDGET_S, "apa_apf": budget}
        for key, _ in RUNS:
            results["runs"][key] = _run_record(plans[key], budgets[key])

        stage("plan figures")
        plotting.save_plan_png(scn, plans["naive"], out / "naive.png")
        plotting.save_plan_png(scn, plans["rrt"], out / "rrt.png")
        plotting.save_plan_png(scn, plans["apa_apf"], out / "apa_apf.png")
        stage("overview")
        panels = [
            ("naive APF (eq. 2)", plans["naive"]),
            ("RRT prior path", plans["rrt"]),
            (f"APA-APF ({budget:g} s)", plans["apa_apf"]),
        ]
        plotting.save_figure(plotting.overview_figure(scn, panels), out / "overview.png")
        stage("convergence")
        history = plans["apa_apf"].history
        results["history_columns"] = list(apapf.HISTORY_COLUMNS)
        results["history"] = json_safe(history.tolist()) if history is not None else None
        if history is not None:
            plotting.save_figure(plotting.convergence_figure(history, apapf.HISTORY_COLUMNS), out / "convergence.png")
        stage("simulated drive")
        results["drive"] = _drive(out, seed)
        stage("summary")
        write_text_atomic(out / "results.json", json.dumps(results, indent=1, allow_nan=False) + "\n")
        write_text_atomic(out / "summary.md", summary_markdown(results))
        write_text_atomic(out / "index.html", index_html(results, [f for f in FIGURES if (out / f).exists()]))
    return results


def _drive(out: Path, seed: int) -> dict[str, Any]:
    """A short closed-loop drive: APA-APF keeps optimising while the car drives and
    answers the scripted obstacle; writes drive.png and drive.gif."""
    from . import sim

    log = sim.simulate(DRIVE_SCENARIO, seed=seed + 1, max_time=DRIVE_SECONDS, prior=PAPER_PRIOR)
    scn = sim.scenario_of(DRIVE_SCENARIO)
    sim.save_final_png(log, scn, out / "drive.png")
    sim.save_animation(log, scn, out / "drive.gif", max_frames=40)
    sim.write_sim_json(log, out / "sim.json")
    replans = [{k: r.get(k) for k in ("time", "cause", "latency_ms", "valid", "method")} for r in log["replans"]]
    return json_safe(
        {
            "scenario": log["scenario"],
            "status": log["status"],
            "reason": log["reason"],
            "time_s": log["time_s"],
            "distance_m": log["distance_m"],
            "replans": replans,
        }
    )


def _drive_story(drive: dict[str, Any] | None) -> list[str]:
    if not drive:
        return []
    lines = [
        f"Simulated drive on `{drive['scenario']}` for {format_value(drive['time_s'])} s: the car drove "
        f"{format_value(drive['distance_m'])} m, final status `{drive['status']}` ({drive['reason']})."
    ]
    for r in drive["replans"]:
        lines.append(
            f"At {format_value(r['time'])} s ({r['cause']}), APA-APF had a valid plan again after "
            f"{format_value(r['latency_ms'])} ms ({r['method']}); valid: {format_value(r['valid'])}."
        )
    return lines


def _table_rows(results: dict[str, Any]) -> list[list[str]]:
    return [[label] + [format_value(results["runs"][key].get(c)) for c, _ in COLUMNS] for key, label in RUNS]


def _story(results: dict[str, Any]) -> list[str]:
    """Sentences saying what happened, from the numbers of this run."""
    runs = results["runs"]
    naive, rrt, first, apa = runs["naive"], runs["rrt"], runs["apa_apf_first"], runs["apa_apf"]
    lines = []
    where = ""
    if naive["status_location"] is not None:
        x, y = naive["status_location"]
        where = f" at ({x:.1f}, {y:.1f})"
    if naive["status"] == "reached":
        lines.append("Naive APF reached the goal on this map (no local minimum this time).")
    else:
        lines.append(
            f"Naive APF (paper eq. 2) stopped with status `{naive['status']}`{where}: "
            "attraction and repulsion alone do not get it through the city."
        )
    if rrt["status"] == "reached":
        lines.append(
            f"RRT found a geometric prior path of {format_value(rrt['length'])} m in "
            f"{format_value(rrt['solve_s'])} s (a polyline; drivable: {format_value(rrt['drivable'])})."
        )
    elif rrt["status"] == "not_drivable" and rrt.get("length") is not None:
        lines.append(
            f"RRT found a geometric path of {format_value(rrt['length'])} m in {format_value(rrt['solve_s'])} s "
            "that the car cannot drive (status `not_drivable`): its corners are sharper than the car can steer."
        )
    else:
        lines.append(f"RRT did not find a prior path in {format_value(rrt['budget_s'])} s (status `{rrt['status']}`).")
    fv = apa.get("first_valid_plan_s")
    if apa["status"] == "reached":
        lines.append(
            f"APA-APF reached the goal; its first valid plan came after {format_value(fv)} s, and after "
            f"{format_value(apa['solve_s'])} s of optimisation the best plan is {format_value(apa['length'])} m long "
            f"with cost {format_value(apa['cost'])}, min clearance {format_value(apa['min_clearance'])} m, "
            f"drivable: {format_value(apa['drivable'])}."
        )
    else:
        lines.append(f"APA-APF found no valid plan in {format_value(apa['budget_s'])} s (status `{apa['status']}`).")
    lines.append(
        f"With a budget of only {format_value(first['budget_s'])} s, APA-APF ended with status "
        f"`{first['status']}`" + (f" and cost {format_value(first['cost'])}." if first["status"] == "reached" else ".")
    )
    return lines + _drive_story(results.get("drive"))


DRIVE_NOTE = (
    "The drive is a short closed-loop simulation (sim.json, drive.gif): the planner keeps optimising "
    "while the car drives, and it may end before the goal when its time is up."
)


def summary_markdown(results: dict[str, Any]) -> str:
    """summary.md: what happened, with this run's numbers."""
    headers = ["run"] + [h for _, h in COLUMNS]
    lines = [f"# apapf demo: {results['scenario']}", ""]
    lines += [f"- {s}" for s in _story(results)]
    lines += ["", "| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(row) + " |" for row in _table_rows(results)]
    fv = results["runs"]["apa_apf"].get("first_valid_plan_s")
    lines += [
        "",
        f"APA-APF first valid plan: {format_value(fv)} s (seed {results['seed']}, "
        f"{results['threads']} threads). Metrics of a run that did not reach the goal score only "
        "the part it drove, so they are not comparable with the others.",
        "",
        DRIVE_NOTE,
        "",
        "Figures: overview.png, naive.png, rrt.png, apa_apf.png, convergence.png, drive.png, drive.gif; "
        "raw numbers: results.json, sim.json.",
        "",
    ]
    return "\n".join(lines)


def index_html(results: dict[str, Any], figures: list[str]) -> str:
    """index.html: the figures and the summary table."""
    e = html.escape
    headers = "".join(f"<th>{e(h)}</th>" for h in ["run"] + [h for _, h in COLUMNS])
    rows = "\n".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>" for row in _table_rows(results))
    story = "\n".join(f"<li>{e(s)}</li>" for s in _story(results))
    imgs = "\n".join(
        f'<figure><img src="{e(f)}" alt="{e(f)}"><figcaption>{e(f)}</figcaption></figure>' for f in figures
    )
    fv = format_value(results["runs"]["apa_apf"].get("first_valid_plan_s"))
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>apapf demo: {e(results["scenario"])}</title>
<style>body{{font-family:sans-serif;max-width:1400px;margin:auto}} table{{border-collapse:collapse}}
td,th{{border:1px solid #aaa;padding:3px 8px;text-align:right}} img{{max-width:100%}}</style></head>
<body><h1>apapf demo: {e(results["scenario"])}</h1>
<ul>
{story}
</ul>
<table><tr>{headers}</tr>
{rows}
</table>
<p>APA-APF first valid plan: {e(fv)} s.</p>
<p>{e(DRIVE_NOTE)}</p>
{imgs}
</body></html>
"""
