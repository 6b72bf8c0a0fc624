"""An apapf plan as a CommonRoad KS-model trajectory (:func:`to_trajectory`) and
solution file (:func:`write_solution`). See :mod:`apapf.commonroad`."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from .. import InvalidInputError, PlanResult
from .._atomic import write_text_atomic
from .common import VEHICLE_TYPE_ID, read_scenario, require_extra, vehicle_parameters

#: Cost function a solution names unless told otherwise: CommonRoad's JB1, the time
#: to reach the goal, the one every planner here can be compared on.
DEFAULT_COST_FUNCTION = "JB1"


def _uniform_poses(poses: np.ndarray, dt: float) -> np.ndarray:
    """``[x, y, theta]`` rows at t = 0, dt, 2 dt, ... by linear interpolation (heading
    unwrapped); plans whose time column already has step ``dt`` pass unchanged."""
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] < 3 or len(poses) < 2:
        raise InvalidInputError(f"poses: expected an (N >= 2, 4) array of [x, y, theta, t], got shape {poses.shape}")
    if not np.all(np.isfinite(poses)):
        raise InvalidInputError("poses: must be finite")
    theta = np.unwrap(poses[:, 2])
    t = poses[:, 3] - poses[0, 3] if poses.shape[1] >= 4 else np.arange(len(poses)) * dt
    if np.any(np.diff(t) <= 0):
        raise InvalidInputError("poses: time column must increase")
    if np.allclose(np.diff(t), dt, rtol=0, atol=1e-9 * max(dt, 1.0)):
        return np.column_stack([poses[:, 0], poses[:, 1], theta])
    grid = np.arange(0.0, t[-1] + 1e-9, dt)
    return np.column_stack(
        [np.interp(grid, t, poses[:, 0]), np.interp(grid, t, poses[:, 1]), np.interp(grid, t, theta)]
    )


def to_trajectory(
    result: PlanResult | np.ndarray, dt: float, *, initial_time_step: int = 0, vehicle: dict | None = None
):
    """A plan as a CommonRoad trajectory of KS states (vehicle model KS, type 2).

    Each state has the vehicle-centre ``position`` (rear axle + ``b`` along the
    heading), ``orientation`` (continuous from the first pose's heading, not wrapped:
    CommonRoad compares the first state with the initial state without wrapping, and
    a 2 pi jump between states is no KS transition), ``velocity`` (the plan's speeds
    where it is one pose per step, else step length / dt), ``steering_angle``
    ``atan(wheelbase * curvature)`` with the mean curvature of the steps before and after
    it and ``time_step`` from ``initial_time_step`` on.

    Args:
        result: a :class:`PlanResult` or an ``(N, 4)`` ``[x, y, theta, t]`` array.
        dt: the scenario's time step (s); the poses are resampled to it.
        vehicle: apapf vehicle dict (default: :func:`vehicle_parameters`).
    """
    require_extra()
    from commonroad.scenario.state import KSState
    from commonroad.scenario.trajectory import Trajectory

    if dt <= 0 or not math.isfinite(dt):
        raise InvalidInputError(f"dt: must be a positive number, got {dt!r}")
    poses = result.poses if isinstance(result, PlanResult) else result
    xyz = _uniform_poses(poses, dt)
    v = vehicle or vehicle_parameters(1.0, dt)
    b = v["length"] / 2 - v["rear_overhang"]
    step = np.hypot(np.diff(xyz[:, 0]), np.diff(xyz[:, 1]))
    turn = np.diff(xyz[:, 2])
    # Curvature of each step's arc; a zero-length step keeps the previous steering.
    kappa = np.divide(turn, step, out=np.zeros_like(turn), where=step > 1e-9)
    # Steering at a state: mean curvature of the steps on either side, as the planner
    # turns the wheel at a bounded rate (the KS model then ramps it linearly between states).
    kappa_at = np.concatenate([[kappa[0]], (kappa[:-1] + kappa[1:]) / 2, [kappa[-1]]])
    steer = np.arctan(v["wheelbase"] * kappa_at)
    speed = np.append(step / dt, step[-1] / dt)
    profile = result.speeds if isinstance(result, PlanResult) else None
    if profile is not None and len(profile) == len(xyz) and len(poses) == len(xyz):
        # The plan is one pose per step already: its speed profile is the speeds (the
        # steps' lengths are its trapezoids, as the KS model integrates them).
        speed = np.asarray(profile, dtype=float)
    states = []
    for k, (x, y, th) in enumerate(xyz):
        states.append(
            KSState(
                position=np.array([x + b * math.cos(th), y + b * math.sin(th)]),
                orientation=float(th),
                velocity=float(speed[k]),
                steering_angle=float(steer[k]),
                time_step=int(initial_time_step + k),
            )
        )
    return Trajectory(initial_time_step=int(initial_time_step), state_list=states)


def make_solution(
    trajectory,
    scenario_id,
    planning_problem_id: int,
    computation_time: float | None = None,
    *,
    cost_function: str | None = None,
):
    """A CommonRoad ``Solution`` of one planning problem: the KS trajectory, vehicle
    model KS, vehicle type 2 (the BMW 320i apapf plans with) and ``cost_function``
    (a CommonRoad cost function name, default :data:`DEFAULT_COST_FUNCTION`)."""
    from commonroad.common.solution import CostFunction, PlanningProblemSolution, Solution, VehicleModel, VehicleType

    name = DEFAULT_COST_FUNCTION if cost_function is None else str(cost_function).upper()
    if name not in CostFunction.__members__:
        raise InvalidInputError(
            f"cost_function: expected one of {', '.join(CostFunction.__members__)}, got {cost_function!r}"
        )
    pps = PlanningProblemSolution(
        planning_problem_id=int(planning_problem_id),
        vehicle_model=VehicleModel.KS,
        vehicle_type=VehicleType(VEHICLE_TYPE_ID),
        cost_function=CostFunction[name],
        trajectory=trajectory,
    )
    return Solution(scenario_id, [pps], computation_time=computation_time)


def write_solution(
    target: str | os.PathLike[str],
    scenario_path: str | os.PathLike[str],
    trajectory,
    planning_problem_id: int | None = None,
    computation_time: float | None = None,
    *,
    cost_function: str | None = None,
) -> None:
    """Writes a CommonRoad solution XML for the scenario at ``scenario_path``, whole or
    not at all: the solution names vehicle model KS, vehicle type 2 and the cost
    function (default :data:`DEFAULT_COST_FUNCTION`), as :func:`make_solution`."""
    require_extra()
    from commonroad.common.solution import CommonRoadSolutionWriter

    scenario, problems = read_scenario(Path(scenario_path))
    pp_id = planning_problem_id if planning_problem_id is not None else sorted(problems.planning_problem_dict)[0]
    if pp_id not in problems.planning_problem_dict:
        raise InvalidInputError(f"planning_problem_id: {scenario_path} has no planning problem {pp_id}")
    if not getattr(trajectory, "state_list", None):
        raise InvalidInputError("trajectory: expected a CommonRoad Trajectory with at least one state")
    solution = make_solution(trajectory, scenario.scenario_id, pp_id, computation_time, cost_function=cost_function)
    text = CommonRoadSolutionWriter(solution).dump(pretty=True)
    write_text_atomic(target, text if isinstance(text, str) else text.decode("utf-8"))


# ---------------------------------------------------------------------------
