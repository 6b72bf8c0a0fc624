"""The command line's everyday habits: budgets, defaults, task and vehicle options,
and every input kind in every command that reads a scenario."""

from __future__ import annotations

import csv
import json
import os
import tomllib
from pathlib import Path

import pytest
from conftest import run_cli
from test_maps_cli import room, street  # noqa: F401  (fixtures)

import apapf
import apapf.sim
from apapf.cli import build_parser, number_lists_joined

DATA = Path(os.environ.get("APAPF_DATA", Path(__file__).resolve().parents[3] / "shared" / "data"))

# A 20 x 20 m square around the origin, so poses with negative coordinates are inside.
CENTERED = """
name = "centered"
bounds = { min = [-10.0, -10.0], max = [10.0, 10.0] }
start = { x = -5.0, y = -5.0, theta = 0.0 }
goal = { x = 5.0, y = 5.0 }
"""


def assert_one_line_error(proc, *needles: str) -> None:
    assert proc.returncode == 1, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("apapf: error: "), proc.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])


def exported(tmp_path: Path, *args: str) -> dict:
    """The scenario-file document `apapf scenarios --export` writes for ARGS."""
    f = tmp_path / "exported.toml"
    proc = run_cli("scenarios", "--export", *args[:1], str(f), *args[1:])
    assert proc.returncode == 0, proc.stderr
    return tomllib.loads(f.read_text())


# --- budgets -----------------------------------------------------------------


@pytest.mark.parametrize("value", ["1e19", "1e12", "1000001", "inf", "nan", "0", "-2"])
def test_time_beyond_the_maximum_or_not_positive_is_one_line(tmp_path, value):
    proc = run_cli("plan", "trap", f"--time={value}", "--out", str(tmp_path))
    assert_one_line_error(proc, "--time")
    assert not list(tmp_path.iterdir()), "nothing written for bad input"


def test_time_up_to_the_maximum_is_accepted():
    args = build_parser().parse_args(["plan", "trap", "--time", "1e6", "--out", "o"])
    assert args.time == apapf.MAX_TIME_S == 1e6


def test_api_budgets_are_capped(trap):
    with pytest.raises(apapf.InvalidInputError, match="time"):
        apapf.plan(trap, time=1e19)
    with pytest.raises(apapf.InvalidInputError, match="time"):
        apapf.AnytimePlanner(trap).start(time=1e19)
    with pytest.raises(apapf.InvalidInputError, match="wall_clock"):
        apapf.sim.simulate("street-drive", wall_clock=1e19)
    # A wait longer than the clock can represent is a wait without a limit, not a panic.
    with apapf.AnytimePlanner(trap) as planner:
        planner.start(time=0.2)
        assert planner.wait(1e19) is True


def test_a_budget_is_kept(trap):
    # Generous bound (a loaded 2-core machine); docs/cli.md records measured overshoots.
    result = apapf.plan(trap, planner="apa-apf", time=0.5)
    assert 0.45 <= result.timing["solve_s"] <= 0.5 * 1.05 + 0.2


# --- defaults and habits -------------------------------------------------------


def test_plan_defaults_to_apa_apf(tmp_path):
    proc = run_cli("plan", "trap", "--time", "0.3", "--no-png", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "plan.json").read_text())["planner"] == "apa-apf"


def test_negative_numbers_after_start_and_goal(tmp_path):
    assert number_lists_joined(["plan", "x", "--start", "-3,4,0", "--goal", "-5,-5", "--seed", "1"]) == [
        "plan",
        "x",
        "--start=-3,4,0",
        "--goal=-5,-5",
        "--seed",
        "1",
    ]
    scenario = tmp_path / "centered.toml"
    scenario.write_text(CENTERED)
    out = tmp_path / "o"
    proc = run_cli(
        "plan", str(scenario), "--start", "-3,4,0", "--goal", "-5,-5", "--planner", "naive-apf", "--out", str(out)
    )
    assert proc.returncode in (0, 2), proc.stderr
    doc = json.loads((out / "plan.json").read_text())
    assert doc["poses"][0][:3] == [-3.0, 4.0, 0.0]


def test_goal_heading_and_tolerances(tmp_path):
    goal = exported(tmp_path, "open", "--goal", "90,60,1.5", "--goal-tolerance", "0.7", "--heading-tolerance", "0.2")[
        "goal"
    ]
    assert goal == {"x": 90.0, "y": 60.0, "tolerance": 0.7, "heading": 1.5, "heading_tolerance": 0.2}
    # x,y alone keeps the region's other fields.
    goal = exported(tmp_path, "open", "--goal", "80,50")["goal"]
    assert (goal["x"], goal["y"]) == (80.0, 50.0) and "heading" not in goal
    assert_one_line_error(run_cli("plan", "open", "--goal", "1,2,3,4", "--out", str(tmp_path)), "--goal")
    assert_one_line_error(run_cli("plan", "open", "--goal-tolerance", "-1", "--out", str(tmp_path)), "--goal-tolerance")


def test_vehicle_from_a_file(tmp_path):
    car = tmp_path / "car.toml"
    car.write_text('[vehicle]\npreset = "paper-car"\nspeed = 3.0\nname = "slow car"\n')
    vehicle = exported(tmp_path, "open", "--vehicle", str(car))["vehicle"]
    assert vehicle["speed"] == 3.0 and vehicle["name"] == "slow car"
    fields = tmp_path / "robot.json"
    fields.write_text(json.dumps({**apapf._core.vehicle_preset("small-robot"), "name": "my robot"}))
    assert exported(tmp_path, "open", "--vehicle", str(fields))["vehicle"]["name"] == "my robot"
    bad = tmp_path / "bad.toml"
    bad.write_text('preset = "paper-car"\nwheels = 4\n')
    assert_one_line_error(
        run_cli("plan", "open", "--vehicle", str(bad), "--out", str(tmp_path / "o")), "bad.toml", "wheels"
    )
    missing = tmp_path / "none.toml"
    assert_one_line_error(run_cli("plan", "open", "--vehicle", str(missing), "--out", str(tmp_path / "o")), "none.toml")


# --- every input everywhere ----------------------------------------------------


def test_sim_on_a_map_takes_start_and_goal(room, tmp_path):  # noqa: F811
    out = tmp_path / "sim"
    proc = run_cli(
        "sim", str(room), "--start=-0.6,0,0", "--goal", "1.2,0", "--max-time", "5", "--no-animation", "--out", str(out)
    )
    assert proc.returncode in (0, 2), proc.stderr
    log = json.loads((out / "sim.json").read_text())
    assert log["trajectory"][0][1:4] == [-0.6, 0.0, 0.0]
    assert log["vehicle"]["name"] == "small-robot"


def test_sim_keeps_the_script_under_a_new_vehicle(tmp_path):
    out = tmp_path / "sim"
    proc = run_cli(
        "sim", "street-drive", "--vehicle", "paper-car", "--max-time", "3", "--no-animation", "--out", str(out)
    )
    assert proc.returncode in (0, 2), proc.stderr
    log = json.loads((out / "sim.json").read_text())
    assert log["hidden"], "the scripted hidden obstacles are still there"


def test_export_of_a_map_task(street, tmp_path):  # noqa: F811
    m, scen = street
    doc = exported(tmp_path, str(m), "--scen", str(scen), "--task", "0")
    assert doc["obstacles"] and doc["vehicle"]["preset"] == "paper-car"
    doc = exported(tmp_path, str(m), "--start", "7,11,0", "--goal", "70,12")
    assert doc["start"]["x"] == 7.0 and doc["goal"]["x"] == 70.0


def test_batch_over_inputs_of_every_kind(street, tmp_path):  # noqa: F811
    m, _ = street
    scenario = tmp_path / "centered.toml"
    scenario.write_text(CENTERED)
    out = tmp_path / "batch"
    proc = run_cli("batch", "trap", str(scenario), "--planner", "naive-apf", "--time", "0.2", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["task"], r["scenario"]) for r in rows] == [("0", "trap"), ("1", "centered")]
    proc = run_cli("batch", str(m), "--start", "7,11,0", "--goal", "70,12", "--time", "0.2", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    with open(out / "results.csv") as f:
        (row,) = csv.DictReader(f)
    assert row["status"] == "reached" and row["valid"] == "true"
    assert_one_line_error(run_cli("batch", "trap", "--buckets", "1-2", "--out", str(out)), "--buckets")


@pytest.mark.skipif(not (DATA / "commonroad").is_dir(), reason="APAPF_DATA has no commonroad folder")
def test_commonroad_xml_is_an_input(tmp_path):
    pytest.importorskip("commonroad")
    xml = DATA / "commonroad" / "ZAM_Tutorial-1_1_T-1.xml"
    out = tmp_path / "plan"
    proc = run_cli("plan", str(xml), "--planner", "naive-apf", "--no-png", "--out", str(out))
    assert proc.returncode in (0, 2), proc.stderr
    assert json.loads((out / "plan.json").read_text())["scenario"] == "ZAM_Tutorial-1_1_T-1"
    assert exported(tmp_path, str(xml))["bounds"]


def test_plan_of_a_commonroad_xml_draws_roads_and_traffic(tmp_path, monkeypatch):
    pytest.importorskip("commonroad")
    from apapf import cli, plotting_commonroad

    drawn = []
    monkeypatch.setattr(plotting_commonroad, "save_commonroad_png", lambda scn, result, info, path: drawn.append(info))
    xml = DATA / "commonroad" / "ZAM_Tutorial-1_1_T-1.xml"
    code = cli.main(["plan", str(xml), "--planner", "naive-apf", "--out", str(tmp_path / "plan")])
    assert code in (0, 2)
    assert len(drawn) == 1 and "lanelets" in drawn[0]
