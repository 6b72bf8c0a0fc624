"""Build a scenario in Python, plan on it, score the plan, and save it as a file.

Scenarios use the same schema as .toml / .json scenario files (docs/scenario-format.md);
units are metres and radians, poses are the rear-axle centre.

Run: python examples/custom_scenario.py [OUT_DIR]   (default: example-out/)
"""

import sys
from pathlib import Path

import apapf
from apapf import plotting

out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-out")
out.mkdir(parents=True, exist_ok=True)

scenario = apapf.Scenario.from_dict(
    {
        "name": "parking-lot",
        "bounds": {"min": [0, 0], "max": [80, 40]},
        "vehicle": "paper-car",
        "start": [6, 20, 0],  # x, y (m), heading (rad)
        "goal": {"x": 74, "y": 20, "tolerance": 2.0},
        "obstacles": [
            {"type": "rectangle", "center": [30, 8], "size": [20, 6]},
            {"type": "rectangle", "center": [50, 32], "size": [20, 6], "angle": 0.1},
            {"type": "circle", "center": [40, 18], "radius": 1.5},
        ],
    }
)
result = apapf.plan(scenario, planner="naive-apf")
metrics = apapf.evaluate(scenario, result.poses)  # the same evaluator every planner uses
print(
    f"{scenario.name}: {result.status}, length {metrics['length']:.1f} m, "
    f"min clearance {metrics['min_clearance']:.2f} m, cost {metrics['cost']:.3f}"
)

scenario.export(out / "parking-lot.toml")
assert apapf.load_scenario(out / "parking-lot.toml").obstacles == scenario.obstacles
plotting.save_plan_png(scenario, result, out / "parking-lot.png")
print(f"scenario and figure in {out}/")
