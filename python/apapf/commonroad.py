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
* :func:`check` validates a trajectory with commonroad-drivability-checker:
  collisions with static and dynamic obstacles and the road boundary, and kinematic
  feasibility for the KS model.

Reference points: CommonRoad states (initial state, KS trajectory) give the vehicle
centre, which the drivability checker places half-way between front and rear bumper
and maps to the rear axle as ``position - b * heading`` (``b``: centre to rear axle).
apapf poses are the rear-axle centre, so positions are shifted by ``b`` both ways.

Requires the ``commonroad`` extra (commonroad-io, commonroad-drivability-checker,
which brings commonroad-vehicle-models) and shapely.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import InvalidInputError, PlanResult, Scenario
from ._atomic import write_text_atomic

__all__ = ["DEFAULT_MAX_SPEED", "check", "load", "to_trajectory", "vehicle_parameters", "write_solution"]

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
#: CommonRoad vehicle type of the ego vehicle (2: BMW 320i).
VEHICLE_TYPE_ID = 2


def _require() -> None:
    try:
        import commonroad  # noqa: F401
        import shapely  # noqa: F401
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "apapf.commonroad needs the 'commonroad' extra: pip install 'apapf[commonroad]' (and shapely)"
        ) from e


# ---------------------------------------------------------------------------
# Vehicle.


def _friction_steer_limit(p, speed: float) -> float:
    """Largest steering angle whose lateral acceleration ``v^2 tan(delta) / L`` stays
    inside the friction circle ``a_max`` at constant speed (the drivability checker
    rejects sharper KS transitions), with a 5 % margin."""
    return 0.95 * math.atan((p.a + p.b) * p.longitudinal.a_max / max(speed, 1e-9) ** 2)


def vehicle_parameters(speed: float, dt: float) -> dict[str, Any]:
    """The ego vehicle as an apapf vehicle dict: CommonRoad vehicle type 2 (BMW 320i)
    from commonroad-vehicle-models. Wheelbase is ``a + b``; the rear axle sits ``b``
    behind the centre, so the rear overhang is ``l / 2 - b``; the steering limit is the
    smaller of the mechanical one and the friction-circle one at ``speed``."""
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2

    p = parameters_vehicle2()
    return {
        "name": "bmw-320i (CommonRoad vehicle type 2)",
        "length": float(p.l),
        "width": float(p.w),
        "wheelbase": float(p.a + p.b),
        "rear_overhang": float(p.l / 2 - p.b),
        "max_steer": float(min(p.steering.max, -p.steering.min, _friction_steer_limit(p, speed))),
        "max_steer_rate": float(min(p.steering.v_max, -p.steering.v_min)),
        "speed": float(speed),
        "dt": float(dt),
    }


# ---------------------------------------------------------------------------
# Shapes.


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


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _convex_pieces(geom) -> list[list[tuple[float, float]]]:
    """Cuts a shapely (multi)polygon, holes allowed, into convex polygons: a
    constrained Delaunay triangulation whose triangles are then merged across shared
    edges while the union stays convex (Hertel-Mehlhorn; at most 4x the optimum)."""
    import shapely

    pieces: dict[int, list[tuple[float, float]]] = {}
    edge_owner: dict[tuple, int] = {}
    for tri in shapely.constrained_delaunay_triangles(geom).geoms:
        pts = [tuple(map(float, c)) for c in tri.exterior.coords[:3]]
        area2 = _cross(pts[0], pts[1], pts[2])
        if abs(area2) < 1e-8:  # degenerate sliver of a collinear run: nothing to hit
            continue
        if area2 < 0:
            pts.reverse()
        pid = len(pieces)
        pieces[pid] = pts
        for i in range(3):
            edge_owner[(pts[i], pts[(i + 1) % 3])] = pid

    def convex_at(prev, v, nxt) -> bool:
        return _cross(prev, v, nxt) >= -1e-12

    changed = True
    while changed:
        changed = False
        for (u, v), a in list(edge_owner.items()):
            b = edge_owner.get((v, u))
            if b is None or a == b or a not in pieces or b not in pieces or edge_owner.get((u, v)) != a:
                continue
            pa, pb = pieces[a], pieces[b]
            ia, ib = pa.index(u), pb.index(v)
            # A's cycle from v round to u, then B's cycle from u round to v (both exclusive of the shared edge).
            ring_a = pa[ia + 1 :] + pa[: ia + 1]  # starts at v, ends at u
            ring_b = pb[ib + 1 :] + pb[: ib + 1]  # starts at u, ends at v
            merged = ring_a + ring_b[1:-1]
            n = len(merged)
            iu, iv = len(ring_a) - 1, 0
            if not (
                convex_at(merged[iu - 1], merged[iu], merged[(iu + 1) % n])
                and convex_at(merged[iv - 1], merged[iv], merged[(iv + 1) % n])
            ):
                continue
            pieces[a] = merged
            del pieces[b]
            edge_owner.pop((u, v), None)
            edge_owner.pop((v, u), None)
            for i in range(n):
                edge_owner[(merged[i], merged[(i + 1) % n])] = a
            changed = True
    out = []
    for pts in pieces.values():
        # Collinear vertices add nothing to a convex piece and may trouble the hull.
        keep = [p for i, p in enumerate(pts) if abs(_cross(pts[i - 1], p, pts[(i + 1) % len(pts)])) > 1e-12]
        if len(keep) >= 3:
            out.append(keep)
    return out


def _polygon_parts(geom) -> list[dict[str, Any]]:
    """A shapely (multi)polygon as scenario-file polygon parts (convex, so simple)."""
    return [{"type": "polygon", "points": [list(p) for p in pts]} for pts in _convex_pieces(geom)]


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
# Loading.


def _read(path: Path):
    from commonroad.common.file_reader import CommonRoadFileReader

    if not path.is_file():
        raise InvalidInputError(f"{path}: no such CommonRoad scenario file")
    try:
        return CommonRoadFileReader(str(path)).open()
    except Exception as e:  # lxml syntax errors, missing elements (KeyError/AttributeError), bad numbers
        reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InvalidInputError(f"{path}: not a readable CommonRoad scenario: {type(e).__name__}: {reason}") from None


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
        events; planners ignore them), ``document`` (the scenario-file dict with the
        events, for :meth:`Scenario.from_dict` or a ``.json`` file), ``goal_source``
        (``"position"`` or ``"lane"`` when the goal has no position), ``initial_time_step``,
        ``initial_velocity``, ``load_s``.

    Raises:
        InvalidInputError: missing or unreadable file, no lanelets, unknown planning
            problem, or a start / goal the core rejects; the message names the file.
    """
    _require()
    t0 = time.perf_counter()
    path = Path(path)
    scenario, problems = _read(path)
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
# Export.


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
    heading), ``orientation``, ``velocity`` (step length / dt), ``steering_angle``
    ``atan(wheelbase * curvature)`` with the mean curvature of the steps before and after
    it and ``time_step`` from ``initial_time_step`` on.

    Args:
        result: a :class:`PlanResult` or an ``(N, 4)`` ``[x, y, theta, t]`` array.
        dt: the scenario's time step (s); the poses are resampled to it.
        vehicle: apapf vehicle dict (default: :func:`vehicle_parameters`).
    """
    _require()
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
    states = []
    for k, (x, y, th) in enumerate(xyz):
        states.append(
            KSState(
                position=np.array([x + b * math.cos(th), y + b * math.sin(th)]),
                orientation=float(math.atan2(math.sin(th), math.cos(th))),
                velocity=float(speed[k]),
                steering_angle=float(steer[k]),
                time_step=int(initial_time_step + k),
            )
        )
    return Trajectory(initial_time_step=int(initial_time_step), state_list=states)


def _solution(trajectory, scenario_id, planning_problem_id: int, computation_time: float | None = None):
    from commonroad.common.solution import CostFunction, PlanningProblemSolution, Solution, VehicleModel, VehicleType

    pps = PlanningProblemSolution(
        planning_problem_id=int(planning_problem_id),
        vehicle_model=VehicleModel.KS,
        vehicle_type=VehicleType(VEHICLE_TYPE_ID),
        cost_function=CostFunction.JB1,
        trajectory=trajectory,
    )
    return Solution(scenario_id, [pps], computation_time=computation_time)


def write_solution(
    target: str | os.PathLike[str],
    scenario_path: str | os.PathLike[str],
    trajectory,
    planning_problem_id: int | None = None,
    computation_time: float | None = None,
) -> None:
    """Writes a CommonRoad solution XML (KS model, vehicle type 2, cost JB1) for the
    scenario at ``scenario_path``, whole or not at all."""
    _require()
    from commonroad.common.solution import CommonRoadSolutionWriter

    scenario, problems = _read(Path(scenario_path))
    pp_id = planning_problem_id if planning_problem_id is not None else sorted(problems.planning_problem_dict)[0]
    solution = _solution(trajectory, scenario.scenario_id, pp_id, computation_time)
    text = CommonRoadSolutionWriter(solution).dump(pretty=True)
    write_text_atomic(target, text if isinstance(text, str) else text.decode("utf-8"))


# ---------------------------------------------------------------------------
# Validation with commonroad-drivability-checker.


def check(path: str | os.PathLike[str], trajectory, planning_problem_id: int | None = None) -> dict[str, Any]:
    """Checks a KS trajectory (from :func:`to_trajectory`) with
    commonroad-drivability-checker.

    Returns ``{"collision_free", "feasible", "details"}``: ``collision_free`` is no
    contact of the ego rectangle (vehicle type 2, centred on each state) with the
    scenario's static and dynamic obstacles (time-aware) nor with the road boundary
    (``create_road_boundary_obstacle``, ``obb_rectangles``: thin rectangles on the road border; the
    ``triangulation`` method needs the non-free ``triangle`` package); ``feasible`` is the KS-model
    transition feasibility of every step (``trajectory_feasibility``). ``details``
    lists ``static_hits`` / ``dynamic_hits`` (CommonRoad ids with the first time step
    of contact), ``boundary_collision``, ``infeasible_step`` (first bad transition,
    or None), ``goal_reached`` (CommonRoad's goal test incl. time and velocity),
    ``starts_at_initial_state`` (position/orientation within 0.1, velocity within
    2 m/s, as the solution checker requires) and ``check_s``.
    """
    _require()
    import commonroad_dc.feasibility.feasibility_checker as feasibility
    from commonroad.common.solution import VehicleModel, VehicleType
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad.scenario.trajectory import Trajectory
    from commonroad_dc.boundary.boundary import create_road_boundary_obstacle
    from commonroad_dc.collision.collision_detection.pycrcc_collision_dispatch import create_collision_object
    from commonroad_dc.feasibility.vehicle_dynamics import VehicleDynamics

    t0 = time.perf_counter()
    path = Path(path)
    scenario, problems = _read(path)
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
