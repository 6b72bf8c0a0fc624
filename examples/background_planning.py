"""Planning in the background: APA-APF solves on a Rust thread (the GIL stays free)
while this script keeps working, reads the best plan so far whenever it likes, and
stops the planner once the plan is good enough or the budget is spent (the anytime
use of the paper's Fig. 4).

Run: python examples/background_planning.py [OUT_DIR]   (default: example-out/)
"""

import sys
import time
from pathlib import Path

import apapf
from apapf import plotting

out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-out")
out.mkdir(parents=True, exist_ok=True)

scenario = apapf.load_scenario("paper-city:seed=1")
budget_s = 1.5

with apapf.AnytimePlanner(scenario, planner="apa-apf", seed=0) as planner:
    planner.start(time=budget_s)
    started = time.monotonic()
    other_work = 0  # stands in for a control loop running meanwhile
    last_cost = None
    while planner.running:
        other_work += sum(range(1000))
        best = planner.best()  # never waits for the solver
        if best is not None and best.metrics["cost"] != last_cost:
            last_cost = best.metrics["cost"]
            print(
                f"{time.monotonic() - started:6.3f} s  best cost {last_cost:.4f}  "
                f"length {best.metrics['length']:.1f} m  generations {planner.progress()['generations']:.0f}"
            )
        planner.wait(timeout=0.01)
    result = planner.join()

if result is None:
    sys.exit(f"no plan within {budget_s} s")
print(
    f"final: {result.status}, cost {result.metrics['cost']:.4f}, {len(result.poses)} poses, "
    f"solved {result.timing['solve_s']:.2f} s; the main thread looped {other_work // 499500} times meanwhile"
)
plotting.save_plan_png(scenario, result, out / "background_plan.png")
print(f"figure in {out}/")
