"""Peers: the footprint validity binding, the OMPL adapter and `apapf bench peers`."""

from __future__ import annotations

import csv
import math
import pickle
import sqlite3
import subprocess
import sys

import numpy as np
import pytest
from conftest import collisions, is_png, run_cli

import apapf
from apapf import _core, batch, maps
from apapf.peers import report, runner, suites

DATA = suites.default_data_dir()
needs_data = pytest.mark.skipif(
    not all((DATA / sub).is_dir() for sub in ("movingai", "rosmaps")),
    reason=f"real-data folder {DATA} not found (set APAPF_DATA)",
)


def test_footprint_valid_agrees_with_shapely_and_counts(trap):
    rng = np.random.default_rng(3)
    x0, y0, x1, y1 = trap.bounds
    poses = rng.uniform([x0, y0, -math.pi], [x1, y1, math.pi], (300, 3))
    _core.reset_footprint_checks()
    one = np.array([_core.footprint_valid(trap._inner, *p) for p in poses])
    batch = _core.footprints_valid(trap._inner, poses)
    assert _core.footprint_checks() == 2 * len(poses)
    assert (one == batch).all()
    bad = set(collisions(trap, poses))
    shapely_valid = np.array([i not in bad for i in range(len(poses))])
    assert 0 < one.sum() < len(poses), "the sample should hold valid and invalid poses"
    # Touching at round-off distance may differ; nothing else may.
    assert (one == shapely_valid).mean() > 0.99
    checker = _core.FootprintChecker(trap._inner)
    assert checker.is_valid(*trap.start) and checker.checks == 1
    assert not checker.is_valid(math.nan, 0.0, 0.0)
    assert checker.reset() == 2 and checker.checks == 0


def test_footprints_valid_rejects_bad_arrays(trap):
    with pytest.raises(ValueError, match="poses"):
        _core.footprints_valid(trap._inner, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="poses"):
        _core.footprints_valid(trap._inner, np.array([[1.0, math.inf, 0.0]]))


def test_cusps_are_the_evaluators_metric(open_scenario):
    """The bench reports the core's ``cusps`` metric, not a count of its own."""
    forward = np.array([[10, 50, 0], [11, 50, 0], [12, 50, 0], [13, 50, 0]], dtype=float)
    back_and_forth = np.array([[10, 50, 0], [12, 50, 0], [11, 50, 0], [10, 50, 0], [12, 50, 0]], dtype=float)
    assert apapf.evaluate(open_scenario, forward)["cusps"] == 0
    assert apapf.evaluate(open_scenario, back_and_forth)["cusps"] == 2
    assert not hasattr(runner, "cusps")


def test_parse_planners():
    assert runner.parse_planners("apa-apf,ompl-BITstar-dubins") == ["apa-apf", "ompl-BITstar-dubins"]
    assert runner.parse_planners("ours") == list(runner.OUR_PLANNERS)
    assert len(runner.parse_planners("all")) == len(runner.OUR_PLANNERS) + 8
    with pytest.raises(ValueError, match="unknown planner"):
        runner.parse_planners("ompl-PRM-dubins")


def _valid_collision_free(scn, poses):
    m = apapf.evaluate(scn, poses)
    assert m["collision_free"] and m["reaches_goal"], m
    assert collisions(scn, poses) == []
    return m


def test_ompl_adapter_plans_pass_our_checks(trap, open_scenario):
    pytest.importorskip("ompl")
    from apapf.peers import ompl_adapter

    r = ompl_adapter.solve(trap, "RRTConnect", "reeds-shepp", time=1.0, seed=0)
    assert r.status == "Exact solution" and len(r.poses) > 2 and r.poses.shape[1] == 4
    assert r.first_solution_s is not None and r.first_solution_s <= r.plan_s
    assert r.validity_checks > 0 and r.validity_s > 0
    _valid_collision_free(trap, r.poses)
    step = np.hypot(*np.diff(r.poses[:, :2], axis=0).T)
    assert step.max() <= 0.11  # OMPL shares the states between segments, rounding per segment
    # The vehicle's turning radius reaches OMPL: a Dubins plan never turns tighter.
    for scn in (open_scenario, trap):
        d = ompl_adapter.solve(scn, "RRTConnect", "dubins", time=1.0, seed=0)
        m = _valid_collision_free(scn, d.poses)
        assert m["cusps"] == 0 and m["drivable"], m["max_curvature"]
    rs = ompl_adapter.solve(open_scenario, "RRTstar", "reeds-shepp", time=0.5, seed=0)
    m = _valid_collision_free(open_scenario, rs.poses)
    if m["cusps"] == 0:
        assert m["drivable"], m["max_curvature"]


def test_ompl_adapter_rejects_unknown_names(trap):
    from apapf.peers import ompl_adapter

    with pytest.raises(ValueError, match="planner"):
        ompl_adapter.solve(trap, "PRM")
    with pytest.raises(ValueError, match="space"):
        ompl_adapter.solve(trap, "RRTConnect", space="se2")


def test_bench_peers_writes_results_and_an_ompl_log(tmp_path):
    pytest.importorskip("ompl")
    from ompl.tools import readBenchmarkLog

    out = tmp_path / "b"
    r = run_cli(
        "bench",
        "peers",
        "--suite",
        "paper-city",
        "--runs",
        "1",
        "--time",
        "0.5",
        "--planners",
        "apa-apf,ompl-RRTConnect-reeds-shepp",
        "--out",
        str(out),
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0].keys()) == runner.COLUMNS
    assert [row["planner"] for row in rows] == ["apa-apf", "ompl-RRTConnect-reeds-shepp"]
    for row in rows:
        assert row["task"] == "paper-city:seed=0" and float(row["wall_s"]) <= 0.5 + 0.5
        if row["planner"] == "apa-apf" and row["solved"] == "true":
            # Regression: APA-APF's first valid plan is timed by its own clock, not by
            # the 5 ms polling of the background planner (which added 5-10 ms).
            assert row["first_valid_s"] == row["first_solution_s"] and float(row["first_valid_s"]) <= 0.5
        # Nothing is recorded for fixed times past the 0.5 s budget.
        assert all(row[f"{m}_at_{t}s"] == "" for t in ("1", "5") for m in runner.SNAPSHOT_METRICS)
        if row["cost_at_0.5s"]:
            assert row["length_at_0.5s"] and row["min_clearance_at_0.5s"] and row["smoothness_at_0.5s"]
        assert int(row["validity_checks"]) > 0
        if row["solved"] == "true":
            assert row["collision_free"] == "true" and row["drivable"] == "true" and row["first_valid_s"] != ""
    assert "| apa-apf |" in (out / "summary.md").read_text()

    # The log loads with OMPL's own reader (ompl_benchmark_statistics.py's readBenchmarkLog).
    db = tmp_path / "bench.db"
    readBenchmarkLog(str(db), [str(out / "paper-city.log")], False)
    con = sqlite3.connect(db)
    names = [n for (n,) in con.execute("SELECT name FROM plannerConfigs ORDER BY id")]
    assert names == ["apa-apf", "ompl-RRTConnect-reeds-shepp"]
    got = con.execute(
        "SELECT p.name, r.solved, r.best_cost, r.validity_checks FROM runs r JOIN plannerConfigs p ON p.id = r.plannerid ORDER BY r.id"
    ).fetchall()
    for (name, solved, cost, checks), row in zip(got, rows):
        assert name == row["planner"] and int(checks) == int(row["validity_checks"])
        assert bool(int(solved)) == (row["solved"] == "true")
        if row["cost"]:
            assert float(cost) == pytest.approx(float(row["cost"]), rel=1e-5)
    (limit,) = con.execute("SELECT timelimit FROM experiments").fetchone()
    assert limit == 0.5

    # The figure is drawn from the log (success, first valid plan, cost over time) and
    # can be redrawn from it; the data it draws is the log's.
    assert is_png(out / "peers.png")
    from apapf.peers.plots import load_log

    data = load_log(out / "paper-city.log")
    assert list(data["planners"]) == ["apa-apf", "ompl-RRTConnect-reeds-shepp"] and data["time_limit"] == 0.5
    for row in rows:
        d = data["planners"][row["planner"]]
        assert d["solved"] == [row["solved"] == "true"]
        if row["solved"] == "true":
            assert d["first_valid"][0] == pytest.approx(float(row["first_valid_s"]), rel=1e-5)  # CSV: 6 digits
            assert d["progress"][0] and d["progress"][0][-1][1] == pytest.approx(float(row["cost"]), rel=1e-5)
    again = tmp_path / "again.png"
    r = run_cli("bench", "plot", str(out / "paper-city.log"), "--out", str(again))
    assert r.returncode == 0, r.stderr
    assert is_png(again)
    (tmp_path / "not-a-log.log").write_text("hello\n")
    r = run_cli("bench", "plot", str(tmp_path / "not-a-log.log"), "--out", str(tmp_path / "x.png"))
    assert r.returncode == 1 and "not-a-log.log: not an OMPL benchmark log" in r.stderr, r.stderr
    assert not (tmp_path / "x.png").exists()


def test_bench_rejects_bad_arguments(tmp_path):
    r = run_cli("bench", "peers", "--runs", "0", "--out", str(tmp_path))
    assert r.returncode == 1 and "--runs" in r.stderr
    r = run_cli("bench", "peers", "--planners", "nope", "--out", str(tmp_path))
    assert r.returncode == 1 and "unknown planner" in r.stderr


def test_bench_rejects_a_bad_suite_and_missing_data(tmp_path):
    r = run_cli("bench", "peers", "--suite", "nope", "--out", str(tmp_path / "o"))
    assert r.returncode != 0 and "--suite" in r.stderr and "invalid choice" in r.stderr
    with pytest.raises(ValueError, match="--suite: unknown suite 'nope'"):
        suites.suite_tasks("nope", 2)
    r = run_cli(
        "bench",
        "peers",
        "--suite",
        "ros",
        "--planners",
        "naive-apf",
        "--data",
        str(tmp_path / "none"),
        "--out",
        str(tmp_path / "o"),
    )
    assert r.returncode == 1 and "--data:" in r.stderr and "turtlebot3_world.yaml not found" in r.stderr
    assert not (tmp_path / "o").exists()


def test_spaced_buckets_and_fixed_sample():
    assert batch.spaced_buckets(94, 10) == [0, 10, 21, 31, 42, 52, 63, 73, 84, 94]
    assert batch.spaced_buckets(9, 10) == list(range(10))
    assert batch.spaced_buckets(94, 1) == [47]
    for bad in (0, 11):
        with pytest.raises(ValueError, match="count"):
            batch.spaced_buckets(9, bad)
    tasks = [{"index": i, "bucket": b} for i, b in enumerate([2, 0, 1, 0, 2, 1, 2])]
    # First qualifying task of each bucket, in file order; a bucket with none gives nothing.
    assert [t["index"] for t in batch.fixed_sample(tasks, 3, lambda t: t["index"] != 1)] == [3, 2, 0]
    assert [t["index"] for t in batch.fixed_sample(tasks, 3, lambda t: t["bucket"] != 1)] == [1, 0]
    assert suites.tasks_per_map(7, 3) == [3, 2, 2] and suites.tasks_per_map(1, 2) == [1, 0]


def test_paper_city_suite():
    tasks = suites.suite_tasks("paper-city", 3)
    assert [(t.id, t.seed, t.map) for t in tasks] == [(f"paper-city:seed={i}", i, "paper-city") for i in range(3)]
    assert tasks[2].scenario().to_dict() == apapf.load_scenario("paper-city:seed=2").to_dict()


@needs_data
@pytest.mark.parametrize(
    "suite, maps_in_suite",
    [("movingai", suites.MOVINGAI_MAPS), ("rooms", suites.ROOMS_MAPS), ("ros", suites.ROS_MAPS)],
)
def test_map_suite_rules_are_deterministic_and_counted(suite, maps_in_suite):
    runs = 7
    tasks = suites.suite_tasks(suite, runs)
    assert tasks == suites.suite_tasks(suite, runs)  # deterministic
    assert pickle.loads(pickle.dumps(tasks)) == tasks  # what the executors ship
    assert len(tasks) == runs and [t.seed for t in tasks] == list(range(runs))
    assert len({t.id for t in tasks}) == runs
    per_map = [sum(t.map == m for t in tasks) for m in maps_in_suite]
    assert per_map == suites.tasks_per_map(runs, len(maps_in_suite))
    assert [t.map for t in tasks] == sorted((t.map for t in tasks), key=maps_in_suite.index)  # map by map
    if suite == "ros":  # task k of a map does not depend on --runs
        short = suites.suite_tasks(suite, 3)
        assert [(t.map, t.index, t.start, t.goal) for t in short] == [
            (t.map, t.index, t.start, t.goal) for t in tasks if t.index == 0
        ]


@needs_data
def test_movingai_suite_is_the_real_maps_fixed_sample():
    """Up to 20 tasks per map it is test_real_maps.py's buildable sample: for each of
    n evenly spaced buckets, the first task (file order) whose scenario builds."""
    tasks = suites.suite_tasks("movingai", 20)
    for name in suites.MOVINGAI_MAPS:
        grid = maps.load_map(DATA / "movingai" / name, resolution=2.0)
        scen = maps.load_scen(DATA / "movingai" / f"{name}.scen")
        top = max(t["bucket"] for t in scen)
        expected = []
        for b in sorted({round(i * top / 9) for i in range(10)}):
            for t in scen:
                if t["bucket"] != b:
                    continue
                try:
                    grid.task_scenario(t)
                except apapf.InvalidInputError:
                    continue
                expected.append(t["index"])
                break
        assert [t.index for t in tasks if t.map == name] == expected


@needs_data
@pytest.mark.parametrize("suite", ["movingai", "rooms", "ros"])
def test_map_suite_tasks_are_valid_scenarios(suite):
    vehicle = suites.ROS_VEHICLE if suite == "ros" else suites.MOVINGAI_VEHICLE
    for t in suites.suite_tasks(suite, 6):
        scn = t.scenario()
        assert scn.vehicle["name"] == vehicle
        start = np.array([scn.start])
        assert _core.footprint_valid(scn._inner, *scn.start), t.id
        assert collisions(scn, start) == [], t.id  # shapely agrees
        assert suites.goal_region_fits(scn), t.id
        if suite != "ros":
            cell = maps.load_scen(t.scen)[t.index]
            assert cell["map"].rsplit("/", 1)[-1] == t.map
            res = suites.MOVINGAI_RESOLUTION if suite == "movingai" else suites.ROOMS_RESOLUTION
            x, y = cell["start"]
            assert scn.start[:2] == pytest.approx(((x + 0.5) * res, (cell["height"] - y - 0.5) * res))
        else:
            gx, gy = scn.goal["x"], scn.goal["y"]
            assert (gx, gy) == t.goal and scn.start == t.start
            # Room to turn at both ends: the footprint fits at every checked heading.
            assert suites.heading_fits(scn, np.array([scn.start[:2], (gx, gy)])).all(), t.id
            _, min_distance = suites.ros_endpoints(maps.load_map(t.path))
            assert math.hypot(gx - scn.start[0], gy - scn.start[1]) >= min_distance > 2.0
            # Same free-space component: a disc RRT (no margin) connects start and goal.
            assert _core.rrt_prior_path(scn._inner, 0, 0.0)["length"] is not None, t.id


def _row(task, planner, cost_at_1s, first_valid_s):
    return {
        "task": task,
        "planner": planner,
        "cost_at_1s": cost_at_1s,
        "first_valid_s": first_valid_s,
        "solved": first_valid_s is not None,
        "cost": cost_at_1s,
        "validity_checks": 1,
        "s_per_check": None,
        "callback_s_per_check": None,
        "shapely_collision_free": None,
    }


@needs_data
def test_user_maps_become_a_suite_under_the_same_rules():
    """--maps: MovingAI maps take the movingai rule (at --resolution, with --vehicle),
    ROS maps the ros rule; the tasks equal the built-in suites' on the same maps."""
    boston = DATA / "movingai" / "Boston_0_256.map"
    warehouse = DATA / "rosmaps" / "warehouse.yaml"
    tasks = suites.map_suite_tasks([boston, warehouse], 4, None, None)
    assert [t.suite for t in tasks] == ["maps"] * 4 and [t.seed for t in tasks] == [0, 1, 2, 3]
    street = [t for t in suites.suite_tasks("movingai", 4) if t.map == boston.name]
    assert (tasks[0].resolution, tasks[0].vehicle) == (suites.MAPS_RESOLUTION, "paper-car")
    at_two = suites.map_suite_tasks([boston], 2, 2.0, None)
    assert [t.index for t in at_two] == [t.index for t in street]
    ros = [t for t in suites.suite_tasks("ros", 3) if t.map == warehouse.name]
    assert [(t.start, t.goal) for t in tasks[2:]] == [(t.start, t.goal) for t in ros] + [
        (t.start, t.goal) for t in suites.map_suite_tasks([warehouse], 2, None, None)[1:]
    ]
    assert tasks[1].scenario().vehicle["name"] == "paper-car" and tasks[2].scenario().vehicle["name"] == "small-robot"
    with pytest.raises(ValueError, match="--resolution: .*ROS map"):
        suites.map_suite_tasks([warehouse], 1, 2.0, None)
    with pytest.raises(ValueError, match="--maps: .*not found"):
        suites.map_suite_tasks([DATA / "movingai" / "nope.map"], 1)
    with pytest.raises(ValueError, match="not a MovingAI .map or a ROS map"):
        suites.map_suite_tasks([DATA / "MANIFEST.tsv"], 1)


def test_bench_rejects_maps_with_a_suite_and_options_without_maps(tmp_path):
    r = run_cli("bench", "peers", "--suite", "ros", "--maps", "x.map", "--out", str(tmp_path / "o"))
    assert r.returncode == 1 and "--maps" in r.stderr
    r = run_cli("bench", "peers", "--resolution", "2", "--out", str(tmp_path / "o"))
    assert r.returncode == 1 and "--resolution: only with --maps" in r.stderr


def test_head_to_head_counts_wins_against_the_best_ompl_planner():
    a, rc, rs = "apa-apf", "ompl-RRTConnect-dubins", "ompl-RRTstar-dubins"
    rows = [
        _row("t0", a, 1.0, 0.01),
        _row("t0", rc, 2.0, 0.5),
        _row("t0", rs, 1.0, 0.4),  # tie: a win
        _row("t1", a, 1.5, 0.02),
        _row("t1", rc, None, None),
        _row("t1", rs, 1.2, 0.3),  # loss
        _row("t2", a, 1.1, 0.03),
        _row("t2", rc, 1.0, 0.2),
        _row("t2", rs, None, None),  # only ours: a win
        _row("t3", a, None, None),
        _row("t3", rc, 1.0, 0.2),
        _row("t3", rs, 2.0, 0.6),  # only theirs
        _row("t4", a, None, None),
        _row("t4", rc, None, None),
        _row("t4", rs, None, None),
        _row("t5", rc, 1.0, 0.1),
        _row("t5", rs, 1.0, 0.1),  # apa-apf did not run: left out
    ]
    summary = report.summary_rows(rows, [a, rc, rs])
    # Both OMPL planners solved 4 of 6; RRTConnect's median first valid plan is lower (0.35 s vs 0.5 s).
    assert report.best_ompl_planner(summary)["planner"] == rc
    h = report.head_to_head(rows, summary)
    assert (h["planner"], h["tasks"], h["wins"], h["only_ours"], h["only_theirs"], h["neither"]) == (rc, 5, 2, 1, 1, 1)
    assert h["ours_median_first_valid_s"] == 0.03 and h["median_first_valid_s"] == pytest.approx(0.35)
    assert h["first_valid_ratio"] == pytest.approx(0.03 / 0.35)
    text = report.summary_markdown(summary, "x", 2.0, suites.suite_tasks("paper-city", 6), None, h)
    assert f"**{rc}**" in text and "on **2 of 5 tasks** (40%)" in text and "= 0.0857 (target" in text
    rows = [r for r in rows if not (r["planner"] == rs and r["task"] == "t3")]  # RRT* now 3 of 5 solved
    assert report.best_ompl_planner(report.summary_rows(rows, [a, rc, rs]))["planner"] == rc
    assert report.head_to_head(rows, report.summary_rows(rows, [a])) is None


@needs_data
def test_bench_peers_map_suite_writes_results_summary_and_a_loadable_log(tmp_path):
    pytest.importorskip("ompl")
    from ompl.tools import readBenchmarkLog

    out = tmp_path / "m"
    planners = ["apa-apf", "ompl-RRTstar-dubins"]
    r = run_cli(
        "bench",
        "peers",
        "--suite",
        "movingai",
        "--runs",
        "2",
        "--time",
        "0.25",
        "--planners",
        ",".join(planners),
        "--out",
        str(out),
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    tasks = suites.suite_tasks("movingai", 2)
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0].keys()) == runner.COLUMNS
    assert [(row["task"], row["map"], row["task_index"], row["planner"]) for row in rows] == [
        (t.id, t.map, str(t.index), p) for t in tasks for p in planners
    ]
    assert {row["map"] for row in rows} == set(suites.MOVINGAI_MAPS)
    for row in rows:
        assert row["suite"] == "movingai" and float(row["wall_s"]) <= 0.25 + 0.5 and int(row["validity_checks"]) > 0
        if row["solved"] == "true":
            assert row["collision_free"] == "true" and row["shapely_collision_free"] == "true"
    summary = (out / "summary.md").read_text()
    assert "movingai, 2 tasks" in summary and "| apa-apf |" in summary
    assert "Head to head against the best OMPL planner" in summary and "**ompl-RRTstar-dubins**" in summary

    db = tmp_path / "m.db"
    readBenchmarkLog(str(db), [str(out / "movingai.log")], False)
    con = sqlite3.connect(db)
    (name,) = con.execute("SELECT name FROM experiments").fetchone()
    assert name == "movingai"
    # OMPL's own script (ompl_benchmark_statistics.py, shipped in the wheel) makes the same database.
    script_db = tmp_path / "script.db"
    proc = subprocess.run(
        [sys.executable, "-m", "ompl.ompl_benchmark_statistics", str(out / "movingai.log"), "-d", str(script_db)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    with sqlite3.connect(script_db) as c2:
        assert c2.execute("SELECT COUNT(*) FROM runs").fetchone() == con.execute("SELECT COUNT(*) FROM runs").fetchone()
    enum = dict(con.execute("SELECT value, description FROM enums WHERE name = 'task_map'").fetchall())
    got = con.execute(
        "SELECT p.name, r.task_map, r.task_index, r.validity_checks FROM runs r "
        "JOIN plannerConfigs p ON p.id = r.plannerid ORDER BY r.id"
    ).fetchall()
    by_planner = [row for p in planners for row in rows if row["planner"] == p]  # the log is planner by planner
    assert [(n, enum[m], str(k), int(c)) for n, m, k, c in got] == [
        (row["planner"], row["map"], row["task_index"], int(row["validity_checks"])) for row in by_planner
    ]


@needs_data
def test_ros_suite_runs_in_process(tmp_path):
    tasks = suites.suite_tasks("ros", 1)
    rows, total = runner.run_bench(tasks, 0.2, ["naive-apf"])
    (row,) = rows
    assert row["task"] == "turtlebot3_world.yaml:task=0" and row["map"] == "turtlebot3_world.yaml"
    assert (row["start_x"], row["start_y"], row["start_theta"]) == tasks[0].start
    assert (row["goal_x"], row["goal_y"]) == tasks[0].goal and row["validity_checks"] > 0
    assert 0 < total < 5


def test_first_solution_in_scientific_notation_is_read_as_a_number(tmp_path):
    """Regression: a 9.1e-05 s first plan must come back from the OMPL log as
    9.1e-05 s. Numbers are written as plain digits (numpy's repr of a float64 is
    ``np.float64(9.1e-05)``, which the log reader keeps as text) and read as numbers."""
    pytest.importorskip("ompl")
    from apapf.peers import plots

    first = np.float64(9.1e-05)
    row = {c: None for c in runner.COLUMNS}
    row.update(
        task="paper-city:seed=0",
        planner="apa-apf",
        library="apapf",
        map="paper-city",
        seed=0,
        task_index=0,
        solved=True,
        status="reached",
        first_valid_s=first,
        first_solution_s=first,
        wall_s=np.float64(0.5),
        cost=np.float64(2.5),
        validity_checks=np.int64(120),
        _series=[(first, np.float64(2.5))],
    )
    log = tmp_path / "paper-city.log"
    log.write_text(report.ompl_log_text([row], ["apa-apf"], "paper-city", 0.5, 1.0))
    assert "np.float64" not in log.read_text()
    data = plots.load_log(log)["planners"]["apa-apf"]
    assert data["first_valid"] == [pytest.approx(9.1e-05, rel=1e-12)]
    assert report.number_text(first) == "9.1e-05" and float(report.number_text(first)) == 9.1e-05
