"""ROS 2 MCAP recordings (apapf.mcap_export): ``apapf plan --export mcap`` and
``apapf sim --export mcap`` decoded with mcap_ros2.reader and compared with the
plan.json / sim.json the same command wrote; whole-or-nothing writing."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import run_cli

pytest.importorskip("mcap_ros2", reason="the mcap extra (mcap-ros2-support) is not installed")
# mcap_ros2.reader warns that it is deprecated in favour of mcap's reader with its decoder; it still decodes.
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

import apapf  # noqa: E402
from apapf import mcap_export  # noqa: E402


def read(path) -> dict[str, list]:
    from mcap_ros2.reader import read_ros2_messages

    topics: dict[str, list] = {}
    for m in read_ros2_messages(str(path)):
        topics.setdefault(m.channel.topic, []).append(m)
    return topics


def yaw(q) -> float:
    return 2.0 * math.atan2(q.z, q.w)


def stamp(h) -> float:
    return h.stamp.sec + h.stamp.nanosec * 1e-9


def angle_diff(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def check_map(msg, scenario) -> None:
    info = msg.info
    x0, y0, x1, y1 = scenario.bounds
    assert len(msg.data) == info.width * info.height
    assert info.width * info.resolution >= x1 - x0 - 1e-6 and info.height * info.resolution >= y1 - y0 - 1e-6
    assert (info.origin.position.x, info.origin.position.y) == (x0, y0)
    grid = np.asarray(msg.data, dtype=np.int16).reshape(info.height, info.width)
    assert set(np.unique(grid)) <= {0, 100}

    def cell(x: float, y: float) -> int:
        return int(grid[int((y - y0) / info.resolution), int((x - x0) / info.resolution)])

    sx, sy, _ = scenario.start
    assert cell(sx, sy) == 0, "the start is on a free cell"
    for o in scenario.obstacles:
        if o["type"] in ("circle", "rectangle"):
            assert cell(*o["center"]) == 100, f"obstacle {o['id']} is on the map"


def test_plan_export_mcap_matches_plan_json(tmp_path):
    r = run_cli(
        "plan", "trap", "--planner", "apa-apf", "--time", "0.3", "--no-png", "--export", "mcap", "--out", str(tmp_path)
    )
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "plan.json").read_text())
    topics = read(tmp_path / "plan.mcap")
    assert set(topics) == {"/map", "/obstacles", "/prior_paths", "/plan", "/vehicle", "/tf"}
    schemas = {t: ms[0].schema.name for t, ms in topics.items()}
    assert schemas == {
        "/map": "nav_msgs/msg/OccupancyGrid",
        "/obstacles": "visualization_msgs/msg/MarkerArray",
        "/prior_paths": "visualization_msgs/msg/MarkerArray",
        "/plan": "nav_msgs/msg/Path",
        "/vehicle": "geometry_msgs/msg/PoseStamped",
        "/tf": "tf2_msgs/msg/TFMessage",
    }
    poses = np.asarray(doc["poses"])
    (path,) = topics["/plan"]
    assert len(path.ros_msg.poses) == len(poses)
    for p, row in zip(path.ros_msg.poses, poses):
        assert p.header.frame_id == "map"
        assert abs(p.pose.position.x - row[0]) < 1e-9 and abs(p.pose.position.y - row[1]) < 1e-9
        assert angle_diff(yaw(p.pose.orientation), row[2]) < 1e-9
        assert abs(stamp(p.header) - row[3]) < 1e-6
    vehicle = topics["/vehicle"]
    assert len(vehicle) == len(poses) == len(topics["/tf"])
    for m, row in zip(vehicle, poses):
        assert abs(m.log_time_ns * 1e-9 - row[3]) < 1e-6
        assert abs(m.ros_msg.pose.position.x - row[0]) < 1e-9 and abs(m.ros_msg.pose.position.y - row[1]) < 1e-9
    tf = topics["/tf"][-1].ros_msg.transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id) == ("map", "base_link")
    assert abs(tf.transform.translation.x - poses[-1][0]) < 1e-9

    scenario = apapf.load_scenario("trap")
    check_map(topics["/map"][0].ros_msg, scenario)
    markers = [mk for mk in topics["/obstacles"][0].ros_msg.markers if mk.action == 0]
    assert sorted(mk.id for mk in markers) == sorted(o["id"] for o in scenario.obstacles)
    assert all(mk.type == 11 and len(mk.points) % 3 == 0 and mk.points for mk in markers)
    priors = [mk for mk in topics["/prior_paths"][0].ros_msg.markers if mk.action == 0]
    assert priors and all(mk.type == 4 and len(mk.points) >= 2 for mk in priors)
    assert doc["progress"]["bank size"] == len(priors)


def test_sim_export_mcap_matches_sim_json(tmp_path):
    r = run_cli("sim", "street-drive", "--no-animation", "--no-timing", "--export", "mcap", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    log = json.loads((tmp_path / "sim.json").read_text())
    topics = read(tmp_path / "sim.mcap")
    assert {"/map", "/obstacles", "/plan", "/vehicle", "/tf"} <= set(topics)
    traj = log["trajectory"]
    assert len(topics["/vehicle"]) == len(traj) == len(topics["/tf"])
    for m, (t, x, y, theta) in zip(topics["/vehicle"], traj):
        assert abs(stamp(m.ros_msg.header) - t) < 1e-6
        assert (m.ros_msg.pose.position.x, m.ros_msg.pose.position.y) == (x, y)
        assert angle_diff(yaw(m.ros_msg.pose.orientation), theta) < 1e-9
    plans = topics["/plan"]
    assert len(plans) == len(log["plans"])
    for m, p in zip(plans, log["plans"]):
        assert abs(m.log_time_ns * 1e-9 - p["time"]) < 1e-6
        got = [(q.pose.position.x, q.pose.position.y) for q in m.ros_msg.poses]
        assert got == [tuple(pt) for pt in p["points"]]
    # The obstacles change when the script's events and the sensor's reveals do.
    times = [round(m.log_time_ns * 1e-9, 6) for m in topics["/obstacles"]]
    expected = {0.0} | {e["time"] for e in log["events"] if not e["error"]}
    expected |= {h["revealed_at"] for h in log["hidden"] if h["revealed_at"] is not None}
    assert times == sorted(round(t, 6) for t in expected)
    final = {mk.id for mk in topics["/obstacles"][-1].ros_msg.markers if mk.action == 0}
    assert final == {o["id"] for o in log["final_obstacles"]} | {h["obstacle"]["id"] for h in log["hidden"]}
    check_map(topics["/map"][0].ros_msg, apapf.load_scenario("street-drive"))


def test_sim_export_mcap_shows_the_tracked_moving_cars_where_they_are(tmp_path):
    road = tmp_path / "crossing.toml"
    road.write_text(
        """
name = "crossing"
bounds = { min = [0.0, 0.0], max = [120.0, 40.0] }
vehicle = { preset = "paper-car" }
start = { x = 10.0, y = 20.0, theta = 0.0 }
goal = { x = 90.0, y = 20.0, tolerance = 2.0 }
[[moving]]
id = 7
shape = { type = "rectangle", center = [0.0, 0.0], size = [4.5, 2.0] }
start = [50.0, -10.0, 1.5707963]
velocity = [0.0, 4.0]
"""
    )
    out = tmp_path / "out"
    r = run_cli("sim", str(road), "--no-animation", "--no-timing", "--export", "mcap", "--out", str(out))
    assert r.returncode == 0, r.stderr
    log = json.loads((out / "sim.json").read_text())
    seen = [s for s in log["sightings"] if s["id"] == 7]
    assert seen, "the sensor tracked the crossing car"
    by_time = {round(m.log_time_ns * 1e-9, 6): m.ros_msg for m in read(out / "sim.mcap")["/obstacles"]}
    for s in seen[:: max(1, len(seen) // 5)]:
        msg = by_time[round(s["time"], 6)]
        car = [mk for mk in msg.markers if mk.id == 7 and mk.action == 0]
        assert len(car) == 1, f"the car at t = {s['time']}"
        xs = [p.x for p in car[0].points]
        ys = [p.y for p in car[0].points]
        # Its triangles cover where the sighting says it is.
        assert min(xs) <= s["pose"][0] <= max(xs) and min(ys) <= s["pose"][1] <= max(ys)
    before = min(by_time)
    assert not [mk for mk in by_time[before].markers if mk.id == 7 and mk.action == 0], "not before it is seen"


def test_message_definitions_carry_their_dependencies():
    text = mcap_export.full_msgdef("visualization_msgs/MarkerArray")
    for dep in ("visualization_msgs/Marker", "std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Point"):
        assert f"\nMSG: {dep}\n" in text
    assert text.count("MSG: visualization_msgs/Marker\n") == 1


def test_recording_is_whole_or_nothing(tmp_path):
    target = tmp_path / "out.mcap"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError), mcap_export.McapRecorder(target) as rec:
        rec.vehicle(1.0, 2.0, 0.5, 0.0)
        raise RuntimeError("crash while recording")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.mcap"]
    with mcap_export.McapRecorder(target) as rec:
        rec.vehicle(1.0, 2.0, 0.5, 0.25)
    (m,) = read(target)["/vehicle"]
    assert m.ros_msg.pose.position.y == 2.0 and abs(yaw(m.ros_msg.pose.orientation) - 0.5) < 1e-12


def test_occupancy_grid_resolution_is_coarsened_for_big_worlds():
    scenario = apapf.load_scenario("paper-city")
    grid, res = mcap_export.occupancy_grid(scenario, resolution=0.1)
    assert grid.size <= mcap_export.MAX_MAP_CELLS and res > 0.1
    with pytest.raises(apapf.InvalidInputError, match="resolution"):
        mcap_export.occupancy_grid(scenario, resolution=float("nan"))
