"""The viewer's JSON API against a real ``apapf serve`` process: the state, tasks,
world updates and their versions, the stream, a burst of 1000 updates, and hostile
requests (malformed JSON, wrong types, huge numbers) that must get a 400 naming the
field and leave the server up and the world unchanged."""

from __future__ import annotations

import json
import math
import signal
import threading
import time
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor

import pytest
from serve_helpers import ServerProcess, need_serve_extra


@pytest.fixture(scope="module")
def server():
    need_serve_extra()
    with ServerProcess("trap", "--seed", "1") as s:
        yield s


def test_binds_to_loopback_and_serves_the_page(server):
    assert server.url.startswith("http://127.0.0.1:")
    with urllib.request.urlopen(server.url, timeout=10) as resp:
        page = resp.read().decode()
    assert "/static/viewer.js" in page
    for asset in ("viewer.js", "viewer.css"):
        with urllib.request.urlopen(server.url + "static/" + asset, timeout=10) as resp:
            assert resp.status == 200 and len(resp.read()) > 500
    # Nothing the page loads comes from another host.
    assert "http://" not in page and "https://" not in page


def test_state_has_the_documented_keys(server):
    doc = server.wait_plan(0)
    for key in ("scenario", "obstacles", "plan", "world_version", "progress", "priors", "history"):
        assert key in doc
    plan = doc["plan"]
    for key in ("status", "poses", "metrics", "world_version", "valid"):
        assert key in plan
    assert plan["status"] == "reached" and plan["metrics"]["valid"] is True
    assert all(len(p) == 4 for p in plan["poses"])
    assert doc["scenario"]["name"] == "trap" and len(doc["scenario"]["bounds"]) == 4
    assert {o["id"] for o in doc["obstacles"]} >= {1}
    assert doc["priors"], "the bank of prior paths is shown"


def test_update_and_task_bump_the_version_and_get_a_plan_for_it(server):
    doc = server.wait_plan(0)
    v0 = doc["world_version"]
    plan = doc["plan"]["poses"]
    x, y = plan[len(plan) // 2][:2]
    status, added = server.request(
        "POST", "/api/update", {"action": "add", "type": "circle", "center": [x, y], "radius": 1.5}
    )
    assert status == 200 and added["world_version"] == v0 + 1
    after = server.wait_plan(v0 + 1)
    assert any(o["id"] == added["id"] for o in after["obstacles"])
    poses = after["plan"]["poses"]
    assert min(math.hypot(p[0] - x, p[1] - y) for p in poses) > 1.5, "the new plan avoids the obstacle"

    status, moved = server.request("POST", "/api/update", {"action": "move", "id": added["id"], "to": [x + 1e7, y]})
    assert status == 400 and moved["field"] == "to[0]", "a place far outside the world is refused"
    status, removed = server.request("POST", "/api/update", {"action": "remove", "id": added["id"]})
    assert status == 200 and removed == {"world_version": v0 + 2, "id": added["id"]}

    start = doc["scenario"]["start"]
    status, task = server.request(
        "POST", "/api/task", {"start": start, "goal": [doc["scenario"]["goal"]["x"], doc["scenario"]["goal"]["y"]]}
    )
    assert status == 200 and task["world_version"] == v0 + 3
    fresh = server.wait_plan(v0 + 3)
    assert fresh["plan"]["world_version"] == v0 + 3 and fresh["task_version"] == v0 + 3


def test_stream_sends_frames_with_the_world_after_a_change(server):
    with urllib.request.urlopen(server.url + "api/stream", timeout=10) as resp:
        assert resp.headers["Content-Type"].startswith("text/event-stream")
        first = _next_frame(resp)
        assert "obstacles" in first and "plan" in first and "world_version" in first
        version = first["world_version"]
        threading.Timer(
            0.2,
            server.request,
            ("POST", "/api/update", {"action": "add", "type": "circle", "center": [5, 5], "radius": 0.5}),
        ).start()
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            frame = _next_frame(resp)
            if frame["world_version"] > version:
                assert any(o.get("center") == [5, 5] for o in frame["obstacles"]), (
                    "a world change carries the obstacles"
                )
                break
        else:
            raise AssertionError("no frame after the update")


def _next_frame(resp) -> dict:
    data = None
    for raw in resp:
        line = raw.decode().rstrip("\n")
        if line.startswith("data: "):
            data = json.loads(line[6:])
        elif line == "" and data is not None:
            return data
    raise AssertionError("the stream ended")


HOSTILE_UPDATES = [
    # (raw body, the field the error must name)
    (b"{", "body"),
    (b"", "body"),
    (b"\xff\xfe\x00", "body"),
    (b"[]", "body"),
    (b"null", "body"),
    (b"42", "body"),
    (b'"add"', "body"),
    (b"[" * 100_000 + b"]" * 100_000, "body"),
    (b'{"action": "add", "type": "circle", "center": [NaN, 1], "radius": 1}', "body"),
    (b'{"action": "add", "type": "circle", "center": [1e999, 1], "radius": 1}', "center[0]"),
    (b'{"action": "add", "type": "circle", "center": [1, 1], "radius": -Infinity}', "body"),
    (b"{" + b'"a": 1,' * 200_000 + b'"b": 2}', "body"),
]
HOSTILE_EVENTS = [
    ({}, "action"),
    ({"action": 5}, "action"),
    ({"action": "teleport", "id": 1}, "action"),
    ({"action": "remove"}, "id"),
    ({"action": "remove", "id": True}, "id"),
    ({"action": "remove", "id": "1"}, "id"),
    ({"action": "remove", "id": -1}, "id"),
    ({"action": "remove", "id": 2**64}, "id"),
    ({"action": "remove", "id": 10**400}, "id"),
    ({"action": "remove", "id": 987654}, "id"),
    ({"action": "move", "id": 1, "to": "north"}, "to"),
    ({"action": "move", "id": 1, "to": [1e308, 0]}, "to[0]"),
    ({"action": "add", "id": 1, "type": "circle", "center": [5, 5], "radius": 1}, "id"),
    ({"action": "add", "type": "circle", "center": [5, 5], "radius": "big"}, "radius"),
    ({"action": "add", "type": "circle", "center": [5, 5], "radius": 1e308}, "radius"),
    ({"action": "add", "type": "circle", "center": [5, 5, 5], "radius": 1}, "center"),
    ({"action": "add", "type": "hexagon", "center": [5, 5]}, "type"),
    ({"action": "add", "type": "polygon", "points": [[0, 0], [1, 1]]}, "points"),
    ({"action": "add", "type": "polygon", "points": [[0, 0]] * 120_000}, "points"),
    ({"action": "add", "type": "circle", "center": [5, 5], "radius": 1, "colour": "red"}, "colour"),
]
HOSTILE_TASKS = [
    ({}, "body"),
    ([1, 2, 3], "body"),
    ({"start": "here"}, "start"),
    ({"start": [1, 2]}, "start"),
    ({"start": [1, "2", 0]}, "start[1]"),
    ({"goal": [1e308, 1e308]}, "goal"),
    ({"goal": [-5, 3]}, "goal"),
    ({"goal": [5, 5], "speed": 3}, "speed"),
    ({"start": [5, 5, 1e300]}, "start[2]"),
]


def test_hostile_requests_get_400_naming_the_field_and_change_nothing(server):
    before = server.state()
    for body, field in HOSTILE_UPDATES:
        status, doc = server.request("POST", "/api/update", raw=body)
        assert status == 400 and isinstance(doc, dict), (body[:60], status, doc)
        assert doc["field"] == field, (body[:60], doc)
    for event, field in HOSTILE_EVENTS:
        status, doc = server.request("POST", "/api/update", event)
        assert status == 400, (event, status, doc)
        assert doc["field"] == field and doc["error"], (str(event)[:80], doc)
    for body, field in HOSTILE_TASKS:
        status, doc = server.request("POST", "/api/task", body)
        assert status == 400, (body, status, doc)
        assert doc["field"] == field, (body, doc)
    for query in ("n=abc", "n=100000", "n=1", "n=-3", "n=" + "9" * 50):
        status, doc = server.request("GET", f"/api/field?{query}")
        assert status == 400 and doc["field"] == "n", (query, doc)
    status, doc = server.request("GET", "/api/update")
    assert status == 405
    status, doc = server.request("GET", "/api/nothing-here")
    assert status == 404 and "error" in doc
    # An oversized body: the server answers 400 and may close the connection before the
    # client has written all of it, which the client then sees as a broken pipe.
    try:
        status, doc = server.request("POST", "/api/update", raw=b"x" * (2 << 20))
        assert status == 400 and doc["field"] == "body"
    except urllib.error.URLError as e:
        assert isinstance(e.reason, (BrokenPipeError, ConnectionResetError)), e

    assert server.alive()
    after = server.state()
    assert after["world_version"] == before["world_version"], "a refused change changed the world"
    assert after["obstacles"] == before["obstacles"]
    status, field = server.request("GET", "/api/field?n=20")
    assert status == 200 and len(field["force"]) == 20


def test_a_burst_of_1000_updates_loses_none(server):
    v0 = server.state()["world_version"]

    def add(i: int) -> tuple[int, dict]:
        return server.request(
            "POST",
            "/api/update",
            {"action": "add", "type": "circle", "center": [2 + (i % 40) * 0.5, 2 + (i // 40) * 0.5], "radius": 0.1},
        )

    with ThreadPoolExecutor(8) as pool:
        adds = list(pool.map(add, range(600)))
    assert all(status == 200 for status, _ in adds), [d for s, d in adds if s != 200][:3]
    ids = [doc["id"] for _, doc in adds]
    assert len(set(ids)) == 600

    def change(i: int) -> tuple[int, dict]:
        if i < 250:
            return server.request("POST", "/api/update", {"action": "move", "id": ids[i], "to": [30.0, 30.0]})
        return server.request("POST", "/api/update", {"action": "remove", "id": ids[i]})

    with ThreadPoolExecutor(8) as pool:
        changes = list(pool.map(change, range(400)))
    assert all(status == 200 for status, _ in changes), [d for s, d in changes if s != 200][:3]
    versions = sorted(doc["world_version"] for _, doc in adds + changes)
    assert versions == list(range(v0 + 1, v0 + 1001)), "every update got its own version"

    state = server.state()
    assert state["world_version"] == v0 + 1000
    by_id = {o["id"]: o for o in state["obstacles"]}
    assert all(by_id[i]["center"] == [30.0, 30.0] for i in ids[:250])
    assert all(i not in by_id for i in ids[250:400])
    assert all(i in by_id for i in ids[400:])
    assert server.alive()


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # mcap_ros2.reader still decodes
def test_stops_on_sigterm_and_writes_the_recording(tmp_path):
    need_serve_extra()
    pytest.importorskip("mcap_ros2", reason="the mcap extra is not installed")
    from mcap_ros2.reader import read_ros2_messages

    record = tmp_path / "session.mcap"
    with ServerProcess("trap", "--record", str(record)) as s:
        s.wait_plan(0)
        status, added = s.request(
            "POST", "/api/update", {"action": "add", "type": "circle", "center": [5, 5], "radius": 1}
        )
        assert status == 200
        s.wait_plan(1)
        assert not record.exists(), "the recording is put in place at the end, whole"
        started = time.monotonic()
        code = s.stop(signal.SIGTERM)
        took = time.monotonic() - started
    assert code == 143, "".join(s.lines)
    assert took < 5
    topics: dict[str, list] = {}
    for m in read_ros2_messages(str(record)):
        topics.setdefault(m.channel.topic, []).append(m)
    assert {"/map", "/obstacles", "/plan", "/prior_paths", "/vehicle", "/tf"} <= set(topics)
    last = topics["/obstacles"][-1].ros_msg
    assert added["id"] in {mk.id for mk in last.markers if mk.action == 0}
    assert [p.name for p in tmp_path.iterdir()] == ["session.mcap"], "no temporary file left"


def test_planners_without_world_updates_are_rebuilt_on_the_changed_world():
    import apapf
    from apapf.serve import Session

    session = Session(apapf.load_scenario("trap"), planner="naive-apf")
    session.start()
    try:
        added = session.update({"action": "add", "type": "circle", "center": [5, 5], "radius": 1})
        assert added["world_version"] == 1
        deadline = time.monotonic() + 10
        while (session.state()["plan"] or {}).get("world_version") != 1:
            assert time.monotonic() < deadline, "no plan of the rebuilt planner"
            time.sleep(0.02)
        goal = session.state()["scenario"]["goal"]
        assert session.task({"goal": [goal["x"], goal["y"]]}) == {"world_version": 2}
        state = session.state()
        assert any(o["id"] == added["id"] for o in state["obstacles"]), "a new task keeps the changed world"
        assert state["scenario"]["planner"] == "naive-apf"
    finally:
        session.close()


def test_bad_input_is_one_line_and_exit_1(server):
    from conftest import run_cli

    port = server.url.rsplit(":", 1)[1].strip("/")
    for args, named in (
        (["serve", "no-such-scenario"], "scenario"),
        (["serve", "trap", "--port", "70000"], "--port"),
        (["serve", "trap", "--port", port], "--port"),
    ):
        r = run_cli(*args, timeout=60)
        assert r.returncode == 1, (args, r.stdout, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and named in lines[0] and "Traceback" not in r.stderr, (args, r.stderr)
    assert server.alive()


def test_regression_an_oversized_body_gets_its_400_not_a_broken_pipe(server):
    # The server answered before reading the body and closed the connection while the
    # client was still sending: the client saw EPIPE instead of the error.
    for size in (2 << 20, 6 << 20):
        status, doc = server.request("POST", "/api/update", raw=b" " * size)
        assert status == 400 and doc["field"] == "body", (size, status, doc)
