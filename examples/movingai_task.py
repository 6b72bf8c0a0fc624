"""Plan MovingAI street tasks with APA-APF: load the map once, build a scenario per
.scen task, plan, score it with the core evaluator, export the plan.

    APAPF_DATA=../shared/data python examples/movingai_task.py [OUT_DIR]

Writes OUT_DIR/plan.png, OUT_DIR/plan.csv and OUT_DIR/path.json (nav_msgs/Path
shape) for the last task reached. Without the real data it writes a small street
map and .scen of its own into OUT_DIR and plans on those. The map is parsed once (``apapf.maps.load_map``); each task only
builds a scenario on it.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import apapf
from apapf import export, maps

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("APAPF_DATA", ROOT.parent / "shared" / "data"))


def synthetic_street(out: Path) -> tuple[Path, slice]:
    """A 60 x 12 cell street between two blocks and three tasks along it."""
    rows = ["@" * 60] * 3 + ["." * 60] * 6 + ["@" * 60] * 3
    map_path = out / "street.map"
    map_path.write_text("type octile\nheight 12\nwidth 60\nmap\n" + "\n".join(rows) + "\n")
    tasks = [(3, 5, 55, 6), (10, 6, 40, 4), (50, 5, 5, 6)]
    lines = ["version 1"] + [
        f"{b}\tstreet.map\t60\t12\t{sx}\t{sy}\t{gx}\t{gy}\t{abs(gx - sx)}" for b, (sx, sy, gx, gy) in enumerate(tasks)
    ]
    map_path.with_name("street.map.scen").write_text("\n".join(lines) + "\n")
    return map_path, slice(0, 3)


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    map_path, chosen = DATA / "movingai" / "Boston_0_256.map", slice(300, 303)  # three tasks of bucket 29
    if not map_path.exists():
        print(f"no {map_path} (set APAPF_DATA): using a synthetic street map")
        map_path, chosen = synthetic_street(out)
    grid = maps.load_map(map_path, resolution=2.0)
    print(f"{grid}: parsed in {grid.timing['load_s'] * 1e3:.1f} ms, obstacles in {grid.timing['world_s'] * 1e3:.1f} ms")
    tasks = maps.load_scen(map_path.with_name(map_path.name + ".scen"))
    last = None
    for task in tasks[chosen]:
        try:
            scn = grid.task_scenario(task)
        except apapf.InvalidInputError as e:  # the car fits at the start at no heading
            print(f"task {task['index']}: skipped: {e}")
            continue
        result = apapf.plan(scn, planner="apa-apf", seed=0, time=1.0)
        m = result.metrics
        length = f"{m['length']:.1f} m" if m["length"] is not None else "-"
        print(
            f"task {task['index']} (bucket {task['bucket']}): {result.status}, length {length}, drivable {m['drivable']}"
        )
        if result.reached:
            last = (scn, result)
    if last is not None:
        from apapf import plotting

        plotting.save_plan_png(last[0], last[1], out / "plan.png")
        for path in export.write_exports(last[1], out, ["csv", "path"]):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("movingai-out")))
