"""`apapf plan ... --planner apa-apf`: exits 0, writes progress.csv (the anytime
curve) whose best cost never rises once finite, and the plan passes the
independent shapely collision check."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
from conftest import collisions, run_cli

import apapf


def test_cli_apa_apf_writes_progress_csv(tmp_path):
    out = tmp_path / "apa"
    r = run_cli("plan", "paper-city", "--planner", "apa-apf", "--time", "1", "--out", str(out))
    assert r.returncode == 0, r.stderr
    with open(out / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and list(rows[0]) == list(apapf.HISTORY_COLUMNS)
    costs = [float(row["best_cost"]) for row in rows]
    times = [float(row["time_s"]) for row in rows]
    assert all(b >= a for a, b in zip(times, times[1:])), "time_s must not go back"
    finite = [c for c in costs[next(i for i, c in enumerate(costs) if math.isfinite(c)) :]]
    assert all(math.isfinite(c) for c in finite), "best cost became infinite after a valid plan"
    assert all(b <= a for a, b in zip(finite, finite[1:])), f"best cost rose: {finite}"
    doc = json.loads((out / "plan.json").read_text())
    assert doc["status"] == "reached"
    assert math.isclose(doc["metrics"]["cost"], finite[-1], rel_tol=1e-9)
    scn = apapf.load_scenario("paper-city")
    assert collisions(scn, np.asarray(doc["poses"])) == []


def test_history_only_for_apa_apf():
    scn = apapf.load_scenario("open")
    assert apapf.plan(scn, "naive-apf").history is None
    r = apapf.plan(scn, "apa-apf", time=0.2)
    assert r.history is not None and r.history.shape[1] == len(apapf.HISTORY_COLUMNS) == 8
    assert r.history.dtype == np.float64


def test_threads_default_to_the_available_cores_and_do_not_change_the_plan(monkeypatch):
    from apapf import arguments

    assert arguments.check_threads("threads", None) == arguments.available_cores() >= 1
    monkeypatch.setattr(arguments, "available_cores", lambda: 2)
    assert arguments.check_threads("threads", None) == 2
    # The first valid plan is the same on one thread and on the default count.
    scn = apapf.load_scenario("paper-city:seed=2")
    one = apapf.plan(scn, "apa-apf", seed=3, time=30.0, threads=1, prior="rrt", stop_at_first=True)
    default = apapf.plan(scn, "apa-apf", seed=3, time=30.0, prior="rrt", stop_at_first=True)
    assert one.reached and default.reached
    assert np.array_equal(one.poses, default.poses)
