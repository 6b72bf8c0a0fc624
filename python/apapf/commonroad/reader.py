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
from .common import read_scenario, require_extra, shapely_of, vehicle_parameters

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
#: Heading tolerance (rad) of the planner's goal when the CommonRoad goal sets no
#: orientation: some bound is needed to keep the car's centre inside the goal area.
DEFAULT_GOAL_HEADING_TOLERANCE = math.pi / 4
#: Share of the goal area's inscribed radius kept as the planner's goal tolerance; the
#: rest bounds the heading tolerance. A constant-speed rollout samples a pose every
#: ``speed * dt`` metres, so a goal disc narrower than that is easily driven through.
GOAL_RADIUS_SHARE = 0.8
#: How far (m) the start's reference point may lie outside the lanelets: a start on
#: the border of the first lanelet is on the road.
START_SLACK = 0.05
#: Margin (m) of the start footprint freed from the off-road obstacle.
START_FOOTPRINT_MARGIN = 0.1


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


def _mid_angle_of(start: float, end: float) -> tuple[float, float]:
    """Middle and half-width of the angle interval from ``start`` to ``end``."""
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
        (``"position"`` or ``"lane"`` when the goal has no position), ``goal`` (below),
        ``initial_time_step``, ``initial_velocity``, ``load_s``.

        ``info["goal"]`` is the CommonRoad goal in full: ``{"states": [...], "region"}``.
        Reaching any one state is the goal; each is ``{"position", "lanelets",
        "time_step", "time", "velocity", "orientation"}``: ``position`` the area the
        vehicle centre must be in as a scenario-file shape (``rectangle``, ``circle``,
        ``polygon`` (may have ``holes``) or ``compound``; goal lanelets give their union
        polygon and their ids in ``lanelets``), ``time_step`` ``[first, last]``
        (inclusive), ``time`` the same in seconds after the start, ``velocity``
        ``[low, high]`` m/s, ``orientation`` ``[start, end]`` rad (counter-clockwise,
        modulo 2 pi); None where the goal sets nothing. ``region`` is the planner's goal
        (the scenario's ``goal``), derived from the first state: see :func:`_goal`.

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
    if offroad:
        _require_start_on_road(road, centre0, start)
        # Recorded traffic starts cars at the first lanelet's beginning, the body
        # overhanging it. The scenario says the car is there, so the area its body
        # covers is freed (and only that: the road's end stays closed everywhere else).
        # CommonRoad's own road-boundary check still judges that overhang.
        body = _footprint(vehicle, centre0, theta0, START_FOOTPRINT_MARGIN)
        if offroad_area.intersects(body):
            offroad_area = offroad_area.difference(body)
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
    next_id += len(dynamic)
    moving = _moving(scenario, dt, int(init.time_step), next_id)
    for m in moving:
        ids[m["id"]] = m.pop("commonroad_id")

    goal, goal_source = _goal(scenario, problem, centre0, speed, dt, b, int(init.time_step), road if offroad else None)
    goal.update(_goal_timing(problem, dt, int(init.time_step)))
    if offroad:
        from shapely.geometry import Point

        x, y = _goal_centre(goal, b)
        if not road.contains(Point(x, y)):
            raise ValueError(
                f"the goal ({x:.2f}, {y:.2f}) is off the lanelets, inside the off-road obstacle; "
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
        "moving": moving,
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
        "goal": _goal_info(problem, dt, int(init.time_step), goal),
        "document": doc,
    }
    return doc, info


def _require_start_on_road(road, centre: np.ndarray, rear: dict[str, float]) -> None:
    """The start is on the road when its centre or its rear axle is (within ``START_SLACK``)."""
    from shapely.geometry import Point

    near = road.buffer(START_SLACK)
    if near.covers(Point(*centre)) or near.covers(Point(rear["x"], rear["y"])):
        return
    raise ValueError(
        f"the start ({centre[0]:.2f}, {centre[1]:.2f}) is off the lanelets, inside the off-road obstacle; "
        "load with offroad=False to plan among the scenario's obstacles only"
    )


def _footprint(vehicle: dict[str, Any], centre: np.ndarray, theta: float, margin: float):
    """The car body (a rectangle about its centre) grown by ``margin``, as shapely."""
    from shapely import affinity
    from shapely.geometry import box

    half_l, half_w = vehicle["length"] / 2 + margin, vehicle["width"] / 2 + margin
    body = box(-half_l, -half_w, half_l, half_w)
    return affinity.translate(affinity.rotate(body, theta, origin=(0, 0), use_radians=True), *centre)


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


def _moving(scenario, dt: float, t0: int, first_id: int) -> list[dict[str, Any]]:
    """Dynamic obstacles with a trajectory prediction as scenario-file ``moving``
    tables: the obstacle's shape in its own frame on its states as waypoints, times in
    seconds after the planning problem's initial time step. Planners meet them where
    they are when the car gets there; the simulation gets them as ``events``."""
    from commonroad.prediction.prediction import TrajectoryPrediction

    out = []
    for k, obs in enumerate(scenario.dynamic_obstacles):
        prediction = obs.prediction
        states = [obs.initial_state]
        if isinstance(prediction, TrajectoryPrediction):
            states += list(prediction.trajectory.state_list)
        waypoints = []
        spread = [0.0, 0.0]  # the largest position uncertainty along and across
        for st in states:
            position = getattr(st, "position", None)
            if position is None:
                continue
            # An uncertain state (a position shape, an orientation interval) is taken
            # at its centre, the shape grown by the uncertainty below.
            x, y = (float(c) for c in (position.center if hasattr(position, "center") else position))
            if hasattr(position, "length"):
                spread = [max(spread[0], float(position.length)), max(spread[1], float(position.width))]
            elif hasattr(position, "radius"):
                spread = [max(spread[0], 2.0 * float(position.radius)), max(spread[1], 2.0 * float(position.radius))]
            orientation = getattr(st, "orientation", None)
            theta = _mid_angle(orientation) if orientation is not None else 0.0
            t = (int(st.time_step) - t0) * dt
            if waypoints and t <= waypoints[-1][0]:
                continue
            waypoints.append([t, x, y, theta])
        if not waypoints:
            continue
        out.append(
            {
                "id": first_id + k,
                "commonroad_id": obs.obstacle_id,
                "shape": _grown(_shape_doc(obs.obstacle_shape), spread),
                "waypoints": waypoints,
            }
        )
    return out


def _grown(shape: dict[str, Any], spread: list[float]) -> dict[str, Any]:
    """A moving obstacle's shape covering its occupancy where its position is uncertain
    by ``spread`` (length, width) about the centre it is placed at."""
    if shape["type"] == "rectangle":
        return {**shape, "size": [shape["size"][0] + spread[0], shape["size"][1] + spread[1]]}
    if shape["type"] == "circle":
        return {**shape, "radius": shape["radius"] + 0.5 * max(spread)}
    return shape


def _mid_angle(value) -> float:
    """An angle, or an angle interval's middle."""
    return _angle_interval(value)[0]


def _goal_timing(problem, dt: float, t0: int) -> dict[str, Any]:
    """The first goal state's time window (s after the start) and velocity interval,
    as the planner's goal ``time`` and ``speed``."""
    state = problem.goal.state_list[0]
    out: dict[str, Any] = {}
    if getattr(state, "time_step", None) is not None:
        first, last = _interval(state.time_step)
        out["time"] = [max(0.0, (first - t0) * dt), max(0.0, (last - t0) * dt)]
    if getattr(state, "velocity", None) is not None:
        lo, hi = _interval(state.velocity)
        out["speed"] = [max(0.0, float(lo)), max(0.0, float(hi))]
    return out


def _goal(scenario, problem, centre0: np.ndarray, speed: float, dt: float, b: float, t0: int, road=None):
    """The planner's goal region for the rear axle, from the first goal state.

    With a goal position: the disc of vehicle-centre positions the region allows lies
    inside the goal area. Its centre is the area's centroid (a point with the largest
    inscribed circle when the centroid is outside or near the border); the region's
    point is moved back by ``b`` along the goal heading. The heading the car arrives
    with moves its centre by up to ``2 b sin(heading_tolerance / 2)``, so the region
    always has a heading (the orientation interval's middle, else the lane's) and
    ``tolerance = radius - 2 b sin(heading_tolerance / 2)``, the heading tolerance
    being at most the goal's half-width and at most what leaves ``GOAL_RADIUS_SHARE``
    of the radius.
    With ``road`` (the drivable area), only the goal area's part on it is used.
    Without a position (a goal by time only) the point is where the planning speed
    reaches along the lane at the end of the goal's time interval, tolerance 2 m.
    """
    state = problem.goal.state_list[0]
    heading = half_width = None
    if getattr(state, "orientation", None) is not None:
        heading, half_width = _angle_interval(state.orientation)
    position = getattr(state, "position", None)
    if position is None:
        ts = getattr(state, "time_step", None)
        t_goal = ((_interval(ts)[1] - t0) if ts is not None else 50.0) * dt
        centre = _goal_along_lane(scenario, centre0, speed * t_goal)
        if centre is None:
            raise ValueError("the goal has no position and the start is not on a lanelet to follow")
        direction = heading if heading is not None else _lane_heading(scenario, centre)
        if direction is None:
            direction = math.atan2(centre[1] - centre0[1], centre[0] - centre0[0])
        goal = {
            "x": float(centre[0] - b * math.cos(direction)),
            "y": float(centre[1] - b * math.sin(direction)),
            "tolerance": 2.0,
        }
        if heading is not None:
            goal["heading"] = heading
            goal["heading_tolerance"] = max(half_width, 1e-3)
        return goal, "lane"

    area = shapely_of(position)
    if road is not None:
        # A goal area reaching off the road: only its part on the road can be driven to.
        cut = area.intersection(road)
        parts = [g for g in getattr(cut, "geoms", [cut]) if g.geom_type in ("Polygon", "MultiPolygon") and g.area > 0]
        if parts:
            from shapely.ops import unary_union

            area = unary_union(parts)
    centre, radius = _inner_point(area)
    if radius <= 0:
        raise ValueError("the goal area has no interior")
    if heading is None:
        heading = _lane_heading(scenario, centre)
    if heading is None:
        heading = math.atan2(centre[1] - centre0[1], centre[0] - centre0[0])
    limit = 2.0 * math.asin(min(1.0, (1.0 - GOAL_RADIUS_SHARE) * radius / (2.0 * b)))
    heading_tol = min(limit, half_width if half_width is not None else DEFAULT_GOAL_HEADING_TOLERANCE)
    heading_tol = max(heading_tol, 1e-3)
    tolerance = radius - 2.0 * b * math.sin(heading_tol / 2.0)
    goal = {
        "x": float(centre[0] - b * math.cos(heading)),
        "y": float(centre[1] - b * math.sin(heading)),
        "tolerance": float(tolerance),
        "heading": float(heading),
        "heading_tolerance": float(heading_tol),
    }
    return goal, "position"


def _inner_point(area) -> tuple[np.ndarray, float]:
    """A point well inside ``area`` and the radius of the largest circle about it
    inside: the centroid when that circle is at least 90 % of the largest inscribed
    one (for a long lane any point of its middle line is), else the latter's centre."""
    import shapely
    from shapely.geometry import Point

    best = shapely.maximum_inscribed_circle(area, 0.01)
    (cx, cy), _ = best.coords
    best_centre = np.array([cx, cy])
    best_radius = float(area.boundary.distance(Point(best_centre)))
    centroid = area.centroid
    if not centroid.is_empty and area.contains(centroid):
        r = float(area.boundary.distance(centroid))
        if r >= 0.9 * best_radius:
            return np.array(centroid.coords[0]), r
    return best_centre, best_radius


def _interval(value) -> tuple[float, float]:
    """An Interval or an exact value as ``(start, end)``."""
    if hasattr(value, "start"):
        return float(value.start), float(value.end)
    return float(value), float(value)


def _angle_interval(value) -> tuple[float, float]:
    """Middle and half-width of an AngleInterval (or an exact angle)."""
    start, end = _interval(value)
    return _mid_angle_of(start, end)


def _area_doc(geom) -> dict[str, Any]:
    """A shapely (multi)polygon as a scenario-file shape: ``polygon`` (with ``holes``
    when it has any) or a ``compound`` of them."""
    parts = []
    for poly in getattr(geom, "geoms", [geom]):
        if poly.geom_type != "Polygon" or poly.is_empty:
            continue
        doc = {"type": "polygon", "points": _points(np.asarray(poly.exterior.coords))}
        holes = [_points(np.asarray(h.coords)) for h in poly.interiors]
        if holes:
            doc["holes"] = holes
        parts.append(doc)
    return parts[0] if len(parts) == 1 else {"type": "compound", "parts": parts}


def _goal_info(problem, dt: float, t0: int, region: dict[str, Any]) -> dict[str, Any]:
    """``info["goal"]``: every CommonRoad goal state in plain numbers (see :func:`load`)."""
    from shapely.ops import unary_union

    lanelets = problem.goal.lanelets_of_goal_position or {}
    states = []
    for i, g in enumerate(problem.goal.state_list):
        entry: dict[str, Any] = {"position": None, "lanelets": None}
        if g.has_value("position"):
            if i in lanelets:
                entry["lanelets"] = [int(k) for k in lanelets[i]]
                entry["position"] = _area_doc(unary_union([s.shapely_object for s in g.position.shapes]))
            else:
                entry["position"] = _shape_doc(g.position)
        first, last = _interval(g.time_step)
        entry["time_step"] = [int(first), int(last)]
        entry["time"] = [(first - t0) * dt, (last - t0) * dt]
        entry["velocity"] = list(_interval(g.velocity)) if g.has_value("velocity") else None
        entry["orientation"] = list(_interval(g.orientation)) if g.has_value("orientation") else None
        states.append(entry)
    return {"states": states, "region": dict(region)}


# ---------------------------------------------------------------------------
