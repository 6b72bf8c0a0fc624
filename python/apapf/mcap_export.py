"""ROS 2 recordings: plans, simulated drives and viewer sessions as MCAP files that
Foxglove opens and ``ros2 bag play`` plays (the ``mcap`` extra: mcap-ros2-support).

Topics, all in the frame ``map`` (``/tf`` carries ``map`` -> ``base_link``):

| topic | type | what |
|---|---|---|
| ``/map`` | nav_msgs/msg/OccupancyGrid | the world rasterised: 100 where a cell overlaps an obstacle, else 0 |
| ``/obstacles`` | visualization_msgs/msg/MarkerArray | one filled TRIANGLE_LIST per obstacle (id = obstacle id), after a DELETEALL |
| ``/prior_paths`` | visualization_msgs/msg/MarkerArray | the planner's prior paths (APA-APF's bank) as LINE_STRIPs |
| ``/plan`` | nav_msgs/msg/Path | the plan, each pose stamped with its own time |
| ``/vehicle`` | geometry_msgs/msg/PoseStamped | the vehicle over (simulated) time |
| ``/tf`` | tf2_msgs/msg/TFMessage | ``map`` -> ``base_link`` at each vehicle pose |

Times are seconds from the start of the plan, the drive or the session (log time
= header stamp). Message definitions are ROS 2 Humble's (also Jazzy's). Writers:
:func:`write_plan_mcap` (``apapf plan --export mcap``), :func:`apapf.sim.write_sim_mcap`
(``apapf sim --export mcap``) and :class:`McapRecorder` (``apapf serve --record``).

Example:
    >>> import tempfile, pathlib, apapf
    >>> scn = apapf.load_scenario("trap")
    >>> result = apapf.plan(scn, planner="naive-apf", time=0.2)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "plan.mcap"
    >>> write_plan_mcap(path, scn, result)
    >>> from mcap_ros2.reader import read_ros2_messages
    >>> sorted({m.channel.topic for m in read_ros2_messages(str(path))})
    ['/map', '/obstacles', '/plan', '/tf', '/vehicle']
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._atomic import atomic_path
from ._core import InvalidInputError
from .export import ros_stamp, yaw_quaternion
from .scenario import Scenario

__all__ = ["McapRecorder", "occupancy_grid", "write_plan_mcap"]

#: The most cells /map gets: the resolution is coarsened until the grid fits.
MAX_MAP_CELLS = 1 << 20

_SEP = "=" * 80
# Each ROS 2 (Humble) message definition once; full_msgdef() appends the dependencies.
_MSG: dict[str, str] = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/Duration": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "std_msgs/ColorRGBA": "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/PoseStamped": "std_msgs/Header header\nPose pose\n",
    "geometry_msgs/Transform": "Vector3 translation\nQuaternion rotation\n",
    "geometry_msgs/TransformStamped": "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
    "nav_msgs/MapMetaData": (
        "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\n"
        "geometry_msgs/Pose origin\n"
    ),
    "nav_msgs/OccupancyGrid": "std_msgs/Header header\nMapMetaData info\nint8[] data\n",
    "nav_msgs/Path": "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
    "sensor_msgs/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data\n",
    "visualization_msgs/UVCoordinate": "float32 u\nfloat32 v\n",
    "visualization_msgs/MeshFile": "string filename\nuint8[] data\n",
    "visualization_msgs/Marker": (
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\n"
        "int32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\n"
        "int32 TRIANGLE_LIST=11\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n"
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\n"
        "geometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\n"
        "bool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\n"
        "sensor_msgs/CompressedImage texture\nUVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n"
        "MeshFile mesh_file\nbool mesh_use_embedded_materials\n"
    ),
    "visualization_msgs/MarkerArray": "Marker[] markers\n",
}


def _field_types(name: str) -> list[str]:
    """Full names of the message types the fields of ``name`` use."""
    pkg = name.split("/")[0]
    out = []
    for line in _MSG[name].splitlines():
        words = line.split()
        if len(words) < 2 or "=" in line:
            continue
        t = words[0].removesuffix("[]")
        if t[0].isupper():
            t = f"{pkg}/{t}"
        if t in _MSG:
            out.append(t)
    return out


def full_msgdef(name: str) -> str:
    """The definition of ``name`` with every dependency appended, as ROS 2 bags store it."""
    seen: list[str] = []
    todo = [name]
    while todo:
        t = todo.pop(0)
        if t in seen:
            continue
        seen.append(t)
        todo.extend(_field_types(t))
    text = _MSG[name]
    for dep in seen[1:]:
        text += f"{_SEP}\nMSG: {dep}\n{_MSG[dep]}"
    return text


def _ns(t: float) -> int:
    return max(0, int(round(t * 1e9)))


def _header(t: float, frame: str) -> dict[str, Any]:
    return {"stamp": ros_stamp(t), "frame_id": frame}


def _pose(x: float, y: float, theta: float) -> dict[str, Any]:
    return {"position": {"x": float(x), "y": float(y), "z": 0.0}, "orientation": yaw_quaternion(theta)}


def _color(r: float, g: float, b: float, a: float) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


OBSTACLE_COLOR = _color(0.45, 0.45, 0.45, 0.9)
PRIOR_COLOR = _color(0.58, 0.40, 0.74, 0.8)


def _marker_id(obstacle_id: int) -> int:
    """An int32 marker id for an obstacle id (u64): the id itself where it fits."""
    return int(obstacle_id) if 0 <= int(obstacle_id) < 2**31 else int(obstacle_id) % (2**31)


def _shape_triangles(shape: dict[str, Any]) -> list[tuple[float, float]]:
    """Triangles (three points each, flattened) covering an obstacle shape."""
    kind = shape["type"]
    if kind == "compound":
        return [p for part in shape["parts"] for p in _shape_triangles(part)]
    if kind == "circle":
        (cx, cy), r = shape["center"], shape["radius"]
        a = np.linspace(0.0, 2 * math.pi, 33)
        ring = [np.array([cx + r * math.cos(t), cy + r * math.sin(t)]) for t in a[:-1]]
        polygons = [np.array(ring)]
    elif kind == "rectangle":
        (cx, cy), (w, h), ang = shape["center"], shape["size"], shape.get("angle", 0.0)
        c, s = math.cos(ang), math.sin(ang)
        corners = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
        polygons = [np.array([[cx + c * u - s * v, cy + s * u + c * v] for u, v in corners])]
    elif kind == "polygon":
        polygons = _core.convex_parts(np.asarray(shape["points"], dtype=np.float64))
    else:
        return []
    tris: list[tuple[float, float]] = []
    for poly in polygons:
        for i in range(1, len(poly) - 1):
            tris += [tuple(poly[0]), tuple(poly[i]), tuple(poly[i + 1])]
    return tris


def obstacle_markers(obstacles: Iterable[dict[str, Any]], t: float, frame: str = "map") -> dict[str, Any]:
    """A MarkerArray: DELETEALL, then one filled TRIANGLE_LIST per obstacle."""
    header = _header(t, frame)
    markers: list[dict[str, Any]] = [{"header": header, "ns": "obstacles", "id": 0, "action": 3}]
    for o in obstacles:
        points = [{"x": float(x), "y": float(y), "z": 0.0} for x, y in _shape_triangles(o)]
        markers.append(
            {
                "header": header,
                "ns": "obstacles",
                "id": _marker_id(o["id"]),
                "type": 11,
                "action": 0,
                "pose": _pose(0.0, 0.0, 0.0),
                "scale": {"x": 1.0, "y": 1.0, "z": 1.0},
                "color": OBSTACLE_COLOR,
                "points": points,
                "text": str(o["id"]),
            }
        )
    return {"markers": markers}


def prior_markers(priors: Sequence[Any], t: float, frame: str = "map", width: float = 0.4) -> dict[str, Any]:
    """A MarkerArray: DELETEALL, then one LINE_STRIP per prior path (id = rank, shortest first)."""
    header = _header(t, frame)
    markers: list[dict[str, Any]] = [{"header": header, "ns": "prior_paths", "id": 0, "action": 3}]
    for i, path in enumerate(priors):
        pts = np.asarray(path, dtype=np.float64).reshape(-1, 2)
        markers.append(
            {
                "header": header,
                "ns": "prior_paths",
                "id": i,
                "type": 4,
                "action": 0,
                "pose": _pose(0.0, 0.0, 0.0),
                "scale": {"x": width, "y": 0.0, "z": 0.0},
                "color": PRIOR_COLOR,
                "points": [{"x": float(x), "y": float(y), "z": 0.0} for x, y in pts],
            }
        )
    return {"markers": markers}


def path_message(poses: Any, t: float, frame: str = "map") -> dict[str, Any]:
    """A nav_msgs/Path of ``(N, 4)`` ``[x, y, theta, t]`` poses (pose ``i`` stamped
    ``t + t_i``) or of ``(N, 2)`` points (headed along the polyline, all stamped ``t``)."""
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] not in (2, 4):
        arr = arr.reshape(-1, 4)
    if arr.shape[1] == 2:
        d = np.diff(arr, axis=0)
        heading = np.arctan2(d[:, 1], d[:, 0]) if len(d) else np.zeros(0)
        heading = np.append(heading, heading[-1] if len(heading) else 0.0)
        arr = np.column_stack([arr, heading, np.zeros(len(arr))])
    rows = [{"header": _header(t + ti, frame), "pose": _pose(x, y, theta)} for x, y, theta, ti in arr]
    return {"header": _header(t, frame), "poses": rows}


def occupancy_grid(scenario: Scenario, resolution: float | None = None) -> tuple[np.ndarray, float]:
    """The world rasterised on a grid over its bounds: an ``(H, W)`` int8 array, row 0
    at the bottom (ROS order), 100 where the cell overlaps an obstacle (the core's
    collision check of a cell-sized box), else 0; and the resolution used (m). Default
    resolution: 1 m, coarsened until the grid has at most :data:`MAX_MAP_CELLS` cells."""
    x0, y0, x1, y1 = scenario.bounds
    res = 1.0 if resolution is None else float(resolution)
    if not (math.isfinite(res) and res > 0):
        raise InvalidInputError(f"resolution: must be a positive number of metres, got {resolution!r}")
    while math.ceil((x1 - x0) / res) * math.ceil((y1 - y0) / res) > MAX_MAP_CELLS:
        res *= 2.0
    w, h = max(1, math.ceil((x1 - x0) / res)), max(1, math.ceil((y1 - y0) / res))
    # A box a hair smaller than the cell, so obstacles that only touch a cell's edge leave it free.
    side = res * 0.999
    doc = scenario.to_dict()
    doc["vehicle"] = {
        "preset": "small-robot",
        "length": side,
        "width": side,
        "rear_overhang": 0.0,
        "wheelbase": side / 2,
    }
    probe = Scenario.from_dict(doc, origin="occupancy grid")
    xs = x0 + res * np.arange(w) + (res - side) / 2
    ys = y0 + res * (np.arange(h) + 0.5)
    gx, gy = np.meshgrid(xs, ys)
    # Cells the bounds cut keep their box inside the bounds.
    gx = np.minimum(gx, x1 - side)
    gy = np.clip(gy, y0 + side / 2, y1 - side / 2)
    poses = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    free = _core.footprints_valid(probe._inner, poses).reshape(h, w)
    return np.where(free, 0, 100).astype(np.int8), res


def map_message(scenario: Scenario, t: float, frame: str = "map", resolution: float | None = None) -> dict[str, Any]:
    """A nav_msgs/OccupancyGrid of :func:`occupancy_grid`, origin at the bounds' corner."""
    grid, res = occupancy_grid(scenario, resolution)
    x0, y0, _, _ = scenario.bounds
    h, w = grid.shape
    return {
        "header": _header(t, frame),
        "info": {
            "map_load_time": ros_stamp(t),
            "resolution": res,
            "width": w,
            "height": h,
            "origin": _pose(x0, y0, 0.0),
        },
        "data": grid.ravel().tolist(),
    }


class McapRecorder:
    """Writes the topics of the module docs into an MCAP file, whole or not at all:
    into a temporary file beside ``path``, renamed over it by :meth:`close`; on
    :meth:`discard` (or an exception inside ``with``) nothing is left.

    Raises:
        InvalidInputError: the ``mcap`` extra (mcap-ros2-support) is not installed.
    """

    def __init__(self, path: str | os.PathLike[str], frame: str = "map", child_frame: str = "base_link"):
        try:
            from mcap_ros2.writer import Writer
        except ImportError:
            raise InvalidInputError(
                "mcap: writing MCAP files needs mcap-ros2-support: pip install 'apapf[mcap]'"
            ) from None
        self.path = Path(path)
        self.frame, self.child_frame = frame, child_frame
        self._stack = contextlib.ExitStack()
        tmp = self._stack.enter_context(atomic_path(self.path))
        self._file = self._stack.enter_context(open(tmp, "wb"))  # noqa: SIM115 (closed by close / discard)
        self._writer = Writer(self._file)
        self._schemas: dict[str, Any] = {}
        self._closed = False

    def _write(self, topic: str, datatype: str, message: dict[str, Any], t: float) -> None:
        schema = self._schemas.get(datatype)
        if schema is None:
            schema = self._writer.register_msgdef(datatype.replace("/", "/msg/", 1), full_msgdef(datatype))
            self._schemas[datatype] = schema
        self._writer.write_message(topic, schema, message, log_time=_ns(t), publish_time=_ns(t))

    def map(self, scenario: Scenario, t: float = 0.0, resolution: float | None = None) -> None:
        self._write("/map", "nav_msgs/OccupancyGrid", map_message(scenario, t, self.frame, resolution), t)

    def obstacles(self, obstacles: Iterable[dict[str, Any]], t: float) -> None:
        self._write("/obstacles", "visualization_msgs/MarkerArray", obstacle_markers(obstacles, t, self.frame), t)

    def prior_paths(self, priors: Sequence[Any], t: float) -> None:
        self._write("/prior_paths", "visualization_msgs/MarkerArray", prior_markers(priors, t, self.frame), t)

    def plan(self, poses: Any, t: float) -> None:
        self._write("/plan", "nav_msgs/Path", path_message(poses, t, self.frame), t)

    def vehicle(self, x: float, y: float, theta: float, t: float) -> None:
        """The vehicle's pose on ``/vehicle`` and the ``map`` -> ``base_link`` transform on ``/tf``."""
        header = _header(t, self.frame)
        self._write("/vehicle", "geometry_msgs/PoseStamped", {"header": header, "pose": _pose(x, y, theta)}, t)
        transform = {
            "header": header,
            "child_frame_id": self.child_frame,
            "transform": {"translation": {"x": float(x), "y": float(y), "z": 0.0}, "rotation": yaw_quaternion(theta)},
        }
        self._write("/tf", "tf2_msgs/TFMessage", {"transforms": [transform]}, t)

    def close(self) -> None:
        """Finishes the file and puts it in place."""
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
        except BaseException as e:
            self._stack.__exit__(type(e), e, e.__traceback__)
            raise
        self._stack.close()

    def discard(self) -> None:
        """Drops what was recorded; the target is left as it was."""
        if self._closed:
            return
        self._closed = True
        error = RuntimeError("recording discarded")
        self._stack.__exit__(RuntimeError, error, None)

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.discard()


def write_plan_mcap(path: str | os.PathLike[str], scenario: Scenario, result: Any, frame: str = "map") -> Path:
    """A plan as MCAP: ``/map``, ``/obstacles``, ``/prior_paths`` (when the result has
    priors) and ``/plan`` at t = 0, then ``/vehicle`` and ``/tf`` along the plan at
    each pose's time. Written whole or not at all; returns the path."""
    poses = np.asarray(getattr(result, "poses", result), dtype=np.float64).reshape(-1, 4)
    priors = getattr(result, "priors", None)
    with McapRecorder(path, frame=frame) as rec:
        rec.map(scenario, 0.0)
        rec.obstacles(scenario.obstacles, 0.0)
        if priors:
            rec.prior_paths(priors, 0.0)
        rec.plan(poses, 0.0)
        for x, y, theta, t in poses:
            rec.vehicle(x, y, theta, float(t))
    return Path(path)
