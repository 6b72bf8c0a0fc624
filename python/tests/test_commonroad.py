"""CommonRoad adapter: the six CommonRoad scenarios in APAPF_DATA load, APA-APF's
trajectories pass commonroad-drivability-checker (collision with static/dynamic
obstacles and the road boundary, KS feasibility), malformed files give clear errors."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("shapely")
pytest.importorskip("commonroad")
pytest.importorskip("commonroad_dc")

import apapf  # noqa: E402
from apapf import commonroad as cr  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
DATA = Path(os.environ.get("APAPF_DATA") or REPO.parent / "shared" / "data")
CR_DIR = DATA / "commonroad"
FILES = sorted(CR_DIR.glob("*.xml")) if CR_DIR.is_dir() else []
needs_data = pytest.mark.skipif(not FILES, reason=f"no CommonRoad scenarios in {CR_DIR} (set APAPF_DATA)")

# Scenario -> (lanelets, static, dynamic) as listed in shared/data/MANIFEST.tsv.
EXPECTED_COUNTS = {
    "ZAM_Tutorial-1_1_T-1.xml": (3, 0, 1),
    "ZAM_Tutorial-1_2_T-1.xml": (3, 1, 2),
    "ZAM_Loading_Bay-1_1_T.xml": (3, 67, 0),
    "USA_Lanker-1_1_T-1.xml": (91, 0, 24),
    "DEU_A9-3_1_T-1.xml": (32, 0, 9),
    "USA_US101-3_3_T-1.xml": (12, 0, 12),
}
# Road scenarios where a static-world plan is possible; the loading bay's goal is a
# parking bay off the lanelets (see test_loading_bay_goal_is_off_the_lanelets).
SOLVABLE = [
    "ZAM_Tutorial-1_1_T-1.xml",
    "ZAM_Tutorial-1_2_T-1.xml",
    "USA_Lanker-1_1_T-1.xml",
    "DEU_A9-3_1_T-1.xml",
    "USA_US101-3_3_T-1.xml",
]


def _file(name: str) -> Path:
    path = CR_DIR / name
    if not path.is_file():
        pytest.skip(f"{path} not present")
    return path


@needs_data
def test_all_six_scenarios_are_there():
    assert {p.name for p in FILES} >= set(EXPECTED_COUNTS)


@needs_data
@pytest.mark.parametrize("name", sorted(EXPECTED_COUNTS))
def test_scenario_loads_with_its_obstacles(name):
    path = _file(name)
    kw = {"offroad": False} if "Loading_Bay" in name else {}
    scn, info = cr.load(path, **kw)
    lanelets, static, dynamic = EXPECTED_COUNTS[name]
    assert (info["counts"]["lanelets"], info["counts"]["static"], info["counts"]["dynamic"]) == (
        lanelets,
        static,
        dynamic,
    )
    kinds = [v for v in info["ids"].values()]
    assert len(scn.obstacles) == static + (1 if info["counts"]["road_parts"] else 0)
    assert len(info["dynamic"]) == dynamic == len([k for k in kinds if k != "road"]) - static
    # Every dynamic obstacle is an add, a move per later time step and a remove.
    for d in info["dynamic"]:
        actions = [e["action"] for e in info["events"] if e["id"] == d["id"]]
        assert actions == ["add"] + ["move"] * (len(d["states"]) - 1) + ["remove"]
    # The events pass the core's scenario-file validation too (ids, times, shapes).
    apapf.Scenario.from_dict(info["document"], origin=name)
    # Vehicle: CommonRoad vehicle type 2 (BMW 320i).
    v = scn.vehicle
    assert v["length"] == pytest.approx(4.508) and v["width"] == pytest.approx(1.61)
    assert v["wheelbase"] == pytest.approx(2.5789128)
    assert v["max_steer_rate"] == pytest.approx(0.4)
    assert 0 < v["max_steer"] <= 1.066
    assert v["dt"] == pytest.approx(info["dt"])
    assert cr.MIN_SPEED <= v["speed"] <= cr.DEFAULT_MAX_SPEED


@needs_data
def test_road_is_drivable_and_offroad_is_an_obstacle():
    path = _file("ZAM_Tutorial-1_1_T-1.xml")
    scn, info = cr.load(path)
    road = scn.obstacles[0]
    assert info["ids"][road["id"]] == "road"
    # The tutorial road is y in [-1.75, 8.75] over x in [0, 199]: its middle is free,
    # a point 3 m beside it is inside the off-road obstacle.
    poses = np.array([[100.0, 3.5, 0.0], [100.0, -4.75, 0.0], [100.0, 11.75, 0.0]])
    shapely = pytest.importorskip("shapely")
    from shapely.geometry import Point, Polygon

    parts = road["parts"] if road["type"] == "compound" else [road]
    offroad = shapely.union_all([Polygon(p["points"]) for p in parts])
    assert not offroad.contains(Point(poses[0, :2]))
    assert offroad.contains(Point(poses[1, :2])) and offroad.contains(Point(poses[2, :2]))


@needs_data
def test_start_is_the_initial_state_at_the_rear_axle():
    path = _file("ZAM_Tutorial-1_1_T-1.xml")
    scn, info = cr.load(path)
    x, y, th = scn.start
    b = scn.vehicle["length"] / 2 - scn.vehicle["rear_overhang"]
    assert (x + b * math.cos(th), y + b * math.sin(th), th) == pytest.approx((15.0, 0.0, 0.0))
    assert scn.vehicle["speed"] == pytest.approx(22.0)


@needs_data
def test_loading_bay_goal_is_off_the_lanelets():
    path = _file("ZAM_Loading_Bay-1_1_T.xml")
    with pytest.raises(apapf.InvalidInputError, match="off the lanelets.*offroad=False"):
        cr.load(path)
    scn, info = cr.load(path, offroad=False, planning_problem=105)
    assert info["planning_problem_id"] == 105 and len(info["planning_problems"]) == 12
    assert len(scn.obstacles) == 67


@needs_data
@pytest.mark.parametrize("name", SOLVABLE)
def test_plan_passes_the_drivability_checker(name, tmp_path):
    path = _file(name)
    scn, info = cr.load(path)
    result = apapf.plan(scn, "apa-apf", seed=0, time=3.0)
    assert result.reached, result.status
    traj = cr.to_trajectory(result, info["dt"], initial_time_step=info["initial_time_step"], vehicle=scn.vehicle)
    assert [s.time_step for s in traj.state_list] == list(
        range(info["initial_time_step"], info["initial_time_step"] + len(traj.state_list))
    )
    verdict = cr.check(path, traj)
    assert verdict["collision_free"], verdict["details"]
    assert verdict["feasible"], verdict["details"]
    assert verdict["details"]["starts_at_initial_state"]
    out = tmp_path / "solution.xml"
    cr.write_solution(out, path, traj, computation_time=result.timing["solve_s"])
    from commonroad.common.solution import CommonRoadSolutionReader

    sol = CommonRoadSolutionReader.open(str(out))
    states = sol.planning_problem_solutions[0].trajectory.state_list
    assert len(states) == len(traj.state_list)
    assert np.allclose(states[-1].position, traj.state_list[-1].position)


@needs_data
def test_checker_sees_a_collision_and_infeasibility():
    """The checks can fail: a trajectory through the parked vehicle of Tutorial-1_2
    collides, and one that jumps sideways is not KS-feasible."""
    path = _file("ZAM_Tutorial-1_2_T-1.xml")
    scn, info = cr.load(path)
    from commonroad.common.file_reader import CommonRoadFileReader

    sc, _ = CommonRoadFileReader(str(path)).open()
    parked = sc.static_obstacles[0].occupancy_at_time(0).shape.center
    b = scn.vehicle["length"] / 2 - scn.vehicle["rear_overhang"]
    n, dt, v = 40, info["dt"], 5.0
    xs = parked[0] - b - v * dt * (n // 2) + v * dt * np.arange(n)
    poses = np.column_stack([xs, np.full(n, parked[1]), np.zeros(n), dt * np.arange(n)])
    verdict = cr.check(path, cr.to_trajectory(poses, dt, vehicle=scn.vehicle))
    assert not verdict["collision_free"]
    assert verdict["details"]["static_hits"][0]["id"] == sc.static_obstacles[0].obstacle_id
    poses[n // 2 :, 1] += 1.0  # a 1 m sideways jump in one step
    verdict = cr.check(path, cr.to_trajectory(poses, dt, vehicle=scn.vehicle))
    # The jump step, or the one before it (its end state carries the jump's 11 m/s).
    assert not verdict["feasible"] and n // 2 - 2 <= verdict["details"]["infeasible_step"] <= n // 2 - 1


def test_malformed_xml_gives_a_clear_error(tmp_path):
    bad = tmp_path / "broken.xml"
    bad.write_text('<?xml version="1.0"?>\n<commonRoad commonRoadVersion="2020a" benchmarkID="X">\n<lanelet id="1">\n')
    with pytest.raises(apapf.InvalidInputError, match=r"broken\.xml: not a readable CommonRoad scenario") as e:
        cr.load(bad)
    assert isinstance(e.value, ValueError)


def test_missing_file_gives_a_clear_error(tmp_path):
    with pytest.raises(apapf.InvalidInputError, match=r"nope\.xml: no such CommonRoad scenario file"):
        cr.load(tmp_path / "nope.xml")


@needs_data
def test_offroad_parts_cover_exactly_the_area_off_the_lanelets():
    """The off-road obstacle (the bounds minus the lanelets, a polygon with the road
    as a hole) is the core's convex decomposition: disjoint convex parts whose union
    is the bounds minus the drivable area."""
    import shapely
    from commonroad.common.file_reader import CommonRoadFileReader

    path = _file("USA_Lanker-1_1_T-1.xml")
    scn, _ = cr.load(path)
    road = scn.obstacles[0]
    parts = [shapely.Polygon(p["points"]) for p in road["parts"]]
    assert all(p.is_valid and p.convex_hull.area == pytest.approx(p.area, rel=1e-9) for p in parts)
    union = shapely.union_all(parts)
    assert sum(p.area for p in parts) == pytest.approx(union.area, rel=1e-9)  # no overlaps
    sc, _ = CommonRoadFileReader(str(path)).open()
    lanelets = shapely.union_all([ln.polygon.shapely_object for ln in sc.lanelet_network.lanelets])
    x0, y0, x1, y1 = scn.bounds
    offroad = shapely.box(x0, y0, x1, y1).difference(lanelets)
    # Equal up to the closed hairline gaps and dropped sliver holes of the drivable area.
    assert union.symmetric_difference(offroad).area < 1e-3 * offroad.area


def test_offroad_area_with_a_hole_touching_its_border_is_decomposed():
    """shapely allows a hole touching the outer ring at a point, the core does not:
    such an area is cut through the hole first, and the parts still cover it."""
    import shapely
    from shapely.geometry import Polygon

    from apapf.commonroad.reader import _polygon_parts

    area = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(10, 5), (6, 3), (6, 7)]])
    parts = [Polygon(p["points"]) for p in _polygon_parts(area)]
    assert shapely.union_all(parts).symmetric_difference(area).area < 1e-9
    assert sum(p.area for p in parts) == pytest.approx(area.area)


@needs_data
def test_check_of_a_one_state_trajectory_does_not_raise_index_error():
    """Regression: commonroad-drivability-checker's feasibility check indexes a second
    state; a one-state trajectory has no transition and is feasible."""
    from commonroad.scenario.trajectory import Trajectory

    path = _file("ZAM_Tutorial-1_2_T-1.xml")
    scn, info = cr.load(path)
    x, y, th = scn.start
    poses = np.array([[x, y, th, 0.0], [x + 2.2, y, th, info["dt"]]])
    two = cr.to_trajectory(poses, info["dt"], vehicle=scn.vehicle)
    verdict = cr.check(path, Trajectory(two.initial_time_step, two.state_list[:1]))
    assert verdict["feasible"] and verdict["details"]["infeasible_step"] is None
    assert verdict["details"]["states"] == 1 and verdict["details"]["starts_at_initial_state"]
    with pytest.raises(apapf.InvalidInputError, match="trajectory"):
        cr.check(path, None)
