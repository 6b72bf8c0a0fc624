"""A CommonRoad trajectory judged by commonroad-drivability-checker (:func:`check`).
See :mod:`apapf.commonroad`."""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from .. import InvalidInputError
from .common import VEHICLE_TYPE_ID, read_scenario, require_extra


def check(path: str | os.PathLike[str], trajectory, planning_problem_id: int | None = None) -> dict[str, Any]:
    """Checks a KS trajectory (from :func:`to_trajectory`) with
    commonroad-drivability-checker.

    Returns ``{"collision_free", "feasible", "details"}``: ``collision_free`` is no
    contact of the ego rectangle (vehicle type 2, centred on each state) with the
    scenario's static and dynamic obstacles (time-aware) nor with the road boundary
    (``create_road_boundary_obstacle``, ``obb_rectangles``: thin rectangles on the road border; the
    ``triangulation`` method needs the non-free ``triangle`` package); ``feasible`` is the KS-model
    transition feasibility of every step (``trajectory_feasibility``; a one-state
    trajectory has no step and is feasible). ``details``
    lists ``static_hits`` / ``dynamic_hits`` (CommonRoad ids with the first time step
    of contact), ``boundary_collision``, ``infeasible_step`` (first bad transition,
    or None), ``goal_reached`` (CommonRoad's goal test incl. time and velocity),
    ``starts_at_initial_state`` (position/orientation within 0.1, velocity within
    2 m/s, as the solution checker requires) and ``check_s``.
    """
    require_extra()
    import commonroad_dc.feasibility.feasibility_checker as feasibility
    from commonroad.common.solution import VehicleModel, VehicleType
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad.scenario.trajectory import Trajectory
    from commonroad_dc.boundary.boundary import create_road_boundary_obstacle
    from commonroad_dc.collision.collision_detection.pycrcc_collision_dispatch import create_collision_object
    from commonroad_dc.feasibility.vehicle_dynamics import VehicleDynamics

    t0 = time.perf_counter()
    if not getattr(trajectory, "state_list", None):
        raise InvalidInputError("trajectory: expected a CommonRoad Trajectory with at least one state")
    path = Path(path)
    scenario, problems = read_scenario(path)
    pp_id = planning_problem_id if planning_problem_id is not None else sorted(problems.planning_problem_dict)[0]
    problem = problems.planning_problem_dict[pp_id]
    dynamics = VehicleDynamics.from_model(VehicleModel.KS, VehicleType(VEHICLE_TYPE_ID))

    ego = create_collision_object(TrajectoryPrediction(trajectory=trajectory, shape=dynamics.shape))

    def first_contact(obstacle) -> int | None:
        other = create_collision_object(obstacle)
        if not ego.collide(other):
            return None
        # First state whose rectangle touches the obstacle at that time step.
        for state in trajectory.state_list:
            single = create_collision_object(TrajectoryPrediction(Trajectory(state.time_step, [state]), dynamics.shape))
            if single.collide(other):
                return int(state.time_step)
        return int(trajectory.initial_time_step)

    static_hits, dynamic_hits = [], []
    for obs in scenario.static_obstacles:
        k = first_contact(obs)
        if k is not None:
            static_hits.append({"id": obs.obstacle_id, "type": obs.obstacle_type.name, "time_step": k})
    for obs in scenario.dynamic_obstacles:
        k = first_contact(obs)
        if k is not None:
            dynamic_hits.append({"id": obs.obstacle_id, "type": obs.obstacle_type.name, "time_step": k})
    boundary, _ = create_road_boundary_obstacle(scenario, method="obb_rectangles")
    boundary_time_step = first_contact(boundary)

    if len(trajectory.state_list) < 2:
        # No transition to drive: nothing is infeasible (the checker itself indexes a second state).
        feasible, infeasible_step = True, None
    else:
        feasible, inputs = feasibility.trajectory_feasibility(trajectory, dynamics, scenario.dt)
        infeasible_step = None if feasible else int(trajectory.initial_time_step + len(inputs.state_list) - 1)

    init, first = problem.initial_state, trajectory.state_list[0]
    starts_ok = bool(
        np.allclose(init.position, first.position, atol=0.1)
        and abs(math.remainder(float(init.orientation) - first.orientation, math.tau)) <= 0.1
        and abs(float(getattr(init, "velocity", first.velocity)) - first.velocity) <= 2.0
    )
    goal_reached = bool(problem.goal_reached(trajectory)[0])
    collision_free = not static_hits and not dynamic_hits and boundary_time_step is None
    return {
        "collision_free": collision_free,
        "feasible": bool(feasible),
        "details": {
            "static_hits": static_hits,
            "dynamic_hits": dynamic_hits,
            "boundary_collision": boundary_time_step is not None,
            "boundary_time_step": boundary_time_step,
            "infeasible_step": infeasible_step,
            "goal_reached": goal_reached,
            "starts_at_initial_state": starts_ok,
            "states": len(trajectory.state_list),
            "check_s": time.perf_counter() - t0,
        },
    }
