"""Known answers are given at once: a walled-off goal is `unreachable`, a start in
the goal region is its own plan, and `--stop-at-first` / `--target-cost` end the run
as soon as they hold, instead of spending the whole budget."""

from __future__ import annotations

import json
import subprocess
import sys

import apapf

WALLS = [
    {"type": "rectangle", "center": [80.0, 31.0], "size": [40.0, 2.0]},
    {"type": "rectangle", "center": [80.0, 69.0], "size": [40.0, 2.0]},
    {"type": "rectangle", "center": [61.0, 50.0], "size": [2.0, 40.0]},
    {"type": "rectangle", "center": [99.0, 50.0], "size": [2.0, 40.0]},
]


def _scenario(goal, obstacles=WALLS) -> apapf.Scenario:
    return apapf.Scenario.from_dict(
        {
            "name": "known",
            "bounds": {"min": [0, 0], "max": [120, 100]},
            "start": [10.0, 50.0, 0.0],
            "goal": goal,
            "obstacles": [dict(o, id=i + 1) for i, o in enumerate(obstacles)],
        }
    )


def _plan_cli(tmp_path, scn: apapf.Scenario, *args: str) -> tuple[subprocess.CompletedProcess, dict]:
    path = tmp_path / "scene.toml"
    scn.export(path)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "apapf", "plan", str(path), "--no-png", "--out", str(out), *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    return proc, json.loads((out / "plan.json").read_text())


def test_a_walled_off_goal_is_unreachable_at_once_with_the_component_sizes(tmp_path):
    proc, doc = _plan_cli(tmp_path, _scenario([80.0, 50.0]), "--time", "60")
    assert proc.returncode == 2, proc.stderr
    assert doc["status"] == "unreachable"
    assert "cells" in doc["status_detail"] and "m^2" in proc.stdout
    # Not the 60 s budget (the proof takes milliseconds; generous for a loaded machine).
    assert doc["timing"]["solve_s"] < 10.0


def test_every_planner_says_unreachable_in_python():
    scn = _scenario([80.0, 50.0])
    for planner in ("apa-apf", "rrt", "rrt-star"):
        result = apapf.plan(scn, planner=planner, time=0.5)
        assert result.status == "unreachable", planner
        assert result.status_detail and not result.reached


def test_a_start_in_the_goal_region_is_its_own_plan():
    scn = _scenario([11.0, 50.0], obstacles=[])
    for planner in ("apa-apf", "naive-apf", "rrt"):
        result = apapf.plan(scn, planner=planner, time=30.0)
        assert result.reached and len(result.poses) == 1, planner
        assert result.metrics["valid"] is True
        assert result.timing["solve_s"] < 10.0


def test_stop_at_first_and_target_cost_end_the_run_early(tmp_path):
    scn = apapf.load_scenario("trap")
    first = apapf.plan(scn, planner="apa-apf", time=60.0, stop_at_first=True)
    assert first.reached and first.timing["solve_s"] < 10.0
    cheap_enough = apapf.plan(scn, planner="apa-apf", time=60.0, target_cost=first.metrics["cost"] + 1.0)
    assert cheap_enough.reached and cheap_enough.timing["solve_s"] < 10.0
    assert cheap_enough.metrics["cost"] <= first.metrics["cost"] + 1.0
    proc, doc = _plan_cli(tmp_path, scn, "--time", "60", "--stop-at-first")
    assert proc.returncode == 0 and doc["status"] == "reached" and doc["timing"]["solve_s"] < 10.0


def test_bad_termination_arguments_are_one_line(tmp_path):
    scn = apapf.load_scenario("trap")
    proc = subprocess.run(
        [sys.executable, "-m", "apapf", "plan", "trap", "--target-cost", "nan", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 1 and "--target-cost" in proc.stderr and "Traceback" not in proc.stderr
    for bad in ({"prior": "dijkstra"}, {"target_cost": float("inf")}, {"stop_at_first": "yes"}):
        try:
            apapf.plan(scn, **bad)
        except apapf.InvalidInputError as e:
            assert next(iter(bad)) in str(e)
        else:
            raise AssertionError(f"{bad} was accepted")
