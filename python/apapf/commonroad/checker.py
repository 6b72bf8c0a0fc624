"""A CommonRoad solution judged criterion by criterion (:func:`check`), with the same
tests as CommonRoad's ``solution_checker.valid_solution`` and the solution's CommonRoad
cost. See :mod:`apapf.commonroad`."""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from .. import InvalidInputError
from .common import read_scenario, require_extra, shapely_of

#: The criteria of :func:`check`, in the order they are reported. A solution is valid
#: (``valid_solution`` accepts it) when every one passes.
CRITERIA = (
    "goal_position",
    "goal_time",
    "goal_velocity",
    "goal_orientation",
    "goal_reached",
    "starts_at_initial_state",
    "static_collision",
    "dynamic_collision",
    "road_boundary",
    "feasibility",
    "all_planning_problems",
    "ego_collision",
)
#: The state fields a KS trajectory needs.
KS_FIELDS = ("position", "orientation", "velocity", "steering_angle", "time_step")


def triangle_available() -> bool:
    """True when the ``triangle`` package (extra ``commonroad-check``) is importable:
    ``valid_solution``'s road boundary is a triangulation made with it."""
    try:
        import triangle  # noqa: F401
    except ImportError:
        return False
    return True


def check(
    path: str | os.PathLike[str],
    solution,
    planning_problem_id: int | None = None,
    *,
    cost_function: str | None = None,
) -> dict[str, Any]:
    """Checks a CommonRoad solution against the scenario at ``path``.

    Args:
        path: the scenario ``.xml``.
        solution: a solution file (as written by :func:`write_solution`), a CommonRoad
            ``Solution``, or a KS ``Trajectory`` (from :func:`to_trajectory`), which is
            judged as the solution :func:`write_solution` would write for it.
        planning_problem_id: the problem a trajectory solves (default: the lowest id).
        cost_function: CommonRoad cost function name for a trajectory (default ``JB1``).

    Returns:
        ``{"valid", "criteria", "cost", "cost_function", "vehicle_model", "vehicle_type",
        "boundary_method", "problems", "collision_free", "feasible", "details"}``.
        ``criteria`` maps each name of :data:`CRITERIA` to ``{"passed", "required",
        "detail"}``: the goal parts (``required`` False when the goal does not constrain
        that part) each pass when some state meets them, ``goal_reached`` when one state
        meets them all; ``valid`` is every criterion passed, which is what
        ``valid_solution`` answers. ``cost`` is the CommonRoad cost
        (``commonroad_dc.costs``) of the solution's cost function, None if it cannot
        be evaluated (``cost_error`` says why). ``problems`` has the criteria of each
        planning problem solved. ``boundary_method`` is ``triangulation`` (as
        ``valid_solution``) or, without the ``triangle`` package, ``obb_rectangles``,
        whose road ends are open.

    Raises:
        InvalidInputError: unreadable scenario or solution, a trajectory without
            states or without KS fields, a planning problem the scenario lacks.
    """
    require_extra()
    t0 = time.perf_counter()
    path = Path(path)
    scenario, problems = read_scenario(path)
    sol = _as_solution(solution, scenario, problems, planning_problem_id, cost_function)
    boundary, boundary_method = _boundary(scenario)

    per_problem: dict[int, dict[str, Any]] = {}
    facts: dict[int, dict[str, Any]] = {}
    for pps in sol.planning_problem_solutions:
        criteria, fact = _check_one(scenario, problems, sol, pps, boundary, boundary_method)
        per_problem[int(pps.planning_problem_id)] = criteria
        facts[int(pps.planning_problem_id)] = fact

    criteria = {
        name: {
            "passed": all(c[name]["passed"] for c in per_problem.values()),
            "required": any(c[name]["required"] for c in per_problem.values()),
            "detail": "; ".join(
                (f"problem {k}: " if len(per_problem) > 1 else "") + c[name]["detail"]
                for k, c in per_problem.items()
                if c[name]["detail"]
            ),
        }
        for name in CRITERIA[:-2]
    }
    criteria["all_planning_problems"] = _all_problems(problems, sol)
    criteria["ego_collision"] = _ego_collision(scenario, problems, sol)
    valid = all(c["passed"] for c in criteria.values())

    first_id = int(sol.planning_problem_solutions[0].planning_problem_id)
    fact = facts[first_id]
    cost, cost_error = _cost(scenario, problems, sol)
    return {
        "valid": valid,
        "criteria": criteria,
        "cost": cost,
        "cost_error": cost_error,
        "cost_function": sol.planning_problem_solutions[0].cost_function.name,
        "vehicle_model": sol.planning_problem_solutions[0].vehicle_model.name,
        "vehicle_type": int(sol.planning_problem_solutions[0].vehicle_type.value),
        "boundary_method": boundary_method,
        "problems": per_problem,
        "collision_free": all(
            c[k]["passed"]
            for c in per_problem.values()
            for k in ("static_collision", "dynamic_collision", "road_boundary")
        ),
        "feasible": criteria["feasibility"]["passed"],
        "details": {**fact, "check_s": time.perf_counter() - t0},
    }


def format_report(verdict: dict[str, Any]) -> str:
    """The verdict of :func:`check` as lines of text: one per criterion, then the cost."""
    lines = []
    for name in CRITERIA:
        c = verdict["criteria"][name]
        mark = "pass" if c["passed"] else "FAIL"
        if not c["required"]:
            mark = "n/a "
        lines.append(f"{mark}  {name.replace('_', ' ')}" + (f": {c['detail']}" if c["detail"] else ""))
    lines.append(
        f"{'valid' if verdict['valid'] else 'NOT valid'} (CommonRoad valid_solution criteria; "
        f"{verdict['vehicle_model']}{verdict['vehicle_type']}, road boundary by {verdict['boundary_method']})"
    )
    if verdict["cost"] is not None:
        lines.append(f"cost {verdict['cost_function']}: {verdict['cost']:.6g}")
    else:
        lines.append(f"cost {verdict['cost_function']}: not evaluated ({verdict['cost_error']})")
    return "\n".join(lines)


# ---------------------------------------------------------------------------


def _as_solution(solution, scenario, problems, planning_problem_id, cost_function):
    """Any accepted solution form as a CommonRoad ``Solution`` whose problems the scenario has."""
    from commonroad.common.solution import CommonRoadSolutionReader, Solution
    from commonroad.scenario.trajectory import Trajectory

    from .solution import make_solution

    if isinstance(solution, (str, os.PathLike)):
        file = Path(solution)
        if not file.is_file():
            raise InvalidInputError(f"{file}: no such CommonRoad solution file")
        try:
            sol = CommonRoadSolutionReader.open(str(file))
        except Exception as e:  # lxml errors, missing elements, unknown vehicle or cost names
            reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise InvalidInputError(f"{file}: not a readable CommonRoad solution: {reason}") from None
        where = str(file)
    elif isinstance(solution, Solution):
        sol, where = solution, "solution"
    elif isinstance(solution, Trajectory):
        pp_id = planning_problem_id if planning_problem_id is not None else sorted(problems.planning_problem_dict)[0]
        if pp_id not in problems.planning_problem_dict:
            raise InvalidInputError(f"planning_problem_id: the scenario has no planning problem {pp_id}")
        _require_states(solution, "trajectory")
        sol, where = make_solution(solution, scenario.scenario_id, pp_id, cost_function=cost_function), "trajectory"
    else:
        raise InvalidInputError(
            "trajectory: expected a CommonRoad Trajectory with at least one state, a Solution or a solution file, "
            f"got {type(solution).__name__}"
        )
    if not sol.planning_problem_solutions:
        raise InvalidInputError(f"{where}: the solution solves no planning problem")
    for pps in sol.planning_problem_solutions:
        if pps.planning_problem_id not in problems.planning_problem_dict:
            known = ", ".join(map(str, sorted(problems.planning_problem_dict)))
            raise InvalidInputError(
                f"{where}: planning problem {pps.planning_problem_id} is not in the scenario (known: {known})"
            )
        _require_states(pps.trajectory, where)
    return sol


def _require_states(trajectory, where: str) -> None:
    states = getattr(trajectory, "state_list", None)
    if not states:
        raise InvalidInputError(f"{where}: expected a CommonRoad Trajectory with at least one state")
    for k, s in enumerate(states):
        missing = [f for f in ("position", "orientation", "velocity", "time_step") if getattr(s, f, None) is None]
        if missing:
            raise InvalidInputError(f"{where}: state {k} has no {', '.join(missing)}")


def _one(sol, pps):
    """A solution of one planning problem, for CommonRoad's checks that loop over all."""
    from commonroad.common.solution import Solution

    return Solution(sol.scenario_id, [pps], computation_time=sol.computation_time)


def _criterion(passed: bool, detail: str = "", required: bool = True) -> dict[str, Any]:
    return {"passed": bool(passed), "required": bool(required), "detail": detail}


def _first_line(e: BaseException) -> str:
    text = " ".join(str(e).split())
    return text or type(e).__name__


def _check_one(scenario, problems, sol, pps, boundary, boundary_method):
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad.scenario.trajectory import Trajectory
    from commonroad_dc.collision.collision_detection.pycrcc_collision_dispatch import create_collision_object
    from commonroad_dc.feasibility import solution_checker as sc
    from commonroad_dc.feasibility.vehicle_dynamics import VehicleDynamics

    problem = problems.planning_problem_dict[pps.planning_problem_id]
    trajectory = pps.trajectory
    states = trajectory.state_list
    one = _one(sol, pps)
    dynamics = VehicleDynamics.from_model(pps.vehicle_model, pps.vehicle_type)
    criteria: dict[str, dict[str, Any]] = {}

    criteria.update(_goal_parts(problem, trajectory))
    reached, index = problem.goal_reached(trajectory)
    if reached:
        criteria["goal_reached"] = _criterion(True, f"at time step {states[index].time_step}")
    else:
        parts_met = all(
            criteria[k]["passed"] for k in ("goal_position", "goal_time", "goal_velocity", "goal_orientation")
        )
        criteria["goal_reached"] = _criterion(
            False, "each part is met by some state, never all by one" if parts_met else "no state meets the goal"
        )

    # CommonRoad's own comparison: every initial-state field the state has, plain
    # np.allclose (no wrapping of angles), 0.1 tolerance (velocity 2.0), time step included.
    try:
        sc.starts_at_correct_state(one, problems)
        criteria["starts_at_initial_state"] = _criterion(True)
    except sc.SolutionCheckerException as e:
        reason = _first_line(e)
        at = reason.find("Expected")
        criteria["starts_at_initial_state"] = _criterion(False, reason[at:] if at >= 0 else reason)

    ego = create_collision_object(TrajectoryPrediction(trajectory=trajectory, shape=dynamics.shape))

    def first_contact(other) -> int | None:
        if not ego.collide(other):
            return None
        for state in states:
            single = create_collision_object(TrajectoryPrediction(Trajectory(state.time_step, [state]), dynamics.shape))
            if single.collide(other):
                return int(state.time_step)
        return int(trajectory.initial_time_step)

    hits: dict[str, list[dict[str, Any]]] = {"static": [], "dynamic": []}
    for kind, obstacles in (("static", scenario.static_obstacles), ("dynamic", scenario.dynamic_obstacles)):
        for obs in obstacles:
            k = first_contact(create_collision_object(obs))
            if k is not None:
                hits[kind].append({"id": obs.obstacle_id, "type": obs.obstacle_type.name, "time_step": k})
    for kind in ("static", "dynamic"):
        detail = ", ".join(f"obstacle {h['id']} ({h['type']}) at time step {h['time_step']}" for h in hits[kind])
        criteria[f"{kind}_collision"] = _criterion(not hits[kind], detail)

    boundary_step = first_contact(boundary)
    detail = "" if boundary_step is None else f"leaves the road at time step {boundary_step}"
    if boundary_method != "triangulation":
        detail = "; ".join(filter(None, [detail, "approximate: obb_rectangles, road ends open (install triangle)"]))
    criteria["road_boundary"] = _criterion(boundary_step is None, detail)

    infeasible_step = None
    if len(states) < 2:
        # CommonRoad's feasibility check raises on a single state (no transition to
        # reconstruct), so valid_solution never accepts one.
        criteria["feasibility"] = _criterion(False, "one state: CommonRoad's feasibility check needs two or more")
    else:
        try:
            feasible, inputs, _ = sc.solution_feasible(one, scenario.dt, problems)[pps.planning_problem_id]
        except Exception as e:  # the checker raises plain Exception on trajectories it cannot reconstruct
            criteria["feasibility"] = _criterion(False, f"the feasibility check failed: {_first_line(e)}")
        else:
            if not feasible:
                infeasible_step = int(trajectory.initial_time_step + len(inputs.state_list) - 1)
            detail = (
                ""
                if feasible
                else f"no {pps.vehicle_model.name} input reaches the state after time step {infeasible_step}"
            )
            criteria["feasibility"] = _criterion(feasible, detail)

    fact = {
        "static_hits": hits["static"],
        "dynamic_hits": hits["dynamic"],
        "boundary_collision": boundary_step is not None,
        "boundary_time_step": boundary_step,
        "infeasible_step": infeasible_step,
        "goal_reached": bool(reached),
        "starts_at_initial_state": criteria["starts_at_initial_state"]["passed"],
        "states": len(states),
    }
    return criteria, fact


def _goal_parts(problem, trajectory) -> dict[str, dict[str, Any]]:
    """Each part of the goal alone: met when some state meets it for some goal state
    (a goal state without that part meets it). The tests are CommonRoad's own
    (``GoalRegion.is_reached``: shape ``contains_point`` of the state position,
    closed intervals, angle intervals modulo 2 pi)."""
    from commonroad.planning.goal import GoalRegion

    goal_states = problem.goal.state_list
    states = trajectory.state_list
    within = GoalRegion._check_value_in_interval

    def met(field: str, test) -> dict[str, Any]:
        constrained = [g for g in goal_states if g.has_value(field)]
        if not constrained:
            return _criterion(True, "", required=False)
        if len(constrained) < len(goal_states):
            return _criterion(True, "a goal state sets no " + field)
        for s in states:
            if any(test(s, g) for g in constrained):
                return _criterion(True, f"first at time step {s.time_step}")
        return _criterion(False, _miss(field, constrained, states))

    return {
        "goal_position": met("position", lambda s, g: bool(g.position.contains_point(np.asarray(s.position)))),
        "goal_time": met("time_step", lambda s, g: bool(within(s.time_step, g.time_step))),
        "goal_velocity": met("velocity", lambda s, g: bool(within(float(s.velocity), g.velocity))),
        "goal_orientation": met("orientation", lambda s, g: bool(within(float(s.orientation), g.orientation))),
    }


def _miss(field: str, goals, states) -> str:
    """Why no state meets a goal part, in numbers."""
    if field == "position":
        from shapely.geometry import Point

        gap = min(shapely_of(g.position).distance(Point(*np.asarray(s.position))) for g in goals for s in states)
        return f"the centre is never inside the goal area (closest {gap:.2f} m)"
    if field == "time_step":
        wanted = ", ".join(f"{g.time_step.start}-{g.time_step.end}" for g in goals)
        return f"the trajectory covers time steps {states[0].time_step}-{states[-1].time_step}, the goal {wanted}"
    values = [float(getattr(s, field)) for s in states]
    wanted = ", ".join(f"[{float(getattr(g, field).start):.3f}, {float(getattr(g, field).end):.3f}]" for g in goals)
    unit = "m/s" if field == "velocity" else "rad"
    return f"{field} {min(values):.3f}..{max(values):.3f} {unit}, the goal {wanted}"


def _boundary(scenario):
    """The road boundary as ``valid_solution`` builds it (a triangulation of the area
    around the lanelets; needs ``triangle``), else CommonRoad's ``obb_rectangles``."""
    from commonroad_dc.collision.collision_detection.pycrcc_collision_dispatch import create_collision_object

    if triangle_available():
        from commonroad.geometry.shape import Polygon, ShapeGroup
        from commonroad.scenario.obstacle import ObstacleType, StaticObstacle
        from commonroad.scenario.state import InitialState
        from commonroad_dc.boundary import construction

        boundary = construction.construct(scenario, ["section_triangles", "triangulation"])
        shapes = [Polygon(np.array(t.vertices())) for t in boundary["triangulation"].unpack()]
        obstacle = StaticObstacle(
            obstacle_id=scenario.generate_object_id(),
            obstacle_type=ObstacleType.ROAD_BOUNDARY,
            obstacle_shape=ShapeGroup(shapes),
            initial_state=InitialState(position=np.array([0.0, 0.0]), orientation=0.0, time_step=0),
        )
        return create_collision_object(obstacle), "triangulation"
    from commonroad_dc.boundary.boundary import create_road_boundary_obstacle

    obstacle, _ = create_road_boundary_obstacle(scenario, method="obb_rectangles")
    return create_collision_object(obstacle), "obb_rectangles"


def _all_problems(problems, sol) -> dict[str, Any]:
    missing = sorted(set(problems.planning_problem_dict) - set(sol.planning_problem_ids))
    if not missing:
        return _criterion(True)
    return _criterion(False, f"no solution for planning problem {', '.join(map(str, missing))}")


def _ego_collision(scenario, problems, sol) -> dict[str, Any]:
    from commonroad_dc.feasibility import solution_checker as sc

    if len(sol.planning_problem_solutions) < 2:
        return _criterion(True, "", required=False)
    try:
        sc.ego_collision(scenario, problems, sol)
    except sc.CollisionException as e:
        return _criterion(False, _first_line(e))
    return _criterion(True)


def _cost(scenario, problems, sol) -> tuple[float | None, str | None]:
    """The CommonRoad cost of the solution (sum over its planning problems)."""
    from commonroad_dc.costs.evaluation import CostFunctionEvaluator

    total = 0.0
    try:
        for pps in sol.planning_problem_solutions:
            evaluator = CostFunctionEvaluator(pps.cost_function, pps.vehicle_type)
            problem = problems.planning_problem_dict[pps.planning_problem_id]
            total += float(evaluator.evaluate_pp_solution(scenario, problem, pps.trajectory).total_costs)
    except Exception as e:  # the route matcher raises on trajectories it cannot map to lanelets
        return None, _first_line(e)
    if not math.isfinite(total):
        return None, f"not finite ({total})"
    return total, None
