"""Real maps from APAPF_DATA (default ../shared/data from the repository root): every
map loads through the Python API, and APA-APF solves a fixed sample of MovingAI
street tasks with plans that shapely finds collision-free.

Sample (fixed, file order): on Boston_0_256 and Paris_1_256 at 2 m/cell (the
documented default), for each of 10 evenly spaced buckets, the first task whose
scenario builds (the paper car fits at the start at some heading). A second sample
also requires start and goal cell centres at least half the car's width + 1 m from
every wall: APA-APF's prior-path RRT checks a disc of that radius at both ends and
reports ``no_prior_path`` when it does not fit (see docs/benchmarks.md, Real maps).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from conftest import REPO, collisions, obstacle_geometry

DATA = Path(os.environ.get("APAPF_DATA", REPO.parent / "shared" / "data"))
pytestmark = pytest.mark.skipif(not DATA.is_dir(), reason=f"real-data folder {DATA} not found (set APAPF_DATA)")

STREET_MAPS = ("Boston_0_256", "Paris_1_256")
RESOLUTION = 2.0
BUCKETS_IN_SAMPLE = 10
#: APA-APF's prior-path RRT disc: the paper car's half-width (1.25 m) + its 1 m margin.
RRT_DISC_RADIUS = 1.25 + 1.0
PLAN_TIME = 1.0


def _files(folder: str, suffix: str) -> list[Path]:
    return sorted((DATA / folder).glob(f"*{suffix}")) if DATA.is_dir() else []


@pytest.mark.parametrize("path", _files("movingai", ".map") + _files("rosmaps", ".yaml"), ids=lambda p: p.name)
def test_every_map_loads(path):
    from apapf import maps

    m = maps.load_map(path)
    counts = m.cell_counts()
    assert counts["free"] > 0 and m.obstacle_count > 0
    assert counts["free"] + counts["occupied"] + counts["unknown"] == m.width * m.height
    x0, y0, x1, y1 = m.bounds
    assert x1 - x0 == pytest.approx(m.width * m.resolution, rel=1e-9)
    assert y1 - y0 == pytest.approx(m.height * m.resolution, rel=1e-9)
    if m.kind == "ros":
        assert maps.load_map(path, unknown="free").obstacle_count >= 1


@pytest.mark.parametrize("path", _files("movingai", ".scen"), ids=lambda p: p.name)
def test_every_scen_loads_and_builds_a_scenario(path):
    import apapf
    from apapf import maps

    tasks = maps.load_scen(path)
    grid = maps.load_map(path.with_suffix(""), resolution=RESOLUTION)
    assert tasks and all((t["width"], t["height"]) == (grid.width, grid.height) for t in tasks)
    # The longest task of the file: start and goal at cell centres, bottom-left origin.
    t = max(tasks, key=lambda t: t["optimal_length"])
    try:
        scn = grid.task_scenario(t, vehicle="small-robot")
    except apapf.InvalidInputError as e:  # pragma: no cover - would be a regression
        pytest.fail(f"{path.name} task {t['index']}: {e}")
    sx, sy = t["start"]
    assert scn.start[:2] == ((sx + 0.5) * RESOLUTION, (grid.height - sy - 0.5) * RESOLUTION)


def test_a_ros_map_plans_with_the_small_robot():
    import apapf

    yaml = DATA / "rosmaps" / "turtlebot3_world.yaml"
    scn = apapf.load_scenario(yaml, start=(-2.5, 0.0, 0.0), goal=(2.0, 0.5))
    assert scn.vehicle["name"] == "small-robot"
    result = apapf.plan(scn, planner="apa-apf", time=1.0)
    assert result.reached, result.status
    assert collisions(scn, result.poses) == []


def _walls(scn):
    from shapely.geometry import box
    from shapely.ops import unary_union

    x0, y0, x1, y1 = scn.bounds
    outside = box(x0 - 10, y0 - 10, x1 + 10, y1 + 10).difference(box(x0, y0, x1, y1))
    return unary_union([obstacle_geometry(o) for o in scn.obstacles] + [outside])


def _endpoint_clearance(walls, scn) -> float:
    from shapely.geometry import Point

    return min(walls.distance(Point(scn.start[:2])), walls.distance(Point(scn.goal["x"], scn.goal["y"])))


def _street_samples(name: str):
    """(buildable sample, clear sample, excluded counts) for one street map."""
    import apapf
    from apapf import maps

    grid = maps.load_map(DATA / "movingai" / f"{name}.map", resolution=RESOLUTION)
    tasks = maps.load_scen(DATA / "movingai" / f"{name}.map.scen")
    top = max(t["bucket"] for t in tasks)
    buckets = sorted({round(i * top / (BUCKETS_IN_SAMPLE - 1)) for i in range(BUCKETS_IN_SAMPLE)})
    walls = None
    buildable, clear, excluded = [], [], {"no_fit": 0, "tight": 0}
    for b in buckets:
        got_buildable = got_clear = False
        for t in (t for t in tasks if t["bucket"] == b):
            try:
                scn = grid.task_scenario(t)
            except apapf.InvalidInputError:
                excluded["no_fit"] += 1
                continue
            walls = walls if walls is not None else _walls(scn)
            if not got_buildable:
                buildable.append(t)
                got_buildable = True
            if _endpoint_clearance(walls, scn) >= RRT_DISC_RADIUS:
                clear.append(t)
                got_clear = True
            elif not got_clear:
                excluded["tight"] += 1
            if got_buildable and got_clear:
                break
    return grid, buildable, clear, excluded


@pytest.fixture(scope="module")
def street_runs():
    """Plans every task of both samples once (2 worker processes); per map:
    the grid, both samples, exclusion counts and the rows by task index."""
    from apapf import batch

    runs = {}
    for name in STREET_MAPS:
        grid, buildable, clear, excluded = _street_samples(name)
        union = {t["index"]: t for t in buildable + clear}
        rows = batch.run_batch(
            grid.path,
            list(union.values()),
            planner="apa-apf",
            time=PLAN_TIME,
            resolution=RESOLUTION,
            jobs=2,
            keep_poses=True,
        )
        runs[name] = {
            "grid": grid,
            "buildable": buildable,
            "clear": clear,
            "excluded": excluded,
            "rows": {r["task"]: r for r in rows},
        }
    return runs


def _rate(run, sample: str) -> tuple[int, int]:
    rows = [run["rows"][t["index"]] for t in run[sample]]
    return sum(r["valid"] for r in rows), len(rows)


def test_apa_apf_solves_the_clear_street_sample(street_runs):
    valid = total = 0
    for name, run in street_runs.items():
        v, n = _rate(run, "clear")
        print(f"{name}: {v}/{n} valid; excluded while sampling: {run['excluded']}")
        assert n == BUCKETS_IN_SAMPLE, f"{name}: sample has {n} tasks"
        valid, total = valid + v, total + n
    assert valid >= 0.9 * total, f"APA-APF solved {valid}/{total} of the clear street sample"


def test_reached_street_plans_are_collision_free_by_shapely(street_runs):
    checked = 0
    for name, run in street_runs.items():
        tasks = {t["index"]: t for t in run["buildable"] + run["clear"]}
        for index, row in run["rows"].items():
            if row["status"] == "reached":
                scn = run["grid"].task_scenario(tasks[index])
                assert len(row["poses"]) >= 1
                assert collisions(scn, row["poses"]) == [], f"{name} task {index}"
                checked += 1
    assert checked >= 15


def test_failures_on_the_buildable_sample_are_tight_endpoints(street_runs):
    """Every failure of the buildable sample is a no_prior_path with a start or goal
    closer to a wall than the RRT disc, except at most one long task per map (RRT found
    no path in the budget). Since the prior-path margin shrinks to what fits at the
    ends, such failures are rare; this pins that the rest are explained."""
    for name, run in street_runs.items():
        walls = None
        unexplained = []
        for t in run["buildable"]:
            row = run["rows"][t["index"]]
            if row["valid"]:
                continue
            scn = run["grid"].task_scenario(t)
            walls = walls if walls is not None else _walls(scn)
            if not (row["status"] == "no_prior_path" and _endpoint_clearance(walls, scn) < RRT_DISC_RADIUS):
                unexplained.append((t["index"], t["bucket"], row["status"]))
        assert len(unexplained) <= 1, f"{name}: failures not explained by endpoint clearance: {unexplained}"


def test_apa_apf_solves_90_percent_of_the_buildable_street_sample(street_runs):
    valid = total = 0
    for run in street_runs.values():
        v, n = _rate(run, "buildable")
        valid, total = valid + v, total + n
    print(f"buildable street sample: {valid}/{total} valid")
    assert valid >= 0.9 * total, f"APA-APF solved {valid}/{total} of the buildable street sample"
