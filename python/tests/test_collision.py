"""An independent collision check (shapely, built only from the scenario's dicts)
of the plans the core returns: a plan never overlaps an obstacle, whatever its
status, and statuses match what the paper says naive APF does."""

from __future__ import annotations

import math

import numpy as np
from conftest import collisions, footprint_polygon, obstacle_geometry
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import apapf


def test_checker_detects_a_known_overlap(trap):
    # Guard against a checker that never fires: a pose on an obstacle's centre must collide.
    cx, cy = next(o for o in trap.obstacles if o["type"] == "circle")["center"]
    poses = np.array([[cx - 1.0, cy, 0.0, 0.0], [trap.start[0], trap.start[1], trap.start[2], 0.0]])
    assert collisions(trap, poses) == [0]
    # Inside the U's wall (a non-convex polygon): the middle of the back wall.
    u = next(o for o in trap.obstacles if o["type"] == "polygon")
    xs = [p[0] for p in u["points"]]
    ys = [p[1] for p in u["points"]]
    assert collisions(trap, np.array([[max(xs) - 1.0, 0.5 * (min(ys) + max(ys)), math.pi / 2, 0.0]])) == [0]
    # Leaving the bounds counts too.
    x0, y0, _, _ = trap.bounds
    assert collisions(trap, np.array([[x0 - 5.0, y0 + 10.0, 0.0, 0.0]])) == [0]


def test_open_reaches_goal_without_collision(open_scenario):
    r = apapf.plan(open_scenario, planner="naive-apf")
    assert r.status == "reached"
    assert collisions(open_scenario, r.poses) == []
    g = open_scenario.goal
    assert math.hypot(r.poses[-1, 0] - g["x"], r.poses[-1, 1] - g["y"]) <= g["tolerance"] + 1e-9


def test_trap_ends_in_local_minimum_never_collision(trap):
    r = apapf.plan(trap, planner="naive-apf")
    assert collisions(trap, r.poses) == []
    assert r.status == "local_minimum", (
        f"naive APF in the U trap should stall (paper Fig. 8c), got {r.status} at {r.status_location}"
    )
    # The place it stalls is inside the U: between the arms, near the plan's end.
    x, y = r.status_location
    assert math.hypot(x - r.poses[-1, 0], y - r.poses[-1, 1]) < 5.0


def test_paper_city_plan_never_overlaps():
    for seed in (0, 7):
        scn = apapf.load_scenario(f"paper-city:seed={seed}")
        r = apapf.plan(scn)
        assert collisions(scn, r.poses) == [], f"seed {seed}: {r.status}"


def test_footprint_matches_core_geometry(open_scenario):
    # The core and the checker agree on where the car is: the start footprint is
    # free in both, and its area is length x width.
    v = open_scenario.vehicle
    fp = footprint_polygon(v, *open_scenario.start)
    assert math.isclose(fp.area, v["length"] * v["width"], rel_tol=1e-12)
    assert not any(obstacle_geometry(o).intersects(fp) for o in open_scenario.obstacles)


circle = st.tuples(st.floats(15.0, 85.0), st.floats(5.0, 55.0), st.floats(1.0, 6.0))


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(circles=st.lists(circle, min_size=1, max_size=8), goal_y=st.floats(10.0, 50.0))
def test_random_worlds_plans_never_collide(circles, goal_y):
    """Property: whatever the obstacles, every pose the planner returns is free."""
    start, goal = (5.0, 30.0, 0.0), (95.0, goal_y)
    obstacles = []
    for cx, cy, r in circles:
        # Keep start and goal free so the scenario is valid.
        if math.hypot(cx - start[0], cy - start[1]) < r + 8 or math.hypot(cx - goal[0], cy - goal[1]) < r + 4:
            continue
        obstacles.append({"type": "circle", "center": [cx, cy], "radius": r})
    scn = apapf.Scenario.from_dict(
        {"bounds": {"min": [0, 0], "max": [100, 60]}, "start": list(start), "goal": list(goal), "obstacles": obstacles}
    )
    r = apapf.plan(scn)
    assert collisions(scn, r.poses) == [], r.status
    if r.status == "reached":
        assert r.metrics["drivable"] is True
