"""Reacting to the world while planning: APA-APF runs in the background, a new
obstacle appears on its plan, the planner is told (`AnytimePlanner.update`, paper
section V) and replans around it in milliseconds while it keeps optimising.

Run: python examples/live_updates.py [OUT_DIR]   (default: example-out/)
"""

import sys
import time
from pathlib import Path

import apapf
from apapf import plotting

out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-out")
out.mkdir(parents=True, exist_ok=True)
scenario = apapf.load_scenario("paper-city:seed=2")

with apapf.AnytimePlanner(scenario, planner="apa-apf", seed=0) as planner:
    planner.start(time=30.0)
    while planner.best() is None:
        planner.wait(timeout=0.01)
    before = planner.best()
    # A parked car appears halfway along the current plan.
    x, y, theta = (float(v) for v in before.poses[len(before.poses) // 2, :3])
    planner.update(
        {"action": "add", "id": 5000, "type": "rectangle", "center": [x, y], "size": [4.5, 2.0], "angle": theta}
    )
    sent = time.monotonic()
    # best() is scored in the world with the new car: the old plan reads as colliding
    # until the planner has replanned (new plans are published the moment they exist).
    while not planner.best().metrics["collision_free"]:
        planner.wait(timeout=0.0005)
    reacted_ms = 1000 * (time.monotonic() - sent)
    planner.wait(timeout=1.0)  # let it optimise the new plan a little
    planner.stop()
    after = planner.join()
    world_now = apapf.Scenario.from_dict({**scenario.to_dict(), "obstacles": planner.obstacles})

print(f"first plan: cost {before.metrics['cost']:.3f}; obstacle sent at ({x:.1f}, {y:.1f})")
print(
    f"valid plan in the new world {reacted_ms:.1f} ms later (polling included); "
    f"after 1 s more: cost {after.metrics['cost']:.3f}, min clearance {after.metrics['min_clearance']:.2f} m"
)
assert after.metrics["collision_free"] and after.reached
plotting.save_plan_png(scenario, before, out / "live_before.png")
plotting.save_plan_png(world_now, after, out / "live_after.png")
print(f"figures in {out}/")
