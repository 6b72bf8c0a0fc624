"""apapf.AnytimePlanner: solving in the background without the GIL, reading the best
plan from several Python threads, stopping early, resuming, bad arguments; and
``apapf field --prior`` (the directive field of a prior path, Fig. 8e)."""

from __future__ import annotations

import json
import math
import threading
import time

import numpy as np
import pytest
from conftest import collisions, is_png, run_cli

import apapf


def _count_for(seconds: float) -> int:
    """Pure-Python work: how many loop turns fit in ``seconds``."""
    n, end = 0, time.perf_counter() + seconds
    while time.perf_counter() < end:
        n += 1
    return n


def _check_valid(scn: apapf.Scenario, result: apapf.PlanResult) -> None:
    assert result.reached, result.status
    assert result.poses.dtype == np.float64 and result.poses.shape[1] == 4 and len(result.poses) > 1
    assert collisions(scn, result.poses) == [], "plan collides (independent shapely check)"
    assert result.metrics["drivable"] is True
    assert math.isfinite(result.metrics["cost"])


@pytest.fixture(scope="module")
def city():
    return apapf.load_scenario("paper-city:seed=1")


def test_runs_without_the_gil_while_two_threads_read_the_best_plan(city):
    baseline = _count_for(0.3)
    other_costs: list[float] = []
    planner = apapf.AnytimePlanner(city, planner="apa-apf", seed=3)
    assert planner.best() is None, "no plan before the start"

    def poll() -> None:
        while planner.running:
            r = planner.best()
            if r is not None:
                other_costs.append(r.metrics["cost"])

    planner.start(time=3.0)
    reader = threading.Thread(target=poll)
    reader.start()
    main_costs: list[float] = []
    turns, reads, started = 0, 0, time.monotonic()
    while planner.running and time.monotonic() - started < 30:
        turns += _count_for(0.05)
        r = planner.best()
        reads += 1
        if r is not None:
            main_costs.append(r.metrics["cost"])
            assert r.reached and r.planner == "apa-apf" and r.seed == 3
    reader.join(timeout=30)
    final = planner.join()
    ran_for = time.monotonic() - started
    assert 2.0 < ran_for < 15.0, f"a 3 s budget took {ran_for:.1f} s"
    # The main thread kept computing while the planner solved: the GIL was free.
    assert turns > 0.25 * baseline * (ran_for / 0.3), f"{turns} loop turns in {ran_for:.1f} s vs {baseline} in 0.3 s"
    for costs in (main_costs, other_costs):
        assert costs, "readers saw a plan while it ran"
        assert all(b <= a + 1e-12 for a, b in zip(costs, costs[1:])), "the best cost went up"
    assert len(other_costs) > 100, "the second thread read many times"
    assert final is not None and final.metrics["cost"] <= min(main_costs + other_costs) + 1e-12
    assert final.timing["solve_s"] >= 2.0
    _check_valid(city, final)
    assert planner.progress()["generations"] >= 1


def test_stop_ends_a_long_run_early(city):
    planner = apapf.AnytimePlanner(city, seed=5)
    planner.start(time=600.0)
    deadline = time.monotonic() + 30
    while planner.best() is None:
        assert time.monotonic() < deadline, "no first plan within 30 s"
        time.sleep(0.01)
    asked = time.monotonic()
    planner.stop()
    assert time.monotonic() - asked < 0.1, "stop() returns at once"
    assert planner.wait(timeout=10.0), "the run ends after stop()"
    assert time.monotonic() - asked < 5.0
    assert not planner.running
    result = planner.join()
    assert result is not None and result.timing["solve_s"] < 60
    _check_valid(city, result)


def test_context_manager_stops_and_a_second_start_resumes(trap):
    with apapf.AnytimePlanner(trap, planner="apa-apf", seed=1) as planner:
        planner.start()  # no time limit: only stop() ends it
        assert planner.running
        with pytest.raises(RuntimeError, match="already running"):
            planner.start(time=1.0)
        assert planner.wait(timeout=0.2) is False
    assert not planner.running, "leaving the block stopped it"
    first = planner.progress()["generations"]
    planner.start(time=0.5)
    result = planner.join()
    assert planner.progress()["generations"] >= first, "the search continued, it did not restart"
    assert result is not None
    _check_valid(trap, result)


def test_any_planner_runs_in_the_background(trap):
    planner = apapf.AnytimePlanner(trap, planner="naive-apf")
    planner.start(time=60.0)
    assert planner.wait(timeout=10.0), "naive APF finishes after its one rollout"
    result = planner.join()
    assert result is not None and result.status == "local_minimum" and result.status_location is not None
    assert planner.status == "local_minimum"


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"planner": "no-such-planner"}, "planner"),
        ({"planner": 3}, "planner"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"threads": 0}, "threads"),
    ],
)
def test_bad_constructor_arguments_name_the_argument(trap, kwargs, name):
    with pytest.raises(ValueError, match=name):
        apapf.AnytimePlanner(trap, **kwargs)


def test_bad_scenario_is_a_value_error():
    with pytest.raises(ValueError, match="no-such-scenario"):
        apapf.AnytimePlanner("no-such-scenario")


@pytest.mark.parametrize("time_s", [0, -1.0, math.nan, math.inf, "soon", True])
def test_bad_time_names_time(trap, time_s):
    planner = apapf.AnytimePlanner(trap, planner="naive-apf")
    with pytest.raises(ValueError, match="time"):
        planner.start(time=time_s)
    assert not planner.running


@pytest.mark.parametrize("timeout", [-0.5, math.nan, "long"])
def test_bad_timeout_names_timeout(trap, timeout):
    planner = apapf.AnytimePlanner(trap, planner="naive-apf")
    with pytest.raises(ValueError, match="timeout"):
        planner.wait(timeout=timeout)


def test_the_binding_itself_rejects_bad_values(trap):
    core = apapf._core
    with pytest.raises(ValueError, match="threads"):
        core.AnytimePlanner(trap._inner, "apa-apf", 0, 0)
    p = core.AnytimePlanner(trap._inner, "naive-apf", 0, 1)
    with pytest.raises(ValueError, match="time"):
        p.start(-2.0)
    with pytest.raises(ValueError, match="timeout"):
        p.wait(math.inf)
    assert p.wait(0.0) is True, "never started: nothing to wait for"


# --- apapf field --prior (paper Fig. 8e) ---


def test_field_with_an_rrt_prior_draws_the_directive_field(tmp_path):
    proc = run_cli("field", "trap", "--grid", "12", "--prior", "rrt", "--seed", "2", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert is_png(tmp_path / "field.png") and is_png(tmp_path / "directive.png")
    assert "directive.png" in proc.stdout


@pytest.mark.parametrize("suffix", [".csv", ".json"])
def test_field_with_a_prior_file(tmp_path, trap, suffix):
    x0, y0, _ = trap.start
    g = trap.goal
    points = [[x0, y0], [30.0, 50.0], [70.0, 50.0], [g["x"], g["y"]]]
    prior = tmp_path / f"prior{suffix}"
    if suffix == ".csv":
        prior.write_text("x,y\n" + "".join(f"{x},{y}\n" for x, y in points))
    else:
        prior.write_text(json.dumps(points))
    out = tmp_path / "out"
    proc = run_cli("field", "trap", "--grid", "10", "--prior", str(prior), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["directive.png", "field.png"]
    assert is_png(out / "directive.png")


@pytest.mark.parametrize(
    "content, message",
    [
        ("x,y\n1,2\n", "at least 2"),
        ("x,y\n1,2\n3,nan\n", "finite"),
        ("x,y\n1,2\n3\n", "line 3"),
        ("[[1, 2], [3]]", "point 1"),
    ],
)
def test_field_with_a_bad_prior_file_is_one_clear_error(tmp_path, content, message):
    prior = tmp_path / ("bad.json" if content.startswith("[") else "bad.csv")
    prior.write_text(content)
    proc = run_cli("field", "trap", "--grid", "8", "--prior", str(prior), "--out", str(tmp_path / "out"))
    assert proc.returncode == 1
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "--prior" in proc.stderr and message in proc.stderr, proc.stderr
    assert not (tmp_path / "out" / "directive.png").exists()


def test_field_with_a_missing_prior_file(tmp_path):
    proc = run_cli("field", "trap", "--grid", "8", "--prior", str(tmp_path / "nope.csv"), "--out", str(tmp_path))
    assert proc.returncode == 1 and "nope.csv" in proc.stderr


def _posts(scn: apapf.Scenario, n: int) -> list[list[float]]:
    """Centres of the first ``n`` large buildings: posts there block no street."""
    out = [o["center"] for o in scn.obstacles if o["type"] == "rectangle" and min(o["size"]) > 4.0]
    return [list(map(float, c)) for c in out[:n]]


def test_an_obstacle_sent_to_a_running_planner_is_avoided(city):
    with apapf.AnytimePlanner(city, planner="apa-apf", seed=2) as planner:
        planner.start(time=20.0)
        deadline = time.perf_counter() + 15.0
        while planner.best() is None:
            assert time.perf_counter() < deadline, "no first plan"
            time.sleep(0.01)
        poses = planner.best().poses
        x, y = (float(v) for v in poses[len(poses) // 2, :2])
        planner.update({"action": "add", "id": 900001, "type": "circle", "center": [x, y], "radius": 1.0})
        assert any(o["id"] == 900001 for o in planner.obstacles)
        while planner.progress().get("world updates", 0) < 1:
            assert time.perf_counter() < deadline, "update never applied"
            time.sleep(0.01)
        planner.stop()
        result = planner.join()
    assert result is not None and result.reached
    # Scored in the world with the new obstacle, and checked independently in it.
    assert result.metrics["collision_free"] is True
    moved = apapf.Scenario.from_dict({**city.to_dict(), "obstacles": planner.obstacles})
    assert collisions(moved, result.poses) == []
    assert result.metrics["min_clearance"] > 0


def test_updates_stops_and_reads_from_several_python_threads(city):
    """Two updater threads, two reader threads and a stopper on one running planner:
    every update is applied once, the world ends as the updaters left it, nothing hangs."""
    posts = _posts(city, 8)
    planner = apapf.AnytimePlanner(city, planner="apa-apf", seed=4, threads=2)
    planner.start(time=30.0)
    expected: dict[int, set[int]] = {}
    errors: list[BaseException] = []
    done = threading.Event()

    def updater(t: int) -> None:
        try:
            present: set[int] = set()
            for i in range(150):
                oid = 800000 + 1000 * t + i % 20
                if oid in present:
                    planner.update({"action": "remove", "id": oid})
                    present.remove(oid)
                else:
                    c = posts[(i + t) % len(posts)]
                    planner.update({"action": "add", "id": oid, "type": "circle", "center": c, "radius": 0.4})
                    present.add(oid)
            expected[t] = present
        except BaseException as e:  # noqa: BLE001 - reported by the main thread
            errors.append(e)

    def reader() -> None:
        try:
            while not done.is_set():
                best = planner.best()
                if best is not None:
                    assert best.reached
                planner.progress()
                _ = planner.obstacles, planner.running
        except BaseException as e:  # noqa: BLE001
            errors.append(e)

    threads = [threading.Thread(target=updater, args=(t,)) for t in range(2)]
    threads += [threading.Thread(target=reader) for _ in range(2)]
    stopper = threading.Timer(0.5, planner.stop)
    for th in threads:
        th.start()
    stopper.start()
    for th in threads[:2]:
        th.join(timeout=60)
    stopper.join(timeout=60)
    assert planner.wait(timeout=60), "the run did not end after stop(): deadlock?"
    done.set()
    for th in threads[2:]:
        th.join(timeout=60)
    assert not any(th.is_alive() for th in threads)
    assert errors == []
    # Updates that arrived after the stop are applied by the next start.
    planner.start(time=0.3)
    planner.join()
    assert planner.progress()["world updates"] == 300
    ours = {o["id"] for o in planner.obstacles if o["id"] >= 800000}
    assert ours == expected[0] | expected[1]


def test_bad_updates_are_clear_errors_and_change_nothing(city, trap):
    planner = apapf.AnytimePlanner(city, planner="apa-apf", seed=0)
    before = planner.obstacles
    cases = [
        ({"action": "remove", "id": 123456789}, "update.id: no obstacle with id 123456789"),
        (
            {"action": "add", "id": before[0]["id"], "type": "circle", "center": [1, 1], "radius": 1},
            f"update.id: obstacle id {before[0]['id']} already exists",
        ),
        (
            {"action": "add", "id": 5, "type": "circle", "center": [1, float("nan")], "radius": 1},
            "update: every number must be finite",
        ),
        ({"action": "add", "id": 5, "type": "circle", "center": [1, 1], "radius": -1}, "update: radius"),
        ({"action": "teleport", "id": 5}, "update: action"),
        (
            {"time": 2.0, "action": "remove", "id": before[0]["id"]},
            "update: time: a live update applies when it is sent",
        ),
        ([1, 2], "update: must be a dict"),
    ]
    for event, message in cases:
        with pytest.raises(apapf.InvalidInputError) as e:
            planner.update(event)
        assert str(e.value).startswith(message), (event, str(e.value))
    assert planner.obstacles == before
    with pytest.raises(apapf.InvalidInputError, match="update: the rrt planner does not react to world updates"):
        apapf.AnytimePlanner(trap, planner="rrt").update({"action": "remove", "id": 0})
