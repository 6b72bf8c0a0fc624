"""Closed-loop driving with APA-APF (paper section V).

The car drives the current best plan while the genetic algorithm keeps tuning the
force weights (2 generations per 0.2 s cycle here). A parked car is dropped on the
route at t = 2 s, a cart appears and moves onto it, and a bin that is not on the
map is revealed by the 25 m / 120 degree range sensor; each change is answered by
reactive replanning, whose latency is printed below. Writes sim.json, sim.gif and sim.png (the final state).

Run:  python examples/simulate_drive.py [OUT_DIR] [SCENARIO]
      (SCENARIO: street-drive (default), city-drive, or a scenario file with [[events]])
"""

from __future__ import annotations

import sys
from pathlib import Path

import apapf.sim


def main() -> None:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "sim-out")
    spec = sys.argv[2] if len(sys.argv) > 2 else "street-drive"
    out.mkdir(parents=True, exist_ok=True)
    log = apapf.sim.simulate(spec, seed=0, cycle_s=0.2, generations=2, sensor_range=25.0, sensor_fov=2.1)
    print(f"{log['scenario']}: {log['status']} - {log['reason']}")
    print(f"{log['cycles']} cycles, {log['distance_m']:.1f} m driven, stood still {log['stopped_cycles']} cycles")
    for r in log["replans"]:
        print(
            f"  t = {r['time']:5.1f} s  {r['cause']:<16} {r['method']:<13} {r['latency_ms']:.3f} ms  valid={r['valid']}"
        )
    apapf.sim.write_sim_json(log, out / "sim.json")
    apapf.sim.save_animation(log, apapf.sim.scenario_of(spec), out / "sim.gif", max_frames=60)
    apapf.sim.save_final_png(log, apapf.sim.scenario_of(spec), out / "sim.png")
    print(f"wrote {out / 'sim.json'}, {out / 'sim.gif'} and {out / 'sim.png'}")


if __name__ == "__main__":
    main()
