"""CommonRoad scenarios in, CommonRoad solutions out, checked by CommonRoad's own tools.

* :func:`load` turns a CommonRoad XML scenario into an :class:`apapf.Scenario`: the
  drivable area is the union of the lanelets, everything else inside the world
  bounds is one ``compound`` obstacle; static obstacles become obstacles; dynamic
  obstacles are returned as timed shapes (``info["dynamic"]``) and as scenario-file
  ``[[events]]`` (``info["events"]``) for the driving simulation -- the planners
  plan in a static world and ignore them; the planning problem gives the start pose
  and the goal region; the vehicle is CommonRoad's vehicle type 2 (BMW 320i).
* :func:`to_trajectory` / :func:`write_solution` export a plan as a CommonRoad
  KS-model trajectory / solution file.
* :func:`check` judges a solution (file, ``Solution`` or trajectory) criterion by
  criterion with commonroad-drivability-checker, as ``valid_solution`` does: each
  part of the goal, the initial state, collisions with static and dynamic obstacles
  and the road boundary, KS feasibility; and its CommonRoad cost.

Reference points: CommonRoad states (initial state, KS trajectory) give the vehicle
centre, which the drivability checker places half-way between front and rear bumper
and maps to the rear axle as ``position - b * heading`` (``b``: centre to rear axle).
apapf poses are the rear-axle centre, so positions are shifted by ``b`` both ways.

Requires the ``commonroad`` extra (commonroad-io, commonroad-drivability-checker,
which brings commonroad-vehicle-models) and shapely.
"""

from __future__ import annotations

from .checker import CRITERIA, check, format_report, triangle_available
from .common import VEHICLE_TYPE_ID, vehicle_parameters
from .reader import (
    DEFAULT_GOAL_HEADING_TOLERANCE,
    DEFAULT_MARGIN,
    DEFAULT_MAX_SPEED,
    GAP_CLOSING,
    MIN_HOLE_AREA,
    MIN_SPEED,
    START_FOOTPRINT_MARGIN,
    START_SLACK,
    load,
)
from .solution import DEFAULT_COST_FUNCTION, make_solution, to_trajectory, write_solution

__all__ = [
    "CRITERIA",
    "DEFAULT_COST_FUNCTION",
    "DEFAULT_GOAL_HEADING_TOLERANCE",
    "DEFAULT_MARGIN",
    "DEFAULT_MAX_SPEED",
    "GAP_CLOSING",
    "MIN_HOLE_AREA",
    "MIN_SPEED",
    "START_FOOTPRINT_MARGIN",
    "START_SLACK",
    "VEHICLE_TYPE_ID",
    "check",
    "format_report",
    "load",
    "make_solution",
    "to_trajectory",
    "triangle_available",
    "vehicle_parameters",
    "write_solution",
]
