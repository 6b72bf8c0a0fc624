"""Drive in closed loop among moving traffic: a car crossing at a junction ahead is
seen by the range sensor, tracked and predicted at constant velocity, and the car
yields to it; an oncoming car on its line further on makes the path itself move aside.
Writes the log, an animation and its last frame.

Run: python examples/traffic_drive.py [OUT_DIR]   (default: example-out/)
"""

import sys
from pathlib import Path

import apapf
from apapf import sim

out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-out")
out.mkdir(parents=True, exist_ok=True)

car = {"type": "rectangle", "center": [0, 0], "size": [4.5, 2.0]}
scenario = apapf.Scenario.from_dict(
    {
        "name": "traffic-drive",
        "bounds": {"min": [0, 0], "max": [160, 40]},
        "vehicle": "paper-car",
        "start": [8, 20, 0],
        "goal": {"x": 150, "y": 20, "tolerance": 2.5},
        # Blocks on both sides of the street with a cross street at x = 44-56.
        "obstacles": [
            {"type": "rectangle", "center": [24, 6], "size": [40, 10]},
            {"type": "rectangle", "center": [24, 34], "size": [40, 10]},
            {"type": "rectangle", "center": [108, 6], "size": [100, 10]},
            {"type": "rectangle", "center": [108, 34], "size": [100, 10]},
        ],
        "moving": [
            # Crosses the street at x = 50 when the car would get there at cruise speed.
            {"shape": car, "start": [50, -6, 1.5708], "velocity": [0, 3.6]},
            # Comes the other way along the car's own line.
            {"shape": car, "start": [190, 20, 3.1416], "velocity": [-5, 0]},
        ],
    }
)
log = sim.simulate(scenario, seed=0, generations=2, max_time=60.0, record_timing=False)
sim.write_sim_json(log, out / "traffic-drive.json")
sim.save_animation(log, scenario, out / "traffic-drive.gif", max_frames=60, dpi=60)
sim.save_final_png(log, scenario, out / "traffic-drive.png")
slowest = min(v for _, v in log["speeds"])
offset = max(abs(y - 20.0) for _, _, y, _ in log["trajectory"])
print(
    f"{log['scenario']}: {log['status']} after {log['time_s']:.1f} s, {len(log['sightings'])} sightings,"
    f" slowest {slowest:.1f} m/s, up to {offset:.1f} m off the centre line"
)
assert log["status"] == "reached", log["reason"]
print(f"log, animation and last frame in {out}/")
