"""Plan among moving traffic: a car crosses the road ahead, and the plan's speed
profile slows down to let it pass (docs/scenario-format.md, ``[[moving]]``).

Run: python examples/crossing_traffic.py [OUT_DIR]   (default: example-out/)
"""

import sys
from pathlib import Path

import apapf
from apapf import plotting

out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-out")
out.mkdir(parents=True, exist_ok=True)

scenario = apapf.Scenario.from_dict(
    {
        "name": "crossing",
        "bounds": {"min": [0, 0], "max": [120, 40]},
        "vehicle": "paper-car",
        "start": [10, 20, 0],
        "goal": {"x": 90, "y": 20, "tolerance": 2.0},
        "moving": [
            # A car crossing the road at x = 50, there when we would be (t = 7.5 s).
            {
                "shape": {"type": "rectangle", "center": [0, 0], "size": [4.5, 2.0]},
                "start": [50, -10, 1.5708],
                "velocity": [0, 4],
            }
        ],
    }
)
result = apapf.plan(scenario, planner="apa-apf", seed=0, time=1.0)
assert result.reached, result.status
arrival, slowest = result.poses[-1, 3], result.speeds.min()
cruise = result.metrics["length"] / scenario.vehicle["speed"]
print(
    f"{scenario.name}: {result.status}, arrives after {arrival:.1f} s ({cruise:.1f} s without the car), slowest {slowest:.1f} m/s"
)
plotting.save_plan_png(scenario, result, out / "crossing.png")
plotting.save_figure(plotting.speed_profile_figure(result, title="crossing: speed profile"), out / "crossing-speed.png")
print(f"figures in {out}/")
