"""Plans among moving obstacles from Python: speeds on every pose, plan.csv's v, and
the shared evaluator checking a timed plan against the traffic at its times."""

from __future__ import annotations

import numpy as np

import apapf

ROAD = {
    "name": "crossing",
    "bounds": {"min": [0, 0], "max": [120, 40]},
    "vehicle": "paper-car",
    "start": [10, 20, 0],
    "goal": {"x": 90, "y": 20, "tolerance": 2.0},
    "moving": [
        {
            "shape": {"type": "rectangle", "center": [0, 0], "size": [4.5, 2.0]},
            "start": [50, -10, 1.5708],
            "velocity": [0, 4],
        }
    ],
}


def test_a_plan_among_traffic_has_a_speed_per_pose_and_waits():
    scn = apapf.Scenario.from_dict(ROAD)
    result = apapf.plan(scn, "apa-apf", seed=0, time=1.0)
    assert result.reached, result.status
    assert result.speeds is not None and len(result.speeds) == len(result.poses)
    assert result.speeds.min() < scn.vehicle["speed"], "it slows for the crossing car"
    # The evaluator, given the plan's own times, finds it clear of the car.
    assert apapf.evaluate(scn, result.poses)["collision_free"]
    assert result.to_json_dict()["speeds"] == result.speeds.tolist()


def test_the_evaluator_checks_a_timed_plan_against_the_traffic():
    scn = apapf.Scenario.from_dict(ROAD)
    # Straight along y = 20 at 5 m/s: at x = 50 (front on the crossing) at t = 7.2 s,
    # when the crossing car (there from t = 6.9 s) is.
    x = np.arange(10.0, 88.0, 0.5)
    cruise = np.column_stack([x, np.full_like(x, 20.0), np.zeros_like(x), (x - 10.0) / 5.0])
    hit = apapf.evaluate(scn, cruise)
    assert not hit["collision_free"] and not hit["valid"]
    assert 40.0 < hit["collision_at"][0] < 52.0
    # The same path 5 s later, after the car has crossed, is clear; without times too.
    later = cruise.copy()
    later[:, 3] += 5.0
    assert apapf.evaluate(scn, later)["collision_free"]
    assert apapf.evaluate(scn, cruise[:, :3])["collision_free"]
