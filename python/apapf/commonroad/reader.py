"""CommonRoad XML scenario -> :class:`apapf.Scenario` (:func:`load`): the drivable
area from the lanelets, obstacles, planning problem, ego vehicle; dynamic obstacles
as timed shapes and simulation events. See :mod:`apapf.commonroad`."""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from .. import InvalidInputError, Scenario, _core
from .common import read_scenario, require_extra, vehicle_parameters

#: Upper clip of the planning speed (m/s). Keeping the scenario's own speed matters:
#: traffic in the dynamic obstacles moves at it, and the drivability checker wants the
#: trajectory to start at the initial state's velocity (within 2 m/s).
DEFAULT_MAX_SPEED = 30.0
#: Lower clip of the planning speed (m/s): apapf plans at a constant positive speed.
MIN_SPEED = 1.0
#: Margin (m) around the lanelets' bounding box that makes the world bounds.
DEFAULT_MARGIN = 5.0
#: Gaps between lanelets narrower than twice this (m) are closed before the union:
#: neighbouring lanelets in real maps miss each other by millimetres, which would
#: leave sliver "obstacles" in the middle of the road.
GAP_CLOSING = 0.05
#: Holes in the lanelet union smaller than this (m^2) are such slivers and dropped.
MIN_HOLE_AREA = 0.5
#: Smallest goal tolerance (m): goal shapes can be 15 cm thin (ZAM_Loading_Bay).
MIN_GOAL_TOLERANCE = 0.5


def _points(vertices: np.ndarray) -> list[list[float]]:
    """Polygon vertices without CommonRoad's closing repeat or consecutive duplicates."""
    pts: list[list[float]] = []
    for x, y in np.asarray(vertices, dtype=float):
        p = [float(x), float(y)]
        if not pts or math.hypot(p[0] - pts[-1][0], p[1] - pts[-1][1]) > 1e-9:
            pts.append(p)
    while len(pts) > 1 and math.hypot(pts[0][0] - pts[-1][0], pts[0][1] - pts[-1][1]) <= 1e-9:
        pts.pop()
    return pts


def _shape_doc(shape: Any) -> dict[str, Any]:
    """A CommonRoad shape (already placed in the world) as a scenario-file shape."""
    from commonroad.geometry.shape import Circle, Polygon, Rectangle, ShapeGroup

    if isinstance(shape, Rectangle):
        return {
            "type": "rectangle",
            "center": [float(shape.center[0]), float(shape.center[1])],
            "size": [float(shape.length), float(shape.width)],
            "angle": float(shape.orientation),
        }
    if isinstance(shape, Circle):
        return {
            "type": "circle",
            "center": [float(shape.center[0]), float(shape.center[1])],
            "radius": float(shape.radius),
        }
    if isinstance(shape, Polygon):
        return {"type": "polygon", "points": _points(shape.vertices)}
    if isinstance(shape, ShapeGroup):
        parts = [_shape_doc(s) for s in shape.shapes]
        flat = [q for p in parts for q in (p["parts"] if p["type"] == "compound" else [p])]
        return flat[0] if len(flat) == 1 else {"type": "compound", "parts": flat}
    raise ValueError(f"unsupported CommonRoad shape {type(shape).__name__}")


def _shapely(shape: Any):
    from commonroad.geometry.shape import ShapeGroup
    from shapely.ops import unary_union

    if isinstance(shape, ShapeGroup):
        return unary_union([_shapely(s) for s in shape.shapes])
    return shape.shapely_object


def _polygon_parts(geom) -> list[dict[str, Any]]:
    """A shapely (multi)polygon, holes allowed, as scenario-file polygon parts: the
    core's convex decomposition (:func:`apapf._core.convex_parts`)."""
    parts: list[dict[str, Any]] = []
    for poly in getattr(geom, "geoms", [geom]):
        if poly.geom_type != "Polygon" or poly.is_empty:
            continue
        parts += [{"type": "polygon", "points": p.tolist()} for p in _convex_parts(poly)]
    return parts


def _convex_parts(poly) -> list[np.ndarray]:
    """Convex pieces of one shapely polygon. The core wants holes strictly inside the
    outer ring; shapely also allows a hole touching it at a point, so such a polygon
    is first cut by a vertical line through each hole (which leaves no hole whole)."""
    outer = np.asarray(poly.exterior.coords[:-1], dtype=np.float64)
    holes = [np.asarray(h.coords[:-1], dtype=np.float64) for h in poly.interiors]
    try:
        return _core.convex_parts(outer, holes)
    except InvalidInputError as e:
        if not holes:
            raise ValueError(f"off-road area (the bounds minus the lanelets): {e}") from None
    from shapely.geometry import LineString
    from shapely.geometry import Polygon as SPolygon
    from shapely.ops import split

    pieces = [poly]
    _, y0, _, y1 = poly.bounds
    for h in poly.interiors:
        x = SPolygon(h).representative_point().x
        cut = LineString([(x, y0 - 1.0), (x, y1 + 1.0)])
        pieces = [q for p in pieces for q in split(p, cut).geoms]
    return [part for p in pieces if p.geom_type == "Polygon" and p.area > 0 for part in _convex_parts(p)]


def _drivable_area(scenario) -> Any:
    """The union of the lanelet polygons, with hairline gaps between lanelets closed."""
    from shapely.geometry import Polygon as SPolygon
    from shapely.ops import unary_union

    lanelets = scenario.lanelet_network.lanelets
    if not lanelets:
        raise ValueError("the scenario has no lanelets (no road network to drive on)")
    grown = [ln.polygon.shapely_object.buffer(GAP_CLOSING, join_style="mitre") for ln in lanelets]
    union = unary_union(grown).buffer(-GAP_CLOSING, join_style="mitre")
    polys = []
    for g in getattr(union, "geoms", [union]):
        if g.geom_type != "Polygon" or g.is_empty:
            continue
        holes = [h for h in g.interiors if SPolygon(h).area >= MIN_HOLE_AREA]
        polys.append(SPolygon(g.exterior, holes))
    # Centimetre simplification: lanelet borders are densely sampled polylines.
    return unary_union(polys).simplify(0.01, preserve_topology=True)


# ---------------------------------------------------------------------------


def _mid_angle(interval) -> tuple[float, float]:
    """Middle and half-width of an AngleInterval."""
    start, end = float(interval.start), float(interval.end)
    return math.atan2(math.sin((start + end) / 2), math.cos((start + end) / 2)), abs(end - start) / 2


def _lane_heading(scenario, point: np.ndarray) -> float | None:
    """Direction of the centreline of the lanelet containing ``point``, if any."""
    ids = scenario.lanelet_network.find_lanelet_by_position([point])[0]
    if not ids:
        return None
    centre = scenario.lanelet_network.find_lanelet_by_id(ids[0]).center_vertices
    k = int(np.argmin(np.linalg.norm(centre - point, axis=1)))
    a, b = centre[max(k - 1, 0)], centre[min(k + 1, len(centre) - 1)]
    return math.atan2(b[1] - a[1], b[0] - a[0])


def _goal_along_lane(scenario, start_centre: np.ndarray, distance: float) -> np.ndarray | None:
    """The point ``distance`` ahead of the start along its lanelet and first successors
    (used when the goal has no position, e.g. a goal by time step only)."""
    net = scenario.lanelet_network
    ids = net.find_lanelet_by_position([start_centre])[0]
    if not ids:
        return None
    lanelet = net.find_lanelet_by_id(ids[0])
    centre = lanelet.center_vertices
    k = int(np.argmin(np.linalg.norm(centre - start_centre, axis=1)))
    line = [start_centre, *centre[k + 1 :]]
    seen = {lanelet.lanelet_id}
    while lanelet.successor and lanelet.successor[0] not in seen:
        lanelet = net.find_lanelet_by_id(lanelet.successor[0])
        seen.add(lanelet.lanelet_id)
        line.extend(lanelet.center_vertices[1:])
    pts = np.asarray(line, dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    d = min(distance, s[-1] - 2.0)
    if d <= 0:
        return None
    return np.array([np.interp(d, s, pts[:, 0]), np.interp(d, s, pts[:, 1])])


def load(
    path: str | os.PathLike[str],
    planning_problem: int | None = None,
    *,
    max_speed: float = DEFAULT_MAX_SPEED,
    margin: float = DEFAULT_MARGIN,
    offroad: bool = True,
) -> tuple[Scenario, dict[str, Any]]:
    """Loads a CommonRoad XML scenario as an apapf scenario.

    Args:
        path: the ``.xml`` file.
        planning_problem: id of the planning problem to use (default: the lowest id).
        max_speed: the planning speed is the initial velocity clipped to
            ``[MIN_SPEED, max_speed]`` m/s (apapf drives at a constant speed).
        margin: metres added around the lanelets' bounding box for the world bounds.
        offroad: make everything off the lanelets an obstacle (default). ``False``
            keeps only the scenario's obstacles, for maps such as ZAM_Loading_Bay whose
            parking bays are not lanelets but bounded by ROAD_BOUNDARY obstacles.

    Returns:
        ``(scenario, info)``; ``info`` holds ``path, dt, planning_problem_id,
        planning_problems`` (all ids), ``ids`` (apapf obstacle id -> CommonRoad obstacle
        id or ``"road"``), ``counts`` (lanelets, static, dynamic, road_parts),
        ``dynamic`` (per dynamic obstacle: ``{"id", "commonroad_id", "type", "states":
        [{"time_step", "time", "shape"}]}``), ``events`` (the same as scenario-file
        events; planners ignore them), ``lanelets`` (per lanelet: ``{"id", "left",
        "right"}`` border polylines, for drawing), ``document`` (the scenario-file dict with the
        events, for :meth:`Scenario.from_dict` or a ``.json`` file), ``goal_source``
        (``"position"`` or ``"lane"`` when the goal has no position), ``initial_time_step``,
        ``initial_velocity``, ``load_s``.

    Raises:
        InvalidInputError: missing or unreadable file, no lanelets, unknown planning
            problem, or a start / goal the core rejects; the message names the file.
    """
    require_extra()
    t0 = time.perf_counter()
    path = Path(path)
    scenario, problems = read_scenario(path)
    try:
        doc, info = _convert(scenario, problems, planning_problem, max_speed, margin, offroad)
    except InvalidInputError:
        raise
    except (ValueError, KeyError, AttributeError, TypeError) as e:
        raise InvalidInputError(f"{path}: {e}") from None
    scn = Scenario.from_dict(doc, origin=str(path))
    info["path"] = str(path)
    info["load_s"] = time.perf_counter() - t0
    return scn, info


def _convert(scenario, problems, planning_problem, max_speed, margin, offroad):
    from shapely.geometry import box

    pp_ids = sorted(problems.planning_problem_dict)
    if not pp_ids:
        raise ValueError("no planning problem")
    pp_id = pp_ids[0] if planning_problem is None else int(planning_problem)
    if pp_id not in problems.planning_problem_dict:
        raise ValueError(f"no planning problem {pp_id} (known: {', '.join(map(str, pp_ids))})")
    problem = problems.planning_problem_dict[pp_id]
    dt = float(scenario.dt)

    init = problem.initial_state
    v0 = float(getattr(init, "velocity", 0.0) or 0.0)
    speed = float(np.clip(abs(v0), MIN_SPEED, max_speed))
    vehicle = vehicle_parameters(speed, dt)
    b = vehicle["length"] / 2 - vehicle["rear_overhang"]  # centre to rear axle
    theta0 = float(init.orientation)
    centre0 = np.asarray(init.position, dtype=float)
    start = {
        "x": float(centre0[0] - b * math.cos(theta0)),
        "y": float(centre0[1] - b * math.sin(theta0)),
        "theta": theta0,
    }

    # Road network: everything inside the bounds but off the lanelets is one obstacle.
    road = _drivable_area(scenario)
    minx, miny, maxx, maxy = road.bounds
    bounds = {"min": [minx - margin, miny - margin], "max": [maxx + margin, maxy + margin]}
    offroad_area = box(minx - margin, miny - margin, maxx + margin, maxy + margin).difference(road)
    obstacles: list[dict[str, Any]] = []
    ids: dict[int, Any] = {}
    road_parts = _polygon_parts(offroad_area) if offroad else []
    if road_parts:
        obstacles.append(
            {"id": 1, "type": "compound", "parts": road_parts} if len(road_parts) > 1 else {"id": 1, **road_parts[0]}
        )
        ids[1] = "road"
    next_id = 2
    for obs in scenario.static_obstacles:
        occ = obs.occupancy_at_time(obs.initial_state.time_step)
        obstacles.append({"id": next_id, **_shape_doc(occ.shape)})
        ids[next_id] = obs.obstacle_id
        next_id += 1

    dynamic, events = _dynamic(scenario, dt, next_id)
    for d in dynamic:
        ids[d["id"]] = d["commonroad_id"]

    goal, goal_source = _goal(scenario, problem, centre0, speed, dt, b)
    if offroad:
        from shapely.geometry import Point

        for what, (x, y) in (("start", centre0), ("goal", _goal_centre(goal, b))):
            if not road.contains(Point(x, y)):
                raise ValueError(
                    f"the {what} ({x:.2f}, {y:.2f}) is off the lanelets, inside the off-road obstacle; "
                    "load with offroad=False to plan among the scenario's obstacles only"
                )
    doc = {
        "name": str(scenario.scenario_id),
        "bounds": bounds,
        "vehicle": vehicle,
        "start": start,
        "goal": goal,
        "obstacles": obstacles,
        "events": events,
    }
    info = {
        "dt": dt,
        "planning_problem_id": pp_id,
        "planning_problems": pp_ids,
        "initial_time_step": int(init.time_step),
        "initial_velocity": v0,
        "ids": ids,
        "counts": {
            "lanelets": len(scenario.lanelet_network.lanelets),
            "static": len(scenario.static_obstacles),
            "dynamic": len(scenario.dynamic_obstacles),
            "road_parts": len(road_parts),
        },
        "dynamic": dynamic,
        "events": events,
        "lanelets": [
            {
                "id": int(ln.lanelet_id),
                "left": np.asarray(ln.left_vertices, dtype=float).tolist(),
                "right": np.asarray(ln.right_vertices, dtype=float).tolist(),
            }
            for ln in scenario.lanelet_network.lanelets
        ],
        "goal_source": goal_source,
        "document": doc,
    }
    return doc, info


def _goal_centre(goal: dict[str, Any], b: float) -> tuple[float, float]:
    """The vehicle centre at the goal (the goal point is the rear axle)."""
    th = goal.get("heading")
    if th is None:
        return goal["x"], goal["y"]
    return goal["x"] + b * math.cos(th), goal["y"] + b * math.sin(th)


def _dynamic(scenario, dt: float, first_id: int) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Dynamic obstacles as timed shapes and as add / move (new shape) / remove events."""
    dynamic, events = [], []
    next_id = first_id
    for obs in scenario.dynamic_obstacles:
        t_first = int(obs.initial_state.time_step)
        t_last = int(obs.prediction.final_time_step) if obs.prediction is not None else t_first
        states = []
        for k in range(t_first, t_last + 1):
            occ = obs.occupancy_at_time(k)
            if occ is None:
                continue
            states.append({"time_step": k, "time": k * dt, "shape": _shape_doc(occ.shape)})
        if not states:
            continue
        oid = next_id
        next_id += 1
        dynamic.append({"id": oid, "commonroad_id": obs.obstacle_id, "type": obs.obstacle_type.name, "states": states})
        events.append({"time": states[0]["time"], "action": "add", "id": oid, **states[0]["shape"]})
        for s in states[1:]:
            events.append({"time": s["time"], "action": "move", "id": oid, **s["shape"]})
        events.append({"time": states[-1]["time"] + dt, "action": "remove", "id": oid})
    return dynamic, events


def _goal(scenario, problem, centre0: np.ndarray, speed: float, dt: float, b: float):
    """Goal region for the rear axle: centre of the first goal state's shape (moved back
    by ``b`` along the goal heading), tolerance = radius of the largest circle about
    that centre inside the shape (at least ``MIN_GOAL_TOLERANCE``)."""
    from shapely.geometry import Point

    state = problem.goal.state_list[0]
    heading = heading_tol = None
    if getattr(state, "orientation", None) is not None and hasattr(state.orientation, "start"):
        heading, heading_tol = _mid_angle(state.orientation)
    position = getattr(state, "position", None)
    if position is not None:
        area = _shapely(position)
        centre = np.array(area.centroid.coords[0])
        if not area.contains(Point(centre)):
            centre = np.array(area.representative_point().coords[0])
        tolerance = max(
            MIN_GOAL_TOLERANCE,
            float(area.exterior.distance(Point(centre)))
            if area.geom_type == "Polygon"
            else float(area.boundary.distance(Point(centre))),
        )
        source = "position"
    else:
        # Goal by time (and maybe velocity) only: drive along the lane at the planning
        # speed until the end of the goal's time interval.
        ts = getattr(state, "time_step", None)
        t_goal = (float(ts.end) if ts is not None else 50.0) * dt
        centre = _goal_along_lane(scenario, centre0, speed * t_goal)
        if centre is None:
            raise ValueError("the goal has no position and the start is not on a lanelet to follow")
        tolerance = 2.0
        source = "lane"
    direction = heading if heading is not None else _lane_heading(scenario, centre)
    if direction is None:
        direction = math.atan2(centre[1] - centre0[1], centre[0] - centre0[0])
    goal = {
        "x": float(centre[0] - b * math.cos(direction)),
        "y": float(centre[1] - b * math.sin(direction)),
        "tolerance": tolerance,
    }
    if heading is not None:
        goal["heading"] = heading
        goal["heading_tolerance"] = max(heading_tol, 1e-3)
    return goal, source


# ---------------------------------------------------------------------------
