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
    # Each dynamic obstacle is a moving obstacle for the planners and events for the simulation.
    moving = info["document"].get("moving", [])
    assert len(info["dynamic"]) == dynamic == len(moving)
    assert len([k for k in kinds if k != "road"]) == static + 2 * dynamic
    for m, d in zip(moving, info["dynamic"]):
        assert info["ids"][m["id"]] == d["commonroad_id"]
        times = [w[0] for w in m["waypoints"]]
        assert times == sorted(times) and len(times) == len(d["states"])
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
    # The first plan on one thread: the same plan on any machine, however fast.
    result = apapf.plan(scn, "apa-apf", seed=0, time=3.0, threads=1, stop_at_first=True)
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


def _friction_load(traj, vehicle: dict, dt: float) -> float:
    """Largest ``sqrt(a_long^2 + (v^2 tan(delta) / L)^2)`` over the states of a KS
    trajectory (CommonRoad's friction circle, with each state's acceleration to the next)."""
    states = traj.state_list
    load = 0.0
    for s0, s1 in zip(states, states[1:]):
        lateral = s0.velocity**2 * math.tan(s0.steering_angle) / vehicle["wheelbase"]
        load = max(load, math.hypot((s1.velocity - s0.velocity) / dt, lateral))
    return load


@needs_data
def test_regression_a_plan_that_speeds_up_stays_inside_the_friction_circle():
    """DEU_A9's plans speed up from 28 to over 30 m/s to arrive in time; optimised for
    a few seconds, the GA once found an S-curve that was only drivable at the start
    speed, and the drivability checker rejected the state where the car took it faster.
    The speed profile now keeps the lateral acceleration within the friction circle."""
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2

    path = _file("DEU_A9-3_1_T-1.xml")
    scn, info = cr.load(path)
    assert scn.vehicle["max_speed"] > scn.vehicle["speed"]
    # One thread and a target cost: the GA's 20-odd generations to that cost give the
    # same plan on any machine (the budget is only an upper bound).
    result = apapf.plan(scn, "apa-apf", seed=0, time=60.0, threads=1, target_cost=1.6238)
    assert result.reached and result.metrics["cost"] <= 1.6238, (result.status, result.metrics["cost"])
    assert result.progress["generations"] > 10
    assert max(result.speeds) > scn.vehicle["speed"] + 1.0, "the plan drives faster than it starts"
    traj = cr.to_trajectory(result, info["dt"], initial_time_step=info["initial_time_step"], vehicle=scn.vehicle)
    assert _friction_load(traj, scn.vehicle, info["dt"]) <= parameters_vehicle2().longitudinal.a_max
    verdict = cr.check(path, traj)
    assert verdict["collision_free"] and verdict["feasible"], verdict["details"]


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
def test_check_of_a_one_state_trajectory_gives_a_clear_result():
    """commonroad-drivability-checker's feasibility check indexes a second state and
    valid_solution never accepts one state: check says so instead of raising."""
    from commonroad.scenario.trajectory import Trajectory

    path = _file("ZAM_Tutorial-1_2_T-1.xml")
    scn, info = cr.load(path)
    x, y, th = scn.start
    poses = np.array([[x, y, th, 0.0], [x + 2.2, y, th, info["dt"]]])
    two = cr.to_trajectory(poses, info["dt"], vehicle=scn.vehicle)
    verdict = cr.check(path, Trajectory(two.initial_time_step, two.state_list[:1]))
    feasibility = verdict["criteria"]["feasibility"]
    assert not feasibility["passed"] and "one state" in feasibility["detail"]
    assert not verdict["valid"] and verdict["details"]["infeasible_step"] is None
    assert verdict["details"]["states"] == 1 and verdict["criteria"]["starts_at_initial_state"]["passed"]
    with pytest.raises(apapf.InvalidInputError, match="trajectory"):
        cr.check(path, None)
    with pytest.raises(apapf.InvalidInputError, match="trajectory: expected a CommonRoad Trajectory"):
        cr.check(path, np.zeros((3, 4)))


# ---------------------------------------------------------------------------
# The goal in full, the planner's goal inside it, starts at the road's beginning


def _variant(tmp_path, name: str, *, initial=None, goal_position=None, goal_steps=None) -> Path:
    """ZAM_Tutorial-1_1 with the initial state's fields and / or the first goal
    state's position or time-step window replaced, written as a new scenario file."""
    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    from commonroad.planning.goal import GoalRegion

    sc, pps = CommonRoadFileReader(str(_file("ZAM_Tutorial-1_1_T-1.xml"))).open()
    pp = next(iter(pps.planning_problem_dict.values()))
    for k, v in (initial or {}).items():
        setattr(pp.initial_state, k, v)
    if goal_position is not None or goal_steps is not None:
        from commonroad.common.util import Interval

        state = pp.goal.state_list[0]
        if goal_position is not None:
            state.position = goal_position
        if goal_steps is not None:
            state.time_step = Interval(*goal_steps)
        pp.goal = GoalRegion([state])
    out = tmp_path / f"{name}.xml"
    CommonRoadFileWriter(sc, pps).write_to_file(str(out), OverwriteExistingFile.ALWAYS)
    return out


def _goal_area_holds_the_region(path, scn, info) -> None:
    """Every vehicle centre the planner's goal allows (rear axle within the tolerance,
    heading within the heading tolerance) is inside the CommonRoad goal area, by
    CommonRoad's own test (``contains_point``)."""
    from commonroad.common.file_reader import CommonRoadFileReader

    _, pps = CommonRoadFileReader(str(path)).open()
    goal_state = pps.planning_problem_dict[info["planning_problem_id"]].goal.state_list[0]
    g = info["goal"]["region"]
    assert g == scn.goal
    b = scn.vehicle["length"] / 2 - scn.vehicle["rear_overhang"]
    rng = np.random.default_rng(0)
    edge = [(g["tolerance"], a) for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)]
    inner = [(g["tolerance"] * math.sqrt(rng.random()), rng.random() * 2 * math.pi) for _ in range(200)]
    for r, a in edge + inner:
        for dh in (-g["heading_tolerance"], 0.0, g["heading_tolerance"]):
            th = g["heading"] + dh
            centre = np.array(
                [g["x"] + r * math.cos(a) + b * math.cos(th), g["y"] + r * math.sin(a) + b * math.sin(th)]
            )
            assert goal_state.position.contains_point(centre), (r, a, dh, centre)


@needs_data
@pytest.mark.parametrize("name", sorted(EXPECTED_COUNTS))
def test_goal_is_in_info_in_full(name):
    from commonroad.common.file_reader import CommonRoadFileReader

    path = _file(name)
    kw = {"offroad": False} if "Loading_Bay" in name else {}
    scn, info = cr.load(path, **kw)
    _, pps = CommonRoadFileReader(str(path)).open()
    goal = pps.planning_problem_dict[info["planning_problem_id"]].goal
    states = info["goal"]["states"]
    assert len(states) == len(goal.state_list)
    lanelets = goal.lanelets_of_goal_position or {}
    for i, (mine, theirs) in enumerate(zip(states, goal.state_list)):
        assert mine["time_step"] == [theirs.time_step.start, theirs.time_step.end]
        assert mine["time"] == pytest.approx([(k - info["initial_time_step"]) * info["dt"] for k in mine["time_step"]])
        for field in ("velocity", "orientation"):
            if theirs.has_value(field):
                assert mine[field] == pytest.approx([getattr(theirs, field).start, getattr(theirs, field).end])
            else:
                assert mine[field] is None
        assert mine["lanelets"] == (lanelets.get(i) or None)
        if theirs.has_value("position"):
            assert mine["position"]["type"] in ("rectangle", "circle", "polygon", "compound")
        else:
            assert mine["position"] is None
    if goal.state_list[0].has_value("position"):
        _goal_area_holds_the_region(path, scn, info)


@needs_data
def test_goal_lanelets_become_their_union_polygon():
    import shapely
    from commonroad.common.file_reader import CommonRoadFileReader

    path = _file("USA_US101-3_3_T-1.xml")
    _, info = cr.load(path)
    sc, _ = CommonRoadFileReader(str(path)).open()
    state = info["goal"]["states"][0]
    assert state["lanelets"] == [31]
    lanelet = sc.lanelet_network.find_lanelet_by_id(31).polygon.shapely_object
    mine = shapely.Polygon(state["position"]["points"])
    assert mine.symmetric_difference(lanelet).area < 1e-6 * lanelet.area


@needs_data
@pytest.mark.parametrize("kind", ["circle", "polygon", "shape_group", "thin_rectangle", "half_off_road"])
def test_goal_shapes_load_and_hold_the_planner_goal(kind, tmp_path):
    """Every CommonRoad goal shape loads; the planner's goal stays inside it, also for a
    shape thinner than a car (no minimum tolerance pushes it out)."""
    from commonroad.geometry.shape import Circle, Polygon, Rectangle, ShapeGroup

    shapes = {
        "circle": Circle(3.0, np.array([120.0, 0.0])),
        "polygon": Polygon(np.array([[110.0, -1.5], [130.0, -1.5], [130.0, 1.5], [120.0, 1.7], [110.0, 1.5]])),
        "shape_group": ShapeGroup(
            [Rectangle(6.0, 3.0, np.array([120.0, 0.0])), Rectangle(6.0, 3.0, np.array([150.0, 7.0]))]
        ),
        "thin_rectangle": Rectangle(13.0, 0.15, np.array([120.0, 0.0])),
        # The tutorial road ends at y = 8.75: half of this rectangle is off it.
        "half_off_road": Rectangle(10.0, 6.0, np.array([120.0, 9.0])),
    }
    path = _variant(tmp_path, kind, goal_position=shapes[kind])
    scn, info = cr.load(path)
    doc = info["goal"]["states"][0]["position"]
    expected = {"circle": "circle", "polygon": "polygon", "shape_group": "compound"}
    expected.update(thin_rectangle="rectangle", half_off_road="rectangle")
    assert doc["type"] == expected[kind]
    assert info["goal"]["states"][0]["lanelets"] is None
    assert 0 < scn.goal["tolerance"] <= (0.075 if kind == "thin_rectangle" else 3.0)
    _goal_area_holds_the_region(path, scn, info)
    if kind == "half_off_road":  # the planner's goal is the part on the road
        g = scn.goal
        b = scn.vehicle["length"] / 2 - scn.vehicle["rear_overhang"]
        assert g["y"] + b * math.sin(g["heading"]) + g["tolerance"] < 8.75


@needs_data
def test_start_whose_body_overhangs_the_road_beginning_loads_and_plans(tmp_path):
    """The tutorial road begins at x = 0; a car centred at x = 1 overhangs it by 1.25 m.
    It loads, the planner may start there, and its plan reaches the goal (in a goal
    window moved later by the 14 m the start moved back). The tutorial's other car,
    which cuts in 3 m ahead of this moved-back start a second later (no speed profile
    brakes that hard at 4 m/s^2, and the path does not move aside), is left out: the
    start is what is under test."""
    path = _variant(tmp_path, "overhang", initial={"position": np.array([1.0, 0.0])}, goal_steps=(35, 60))
    scn, info = cr.load(path)
    b = scn.vehicle["length"] / 2 - scn.vehicle["rear_overhang"]
    assert scn.start[0] == pytest.approx(1.0 - b)
    doc = scn.to_dict()
    doc["moving"] = []
    result = apapf.plan(apapf.Scenario.from_dict(doc, origin=str(path)), "apa-apf", seed=0, time=2.0)
    assert result.reached, result.status
    # Only the body's place is freed: a car placed further back still overlaps the off-road obstacle.
    assert not apapf.evaluate(scn, np.array([[1.0 - b - 1.0, 0.0, 0.0]]))["collision_free"]
    # A centre on the border of the first lanelet is on the road too.
    cr.load(_variant(tmp_path, "border", initial={"position": np.array([0.0, 0.0])}))
    far = _variant(tmp_path, "far", initial={"position": np.array([1.0, 20.0])})
    with pytest.raises(apapf.InvalidInputError, match=r"far\.xml: the start .* is off the lanelets"):
        cr.load(far)


# ---------------------------------------------------------------------------
# check and CommonRoad's valid_solution agree, criterion by criterion

needs_triangle = pytest.mark.skipif(
    not cr.triangle_available(),
    reason="valid_solution's road boundary needs the 'triangle' package (extra commonroad-check; non-commercial licence)",
)


def _commonroad_says(scenario_path, solution_path) -> dict[str, bool]:
    """Each of valid_solution's checks on the solution file, run by CommonRoad itself."""
    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad.common.solution import CommonRoadSolutionReader
    from commonroad_dc.feasibility import solution_checker as sc

    scenario, pps = CommonRoadFileReader(str(scenario_path)).open()
    sol = CommonRoadSolutionReader.open(str(solution_path))

    def ok(fn) -> bool:
        try:
            return bool(fn())
        except Exception:  # each check raises when it fails
            return False

    return {
        "goal_reached": ok(lambda: sc.goal_reached(scenario, pps, sol)),
        "starts_at_initial_state": ok(lambda: sc.starts_at_correct_state(sol, pps)),
        "obstacles": ok(lambda: not sc.obstacle_collision(scenario, pps, sol)),
        "road_boundary": ok(lambda: not sc.boundary_collision(scenario, pps, sol)),
        "feasibility": ok(lambda: all(r[0] for r in sc.solution_feasible(sol, scenario.dt, pps).values())),
        "all_planning_problems": ok(lambda: sc.solved_all_problems(pps, sol)),
        "valid": ok(lambda: sc.valid_solution(scenario, pps, sol)[0]),
    }


def _assert_agree(scenario_path, solution_path) -> dict:
    verdict = cr.check(scenario_path, solution_path)
    theirs = _commonroad_says(scenario_path, solution_path)
    c = {k: v["passed"] for k, v in verdict["criteria"].items()}
    mine = {
        "goal_reached": c["goal_reached"],
        "starts_at_initial_state": c["starts_at_initial_state"],
        "obstacles": c["static_collision"] and c["dynamic_collision"],
        "road_boundary": c["road_boundary"],
        "feasibility": c["feasibility"],
        "all_planning_problems": c["all_planning_problems"],
        "valid": verdict["valid"],
    }
    assert mine == theirs, cr.format_report(verdict)
    # A state that meets the whole goal meets each of its parts.
    if c["goal_reached"]:
        assert all(c[k] for k in ("goal_position", "goal_time", "goal_velocity", "goal_orientation"))
    return verdict


def _straight(path, info, scn, steps: int = 30):
    """The initial state driven straight on at its velocity: a trajectory for every
    scenario, planned or not, that meets some criteria and fails others."""
    from commonroad.common.file_reader import CommonRoadFileReader

    _, pps = CommonRoadFileReader(str(path)).open()
    init = pps.planning_problem_dict[info["planning_problem_id"]].initial_state
    v = max(float(getattr(init, "velocity", 0.0) or 0.0), 1.0)
    x, y, th = scn.start
    k = np.arange(steps)
    s = v * info["dt"] * k
    poses = np.column_stack([x + s * math.cos(th), y + s * math.sin(th), np.full(steps, th), info["dt"] * k])
    return cr.to_trajectory(poses, info["dt"], initial_time_step=info["initial_time_step"], vehicle=scn.vehicle)


@needs_data
@needs_triangle
@pytest.mark.parametrize("name", sorted(EXPECTED_COUNTS))
def test_check_agrees_with_valid_solution_criterion_by_criterion(name, tmp_path):
    path = _file(name)
    scn, info = cr.load(path, **({"offroad": False} if "Loading_Bay" in name else {}))
    trajectories = {"straight": _straight(path, info, scn)}
    result = apapf.plan(scn, "apa-apf", seed=0, time=2.0)
    if len(result.poses) >= 2:
        trajectories["plan"] = cr.to_trajectory(
            result, info["dt"], initial_time_step=info["initial_time_step"], vehicle=scn.vehicle
        )
    for label, traj in trajectories.items():
        out = tmp_path / f"{label}.xml"
        cr.write_solution(out, path, traj, info["planning_problem_id"])
        verdict = _assert_agree(path, out)
        assert verdict["boundary_method"] == "triangulation"
        if "Loading_Bay" in name:
            assert not verdict["criteria"]["all_planning_problems"]["passed"]  # 12 problems, one solved


@needs_data
@needs_triangle
def test_check_agrees_with_valid_solution_on_its_edge_cases(tmp_path):
    """Where a looser check disagrees with valid_solution: an initial orientation
    outside [-pi, pi] (compared without wrapping), a trajectory one time step late, a
    car body over the road's beginning (obb_rectangles leave road ends open), a single
    state (CommonRoad's feasibility check raises)."""
    from commonroad.scenario.trajectory import Trajectory

    # Initial orientation 2 pi: the trajectory keeps it (valid_solution does not wrap angles).
    twopi = _variant(tmp_path, "twopi", initial={"orientation": 2 * math.pi})
    scn, info = cr.load(twopi)
    result = apapf.plan(scn, "apa-apf", seed=0, time=1.0)
    traj = cr.to_trajectory(result, info["dt"], vehicle=scn.vehicle)
    assert traj.state_list[0].orientation == pytest.approx(2 * math.pi, abs=1e-3)  # the file keeps 4 decimals
    cr.write_solution(tmp_path / "twopi-sol.xml", twopi, traj)
    assert _assert_agree(twopi, tmp_path / "twopi-sol.xml")["criteria"]["starts_at_initial_state"]["passed"]
    wrapped = Trajectory(0, [traj.state_list[0]])
    wrapped.state_list[0].orientation = 0.0
    cr.write_solution(tmp_path / "wrapped-sol.xml", twopi, Trajectory(0, [wrapped.state_list[0], *traj.state_list[1:]]))
    verdict = _assert_agree(twopi, tmp_path / "wrapped-sol.xml")
    assert "orientation" in verdict["criteria"]["starts_at_initial_state"]["detail"]

    # One time step late.
    path = _file("ZAM_Tutorial-1_1_T-1.xml")
    scn, info = cr.load(path)
    result = apapf.plan(scn, "apa-apf", seed=0, time=1.0)
    late = cr.to_trajectory(result, info["dt"], initial_time_step=1, vehicle=scn.vehicle)
    on_time = cr.to_trajectory(result, info["dt"], vehicle=scn.vehicle)
    cr.write_solution(tmp_path / "late-sol.xml", path, late)
    verdict = _assert_agree(path, tmp_path / "late-sol.xml")
    assert "time_step" in verdict["criteria"]["starts_at_initial_state"]["detail"]

    # The body 0.25 m over the road's beginning at time step 0.
    over = _variant(tmp_path, "over", initial={"position": np.array([2.0, 0.0]), "velocity": 10.0})
    scn, info = cr.load(over)
    cr.write_solution(tmp_path / "over-sol.xml", over, _straight(over, info, scn))
    verdict = _assert_agree(over, tmp_path / "over-sol.xml")
    assert verdict["criteria"]["road_boundary"]["detail"].startswith("leaves the road at time step 0")

    # A single state.
    one = tmp_path / "one-sol.xml"
    cr.write_solution(one, path, Trajectory(0, on_time.state_list[:1]))
    assert not _assert_agree(path, one)["criteria"]["feasibility"]["passed"]


@needs_data
def test_solution_names_model_type_and_cost_function_and_check_reports_the_cost(tmp_path):
    from commonroad.common.solution import CommonRoadSolutionReader, CostFunction, VehicleModel, VehicleType

    path = _file("ZAM_Tutorial-1_1_T-1.xml")
    scn, info = cr.load(path)
    result = apapf.plan(scn, "apa-apf", seed=0, time=1.0)
    assert result.reached, result.status
    traj = cr.to_trajectory(result, info["dt"], vehicle=scn.vehicle)
    for name in ("JB1", "SM1"):
        out = tmp_path / f"{name}.xml"
        cr.write_solution(out, path, traj, cost_function=name)
        pps = CommonRoadSolutionReader.open(str(out)).planning_problem_solutions[0]
        assert (pps.vehicle_model, pps.vehicle_type, pps.cost_function) == (
            VehicleModel.KS,
            VehicleType.BMW_320i,
            CostFunction[name],
        )
        verdict = cr.check(path, out)
        assert verdict["cost_function"] == name and (verdict["vehicle_model"], verdict["vehicle_type"]) == ("KS", 2)
        assert verdict["cost"] is not None and math.isfinite(verdict["cost"]), verdict["cost_error"]
        if name == "JB1":  # JB1 is the time from the first to the last state
            assert verdict["cost"] == pytest.approx((len(traj.state_list) - 1) * info["dt"])
    with pytest.raises(apapf.InvalidInputError, match="cost_function: expected one of"):
        cr.write_solution(tmp_path / "bad.xml", path, traj, cost_function="FAST")
    assert not (tmp_path / "bad.xml").exists()


@needs_data
def test_cli_exports_a_solution_and_checks_it(tmp_path, capsys):
    import json

    from apapf import cli

    path = _file("ZAM_Tutorial-1_1_T-1.xml")
    out = tmp_path / "plan"
    code = cli.main(["plan", str(path), "--time", "1", "--export", "commonroad", "--no-png", "--out", str(out)])
    assert code == 0 and (out / "solution.xml").is_file()
    capsys.readouterr()
    code = cli.main(["check", str(path), str(out / "solution.xml"), "--json", str(tmp_path / "check.json")])
    text = capsys.readouterr().out
    verdict = json.loads((tmp_path / "check.json").read_text())
    assert code == (0 if verdict["valid"] else 2)
    for name in cr.CRITERIA:
        assert name.replace("_", " ") in text
    assert set(verdict["criteria"]) == set(cr.CRITERIA) and "cost JB1" in text
    # A solution of another scenario's problem, a missing file, a scenario of another kind.
    other = _file("USA_US101-3_3_T-1.xml")
    assert cli.main(["check", str(other), str(out / "solution.xml")]) == 1
    assert "planning problem 100 is not in the scenario" in capsys.readouterr().err
    assert cli.main(["check", str(path), str(tmp_path / "nope.xml")]) == 1
    assert "nope.xml: no such CommonRoad solution file" in capsys.readouterr().err
    assert cli.main(["plan", "trap", "--export", "commonroad", "--out", str(tmp_path / "t")]) == 1
    assert "not a CommonRoad scenario" in capsys.readouterr().err


@needs_data
def test_check_without_triangle_says_its_road_boundary_is_approximate(monkeypatch):
    """Without the 'triangle' package check still runs, on CommonRoad's obb_rectangles
    boundary, and says that this boundary leaves the road's ends open."""
    from apapf.commonroad import checker

    monkeypatch.setattr(checker, "triangle_available", lambda: False)
    path = _file("ZAM_Tutorial-1_1_T-1.xml")
    scn, info = cr.load(path)
    verdict = cr.check(path, _straight(path, info, scn))
    assert verdict["boundary_method"] == "obb_rectangles"
    assert "approximate" in verdict["criteria"]["road_boundary"]["detail"]
    assert "obb_rectangles" in cr.format_report(verdict)
