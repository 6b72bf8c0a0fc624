"""The apapf command line as a user runs it: exit codes, one-line errors, outputs."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import is_png, run_cli

METRIC_KEYS = {"length", "min_clearance", "mean_clearance", "smoothness", "max_curvature", "drivable", "safety", "cost"}


def assert_one_line_error(proc, *needles: str) -> None:
    assert proc.returncode == 1, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("apapf: error: "), lines[0]
    assert "Traceback" not in proc.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])


def test_console_script_is_installed():
    exe = shutil.which("apapf", path=str(Path(sys.executable).parent))
    assert exe is not None, "pip install . must install the apapf command"


def test_scenarios_lists_one_line_each():
    proc = run_cli("scenarios")
    assert proc.returncode == 0, proc.stderr
    names = [line.split()[0] for line in proc.stdout.strip().splitlines()]
    assert {"trap", "open", "paper-city"} <= set(names)


def test_plan_open_writes_schema_and_png(tmp_path):
    out = tmp_path / "out"
    proc = run_cli("plan", "open", "--planner", "naive-apf", "--seed", "3", "--time", "1", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((out / "plan.json").read_text())
    assert doc["status"] == "reached"
    assert doc["planner"] == "naive-apf"
    assert doc["seed"] == 3
    assert set(doc["metrics"]) >= METRIC_KEYS, doc["metrics"].keys()
    assert isinstance(doc["metrics"]["drivable"], bool)
    assert doc["metrics"]["length"] > 0
    assert "solve_s" in doc["timing"]
    poses = np.asarray(doc["poses"], dtype=np.float64)
    assert poses.ndim == 2 and poses.shape[1] == 4 and len(poses) > 10
    assert np.all(np.diff(poses[:, 3]) > 0), "times increase"
    assert is_png(out / "plan.png")
    assert sorted(p.name for p in out.iterdir()) == ["plan.json", "plan.png"], "no temporary files left"


def test_plan_failure_exits_2_and_still_writes(tmp_path, trap):
    out = tmp_path / "trap"
    proc = run_cli("plan", "trap", "--planner", "naive-apf", "--out", str(out))
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    doc = json.loads((out / "plan.json").read_text())
    assert doc["status"] != "reached"
    assert doc["status"] == doc["status"].lower() and " " not in doc["status"], "snake_case"
    if doc["status"] in ("local_minimum", "collision"):
        assert len(doc["status_location"]) == 2
    assert is_png(out / "plan.png")


def test_bad_scenario_name_is_one_line(tmp_path):
    proc = run_cli("plan", "no-such-scenario", "--out", str(tmp_path))
    assert_one_line_error(proc, "no-such-scenario", "trap")


def test_bad_start_is_one_line(tmp_path):
    proc = run_cli("plan", "open", "--start", "1,2", "--out", str(tmp_path))
    assert_one_line_error(proc, "--start", "1,2")
    proc = run_cli("plan", "open", "--start", "a,b,c", "--out", str(tmp_path))
    assert_one_line_error(proc, "--start")


def test_start_in_obstacle_is_one_line(tmp_path, trap):
    circle = next(o for o in trap.obstacles if o["type"] == "circle")
    x, y = circle["center"]
    proc = run_cli("plan", "trap", "--start", f"{x},{y},0", "--out", str(tmp_path))
    assert_one_line_error(proc, "start")


def test_nonexistent_file_is_one_line(tmp_path):
    missing = tmp_path / "missing.toml"
    proc = run_cli("plan", str(missing), "--out", str(tmp_path / "o"))
    assert_one_line_error(proc, "missing.toml")


def test_invalid_file_names_file_and_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        "[bounds]\nmin = [0, 0]\nmax = [50, 50]\n[start]\nx = 5\ny = 25\ntheta = 0\n"
        '[goal]\nx = 45\ny = 25\n[[obstacles]]\ntype = "circle"\ncenter = [25, 25]\nradius = -3\n'
    )
    proc = run_cli("plan", str(bad), "--out", str(tmp_path / "o"))
    assert_one_line_error(proc, "bad.toml", "radius")
    assert not (tmp_path / "o" / "plan.json").exists()


def test_unknown_planner_and_vehicle(tmp_path):
    assert_one_line_error(run_cli("plan", "open", "--planner", "warp-drive", "--out", str(tmp_path)), "warp-drive")
    assert_one_line_error(run_cli("plan", "open", "--vehicle", "tank", "--out", str(tmp_path)), "tank")


def test_bad_usage_exits_1_not_2(tmp_path):
    assert_one_line_error(run_cli("plan", "open"), "--out")
    assert_one_line_error(run_cli("plan", "open", "--time", "-1", "--out", str(tmp_path)), "--time")
    assert_one_line_error(run_cli("nonsense-command"))


def test_unwritable_out_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert_one_line_error(run_cli("plan", "open", "--out", str(blocker / "sub")), "--out")


def test_export_then_plan_from_file(tmp_path):
    f = tmp_path / "trap.toml"
    proc = run_cli("scenarios", "--export", "trap", str(f))
    assert proc.returncode == 0, proc.stderr
    assert f.exists() and "[bounds]" in f.read_text()
    a = run_cli("plan", str(f), "--planner", "naive-apf", "--out", str(tmp_path / "a"))
    b = run_cli("plan", "trap", "--planner", "naive-apf", "--out", str(tmp_path / "b"))
    pa = json.loads((tmp_path / "a" / "plan.json").read_text())["poses"]
    pb = json.loads((tmp_path / "b" / "plan.json").read_text())["poses"]
    assert a.returncode == b.returncode
    np.testing.assert_allclose(pa, pb, atol=1e-9)


def test_start_and_goal_override(tmp_path):
    out = tmp_path / "o"
    proc = run_cli("plan", "open", "--start", "10,50,0", "--goal", "90,50", "--out", str(out))
    assert proc.returncode in (0, 2), proc.stderr
    doc = json.loads((out / "plan.json").read_text())
    assert doc["poses"][0][:3] == [10.0, 50.0, 0.0]


def test_field_writes_png(tmp_path):
    proc = run_cli("field", "trap", "--grid", "12", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert is_png(tmp_path / "field.png")
    assert [p.name for p in tmp_path.iterdir()] == ["field.png"]


@pytest.mark.parametrize("spec", ["paper-city", "paper-city:seed=7"])
def test_paper_city_plans(tmp_path, spec):
    proc = run_cli("plan", spec, "--out", str(tmp_path))
    assert proc.returncode in (0, 2), proc.stderr
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert doc["scenario"] == (spec if ":" in spec else "paper-city:seed=0")
    assert is_png(tmp_path / "plan.png")
