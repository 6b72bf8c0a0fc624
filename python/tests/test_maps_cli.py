"""Maps through the Python API and the CLI on small synthetic files (no real data
needed): MovingAI .map/.scen and ROS YAML + PGM as scenarios, plan exports, batch runs."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from conftest import collisions, run_cli

# A 40 x 12 cell street (rows 3-8 free) between two blocks, 2 m cells: 80 x 24 m.
STREET_ROWS = ["@" * 40] * 3 + ["." * 40] * 6 + ["@" * 40] * 3


@pytest.fixture()
def street(tmp_path):
    m = tmp_path / "street.map"
    m.write_text("type octile\r\nheight 12\r\nwidth 40\r\nmap\r\n" + "\r\n".join(STREET_ROWS) + "\r\n")
    scen = tmp_path / "street.map.scen"
    lines = ["version 1"]
    # bucket, map, w, h, sx, sy, gx, gy, optimal; task 2 starts on a blocked cell.
    for bucket, (sx, sy, gx, gy) in enumerate([(3, 5, 36, 6), (5, 6, 30, 5), (10, 1, 30, 5), (34, 5, 8, 6)]):
        lines.append(f"{bucket}\tstreet.map\t40\t12\t{sx}\t{sy}\t{gx}\t{gy}\t{abs(gx - sx):.1f}")
    scen.write_text("\n".join(lines) + "\n")
    return m, scen


@pytest.fixture()
def room(tmp_path):
    """A ROS map: 60 x 40 px at 0.05 m (3 x 2 m), walls around, unknown patch at the right."""
    img = np.full((40, 60), 254, dtype=np.uint8)
    img[0, :] = img[-1, :] = img[:, 0] = img[:, -1] = 0
    img[10:30, 50:58] = 205  # unknown
    pgm = tmp_path / "room.pgm"
    pgm.write_bytes(b"P5\n60 40\n255\n" + img.tobytes())
    yaml = tmp_path / "room.yaml"
    yaml.write_text(
        "image: room.pgm\nresolution: 0.05\norigin: [-1.0, -1.0, 0.0]\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n"
    )
    return yaml


def test_load_scenario_on_a_movingai_task(street):
    import apapf

    m, scen = street
    scn = apapf.load_scenario(m, scen=scen, task=0)
    # Task 0: start cell (3, 5) -> centre (7, 24 - 11) = (7, 13); goal (36, 6) -> (73, 11).
    assert scn.start[:2] == (7.0, 13.0) and (scn.goal["x"], scn.goal["y"]) == (73.0, 11.0)
    assert scn.start[2] == 0.0, "heading along the street toward the goal"
    assert scn.vehicle["name"] == "paper-car" and scn.goal["tolerance"] == 4.0
    assert scn.bounds == (0.0, 0.0, 80.0, 24.0)
    wide = apapf.load_scenario(m, resolution=3.0, scen=scen, task=0)
    assert wide.bounds == (0.0, 0.0, 120.0, 36.0)
    robot = apapf.load_scenario(str(m), scen=str(scen), task=3, vehicle="small-robot")
    assert robot.vehicle["name"] == "small-robot" and abs(abs(robot.start[2]) - math.pi) < 1e-12


def test_a_map_is_parsed_once_for_many_tasks(street):
    import apapf
    from apapf import maps

    m, scen = street
    maps._load_cached.cache_clear()
    for task in (0, 1, 3):
        apapf.load_scenario(m, scen=scen, task=task)
    info = maps._load_cached.cache_info()
    assert (info.misses, info.hits) == (1, 2)
    assert maps.load_map(m) is maps.load_map(m)
    m.write_text(m.read_text().replace("@" * 40 + "\r\n.", "@" * 39 + ".\r\n.", 1))  # edited file: re-read
    assert maps.load_map(m) is not maps.load_map(m, cache=False)


def test_map_errors_name_the_problem(street, room):
    import apapf

    m, scen = street
    with pytest.raises(apapf.InvalidInputError, match="give --scen FILE --task K"):
        apapf.load_scenario(m)
    with pytest.raises(apapf.InvalidInputError, match="task 9 does not exist: the file has tasks 0 to 3"):
        apapf.load_scenario(m, scen=scen, task=9)
    with pytest.raises(apapf.InvalidInputError, match=r"start cell \(10, 1\) is blocked"):
        apapf.load_scenario(m, scen=scen, task=2)
    with pytest.raises(apapf.InvalidInputError, match="give --start x,y,theta and --goal x,y"):
        apapf.load_scenario(room)
    with pytest.raises(apapf.InvalidInputError, match="resolution"):
        apapf.load_scenario(room, resolution=1.0, start=(0, 0, 0), goal=(1, 0))
    with pytest.raises(apapf.InvalidInputError, match="only apply to map files"):
        apapf.load_scenario("trap", scen=scen)
    with pytest.raises(apapf.InvalidInputError, match="resolution"):
        apapf.load_scenario(m, resolution=-2.0, scen=scen, task=0)


def test_ros_map_unknown_cells_and_small_robot(room):
    import apapf
    from apapf import maps

    blocked = maps.load_map(room)
    free = maps.load_map(room, unknown="free")
    assert blocked.cell_counts()["unknown"] == 160 and blocked.bounds == pytest.approx((-1.0, -1.0, 2.0, 1.0))
    assert blocked.obstacle_count == free.obstacle_count + 1
    inside_unknown = ((-1 + 54 * 0.05), (-1 + 20 * 0.05), math.pi)
    with pytest.raises(apapf.InvalidInputError, match="overlaps"):
        apapf.load_scenario(room, start=inside_unknown, goal=(-0.5, 0.0))
    scn = apapf.load_scenario(room, start=inside_unknown, goal=(-0.5, 0.0), unknown="free")
    assert scn.vehicle["name"] == "small-robot"
    result = apapf.plan(apapf.load_scenario(room, start=(-0.6, 0.0, 0.0), goal=(1.2, 0.0)), planner="apa-apf", time=0.5)
    assert result.reached and collisions(scn, result.poses) == []


def test_export_csv_and_nav_path(open_scenario, tmp_path):
    import apapf
    from apapf import export

    result = apapf.plan(open_scenario, planner="naive-apf")
    rows = list(csv.reader(export.plan_csv(result).splitlines()))
    assert rows[0] == ["x", "y", "theta", "t", "v"] and len(rows) == len(result.poses) + 1
    assert np.array_equal(np.array(rows[1:], dtype=float), np.column_stack([result.poses, result.speeds]))
    doc = json.loads(export.nav_path_json(result, frame="odom"))
    assert doc["header"] == {"frame_id": "odom", "stamp": {"sec": 0, "nanosec": 0}}
    assert len(doc["poses"]) == len(result.poses)
    for pose, (x, y, theta, t) in zip(doc["poses"], result.poses):
        p, q = pose["pose"]["position"], pose["pose"]["orientation"]
        assert (p["x"], p["y"], p["z"]) == (x, y, 0.0)
        assert math.isclose(
            2 * math.atan2(q["z"], q["w"]), math.atan2(math.sin(theta), math.cos(theta)), abs_tol=1e-12
        ) or math.isclose(abs(theta), math.pi)
        assert math.isclose(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2, 1.0)
        stamp = pose["header"]["stamp"]
        assert math.isclose(stamp["sec"] + stamp["nanosec"] * 1e-9, t, abs_tol=1e-9)
    with pytest.raises(ValueError, match="poses"):
        export.plan_csv(np.zeros((3, 2)))


def test_cli_plan_on_a_map_with_exports(street, tmp_path):
    m, scen = street
    out = tmp_path / "out"
    r = run_cli(
        "plan",
        str(m),
        "--scen",
        str(scen),
        "--task",
        "0",
        "--planner",
        "apa-apf",
        "--time",
        "0.5",
        "--export",
        "csv,path",
        "--no-png",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    assert "street bucket 0" in r.stdout
    plan = json.loads((out / "plan.json").read_text())
    csv_rows = (out / "plan.csv").read_text().splitlines()
    assert csv_rows[0] == "x,y,theta,t,v" and len(csv_rows) == len(plan["poses"]) + 1
    path = json.loads((out / "path.json").read_text())
    assert path["header"]["frame_id"] == "map" and len(path["poses"]) == len(plan["poses"])
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "no temporary files left"


@pytest.mark.parametrize(
    "args, message",
    [
        (["--out", "o"], "give --scen FILE --task K"),
        (["--scen", "S", "--out", "o"], "give --task K"),
        (["--task", "1", "--out", "o"], "--task needs --scen"),
        (["--unknown", "free", "--scen", "S", "--task", "0", "--out", "o"], "--unknown applies to ROS maps"),
        (["--resolution", "0", "--out", "o"], "positive number of metres per cell"),
    ],
)
def test_cli_map_usage_errors(street, tmp_path, args, message):
    m, scen = street
    args = [str(scen) if a == "S" else str(tmp_path / a) if a == "o" else a for a in args]
    r = run_cli("plan", str(m), *args)
    assert r.returncode == 1 and message in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_cli_rejects_map_options_on_builtins_and_bad_exports(tmp_path):
    r = run_cli("plan", "trap", "--scen", "x.scen", "--out", str(tmp_path))
    assert r.returncode == 1 and "only for map scenarios" in r.stderr
    r = run_cli("plan", "trap", "--export", "csv,pdf", "--out", str(tmp_path))
    assert r.returncode == 1 and "csv, path" in r.stderr


def test_cli_field_on_a_ros_map(room, tmp_path):
    r = run_cli("field", str(room), "--start=-0.6,0,0", "--goal", "1.2,0", "--grid", "8", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "field.png").stat().st_size > 1000


def test_cli_batch_writes_results_and_summary(street, tmp_path):
    m, scen = street
    out = tmp_path / "batch"
    r = run_cli(
        "batch", str(m), "--scen", str(scen), "--buckets", "0-2", "--time", "0.3", "--jobs", "2", "--out", str(out)
    )
    assert r.returncode == 0, r.stderr
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[:10] == [
        "task",
        "bucket",
        "status",
        "solve_s",
        "first_solution_s",
        "length",
        "cost",
        "min_clearance",
        "drivable",
        "valid",
    ]
    assert [row["task"] for row in rows] == ["0", "1", "2"]
    assert rows[2]["status"] == "no_scenario" and "blocked" in rows[2]["note"] and rows[2]["valid"] == "false"
    assert rows[0]["status"] == "reached" and rows[0]["valid"] == "true" and float(rows[0]["length"]) > 50
    assert "success 2/3" in r.stdout and "over buildable tasks 2/2" in r.stdout
    r = run_cli("batch", str(m), "--scen", str(scen), "--buckets", "7-9", "--out", str(out))
    assert r.returncode == 1 and "no task" in r.stderr
    r = run_cli("batch", str(m), "--scen", str(scen), "--executor", "dask", "--out", str(out))
    assert r.returncode == 1 and "executor" in r.stderr


def test_batch_summary_counts():
    from apapf import batch

    rows = [
        {
            "task": 0,
            "bucket": 0,
            "status": "reached",
            "valid": True,
            "solve_s": 1.0,
            "first_solution_s": 0.1,
            "length": 10.0,
            "cost": 1.5,
        },
        {
            "task": 1,
            "bucket": 0,
            "status": "no_prior_path",
            "valid": False,
            "solve_s": 1.0,
            "first_solution_s": None,
            "length": None,
            "cost": None,
        },
        {
            "task": 2,
            "bucket": 1,
            "status": "no_scenario",
            "valid": False,
            "solve_s": None,
            "first_solution_s": None,
            "length": None,
            "cost": None,
        },
        {
            "task": 3,
            "bucket": 1,
            "status": "reached",
            "valid": True,
            "solve_s": 1.0,
            "first_solution_s": 0.3,
            "length": 30.0,
            "cost": 2.5,
        },
    ]
    s = batch.summarize(rows)
    assert (s["tasks"], s["built"], s["valid"]) == (4, 3, 2)
    assert s["success_rate"] == 0.5 and s["success_rate_built"] == pytest.approx(2 / 3)
    assert (s["median_first_solution_s"], s["median_length"], s["median_cost"]) == (0.2, 20.0, 2.0)
    assert batch.select_tasks([{"bucket": b, "index": b} for b in range(6)], (1, 4), limit=2) == [
        {"bucket": 1, "index": 1},
        {"bucket": 2, "index": 2},
    ]


def test_export_doctest_runs():
    import doctest

    from apapf import export

    failures, tried = doctest.testmod(export)
    assert tried > 0 and failures == 0
