"""Naive APF is caught by a U-shaped obstacle (paper Fig. 8c), but reaches the goal
in an open field.

The naive potential field (paper eq. 2) pulls the car toward the goal and pushes it
away from every obstacle; between the arms of the U the two balance and the car
stalls in a local minimum. This is the failure APA-APF's directive force removes.

Run: python examples/naive_apf_trap.py [OUT_DIR]   (default: example-out/)
"""

import sys
from pathlib import Path

import apapf
from apapf import plotting

out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-out")
out.mkdir(parents=True, exist_ok=True)

for name in ("open", "trap"):
    scenario = apapf.load_scenario(name)
    result = apapf.plan(scenario, planner="naive-apf", seed=0, time=1.0)
    where = "" if result.status_location is None else " at ({:.1f}, {:.1f}) m".format(*result.status_location)
    print(
        f"{name:>5}: {result.status}{where}, {result.metrics['length']:.1f} m in {result.timing['solve_s'] * 1e3:.2f} ms"
    )
    plotting.save_plan_png(scenario, result, out / f"naive_{name}.png")

print(f"figures in {out}/")
