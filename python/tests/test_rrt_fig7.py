"""RRT trees in plans and pictures, the elliptic-limit iterations binding, and
`apapf experiment fig7` (paper Fig. 6, 7)."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from conftest import is_png, run_cli

import apapf
from apapf import _core


def test_fig7_writes_exact_csvs_and_pngs(tmp_path):
    runs, iterations = 3, 3
    proc = run_cli(
        "experiment",
        "fig7",
        "--runs",
        str(runs),
        "--iterations",
        str(iterations),
        "--out",
        str(tmp_path),
        "--scenario",
        "trap",
        "--seed",
        "4",
    )
    assert proc.returncode == 0, proc.stderr
    for name in ("fig7.csv", "fig7_restarts.csv"):
        text = (tmp_path / name).read_text()
        assert text.splitlines()[0] == "run,iteration,nodes,path_length"
        rows = list(csv.DictReader(text.splitlines()))
        assert len(rows) == runs * iterations
        assert sorted((int(r["run"]), int(r["iteration"])) for r in rows) == [
            (r, k) for r in range(1, runs + 1) for k in range(1, iterations + 1)
        ]
        assert all(int(r["nodes"]) > 0 for r in rows)
        # trap is solvable: every iteration has a path, at least the start-goal distance long
        s = apapf.load_scenario("trap")
        distance = math.hypot(s.goal["x"] - s.start[0], s.goal["y"] - s.start[1])
        assert all(float(r["path_length"]) >= distance - 1e-6 for r in rows)
    assert is_png(tmp_path / "fig7.png") and is_png(tmp_path / "fig6.png")
    assert "iteration 2 / iteration 1" in (tmp_path / "fig7_summary.md").read_text().lower()


def test_fig7_is_reproducible_for_one_seed(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        proc = run_cli(
            "experiment",
            "fig7",
            "--runs",
            "2",
            "--iterations",
            "2",
            "--out",
            str(out),
            "--scenario",
            "open",
            "--seed",
            "9",
        )
        assert proc.returncode == 0, proc.stderr
    assert (a / "fig7.csv").read_text() == (b / "fig7.csv").read_text()


def test_random_tasks_are_seeded_valid_and_far_enough_apart():
    from apapf.experiments import fig7

    city = apapf.load_scenario("paper-city")
    a = fig7.random_tasks(city, 5, seed=3)
    b = fig7.random_tasks(city, 5, seed=3)
    assert [(t.start, t.goal) for t in a] == [(t.start, t.goal) for t in b]
    assert [t.start for t in fig7.random_tasks(city, 5, seed=4)] != [t.start for t in a]
    for t in a:
        assert math.hypot(t.goal["x"] - t.start[0], t.goal["y"] - t.start[1]) >= fig7.RANDOM_TASK_MIN_DISTANCE
        assert apapf.evaluate(t, np.array([t.start]))["collision_free"], "the vehicle fits at the start"
        g = t.goal
        assert any(apapf.evaluate(t, np.array([[g["x"], g["y"], th]]))["collision_free"] for th in (0.0, math.pi / 2))
    with pytest.raises(ValueError, match="--random-tasks: found only 0 of 1 tasks"):
        fig7.random_tasks(apapf.load_scenario("open"), 1, seed=0, min_distance=1e6)


def test_fig7_random_tasks_write_a_row_per_task(tmp_path):
    proc = run_cli(
        "experiment",
        "fig7",
        "--runs",
        "2",
        "--iterations",
        "2",
        "--random-tasks",
        "2",
        "--out",
        str(tmp_path),
        "--scenario",
        "paper-city",
        "--seed",
        "1",
    )
    assert proc.returncode == 0, proc.stderr
    from apapf.experiments.fig7 import TASK_COLUMNS

    rows = list(csv.DictReader((tmp_path / "fig7_tasks.csv").read_text().splitlines()))
    assert [int(r["task"]) for r in rows] == [0, 1] and list(rows[0]) == list(TASK_COLUMNS)
    for r in rows:
        if r["ratio_2_1"]:
            assert math.isclose(
                float(r["ratio_2_1"]), float(r["mean_nodes_2"]) / float(r["mean_nodes_1"]), rel_tol=1e-4
            )
            assert float(r["route_ratio"]) >= 1.0 - 1e-6, "no path is shorter than the straight line"
    assert "Random tasks (2" in (tmp_path / "fig7_summary.md").read_text()


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--runs", "0"], "--runs"),
        (["--iterations", "x"], "--iterations"),
        (["--scenario", "no-such-scenario"], "no-such-scenario"),
    ],
)
def test_fig7_bad_input_exits_1_with_one_line(tmp_path, args, needle):
    proc = run_cli("experiment", "fig7", "--out", str(tmp_path), *args)
    assert proc.returncode == 1, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("apapf: error: ") and needle in lines[0], proc.stderr
    assert not (tmp_path / "fig7.csv").exists()


def test_elliptic_iterations_best_length_and_region_follow_the_paths(trap):
    its = _core.elliptic_rrt_iterations(trap._inner, 6, seed=3, elliptic_limit=True, limit_length="raw")
    assert [it["index"] for it in its] == list(range(6))
    assert its[0]["major_axis"] is None  # C_0: the whole bounds
    best = math.inf
    smallest_raw = math.inf
    sx, sy, _ = trap.start
    gx, gy = trap.goal["x"], trap.goal["y"]
    for k, it in enumerate(its):
        assert it["nodes"] > 0 and it["path"] is not None
        # The best length so far is the shortest simplified path so far: it never increases.
        best = min(best, it["path_length"])
        assert it["best_length"] == pytest.approx(best, abs=1e-9)
        assert it["path_length"] <= it["raw_length"] + 1e-9
        if k > 0:
            # C_k is the ellipse of the shortest raw path so far (confocal ellipses nest) ...
            assert it["major_axis"] == pytest.approx(max(smallest_raw, math.hypot(gx - sx, gy - sy)))
            # ... and every node of this iteration's tree lies inside it.
            pts = it["tree"].reshape(-1, 2)
            focal = np.hypot(pts[:, 0] - sx, pts[:, 1] - sy) + np.hypot(pts[:, 0] - gx, pts[:, 1] - gy)
            assert np.all(focal <= it["major_axis"] * (1 + 1e-9) + 1e-9)
        smallest_raw = min(smallest_raw, it["raw_length"])
        assert it["tree"].shape == (it["nodes"] - 1, 2, 2) and it["tree"].dtype == np.float64
    bests = [it["best_length"] for it in its]
    assert all(b <= a for a, b in zip(bests, bests[1:]))


def test_plain_restarts_never_restrict_and_trees_can_be_left_out(trap):
    its = _core.elliptic_rrt_iterations(trap._inner, 3, seed=1, elliptic_limit=False, with_trees=False)
    assert all(it["major_axis"] is None and it["tree"] is None for it in its)


def test_elliptic_iterations_reject_bad_arguments(trap):
    with pytest.raises(apapf.InvalidInputError, match="limit_length"):
        _core.elliptic_rrt_iterations(trap._inner, 2, limit_length="longest")
    with pytest.raises(apapf.InvalidInputError, match="iterations"):
        _core.elliptic_rrt_iterations(trap._inner, 0)
    with pytest.raises(apapf.InvalidInputError, match="margin"):
        _core.elliptic_rrt_iterations(trap._inner, 1, margin=float("nan"))


# The statuses of a found geometric path: valid for the car, or the check it fails.
GEOMETRIC_PATH_STATUSES = {"reached", "collision", "not_drivable"}


@pytest.mark.parametrize("planner", ["rrt", "rrt-star", "informed-rrt-star"])
def test_rrt_family_plans_carry_their_tree(trap, planner):
    result = apapf.plan(trap, planner=planner, seed=2, time=0.3)
    assert len(result.poses) >= 2 and result.status in GEOMETRIC_PATH_STATUSES, result.status
    tree = result.tree
    assert tree is not None and tree.ndim == 3 and tree.shape[1:] == (2, 2) and len(tree) > 0
    assert np.all(np.isfinite(tree))
    x0, y0, x1, y1 = trap.bounds
    pts = tree.reshape(-1, 2)
    assert np.all((pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1))


def test_planners_without_a_tree_give_none(trap):
    assert apapf.plan(trap, planner="naive-apf", time=0.2).tree is None


def test_regression_an_rrt_path_the_car_cannot_drive_is_not_reached_and_exits_2(tmp_path):
    # RRT plans for a disc of the car's width: on trap its path cuts corners the 5 m car
    # collides with or cannot steer round; the bug printed "reached" and exited 0.
    proc = run_cli("plan", "trap", "--planner", "rrt", "--time", "0.3", "--out", str(tmp_path))
    assert proc.returncode == 2, proc.stderr
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert doc["planner"] == "rrt" and doc["status"] in {"collision", "not_drivable"} and len(doc["poses"]) >= 2
    assert doc["metrics"]["valid"] is False and doc["status_location"] is not None
    assert doc["status"] in proc.stdout
    assert is_png(tmp_path / "plan.png")


def test_plan_figure_draws_the_tree_under_the_path(trap):
    from matplotlib.collections import LineCollection

    from apapf import plotting

    result = apapf.plan(trap, planner="rrt", seed=0, time=0.2)
    fig = plotting.plan_figure(trap, result)
    ax = fig.axes[0]
    trees = [c for c in ax.collections if isinstance(c, LineCollection) and c.get_label() == "search tree"]
    assert len(trees) == 1 and len(trees[0].get_segments()) == len(result.tree)
    # "best attempt" when the path fails the car's checks (its status says which).
    path_lines = [ln for ln in ax.lines if ln.get_label() in {"plan", "best attempt"}]
    assert path_lines and all(ln.get_zorder() > trees[0].get_zorder() for ln in path_lines)
    plotting.plt.close(fig)
