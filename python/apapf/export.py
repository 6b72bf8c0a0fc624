"""Plan export for other tools: CSV (``x,y,theta,t[,v]``) and a JSON document shaped
like ROS ``nav_msgs/Path``.

``nav_msgs/Path`` is ``{header, poses: [geometry_msgs/PoseStamped]}``; each pose has
a ``position`` (z = 0) and an ``orientation`` quaternion for the yaw ``theta``
(rotation about z: ``(0, 0, sin(theta/2), cos(theta/2))``). Stamps follow ROS 2
(``{"sec", "nanosec"}``): the path's stamp is ``stamp`` (seconds, default 0) and
pose ``i`` is stamped ``stamp + t_i``, the plan's own time.

Example:
    >>> import numpy as np
    >>> poses = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 0.5, np.pi / 2, 0.2]])
    >>> print(plan_csv(poses), end="")
    x,y,theta,t
    0.0,0.0,0.0,0.0
    1.0,0.5,1.5707963267948966,0.2
    >>> doc = nav_path_dict(poses)
    >>> doc["header"]["frame_id"], round(doc["poses"][1]["pose"]["orientation"]["w"], 6)
    ('map', 0.707107)
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ._atomic import write_text_atomic
from ._core import InvalidInputError

#: Formats accepted by ``apapf plan --export``, with their file names; :func:`write_exports`
#: writes csv and path, the others need the scenario too.
EXPORT_FILES = {"csv": "plan.csv", "path": "path.json", "mcap": "plan.mcap", "commonroad": "solution.xml"}


def _poses(result: Any) -> np.ndarray:
    """The ``(N, 4)`` ``[x, y, theta, t]`` rows of a PlanResult or an array."""
    poses = getattr(result, "poses", result)
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] not in (3, 4):
        raise InvalidInputError(f"poses: expected shape (N, 3) or (N, 4), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError("poses: every value must be finite")
    if arr.shape[1] == 3:
        arr = np.column_stack([arr, np.zeros(len(arr))])
    return arr


def plan_csv(result: Any) -> str:
    """CSV text ``x,y,theta,t`` (m, m, rad, s), one row per pose, full precision; with
    a column ``v`` (m/s) when ``result`` is a PlanResult with speeds."""
    rows = _poses(result)
    speeds = getattr(result, "speeds", None)
    if speeds is not None and len(speeds) == len(rows):
        rows = np.column_stack([rows, np.asarray(speeds, dtype=np.float64)])
        header = "x,y,theta,t,v"
    else:
        header = "x,y,theta,t"
    lines = [header]
    lines += [",".join(repr(float(v)) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def yaw_quaternion(theta: float) -> dict[str, float]:
    """Quaternion ``{x, y, z, w}`` of a rotation by ``theta`` about z."""
    half = 0.5 * float(theta)
    return {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)}


def ros_stamp(seconds: float) -> dict[str, int]:
    """A ROS 2 ``builtin_interfaces/Time`` ``{sec, nanosec}`` for ``seconds``."""
    sec = math.floor(seconds)
    nanosec = int(round((seconds - sec) * 1e9))
    if nanosec >= 1_000_000_000:  # rounding carried into the next second
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return {"sec": int(sec), "nanosec": nanosec}


def nav_path_dict(result: Any, frame: str = "map", stamp: float = 0.0) -> dict[str, Any]:
    """The plan as a ``nav_msgs/Path``-shaped dict (see the module docs)."""
    if not isinstance(frame, str) or not frame:
        raise InvalidInputError(f"frame: must be a non-empty string, got {frame!r}")
    stamp = float(stamp)
    if not math.isfinite(stamp) or stamp < 0:
        raise InvalidInputError(f"stamp: must be a non-negative number of seconds, got {stamp!r}")
    poses = []
    for x, y, theta, t in _poses(result):
        poses.append(
            {
                "header": {"frame_id": frame, "stamp": ros_stamp(stamp + t)},
                "pose": {"position": {"x": float(x), "y": float(y), "z": 0.0}, "orientation": yaw_quaternion(theta)},
            }
        )
    return {"header": {"frame_id": frame, "stamp": ros_stamp(stamp)}, "poses": poses}


def nav_path_json(result: Any, frame: str = "map", stamp: float = 0.0) -> str:
    """The plan as ``nav_msgs/Path``-shaped JSON text (see :func:`nav_path_dict`)."""
    return json.dumps(nav_path_dict(result, frame, stamp), indent=1, allow_nan=False) + "\n"


def parse_formats(text: str) -> list[str]:
    """``"csv,path"`` -> ``["csv", "path"]``; unknown names are an error."""
    names = [n.strip() for n in str(text).split(",") if n.strip()]
    bad = [n for n in names if n not in EXPORT_FILES]
    if not names or bad:
        raise InvalidInputError(f"export: expected a comma-separated list of {', '.join(EXPORT_FILES)}, got {text!r}")
    return list(dict.fromkeys(names))


def write_exports(result: Any, out: str | os.PathLike[str], formats: list[str], frame: str = "map") -> list[Path]:
    """Writes each format's file (:data:`EXPORT_FILES`) into ``out``, each whole or not
    at all; returns the paths written. ``mcap`` and ``commonroad`` need the scenario
    too: :func:`apapf.mcap_export.write_plan_mcap`, :func:`apapf.commonroad.write_solution`."""
    out = Path(out)
    texts = {"csv": lambda: plan_csv(result), "path": lambda: nav_path_json(result, frame)}
    written = []
    for name in formats:
        if name not in texts:
            raise InvalidInputError(f"export: unknown format {name!r} (expected one of {', '.join(texts)})")
        path = out / EXPORT_FILES[name]
        write_text_atomic(path, texts[name]())
        written.append(path)
    return written
