"""Peers: the footprint validity binding, the OMPL adapter and `apapf bench peers`."""

from __future__ import annotations

import csv
import math
import sqlite3

import numpy as np
import pytest

import apapf
from apapf import _core
from apapf.peers import bench
from conftest import collisions, run_cli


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


def test_cusps_counts_direction_reversals():
    forward = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], dtype=float)
    back_and_forth = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0, 0], [0.0, 0, 0], [1.0, 0, 0]], dtype=float)
    assert bench.cusps(forward) == 0
    assert bench.cusps(back_and_forth) == 2


def test_parse_planners():
    assert bench.parse_planners("apa-apf,ompl-BITstar-dubins") == ["apa-apf", "ompl-BITstar-dubins"]
    assert bench.parse_planners("ours") == list(bench.OUR_PLANNERS)
    assert len(bench.parse_planners("all")) == len(bench.OUR_PLANNERS) + 8
    with pytest.raises(ValueError, match="unknown planner"):
        bench.parse_planners("ompl-PRM-dubins")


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
        assert bench.cusps(d.poses) == 0 and m["drivable"], m["max_curvature"]
    rs = ompl_adapter.solve(open_scenario, "RRTstar", "reeds-shepp", time=0.5, seed=0)
    m = _valid_collision_free(open_scenario, rs.poses)
    if bench.cusps(rs.poses) == 0:  # our evaluator reads a reversal as a kink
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
    r = run_cli("bench", "peers", "--suite", "paper-city", "--runs", "1", "--time", "0.5",
                "--planners", "apa-apf,ompl-RRTConnect-reeds-shepp", "--out", str(out), timeout=300)
    assert r.returncode == 0, r.stderr
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0].keys()) == bench.COLUMNS
    assert [row["planner"] for row in rows] == ["apa-apf", "ompl-RRTConnect-reeds-shepp"]
    for row in rows:
        assert row["task"] == "paper-city:seed=0" and float(row["wall_s"]) <= 0.5 + 0.5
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


def test_bench_rejects_bad_arguments(tmp_path):
    r = run_cli("bench", "peers", "--runs", "0", "--out", str(tmp_path))
    assert r.returncode == 1 and "--runs" in r.stderr
    r = run_cli("bench", "peers", "--planners", "nope", "--out", str(tmp_path))
    assert r.returncode == 1 and "unknown planner" in r.stderr
