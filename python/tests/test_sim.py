"""`apapf sim`: the closed-loop simulation writes sim.json and sim.gif, is
deterministic in generations mode, and its logged trajectory never touches an
obstacle of the final true world (checked with shapely, independently of the core)."""

from __future__ import annotations

import json
import math

import pytest

shapely = pytest.importorskip("shapely")
from conftest import REPO, run_cli  # noqa: E402
from shapely.geometry import Point, Polygon  # noqa: E402

import apapf  # noqa: E402
import apapf.sim  # noqa: E402


def _shape(o: dict):
    kind = o["type"]
    if kind == "circle":
        return Point(o["center"]).buffer(o["radius"], quad_segs=32)
    if kind == "rectangle":
        (cx, cy), (w, h), a = o["center"], o["size"], o.get("angle", 0.0)
        c, s = math.cos(a), math.sin(a)
        return Polygon(
            [
                (cx + x * c - y * s, cy + x * s + y * c)
                for x, y in [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
            ]
        )
    if kind == "polygon":
        return Polygon(o["points"])
    return shapely.union_all([_shape(p) for p in o["parts"]])


def _footprint(v: dict, x: float, y: float, th: float):
    c, s = math.cos(th), math.sin(th)
    back, front, half = -v["rear_overhang"], v["length"] - v["rear_overhang"], 0.5 * v["width"]
    return Polygon(
        [
            (x + a * c - b * s, y + a * s + b * c)
            for a, b in [(back, -half), (front, -half), (front, half), (back, half)]
        ]
    )


def _collisions(log: dict) -> list[str]:
    obstacles = [(o["id"], _shape(o)) for o in log["final_obstacles"]]
    hits = []
    for t, x, y, th in log["trajectory"]:
        car = _footprint(log["vehicle"], x, y, th)
        hits += [f"t={t:.1f}: {i}" for i, shape in obstacles if car.intersects(shape)]
    return hits


def test_sim_command_writes_log_and_gif_deterministically(tmp_path):
    runs = []
    for name in ("a", "b"):
        out = tmp_path / name
        proc = run_cli(
            "sim",
            "street-drive",
            "--out",
            str(out),
            "--seed",
            "2",
            "--cycles-generations",
            "2",
            "--no-timing",
            "--frames",
            "8",
        )
        assert proc.returncode == 0, proc.stderr
        assert "reached" in proc.stdout
        assert (out / "sim.gif").read_bytes()[:4] == b"GIF8"
        runs.append((out / "sim.json").read_text())
    assert runs[0] == runs[1]
    log = json.loads(runs[0])
    assert set(apapf.sim.SIM_JSON_KEYS) <= set(log)
    assert log["status"] == "reached"
    assert log["events"] and all(e["known_to_planner"] for e in log["events"])
    assert any(r["cause"].startswith("sensor add") for r in log["replans"])
    assert all(r["latency_ms"] is None for r in log["replans"])
    assert _collisions(log) == []
    # The independent checker does see a collision when one is there.
    bad = dict(
        log,
        final_obstacles=log["final_obstacles"]
        + [{"id": 999, "type": "circle", "center": log["trajectory"][5][1:3], "radius": 0.5}],
    )
    assert _collisions(bad)


def test_simulate_api_timing_and_blocked_route(tmp_path):
    log = apapf.sim.simulate("street-drive", seed=1, record_timing=True)
    assert log["status"] == "reached"
    assert all(r["latency_ms"] >= 0 for r in log["replans"])
    # A wall across the street in a scenario file's [[events]]: the vehicle stops.
    scn = apapf.load_scenario("street-drive")
    text = scn.to_toml() + (
        '\n[[events]]\ntime = 1.0\naction = "add"\nid = 300\ntype = "rectangle"\ncenter = [60, 20]\nsize = [2, 40]\n'
    )
    path = tmp_path / "blocked.toml"
    path.write_text(text)
    proc = run_cli("sim", str(path), "--out", str(tmp_path / "out"), "--no-animation", "--max-time", "30")
    assert proc.returncode == 2, proc.stderr
    blocked = json.loads((tmp_path / "out" / "sim.json").read_text())
    assert blocked["status"] == "stopped"
    assert "no valid plan" in blocked["reason"] or "known obstacle" in blocked["reason"]
    assert _collisions(blocked) == []


def test_bad_input_is_one_line(tmp_path):
    proc = run_cli("sim", "no-such-scenario", "--out", str(tmp_path))
    assert proc.returncode == 1
    assert proc.stderr.startswith("apapf: error:") and proc.stderr.count("\n") == 1


HIDDEN_BOX = (REPO / "crates" / "apapf" / "tests" / "data" / "hidden_box.toml").read_text()


def test_hidden_obstacles_of_a_scenario_file_and_sensor_occlusion(tmp_path):
    """A box right behind a wall: the sensor sees it only once the car is past the
    wall's end (or at once, through the wall, without occlusion); either way the
    simulation from the file knows it is hidden and drives around it."""
    path = tmp_path / "hidden.toml"
    path.write_text(HIDDEN_BOX)
    assert apapf.load_scenario(path).obstacles[0]["id"] == 1 and len(apapf.load_scenario(path).obstacles) == 1
    seen = {}
    for occlusion in (True, False):
        # On the RRT prior's drive the box comes into range before the wall's end; on
        # the grid prior's drive both happen in the same cycle (3.2 s either way).
        log = apapf.sim.simulate(
            path, seed=1, sensor_occlusion=occlusion, record_timing=False, max_time=120, prior="rrt"
        )
        assert log["status"] == "reached", log["reason"]
        (box,) = log["hidden"]
        assert box["obstacle"]["id"] == 50 and box["revealed_at"] is not None
        seen[occlusion] = box["revealed_at"]
        assert log["settings"]["sensor"]["occlusion"] is occlusion
    assert seen[False] < seen[True], f"the wall hides the box until later: {seen}"
