"""The Python API: scenarios, plans as numpy arrays, input validation, determinism."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

import apapf
from apapf import InvalidInputError


def test_invalid_input_error_is_a_value_error():
    assert issubclass(InvalidInputError, ValueError)
    with pytest.raises(ValueError, match="unknown built-in scenario 'nope'"):
        apapf.load_scenario("nope")


def test_listings():
    assert {"trap", "open", "paper-city"} <= {n for n, _ in apapf.list_scenarios()}
    assert "naive-apf" in {n for n, _ in apapf.list_planners()}
    assert "paper-car" in {n for n, _ in apapf.list_vehicles()}
    assert isinstance(apapf.__version__, str) and apapf.__version__


def test_scenario_fields(trap):
    assert trap.name == "trap"
    x0, y0, x1, y1 = trap.bounds
    assert x1 > x0 and y1 > y0
    assert trap.obstacles and all("id" in o and "type" in o for o in trap.obstacles)
    assert {"length", "width", "wheelbase", "rear_overhang", "max_steer"} <= set(trap.vehicle)
    assert len(trap.start) == 3
    assert {"x", "y", "tolerance"} <= set(trap.goal)


def test_with_task_and_vehicle(open_scenario):
    s = open_scenario.with_task(start=(10.0, 50.0, 0.5), goal=(90.0, 60.0))
    assert s.start == (10.0, 50.0, 0.5)
    assert (s.goal["x"], s.goal["y"]) == (90.0, 60.0)
    assert open_scenario.start != s.start, "the original is unchanged"
    assert open_scenario.with_vehicle("small-robot").vehicle["name"] == "small-robot"
    with pytest.raises(InvalidInputError, match="tank"):
        open_scenario.with_vehicle("tank")
    with pytest.raises(InvalidInputError, match="start"):
        open_scenario.with_task(start=(-50.0, 0.0, 0.0))
    with pytest.raises(InvalidInputError, match="start.x"):
        open_scenario.with_task(start=(math.nan, 0.0, 0.0))


def test_toml_and_dict_round_trip(tmp_path, trap):
    again = apapf.Scenario.from_toml(trap.to_toml())
    assert again.obstacles == trap.obstacles
    assert again.start == trap.start and again.goal == trap.goal and again.vehicle == trap.vehicle
    d = trap.to_dict()
    assert apapf.Scenario.from_dict(d).obstacles == trap.obstacles
    for name in ("t.toml", "t.json"):
        trap.export(tmp_path / name)
        loaded = apapf.load_scenario(tmp_path / name)
        assert loaded.obstacles == trap.obstacles
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.json", "t.toml"]


def test_from_dict_shorthands_and_errors():
    s = apapf.Scenario.from_dict(
        {
            "name": "mine",
            "bounds": {"min": [0, 0], "max": [60, 40]},
            "vehicle": "paper-car",
            "start": [5, 20, 0],
            "goal": [55, 20],
            "obstacles": [{"type": "circle", "center": [30, 32], "radius": 3}],
        }
    )
    assert s.name == "mine" and s.start == (5.0, 20.0, 0.0) and len(s.obstacles) == 1
    with pytest.raises(InvalidInputError, match="radius"):
        apapf.Scenario.from_dict(
            {
                "bounds": {"min": [0, 0], "max": [60, 40]},
                "start": [5, 20, 0],
                "goal": [55, 20],
                "obstacles": [{"type": "circle", "center": [30, 32], "radius": -1}],
            }
        )
    with pytest.raises(InvalidInputError, match="start"):
        apapf.Scenario.from_dict({"bounds": {"min": [0, 0], "max": [60, 40]}, "start": [5, 20], "goal": [55, 20]})


def test_plan_result_types(open_scenario):
    r = apapf.plan(open_scenario, planner="naive-apf", seed=1, time=1.0)
    assert isinstance(r.poses, np.ndarray)
    assert r.poses.dtype == np.float64 and r.poses.ndim == 2 and r.poses.shape[1] == 4
    assert r.status == "reached" and r.reached and r.status_location is None
    assert r.planner == "naive-apf" and r.seed == 1
    assert r.timing["solve_s"] >= 0
    np.testing.assert_allclose(r.poses[0, :3], open_scenario.start)
    assert (
        math.hypot(r.poses[-1, 0] - open_scenario.goal["x"], r.poses[-1, 1] - open_scenario.goal["y"])
        <= open_scenario.goal["tolerance"] + 1e-9
    )
    assert r.metrics["drivable"] is True
    assert r.metrics["min_clearance"] > 0


def test_same_seed_same_plan(open_scenario):
    city = apapf.load_scenario("paper-city:seed=3")
    for scn in (open_scenario, city):
        a = apapf.plan(scn, seed=5)
        b = apapf.plan(scn, seed=5)
        assert a.status == b.status
        assert np.array_equal(a.poses, b.poses), "bit-identical with one thread"


def test_plan_argument_validation(open_scenario):
    with pytest.raises(InvalidInputError, match="planner"):
        apapf.plan(open_scenario, planner="warp-drive")
    with pytest.raises(InvalidInputError, match="time"):
        apapf.plan(open_scenario, time=0)
    with pytest.raises(InvalidInputError, match="time"):
        apapf.plan(open_scenario, time=math.inf)
    with pytest.raises(InvalidInputError, match="seed"):
        apapf.plan(open_scenario, seed=-1)
    with pytest.raises(InvalidInputError, match="threads"):
        apapf.plan(open_scenario, threads=0)


def test_evaluate_matches_plan_metrics(open_scenario):
    r = apapf.plan(open_scenario)
    m = apapf.evaluate(open_scenario, r.poses)
    assert m == r.metrics
    # (N, 3) poses and plain lists give the same scores.
    assert apapf.evaluate(open_scenario, r.poses[:, :3]) == m
    assert apapf.evaluate(open_scenario, r.poses.tolist()) == m
    # Non-contiguous views are read correctly.
    wide = np.zeros((len(r.poses), 8))
    wide[:, ::2] = r.poses
    assert apapf.evaluate(open_scenario, wide[:, ::2]) == m


@pytest.mark.parametrize(
    "poses, needle",
    [
        (np.zeros((5, 2)), "shape"),
        (np.zeros((5, 4, 1)), "shape"),
        (np.zeros(12), "shape"),
        (np.zeros((5, 4), dtype=np.float32), "float64"),
        (np.zeros((5, 4), dtype=np.int64), "float64"),
        (np.array([[1.0, 2.0, 0.0], [np.nan, 2.0, 0.0]]), "finite"),
        (np.array([[1.0, 2.0, np.inf, 0.0]]), "finite"),
    ],
)
def test_evaluate_rejects_bad_arrays(open_scenario, poses, needle):
    with pytest.raises(ValueError, match="poses") as info:
        apapf.evaluate(open_scenario, poses)
    assert needle in str(info.value)


def test_evaluate_rejects_unconvertible_input(open_scenario):
    with pytest.raises(ValueError, match="poses"):
        apapf.evaluate(open_scenario, [[1, 2, 3], [4, 5]])
    with pytest.raises(ValueError, match="poses"):
        apapf.evaluate(open_scenario, "not poses")
    with pytest.raises(ValueError, match="poses"):
        apapf._core.evaluate(open_scenario._inner, [[1.0, 2.0, 3.0]])


def test_sample_field_shapes_and_validation(trap):
    f = apapf.sample_field(trap, nx=7, ny=5)
    assert f["xs"].shape == (7,) and f["ys"].shape == (5,)
    for k in ("attractive", "repulsive", "directive"):
        assert f[k].shape == (5, 7, 2) and f[k].dtype == np.float64
        assert np.all(np.isfinite(f[k]))
    assert f["free"].shape == (5, 7) and f["free"].dtype == np.bool_
    assert not np.any(f["directive"]), "naive field has no directive force"
    prior = np.array([trap.start[:2], [trap.goal["x"], trap.goal["y"]]])
    g = apapf.sample_field(trap, nx=7, ny=5, prior=prior)
    assert np.any(g["directive"]), "a prior path adds the directive force"
    with pytest.raises(ValueError, match="prior"):
        apapf.sample_field(trap, nx=7, ny=5, prior=np.array([[0.0, np.nan], [1.0, 1.0]]))
    with pytest.raises(ValueError, match="prior"):
        apapf.sample_field(trap, nx=7, ny=5, prior=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="nx"):
        apapf.sample_field(trap, nx=1)


def test_sample_field_with_a_plans_weights(trap):
    with apapf.AnytimePlanner(trap, seed=1) as planner:
        planner.start(time=1.0)
        plan = planner.join()
    field = plan.field
    assert field is not None and set(field["repulsive"]) == {o["id"] for o in trap.obstacles}
    assert field["prior"].shape[1] == 2 and len(field["prior"]) >= 2
    tuned = apapf.sample_field(trap, nx=9, ny=9, field=field)
    defaults = apapf.sample_field(trap, nx=9, ny=9, prior=field["prior"])
    assert not np.allclose(tuned["repulsive"], defaults["repulsive"]), "the GA's betas are not the defaults"
    # Other weights, another field: ten times every beta is ten times the repulsion.
    stronger = dict(field, repulsive={k: 10 * v for k, v in field["repulsive"].items()})
    assert np.allclose(apapf.sample_field(trap, nx=9, ny=9, field=stronger)["repulsive"], 10 * tuned["repulsive"])
    with pytest.raises(ValueError, match="weights.directive"):
        apapf.sample_field(trap, nx=9, ny=9, field={k: v for k, v in field.items() if k != "directive"})
    with pytest.raises(ValueError, match="weights.repulsive"):
        apapf.sample_field(trap, nx=9, ny=9, field=dict(field, repulsive={1: -1.0}))
    with pytest.raises(ValueError, match="field"):
        apapf.sample_field(trap, nx=9, ny=9, field=[1, 2])


def test_docstring_examples_run():
    import apapf._atomic

    for module in (apapf, apapf._atomic):
        failures, tried = doctest.testmod(module, raise_on_error=False)
        assert tried > 0 and failures == 0, module.__name__


def test_with_task_wrong_tuple_is_invalid_input_error():
    """Regression: ``with_task(start=(x, y))`` raised a plain ValueError from the
    binding's argument extraction instead of InvalidInputError naming the argument."""
    scn = apapf.load_scenario("open")
    with pytest.raises(apapf.InvalidInputError, match=r"start: expected \(x, y, theta\)"):
        scn.with_task(start=(10.0, 50.0))
    with pytest.raises(apapf.InvalidInputError, match=r"goal: expected \(x, y\)"):
        scn.with_task(goal=(90.0, 60.0, 0.0, 1.0))
    with pytest.raises(apapf.InvalidInputError, match="start"):
        scn.with_task(start=("a", 1.0, 2.0))
    assert scn.with_task(start=[10, 50, 0], goal=np.array([90.0, 60.0])).start == (10.0, 50.0, 0.0)
