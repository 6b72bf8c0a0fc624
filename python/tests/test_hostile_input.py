"""Hostile input through the Python API: wrong shapes, dtypes and memory orders,
non-finite values, absurd sizes and misplaced tasks get a ValueError naming the
argument (never a crash); Fortran-ordered and strided views are accepted and give
the same result as a C-ordered copy. Messages are quoted in docs/reliability.md."""

from __future__ import annotations

import numpy as np
import pytest

import apapf

POSES = np.array([[5.0, 30.0, 0.0], [10.0, 30.0, 0.0], [15.0, 30.0, 0.0]])


def strided_copy(a):
    """The same values as a non-contiguous view (every other column of a wider array)."""
    wide = np.full((a.shape[0], 2 * a.shape[1]), -7.0)
    wide[:, ::2] = a
    view = wide[:, ::2]
    assert not view.flags.c_contiguous and np.array_equal(view, a)
    return view


@pytest.fixture(scope="module")
def trap():
    return apapf.load_scenario("trap")


@pytest.mark.parametrize(
    ("poses", "message"),
    [
        (np.zeros((3, 2)), "poses: must have shape (N, 3) or (N, 4), got [3, 2]"),
        (np.zeros(3), "poses: must have shape (N, 3) or (N, 4), got [3]"),
        (np.zeros((2, 3, 3)), "poses: must have shape (N, 3) or (N, 4), got [2, 3, 3]"),
        (POSES.astype(np.float32), "poses: must have dtype float64, got float32"),
        (POSES.astype(np.int64), "poses: must have dtype float64, got int64"),
        (np.array([["a", "b", "c"]]), "poses: must have dtype float64, got <U1"),
        (np.array([[1, None, 2]], dtype=object), "poses: must have dtype float64, got object"),
        (np.array([[5.0, np.nan, 0.0]]), "poses: row 0, column 1 is NaN; every value must be finite"),
        (np.array([[5.0, 30.0, np.inf]]), "poses: row 0, column 2 is inf; every value must be finite"),
        (np.array([[5.0, 30.0, 0.0], [-np.inf, 30.0, 0.0]]), "poses: row 1, column 0 is -inf"),
    ],
)
def test_evaluate_rejects_bad_arrays_naming_poses(trap, poses, message):
    with pytest.raises(ValueError) as e:
        apapf.evaluate(trap, poses)
    assert message in str(e.value)


def test_evaluate_accepts_fortran_order_and_strided_views(trap):
    expected = apapf.evaluate(trap, POSES)
    fortran = np.asfortranarray(POSES)
    strided = strided_copy(POSES)
    reversed_rows = POSES[::-1][::-1]
    assert not fortran.flags.c_contiguous and not strided.flags.c_contiguous
    for view in (fortran, strided, reversed_rows):
        assert apapf.evaluate(trap, view) == expected
    assert expected["length"] == pytest.approx(10.0)


def test_evaluate_of_huge_or_empty_plans_is_not_valid(trap):
    huge = apapf.evaluate(trap, np.array([[-1e308, 0.0, 0.0], [1e308, 0.0, 0.0]]))
    assert huge["collision_free"] is False
    empty = apapf.evaluate(trap, np.zeros((0, 3)))
    assert empty["collision_free"] is False and empty["reaches_goal"] is False


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"prior": np.zeros((3, 3))}, "prior: must have shape (M, 2) with M >= 2, got [3, 3]"),
        ({"prior": np.zeros((1, 2))}, "prior: must have shape (M, 2) with M >= 2"),
        ({"prior": np.array([[0.0, 0.0], [np.nan, 1.0]])}, "prior: row 1 is [NaN, 1]; every value must be finite"),
        ({"prior": np.array([[0.0, 0.0], [1.0, np.inf]])}, "prior: row 1 is [1, inf]; every value must be finite"),
        ({"nx": 0}, "nx: must be an integer >= 2, got 0"),
        ({"nx": -1}, "nx: must be an integer >= 2, got -1"),
        ({"nx": 10**6, "ny": 10**6}, "nx, ny: grid size must be within 2..=2000, got 1000000 x 1000000"),
    ],
)
def test_sample_field_rejects_bad_arguments_naming_them(trap, kwargs, message):
    args = {"nx": 4, "ny": 4, **kwargs}
    with pytest.raises(ValueError) as e:
        apapf.sample_field(trap, **args)
    assert message in str(e.value)


def test_sample_field_prior_in_fortran_order_gives_the_same_field(trap):
    prior = np.array([[5.0, 30.0], [50.0, 50.0], [95.0, 30.0]])
    a = apapf.sample_field(trap, 5, 4, prior=prior)
    b = apapf.sample_field(trap, 5, 4, prior=np.asfortranarray(prior))
    c = apapf.sample_field(trap, 5, 4, prior=strided_copy(prior))
    for key in ("directive", "attractive", "repulsive"):
        np.testing.assert_array_equal(a[key], b[key])
        np.testing.assert_array_equal(a[key], c[key])


@pytest.mark.parametrize("time", [float("inf"), float("nan"), -1.0, 0.0])
def test_plan_rejects_a_non_positive_or_non_finite_time(trap, time):
    with pytest.raises(ValueError) as e:
        apapf.plan(trap, planner="naive-apf", time=time)
    assert "time: must be a positive number" in str(e.value)


@pytest.mark.parametrize(
    ("start", "goal", "message"),
    [
        ((float("nan"), 30.0, 0.0), None, "start.x: must be a finite number, got NaN"),
        ((5.0, 30.0, float("inf")), None, "start.theta: must be a finite number, got inf"),
        ((-1e6, 30.0, 0.0), None, "start (-1000000, 30) is outside the world bounds"),
        ((0.0, 30.0, 0.0), None, "overlaps an obstacle or the bounds"),
        (None, (95.0, 1e9), "goal (95, 1000000000) is outside the world bounds"),
    ],
)
def test_misplaced_or_non_finite_tasks_are_rejected(trap, start, goal, message):
    with pytest.raises(ValueError) as e:
        trap.with_task(start=start, goal=goal)
    assert message in str(e.value)


def test_start_in_an_obstacle_is_rejected(tmp_path):
    path = tmp_path / "hostile.toml"
    path.write_text(
        "bounds = { min = [0, 0], max = [100, 60] }\nstart = { x = 50, y = 30, theta = 0 }\n"
        'goal = { x = 95, y = 30, tolerance = 2 }\n[[obstacles]]\ntype = "circle"\ncenter = [50, 30]\nradius = 5\n'
    )
    with pytest.raises(ValueError) as e:
        apapf.load_scenario(path)
    assert "hostile.toml: start: the vehicle at the start (50, 30, 0) overlaps an obstacle" in str(e.value)


def test_a_million_vertex_polygon_file_is_rejected(tmp_path):
    n = 1_000_000
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    pts = ",".join(f"[{50 + 10 * np.cos(t):.6f},{30 + 10 * np.sin(t):.6f}]" for t in a)
    path = tmp_path / "big.json"
    path.write_text(
        '{"bounds": {"min": [0, 0], "max": [100, 60]}, "start": {"x": 5, "y": 30, "theta": 0},'
        ' "goal": {"x": 95, "y": 30, "tolerance": 2}, "obstacles": [{"type": "polygon", "points": [' + pts + "]}]}"
    )
    with pytest.raises(ValueError) as e:
        apapf.load_scenario(path)
    assert "obstacles[0].points: polygon has 1000000 vertices, more than the limit of 100000" in str(e.value)
    assert "big.json" in str(e.value)


def test_scenario_file_with_nan_and_overflow_is_rejected(tmp_path):
    base = "bounds = { min = [0, 0], max = [100, 60] }\nstart = { x = 5, y = 30, theta = 0 }\ngoal = { x = 95, y = 30, tolerance = 2 }\n"
    for text, message in [
        (base.replace("theta = 0", "theta = nan"), "start.theta: must be a finite number"),
        (base.replace("max = [100, 60]", "max = [1e400, 60]"), "floating-point number overflowed"),
        (base.replace("tolerance = 2", "tolerance = -inf"), "goal.tolerance: must be a finite number"),
    ]:
        path = tmp_path / "bad.toml"
        path.write_text(text)
        with pytest.raises(ValueError) as e:
            apapf.load_scenario(path)
        assert message in str(e.value) and "bad.toml" in str(e.value)
