"""Plan on a CommonRoad scenario, export the CommonRoad solution, and let
commonroad-drivability-checker judge it criterion by criterion, as CommonRoad's
valid_solution does (goal, initial state, collisions incl. moving traffic, road
boundary, KS-model feasibility), with its CommonRoad cost.

Needs the `commonroad` extra and the scenario file: by default
$APAPF_DATA/commonroad/ZAM_Tutorial-1_2_T-1.xml (APAPF_DATA defaults to ../shared/data
beside the repository).

Run: python examples/commonroad_plan.py [OUT_DIR] [SCENARIO.xml]   (default OUT_DIR: example-out/)
"""

import os
import sys
from pathlib import Path

import apapf
from apapf import commonroad, plotting_commonroad

repo = Path(__file__).resolve().parents[1]
out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-out")
data = Path(os.environ.get("APAPF_DATA") or repo.parent / "shared" / "data")
xml = Path(sys.argv[2]) if len(sys.argv) > 2 else data / "commonroad" / "ZAM_Tutorial-1_2_T-1.xml"
out.mkdir(parents=True, exist_ok=True)

scenario, info = commonroad.load(xml)  # lanelets -> drivable area, BMW 320i, start/goal
print(
    f"{scenario.name}: {info['counts']['static']} static, {info['counts']['dynamic']} dynamic obstacles, "
    f"{len(info['events'])} events for the simulation; speed {scenario.vehicle['speed']:.1f} m/s, dt {info['dt']} s"
)

result = apapf.plan(scenario, "apa-apf", seed=0, time=3.0)  # static world: traffic is not planned around
print(f"apa-apf: {result.status}, {len(result.poses)} poses")
if not result.reached:
    sys.exit(f"no plan reached the goal ({result.status})")

trajectory = commonroad.to_trajectory(
    result, info["dt"], initial_time_step=info["initial_time_step"], vehicle=scenario.vehicle
)
commonroad.write_solution(out / "solution.xml", xml, trajectory, computation_time=result.timing["solve_s"])
verdict = commonroad.check(xml, out / "solution.xml")  # the file as written, as CommonRoad would read it
print(commonroad.format_report(verdict))
plotting_commonroad.save_commonroad_png(scenario, result, info, out / "commonroad_plan.png")  # roads, traffic over time
print(f"solution.xml and commonroad_plan.png in {out}/")
