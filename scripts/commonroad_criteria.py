"""Every CommonRoad scenario in a folder, planned and judged criterion by criterion.

For each ``*.xml``: ``apapf plan FILE --planner apa-apf --time T --export commonroad``,
then ``apapf.commonroad.check`` on the solution file it wrote and CommonRoad's own
``valid_solution`` on the same file (re-read with ``CommonRoadSolutionReader``). Prints
a Markdown table (the one in docs/benchmarks.md, "CommonRoad: each criterion per
scenario") and exits 1 if check and valid_solution disagree anywhere.

    ./dev python scripts/commonroad_criteria.py --out out/cr-criteria   # $APAPF_DATA/commonroad
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

from apapf import commonroad as cr

COLUMNS = {
    "goal_position": "goal pos",
    "goal_time": "goal time",
    "goal_velocity": "goal vel",
    "goal_orientation": "goal orient",
    "goal_reached": "goal (one state)",
    "starts_at_initial_state": "initial state",
    "static_collision": "static",
    "dynamic_collision": "dynamic",
    "road_boundary": "road boundary",
    "feasibility": "KS feasible",
    "all_planning_problems": "all problems",
}


def valid_solution(scenario_path: Path, solution_path: Path) -> tuple[bool, str]:
    """CommonRoad's answer: ``(valid, the exception's class when it raised)``."""
    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad.common.solution import CommonRoadSolutionReader
    from commonroad_dc.feasibility.solution_checker import valid_solution as cr_valid

    scenario, problems = CommonRoadFileReader(str(scenario_path)).open()
    solution = CommonRoadSolutionReader.open(str(solution_path))
    try:
        return bool(cr_valid(scenario, problems, solution)[0]), ""
    except Exception as e:  # valid_solution raises on the first failed check
        return False, type(e).__name__


def first_valid_s(progress: Path) -> float | None:
    """Seconds until APA-APF's first valid plan (progress.csv), None if none."""
    if not progress.is_file():
        return None
    with progress.open() as f:
        for row in csv.DictReader(f):
            if math.isfinite(float(row["best_cost"])):
                return float(row["time_s"])
    return None


def run(xml: Path, out: Path, budget: float, seed: int) -> dict:
    cmd = [sys.executable, "-m", "apapf", "plan", str(xml), "--planner", "apa-apf", "--time", str(budget)]
    cmd += ["--seed", str(seed), "--export", "commonroad", "--no-png", "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    row = {"scenario": xml.stem, "exit": proc.returncode}
    if proc.returncode == 1:
        lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("apapf: error:")]
        row["status"] = "not loaded: " + (lines[-1].split(": ")[-1] if lines else "error")
        return row
    import json

    plan = json.loads((out / "plan.json").read_text())
    row["status"] = plan["status"]
    row["first_valid_s"] = first_valid_s(out / "progress.csv")
    solution = out / "solution.xml"
    if not solution.is_file():
        return row
    verdict = cr.check(xml, solution)
    row["verdict"] = verdict
    row["valid_solution"], row["raised"] = valid_solution(xml, solution)
    return row


def cell(c: dict) -> str:
    if not c["required"]:
        return "n/a"
    return "pass" if c["passed"] else "**fail**"


def table(rows: list[dict]) -> str:
    head = ["scenario", "plan", *COLUMNS.values(), "check valid", "valid_solution", "cost (JB1)", "first valid"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        v = r.get("verdict")
        if v is None:
            lines.append("| " + " | ".join([r["scenario"], r["status"]] + ["-"] * (len(head) - 2)) + " |")
            continue
        cells = [r["scenario"], r["status"], *(cell(v["criteria"][k]) for k in COLUMNS)]
        cells.append("yes" if v["valid"] else "no")
        cells.append("yes" if r["valid_solution"] else f"no ({r['raised']})")
        cells.append(f"{v['cost']:.2f}" if v["cost"] is not None and v["valid"] else "-")
        t = r.get("first_valid_s")
        cells.append(f"{t:.3f} s" if t is not None else "-")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> int:
    warnings.filterwarnings("ignore")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    data = Path(os.environ.get("APAPF_DATA") or Path(__file__).resolve().parents[2] / "shared" / "data")
    p.add_argument("--dir", type=Path, default=data / "commonroad", help="folder of CommonRoad .xml scenarios")
    p.add_argument("--time", type=float, default=2.0, help="planning budget per scenario (s, default 2)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="output folder: one sub-folder per scenario")
    args = p.parse_args()
    files = sorted(args.dir.glob("*.xml"))
    if not files:
        print(f"no CommonRoad scenarios in {args.dir}", file=sys.stderr)
        return 1
    rows = [run(xml, args.out / xml.stem, args.time, args.seed) for xml in files]
    print(table(rows))
    disagree = [r["scenario"] for r in rows if "verdict" in r and r["verdict"]["valid"] != r["valid_solution"]]
    if disagree:
        print(f"check and valid_solution disagree on: {', '.join(disagree)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
